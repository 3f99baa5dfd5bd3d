"""Long runs lose nothing: a signal stops a run after its step, a checkpoint continues it, exactly.

docs/ancf.md "Long runs" is what these tests hold the code to:

* SIGINT / SIGTERM during a dynamic run of either solver: one line on stderr
  (no traceback), exit 130 / 143, the partial result marked interrupted, the
  checkpoint written; ``--resume`` then ends where the uninterrupted run ends
  (ANCF to the bit, both integrators; the solid to the bit on one machine,
  and at least to its Newton tolerance);
* a checkpoint write killed half-way leaves the previous one, which resumes;
* a checkpoint of another scene or code is refused in one line;
* inputs a run cannot finish are refused before it starts;
* the code fingerprint ignores docstrings and comments, not code.

The runs are real processes signalled at a random moment after their first
checkpoint (so that they are stepping, not compiling).
"""
from __future__ import annotations

import json
import os
import random
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest

from scene import checkpoint, code, interruption
from scene.progress import _Forecast, _Silent
from studies.runner import solvers

REPO = Path(__file__).resolve().parent.parent
PENDULUM = str(REPO / "studies/scenes/pendulum.toml")
RUBBER = str(REPO / "studies/scenes/rubber_cantilever.toml")
ENV = {**os.environ, "OMPI_ALLOW_RUN_AS_ROOT": "1", "OMPI_ALLOW_RUN_AS_ROOT_CONFIRM": "1"}

# about 2-4 s of stepping each, checkpointed every 0.1 s of wall time
GA = [PENDULUM, "--set", "beam.elements=8", "--set", "analysis.integrator=generalized-alpha",
      "--set", "analysis.adaptive=false", "--set", "analysis.time_step=2e-4", "--set", "analysis.end_time=0.4",
      "--set", "analysis.checkpoint_every=0.1"]
RADAU = [PENDULUM, "--set", "beam.layers=3", "--set", "beam.elements=16", "--set", "analysis.end_time=0.4",
         "--set", "analysis.checkpoint_every=0.1"]
SOLID = [RUBBER, "--set", "reference.divisions=[10,1,1]", "--set", "analysis.end_time=0.4",
         "--set", "analysis.checkpoint_every=0.2"]


def command(solver: str, args: list, folder: Path, *extra) -> list:
    return [sys.executable, "-m", solver, "run", *args, "--set", f"output.directory={folder}", "--json", *extra]


def result_file(folder: Path, solver: str) -> dict:
    name = "pendulum.json" if solver == "ancf" else "rubber_cantilever.reference.json"
    return json.loads((folder / name).read_text())


def interrupted_run(solver: str, args: list, folder: Path, how: int, seed: int):
    """Start a run, signal it at a random moment after its first checkpoint; (status, stderr)."""
    process = subprocess.Popen(command(solver, args, folder), stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                               text=True, env=ENV)
    deadline = time.monotonic() + 120
    while not list(folder.glob("*.checkpoint.npz")) and process.poll() is None and time.monotonic() < deadline:
        time.sleep(0.02)
    time.sleep(random.Random(seed).uniform(0.0, 0.3))
    process.send_signal(how)
    out, err = process.communicate(timeout=120)
    return process.returncode, out, err


@pytest.mark.parametrize("solver, args, how", [
    ("ancf", GA, signal.SIGINT), ("ancf", RADAU, signal.SIGTERM), ("reference_fem", SOLID, signal.SIGINT)],
    ids=["ancf-generalized-alpha", "ancf-radau", "solid"])
