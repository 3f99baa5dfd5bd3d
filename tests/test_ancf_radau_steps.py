"""What sets Radau IIA's step: the error estimate where nothing else does, and ``analysis.max_step``.

The one-layer pendulum scene (planar, 4 elements) over 0.3 s, while it falls from rest.
Measured at this code (docs/ancf.md "What sets the step"; results/ancf/radau_plane.md for
the whole second): without a step limit, rtol 1e-3 and 1e-5 take 12-14 and 19 steps (two
machines), the error estimate setting 16 of the 19 proposals at 1e-5 (the Newton-rate cap
9-11 of 12-14 at 1e-3); with the scene's 5 ms limit (rtol 1e-4, 62 steps) the limit sets
60 proposals.  Out of the plane, round-off alone seeds a motion of about 1e-19 m; the
planarity test seeds it itself (an out-of-plane velocity of SEED m/s or 1/s on every
coordinate that moves material out of the plane), so that it asserts growth, not a
round-off path: with the limit the seeded motion is 2.2e-13 m at 0.3 s, without it (16
steps, up to 36 ms) 2.3e-5 m.
"""
from __future__ import annotations

import dataclasses
from types import SimpleNamespace
from unittest import mock

import numpy as np
import pytest

from ancf.model import DynamicProblem, build_model
from ancf.solvers.error_norm import ErrorNorm
from ancf.solvers import radau
from ancf.solvers.radau import STEP_LIMITS, integrate_radau
from ancf.solvers.time_integration import DynamicOptions
from benchmarks.radau_plane import WINDOW, ConvergedNewton, growth_rate, out_of_plane_mask
from scene import SceneError

from ancf_helpers import scene

END = 0.3
SEED = 1e-12          # m/s (1/s for the gradients): the out-of-plane velocity of the planarity runs


@pytest.fixture(scope="module")
def pendulum():
    """The scene's runs over END s: ``run(v0, **option changes)``, the scene's and three
    unlimited tolerances' ``runs``, the ``seeded`` planarity runs, and ``out_of_plane(q)``."""
    s = scene("pendulum", f"analysis.end_time={END}", "lines.0.times=[]")
    model = build_model(s, dynamic=True)
    problem = DynamicProblem(model)
    q0 = model.initial_free_coordinates()
    options = DynamicOptions.from_scene(s)
    mask = out_of_plane_mask(model)
    size = ErrorNorm(problem, 1.0, 0.0).size

    def run(v0=np.zeros_like(q0), **changes):
        trajectory = integrate_radau(problem, q0, v0, dataclasses.replace(options, **changes))
        assert trajectory.converged, trajectory.message
        return trajectory

    return SimpleNamespace(
        run=run, options=options, mask=mask, out_of_plane=lambda q: size(np.where(mask, q, 0.0)),
        runs={"scene": run(), **{rtol: run(rtol=rtol, max_step=np.inf) for rtol in (1e-3, 1e-4, 1e-5)}},
        seeded={"capped": run(SEED * mask), "uncapped": run(SEED * mask, max_step=np.inf)})


def test_the_scene_limits_radau_steps_to_5_ms():
    options = DynamicOptions.from_scene(scene("pendulum"))
    assert options.adaptive and options.max_step == 5e-3


def test_no_limit_and_fixed_steps_leave_the_step_unbounded():
    assert DynamicOptions.from_scene(scene("pendulum", "analysis.max_step=0")).max_step == np.inf
    fixed = DynamicOptions.from_scene(scene("pendulum", "analysis.adaptive=false"))
    assert fixed.max_step == np.inf                      # fixed steps are analysis.time_step


def test_a_negative_step_limit_is_refused():
    with pytest.raises(SceneError, match="analysis.max_step"):
        scene("pendulum", "analysis.max_step=-1e-3")


def test_every_proposed_step_has_one_reason(pendulum):
    for trajectory in pendulum.runs.values():
        assert set(trajectory.step_limits) == set(STEP_LIMITS)
        # each accepted step proposes the next one (the last step's proposal is counted too)
        assert sum(trajectory.step_limits.values()) == trajectory.steps


def test_where_the_error_sets_the_step_a_looser_tolerance_takes_fewer_steps(pendulum):
    loose, tight = pendulum.runs[1e-3], pendulum.runs[1e-5]
    assert tight.step_limits["error"] > 0.7 * tight.steps         # measured 16 of 19
    assert loose.steps < tight.steps, (loose.steps, tight.steps)   # measured 12-14 and 19


def test_the_step_limit_keeps_the_planar_pendulum_in_its_plane(pendulum):
    scene_run, seeded = pendulum.runs["scene"], pendulum.seeded
    assert max(scene_run.step_sizes) <= pendulum.options.max_step * (1 + 1e-12)
    assert scene_run.step_limits["max_step"] > 0.8 * scene_run.steps
    capped, uncapped = (pendulum.out_of_plane(seeded[k].q[-1]) for k in ("capped", "uncapped"))
    assert capped < 1e3 * SEED * END                    # measured 2.2e-13 m: the seed's drift
    # what the limit prevents: the same tolerance without it (measured 2.3e-5 m)
    assert uncapped > 1e3 * capped, (capped, uncapped)


def test_what_grows_at_large_steps_is_the_unconverged_newton_iteration_not_the_collocation(pendulum):
    """At fixed 20 ms steps from an out-of-plane velocity of 1e-6 m/s: Radau's own iteration grows
    the out-of-plane motion (measured 19.7 1/s over 0.05-0.25 s), the same steps with the Newton
    iteration converged a million times tighter drift like every resolved run (6.8 1/s;
    results/ancf/radau_plane.md)."""
    assert WINDOW[1] < END

    def rate(stages):
        with mock.patch.object(radau, "Stages", stages):
            trajectory = pendulum.run(1e-6 * pendulum.mask, adaptive=False, time_step=2e-2, max_step=np.inf)
        return growth_rate(trajectory.t, [pendulum.out_of_plane(q) for q in trajectory.q])

    assert rate(radau.Stages) > 12.0                    # measured 19.7 1/s
    assert rate(ConvergedNewton) < 8.0                  # measured 6.8 1/s: a drift, no growth
