"""The static solver on the cantilever under self-weight (SPEC sections 6 and 8)."""
import numpy as np
import pytest

from ancf.run import run_scene

from ancf_helpers import scene


def tip(*overrides):
    result = run_scene(scene("cantilever", *overrides))
    assert result["converged"], result["message"]
    return np.array(result["tip_displacement"]), result


@pytest.mark.slow
def test_cantilever_tip_converges_under_refinement():
    tips = [tip(f"beam.elements={n}", "locking.treatment=sri")[0] for n in (3, 6, 12, 24)]
    changes = [np.abs(b - a).max() for a, b in zip(tips, tips[1:])]
    assert changes[1] < 0.6 * changes[0] and changes[2] < 0.6 * changes[1]
    assert changes[2] < 0.05                                   # 24 elements: within a few cm
    assert tips[-1][0] < -0.8 and tips[-1][1] < -0.9           # almost a metre in X and in Y


@pytest.mark.hard
def test_whole_load_in_one_step_cuts_back_to_the_same_answer():
    """The whole self-weight (q L^3 / EI ~ 90, SPEC 8) in one increment of at most 8 Newton
    iterations: from the straight beam the full load takes 20-25 iterations where it converges
    at all (which of the two, 24 iterations or a cut-back, depends on the CPU's round-off at the
    default 25), so with 8 every machine must cut the step back, and end at the same answer."""
    fine, fine_result = tip("beam.elements=6", "analysis.load_steps=40")
    one, one_result = tip("beam.elements=6", "analysis.load_steps=1", "analysis.max_iterations=8")
    assert one_result["rejected_steps"] >= 1                   # the full step was refused
    assert np.allclose(one, fine, atol=1e-9)


def test_report_of_a_static_solve():
    _, result = tip("beam.elements=4", "beam.layers=2")
    assert result["dofs"] == 2 * 5 * 12 - 2 * 12 - 3 * 4        # two clamped layers, 4 free ties
    assert result["newton_iterations"] >= result["load_steps"] > 1
    assert len(result["residual_history"]) == result["load_steps"]
    final = result["residual_history"][-1]
    assert final["load_factor"] == 1.0 and final["residuals"][-1] < final["residuals"][0]
    assert result["effects"] == ["elasticity", "clamp", "layer ties (position)", "gravity"]
    assert abs(result["J"]["mean"] - 1.0) < 1e-2     # nearly incompressible (fbar: on element means)


def test_a_scene_computes_only_the_effects_it_calls_for():
    s = scene("cantilever", "beam.elements=2", "gravity.enabled=false")
    result = run_scene(s)
    assert result["effects"] == ["elasticity", "clamp"]
    assert result["converged"] and np.allclose(result["tip_displacement"], 0.0, atol=1e-15)


def test_load_levels_start_from_the_last_state_and_grow_when_newton_is_easy():
    """The 3-layer Table-1 cantilever: 53 Newton iterations with the
    secant predictor and doubling only after <= 4 iterations, 35 from the last converged
    state with doubling after <= 6 (docs/ancf.md "Statics"); the bound leaves room for
    another CPU's round-off to take another path through a step or two."""
    _, result = tip("beam.layers=3")
    assert result["newton_iterations"] <= 45
    assert result["load_steps"] <= 8


def test_the_contraction_estimate_stops_where_the_error_is_below_the_tolerance():
    """Stopping once theta / (1 - theta) |dq| <= tol s (Deuflhard's estimate) saves the
    confirming iterations and loses nothing measurable: the tip agrees with a solve at
    tolerance 1e-12 to 1e-10 m (measured: 2e-16 m with these 12 elements and 3 layers,
    5e-14 m with the study's 48)."""
    default_tip, default = tip("beam.elements=12", "beam.layers=3")
    tight_tip, tight = tip("beam.elements=12", "beam.layers=3", "analysis.tolerance=1e-12")
    assert np.abs(default_tip - tight_tip).max() < 1e-10
    assert default["newton_iterations"] < tight["newton_iterations"]
