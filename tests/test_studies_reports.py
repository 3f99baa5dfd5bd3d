"""The report helpers of the verification studies (no solver runs).

The scene variant of the 3D picture must stay the cantilever scene; the
reference, time-series and Pareto helpers must compute what their tables
claim; and every declared study must expand (every case resolves) and name
a report function that exists.
"""
from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from scene import load_scene
from studies.runner.definition import list_names, load_study, resolve_alias
from studies.runner.plan import expand
from studies.reports.plots import pareto_front
from studies.reports.reference import Reference
from studies.reports.reporting import Table, percent
from studies.runner.execution import report_function
from studies.reports.series import Run, difference

ROOT = Path(__file__).resolve().parent.parent

SCENES = Path(__file__).resolve().parents[1] / "studies" / "scenes"


def test_the_surface_scene_is_the_cantilever_scene_with_lines():
    plain = load_scene(SCENES / "cantilever.toml")
    surface = load_scene(SCENES / "cantilever_surface.toml")
    assert len(surface["lines"]) == 8 and not plain["lines"]
    assert {line["quantity"] for line in surface["lines"]} == {"displacement"}
    for scene in (plain, surface):
        scene["lines"] = []
        scene["scene"] = {}
    assert surface == plain


@pytest.mark.parametrize("name", [n for n in list_names() if n != "main"])
def test_every_study_expands_and_has_its_report(name):
    study = load_study(name)
    assert expand(study) or not study.sweeps          # a report-only study has no cases of its own
    assert study.report and callable(report_function(study.report))


def test_main_runs_every_study_but_the_solid_reference_and_cost_after_its_sources():
    names = resolve_alias("main")
    assert set(names) == {n for n in list_names() if n not in ("main", "reference")}
    assert names.index("cantilever") < names.index("cost") and names.index("convergence") < names.index("cost")
    assert names.index("rubber") < names.index("whip")      # its unseeded twins
    assert names[-1] == "recommendations"                   # it reads every other study's records
    assert names[-2] == "held_out"                          # whose picks' runs the answer's column reads


def test_reference_error_is_the_relative_distance_in_the_plane():
    ref = Reference((-0.8, -0.6), (0.003, 0.004), "test")
    assert ref.norm == pytest.approx(1.0)
    assert ref.error((-0.8, -0.6)) == 0.0
    assert ref.error((-0.83, -0.64)) == pytest.approx(5.0)
    assert ref.relative_uncertainty == pytest.approx(0.5)
    assert percent(-0.81, -0.8) == pytest.approx(-1.25) and percent(None, 1.0) is None


def test_pareto_front_keeps_what_nothing_beats_in_time_and_error():
    points = [(1.0, 10.0), (2.0, 5.0), (3.0, 7.0), (4.0, 1.0), (0.5, 50.0), (5.0, 1.0)]
    assert sorted(pareto_front(points)) == [0, 1, 3, 4]


def test_time_series_difference_on_the_common_span():
    t = np.linspace(0.0, 1.0, 11)
    a = Run("a", {"time_series": {"t": t.tolist(), "y": np.sin(t).tolist()}}, "test")
    b = Run("b", {"time_series": {"t": t[:6].tolist(), "y": (np.sin(t[:6]) + 0.1).tolist()}}, "test")
    d = difference(a, b, "y")
    assert d["span"] == (0.0, 0.5)
    assert d["max"] == pytest.approx(0.1) and d["rms"] == pytest.approx(0.1)


def reference_records(root: Path, results: dict) -> None:
    """Records of the study ``reference`` under ``root``: case name -> (status, result)."""
    from scene.files import write_json_atomic
    from studies.runner import solvers
    from studies.runner.execution import make_record
    from studies.runner.store import Store
    cases = {c.name: c for c in expand(load_study("reference"))}
    store = Store(root, "reference")
    store.prepare()
    code = solvers.fingerprint(solvers.all_sources(solvers.get("reference_fem")))
    for name, (status, result) in results.items():
        envelope = {"status": status, "reason": "" if status == "converged" else "stopped", "result": result,
                    "code": code, "wall_time_s": 1.0}
        write_json_atomic(store.path(cases[name].case_id), make_record(cases[name], envelope, {}))


