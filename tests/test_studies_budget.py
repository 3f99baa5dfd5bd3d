"""The error budget of the dynamic references (studies/reports/budget.py),
on synthetic solid runs whose tip histories differ by known amounts."""
from types import SimpleNamespace

import numpy as np
import pytest

from studies.reports import budget
from studies.reports.series import Run

T = np.linspace(0.0, 1.0, 101)


def run(divisions, step, offset, pin="line", end=1.0, rho_inf=0.9, element="q2-q1", joints=()):
    """A solid run of the given level whose tip is offset * t (m) in X and 0 in Y, to ``end``."""
    t = T[T <= end + 1e-12]
    tip = np.stack([offset * t, 0 * t, 0 * t], axis=1)
    scene = {"reference": {"divisions": list(divisions), "time_step": step, "pin": pin, "rho_inf": rho_inf,
                           "element": element}, "joints": list(joints)}
    case = SimpleNamespace(scene=scene, case_id=f"{divisions}{step}{pin}{rho_inf}{element}")
    result = {"divisions": list(divisions), "converged": end >= 1.0,
              "time_series": {"t": t.tolist(), "tip_displacement": tip.tolist()}}
    return Run(f"{divisions} {step}", result, "test", case)


def levels(*runs):
    return [(r, budget.level(r)) for r in runs]


def test_pairs_differ_in_one_discretization_and_put_the_finer_run_first():
    fine, coarse_x, fine_step, finer_section, other_pin, both, other_element = (
        run([80, 2, 2], 2e-3, 0.0), run([40, 2, 2], 2e-3, 0.004), run([80, 2, 2], 1e-3, 0.001),
        run([80, 3, 3], 2e-3, 0.002), run([80, 2, 2], 2e-3, 0.0, pin="point"), run([40, 3, 3], 1e-3, 0.0),
        run([80, 3, 3], 2e-3, 0.0, element="q2-dpc1"))
    found = budget.pairs(levels(coarse_x, fine, fine_step, finer_section, other_pin, both, other_element))
    described = {(p.part, p.finer_level.describe(), p.coarser_level.describe()) for p in found}
    assert ("length", "q2-q1 [80,2,2] 2 ms, rho_inf 0.9", "q2-q1 [40,2,2] 2 ms, rho_inf 0.9") in described
    assert ("step", "q2-q1 [80,2,2] 1 ms, rho_inf 0.9", "q2-q1 [80,2,2] 2 ms, rho_inf 0.9") in described
    assert ("section", "q2-q1 [80,3,3] 2 ms, rho_inf 0.9", "q2-q1 [80,2,2] 2 ms, rho_inf 0.9") in described
    # another pin or element is another model, not a discretization; two parts at once are no pair
    assert all(p.finer_level.pin == p.coarser_level.pin for p in found)
    assert all(p.finer_level.element == p.coarser_level.element for p in found)
    assert not any({id(p.finer), id(p.coarser)} == {id(fine), id(both)} for p in found)
    length = next(p for p in found if p.part == "length" and p.coarser is coarse_x)
    assert length.distance(1.0) == pytest.approx(0.004) and length.distance(0.5) == pytest.approx(0.002)


def test_the_budget_takes_the_reference_pair_else_the_finest_and_never_calls_a_gap_zero():
    reference = run([160, 2, 2], 2e-3, 0.0)
    runs = levels(reference, run([80, 2, 2], 2e-3, 0.003), run([40, 2, 2], 2e-3, 0.009),
                  run([40, 2, 2], 1e-3, 0.0085), run([20, 2, 2], 2e-3, 0.02), run([20, 2, 2], 1e-3, 0.019))
    found = budget.pairs(runs)
    level = runs[0][1]
    length = budget.budget_pair("length", level, found)
    assert length.finer is reference and length.coarser is runs[1][0]             # the nearest coarser level
    step = budget.budget_pair("step", level, found)
    assert step.finer_level.length == 40 and step.distance(1.0) == pytest.approx(0.0005)   # the finest with a pair
    assert budget.budget_pair("section", level, found) is None


def test_a_pair_that_stops_early_says_where_its_span_ends():
    pair = budget.pairs(levels(run([30, 4, 4], 1e-3, 0.01, end=0.9), run([30, 2, 2], 1e-3, 0.0)))[0]
    assert pair.part == "section" and pair.common_end() == pytest.approx(0.9)
    assert budget._mm(pair.distance(1.0), pair, 1.0) == "9.00 (to 0.9 s)"
    assert budget._mm(None) == "not measured"