def test_an_interrupted_and_resumed_run_ends_where_the_uninterrupted_one_ends(tmp_path, solver, args, how):
    seed = random.randrange(10**6)
    whole, part = tmp_path / "whole", tmp_path / "part"
    subprocess.run(command(solver, args, whole), capture_output=True, env=ENV, check=True)
    status, out, err = interrupted_run(solver, args, part, how, seed)
    assert status == 128 + how, (seed, err[-500:])
    last = err.strip().splitlines()[-1]
    assert "Traceback" not in err and "interrupted by" in last and "--resume" in last, (seed, err[-500:])
    partial = json.loads(out)
    assert partial["status"] == "interrupted" and partial["converged"] is False
    reached = partial["interrupted_at"]
    assert 0 < reached < 0.4 * (1 - 1e-9)
    assert partial["time_series"]["t"][-1] <= reached + 1e-12       # the series it has, up to the stop
    assert result_file(part, solver)["status"] == "interrupted"

    done = subprocess.run(command(solver, args, part, "--resume", str(part)), capture_output=True, text=True,
                          env=ENV)
    assert done.returncode == 0, done.stderr[-500:]
    a, b = result_file(whole, solver), result_file(part, solver)
    assert b["resumed_from"]["time"] == pytest.approx(reached)
    assert a["time_series"]["t"] == b["time_series"]["t"]
    if solver == "ancf":                 # to the bit: the same steps, the same factorizations
        assert a["time_series"] == b["time_series"]
        assert (a["steps"], a["newton_iterations"], a["factorizations"]) == \
               (b["steps"], b["newton_iterations"], b["factorizations"])
    else:                                # the solid: its Newton tolerance at least (bitwise here)
        tip_a, tip_b = (np.array(r["time_series"]["tip_displacement"]) for r in (a, b))
        assert np.max(np.abs(tip_a - tip_b)) <= 1e-9 * np.max(np.abs(tip_a))
        assert a["statistics"]["steps"] == b["statistics"]["steps"]
    assert b["wall_time_s"] > b["timings"]["before_resume_s"] > 0
    assert not list(part.glob("*.checkpoint.npz"))      # a finished run leaves none


KILL_AT_THIRD_WRITE = textwrap.dedent("""
    import os, signal, sys
    import scene.files as files
    real, writes = files.os.replace, []
    def replace(source, target):
        if str(target).endswith(".checkpoint.npz"):
            writes.append(target)
            if len(writes) == 3:          # the third write dies after its data, before its rename
                os.kill(os.getpid(), signal.SIGKILL)
        return real(source, target)
    files.os.replace = replace
    from ancf.cli import main
    sys.exit(main(sys.argv[1:]))
""")


def test_a_checkpoint_write_killed_half_way_leaves_the_previous_one_to_resume_from(tmp_path):
    whole, part = tmp_path / "whole", tmp_path / "part"
    subprocess.run(command("ancf", GA, whole), capture_output=True, env=ENV, check=True)
    killed = subprocess.run([sys.executable, "-c", KILL_AT_THIRD_WRITE, *command("ancf", GA, part)[3:]],
                            capture_output=True, text=True, env=ENV)
    assert killed.returncode == -signal.SIGKILL
    assert list(part.glob(".*.tmp"))                    # the torn write is a temporary file only
    state, header = checkpoint.decode((part / "pendulum.ancf.checkpoint.npz").read_bytes())
    assert 0 < header["time"] < 0.4                     # the second checkpoint, whole
    done = subprocess.run(command("ancf", GA, part, "--resume", str(part)), capture_output=True, text=True,
                          env=ENV)
    assert done.returncode == 0, done.stderr[-500:]
    assert result_file(whole, "ancf")["time_series"] == result_file(part, "ancf")["time_series"]


