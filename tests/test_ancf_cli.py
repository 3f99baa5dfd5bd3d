"""``ancf run``: the command line, its result files and their provenance."""
import json
import os
import stat
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from ancf_helpers import ROOT, SCENES


def ancf(*args):
    return subprocess.run([sys.executable, "-m", "ancf", *args], capture_output=True, text=True,
                          cwd=ROOT, timeout=300)


def test_run_json_and_result_file_with_provenance(tmp_path):
    done = ancf("run", str(SCENES / "cantilever.toml"), "--json", "--set", "beam.elements=4",
                "--set", "beam.layers=2", "--set", f"output.directory='{tmp_path}'")
    assert done.returncode == 0, done.stderr
    printed = json.loads(done.stdout)
    for key in ("tip_displacement", "dofs", "newton_iterations", "load_steps", "converged", "wall_time_s"):
        assert key in printed
    assert printed["converged"] and printed["layers"] == 2 and len(printed["tip_displacement"]) == 3
    stored = json.loads((tmp_path / "cantilever.json").read_text())
    assert stored["tip_displacement"] == printed["tip_displacement"]
    assert stored["resolved_scene"]["beam"]["elements"] == 4
    assert {"ancf", "git_commit", "date", "versions", "machine"} <= set(stored["provenance"])
    assert [p.name for p in tmp_path.iterdir()] == ["cantilever.json"]     # no temporary left


def test_a_run_that_does_not_converge_is_marked_and_exits_1(tmp_path):
    done = ancf("run", str(SCENES / "cantilever.toml"), "--json", "--set", "beam.elements=2",
                "--set", "analysis.max_load_steps=1", "--set", "analysis.load_steps=1",
                "--set", "analysis.max_iterations=1", "--set", f"output.directory='{tmp_path}'")
    assert done.returncode == 1
    result = json.loads((tmp_path / "cantilever.json").read_text())
    assert result["converged"] is False and result["tip_displacement"] is None
    assert "load increments" in result["message"]


def test_human_summary_and_python_m_are_the_same_command():
    done = ancf("run", str(SCENES / "cantilever.toml"), "--set", "beam.elements=2")
    assert done.returncode == 0
    assert "tip displacement of (L, 0, 0): dx = " in done.stdout
    # the summary names what ran: a one-layer 42-coordinate and a two-layer 24-coordinate beam differ
    assert ": static, linear-section element, " in done.stdout.splitlines()[0]
    console = subprocess.run([str(Path(sys.executable).parent / "ancf"), "keys"], capture_output=True, text=True)
    assert console.returncode == 0 and "locking.treatment" in console.stdout.split()


def _strict(text):
    def refuse(constant):
        raise ValueError(f"non-strict JSON constant {constant}")
    return json.loads(text, parse_constant=refuse)


@pytest.mark.parametrize("overrides", [
    ["material.density=1e300"],
    ['loads.0.at=["L", 0, 0]', "loads.0.force=[0, -1e160, 0]"],
    ["analysis.type=dynamic", "analysis.end_time=0.01", 'loads.0.at=["L", 0, 0]', "loads.0.force=[0, -1e160, 0]"],
])
def test_overflow_is_not_success(overrides, tmp_path):
    """Fixed in commit ea0f221: an infinite tolerance * |load| once read as "converged" after 0 iterations."""
    args = ["run", str(SCENES / "cantilever.toml"), "--json", "--set", "beam.elements=4",
            "--set", f"output.directory='{tmp_path}'"]
    for item in overrides:
        args += ["--set", item]
    done = ancf(*args)
    assert done.returncode == 1, done.stderr
    printed = _strict(done.stdout)
    stored = _strict((tmp_path / "cantilever.json").read_text())
    for result in (printed, stored):
        assert result["converged"] is False and result["tip_displacement"] is None
        assert result["message"] and result["message"] != "converged"


def test_a_huge_model_is_refused_before_it_is_built():
    start = time.perf_counter()
    done = ancf("run", str(SCENES / "cantilever.toml"), "--set", "beam.elements=100000000")
    elapsed = time.perf_counter() - start
    assert done.returncode == 2 and "Traceback" not in done.stderr
    assert done.stderr.startswith("ancf: error: beam.elements: ") and "GiB" in done.stderr
    assert elapsed < 2.0, elapsed                     # 0.15 s measured: nothing is allocated


def test_result_files_get_the_users_umask(tmp_path):
    done = subprocess.run([sys.executable, "-m", "ancf", "run", str(SCENES / "cantilever.toml"),
                           "--set", "beam.elements=2", "--set", f"output.directory='{tmp_path}'",
                           "--set", "output.vtk=true"],
                          capture_output=True, text=True, cwd=ROOT, timeout=300, preexec_fn=lambda: os.umask(0o027))
    assert done.returncode == 0, done.stderr
    modes = {p.name: stat.S_IMODE(p.stat().st_mode) for p in tmp_path.iterdir()}
    assert modes == {"cantilever.json": 0o640, "cantilever.pvd": 0o640, "cantilever_0000.vtu": 0o640}