def _dynamic(divisions, step, offset, end=1.0, min_j=None):
    t = np.linspace(0.0, end, int(round(end / 0.1)) + 1)
    tip = [[offset * s, -offset * s, 0.0] for s in t]
    series = {"t": t.tolist(), "tip_displacement": tip, **({"min_J": min_j} if min_j else {})}
    result = {"material": "neo-hookean", "element": "q2-q1", "divisions": divisions, "dofs": 100 * divisions[0],
              "converged": end == 1.0, "time_series": series, "wall_time_s": 1.0, "tip_displacement": tip[-1],
              "statistics": {"steps": 10, "rejected_steps": 0, "newton_iterations": 20, "max_step": step}}
    return ("converged" if end == 1.0 else "not-converged"), result


def test_solid_runs_finest_first_and_their_convergence_table(tmp_path):
    from studies.reports.reference import reference_study
    from studies.reports.series import solid_table, stored_solid_runs
    reference_records(tmp_path, {
        "pendulum/run=NH 20x2x2 2ms line": _dynamic([20, 2, 2], 2e-3, 0.0),
        "pendulum/run=NH 40x2x2 2ms line": _dynamic([40, 2, 2], 2e-3, 0.002, min_j=[1.0, 0.9, 0.95]),
        "pendulum/run=NH 20x2x2 1ms line": _dynamic([20, 2, 2], 1e-3, 0.001, end=0.5),
        "pendulum/run=NH 20x2x2 2ms point": _dynamic([20, 2, 2], 0.0020000000000000009, 0.002),  # = 2 ms
        "pendulum/run=MR 20x2x2 2ms line": _dynamic([20, 2, 2], 2e-3, 0.005),      # another material
    })
    reference_study.cache_clear()
    runs = stored_solid_runs("pendulum", "neo-hookean", tmp_path)
    # complete runs first, then the finest mesh, the smallest step, the declaration order
    assert [r.label.split("run=NH ")[1].split(")")[0] for r in runs] == [
        "40x2x2 2ms line", "20x2x2 2ms line", "20x2x2 2ms point", "20x2x2 1ms line"]
    assert "stopped at t = 0.50 s" in runs[-1].label and "stopped" not in runs[0].label
    table = solid_table(runs, (0.2,), "T")
    first, second, _, fourth = table.rows
    differences = slice(-5, -3)     # before the three out-of-plane cells
    assert first[differences] == ["reference", "reference"] and first[7] == 0.9   # min det F over the run
    # tip offsets 2 mm/s (40x2x2), 0 (20x2x2 line), 1 mm/s (stopped): at 0.2 s, and over the common span
    assert second[differences] == ["0.4, 0.4", "2.0, 2.0"] and second[7] is None
    assert fourth[differences] == ["0.2, 0.2", "0.5, 0.5"]
    assert first[-3:] == [0.0, 0.0, "no"]          # planar: max |Z| (mm), its time, no flag


def test_table_writes_markdown_and_csv(tmp_path):
    table = Table(["a", "b"], title="T")
    table.add(["x", 1.23456789])
    table.add(["y", None])
    md, csv = table.write(tmp_path / "t", notes=["note"], footer=["foot"])
    text = md.read_text()
    assert "| x | 1.2346 |" in text and "| y | - |" in text and text.rstrip().endswith("foot")
    assert csv.read_text().splitlines() == ["a,b", "x,1.23456789", "y,"]


def test_stored_solid_runs_carry_their_mesh_grading_and_sequence(tmp_path):
    from studies.reports.reference import reference_study, stored_runs, stored_twin
    run = {"dofs": 3900, "converged": True, "tip_displacement": [-0.82895, -0.94099, 0.0],
           "newton_iterations": 62, "wall_time_s": 32.5}
    reference_records(tmp_path, {
        "graded/material=NH/element=q2-q1/mesh=24x2x2": ("converged", run),
        "uniform/material=NH/element=q2-q1/mesh=24x2x2": ("not-converged", {**run, "converged": False}),
    })
    reference_study.cache_clear()
    graded, uniform = sorted(stored_runs("neo-hookean", tmp_path), key=lambda r: r["sequence"])
    assert graded["mesh"] == "24x2x2 g1.1" and graded["sequence"] == "graded" and graded["tip"] == (-0.82895, -0.94099)
    assert uniform["sequence"] == "uniform" and not uniform["converged"] and uniform["tip"] is None
    assert stored_runs("mooney-rivlin", tmp_path) == []
    scene = load_scene(SCENES / "cantilever.toml", ["reference.divisions=[24,2,2]", "reference.grading=1.1"])
    assert stored_twin(scene, tmp_path)["case_id"] == graded["case_id"]


