"""The gap analysis of the stresses study (studies/reports/stress_refinement.py), no solver runs.

The reading of an error sequence on synthetic sequences (each class; the limit of an exact
E + C n^-q sequence and its order; the same reading after round-off), the node mean (the error
of the mean profile, not the mean of the errors), the join of each refinement model with its
48-element case by scene, and the report from the committed records with fake refinement
records for some models only (the others not run yet): it renders, and records moved by a few
ulps write the same bytes.  A fake record of ``n`` elements is its model's 48-element record
moved towards the solid's by a factor ``g(n)`` in every line (:func:`_fake_result`).
"""
from __future__ import annotations

import copy
import math
import random
from pathlib import Path

import numpy as np
import pytest

from studies.reports import models, stress_refinement as sr, stresses
from studies.reports.results import StudyResults
from studies.runner.definition import load_study
from studies.runner.plan import expand
from studies.runner.store import Store

RESULTS = Path(__file__).resolve().parent.parent / "results"
LEVELS = (48, 96, 192, 384)


def _sequence(limit, constant, order, levels=LEVELS):
    """[(n, E + C n^-q)] over ``levels``."""
    return [(n, limit + constant * n ** -order) for n in levels]


# -- the reading of a sequence ---------------------------------------------------------------

def test_an_exact_sequence_gives_its_limit_and_order():
    reading = sr.classify(_sequence(0.03, 200.0, 2.0), tolerance=0.02)
    assert reading == sr.Reading("converging to 3 %", 0.03, 2.0)


def test_a_sequence_within_the_target_says_from_where():
    reading = sr.classify(_sequence(0.01, 200.0, 2.0), tolerance=0.05)   # 9.7, 3.2, 1.5, 1.1 %
    assert reading == sr.Reading("within 5 % from 96 el.", 0.01, 2.0)


def test_a_limit_below_the_target_says_more_elements_reach_it():
    reading = sr.classify(_sequence(0.01, 200.0, 2.0), tolerance=0.011)   # 384 el.: 1.14 %
    assert reading.text == "converging to 1 % (below 1.1 %)" and reading.limit == 0.01


@pytest.mark.parametrize("errors", [(0.03, 0.035, 0.04, 0.045), (0.05, 0.04, 0.06, 0.045), (0.1, 0.05, 0.03, 0.04)])
def test_a_rising_or_oscillating_error_is_not_converging(errors):
    reading = sr.classify(list(zip(LEVELS, errors)), tolerance=0.05)
    assert reading == sr.Reading("not converging")


def test_a_change_within_flat_is_none_and_a_settled_error_is_its_limit():
    errors = (0.06, 0.05, 0.05 + 0.5 * sr.FLAT, 0.05 + 0.3 * sr.FLAT)   # rises by less than FLAT
    assert sr.classify(list(zip(LEVELS, errors)), tolerance=0.02) == sr.Reading("converging to 5 %", 0.05, None)


def test_a_fall_that_does_not_slow_has_no_limit():
    reading = sr.classify(list(zip(LEVELS, (0.2, 0.15, 0.09, 0.02))), tolerance=0.01)
    assert reading == sr.Reading("converging, no limit: the fall does not slow")


def test_a_fit_below_zero_or_within_flat_of_it_is_a_limit_of_zero():
    reading = sr.classify(_sequence(-0.01, 1.0, 0.5), tolerance=0.01)   # 13, 9.2, 6.2, 4.1 %
    assert reading.text == "converging to 0 % (below 1 %)" and reading.limit == 0.0 and reading.order == 0.5
    for tiny in (3e-16, -2e-15, 0.9 * sr.FLAT):          # a run approaching the solid: round-off, not a limit
        assert sr.classify(_sequence(tiny, 200.0, 2.0), tolerance=0.01).limit == 0.0


