"""The recommendation table (studies/reports/recommendations.py, quantities.py):
the pick rule and the gap text on synthetic points, the measures on synthetic runs, the
report-only study's declaration, and every quantity of the table read from the committed records."""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from studies.reports import quantities, recommendations, robust
from studies.reports.quantities import Point, Quantity
from studies.reports.reporting import stored_study
from studies.reports.series import Run
from studies.runner.definition import StudyError, load_study

RESULTS = Path(__file__).resolve().parents[1] / "results"


def ancf(error, time, model="m", elements=8):
    return Point(f"{model}, {elements} el.", error, time, 100, False, model, elements)


def solid(error, time):
    return Point("solid", error, time, 10_000, True, "solid")


def quantity(*points):
    return Quantity("q", "owner", "|e|", "1", tuple(points))


def test_the_cheapest_is_the_fastest_run_of_its_solver_within_the_tolerance():
    points = (ancf(0.02, 1.0, "a", 8), ancf(0.004, 3.0, "b", 8), ancf(0.009, 2.0, "c", 8), ancf(0.001, None, "d", 8),
              *(ancf(e, 9.0, s, 16) for s, e in zip("abcd", (0.02, 0.004, 0.009, 0.001))), solid(0.0001, 50.0), solid(0.03, 5.0))
    assert recommendations.cheapest(points, 0.01, solid=False).time == 2.0       # not the faster 2 %
    assert recommendations.cheapest(points, 0.05, solid=False).time == 1.0
    assert recommendations.cheapest(points, 0.01, solid=True).time == 50.0
    assert recommendations.cheapest(points, 0.0001, solid=False) is None          # the untimed run is no pick
    assert recommendations.gap(quantity(*points)) is None


def test_a_run_counts_only_if_every_finer_run_of_its_model_is_within_the_tolerance_too():
    lucky = (ancf(0.0003, 1.0, "m", 48), ancf(0.0016, 2.0, "m", 96), ancf(0.0028, 4.0, "m", 192))
    steady = (ancf(0.006, 3.0, "n", 24), ancf(0.007, 6.0, "n", 48))
    alone = (ancf(0.0001, 0.5, "lone", 48),)
    points = lucky + steady + alone
    pick = robust.cheapest_robust(points, 0.002)        # the 0.03 % run is 0.28 % when refined
    assert pick is None
    assert [(p.model, why) for p, why in robust.removed(points, 0.002)] == [
        ("lone", "no finer run of its model stored"), ("m", "0.28 % at 192 el."), ("m", "0.28 % at 192 el.")]
    pick = robust.cheapest_robust(points, 0.005)
    assert (pick.point.model, pick.point.elements, pick.confirmed_to) == ("m", 48, 192)
    assert pick.error == 0.0028                         # quoted as its model's, not as the lucky run's
    pick = robust.cheapest_robust(points + (ancf(0.012, 12.0, "n", 96),), 0.01)
    assert (pick.point.model, pick.error) == ("m", 0.0028)
    assert robust.cheapest_robust(steady + (ancf(0.012, 12.0, "n", 96),), 0.01) is None   # n leaves 1 % at 96
    assert robust.cheapest_robust(steady, 0.01).error == 0.007
    assert robust.removed(steady, 0.01) == []


def test_a_gap_says_whether_refining_the_closest_model_approaches_the_tolerance():
    falls = recommendations.gap(quantity(ancf(0.2, 1, "a", 8), ancf(0.08, 2, "a", 16), ancf(0.3, 1, "b", 8)))
    assert "a, 16 el. at 8 %" in falls and "falls under refinement" in falls
    stalls = recommendations.gap(quantity(ancf(0.09, 1, "a", 8), ancf(0.1, 2, "a", 16)))
    assert "does not reach it" in stalls
    single = recommendations.gap(quantity(ancf(0.09, 1, "a", 48), solid(0.001, 9)))
    assert "only resolution" in single and "owner" in single
    assert "no ANCF run" in recommendations.gap(quantity(solid(0.001, 9)))


def series_run(t, tip, j=None):
    series = {"t": list(t), "tip": np.asarray(tip).tolist()}
    if j is not None:
        series["J_A"] = list(j)
    return Run("test", {"time_series": series, "converged": True}, "test")


