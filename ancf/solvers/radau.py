"""Radau IIA of order 5 for M q'' + F(q, t) = 0, after Hairer & Wanner's RADAU5.

Reference: E. Hairer, G. Wanner, *Solving Ordinary Differential Equations II*,
2nd ed., Springer 1996, Sec. IV.8 ("Implementation of implicit Runge-Kutta
methods"), and the Fortran code RADAU5 described there.  The names below
(FNEWT, THET, FACCON, ...) are RADAU5's.

The method
----------
The 3-stage Radau IIA collocation method, c = ((4 - sqrt 6)/10, (4 + sqrt 6)/10, 1),

    A = [ (88 - 7 s6)/360      (296 - 169 s6)/1800   (-2 + 3 s6)/225 ]
        [ (296 + 169 s6)/1800  (88 + 7 s6)/360       (-2 - 3 s6)/225 ]     b = last row of A,
        [ (16 - s6)/36         (16 + s6)/36          1/9             ]

order 5, L-stable and stiffly accurate (y1 = y0 + Z3), is applied to the
first-order system in mass-matrix form

    B y' = f(t, y),   y = (q, v),   B = diag(I, M),   f = (v, -F(q, t)),

whose Jacobian is J = [[0, I], [-K, 0]], K = dF/dq.  M^-1 never appears.  The
penalty of the locking treatment is carried in its mixed, index-1 form, the
pressure at the treatment's points an algebraic unknown with 0 = g(q) - p/k:
what the stages solve, and why, is :mod:`ancf.solvers.radau_stages` (the
simplified Newton iteration on W = (T^-1 x I) Z, one real and one complex
banded system per step, each condensed to n unknowns), or, with
``analysis.radau_newton = "full"``, :mod:`ancf.solvers.radau_coupled` (Newton with
a tangent per stage and iteration: one coupled banded system of 3n unknowns).  Starting values: zero
for the first step, otherwise the previous step's collocation polynomial
extrapolated, the pressures at the previous step's end.

Error estimate ("Error estimation" in Sec. IV.8).  With the embedded
order-3 formula err~ = gamma0 h f(y0) + sum e_i Z_i, gamma0 = 1/gamma (e from
the order conditions, below), the estimate filtered for the stiff components
is err = (B - h gamma0 J)^-1 B err~: one more real solve with the factored
matrix.  err~ grows like h |lambda| on stiff components (their force is large
even where their amplitude is far below the tolerance); the filter keeps the
estimate bounded, so that steps of many fast periods are accepted.  On the first step and after a rejection, an estimate
err >= 1 is refined once with f evaluated at y0 + err in place of f(y0).

Step size.  h_new = h / max(1/8, min(5, err^(1/4) / fac)) with
fac = 0.9 (1 + 2 NIT)/(NEWT + 2 NIT), and from the second accepted step on
the predictive controller of Gustafsson (1994),
h_new = h / max(.., (h_acc/h) (err^2/err_acc)^(1/4) / 0.9), whichever is
smaller.  The iteration matrices are kept (and h left unchanged) when the
Newton rate THETA stayed below THET = 0.001 and 1 <= h_new/h <= 1.2.

Where the Jacobian is frozen: a change to RADAU5, which takes it at the
step's start.  Here it is taken at the step's predicted middle, y0 + u(t0 +
h/2) from the last step's collocation polynomial (at the start for the first
step, or where that prediction is inadmissible), the point nearest to all
three stages: when the sections rotate within a step the stage Jacobians
differ by O(h) from the start's and the simplified Newton rate grows with
the step, and the middle halves that mismatch.  A new one is evaluated for a
step after a rate above THET and after every rejection (the middle has moved).

A second change: h_new <= max(h, h sqrt(NEWTON_RATE / THETA)), a step that
the last Newton rate says would converge slowly is not proposed (the rate
grows like h^2 when the sections rotate within a step); it stops the step's
growth, never shrinks it.  With the pressure an unknown and the Jacobian at
the middle the simplified iteration's steps on the beams are still set by it,
not by the error estimate, at every tolerance of the studies; with a tangent
per stage the error estimate sets most of them at rtol 1e-5 (docs/ancf.md
"What sets the step").

A third: a step at which Newton failed sets a ceiling, h_new <= CEILING h_fail,
that rises by CEILING_GROWTH with every accepted step; without it the error
estimate, which allows far larger steps, takes h straight back to where
Newton failed (about one step in five rejected on the rubber whip, one in
ten with it).

Tolerances.  Like RADAU5 (ITOL = 0), the user tolerances are converted to
rtol' = 0.1 rtol^(2/3), atol' = atol rtol'/rtol, because the estimate is of
order 3 while the method is of order 5.  The norm is generalized-alpha's
(:mod:`ancf.solvers.error_norm`): the RMS error of the material points' positions
against atol' + rtol' ||e||, a velocity error counting like the position
error it produces over the time ``velocity_scale`` = t_v, default 1 ms.
RADAU5's own norm, an RMS over the 2n components of y weighted by
atol' + rtol' |y_i| (t_v = 1 s: atol in m and in m/s alike), makes the
velocities of the volumetric modes (omega ~ 1e5 rad/s, amplitudes far below
any position tolerance) dominate, and the pendulum then needs steps of 1e-5 s;
t_v should be about 1/omega of the fastest motion one wants resolved (the
pendulum's bending modes of interest are below 1e3 rad/s).  t_v -> 0 leaves
the positions only, as the generalized-alpha estimate does.

Failures.  A step in which ``force`` raises
:class:`ancf.element.admissible.InadmissibleState` (J <= 0), the Newton iteration
diverges or does not converge, a factorization is singular, or a value is not
finite, is rejected and retried with h/2 (RADAU5's "unexpected step
rejection"); the state after a step must itself be admissible before the step
is accepted.  Below ``options.min_step`` the integration stops with
``converged = False`` and a message saying where and why; so does an initial
state that is inadmissible or not finite, before the first step.

Dense output.  The trajectory at ``output_grid(options)`` comes from the
collocation polynomials (q and v) of each accepted step: degree 3 through
y0 and the three stages, O(h^4) inside a step, the step's values at its ends.  With
``options.adaptive = False`` the step is ``options.time_step`` throughout
(no error control), for convergence studies.

``Trajectory.factorizations`` counts factorizations of the pair of iteration
matrices (one real, one complex); ``Trajectory.jacobian_evaluations`` (an
extra attribute) the calls of ``force_and_stiffness``; ``Trajectory.step_limits``
(another, empty with fixed steps) how often each of :data:`STEP_LIMITS` set the
step proposed after an accepted step: the error estimate, the Newton-rate cap,
the ceiling after a Newton failure, ``options.max_step`` (``analysis.max_step``)
or the rule that a step after a rejection does not grow.

Why ``analysis.max_step`` matters here: the error estimate and the Newton
convergence test cannot see a motion far below the tolerance, and at large
steps the simplified Newton iteration leaves such a motion unconverged (on the
planar pendulum its out-of-plane part contracts by 0.7 per iteration at 20 ms
and diverges at 30 ms while the in-plane part converges), so that what it leaves
grows and the beam leaves its plane early; the collocation solution itself does
not amplify it, and the full iteration, which converges every part, keeps the
plane without a limit (docs/ancf.md "What sets the step", from
``python -m benchmarks.radau_plane``).
"""
from __future__ import annotations

