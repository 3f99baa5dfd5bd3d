"""The held-out verdicts and the all-round rows (studies/reports/held_out.py, all_round.py):
the reference's extrapolation, what 'held' means, and the all-round rule on synthetic points;
then the committed records: every measured pick was run on every held-out load."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from studies.reports import all_round, held_out, robust
from studies.reports.quantities import Point, Quantity
from studies.reports.reporting import stored_study

RESULTS = Path(__file__).resolve().parents[1] / "results"


class Level:
    """A stand-in for a solid level's CaseResult: only its tip."""

    def __init__(self, tip):
        self.result = {"tip_displacement": list(tip)}


def test_the_held_out_reference_is_extrapolated_per_component_with_its_uncertainty():
    exact, h = np.array([-0.4, -0.7]), np.array([4.0, 2.0, 1.0])
    levels = [Level(list(exact + [0.01 * s**2, -0.03 * s**2]) + [0.0]) for s in h]
    ref = held_out.Reference("square", "force", tuple(levels))
    value, uncertainty, order = ref.value("tip")
    assert value == pytest.approx(exact, abs=1e-12) and order == pytest.approx(2.0)
    assert uncertainty == pytest.approx(held_out.SAFETY * np.hypot(0.01, 0.03) / np.hypot(*exact))
    wobbly = held_out.Reference("flat", "force", tuple(Level([-0.4 + d, -0.7, 0.0]) for d in (0.01, -0.005, 0.001)))
    value, uncertainty, order = wobbly.value("tip")       # changes that flip sign: the finest, its last change
    assert value[0] == pytest.approx(-0.399) and order is None   # and Y, which does not change, has none either
    assert uncertainty == pytest.approx(0.006 / np.hypot(0.399, 0.7))


def pick(error=0.004, elements=48):
    return robust.Pick(Point(f"m, {elements} el.", error, 1.0, 10, False, "m", elements), error, 2 * elements)


def test_a_pick_held_only_if_it_is_within_its_tolerance_on_every_load_that_measures_it():
    held = held_out.Verdict("q", 0.01, pick(), (("square", "force", 0.004, 0.001), ("flat", "force", 0.0099, 0.002)))
    assert held.held is True and held.text() == "held: worst 0.99 % (flat, force) on 2 loads"
    missed = held_out.Verdict("q", 0.01, pick(), (("square", "force", 0.004, 0.0), ("flat", "force", 0.0101, 0.0)))
    assert missed.held is False and missed.text().startswith("not held: worst 1 % (flat, force)")
    unrun = held_out.Verdict("q", 0.01, pick(), (("square", "force", 0.004, 0.0), ("flat", "force", None, 0.0)))
    assert unrun.held is None and "not run" in unrun.text()
    assert held_out.Verdict("q", 0.01, pick(), ()).text() == "not measured on the held-out scenes"
    # a load whose solid is itself uncertain by more than the tolerance decides nothing
    vague = held_out.Verdict("q", 0.01, pick(), (("square", "force", 0.004, 0.001), ("tall", "g", 0.03, 0.02)))
    assert vague.held is True and vague.text().endswith("on 1 load; 1 load undecided (its solid uncertain by more)")
    lost = held_out.Verdict("q", 0.01, pick(), (("tall", "g", 0.003, 0.02),))
    assert lost.held is None and lost.text().startswith("undecided")


def test_held_out_checks_name_the_loads_that_measure_each_kind_of_quantity():
    assert held_out.checks("static tip, Table-1 cantilever (NH)") == ("tip", list(held_out.IN_PLANE))
    assert held_out.checks("tip twist, scene 3, large load") == ("twist", [("flat", "twist, large")])
    assert held_out.checks("lateral tip deflection, scene 2, small load") == ("lateral", [("tall", "lateral, small")])
    assert held_out.checks("pressure p at 0.1 L (NH)")[0] == "stress"
    assert held_out.checks("first torsion frequency, scene 2") == ("", [])


def run(model, elements, error, time):
    return Point(f"{model}, {elements} el.", error, time, 10, False, model, elements)


def test_the_all_round_model_holds_every_quantity_or_has_the_smallest_worst_case():
    a = Quantity("tip twist, a", "o", "e", "1", (run("cheap", 8, 0.002, 1.0), run("cheap", 16, 0.003, 2.0),
                                                 run("steady", 8, 0.004, 3.0), run("steady", 16, 0.004, 6.0)))
    b = Quantity("tip twist, b", "o", "e", "1", (run("cheap", 8, 0.03, 1.0), run("cheap", 16, 0.03, 2.0),
                                                 run("steady", 8, 0.006, 3.0), run("steady", 16, 0.007, 6.0)))
    one = all_round.all_round("out of the plane", [a, b], 0.01)
    assert (one.model, one.holds, one.worst, one.worst_quantity, one.time) == ("steady", True, 0.007, "tip twist, b", 6.0)
    five = all_round.all_round("out of the plane", [a, b], 0.05)
    assert (five.model, five.worst, five.time) == ("cheap", 0.03, 2.0)          # cheaper, and within 5 % on both
    none = all_round.all_round("out of the plane", [a, b], 0.001)
    assert (none.model, none.holds, none.worst) == ("steady", False, 0.007)    # 0.7 % at worst against 3 %
    lone = Quantity("tip twist, c", "o", "e", "1", (run("cheap", 8, 0.001, 1.0),))
    assert all_round.all_round("out of the plane", [a, lone], 0.01).model == ""  # nobody refined on every quantity
    assert [c.name for c in all_round.every_class([a, b], (0.01,))] == ["out of the plane"]