def test_the_motion_scale_is_the_largest_planar_excursion_from_the_start():
    t = np.linspace(0.0, 1.0, 11)
    tip = np.stack([1.0 - 0.3 * t, -2.0 * t**2, 5.0 + 0 * t], axis=1)     # Z does not count
    assert quantities.motion_scale(series_run(t, tip), "tip", 1.0) == pytest.approx(2.0)
    assert quantities.motion_scale(series_run(t, tip), "tip", 0.5) == pytest.approx(0.5)


def test_the_j_range_error_is_the_worse_of_its_ends_and_needs_the_whole_second():
    t = np.linspace(0.0, 1.0, 11)
    reference = series_run(t, np.zeros((11, 3)), 1.0 + 0.001 * np.sin(6 * t))
    wide = series_run(t, np.zeros((11, 3)), 1.0 + 0.05 * np.sin(6 * t))
    assert quantities.j_range_error(wide, reference) == pytest.approx(0.049, abs=1e-3)
    short = series_run(t[:6], np.zeros((6, 3)), np.ones(6))
    assert quantities.j_range_error(short, reference) is None


def test_a_report_only_study_needs_no_sweep_but_a_study_without_either_is_refused(tmp_path):
    (tmp_path / "only.toml").write_text('report = "studies.reports.recommendations:report"\n')
    (tmp_path / "empty.toml").write_text('description = "nothing"\n')
    assert load_study("only", tmp_path).sweeps == ()
    with pytest.raises(StudyError, match="no \\[\\[sweep\\]\\] block"):
        load_study("empty", tmp_path)


REQUIRED_ROWS = ("static tip", "bending stress sigma_nn at 0.5 L", "bending stress sigma_nn at 0.1 L", "pressure p",
              "shear stress", "section resultants' balance", "first in-plane bending frequency",
              "first out-of-plane bending frequency", "first torsion frequency", "tip twist",
              "lateral tip deflection", "rubber cantilever tip over 0-0.5 s", "rubber cantilever tip over 0-1 s",
              "pendulum tip over 0-0.5 s", "pendulum tip over 0-1 s", "J at A in the pendulum",
              "seeded whip's out-of-plane response")


@pytest.fixture(scope="module")
def committed():
    return quantities.every_quantity(stored_study("recommendations", RESULTS))


def test_every_quantity_the_table_must_answer_has_a_row_with_ancf_runs_from_the_committed_records(committed):
    names = [q.name for q in committed]
    for row in REQUIRED_ROWS:
        assert any(name.startswith(row) for name in names), row
    for q in committed:
        assert sum(not p.solid for p in q.points) >= 2, q.name
        assert all(math.isfinite(p.error) and p.error >= 0.0 for p in q.points), q.name


def test_the_static_tip_row_measures_as_the_cost_study_does(committed):
    from studies.reports import cost
    from studies.reports.reference import from_file
    static = next(q for q in committed if q.name.startswith("static tip"))
    rows, _ = cost.points(stored_study("cost", RESULTS), from_file("neo-hookean"))
    assert sorted(100 * p.error for p in static.points) == pytest.approx(sorted(r["error"] for r in rows))


def test_the_reference_uncertainty_says_which_tolerance_it_does_not_resolve():
    q = Quantity("tip", "owner", "|e|", "1", (ancf(0.005, 1.0),), budgeted=True, uncertainty=0.018)
    assert recommendations._uncertainty(q) == "1.8 %: finer than the reference resolves at 1 %"
    assert recommendations._uncertainty(Quantity("tip", "o", "|e|", "1", (), budgeted=True,
                                                 uncertainty=0.004)) == "0.4 %"
    assert recommendations._uncertainty(Quantity("tip", "o", "|e|", "1", (), budgeted=True)) == \
        "not known (budget.md)"
    assert recommendations._uncertainty(quantity(ancf(0.1, 1.0))) == ""        # a static row: no budget


def test_the_dynamic_rows_carry_the_budget_of_their_reference(committed):
    from studies.reports.budget import reference_uncertainty
    rubber = next(q for q in committed if q.name.startswith("rubber cantilever tip over 0-1 s"))
    budget = reference_uncertainty("rubber_cantilever", "neo-hookean", RESULTS, 1.0)
    assert budget is not None and rubber.uncertainty == pytest.approx(budget / quantities.motion_scale(
        quantities.stored_solid_runs("rubber_cantilever", "neo-hookean")[0], "tip_displacement", 1.0))


