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
    overrides = ("reference.divisions=[8,2,2]",)
    serial = run_cli([], *overrides)
    parallel = run_cli(["mpirun", "-n", "2", "--oversubscribe"], *overrides)
    assert serial["converged"] and parallel["converged"]
    assert parallel["provenance"]["machine"]["mpi_ranks"] == 2
    assert serial["dofs"] == parallel["dofs"]
    for a, b in zip(serial["tip_displacement"][:2], parallel["tip_displacement"][:2]):
        assert a == pytest.approx(b, rel=1e-7)
    assert -1.0 < serial["tip_displacement"][1] < -0.5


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