def test_a_checkpoint_of_another_scene_or_code_is_refused_in_one_line(tmp_path):
    status, _, _ = interrupted_run("ancf", GA, tmp_path, signal.SIGTERM, 0)
    assert status == 143
    other = subprocess.run(command("ancf", GA, tmp_path, "--resume", str(tmp_path), "--set", "beam.elements=9"),
                           capture_output=True, text=True, env=ENV)
    assert other.returncode == 2 and other.stderr.count("\n") == 1
    assert "--resume: pendulum.ancf.checkpoint.npz is of another scene" in other.stderr
    path = tmp_path / "pendulum.ancf.checkpoint.npz"
    state, header = checkpoint.decode(path.read_bytes())
    identity = {key: header[key] for key in ("solver", "scene", "code")}
    checkpoint.read(path, identity)                     # its own identity: accepted
    with pytest.raises(checkpoint.CheckpointError, match="of another code version"):
        checkpoint.read(path, {**identity, "code": "0123456789abcdef"})
    missing = subprocess.run(command("ancf", GA, tmp_path / "none", "--resume", str(tmp_path / "none")),
                             capture_output=True, text=True, env=ENV)
    assert missing.returncode == 2 and "no checkpoint pendulum.ancf.checkpoint.npz" in missing.stderr


def test_checkpoint_states_come_back_exactly():
    state = {"t": 0.1 + 0.2, "h": np.inf, "flag": True, "none": None, "q": np.linspace(0, 1, 7),
             "nested": {"Z": np.arange(12.0).reshape(3, 2, 2), "counts": {"a": 3}, "empty": {}},
             "scalar": np.float64(1.0) / 3}
    back, header = checkpoint.decode(checkpoint.encode(state, {"format": 1, "solver": "x"}))
    assert header == {"format": 1, "solver": "x"}
    assert back["t"] == state["t"] and back["h"] == np.inf and back["flag"] is True and back["none"] is None
    assert np.array_equal(back["q"], state["q"]) and np.array_equal(back["nested"]["Z"], state["nested"]["Z"])
    assert back["nested"]["counts"] == {"a": 3} and back["nested"]["empty"] == {}
    assert back["scalar"] == 1.0 / 3


@pytest.mark.parametrize("overrides, says", [
    (["analysis.end_time=1e9", "analysis.output_step=1e-9"],
     "analysis.output_step: end_time 1e+09 s / output_step 1e-09 s is 1e+18 output states; at most 1e+07"),
    (["quadrature.cross=1"], "quadrature.cross: 1 point(s) leave zero-energy modes"),
    (["quadrature.axial=2"], "quadrature.axial: 2 point(s) leave zero-energy modes"),
    (["beam.element=warping-section", "quadrature.cross=2"],
     "quadrature.cross: 2 point(s) leave zero-energy modes (a rank-deficient element); at least 3"),
], ids=["samples", "cross", "axial", "cross of the warping section"])
def test_runs_that_cannot_finish_are_refused_before_they_start(overrides, says):
    sets = [item for override in overrides for item in ("--set", override)]
    done = subprocess.run([sys.executable, "-m", "ancf", "run", PENDULUM, *sets], capture_output=True, text=True,
                          env=ENV, timeout=60)
    assert done.returncode == 2 and done.stderr.count("\n") == 1 and says in done.stderr, done.stderr


def test_the_solid_refuses_a_time_series_it_cannot_hold_in_one_line():
    done = subprocess.run([sys.executable, "-m", "reference_fem", "run", RUBBER, "--set", "analysis.end_time=1e9",
                           "--set", "analysis.output_step=1e-9"], capture_output=True, text=True, env=ENV, timeout=120)
    assert done.returncode == 2 and done.stderr.count("\n") == 1 and "1e+18 output states" in done.stderr


def free_spectrum_zeros(element: str, axial: int, cross: int) -> int:
    """Zero eigenvalues of the unloaded free two-element beam's tangent (relative to its largest)."""
    import scipy.linalg as la
    from ancf.model import build_model
    from scene import load_scene
    s = load_scene(REPO / "studies/scenes/cantilever.toml", [
        f"beam.element={element}", "beam.elements=2", "supports.clamp=false", "analysis.type=modal",
        "locking.treatment=full",
        f"quadrature.axial={axial}", f"quadrature.cross={cross}"])
    model = build_model(s, dynamic=True)
    _, _, K = model.elastic.evaluate(np.zeros(model.beam.n_coordinates))
    values = la.eigh(K.toarray(), model.mass.toarray(), eigvals_only=True)
    return int(np.sum(np.abs(values / values[-1]) < 1e-12))