import time

import numpy as np

from ancf.element.admissible import InadmissibleState
from scene.interruption import stopped_message

from .radau_coupled import CoupledStages
from .radau_stages import NewtonFailed, Stages
from .radau_tableau import C, collocation_weights
from .time_integration import (DynamicOptions, Trajectory, _Recorder, initial_state_problem,
                               output_grid, stopped_at_start)

THET = 0.001               # recompute the Jacobian when the Newton rate exceeded this
QUOT1, QUOT2 = 1.0, 1.2    # keep h and the factorizations when h_new/h is in this range
SAFE = 0.9
FACMIN, FACMAX = 0.2, 8.0  # bounds on h_new/h
CEILING, CEILING_GROWTH = 0.8, 1.02   # after a Newton failure at h: h_new <= 0.8 h, rising 2 % a step
NEWTON_RATE = 0.05          # cap h_new by the Newton rate; see the docstring
#: what set the step proposed after an accepted step (``Trajectory.step_limits`` counts them)
STEP_LIMITS = ("error", "newton rate", "ceiling", "max_step", "rejection")


class _DenseRecorder(_Recorder):
    """The output times passed by a step, from its collocation polynomial."""

    def record_step(self, t0, h, y0, Z):
        t1 = t0 + h
        due = []
        while self.index + len(due) < self.times.size and \
                self.times[self.index + len(due)] <= t1 + 1e-12 * max(1.0, t1):
            due.append(self.times[self.index + len(due)])
        if due:
            s = np.minimum((np.array(due) - t0) / h, 1.0)
            Y = y0 + np.tensordot(collocation_weights(s), Z, 1)
            self.t.extend(due)
            self.q.extend(Y[:, 0])
            self.v.extend(Y[:, 1])
            self.index += len(due)


