"""Result files: JSON with provenance, a time-series CSV, and VTK fields that pyvista opens."""
import csv
import json
import os

import numpy as np
import pytest

from reference_helpers import SCENES, needs_dolfinx

pytestmark = [pytest.mark.solid, needs_dolfinx]


def test_static_run_writes_json_and_deformed_vtk(tmp_path):
    from scene import load_scene
    from reference_fem.run import run_scene
    scene = load_scene(os.path.join(SCENES, "cantilever.toml"),
                       ["reference.divisions=[4,1,1]", f'output.directory="{tmp_path}"', "output.vtk=true"])
    result = run_scene(scene)
    assert result["converged"]
    data = json.loads((tmp_path / "cantilever.reference.json").read_text())
    assert data["tip_displacement"] == pytest.approx(result["tip_displacement"])
    for key in ("solver", "scene", "analysis", "converged", "message", "dofs", "newton_iterations",
                "load_steps", "element", "divisions", "wall_time_s", "timings", "probes", "lines"):
        assert key in data, key
    assert {"jit_s", "solve_s"} <= set(data["timings"])
    assert set(data["provenance"]["versions"]) >= {"dolfinx", "petsc", "gmsh"}

    pyvista = pytest.importorskip("pyvista")
    vtu = sorted(tmp_path.glob("*.vtu")) or sorted(tmp_path.rglob("*.vtu"))
    assert vtu, list(tmp_path.iterdir())
    grid = pyvista.read(str(vtu[-1]))
    assert "J" in grid.cell_data and "u" in grid.point_data
    J = np.asarray(grid.cell_data["J"])
    assert np.all(J > 0.9) and np.all(J < 1.1)
    # the mesh is the deformed one: its points are the reference points moved by u
    assert grid.bounds[2] < -0.5 and grid.bounds[1] < 0.5     # the tip hangs down, closer to the clamp


def test_dynamic_run_writes_time_series_csv(tmp_path):
    from scene import load_scene
    from reference_fem.run import run_scene
    scene = load_scene(os.path.join(SCENES, "pendulum.toml"),
                       ["reference.divisions=[4,2,2]", "analysis.end_time=0.004", "analysis.output_step=0.002",
                        "reference.time_step=0.002", "lines.0.times=[0.002]", f'output.directory="{tmp_path}"'])
    result = run_scene(scene)
    assert result["converged"]
    rows = list(csv.reader(open(tmp_path / "pendulum.reference.csv")))
    assert rows[0] == ["t", "tip_dx", "tip_dy", "tip_dz", "min_J", "min_J_at_x", "min_J_at_y", "min_J_at_z",
                       "tip_x", "tip_y", "tip_z", "J_A"]
    assert len(rows) == 1 + 3 and float(rows[-1][0]) == pytest.approx(0.004)
    assert float(rows[-1][2]) == pytest.approx(result["tip_displacement"][1])
    assert float(rows[-1][4]) == pytest.approx(result["time_series"]["min_J"][-1])
    assert float(rows[-1][11]) == pytest.approx(result["time_series"]["J_A"][-1])


TIP_PROBE = ['probes.0.name="tip"', 'probes.0.at=["L", 0.0, 0.0]', 'probes.0.quantity="position"']
PENDULUM_SHORT = ["reference.divisions=[4,2,2]", "analysis.end_time=0.004", "analysis.output_step=0.002",
                  "reference.time_step=0.002", "lines.0.times=[0.002]"]


def _run(scene_file, *overrides):
    from scene import load_scene
    from reference_fem.run import run_scene
    return run_scene(load_scene(os.path.join(SCENES, scene_file), list(overrides)))


def test_tip_displacement_is_a_displacement_whatever_the_probes_are():
    """Fixed in commit 28a11d6: a probe named ``tip`` that asks for the position overwrote the
    result's tip field (dx = 0.99997 m for the pendulum); statics and dynamics alike."""
    static = _run("cantilever.toml", "reference.divisions=[4,1,1]", *TIP_PROBE)
    assert static["converged"]
    assert np.allclose(np.add(static["tip_displacement"], [1.0, 0.0, 0.0]), static["probes"]["tip"], atol=1e-12)
    assert static["tip_displacement"][0] < -0.5            # a displacement towards the clamp, not X = 1 m

    dynamic = _run("pendulum.toml", *PENDULUM_SHORT)      # the shipped scene has the "tip" position probe
    assert dynamic["converged"]
    tips = np.asarray(dynamic["time_series"]["tip_displacement"])
    assert tips[0] == pytest.approx([0.0, 0.0, 0.0])
    assert np.allclose(tips + [1.0, 0.0, 0.0], dynamic["probes"]["tip"], atol=1e-12)
    assert dynamic["tip_displacement"] == pytest.approx(list(tips[-1]))
    assert abs(dynamic["tip_displacement"][0]) < 1e-3
    assert set(dynamic["probes"]) == {"tip", "J_A"}       # the probes, and nothing but them


def test_a_probe_may_not_shadow_the_solid_series():
    """``tip_dx`` (a J probe) would be a second CSV column of that name."""
    from scene import SceneError
    with pytest.raises(SceneError, match=r"probes\.0\.name: 'tip_dx' is taken"):
        _run("pendulum.toml", *PENDULUM_SHORT, 'probes.0.name="tip_dx"', 'probes.0.quantity="J"')