@pytest.mark.parametrize("element", ["linear-section", "quadratic-section", "warping-section", "cubic-section"])
def test_the_smallest_rule_is_the_smallest_with_only_rigid_zero_modes(element):
    from ancf.element.quadrature import SMALLEST_RULE
    from ancf.element.shape import ELEMENTS
    axial, cross = SMALLEST_RULE["axial"], ELEMENTS[element].smallest_cross
    assert cross >= SMALLEST_RULE["cross"]
    assert free_spectrum_zeros(element, axial, cross) == 6
    assert free_spectrum_zeros(element, axial - 1, cross) > 6
    assert free_spectrum_zeros(element, axial, cross - 1) > 6


def test_a_long_run_says_once_how_long_it_will_take_also_without_a_terminal(capsys):
    forecast = _Forecast(_Silent(), total=1.0, description="ancf dynamics", after=0.0, long=1.0)
    forecast.start -= 10.0                               # 10 s for the first 1 % of the run
    for n in range(1, 4):
        forecast.update_to(0.01 * n / 3)
    line = capsys.readouterr().err.strip()
    assert line.count("\n") == 0 and "about 300 steps and 50 min to t = 1 s" in line
    quick = _Forecast(_Silent(), total=1.0, description="x", after=0.0, long=1e9)
    quick.update_to(0.5)
    assert capsys.readouterr().err == ""


def test_a_second_signal_ends_the_process_at_once():
    script = textwrap.dedent("""
        import os, signal, time
        from scene import interruption
        with interruption.catching("demo"):
            interruption.listen()
            os.kill(os.getpid(), signal.SIGTERM)
            assert interruption.requested() == signal.SIGTERM
            os.kill(os.getpid(), signal.SIGTERM)
            time.sleep(5)
    """)
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=30)
    assert done.returncode == 143 and done.stderr == "demo: SIGTERM again: stopped at once\n"


def test_without_handlers_a_request_still_stops_a_run_in_process():
    from ancf.run import run_scene
    from scene import load_scene
    interruption.request(signal.SIGINT)
    try:
        result = run_scene(load_scene(PENDULUM, ["beam.elements=4", "analysis.end_time=0.3"]))
    finally:
        interruption.reset()
    assert result["status"] == "interrupted" and result["signal"] == "SIGINT"
    assert len(result["time_series"]["t"]) >= 1 and result["interrupted_at"] < 0.3


# -- the code fingerprint -----------------------------------------------------

MODULE = '''"""A module."""
# a comment
LIMIT = 3


def f(x=1):
    """What f does."""
    return x + LIMIT
'''


@pytest.mark.parametrize("edit, changes", [
    (("What f does.", "What f does, better said."), False),
    (("# a comment", "# another comment"), False),
    (('"""A module."""', '"""A module.\n\nWith more words."""'), False),
    (("LIMIT = 3", "LIMIT = 4"), True),
    (("def f(x=1)", "def f(x=2)"), True),
    (("return x + LIMIT", "return x - LIMIT"), True),
], ids=["docstring", "comment", "module docstring", "constant", "default", "operator"])
def test_the_code_hash_ignores_docstrings_and_comments_not_code(tmp_path, edit, changes):
    path = tmp_path / "m.py"
    path.write_text(MODULE)
    before = code.source_hash(path)
    path.write_text(MODULE.replace(*edit))
    assert (code.source_hash(path) != before) is changes


