"""The error norm of both integrators measures the positions of material points
(ancf/solvers/error_norm.py, docs/ancf.md "Step control").

The norm against exact values (a rigid translation, a uniform stretch of the
section), and the step control against a fine fixed-step run on a short interval
of the rubber cantilever: the tip error falls with the tolerance, stays within
what was measured; tighter tolerances take more steps; fixed steps stay.
"""
from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from ancf.solvers.generalized_alpha import DynamicOptions, integrate_generalized_alpha
from ancf.solvers.error_norm import ErrorNorm
from ancf.model import DynamicProblem, build_model
from ancf.run.probes import position
from ancf.solvers.radau import integrate_radau
from ancf_helpers import scene
from scene import tip_point


def rubber(*overrides):
    s = scene("rubber_cantilever", "beam.elements=10", "analysis.integrator=generalized-alpha", *overrides)
    model = build_model(s, dynamic=True)
    return s, model, DynamicProblem(model)


def free_field(model, slot_kind: int, component: int, value=1.0):
    """The free coordinates of a field that sets slot kind ``slot_kind`` (0: r, 1-3: r_x, r_y,
    r_z) of every node to ``value`` in ``component`` (a clamped beam's clamp ignored)."""
    field = np.zeros((model.beam.n_slots, 3))
    field[slot_kind::4, component] = value
    return model.null_space.free_values(field.ravel())


def test_a_rigid_translation_is_its_own_size():
    """sqrt(d^T M d / m) of u = c everywhere is |c|: M and m are those of the body."""
    _, model, problem = rubber("beam.layers=3", "supports.clamp=false")
    norm = ErrorNorm(problem, rtol=0.0, atol=1.0)
    d = free_field(model, 0, 1, 2.5e-3)
    assert norm.size(d) == pytest.approx(2.5e-3, rel=1e-12)
    assert norm(d, norm.scale(np.zeros_like(d))) == pytest.approx(2.5e-3, rel=1e-12)


def test_a_slope_error_counts_by_what_it_moves():
    """A uniform error delta in r_y moves a point at height y by delta y: its RMS over the
    section is delta h / sqrt(12) (one layer, h = 5 mm), not delta."""
    s, model, problem = rubber("beam.layers=1", "supports.clamp=false")
    norm = ErrorNorm(problem, rtol=0.0, atol=1.0)
    h = s["beam"]["height"]
    assert norm.size(free_field(model, 2, 0, 1e-4)) == pytest.approx(1e-4 * h / np.sqrt(12.0), rel=1e-10)


def test_a_state_error_counts_velocities_over_velocity_scale():
    """Radau's positions-only norm (t_v = 0) is generalized-alpha's; with t_v > 0 a velocity
    error v counts as the position error t_v v."""
    _, model, problem = rubber()
    d = free_field(model, 0, 1, 1e-6)
    alpha = ErrorNorm(problem, 1e-4, 1e-6)
    radau = ErrorNorm(problem, 1e-4, 1e-6, velocity_scale=0.0)
    y = np.stack([d, 100 * d])
    assert radau.of_state(y, radau.scale(d)) == pytest.approx(alpha(d, alpha.scale(d)), rel=1e-14)
    both = ErrorNorm(problem, 1e-4, 1e-6, velocity_scale=1e-3)
    assert both.of_state(y, 1.0) == pytest.approx(np.sqrt(0.5 * (1 + 0.01)) * alpha.size(d), rel=1e-12)


@pytest.mark.parametrize("integrator", ["generalized-alpha", "radau"])
def test_both_integrators_measure_their_steps_with_it(integrator, monkeypatch):
    """Every error estimate and Newton test of either integrator goes through ErrorNorm.size."""
    s, model, problem = rubber(f"analysis.integrator={integrator}", "analysis.end_time=0.01")
    calls = []
    size = ErrorNorm.size
    monkeypatch.setattr(ErrorNorm, "size", lambda self, d: calls.append(1) or size(self, d))
    integrate = integrate_radau if integrator == "radau" else integrate_generalized_alpha
    q0 = model.initial_free_coordinates()
    trajectory = integrate(problem, q0, np.zeros_like(q0), DynamicOptions.from_scene(s))
    assert trajectory.converged and trajectory.steps > 0
    assert len(calls) >= 2 * trajectory.steps          # an estimate and a scale per step at least


END = 0.2


@pytest.fixture(scope="module")
def runs():
    """Tips over 0-0.2 s of the 3-layer sri beam (surface-shear ties, 10 elements) at fixed
    0.2 ms steps (the reference: on the 30-element beam 0.25 ms steps are within 0.01 mm of
    0.125 ms over this span, results/ancf/step_control.md), fixed 1 ms steps and three tolerances."""
    s, model, problem = rubber("beam.layers=3", "locking.treatment=sri", "beam.continuity=surface-shear",
                               f"analysis.end_time={END}", "analysis.output_step=0.01")
    options = DynamicOptions.from_scene(s)
    q0 = model.initial_free_coordinates()

    def run(**changes):
        trajectory = integrate_generalized_alpha(problem, q0, np.zeros_like(q0), replace(options, **changes))
        assert trajectory.converged, trajectory.message
        tips = np.array([position(model.beam, model.coordinates(q, t), tip_point(s))
                         for t, q in zip(trajectory.t, trajectory.q)])
        return trajectory, tips
    out = {"reference": run(adaptive=False, time_step=2e-4), "fixed 1 ms": run(adaptive=False, time_step=1e-3)}
    out.update({rtol: run(rtol=rtol) for rtol in (1e-4, 1e-5, 1e-6)})
    return out


def error(runs, key):
    return float(np.abs(runs[key][1] - runs["reference"][1]).max())


def test_the_tip_error_falls_with_the_tolerance(runs):
    errors = [error(runs, rtol) for rtol in (1e-4, 1e-5, 1e-6)]
    assert errors[0] > errors[1] > errors[2] > 0.0, errors
    # measured (10 elements, 0-0.2 s, rho_inf 0): 0.52, 0.21, 0.12 mm; 1 mm at rtol 1e-4 would be a regression
    assert errors[0] < 1e-3 and errors[1] < 3e-4


def test_tighter_tolerances_take_more_steps_and_fixed_steps_stay_available(runs):
    steps = [runs[rtol][0].steps for rtol in (1e-4, 1e-5, 1e-6)]
    assert steps[0] < steps[1] < steps[2], steps
    fixed = runs["fixed 1 ms"][0]
    assert fixed.steps == round(END / 1e-3) and fixed.rejected_steps == 0
    assert error(runs, "fixed 1 ms") < 1e-4        # measured 0.07 mm (rho_inf 0): second order at 1 ms


def test_radau_meets_the_same_tolerance_to_the_same_order(runs):
    """Radau IIA with the same norm at rtol 1e-5: as close to the reference as generalized-alpha."""
    s, model, problem = rubber("beam.layers=3", "locking.treatment=sri", "beam.continuity=surface-shear",
                               f"analysis.end_time={END}", "analysis.output_step=0.01", "analysis.rtol=1e-5")
    q0 = model.initial_free_coordinates()
    trajectory = integrate_radau(problem, q0, np.zeros_like(q0), DynamicOptions.from_scene(s))
    assert trajectory.converged, trajectory.message
    tips = np.array([position(model.beam, model.coordinates(q, t), tip_point(s))
                     for t, q in zip(trajectory.t, trajectory.q)])
    assert np.abs(tips - runs["reference"][1]).max() < 3 * max(error(runs, 1e-5), 1e-5)