def test_too_few_values_or_levels_not_at_one_ratio_give_no_limit():
    assert sr.classify([(48, None), (96, None)], 0.05) == sr.Reading("-")
    assert sr.classify([(48, 0.1), (96, None), (192, None)], 0.05) == sr.Reading("not enough points")
    assert sr.classify([(48, 0.1), (96, 0.08), (192, None)], 0.05) == sr.Reading("converging, not enough points")
    gap = [(48, 0.1), (96, 0.08), (192, None), (384, 0.07)]    # 48, 96, 384: two ratios
    assert sr.classify(gap, 0.05) == sr.Reading("converging, not enough points")
    assert sr.classify([(48, 0.04), (96, 0.03)], 0.05) == sr.Reading("within 5 % from 48 el.")


def test_round_off_in_the_errors_does_not_change_the_reading():
    rng = random.Random(3)
    exact = _sequence(0.0312345, 200.0, 1.7)
    reading = sr.classify(exact, 0.02)
    for _ in range(20):
        moved = [(n, e * (1.0 + rng.randint(-4, 4) * 2.0 ** -52)) for n, e in exact]
        assert sr.classify(moved, 0.02) == reading
    assert reading.limit == 0.031 and reading.order == 1.7


# -- the node mean ---------------------------------------------------------------------------

def _synthetic(stress_xx: dict, pressure: dict) -> dict:
    """A result whose lines at 0.5 L (per side) have a straight deformed section (n = X) and the
    given sigma_xx and p at the 21 heights."""
    s = np.linspace(0.0, 0.04, 21)
    lines = {}
    for side in ("minus", "plus"):
        sigma = np.zeros((21, 3, 3))
        sigma[:, 0, 0] = stress_xx[side]
        lines[f"stress_0p5L_{side}"] = {"s": s, "values": sigma}
        lines[f"pressure_0p5L_{side}"] = {"s": s, "values": pressure[side]}
        lines[f"displacement_0p5L_{side}"] = {"s": s, "values": np.zeros((21, 3))}
    return {"lines": lines}


def test_the_node_mean_is_the_mean_profile_whose_error_is_not_the_mean_error():
    y = np.linspace(-0.02, 0.02, 21)
    bending, p, jump = 1e5 * y / 0.02, 1e3 * (1.0 - (y / 0.02) ** 2), 1e4 * np.cos(40 * y)
    reference = _synthetic({"minus": bending, "plus": bending}, {"minus": p, "plus": p})
    run = _synthetic({"minus": bending + jump, "plus": bending - jump}, {"minus": p + 100.0, "plus": p - 50.0})
    mean = sr.with_node_mean(run, "0p5L")
    assert np.allclose(mean["lines"]["stress_0p5L_mean"]["values"][:, 0, 0], bending)
    assert np.allclose(mean["lines"]["pressure_0p5L_mean"]["values"], p + 25.0)
    mine, ref = sr.with_node_mean(run, "0p5L"), sr.with_node_mean(reference, "0p5L")
    e = {key: stresses.errors(mine, ref, key) for key in ("0p5L_minus", "0p5L_plus", "0p5L_mean")}
    assert e["0p5L_minus"]["sigma_nn"] == pytest.approx(0.1) and e["0p5L_plus"]["sigma_nn"] == pytest.approx(0.1)
    assert e["0p5L_mean"]["sigma_nn"] == pytest.approx(0.0, abs=1e-15)
    assert e["0p5L_mean"]["p"] == pytest.approx(0.025)   # not the mean of 0.1 and 0.05
    assert e["0p5L_minus"]["sigma_nt"] is None           # no shear stress: not compared


class _Run:
    def __init__(self, result):
        self.result = result


def test_the_profile_change_is_between_the_two_finest_runs_on_the_solid_scale():
    y = np.linspace(-0.02, 0.02, 21)
    bending = 1e5 * y / 0.02
    line = {"minus": bending, "plus": bending}
    pressure = {"minus": np.ones(21), "plus": np.ones(21)}
    reference = _synthetic(line, pressure)
    runs = {48: _Run(_synthetic({k: 3.0 * v for k, v in line.items()}, pressure)), 96: None,
            192: _Run(_synthetic({k: 1.2 * v for k, v in line.items()}, pressure)),
            384: _Run(_synthetic({k: 1.1 * v for k, v in line.items()}, pressure))}
    assert sr.finest_change(runs, reference, "0p5L_mean", "sigma_nn") == pytest.approx(0.1)
    assert sr.finest_change({48: runs[48], 96: None}, reference, "0p5L_mean", "sigma_nn") is None