def test_a_pair_reaching_the_end_is_preferred_and_dissipation_is_listed_not_added():
    """The rubber's case: the finer section stops at 0.9 s at rho_inf 0.9 and reaches the end
    at 0.5; that pair measures the section part, and the rho_inf pair stays out of the sum."""
    reference = run([240, 2, 2], 1e-3, 0.0)
    runs = levels(reference, run([120, 2, 2], 1e-3, 0.001), run([60, 2, 2], 1e-3, 0.002),
                  run([60, 3, 3], 1e-3, 0.01, end=0.9), run([60, 2, 2], 1e-3, 0.003, rho_inf=0.5),
                  run([60, 3, 3], 1e-3, 0.005, rho_inf=0.5))
    found = budget.pairs(runs)
    section = budget.budget_pair("section", runs[0][1], found)
    assert section.finer_level.dissipation == 0.5 and section.common_end() == pytest.approx(1.0)
    assert section.distance(1.0) == pytest.approx(0.002)
    dissipation = budget.budget_pair("dissipation", runs[0][1], found)
    assert (dissipation.finer_level.dissipation, dissipation.coarser_level.dissipation) == (0.9, 0.5)
    assert dissipation.finer_level.section == (2, 2) and dissipation.distance(1.0) == pytest.approx(0.001)
    assert all(p.part != "dissipation" or p.finer_level.step == p.coarser_level.step for p in found)


def test_the_ancf_solid_tables_quote_the_budget_in_their_columns_to_the_solid():
    """refinement_table's first row: the reference's uncertainty under each span's distance to
    the solid (mm), nothing under the distances to the finest run; a span not measured stays empty."""
    from studies.reports.refinement import SPANS, UNCERTAINTY_ROW, refinement_table
    table, shown = refinement_table([], None, "tip_displacement", [("elements", lambda scene: 0)], "t",
                                    uncertainty={0.2: 1e-3, 0.5: 2e-3, 0.8: None, 1.0: 4e-3})
    row = dict(zip(table.header, table.rows[0]))
    assert row["model"] == UNCERTAINTY_ROW and shown == []
    assert [row[f"max |d| to the solid, 0-{t:g} s (mm)"] for t in SPANS] == pytest.approx([1.0, 2.0, None, 4.0])
    assert all(row[f"max |d| to the finest, 0-{t:g} s (mm)"] is None for t in SPANS)
    assert len(table.rows[0]) == len(table.header)


def test_the_other_technology_is_a_listed_cross_check_not_a_pair():
    reference = run([240, 2, 2], 1e-3, 0.0)
    runs = levels(reference, run([120, 2, 2], 1e-3, 0.001), run([60, 3, 3], 1e-3, 0.003, element="q2-dpc1"),
                  run([120, 3, 3], 1e-3, 0.0, element="q2-dpc1", end=0.5), run([60, 2, 2], 1e-3, 0.005, element="q2-dpc1"))
    cross = budget.technology_pair(runs)
    # the first other-element run that reaches the reference's end: not the one that stopped
    assert cross.finer is reference and cross.coarser is runs[2][0] and cross.distance(1.0) == pytest.approx(0.003)
    assert not any(p.part == "technology" for p in budget.pairs(runs))
    assert budget.technology_pair(runs[:2]) is None


def test_a_refinement_made_with_both_elements_counts_with_the_larger_difference():
    reference = run([160, 2, 2], 2e-3, 0.0)
    runs = levels(reference, run([40, 3, 3], 2e-3, 0.001), run([40, 2, 2], 2e-3, 0.004),
                  run([40, 3, 3], 2e-3, 0.002, element="q2-dpc1"), run([40, 2, 2], 2e-3, 0.010, element="q2-dpc1"))
    section = budget.budget_pair("section", runs[0][1], budget.pairs(runs))
    assert section.finer_level.element == "q2-dpc1" and section.distance(1.0) == pytest.approx(0.008)


def test_a_line_pin_through_element_middles_is_another_pin():
    """Three elements across the height put the pin line Y = 0 through the middle of a row of
    faces, two or four on a line of vertices: the odd section pairs with neither."""
    joint = [{"type": "spherical"}]
    runs = levels(run([40, 2, 2], 2e-3, 0.0, joints=joint), run([40, 3, 3], 2e-3, 0.008, joints=joint),
                  run([40, 4, 4], 2e-3, 0.0025, joints=joint),
                  run([30, 3, 3], 1e-3, 0.0), run([30, 2, 2], 1e-3, 0.001))      # a clamped beam: no joint
    found = {(p.finer_level.section, p.coarser_level.section, p.finer_level.length) for p in budget.pairs(runs)}
    assert found == {((4, 4), (2, 2), 40), ((3, 3), (2, 2), 30)}