class _StepSize:
    """RADAU5's step-size proposals, with Gustafsson's predictive controller."""

    def __init__(self, nit):
        self.nit, self.h_acc, self.err_acc = nit, None, None
        self.ceiling = np.inf       # below the last step Newton failed at, rising slowly

    def newton_failed(self, h):
        self.ceiling = min(self.ceiling, CEILING * h)

    def quotient(self, err, newt):
        """h / h_new from the error alone; the safety factor shrinks with the Newton iterations."""
        fac = min(SAFE, SAFE * (2 * self.nit + 1) / (newt + 2 * self.nit))
        return max(1.0 / FACMAX, min(1.0 / FACMIN, err ** 0.25 / fac))

    def accepted(self, h, err, newt, theta):
        """The step proposed after an accepted one, and what set it (a key of STEP_LIMITS)."""
        quot = self.quotient(err, newt)
        if self.h_acc is not None:
            gustafsson = (self.h_acc / h) * (err ** 2 / self.err_acc) ** 0.25 / SAFE
            quot = max(quot, max(1.0 / FACMAX, min(1.0 / FACMIN, gustafsson)))
        self.h_acc, self.err_acc = h, max(1e-2, err)
        h_new, limit = h / quot, "error"
        if theta > THET and h * np.sqrt(NEWTON_RATE / theta) < h_new:   # "A second change" (module docstring)
            h_new, limit = max(h, h * np.sqrt(NEWTON_RATE / theta)), "newton rate"
        self.ceiling *= CEILING_GROWTH
        if max(h, self.ceiling) < h_new:
            h_new, limit = max(h, self.ceiling), "ceiling"
        return h_new, limit


def _jacobian_for_step(stages, y, t, h, p, previous):
    """The frozen Jacobian of a step of size h from (t, y, p): at the step's predicted middle
    (the last step's collocation polynomial at t + h/2), the point nearest to all three
    stages; at its start for the first step or where that prediction is inadmissible."""
    if previous is not None:
        Zp, hp = previous
        middle = np.tensordot(collocation_weights(np.array([1.0 + 0.5 * h / hp])), Zp, 1)[0] - Zp[2]
        try:
            stages.jacobian(y[0] + middle[0], t + 0.5 * h, p)
            return
        except InadmissibleState:
            pass
    try:
        stages.jacobian(y[0], t, p)
    except InadmissibleState as err:
        raise NewtonFailed(f"no Jacobian at the accepted state t = {t:.6g} s: {err}") from None