# -- the report from records -----------------------------------------------------------------

def _fake_result(result: dict, reference: dict, g: float) -> dict:
    """``result`` with every stress, pressure and displacement line moved to ``reference + g (result -
    reference)`` (both have the study's 21 points per line)."""
    fake = copy.deepcopy(result)
    for name, line in fake["lines"].items():
        if name.startswith(("stress_", "pressure_", "displacement_")):
            mine, ref = np.asarray(line["values"], float), np.asarray(reference["lines"][name]["values"], float)
            line["values"] = (ref + g * (mine - ref)).tolist()
    return fake


#: model -> {elements: g(n)} of the fake refinement records; the other models' have none (not run yet)
#: the stored sequence: the 48-element sweeps and the refinement sweep's levels, as declared
STORED = (48, *(int(label) for label in next(a for s in load_study("stresses").sweeps if s.name == sr.SWEEP
                                             for a in s.axes if a.name == "elements").labels))
FAKES = {"fbar-constant NoL 5": {n: (48 / n) ** 2 for n in STORED[1:]},      # converging to the solid
         "42: fbar-constant NoL 1": {96: 0.25},                                 # one refinement only
         "42: fbar-linear NoL 1": {n: (0.5, 1.5)[i % 2] for i, n in enumerate(STORED[1:])}}   # oscillating


def _perturbed(value, rng):
    """Every float of ``value`` moved by 1-4 ulps (as another CPU's round-off would)."""
    if isinstance(value, float) and value != 0.0 and math.isfinite(value):
        return value * (1.0 + rng.choice((-1, 1)) * rng.randint(1, 4) * 2.0 ** -52)
    if isinstance(value, list):
        return [_perturbed(x, rng) for x in value]
    if isinstance(value, dict):
        return {k: _perturbed(x, rng) for k, x in value.items()}
    return value


def _results(output: Path, seed: int | None = None) -> StudyResults:
    """The committed records of the stresses study with :data:`FAKES` added (each with its own
    case id); ``seed``: every stored float moved by a few ulps."""
    study = load_study("stresses")
    cases = expand(study)
    records, _ = Store(RESULTS, "stresses").records()
    refined = {c.case_id for c in cases if c.sweep == sr.SWEEP}
    records = {k: v for k, v in records.items() if k not in refined}   # the sweep's real records: only FAKES
    by_name = {c.name: c for c in cases}
    solid = records[by_name[f"solid/mesh={stresses.REFERENCE_MESH}"].case_id]["result"]
    for case in cases:
        if case.sweep != sr.SWEEP:
            continue
        g = FAKES.get(case.labels["model"], {}).get(case.scene["beam"]["elements"])
        if g is None:
            continue
        twin = next(c for c in cases if c.sweep in stresses.ANCF_SWEEPS and sr.same_model(c.scene, case.scene))
        base = records[twin.case_id]
        records[case.case_id] = {**base, "case_id": case.case_id, "result": _fake_result(base["result"], solid, g)}
    if seed is not None:
        rng = random.Random(seed)
        records = {k: {**r, "result": _perturbed(r["result"], rng)} for k, r in records.items()}
    return StudyResults(study, cases, records, output / "stresses")


@pytest.fixture(scope="module")
def stored():
    study = load_study("stresses")
    records, _ = Store(RESULTS, "stresses").records()
    results = StudyResults(study, expand(study), records, RESULTS / "stresses")
    if results.one("solid", mesh=stresses.REFERENCE_MESH) is None:
        pytest.skip("no converged solid reference in results/stresses/")
    return results


