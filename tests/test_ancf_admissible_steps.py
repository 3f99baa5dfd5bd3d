"""Generalized-alpha accepts no state with J <= 0: not at the end of a step, not at an output
time inside one.

Its Newton iteration evaluates the force at the balance point (1 - af) q1 + af q0 only, so
before the check a step could end beyond the admissible region while its balance point
stayed inside.  A one-degree-of-freedom oscillator q'' + q = 0, q(0) = 0, q'(0) = 1 whose
"J" is 1 - q / LIMIT (inadmissible for q > LIMIT) shows it: q = sin t crosses LIMIT at
t* = asin(LIMIT) and the run must stop there, with every reported state admissible.
"""
from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp

from ancf.solvers import generalized_alpha as dynamics
from ancf.element.admissible import InadmissibleState, check_admissible
from ancf.solvers.generalized_alpha import DynamicOptions, integrate_generalized_alpha

LIMIT = 0.5


class Oscillator:
    """M q'' + K q = 0 with M = K = 1; a state with q > LIMIT is not one."""
    mass = sp.csr_matrix(np.ones((1, 1)))

    def force(self, q, t):
        check_admissible(np.array([1.0 - q[0] / LIMIT]))
        return np.asarray(q, float).copy()

    def force_and_stiffness(self, q, t):
        return self.force(q, t), sp.csr_matrix(np.ones((1, 1)))

    def magnitude(self, q):
        return np.abs(q)


def run(step, interpolated=False):
    times = np.arange(0.0, 1.0 + 1e-12, step / 3 if interpolated else step)   # outputs inside steps, or at their ends
    options = DynamicOptions(end_time=1.0, time_step=step, adaptive=False, rtol=1e-4, atol=1e-6, rho_inf=0.5,
                             output_times=tuple(times), min_step=1e-3 * step)
    return integrate_generalized_alpha(Oscillator(), np.zeros(1), np.ones(1), options)


STEPS = [0.037, 0.041, 0.05, 0.06, 0.07]


@pytest.mark.parametrize("interpolated", [False, True], ids=["step ends", "inside steps"])
def test_no_reported_state_is_inadmissible_and_the_run_stops_at_the_boundary(interpolated):
    for step in STEPS:
        trajectory = run(step, interpolated)
        assert not trajectory.converged and "J <= 0" in trajectory.message
        assert trajectory.q.max() <= LIMIT, step
        assert trajectory.final_time <= np.arcsin(LIMIT) + 2e-3      # GA's q(t) is sin t to O(h^2)


def test_without_the_check_an_accepted_step_ends_beyond_the_boundary(monkeypatch):
    """The test above can fail: without the end-of-step check some step lands past LIMIT."""
    monkeypatch.setattr(dynamics, "_check_step", lambda *args: None)
    assert any(run(step).q.max() > LIMIT for step in STEPS)


def test_an_inadmissible_state_is_reported_as_such():
    with pytest.raises(InadmissibleState):
        Oscillator().force(np.array([0.6]), 0.0)


def test_an_inadmissible_output_state_is_a_recorded_failure_not_a_traceback(monkeypatch):
    """Post-processing meets an output state with J <= 0 (e.g. a dense-output state of Radau,
    whose interpolants are not checked): the run ends not converged, saying when and why."""
    from ancf.run import dynamics as dynamics_run
    from ancf.model import DynamicProblem
    from ancf_helpers import scene
    energy = DynamicProblem.energy

    def refuse_late(self, q, v, t):
        if t > 0.01:
            raise InadmissibleState("J <= 0 at 1 integration point(s)")
        return energy(self, q, v, t)
    monkeypatch.setattr(DynamicProblem, "energy", refuse_late)
    from scene.progress import bar
    result = dynamics_run.run_dynamic(scene("pendulum", "analysis.end_time=0.02", "lines.0.times=[]",
                                            "analysis.output_step=0.005"), bar(1.0, "", "", False))
    assert result["converged"] is False and result["tip_displacement"] is None
    assert "the output state at t = 0.015 s is inadmissible: J <= 0" in result["message"]