def _strict_json(path):
    def refuse(constant):
        raise AssertionError(f"{path.name} holds {constant}")
    return json.loads(path.read_text(), parse_constant=refuse)


def test_result_files_are_strict_json_with_the_users_permissions(tmp_path):
    """Fixed in commit 28a11d6: JSON and CSV were written with mode 0600."""
    old = os.umask(0o022)
    try:
        result = _run("pendulum.toml", *PENDULUM_SHORT, f'output.directory="{tmp_path}"')
    finally:
        os.umask(old)
    assert result["converged"]
    for name in ("pendulum.reference.json", "pendulum.reference.csv"):
        assert (tmp_path / name).stat().st_mode & 0o777 == 0o644, name
    data = _strict_json(tmp_path / "pendulum.reference.json")
    assert data["provenance"]["git"]["commit"] and data["provenance"]["machine"]["mpi_ranks"] == 1
    assert {"dolfinx", "petsc", "numpy"} <= set(data["provenance"]["versions"])


def test_non_finite_values_become_null_and_say_so():
    from reference_fem.output import NONFINITE_WHY, strict
    out = strict({"a": [1.0, float("nan")], "b": {"c": float("inf")}, "d": 2})
    assert out["a"] == [1.0, None] and out["b"] == {"c": None} and out["d"] == 2
    assert out["nonfinite"] == {"fields": ["a", "b"], "why": NONFINITE_WHY}
    assert "nonfinite" not in strict({"a": 1.0})


def _collection(pvd):
    import xml.etree.ElementTree as ET
    return [(float(d.get("timestep")), pvd.parent / d.get("file")) for d in ET.parse(pvd).iter("DataSet")]


def test_static_vtk_is_one_mesh(tmp_path):
    """Fixed in commit 28a11d6: the .pvtu listed its one piece twice (pyvista read 8 cells for 4)."""
    pyvista = pytest.importorskip("pyvista")
    result = _run("cantilever.toml", "reference.divisions=[4,1,1]", f'output.directory="{tmp_path}"',
                  "output.vtk=true")
    assert result["converged"]
    pvd = tmp_path / "cantilever.reference.pvd"
    entries = _collection(pvd)
    assert [t for t, _ in entries] == [1.0]
    reader = pyvista.PVDReader(str(pvd))
    mesh = reader.read()[0]
    assert mesh.n_cells == 4 and mesh.n_points == 5 * 2 * 2
    # the deformed mesh: its points minus u are the reference box's nodes, and the tip face hangs
    u = np.asarray(mesh.point_data["u"])
    X = np.asarray(mesh.points) - u
    assert X.min(axis=0) == pytest.approx([0.0, -0.02, -0.02]) and X.max(axis=0) == pytest.approx([1.0, 0.02, 0.02])
    tip_face = np.isclose(X[:, 0], 1.0)
    assert tip_face.sum() == 4
    assert u[tip_face, 1].mean() == pytest.approx(result["tip_displacement"][1], rel=0.05)


def test_dynamic_vtk_has_one_file_per_time(tmp_path):
    """Fixed in commit 28a11d6: every time of the .pvd pointed to one file (the final state)."""
    pyvista = pytest.importorskip("pyvista")
    result = _run("pendulum.toml", *PENDULUM_SHORT, f'output.directory="{tmp_path}"', "output.vtk=true")
    assert result["converged"]
    entries = _collection(tmp_path / "pendulum.reference.pvd")
    assert [t for t, _ in entries] == pytest.approx([0.0, 0.002, 0.004])
    assert len({path for _, path in entries}) == 3
    grids = [pyvista.read(str(path)) for _, path in entries]
    assert [g.n_cells for g in grids] == [16, 16, 16]
    u0, u2 = (np.asarray(g.point_data["u"]) for g in (grids[0], grids[2]))
    assert np.abs(u0).max() == 0.0 and np.abs(u2).max() > 1e-4
    # the field of the last state is the run's own: the tip node's vertical displacement
    X = np.asarray(grids[2].points) - u2
    tip = np.flatnonzero(np.all(np.isclose(X, [1.0, 0.0, 0.0], atol=1e-9), axis=1))
    assert len(tip) == 1 and u2[tip[0], 1] == pytest.approx(result["tip_displacement"][1], rel=1e-9)


def test_committed_cantilever_vtk_is_the_96_cell_mesh():
    """results/cantilever/vtk: the NH solid q2-q1 [24,2,2], one state, read back whole."""
    pyvista = pytest.importorskip("pyvista")
    from reference_helpers import ROOT
    from pathlib import Path
    pvd = Path(ROOT) / "results" / "cantilever" / "vtk" / "cantilever.reference.pvd"
    entries = _collection(pvd)
    assert len(entries) == 1
    mesh = pyvista.PVDReader(str(pvd)).read()[0]
    assert mesh.n_cells == 96 and mesh.n_points == 25 * 3 * 3
    assert not list(pvd.parent.glob("*.pvtu"))
    assert {"u"} <= set(mesh.point_data) and {"J"} <= set(mesh.cell_data)
