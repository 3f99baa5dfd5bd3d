"""``ancf run``: the command line, its result files and their provenance (issues 2, 6)."""
import json
import subprocess
import sys
from pathlib import Path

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
    console = subprocess.run([str(Path(sys.executable).parent / "ancf"), "keys"], capture_output=True, text=True)
    assert console.returncode == 0 and "locking.treatment" in console.stdout.split()