def test_static_vtk_is_the_deformed_beam(tmp_path):
    pv = pytest.importorskip("pyvista")
    done = ancf("run", str(SCENES / "cantilever.toml"), "--json", "--set", "beam.elements=3",
                "--set", "beam.layers=2", "--set", f"output.directory='{tmp_path}'", "--set", "output.vtk=true")
    assert done.returncode == 0, done.stderr
    result = _strict(done.stdout)
    assert result["files"] == ["cantilever_0000.vtu", "cantilever.pvd"]
    grid = pv.read(tmp_path / "cantilever_0000.vtu")
    assert grid.n_cells == 3 * 2 and grid.n_points == 2 * 4 * 4
    assert grid.volume > 0 and set(grid.cell_data) >= {"J", "J_min"} and "displacement" in grid.point_data
    reference = grid.points - grid.point_data["displacement"]
    assert np.allclose(pv.read(tmp_path / "cantilever.pvd")[0].points, grid.points)
    assert np.allclose(reference.min(axis=0), [0, -0.02, -0.02]) and np.allclose(reference.max(axis=0), [1, 0.02, 0.02])
    tip = np.isclose(reference[:, 0], 1.0) & np.isclose(reference[:, 1], 0.0)
    assert tip.sum() == 4                              # the layers' shared corners at (L, 0, +-w/2)
    assert np.allclose(grid.point_data["displacement"][tip].mean(axis=0), result["tip_displacement"], atol=1e-12)
    assert np.allclose(grid.cell_data["J"], 1.0, atol=0.05)


def test_dynamic_vtk_is_one_file_per_output_time(tmp_path):
    pv = pytest.importorskip("pyvista")
    done = ancf("run", str(SCENES / "pendulum.toml"), "--json", "--set", "analysis.end_time=0.02",
                "--set", "analysis.output_step=0.01", "--set", "lines.0.times=[]",
                "--set", f"output.directory='{tmp_path}'", "--set", "output.vtk=true")
    assert done.returncode == 0, done.stderr
    series = pv.get_reader(str(tmp_path / "pendulum.pvd"))
    assert np.allclose(series.time_values, [0.0, 0.01, 0.02])
    series.set_active_time_value(0.0)
    first = series.read()[0]
    series.set_active_time_value(0.02)
    last = series.read()[0]
    assert first.n_cells == last.n_cells == 4
    assert np.allclose(first.point_data["displacement"], 0.0)
    assert np.abs(last.point_data["displacement"]).max() > 1e-4
    assert sorted(p.name for p in tmp_path.iterdir()) == ["pendulum.json", "pendulum.pvd", "pendulum_0000.vtu",
                                                          "pendulum_0001.vtu", "pendulum_0002.vtu"]


def test_json_output_has_no_progress_and_run_scene_is_silent(monkeypatch):
    done = ancf("run", str(SCENES / "cantilever.toml"), "--json", "--set", "beam.elements=2")
    assert done.returncode == 0 and done.stderr == ""
    _strict(done.stdout)
    import ancf.run as ancf_run
    from scene import load_scene
    bars = []

    class Recorder:
        def __init__(self, total, description, unit, enabled, delay=3.0):
            self.total, self.enabled, self.values, self.closed = total, enabled, [], False
            bars.append(self)

        def update_to(self, value, **postfix):
            self.values.append((value, postfix))

        def close(self):
            self.closed = True

    monkeypatch.setattr(ancf_run, "bar", Recorder)
    scene = load_scene(SCENES / "cantilever.toml", ["beam.elements=2"])
    ancf_run.run_scene(scene)
    ancf_run.run_scene(scene, progress=True)
    assert [b.enabled for b in bars] == [False, True] and all(b.closed for b in bars)
    import inspect
    from ancf.solvers.statics import solve_static
    if "monitor" in inspect.signature(solve_static).parameters:       # the statics report their steps
        assert bars[1].values[-1][0] == 1.0 and "newton" in bars[1].values[-1][1]


def test_an_unknown_kernel_backend_is_one_line_and_exit_2():
    env = {**os.environ, "ANCF_KERNELS": "bogus"}
    done = subprocess.run([sys.executable, "-m", "ancf", "run", str(SCENES / "cantilever.toml")],
                          capture_output=True, text=True, env=env)
    assert done.returncode == 2
    assert done.stderr.strip().splitlines() == ["ancf: error: ANCF_KERNELS='bogus': allowed compiled, numpy"]


MY_BEAM = """[scene]
name = "my_beam"
[beam]
length = 0.8
height = 0.04
width = 0.03
elements = 10
[material]
model = "mooney-rivlin"
mu10 = 0.8e6
mu01 = 0.2e6
k = 1.0e9
density = 1100.0
[supports]
clamp = true
[end_load]
force = [0.0, -2.0, 0.0]
"""


def test_a_recommended_pick_runs_on_a_scene_of_no_study_and_says_what_it_applied(tmp_path):
    """``--recommended KEY`` reads the pick's settings from results/recommendations.csv, applies
    them before the user's own --set items (which win) and prints them on stderr."""
    import csv
    scene = tmp_path / "my.toml"
    scene.write_text(MY_BEAM)
    rows = {r["key"]: r for r in csv.DictReader((ROOT / "results" / "recommendations.csv").open())}
    pick = rows["static-tip-table-1-cantilever-nh"]["ANCF within 1 %: settings"].split()
    done = ancf("run", str(scene), "--recommended", "static-tip-table-1-cantilever-nh", "--set", "beam.elements=6",
                "--json")
    assert done.returncode == 0, done.stderr
    said = done.stderr.strip().splitlines()[0]
    assert said.startswith("ancf: --recommended static-tip-table-1-cantilever-nh (") and "applies:" in said
    assert all(f"--set {item}" in said for item in pick)
    result = json.loads(done.stdout)
    treatment = next(item.split("=")[1] for item in pick if item.startswith("locking.treatment="))
    layers = int(next(item.split("=")[1] for item in pick if item.startswith("beam.layers=")))
    assert result["treatment"] == treatment and result["layers"] == layers
    assert result["elements"] == 6                          # the user's own --set wins
    unknown = ancf("run", str(scene), "--recommended", "no-such-quantity")
    assert unknown.returncode == 2 and unknown.stderr.count("\n") == 1 and "no quantity" in unknown.stderr
