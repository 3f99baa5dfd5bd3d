"""The study runner in process: expansion, case ids, the store, running, the report API.

The cases run the fake solver (studies/runner/fake_solver.py), told by words in
``scene.description`` to sleep, raise, crash or not converge; each call
leaves a marker file, so a test can count how often a case really ran.
The command line, SIGKILL and MPI are in test_study_runner_cli.py.
"""
from __future__ import annotations

import io
import json
import os
import shutil
import tomllib
from pathlib import Path

import pytest

from scene import load_scene, resolve_scene
from studies.runner import plan, solvers
from studies.runner.definition import SCENES, StudyError, load_study
from studies.reports.results import CaseResult, Failure
from studies.runner.execution import Options, run_study
from scene.files import write_json_atomic
from studies.runner.store import Store
from studies.runner.worker import classify, scene_toml

NH = '{ label = "NH", "material.model" = "neo-hookean", "material.mu10" = 1e6 }'
MR = ('{ label = "MR", "material.model" = "mooney-rivlin", "material.mu10" = 0.8e6, '
      '"material.mu01" = 0.2e6 }')


def write_study(folder: Path, name: str, text: str) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / f"{name}.toml"
    path.write_text(text)
    return path


def fake_study(cases: dict[str, str], extra: str = "", head: str = "") -> str:
    """A study of the fake solver, sweep ``s``, one axis ``case`` whose labels carry fake-solver words."""
    bundles = ",\n    ".join(f'{{ label = "{label}", "scene.description" = "tag={label} {words}" }}'
                             for label, words in cases.items())
    return (f'description = "fake"\nscene = "cantilever.toml"\nsolver = "fake"\n{head}\n'
            f'outputs = ["tip_displacement.1", "dofs"]\n\n[[sweep]]\nname = "s"\n{extra}\n'
            f'[sweep.axes]\ncase = [\n    {bundles},\n]\n')


def calls(markers: Path, tag: str) -> int:
    return len(list(markers.glob(f"{tag}.*")))


@pytest.fixture
def markers(tmp_path, monkeypatch):
    folder = tmp_path / "markers"
    folder.mkdir()
    monkeypatch.setenv("STUDIES_FAKE_MARKERS", str(folder))
    return folder


def run(defs: Path, name: str, results: Path, **options):
    out = io.StringIO()
    outcome = run_study(load_study(name, defs), Options(results=results, jobs=2, **options), out=out)
    return outcome, out.getvalue()


# --------------------------------------------------------------------------
# Expansion and case ids

def test_axes_expand_to_bundles_products_exclusions_and_conditional_keys(tmp_path):
    write_study(tmp_path, "x", f'''
scene = "cantilever.toml"
solver = "fake"
[set]
beam.elements = 12
[[sweep]]
name = "ancf"
[sweep.axes]
material = [{NH}, {MR}]
layers = {{ "beam.layers" = [1, 2, 3] }}
[[sweep.exclude]]
material = "MR"
layers = [2]
[[sweep.when]]
match = {{ layers = 3 }}
set = {{ "beam.elements" = 16 }}
[[sweep]]
name = "reference"
solver = "reference_fem"
[sweep.axes]
mesh = {{ "reference.divisions" = [[20, 2, 2], [40, 4, 4]], label = ["coarse", "fine"] }}
''')
    cases = plan.expand(load_study("x", tmp_path))
    assert [c.name for c in cases] == [
        "ancf/material=NH/layers=1", "ancf/material=NH/layers=2", "ancf/material=NH/layers=3",
        "ancf/material=MR/layers=1", "ancf/material=MR/layers=3",
        "reference/mesh=coarse", "reference/mesh=fine"]
    by_name = {c.name: c for c in cases}
    mr3 = by_name["ancf/material=MR/layers=3"].scene
    assert mr3["material"]["model"] == "mooney-rivlin" and mr3["material"]["mu01"] == 0.2e6
    assert mr3["beam"]["layers"] == 3 and mr3["beam"]["elements"] == 16   # `when` applied
    assert by_name["ancf/material=NH/layers=2"].scene["beam"]["elements"] == 12
    assert by_name["reference/mesh=fine"].scene["reference"]["divisions"] == [40, 4, 4]
    assert by_name["reference/mesh=fine"].solver == "reference_fem"
    assert len({c.case_id for c in cases}) == len(cases)