def test_a_missing_reference_is_none_and_a_corrupt_one_is_a_one_line_error(tmp_path):
    from studies.runner.definition import StudyError
    from studies.reports.reference import from_file
    assert from_file("neo-hookean", tmp_path / "absent.json") is None
    bad = tmp_path / "converged.json"
    bad.write_text('{"materials": {"neo-hookean": {"dx": {"value": "x"}}}}')
    with pytest.raises(StudyError, match="converged.json") as err:
        from_file("neo-hookean", bad)
    assert "\n" not in str(err.value)


def bad_input_report(results):
    from studies.runner.definition import StudyError
    raise StudyError("results/reference/x.json: unreadable (JSONDecodeError: torn)")


def test_a_report_that_meets_bad_input_fails_in_one_line(tmp_path):
    from test_study_runner import fake_study, run, write_study
    write_study(tmp_path / "defs", "bad", fake_study({"ok": ""}, head='report = "test_studies_reports:bad_input_report"'))
    outcome, text = run(tmp_path / "defs", "bad", tmp_path / "results")
    assert outcome.report_failed and outcome.exit_status == 1
    assert "Traceback" not in text
    (line,) = [l for l in text.splitlines() if "x.json" in l]
    assert line.startswith("warning: report test_studies_reports:bad_input_report failed: results/reference/x.json")


def test_beam_theory_torsion_constant_and_frequencies_match_the_handbook():
    from studies.reports.beam_theory import BETA_L, frequencies, torsion_constant
    # J_t = k a b^3 with k = 0.1406, 0.2287, 0.2633 for a/b = 1, 2, 3 (Timoshenko & Goodier, table 8)
    for ratio, k in ((1, 0.1406), (2, 0.2287), (3, 0.2633)):
        assert torsion_constant(ratio * 0.01, 0.01) / (ratio * 0.01 * 0.01**3) == pytest.approx(k, abs=2e-4)
    assert all(abs(np.cos(b) * np.cosh(b) + 1) < 1e-6 * np.cosh(b) for b in BETA_L)
    scene = load_scene(SCENES / "cantilever.toml")
    f = frequencies(scene)
    g = 2e6
    e = 9 * 1e9 * g / (3e9 + g)
    assert f["in-plane bending"] == pytest.approx(1.87510407**2 / (2 * np.pi) * np.sqrt(e * 0.04**2 / 12 / 7200))
    assert f["in-plane bending"] == f["out-of-plane bending"]          # the square section
    assert f["axial"] == pytest.approx(np.sqrt(e / 7200) / 4)


def test_a_run_that_leaves_the_plane_by_more_than_a_millimetre_is_flagged():
    from studies.reports.series import out_of_plane, plane_columns
    t = np.linspace(0.0, 1.0, 11)
    tip = [[0.0, -s, 1e-3 * np.exp(5 * (s - 1))] for s in t]       # |Z| reaches 1 mm at t = 1 s only
    run = Run("r", {"time_series": {"t": t.tolist(), "tip_displacement": tip}}, "test")
    assert out_of_plane(run) == pytest.approx((1e-3, 1.0))
    assert plane_columns(run)[2] == "no"                           # not more than 1 mm
    tip[-1][2] = -1.5e-3
    assert plane_columns(run)[0] == pytest.approx(1.5) and plane_columns(run)[2].startswith("yes")


# -- what an ANCF case is (studies/reports/models.py) and the paper's claim (elements.py) ---------

class _Case:
    """What the name helpers read of a case: its solver and resolved scene."""

    def __init__(self, *overrides):
        self.solver, self.scene = "ancf", load_scene(SCENES / "cantilever.toml", list(overrides))