def test_a_record_goes_stale_by_code_not_by_docstrings(tmp_path, monkeypatch):
    package = tmp_path / "demo_solver"
    package.mkdir()
    (package / "__init__.py").write_text("")
    (package / "core.py").write_text(MODULE)
    monkeypatch.syspath_prepend(str(tmp_path))
    solver = solvers.Solver("demo", "demo_solver.core:f", ("demo_solver",))
    stored = solvers.fingerprint(solvers.all_sources(solver))
    (package / "core.py").write_text(MODULE.replace("What f does.", "What f does (edited)."))
    assert solvers.changed_files(solver, stored) == []
    (package / "core.py").write_text(MODULE.replace("LIMIT = 3", "LIMIT = 5"))
    assert solvers.changed_files(solver, stored) == ["demo_solver/core.py"]
    # a record of the byte scheme (no "scheme") is judged by bytes
    old = {"files": {name: code.byte_hash(p) for name, p in solvers.all_sources(solver).items()}}
    assert solvers.changed_files(solver, old) == []
    (package / "core.py").write_text(MODULE.replace("LIMIT = 3", "LIMIT = 5") + "# a comment\n")
    assert solvers.changed_files(solver, old) == ["demo_solver/core.py"]


# -- the study runner -----------------------------------------------------------

LONG_STUDY = """
description = "a long ANCF case that hits its timeout"
scene = "pendulum.toml"
solver = "ancf"
outputs = ["tip_displacement.0"]

[set]
"beam.elements" = 8
"analysis.integrator" = "generalized-alpha"
"analysis.adaptive" = false
"analysis.time_step" = 5e-5
"analysis.end_time" = 0.6
"analysis.checkpoint_every" = 0.2

[[sweep]]
name = "s"
timeout_s = {timeout}
[sweep.axes]
model = [{{ label = "fbar-constant", "locking.treatment" = "fbar-constant" }}]
"""


def test_the_runner_resumes_a_case_that_hit_its_timeout_from_its_checkpoint(tmp_path):
    from studies.runner.definition import load_study
    from studies.runner.execution import Options, run_study
    import io
    defs, results = tmp_path / "defs", tmp_path / "results"
    defs.mkdir()
    (defs / "long.toml").write_text(LONG_STUDY.format(timeout=6))
    run_study(load_study("long", defs), Options(results=results, jobs=1, allow_dirty=True), out=io.StringIO())
    (record,) = [json.loads(p.read_text()) for p in (results / "long/cases").glob("*.json")]
    assert record["status"] == "timeout", record["reason"]
    assert "interrupted by SIGTERM" in record["reason"] and "its checkpoint is kept" in record["reason"]
    (kept,) = (results / "long/checkpoints").glob("*/*.checkpoint.npz")
    _, header = checkpoint.decode(kept.read_bytes())

    (defs / "long.toml").write_text(LONG_STUDY.format(timeout=600))   # launching, not the case's identity
    out = io.StringIO()
    run_study(load_study("long", defs), Options(results=results, jobs=1, allow_dirty=True, dry_run=True), out=out)
    assert "resumes from its checkpoint" in out.getvalue()
    run_study(load_study("long", defs), Options(results=results, jobs=1, allow_dirty=True), out=io.StringIO())
    (record,) = [json.loads(p.read_text()) for p in (results / "long/cases").glob("*.json")]
    assert record["status"] == "converged"
    assert record["provenance"]["resumed_from"]["time"] == header["time"]
    assert not (results / "long/checkpoints").exists() or not any((results / "long/checkpoints").iterdir())

    sets = ["beam.elements=8", "analysis.integrator=generalized-alpha", "analysis.adaptive=false",
            "analysis.time_step=5e-5", "analysis.end_time=0.6", "locking.treatment=fbar-constant"]
    from studies.runner.launch import clean_environment      # one BLAS thread, as the cases have
    whole = subprocess.run([sys.executable, "-m", "ancf", "run", PENDULUM, "--json", *(f"--set={s}" for s in sets)],
                           capture_output=True, text=True, env=clean_environment(ENV), check=True)
    assert json.loads(whole.stdout)["time_series"] == record["result"]["time_series"]