def test_a_like_sweep_is_its_model_sweep_refined_and_nothing_else(tmp_path):
    write_study(tmp_path, "x", f'''
scene = "cantilever.toml"
solver = "fake"
[[sweep]]
name = "coarse"
timeout_s = 60
[sweep.set]
beam.elements = 12
"material.k" = 1e9
[sweep.axes]
material = [{NH}, {MR}]
layers = {{ "beam.layers" = [1, 3] }}
[[sweep.exclude]]
material = "MR"
layers = [3]
[[sweep]]
name = "fine"
like = "coarse"
set = {{ "beam.elements" = 24 }}
[[sweep]]
name = "fine-layers"
like = "fine"
axes = {{ layers = {{ "beam.layers" = [2, 3] }} }}
''')
    study = load_study("x", tmp_path)
    cases = {c.name: c for c in plan.expand(study)}
    coarse = {n.split("/", 1)[1]: c for n, c in cases.items() if n.startswith("coarse/")}
    fine = {n.split("/", 1)[1]: c for n, c in cases.items() if n.startswith("fine/")}
    assert list(fine) == list(coarse) == ["material=NH/layers=1", "material=NH/layers=3", "material=MR/layers=1"]
    for name, case in fine.items():        # the same scene but for the elements: dotted and nested keys merged
        other = coarse[name].scene
        assert case.scene["beam"]["elements"] == 24 and other["beam"]["elements"] == 12
        assert {**case.scene, "beam": {}} == {**other, "beam": {}}
        assert {k: v for k, v in case.scene["beam"].items() if k != "elements"} == \
            {k: v for k, v in other["beam"].items() if k != "elements"}
    assert [n for n in cases if n.startswith("fine-layers/")] == [       # its own axis, the exclusion kept
        "fine-layers/material=NH/layers=2", "fine-layers/material=NH/layers=3", "fine-layers/material=MR/layers=2"]
    assert cases["fine-layers/material=MR/layers=2"].scene["beam"]["elements"] == 24
    assert {s.name: s.launch for s in study.sweeps}["fine"] == {s.name: s.launch for s in study.sweeps}["coarse"]
    write_study(tmp_path, "y", '''
scene = "cantilever.toml"
solver = "fake"
[[sweep]]
name = "fine"
like = "coarse"
[[sweep]]
name = "coarse"
''')
    with pytest.raises(StudyError, match="sweep 'fine': like must name an earlier sweep .got 'coarse'; earlier: none"):
        load_study("y", tmp_path)


def test_same_inputs_give_the_same_id_whatever_the_spelling_or_key_order(tmp_path):
    write_study(tmp_path, "a", f'''
scene = "cantilever.toml"
solver = "fake"
[[sweep]]
name = "s"
set = {{ "beam.elements" = 12, "material.k" = 1e9 }}
axes = {{ material = [{NH}], layers = {{ "beam.layers" = [1, 2] }} }}
''')
    write_study(tmp_path, "b", '''
solver = "fake"
scene = "cantilever.toml"
[[sweep]]
name = "s"
[sweep.set]
material.k = 1000000000
beam.elements = 12.0
[sweep.axes]
material = [{ "material.mu10" = 1000000, label = "neo", "material.model" = "neo-hookean" }]
layers = { beam = { layers = [1, 2] } }
''')
    a = plan.expand(load_study("a", tmp_path))
    b = plan.expand(load_study("b", tmp_path))
    assert [c.case_id for c in a] == [c.case_id for c in b]             # labels are not identity
    assert [c.case_id for c in plan.expand(load_study("a", tmp_path))] == [c.case_id for c in a]
    scene = a[0].scene
    reordered = {k: dict(reversed(list(v.items()))) if isinstance(v, dict) else v
                 for k, v in reversed(list(scene.items()))}
    assert list(reordered) != list(scene)
    assert plan.case_id(reordered, "fake") == plan.case_id(scene, "fake")


# --------------------------------------------------------------------------
# The store and the worker's pieces

def test_atomic_write_leaves_the_old_record_or_the_new_one(tmp_path, monkeypatch):
    path = tmp_path / "abc.json"
    write_json_atomic(path, {"v": 1})
    write_json_atomic(path, {"v": 2})
    assert json.loads(path.read_text()) == {"v": 2}

    def crash(*_):
        raise OSError("disk gone")
    monkeypatch.setattr(os, "replace", crash)
    with pytest.raises(OSError):
        write_json_atomic(path, {"v": 3})
    monkeypatch.undo()
    with pytest.raises(ValueError):
        write_json_atomic(path, {"v": float("nan")})   # strict JSON: refused before writing
    assert json.loads(path.read_text()) == {"v": 2}
    assert sorted(p.name for p in tmp_path.iterdir()) == ["abc.json"]   # no temporaries left


