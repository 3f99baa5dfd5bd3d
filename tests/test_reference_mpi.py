"""Serial and ``mpirun -n 2`` give the same tip displacement (up to solver tolerance)."""
import json
import os
import shutil
import subprocess
import sys

import numpy as np
import pytest

from reference_helpers import MPI_ENV, ROOT, SCENES, needs_dolfinx

pytestmark = [pytest.mark.solid, pytest.mark.mpi, pytest.mark.slow, needs_dolfinx]


def run_cli(prefix, *overrides, scene="cantilever.toml"):
    argv = [*prefix, sys.executable, "-m", "reference_fem", "run", os.path.join(SCENES, scene),
            "--json", *[a for o in overrides for a in ("--set", o)]]
    done = subprocess.run(argv, cwd=ROOT, env=MPI_ENV, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr[-2000:]
    return json.loads(done.stdout.strip().splitlines()[-1])


@pytest.mark.skipif(shutil.which("mpirun") is None, reason="mpirun is not installed")
def test_serial_and_two_ranks_agree():
    """... and so do the stresses at a point on faces between cells (a side given, and the line's
    points on the Y and Z faces with none) and the section resultants."""
    face = (1.06 ** 4 - 1) / (1.06 ** 8 - 1)          # a node station of cantilever.toml's grading
    overrides = ("reference.divisions=[8,2,2]", 'probes.0.name="P"', f"probes.0.at=[{face!r}, 0.01, 0.0]",
                 'probes.0.quantity="piola"', 'probes.0.side="plus"', 'lines.0.name="s"',
                 "lines.0.start=[0.3, -0.02, 0.0]", "lines.0.end=[0.3, 0.02, 0.0]", "lines.0.points=5",
                 'lines.0.quantity="stress"', 'sections.0.name="S"', f"sections.0.x={face!r}",
                 'sections.0.side="minus"')
    serial = run_cli([], *overrides)
    parallel = run_cli(["mpirun", "-n", "2", "--oversubscribe"], *overrides)
    assert serial["converged"] and parallel["converged"]
    assert parallel["provenance"]["machine"]["mpi_ranks"] == 2
    assert serial["dofs"] == parallel["dofs"]
    for a, b in zip(serial["tip_displacement"][:2], parallel["tip_displacement"][:2]):
        assert a == pytest.approx(b, rel=1e-7)
    assert -1.0 < serial["tip_displacement"][1] < -0.5
    # the tip's bound (the solver tolerance); measured: below 1e-12 of the largest value of each
    P, s = np.array(serial["probes"]["P"]), np.array(serial["lines"]["s"]["values"])
    assert np.abs(P - parallel["probes"]["P"]).max() < 1e-7 * np.abs(P).max()
    assert np.abs(s - parallel["lines"]["s"]["values"]).max() < 1e-7 * np.abs(s).max()
    for field in ("force", "moment", "centroid", "centre_of_mass_beyond"):
        a, b = np.array(serial["sections"]["S"][field]), np.array(parallel["sections"]["S"][field])
        assert np.abs(a - b).max() < 1e-7 * np.abs(a).max(), field


@pytest.mark.skipif(shutil.which("mpirun") is None, reason="mpirun is not installed")
def test_dynamics_and_the_smallest_det_f_agree_on_two_ranks():
    """The time series and the mesh-wide minimum of det F (a reduction over the ranks,
    with the point where it is) do not depend on the partition."""
    overrides = ("reference.divisions=[10,1,1]", "analysis.end_time=0.01", "analysis.output_step=0.005")
    serial = run_cli([], *overrides, scene="rubber_cantilever.toml")
    parallel = run_cli(["mpirun", "-n", "2", "--oversubscribe"], *overrides, scene="rubber_cantilever.toml")
    a, b = serial["time_series"], parallel["time_series"]
    assert a["t"] == pytest.approx(b["t"])
    assert np.allclose(a["tip_displacement"], b["tip_displacement"], rtol=1e-7, atol=1e-12)
    assert a["min_J"] == pytest.approx(b["min_J"], rel=1e-9)
    assert a["min_J"][-1] < 1.0
    # the scene is symmetric in Z: the mirror images of a point tie up to roundoff
    where_a, where_b = (np.abs(np.asarray(r["min_J_at"][1:])) for r in (a, b))
    assert np.allclose(where_a, where_b)


@pytest.mark.skipif(shutil.which("mpirun") is None, reason="mpirun is not installed")
def test_vtk_on_two_ranks_is_the_serial_file(tmp_path):
    """Fixed in commit 28a11d6: under mpirun the ranks' pieces shared one name and half the mesh was lost.
    Every time's file of the parallel run holds the serial run's cells, points and fields."""
    pyvista = pytest.importorskip("pyvista")
    overrides = ["reference.divisions=[4,2,2]", "analysis.end_time=0.004", "analysis.output_step=0.002",
                 "reference.time_step=0.002", "lines.0.times=[0.002]", "output.vtk=true"]
    runs = {}
    for label, prefix in (("serial", []), ("parallel", ["mpirun", "-n", "2", "--oversubscribe"])):
        argv = [*prefix, sys.executable, "-m", "reference_fem", "run", os.path.join(SCENES, "pendulum.toml"),
                "--json", *[a for o in overrides + [f'output.directory="{tmp_path / label}"'] for a in ("--set", o)]]
        done = subprocess.run(argv, cwd=ROOT, env=MPI_ENV, capture_output=True, text=True, timeout=300)
        assert done.returncode == 0, done.stderr[-2000:]
        assert len(done.stdout.strip().splitlines()) == 1        # rank 0 alone prints
        runs[label] = sorted((tmp_path / label).glob("pendulum.reference_*.vtu"))
    assert [p.name for p in runs["serial"]] == [p.name for p in runs["parallel"]] and len(runs["serial"]) == 3
    for a, b in zip(runs["serial"], runs["parallel"]):
        serial, parallel = pyvista.read(str(a)), pyvista.read(str(b))
        assert serial.n_cells == parallel.n_cells == 16 and serial.n_points == parallel.n_points == 45
        order_a, order_b = (np.lexsort(np.round(np.asarray(g.points) - g.point_data["u"], 9).T)
                            for g in (serial, parallel))
        assert np.allclose(np.asarray(serial.points)[order_a], np.asarray(parallel.points)[order_b], atol=1e-12)
        assert np.allclose(serial.point_data["u"][order_a], parallel.point_data["u"][order_b], atol=1e-12)
        centres_a, centres_b = (np.lexsort(np.round(g.cell_centers().points, 6).T) for g in (serial, parallel))
        assert np.allclose(serial.cell_data["J"][centres_a], parallel.cell_data["J"][centres_b], atol=1e-10)
