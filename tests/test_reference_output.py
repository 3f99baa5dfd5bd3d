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