def test_classify_never_passes_a_non_converged_or_non_finite_value():
    np = pytest.importorskip("numpy")
    ok = {"converged": True, "message": "", "tip_displacement": np.array([0.1, -0.2, 0.0])}
    assert classify(ok) == ("converged", "", {"converged": True, "message": "",
                                              "tip_displacement": [0.1, -0.2, 0.0]})
    status, reason, _ = classify({"converged": False, "message": "Newton diverged\nat step 3"})
    assert (status, reason) == ("not-converged", "Newton diverged at step 3")
    status, _, result = classify({"converged": np.bool_(True), "tip_displacement": [float("nan"), 0, 0]})
    assert status == "failed" and result["tip_displacement"][0] is None
    assert classify({"tip_displacement": [0, 0, 0]})[0] == "failed"
    assert classify([1, 2])[0] == "failed"


@pytest.mark.parametrize("scene", ["cantilever", "pendulum", "rubber_cantilever"])
def test_scene_written_for_a_solver_command_line_reads_back_identical(scene):
    resolved = load_scene(SCENES / f"{scene}.toml", ["material.terms.20=1e4", "material.model=mooney-rivlin",
                                                      "material.mu01=1e5"])
    assert resolve_scene(tomllib.loads(scene_toml(resolved))) == resolved


# --------------------------------------------------------------------------
# Running

@pytest.fixture(scope="module")
def mixed_sweep(tmp_path_factory):
    """A sweep in which most things go wrong, run once for the tests that read it."""
    tmp_path = tmp_path_factory.mktemp("mixed")
    defs, results, markers = tmp_path / "defs", tmp_path / "results", tmp_path / "markers"
    markers.mkdir()
    write_study(defs, "mixed", fake_study(
        {"ok": "chatter", "raise": "raise", "crash": "crash", "exit": "exit=3", "stall": "nonconverged",
         "nan": "nan", "slow": "sleep=0.3"}, head='report = "test_study_runner:capture_report"')
        + '\n[[sweep]]\nname = "limited"\ntimeout_s = 1\n[sweep.axes]\n'
          'case = [{ label = "hang", "scene.description" = "tag=hang hang" }]\n')
    with pytest.MonkeyPatch.context() as patch:
        patch.setenv("STUDIES_FAKE_MARKERS", str(markers))
        CAPTURED.clear()
        outcome, text = run(defs, "mixed", results)
    (reported,) = CAPTURED   # the report was called once, with the finished results
    return outcome, text, results, reported


CAPTURED = []


def capture_report(results):
    CAPTURED.append(results)
    path = results.output_dir / "captured.txt"
    path.write_text(",".join(c.name for c in results.converged()))
    return [path]


def test_failed_cases_are_recorded_with_their_reason_and_the_sweep_goes_on(mixed_sweep):
    outcome, text, results, _ = mixed_sweep
    records = {r["labels"]["case"]: r for r in outcome.ran}
    assert {k: r["status"] for k, r in records.items()} == {
        "ok": "converged", "slow": "converged", "raise": "failed", "crash": "crashed",
        "exit": "crashed", "stall": "not-converged", "nan": "failed", "hang": "timeout"}
    assert records["raise"]["reason"] == "RuntimeError: fake solver asked to raise"
    assert "RuntimeError" in records["raise"]["traceback"]
    assert "SIGKILL" in records["crash"]["reason"] and "status 3" in records["exit"]["reason"]
    assert records["stall"]["reason"] == "fake solver: Newton stalled at load factor 0.5"
    assert "NaN" in records["nan"]["reason"] and "within 1 s" in records["hang"]["reason"]
    stored, _ = Store(results, "mixed").records()
    assert {r["status"] for r in stored.values()} == {r["status"] for r in records.values()}
    assert len(stored) == 8 and outcome.exit_status == 1
    prov = records["ok"]["provenance"]
    assert prov["git"]["commit"] and prov["versions"]["python"] and prov["machine"]["hostname"]
    assert prov["wall_time_s"] > 0 and prov["finished"] and records["ok"]["code"]["files"]
    assert records["ok"]["scene"]["scene"]["description"] == "tag=ok chatter"
    for word in ("raise", "crash", "stall", "hang"):
        assert f"case={word}" in text   # the summary lists every case without a value