def integrate_radau(problem, q0, v0, options: DynamicOptions, velocity_scale: float = 1e-3,
                    monitor=None, long_run=None) -> Trajectory:
    """Radau IIA (order 5) for ``problem`` (see the module docstring for the method).

    ``velocity_scale`` (s): velocity errors are weighted like the position
    error they cause over this time (0: positions only).  Output at
    ``output_grid(options)`` from the collocation polynomial (dense output).

    ``long_run`` (:class:`scene.checkpoint.LongRun`): stop after an accepted step when a
    signal asked for it, checkpoint when due, and with ``long_run.resume`` continue from
    that state (:func:`_state`, :func:`_restore`): the same steps as without the stop.
    """
    start = time.perf_counter()
    rtol = 0.1 * options.rtol ** (2.0 / 3.0)
    iteration = CoupledStages if options.radau_newton == "full" else Stages
    stages = iteration(problem, rtol, options.atol * rtol / options.rtol, options.max_iterations, velocity_scale)
    control = _StepSize(options.max_iterations)
    y = np.stack([np.array(q0, float), np.array(v0, float)])
    reason = initial_state_problem(y[0], y[1])
    p = None
    try:
        if not reason:
            p = stages.consistent_pressure(y[0], 0.0)
            f0 = np.stack([y[1], -stages.jacobian(y[0], 0.0, p)])
    except (InadmissibleState, NewtonFailed) as err:
        reason = str(err)
    if reason:
        return stopped_at_start(y[0], y[1], reason, start)
    recorder = _DenseRecorder(output_grid(options), y[0], y[1])
    end, adaptive = options.end_time, options.adaptive
    t, h = 0.0, min(options.time_step, end, options.max_step)
    due = False                  # a new Jacobian for the next attempt (the first step has the start's)
    previous = None              # (Z, h) of the last accepted step: starting values
    first, reject = True, False
    message, converged, sizes, rejected = "converged", True, [], 0
    limits = dict.fromkeys(STEP_LIMITS, 0)
    resume = getattr(long_run, "resume", None)
    if resume is not None:
        t, h, y, f0, p, previous, first, reject, due, sizes, rejected, limits = _restore(
            resume, stages, control, recorder)

    def state():
        return _state(t, h, y, f0, p, previous, first, reject, due, sizes, rejected, limits,
                      stages, control, recorder)
    stopped = None
    while t < end * (1 - 1e-12):
        if len(sizes) + rejected >= options.max_steps:
            message, converged = f"stopped after {options.max_steps} steps at t = {t:.6g} s", False
            break
        sc = stages.scale(y)
        if previous is None:
            Z = np.zeros((3,) + y.shape)
        else:   # extrapolate the last collocation polynomial: u(t + c_i h) - y
            Zp, hp = previous
            Z = np.tensordot(collocation_weights(1.0 + C * h / hp), Zp, 1) - Zp[2]
        try:
            if due:
                _jacobian_for_step(stages, y, t, h, p, previous)
                due = False
            stages.factor(h)
            Z, P, newt, theta = stages.newton(t, h, y, Z, p, sc)
            err = stages.error(t, y, f0, Z, p, sc, first or reject) if adaptive else 0.0
            if err < 1.0:
                y1, p1 = y + Z[2], (None if P is None else P[2])
                # the new state must be admissible before it is accepted
                try:
                    f1 = stages.rhs(y1[0], y1[1], t + h, p1)[0]
                except (InadmissibleState, NewtonFailed) as fail:
                    raise NewtonFailed(f"state after the step: {fail}") from None
            failure = None
        except NewtonFailed as fail:
            err, failure = np.inf, fail
        if err < 1.0:
            h_new, limit = control.accepted(h, err, newt, theta)
            if options.max_step < h_new:
                h_new, limit = options.max_step, "max_step"
            if reject and h < h_new:
                h_new, limit = h, "rejection"     # no growth right after a rejection
            limits[limit] += 1
            recorder.record_step(t, h, y, Z)
            sizes.append(h)
            previous, first, reject, due = (Z, h), False, False, theta > THET
            t, y, f0, p = t + h, y1, f1, p1
            if monitor is not None:
                monitor(t, newton=stages.counts["newton_iterations"])
            if not adaptive:
                h_new = options.time_step
            if t + h_new / QUOT1 >= end:
                h = end - t
            elif not (adaptive and theta <= THET and QUOT1 <= h_new / h <= QUOT2):
                h = h_new    # otherwise keep h, and with it the factorizations
            if long_run is not None and long_run.after_step(t, state):
                stopped, converged = long_run.stopped_by, False
                message = stopped_message(stopped, t, dynamic=True)
                break
            continue
        # rejected: h/2 (or RADAU5's prediction) on failures; else by the error, by 10 on a first step
        rejected += 1
        reject = True
        if failure is not None:
            control.newton_failed(h)
            h *= failure.factor
            reason = str(failure)
        else:
            h = 0.1 * h if first else h / control.quotient(err, newt)
            reason = f"local error {err:.3g} x tolerance"
        if h < options.min_step:
            message, converged = (f"step size {h:.3g} s below min_step {options.min_step:g} s "
                                  f"at t = {t:.6g} s: {reason}"), False
            break
        # the Jacobian may be what failed, and the middle of the retried step has moved
        due = previous is not None
    trajectory = recorder.trajectory(
        converged=converged, message=message, final_time=t, steps=len(sizes), rejected_steps=rejected,
        stopped_by=stopped,
        newton_iterations=stages.counts["newton_iterations"], factorizations=stages.counts["factorizations"],
        wall_time_s=time.perf_counter() - start, step_sizes=sizes)
    trajectory.jacobian_evaluations = stages.counts["jacobian_evaluations"]
    trajectory.step_limits = limits if adaptive else {}
    return trajectory


def _state(t, h, y, f0, p, previous, first, reject, due, sizes, rejected, limits, stages, control, recorder):
    """Everything the driver's loop carries from one step to the next, for a checkpoint:
    the state and the step's controller, the last step's collocation polynomial, and
    where the frozen Jacobian was taken (it is evaluated there again on resume,
    :meth:`Stages.snapshot`)."""
    return {"integrator": "radau", "t": t, "h": h, "y": y, "f0": f0, "p": p,
            "previous": None if previous is None else {"Z": previous[0], "h": previous[1]},
            "first": first, "reject": reject, "due": due, "sizes": np.array(sizes, float),
            "rejected": rejected, "limits": dict(limits),
            "control": {"h_acc": control.h_acc, "err_acc": control.err_acc, "ceiling": control.ceiling},
            "stages": stages.snapshot(), "recorder": recorder.state()}


def _restore(state, stages, control, recorder):
    """The loop's variables from :func:`_state`, and the stages and controller as they were."""
    stages.resume(state["stages"])
    control.h_acc, control.err_acc, control.ceiling = (state["control"][k] for k in ("h_acc", "err_acc", "ceiling"))
    recorder.restore(state["recorder"])
    previous = None if state["previous"] is None else (state["previous"]["Z"], state["previous"]["h"])
    return (state["t"], state["h"], state["y"], state["f0"], state.get("p"), previous, state["first"],
            state["reject"], state["due"], list(state["sizes"]), state["rejected"], dict(state["limits"]))
