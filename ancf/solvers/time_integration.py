"""What both time integrators of M q'' + F(q, t) = 0 share (SPEC sections 5 and 6).

The penalty makes the volumetric modes very stiff, so only implicit schemes
are used.  Two are offered (:data:`ancf.solvers.INTEGRATORS`), with one
interface (:class:`DynamicOptions` in, :class:`Trajectory` out):

* :func:`ancf.solvers.generalized_alpha.integrate_generalized_alpha`: Chung &
  Hulbert (1993), second order, numerical dissipation controlled by the spectral
  radius at infinity rho_inf; Newton with the exact tangent; fixed or adaptive
  steps with the Zienkiewicz-Xie local error estimate.  Adaptive steps end on
  the output times, so every reported state is a computed one: a state
  interpolated inside a step carries the unresolved stiff modes' error into J
  and the stresses (docs/ancf.md "Step control").
* :func:`ancf.solvers.radau.integrate_radau`: Radau IIA of order 5 with error control.

A step in which any integration point reaches J <= 0 (or that produces a
non-finite value: force, Newton correction, state or error estimate; or whose
Newton iteration fails) is rejected and retried with a smaller step.  For
generalized-alpha, whose Newton iteration evaluates the force only at the
balance point (1 - af) q1 + af q0, that includes the accepted end-of-step
state q1 and every output state interpolated inside the step: each must have
J > 0 before the step is accepted (:func:`admissibility`); below
``min_step`` the integration stops with a clear message, and the trajectory
holds only what was computed before.  An initial state that is inadmissible
or not finite stops the run before its first step, in the same way.

Both integrators take ``monitor(t, newton=iterations so far)``, called after
every accepted step (a progress bar).
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from ancf.element.admissible import InadmissibleState, check_admissible

from .linear import SparseSolver


@dataclass(frozen=True)
class DynamicOptions:
    """The scene's dynamics keys (``[analysis]``; their defaults are the schema's,
    scene/definition.py) and the integrators' limits that no scene sets."""

    end_time: float
    time_step: float                 # initial step (the step, when not adaptive)
    adaptive: bool
    rtol: float                      # local error tolerances (ancf.solvers.error_norm)
    atol: float
    rho_inf: float                   # generalized-alpha spectral radius at infinity
    output_times: tuple = ()         # where the trajectory is reported (end_time if empty)
    min_step: float = 1e-9
    max_step: float = np.inf         # analysis.max_step (0 there: no limit)
    radau_newton: str = "simplified"  # analysis.radau_newton: Radau's stage iteration
    max_steps: int = 1_000_000
    max_iterations: int = 8          # Newton iterations per step before the step is cut

    @classmethod
    def from_scene(cls, scene: dict, extra_times=()) -> "DynamicOptions":
        """The options of a resolved scene: output every ``analysis.output_step`` from 0 to
        ``end_time`` (always included), and at ``extra_times`` (the lines' times)."""
        a = scene["analysis"]
        end, step = a["end_time"], a["output_step"]
        grid = np.arange(0.0, end + 0.5 * step, step)
        times = np.unique(np.concatenate([np.clip(grid, 0.0, end), [end], np.asarray(extra_times, float)]))
        return cls(end_time=end, time_step=a["time_step"], adaptive=a["adaptive"], rtol=a["rtol"],
                   atol=a["atol"], rho_inf=a["rho_inf"], output_times=tuple(times),
                   max_step=(a["max_step"] or np.inf) if a["adaptive"] else np.inf,
                   radau_newton=a["radau_newton"])


@dataclass
class Trajectory:
    t: np.ndarray                    # output times reached
    q: np.ndarray                    # (len(t), n)
    v: np.ndarray                    # (len(t), n)
    converged: bool = True
    message: str = "converged"
    steps: int = 0                   # accepted steps
    rejected_steps: int = 0
    newton_iterations: int = 0
    factorizations: int = 0
    final_time: float = 0.0
    wall_time_s: float = 0.0
    step_sizes: list = field(default_factory=list)
    stopped_by: int | None = None    # the signal that interrupted the run (scene.interruption)


class StepFailed(Exception):
    """A step that must be retried with a smaller step size."""


def output_grid(options: DynamicOptions) -> np.ndarray:
    times = np.asarray(options.output_times, float)
    if times.size == 0:
        times = np.array([options.end_time])
    return np.unique(np.clip(times, 0.0, options.end_time))