def test_report_functions_get_values_of_converged_cases_only(mixed_sweep):
    outcome, _, results, got = mixed_sweep
    assert [c.name for c in got.converged()] == ["s/case=ok", "s/case=slow"]
    assert all(isinstance(c, CaseResult) for c in got.converged())
    assert got.one("s", case="ok").value("tip_displacement.1") == pytest.approx(-0.01)
    assert got.one("s", case="stall") is None and got.converged(case="nan") == []
    failures = {f.labels["case"]: f for f in got.failures()}
    assert set(failures) == {"raise", "crash", "exit", "stall", "nan", "hang"}
    assert all(isinstance(f, Failure) and not hasattr(f, "result") for f in failures.values())
    assert failures["stall"].status == "not-converged" and failures["stall"].diagnostics["dofs"] > 0
    assert got.axes("s") == {"case": ["ok", "raise", "crash", "exit", "stall", "nan", "slow"]}
    assert got.missing() == []
    table = (results / "mixed" / "table.md").read_text()
    rows = [line for line in table.splitlines() if line.startswith("| ") and "case" not in line]
    assert [row.split("|")[1].strip() for row in rows] == ["ok", "slow"]
    assert "`s/case=stall`: not-converged" in table
    csv = (results / "mixed" / "table_s.csv").read_text().splitlines()
    assert csv[0] == "case,tip_displacement.1,dofs" and len(csv) == 3
    assert (results / "mixed" / "captured.txt").read_text() == "s/case=ok,s/case=slow"
    assert results / "mixed" / "captured.txt" in outcome.written


def test_finished_cases_are_not_run_again_but_crashes_are_retried(tmp_path, markers):
    defs, results = tmp_path / "defs", tmp_path / "results"
    write_study(defs, "c", fake_study({"a": "", "b": "nonconverged", "c": "raise", "d": "crash"}))
    first, _ = run(defs, "c", results)
    second, text = run(defs, "c", results)
    assert [calls(markers, t) for t in "abcd"] == [1, 1, 1, 2]
    assert len(second.cached) == 3 and [r["labels"]["case"] for r in second.ran] == ["d"]
    assert "3 cached" in text
    run(defs, "c", results, force=True, only=("*case=a",))
    assert [calls(markers, t) for t in "abcd"] == [2, 1, 1, 2]
    outcome, _ = run(defs, "c", results, dry_run=True)
    assert [calls(markers, t) for t in "abcd"] == [2, 1, 1, 2] and outcome.ran == []


def test_stale_records_are_kept_apart_until_pruned(tmp_path, markers):
    defs, results = tmp_path / "defs", tmp_path / "results"
    write_study(defs, "p", fake_study({"a": "", "b": ""}))
    run(defs, "p", results)
    write_study(defs, "p", fake_study({"a": "", "b": "sleep=0.01"}))   # b's scene changed
    outcome, text = run(defs, "p", results)
    assert len(outcome.stale) == 1 and "1 stale records" in text and "kept" in text
    assert len(list((results / "p" / "cases").glob("*.json"))) == 3
    assert calls(markers, "b") == 2 and calls(markers, "a") == 1
    table = (results / "p" / "table_s.csv").read_text().splitlines()
    assert len(table) == 3   # a and the new b, never the stale b
    outcome, _ = run(defs, "p", results, prune=True)
    assert len(list((results / "p" / "cases").glob("*.json"))) == 2 and outcome.pruned


def test_bad_input_is_refused_before_anything_is_written(tmp_path):
    defs, results = tmp_path / "defs", tmp_path / "results"
    write_study(defs, "good", fake_study({"a": ""}))
    write_study(defs, "bad", fake_study({"a": ""}).replace('"scene.description"',
                                                          '"beam.layerz" = 2, "scene.description"'))
    with pytest.raises(StudyError, match="beam.layerz: unknown key; allowed here: length"):
        run(defs, "bad", results)
    with pytest.raises(StudyError, match="--only nothing: no case matches"):
        run(defs, "good", results, only=("nothing",))
    assert not results.exists()


@pytest.mark.mpi
def test_a_case_can_run_its_solver_command_line_under_mpirun(tmp_path, markers, monkeypatch):
    if shutil.which("mpirun") is None:
        pytest.skip("mpirun is not installed")
    monkeypatch.setenv("OMPI_ALLOW_RUN_AS_ROOT", "1")
    monkeypatch.setenv("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1")
    defs, results = tmp_path / "defs", tmp_path / "results"
    write_study(defs, "m", fake_study(
        {"a": "", "b": "raise"},
        extra='mpi_processes = 2\nmpirun = ["mpirun", "--oversubscribe", "-n", "{n}"]'))
    outcome, _ = run(defs, "m", results)
    records = {r["labels"]["case"]: r for r in outcome.ran}
    assert records["a"]["status"] == "converged" and records["a"]["result"]["mpi_ranks"] == 2
    assert calls(markers, "a") == 2   # both ranks ran it
    assert records["b"]["status"] == "failed" and "exited with status" in records["b"]["reason"]
    assert records["a"]["provenance"]["launch"]["mpi_processes"] == 2