def test_each_model_is_joined_with_its_48_element_case_by_scene(stored):
    found = sr.model_runs(stored)
    assert [label for label, _ in found] == stored.labels(sr.SWEEP, "model")
    for label, runs in found:
        assert list(runs) == list(STORED)
        base = runs[48]
        assert base is not None and base.sweep in stresses.ANCF_SWEEPS and models.describe(base) == label


def _table(results) -> list[list]:
    reference = results.one("solid", mesh=stresses.REFERENCE_MESH)
    return sr.refinement_table(sr.model_runs(results), reference.result).rows


def test_the_report_renders_with_records_missing(stored, tmp_path):
    results = _results(tmp_path)
    rows = _table(results)
    assert len(rows) == len(stored.labels(sr.SWEEP, "model")) * sum(len(sr.SIDES[st]) for st, _, _ in sr.TARGETS)
    by_model = {}
    for row in rows:
        by_model.setdefault(row[0], []).append(row)
    e = slice(4, 4 + len(STORED))
    reading = 4 + len(STORED) + 1
    for row in by_model["fbar-constant NoL 5"]:                 # every level: a reading with a fit or within T
        assert None not in row[e] and row[reading].startswith(("within", "converging to"))
    for row in by_model["42: fbar-constant NoL 1"]:             # 48 and 96 only
        assert row[e][2:] == [None] * (len(STORED) - 2) and row[reading] not in ("-", "not enough points", "not converging")
    assert all(row[reading] == "not converging" for row in by_model["42: fbar-linear NoL 1"])
    for label in ("54: fbar-constant NoL 1", "78: fbar-linear NoL 1"):   # not run yet
        assert all(row[e][1:] == [None] * (len(STORED) - 1) and row[reading] == "not enough points"
                   for row in by_model[label])
    written = sr.write(results, results.one("solid", mesh=stresses.REFERENCE_MESH))
    text = (tmp_path / "stresses" / "refinement.md").read_text()
    assert [p.name for p in written] == ["refinement.md", "refinement.csv", "recovered.md", "recovered.csv"]
    assert "`refinement/model=78: fbar-linear NoL 1/elements=384`: not run yet" in text
    assert "the node mean" in text and "`54: ...` the warping section" in text


def test_records_moved_by_round_off_write_the_same_bytes(tmp_path):
    files = []
    for seed in (None, 1):
        results = _results(tmp_path / str(seed), seed)
        written = sr.write(results, results.one("solid", mesh=stresses.REFERENCE_MESH))
        files.append([p.read_bytes() for p in written])
    assert files[0] == files[1]


def test_the_stresses_report_writes_the_refinement_table(tmp_path):
    results = _results(tmp_path)
    written = sr.report(results)
    assert tmp_path / "stresses" / "refinement.md" in written


def test_the_recovered_table_sets_each_runs_own_and_recovered_stress_side_by_side(stored):
    found = sr.model_runs(stored, sr.RECOVERED_SWEEP)
    if not any(case is not None for _, runs in found for case in runs.values()):
        pytest.skip("no recovered records in results/stresses/")
    reference = stored.one("solid", mesh=stresses.REFERENCE_MESH)
    table = sr.refinement_table(found, reference.result, recovered=True)
    rows, levels = table.rows, sorted({n for _, runs in found for n in runs})
    assert len(rows) == 2 * len(found) * sum(len(sr.SIDES[st]) for st, _, _ in sr.TARGETS)
    for own, recovered in zip(rows[::2], rows[1::2]):       # the same model, station, side and quantity
        assert own[:4] == recovered[:4] and (own[4], recovered[4]) == ("own", "recovered")
    label, runs = next((label, runs) for label, runs in found if any(runs.values()))
    n, case = next((n, c) for n, c in runs.items() if c is not None)
    column = 5 + levels.index(n)
    for kind, row in zip(("own", "recovered"), (r for r in rows if r[0] == label and r[1] == "0.1 L"
                                                and r[3] == "sigma_nt")):
        error = sr.run_errors(case.result, reference.result, kind == "recovered")["0p1L"]["sigma_nt"]
        assert row[4] == kind and row[column] == pytest.approx(100 * error)