def _copy_of_the_repository(folder: Path, study: str) -> Path:
    """The tracked code, scenes and definitions, and one study's records, in ``folder``."""
    files = subprocess.run(["git", "ls-files", "ancf", "scene", "studies", "pyproject.toml"], cwd=REPO,
                           capture_output=True, text=True, check=True).stdout.split()
    files += [str(p.relative_to(REPO)) for p in (REPO / "results" / study / "cases").glob("*.json")]
    for name in files:
        target = folder / name
        target.parent.mkdir(parents=True, exist_ok=True)
        target.write_bytes((REPO / name).read_bytes())
    return folder


def test_a_docstring_edit_reruns_no_case_and_a_changed_literal_reruns_them_all(tmp_path):
    """The stored cantilever records against a copy of the code in which a module that
    every ANCF case loads is edited: its docstring, then a literal."""
    copy = _copy_of_the_repository(tmp_path / "repo", "cantilever")
    module = copy / "ancf" / "run" / "report.py"
    text = module.read_text()

    def dry_run_lines() -> list[str]:
        env = {**ENV, "PYTHONPATH": str(copy)}
        done = subprocess.run([sys.executable, "-m", "studies", "cantilever", "--dry-run", "--results",
                               str(copy / "results")], cwd=copy, capture_output=True, text=True, env=env)
        assert done.returncode == 0, done.stderr[-500:]
        return done.stdout.splitlines()

    def dry_run() -> str:
        return dry_run_lines()[0]

    assert " 0 to run" in dry_run()
    module.write_text(text.replace('"""The header, wall time, provenance and resolved scene around ``result``',
                                   '"""The header, the wall time, the provenance and the resolved scene around ``result``'))
    assert " 0 to run" in dry_run()
    module.write_text(text.replace("not finite, reported as null", "not finite, reported as None"))
    lines = dry_run_lines()
    rerun = [line for line in lines[1:] if line.split()[0] == "run"]
    assert rerun and all("code changed: ancf/run/report.py" in line for line in rerun)
    assert len(rerun) == sum(1 for line in lines[1:] if "reference" not in line.split()[2]), lines[:3]


def test_a_process_that_only_sends_its_part_counts_the_interval_from_the_write(tmp_path):
    """On the solid's MPI ranks other than 0 the state is None (rank 0 writes the gathered file);
    they must not find a checkpoint due at every later step."""
    calls = []
    run = checkpoint.LongRun(checkpoint.Checkpoints(tmp_path / "x.npz", 0.05, {"solver": "x"}))
    run.checkpoints.last -= 1.0                          # the first one is due
    for t in range(5):
        run.after_step(float(t), lambda: calls.append(1))
    assert len(calls) == 1 and not (tmp_path / "x.npz").exists()


def test_a_signal_ends_the_solids_convergence_sequence_after_its_step(monkeypatch, capsys, tmp_path):
    """``reference-fem converge``: the level that is running stops after its load step, the
    sequence stops there, the table of the levels so far is printed and written, exit 130."""
    from reference_fem import cli
    after_step, levels = checkpoint.LongRun.after_step, []

    def second_level(self, t, state):
        if levels and t < levels[-1]:            # the load factor starts again: the second level
            interruption.request(signal.SIGINT)
        levels.append(t)
        return after_step(self, t, state)
    monkeypatch.setattr(checkpoint.LongRun, "after_step", second_level)
    table = tmp_path / "levels.json"
    status = cli.main(["converge", str(REPO / "studies/scenes/cantilever.toml"), "--set", "reference.divisions=[2,1,1]",
                       "--set", "reference.load_steps=4", "--levels", "3", "--refine", "x", "--output", str(table)])
    interruption.reset()
    err = capsys.readouterr().err.strip().splitlines()
    assert status == 130 and err[-1].startswith("reference-fem: interrupted by SIGINT in level 1; 1 level(s) finished")
    written = json.loads(table.read_text())["levels"]
    assert [row["converged"] for row in written] == [True, False]