def hermite(t0, q0, v0, t1, q1, v1, t):
    """Cubic Hermite interpolation of (q, v) between two accepted states."""
    h = t1 - t0
    s = (t - t0) / h
    h00, h10, h01, h11 = 2 * s**3 - 3 * s**2 + 1, s**3 - 2 * s**2 + s, -2 * s**3 + 3 * s**2, s**3 - s**2
    d00, d10, d01, d11 = (6 * s**2 - 6 * s) / h, 3 * s**2 - 4 * s + 1, (-6 * s**2 + 6 * s) / h, 3 * s**2 - 2 * s
    q = h00 * q0 + h10 * h * v0 + h01 * q1 + h11 * h * v1
    v = d00 * q0 + d10 * v0 + d01 * q1 + d11 * v1
    return q, v


class _Recorder:
    """Collects the trajectory at the output times as accepted steps pass them."""

    def __init__(self, times, q0, v0):
        self.times, self.index = times, 0
        self.t, self.q, self.v = [], [], []
        self.record(0.0, q0, v0, 0.0, q0, v0)

    def next_after(self, t) -> float:
        """The first output time later than t (inf if none)."""
        later = self.times[self.index:]
        later = later[later > t + 1e-12 * max(1.0, t)]
        return float(later[0]) if later.size else np.inf

    def pending(self, t1) -> np.ndarray:
        """The output times not yet recorded up to ``t1`` (those a step to t1 would record)."""
        later = self.times[self.index:]
        return later[later <= t1 + 1e-12 * max(1.0, t1)]

    def record(self, t0, q0, v0, t1, q1, v1):
        while self.index < self.times.size and self.times[self.index] <= t1 + 1e-12 * max(1.0, t1):
            tk = self.times[self.index]
            if t1 == t0:
                qk, vk = q1, v1
            else:
                qk, vk = hermite(t0, q0, v0, t1, q1, v1, tk)
            self.t.append(tk)
            self.q.append(qk)
            self.v.append(vk)
            self.index += 1

    def state(self) -> dict:
        """The outputs recorded so far, for a checkpoint (:meth:`restore` takes it back)."""
        n = len(self.q[0]) if self.q else 0
        return {"index": self.index, "t": np.array(self.t, float), "q": np.array(self.q).reshape(-1, n),
                "v": np.array(self.v).reshape(-1, n)}

    def restore(self, state: dict) -> None:
        self.index = int(state["index"])
        self.t, self.q, self.v = list(state["t"]), list(state["q"]), list(state["v"])

    def trajectory(self, **stats) -> Trajectory:
        n = len(self.q[0]) if self.q else 0
        return Trajectory(np.array(self.t), np.array(self.q).reshape(-1, n),
                          np.array(self.v).reshape(-1, n), **stats)


def admissibility(problem):
    """``check(q, t)``: raises InadmissibleState unless J > 0 at every volume integration point.

    A model's own J evaluation where the problem has one (no force is formed: a fraction
    of a Newton iteration's cost); otherwise the force, which raises where the state is
    not one."""
    model = getattr(problem, "model", None)
    if model is not None and hasattr(model, "elastic"):
        def check(q, t):
            check_admissible(model.elastic.jacobians(model.displacements(q, t)))
        return check
    return problem.force


def initial_acceleration(problem, q0, t0=0.0):
    """a0 = -M^-1 F(q0, t0); raises InadmissibleState where it is not finite."""
    solve = SparseSolver(symmetric=True).factor(problem.mass)
    a = solve(-problem.force(q0, t0))
    if not np.all(np.isfinite(a)):
        raise InadmissibleState("the initial acceleration is not finite")
    return a


def initial_state_problem(q0, v0) -> str:
    """Why (q0, v0) cannot start a run, or '' (see :func:`stopped_at_start`)."""
    if not (np.all(np.isfinite(q0)) and np.all(np.isfinite(v0))):
        return "the initial state is not finite"
    return ""


def stopped_at_start(q0, v0, reason, start) -> Trajectory:
    """The trajectory of a run that cannot start: the initial state, not converged."""
    return _Recorder(np.array([0.0]), q0, v0).trajectory(
        converged=False, message=f"the initial state is inadmissible: {reason}", final_time=0.0,
        wall_time_s=time.perf_counter() - start)
