"""Radau IIA with a tangent per stage (``analysis.radau_newton = "full"``,
ancf.solvers.radau_coupled): the same collocation solution, a planar beam kept in its plane
at the steps its error allows, and a step count that falls with the tolerance.

Measured at this code (docs/ancf.md "What sets the step"; results/ancf/radau_plane.md,
section "coupled"): on the one-layer pendulum seeded out of its plane with SEED m/s the
motion grows at 6.8 1/s with the full iteration at fixed 30 ms steps and error-controlled
(steps up to 37.7 ms), the rate of every resolved run, against 103 and 82 1/s with the
simplified one.  On the one-layer rubber cantilever over the second rtol 1e-3, 1e-4 and
1e-5 take 115, 123 and 146 steps, 11, 13 and 7 of them rejected (9.6 % at most), the error
estimate setting 88 of the 146 proposals at 1e-5; over 0.3 s the tip is within 0.08 mm of
generalized-alpha's fixed 0.125 ms steps at rtol 1e-4.
"""
from __future__ import annotations

import numpy as np
import pytest

from ancf.solvers.error_norm import ErrorNorm
from ancf.solvers.time_integration import DynamicOptions
from benchmarks.radau_plane import PENDULUM, WINDOW, growth_rate, out_of_plane_mask
from benchmarks.step_control import Case
from scene import SceneError

from ancf_helpers import scene

SEED = 1e-12          # m/s (1/s for the gradients): the out-of-plane velocity of the planarity runs
RUBBER = ("rubber_cantilever", ["analysis.max_step=0"])    # the one-layer scene, no step limit
UNLIMITED = dict(adaptive=True, time_step=1e-3, max_step=np.inf)


def converged(case, *args, **changes):
    trajectory, tips = case.run(*args, **changes)
    assert trajectory.converged, trajectory.message
    return trajectory, tips


def test_the_scene_key_chooses_the_iteration_and_refuses_another():
    assert DynamicOptions.from_scene(scene("pendulum", "analysis.radau_newton=full")).radau_newton == "full"
    assert DynamicOptions.from_scene(scene("pendulum")).radau_newton == "simplified"
    with pytest.raises(SceneError, match="analysis.radau_newton"):
        scene("pendulum", "analysis.radau_newton=exact")


def test_both_iterations_converge_to_the_same_collocation_solution():
    """At fixed 2 ms steps, where the simplified iteration converges too, the tips differ by
    what the Newton tolerance leaves, not by the step's own error: a wrong stage equation
    would be off by far more."""
    case = Case("pendulum (scene)", 0.1, ("pendulum", ["lines.0.times=[]"]))
    fixed = dict(adaptive=False, time_step=2e-3, max_step=np.inf)
    (_, simplified), (_, full) = converged(case, "radau", **fixed), converged(case, "radau", radau_newton="full", **fixed)
    assert np.abs(full - simplified).max() < 1e-6                # m; measured 3.5e-10


def test_the_full_iteration_keeps_the_planar_pendulum_in_its_plane_at_large_steps():
    case = Case("pendulum (scene)", WINDOW[1] + 0.05, PENDULUM)
    mask = out_of_plane_mask(case.model)
    size = ErrorNorm(case.problem, 1.0, 0.0).size

    def rate(**changes):
        trajectory, _ = converged(case, "radau", v0=SEED * mask, radau_newton="full", **changes)
        return trajectory, growth_rate(trajectory.t, [size(np.where(mask, q, 0.0)) for q in trajectory.q])
    assert rate(adaptive=False, time_step=3e-2, max_step=np.inf)[1] < 10.0     # measured 6.8 1/s (simplified 103)
    controlled, growth = rate(rtol=1e-4, **UNLIMITED)
    assert max(controlled.step_sizes) > 3e-2 and growth < 10.0               # 37.7 ms, 6.8 1/s (simplified 82)


@pytest.fixture(scope="module")
def rubber():
    """The one-layer rubber cantilever over the second at three tolerances, full iteration."""
    case = Case("rubber (scene)", 1.0, RUBBER)
    return {rtol: converged(case, "radau", rtol=rtol, radau_newton="full", **UNLIMITED)[0]
            for rtol in (1e-3, 1e-4, 1e-5)}


def test_with_the_full_iteration_a_looser_tolerance_takes_fewer_steps(rubber):
    assert rubber[1e-3].steps < 0.9 * rubber[1e-5].steps       # measured 115 against 146
    assert rubber[1e-5].step_limits["error"] > 0.5 * rubber[1e-5].steps     # 88 of 146
    for trajectory in rubber.values():
        # at most 9.6 % measured; the simplified iteration rejected 27 % at commit 2da63d6
        assert trajectory.rejected_steps < 0.15 * (trajectory.steps + trajectory.rejected_steps)


def test_the_full_iteration_is_accurate_against_a_fine_run():
    """Against generalized-alpha at fixed 0.125 ms steps over 0.3 s: the tip within 0.08 mm
    measured (in the plane; out of it both stay at zero)."""
    case = Case("rubber (scene)", 0.3, RUBBER)
    _, fine = converged(case, "generalized-alpha", adaptive=False, time_step=1.25e-4, max_step=np.inf)
    _, full = converged(case, "radau", rtol=1e-4, radau_newton="full", **UNLIMITED)
    assert np.abs(full - fine).max() < 5e-4                     # m


def test_without_a_penalty_the_full_iteration_solves_the_plain_ode():
    """St. Venant-Kirchhoff has no volumetric penalty: the stages have no pressure (the ODE
    alone), and both iterations again agree at small steps."""
    case = Case("pendulum, svk", 0.05, ("pendulum", ["lines.0.times=[]", "material.model=saint-venant-kirchhoff",
                                                     "locking.treatment=full"]))
    assert case.problem.penalty_weights() is None
    fixed = dict(adaptive=False, time_step=2e-3, max_step=np.inf)
    (_, simplified), (_, full) = converged(case, "radau", **fixed), converged(case, "radau", radau_newton="full", **fixed)
    assert np.abs(full - simplified).max() < 1e-6