@pytest.fixture(scope="module")
def committed():
    study = stored_study("held_out", RESULTS)
    assert study is not None and study.converged(), "the held-out study's records are committed"
    return study


def test_every_pick_measured_on_the_held_out_scenes_was_run_on_every_load(committed):
    found = held_out.verdicts(committed)
    measured = [v for v in found.values() if v.measured]
    assert measured, "no pick of the recommendations is measured on the held-out scenes"
    missing = [(v.quantity, v.tolerance, v.pick.point.label) for v in measured if not v.complete]
    assert not missing, f"held_out.toml lacks these picks: {missing}"


def test_each_held_out_ancf_load_is_the_scene_of_its_solid():
    from studies.runner.definition import load_study
    from studies.runner.plan import expand
    cases = expand(load_study("held_out"))
    physics = ("material", "gravity", "end_load")

    def beam(scene):
        return {k: scene["beam"][k] for k in ("length", "height", "width")}
    solids = {(c.name.split("/")[0].removeprefix("solid-"), c.labels["load"]): c.scene for c in cases
              if c.solver == "reference_fem" and "load" in c.labels and c.sweep != "solid-stress"}
    ancf = {tuple(c.labels["load"].split(", ", 1)): c.scene for c in cases if c.name.startswith("ancf/")}
    assert set(ancf) == set(solids) == {*held_out.IN_PLANE, ("flat", "twist, small"), ("flat", "twist, large"),
                                        ("tall", "lateral, small"), ("tall", "lateral, large")}
    for key, scene in ancf.items():
        assert beam(scene) == beam(solids[key]) and all(scene[t] == solids[key][t] for t in physics), key
    # the stresses' finer references: the same scenes as the graded levels', one level finer everywhere
    stress = {tuple(c.labels["load"].split(", ", 1)): c.scene for c in cases if c.sweep == "solid-stress"}
    assert set(stress) == {("square", "self-weight and force"), ("tall", "self-weight")}
    for key, scene in stress.items():
        assert beam(scene) == beam(solids[key]) and all(scene[t] == solids[key][t] for t in physics), key
        assert scene["lines"] == solids[key]["lines"]
        assert all(fine > graded for fine, graded in zip(scene["reference"]["divisions"],
                                                         solids[key]["reference"]["divisions"]))


def test_the_falling_beam_of_the_picks_is_the_falling_beam_of_the_solid():
    from studies.runner.definition import load_study
    from studies.runner.plan import expand
    cases = expand(load_study("held_out"))
    solid = next(c.scene for c in cases if c.name.startswith("solid-falling/"))
    for case in (c for c in cases if c.name.startswith("ancf-falling/")):
        for table in ("beam", "material", "gravity"):
            keys = ("length", "height", "width") if table == "beam" else solid[table]
            assert {k: case.scene[table][k] for k in keys} == {k: solid[table][k] for k in keys}
        assert case.scene["analysis"]["end_time"] == solid["analysis"]["end_time"] == held_out.SPAN


def test_the_reference_table_gives_each_in_plane_load_its_stresses_and_its_tip(committed):
    from studies.reports.quantities import STRESS_ROWS
    rows = held_out.reference_table(held_out.references(committed)).rows
    own_stresses = [name for name, _, _, recovered in STRESS_ROWS if not recovered]
    for geometry, load in held_out.IN_PLANE:
        quantities = [r[2] for r in rows if (r[0], r[1]) == (held_out.GEOMETRY_NAMES[geometry], load)]
        assert quantities == own_stresses + ["tip"], (geometry, load)


def test_a_load_too_slender_to_compare_its_shear_stress_does_not_measure_it(committed):
    refs = held_out.references(committed)
    shear = "shear stress sigma_nt at 0.1 L (NH)"
    # the flat strip under an end force: shear over bending stress at 0.1 L ~ h / (3.6 L) = 0.6 %
    assert not held_out.measures(refs[("flat", "force")], "stress", shear)
    assert held_out.measures(refs[("square", "self-weight and force")], "stress", shear)
    assert held_out.measures(refs[("flat", "force")], "stress", "bending stress sigma_nn at 0.1 L (NH)")
