"""The report helpers of the verification studies (no solver runs).

The scene variant of the 3D picture must stay the cantilever scene; the
reference, time-series and Pareto helpers must compute what their tables
claim; and every declared study must expand (every case resolves) and name
a report function that exists.
"""
from __future__ import annotations

import json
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
    assert expand(study)
    assert study.report and callable(report_function(study.report))


def test_main_runs_every_study_and_cost_after_its_sources():
    names = resolve_alias("main")
    assert set(names) == {n for n in list_names() if n != "main"}
    assert names.index("cantilever") < names.index("cost") and names.index("convergence") < names.index("cost")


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


def _solid_run(folder, name, divisions, step, offset, end=1.0, min_j=None):
    t = np.linspace(0.0, end, int(round(end / 0.1)) + 1)
    tip = [[offset * s, -offset * s, 0.0] for s in t]
    series = {"t": t.tolist(), "tip_displacement": tip, **({"min_J": min_j} if min_j else {})}
    result = {"material": "neo-hookean", "element": "q2-q1", "divisions": divisions, "dofs": 100 * divisions[0],
              "converged": end == 1.0, "time_series": series, "wall_time_s": 1.0,
              "statistics": {"steps": 10, "rejected_steps": 0, "newton_iterations": 20, "max_step": step}}
    (folder / f"{name}.reference.json").write_text(json.dumps(result))


def test_solid_runs_finest_first_and_their_convergence_table(tmp_path):
    from studies.reports.series import solid_table, stored_solid_runs
    _solid_run(tmp_path, "beam_a", [30, 2, 2], 1e-3, 0.0)
    _solid_run(tmp_path, "beam_b", [60, 2, 2], 1e-3, 0.002, min_j=[1.0, 0.9, 0.95])
    _solid_run(tmp_path, "beam_c", [60, 2, 2], 5e-4, 0.001, end=0.5)
    _solid_run(tmp_path, "beam_d", [60, 2, 2], 0.0010000000000000009, 0.002)   # the same step as b
    _solid_run(tmp_path, "beam_e", [60, 4, 4], 1e-3, 0.003, end=0.5)          # finest, but stopped
    runs = stored_solid_runs("beam", "neo-hookean", tmp_path)
    # complete runs first, then the finest mesh, the smallest step, the file name
    assert [r.source.split("beam_")[1][0] for r in runs] == ["b", "d", "a", "e", "c"]
    assert "stopped at t = 0.50 s" in runs[-1].label and "stopped" not in runs[0].label
    table = solid_table(runs, (0.2,), "T")
    first, _, third, _, fifth = table.rows
    assert first[-2:] == ["reference", "reference"] and first[7] == 0.9   # min det F over the run
    # tip offsets 2 mm/s (b), 0 (a), 1 mm/s (c): at 0.2 s, and at the end of the common span (1 s, 0.5 s)
    assert third[-2:] == ["0.4, 0.4", "2.0, 2.0"] and third[7] is None
    assert fifth[-2:] == ["0.2, 0.2", "0.5, 0.5"]


def test_table_writes_markdown_and_csv(tmp_path):
    table = Table(["a", "b"], title="T")
    table.add(["x", 1.23456789])
    table.add(["y", None])
    md, csv = table.write(tmp_path / "t", notes=["note"], footer=["foot"])
    text = md.read_text()
    assert "| x | 1.2346 |" in text and "| y | - |" in text and text.rstrip().endswith("foot")
    assert csv.read_text().splitlines() == ["a,b", "x,1.23456789", "y,"]


def test_stored_solid_runs_carry_their_mesh_grading_and_sequence(tmp_path):
    from studies.reports.reference import stored_runs
    folder = tmp_path / "neo-hookean"
    folder.mkdir()
    run = {"element": "q2-q1", "divisions": [24, 2, 2], "quadrature_degree": 4, "dofs": 3900, "converged": True,
           "tip_displacement": [-0.82895, -0.94099, 0.0], "newton_iterations": 62, "wall_time_s": 32.5}
    (folder / "q2-q1_24x2x2_q4_g1.1000.json").write_text(json.dumps(run))
    (folder / "q2-q1_24x2x2_q4.json").write_text(json.dumps({**run, "converged": False}))
    graded, uniform = sorted(stored_runs("neo-hookean", tmp_path), key=lambda r: r["sequence"])
    assert graded["mesh"] == "24x2x2 g1.1" and graded["sequence"] == "graded" and graded["tip"] == (-0.82895, -0.94099)
    assert uniform["sequence"] == "uniform" and not uniform["converged"] and uniform["tip"] is None


def test_a_missing_reference_is_none_and_a_corrupt_one_is_a_one_line_error(tmp_path):
    from studies.runner.definition import StudyError
    from studies.reports.reference import from_file, stored_runs
    assert from_file("neo-hookean", tmp_path / "absent.json") is None
    bad = tmp_path / "converged.json"
    bad.write_text('{"materials": {"neo-hookean": {"dx": {"value": "x"}}}}')
    with pytest.raises(StudyError, match="converged.json") as err:
        from_file("neo-hookean", bad)
    assert "\n" not in str(err.value)
    (tmp_path / "neo-hookean").mkdir()
    (tmp_path / "neo-hookean" / "run.json").write_text("{ torn")
    with pytest.raises(StudyError, match="run.json: unreadable"):
        stored_runs("neo-hookean", tmp_path)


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