def test_an_error_just_above_a_tolerance_does_not_read_as_the_tolerance():
    assert recommendations._percent(0.010009) == "1.001"         # not "1": it misses 1 %
    assert recommendations._percent(0.05004) == "5.004"
    assert recommendations._percent(0.01) == "1"                 # exactly the tolerance
    assert recommendations._percent(0.0123) == "1.2"             # two digits where they decide


def test_a_cost_is_the_wall_time_without_the_solids_form_compilation():
    """One rule for every cost table (studies.reports.results.cost_time): the solid's one-off
    compilation of its forms is not charged, so which case of a sweep compiled first does not
    decide its place on a Pareto front; an ANCF time (no such term) is its wall time."""
    from studies.reports.results import cost_time
    assert cost_time({"wall_time_s": 1.8, "timings": {"jit_s": 1.5, "solve_s": 0.28}}) == pytest.approx(0.3)
    assert cost_time({"wall_time_s": 0.2, "timings": {"setup_s": 0.02, "solve_s": 0.17}}) == 0.2
    assert cost_time({"converged": False}) is None
    # the cost table charges it: every solid row's time is its record's wall time less its jit_s
    from studies.reports import cost
    from studies.reports.reference import from_file, stored_runs
    rows, _ = cost.points(stored_study("cost", RESULTS), from_file("neo-hookean"))
    charged = {r["case"]: r["time"] for r in rows if r["study"] == "reference"}
    runs = [run for run in stored_runs("neo-hookean") if run["case_id"] in charged]
    assert len(runs) == len(charged) > 10
    for run in runs:
        assert charged[run["case_id"]] == pytest.approx(run["wall_time_s"] - run["timings"]["jit_s"])


def test_every_pick_carries_settings_that_run_its_model_on_another_scene():
    """Each ANCF pick's settings (studies/reports/settings.py) are --set items a scene accepts,
    and they set the model the pick names: element, treatment, layers and elements."""
    import csv
    from pathlib import Path
    from scene import load_scene
    from studies.reports.settings import key
    root = Path(__file__).resolve().parent.parent
    rows = list(csv.DictReader((root / "results" / "recommendations.csv").open()))
    assert len({r["key"] for r in rows}) == len(rows) and all(r["key"] == key(r["quantity"]) for r in rows)
    picked = 0
    for row in rows:
        for tolerance in ("1", "5"):
            items = (row[f"ANCF within {tolerance} %: settings"] or "").split()
            if not items:
                assert row[f"ANCF within {tolerance} %"] == "none"
                continue
            picked += 1
            s = load_scene(root / "studies" / "scenes" / "cantilever.toml", items)
            label = row[f"ANCF within {tolerance} %"]
            assert s["locking"]["treatment"] in label and f"{s['beam']['elements']} el." in label
            assert (s["beam"]["element"] == "quadratic-section") == label.startswith("42:")
    assert picked >= 10


def test_no_candidate_pick_is_left_unconfirmed_in_the_committed_records(committed):
    """Every run that the robust rule removes was checked at a finer resolution: the studies
    declare the refinement of each model a pick could come from (docs/studies.md "Robust picks")."""
    unconfirmed = [(q.name, 100 * t, p.label) for q in committed for t in robust.TOLERANCES
                   for p, why in robust.removed(q.points, t) if why.startswith("no finer run")]
    assert not unconfirmed, f"refine these models in their studies: {unconfirmed}"
    picks = [robust.cheapest_robust(q.points, t) for q in committed for t in robust.TOLERANCES]
    assert all(p.confirmed_to > p.point.elements for p in picks if p is not None)


def test_the_solid_beside_a_pick_carries_its_wall_time_over_the_picks():
    points = (ancf(0.004, 2.0, "m", 8), ancf(0.004, 4.0, "m", 16), solid(0.002, 7.0), solid(0.03, 1.0))
    assert recommendations.time_ratio(points, 0.01) == 3.5
    assert recommendations.time_ratio(points, 0.05) == 0.5          # the coarse solid is cheaper there
    assert recommendations.time_ratio(points[:2], 0.01) is None     # no solid within it
    assert "3.5x the ANCF pick's time" in recommendations._text(points[2], ratio=3.5)
