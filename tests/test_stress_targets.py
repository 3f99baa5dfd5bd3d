"""The stresses study's targets against the solid's cost (studies/reports/stress_targets.py), on
synthetic points: the robust ANCF pick and the cheapest solid run within each target, and their ratio."""
from __future__ import annotations

import pytest

from studies.reports import stress_refinement as sr, stress_targets as st
from studies.reports.quantities import STRESS_ROWS, Point, Quantity


def ancf(model, elements, error, time):
    return Point(f"{model}, {elements} el.", error, time, 100 * elements, False, model, elements)


def solid(label, error, time):
    return Point(f"solid {label}", error, time, 1000, True, f"solid {label}")


def quantity(name, *points):
    return Quantity(name, "stresses", "measure", "scale", tuple(points), "solid")


def test_every_target_has_an_own_and_a_recovered_row():
    keys = {(station, q) for station, q, _ in sr.TARGETS}
    assert {(station, q) for station, q, _ in st.ROWS} == keys
    assert all((station, q, r) in st.ROWS for station, q in keys for r in (False, True))
    assert set(st.ROWS.values()) <= {name for name, *_ in STRESS_ROWS}


def test_the_pick_is_robust_and_the_ratio_is_the_solids_time_over_it():
    name = st.ROWS["0p5L", "p", True]                        # target 2 %
    points = [ancf("cheap", 12, 0.015, 0.2), ancf("cheap", 24, 0.025, 0.3),     # leaves 2 % when refined
              ancf("good", 24, 0.018, 0.5), ancf("good", 48, 0.012, 0.9),
              solid("coarse", 0.03, 0.4), solid("middle", 0.011, 4.0), solid("fine", 0.004, 40.0)]
    table = st.targets_table({name: quantity(name, *points)})
    (row,) = [r for r in table.rows if r[1] == "p" and r[3] == "recovered"]
    assert row[4:8] == ["good, 24 el.", pytest.approx(1.8), 48, 0.5]
    assert row[8:11] == ["solid middle", pytest.approx(1.1), 4.0] and row[11] == pytest.approx(8.0)


def test_a_target_nothing_reaches_says_none():
    name = st.ROWS["0p1L", "sigma_nt", False]
    table = st.targets_table({name: quantity(name, ancf("m", 48, 0.2, 1.0), ancf("m", 96, 0.1, 2.0),
                                              solid("fine", 0.02, 50.0))})
    (row,) = table.rows
    assert row[4] == "none" and row[8] == "solid fine" and row[11] is None