@pytest.mark.parametrize("overrides,name,element", [
    ((), "sri NoL 1", "24"),
    (("beam.layers=3", "locking.treatment=fbar-constant"), "fbar-constant NoL 3", "24"),
    (("beam.layers=3", "beam.continuity=surface-shear"), "sri NoL 3, surface-shear ties", "24"),
    (("beam.layers=3", "beam.layers_z=3"), "sri grid 3x3", "24"),
    (("beam.continuity=surface-shear",), "sri NoL 1", "24"),        # one layer has no ties
    (("beam.element=quadratic-section", "locking.treatment=fbar-linear"), "42: fbar-linear NoL 1", "42"),
    (("beam.element=warping-section",), "54: sri NoL 1", "54"),
    (("beam.element=cubic-section", "locking.treatment=fbar-linear"), "78: fbar-linear NoL 1", "78"),
])
def test_an_ancf_case_is_named_by_its_scene(overrides, name, element):
    from studies.reports import models, plots
    case = _Case("locking.treatment=sri", *overrides)
    assert models.describe(case) == name and models.element(case) == element
    style = models.style_of(case, marker=True)
    # a richer element has its own line and marker at any layer count; the others their layers'
    layers = case.scene["beam"]["layers"]
    looks = plots.RICHER_LOOKS.get(element, (plots.DASHES[layers], plots.MARKERS[layers]))
    assert (style["linestyle"], style["marker"]) == looks
    assert (style["linestyle"] == (0, (8, 2, 2, 2))) == (element == "42")


def test_the_claims_models_are_found_by_what_they_are():
    from studies.reports.elements import MODELS
    cases = {m.name: m for m in MODELS}
    quadratic = _Case("beam.element=quadratic-section", "locking.treatment=sri")
    layered = _Case("beam.layers=3", "locking.treatment=sri")
    tied = _Case("beam.layers=3", "locking.treatment=sri", "beam.continuity=surface-shear")
    assert [m.name for m in MODELS if m.matches(quadratic)] == ["42: sri NoL 1"]
    for section, label in (("warping-section", "54"), ("cubic-section", "78")):
        for treatment in ("sri", "fbar-linear"):
            richer = _Case(f"beam.element={section}", f"locking.treatment={treatment}")
            assert [m.name for m in MODELS if m.matches(richer)] == [f"{label}: {treatment} NoL 1"]
    assert [m.name for m in MODELS if m.matches(layered)] == ["sri NoL 3"]
    assert [m.name for m in MODELS if m.matches(tied)] == ["sri NoL 3, surface-shear ties"]
    assert not cases["sri NoL 3"].matches(_Case("beam.layers=3", "locking.treatment=fbar-constant"))


def _perturbed_copy(folder: Path, seed: int = 1) -> Path:
    """results/ without figures and VTK, every float of every stored result moved by 1-4 ulps."""
    import random
    import shutil
    rng = random.Random(seed)

    def perturb(v):
        if isinstance(v, float) and v != 0.0 and math.isfinite(v):
            return v * (1.0 + rng.choice((-1, 1)) * rng.randint(1, 4) * 2.0 ** -52)
        if isinstance(v, list):
            return [perturb(x) for x in v]
        if isinstance(v, dict):
            return {k: perturb(x) for k, x in v.items()}
        return v
    copy = folder / "results"
    shutil.copytree(ROOT / "results", copy, ignore=shutil.ignore_patterns("*.png", "vtk", "step_logs"))
    for path in copy.glob("*/cases/*.json"):
        record = json.loads(path.read_text())
        if record.get("result") is not None:
            record["result"] = perturb(record["result"])
        path.write_text(json.dumps(record))
    return copy


@pytest.mark.parametrize("study", ["whip", "cost"])
def test_a_regeneration_from_records_moved_by_round_off_writes_the_same_bytes(tmp_path, study):
    """What another CPU does to the numbers a report derives (reductions, LAPACK, libm: the
    whip's fitted growth rates once differed in their 15th digit) must not reach its files:
    fits are rounded to what they mean and CSV numbers to CSV_DIGITS (studies/reports/reporting.py)."""
    copy = _perturbed_copy(tmp_path)
    done = subprocess.run([sys.executable, "-m", "studies", study, "--results", str(copy)], cwd=ROOT,
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr[-500:]
    written = sorted(p.name for p in (copy / study).iterdir() if p.is_file())
    assert written
    for name in written:
        assert (copy / study / name).read_bytes() == (ROOT / "results" / study / name).read_bytes(), name
