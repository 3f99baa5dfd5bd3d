"""Generalized-alpha (Chung & Hulbert 1993) for M q'' + F(q, t) = 0 (SPEC sections 5 and 6).

Second order, with numerical dissipation set by the spectral radius at infinity
rho_inf; Newton with the exact tangent, carrying the penalty's pressure from
iteration to iteration as the statics do (:mod:`ancf.solvers.statics`); fixed
steps, or adaptive ones with the Zienkiewicz-Xie local error estimate in the
material-point norm of :mod:`ancf.solvers.error_norm`.  Adaptive steps end on the
output times, so every reported state is a computed one (docs/ancf.md "Step
control").  What both integrators share -- options, trajectory, output times,
admissibility of states -- is :mod:`ancf.solvers.time_integration`'s.
"""
from __future__ import annotations

import time

import numpy as np

from ancf.element.admissible import InadmissibleState
from scene.interruption import stopped_message

from .error_norm import ErrorNorm
from .linear import SparseSolver
from .time_integration import (DynamicOptions, StepFailed, Trajectory, _Recorder, admissibility, hermite,
                               initial_acceleration, initial_state_problem, output_grid,
                               stopped_at_start)


def integrate_generalized_alpha(problem, q0, v0, options: DynamicOptions, monitor=None,
                                long_run=None) -> Trajectory:
    """Chung-Hulbert generalized-alpha for M a + F(q, t) = 0 (see the module docstring).

    Balance at the intermediate instants (alpha_m, alpha_f from rho_inf):

        M ((1 - am) a1 + am a0) + F((1 - af) q1 + af q0, t0 + (1 - af) h) = 0
        q1 = q0 + h v0 + h^2 ((1/2 - beta) a0 + beta a1)
        v1 = v0 + h ((1 - gamma) a0 + gamma a1)

    solved for q1 by Newton with the tangent (1 - am)/(beta h^2) M + (1 - af) K.
    Local error estimate (Zienkiewicz & Xie): h^2 (beta - 1/6) (a1 - a0), and
    for beta = 1/6 the step is fixed; its size is :class:`ancf.solvers.error_norm.ErrorNorm`'s,
    the RMS error of the material points' positions.

    ``long_run`` (:class:`scene.checkpoint.LongRun`): after each accepted step the run
    stops if a signal asked it to, and writes its checkpoint when one is due; with
    ``long_run.resume`` it continues from that state instead of (q0, v0) at t = 0, and
    takes the same steps the uninterrupted run takes, to the bit (docs/ancf.md "Long runs").
    """
    start = time.perf_counter()
    rho = options.rho_inf
    am, af = (2 * rho - 1) / (rho + 1), rho / (rho + 1)
    gamma, beta = 0.5 - am + af, 0.25 * (1 - am + af) ** 2
    M = problem.mass
    solver = SparseSolver(getattr(problem, "ordering", None), symmetric=True)
    q, v = np.array(q0, float), np.array(v0, float)
    reason = initial_state_problem(q, v)
    try:
        a = None if reason else initial_acceleration(problem, q, 0.0)
    except InadmissibleState as err:
        reason = str(err)
    if reason:
        return stopped_at_start(q, v, reason, start)
    recorder = _Recorder(output_grid(options), q, v)
    check = admissibility(problem)
    norm = ErrorNorm(problem, options.rtol, options.atol)
    stats = dict(steps=0, rejected_steps=0, newton_iterations=0, factorizations=0)
    t, h = 0.0, min(options.time_step, options.end_time)
    message, converged, sizes = "converged", True, []
    pressure = None                    # the penalty's pressure of the last accepted step
    resume = getattr(long_run, "resume", None)
    if resume is not None:
        t, h, q, v, a, pressure = (resume["t"], resume["h"], resume["q"], resume["v"], resume["a"],
                                   resume.get("pressure"))
        stats, sizes = dict(resume["stats"]), list(resume["sizes"])
        solver.restore(resume["solver"])
        recorder.restore(resume["recorder"])

    def state():
        return {"integrator": "generalized-alpha", "t": t, "h": h, "q": q, "v": v, "a": a,
                "pressure": pressure, "stats": dict(stats), "sizes": np.array(sizes, float),
                "solver": solver.state(), "recorder": recorder.state()}
    stopped = None
    while t < options.end_time * (1 - 1e-12):
        if stats["steps"] + stats["rejected_steps"] >= options.max_steps:
            message, converged = f"stopped after {options.max_steps} steps at t = {t:.6g} s", False
            break
        h = min(h, options.end_time - t, options.max_step)
        if options.adaptive:        # end on the next output time: outputs are computed states
            h = min(h, recorder.next_after(t) - t)
        try:
            q1, a1, iterations, pressure1 = _alpha_step(problem, solver, q, v, a, t, h, am, af, gamma,
                                                        beta, M, options, norm, pressure)
            stats["newton_iterations"] += iterations
            stats["factorizations"] += iterations
            error = h**2 * (beta - 1.0 / 6.0) * (a1 - a)
            err = norm(error, norm.scale(q1)) if options.adaptive else 0.0
            if not np.isfinite(err):
                raise StepFailed("non-finite error estimate")
            if err <= 1.0:
                _check_step(check, recorder, t, q, v, h, q1, v + h * ((1 - gamma) * a + gamma * a1))
        except StepFailed as failure:
            err, reason = np.inf, str(failure)
        if err <= 1.0:
            v1 = v + h * ((1 - gamma) * a + gamma * a1)
            recorder.record(t, q, v, t + h, q1, v1)
            t, q, v, a, pressure = t + h, q1, v1, a1, pressure1
            stats["steps"] += 1
            sizes.append(h)
            h = (h * min(2.0, 0.9 * max(err, 1e-10) ** (-1.0 / 3.0)) if options.adaptive
                 else options.time_step)
            if monitor is not None:
                monitor(t, newton=stats["newton_iterations"])
            if long_run is not None and long_run.after_step(t, state):
                stopped, converged = long_run.stopped_by, False
                message = stopped_message(stopped, t, dynamic=True)
                break
            continue
        stats["rejected_steps"] += 1
        h *= 0.5 if np.isinf(err) else max(0.2, 0.9 * err ** (-1.0 / 3.0))
        if h < options.min_step:
            why = reason if np.isinf(err) else f"local error {err:.3g} x tolerance"
            message, converged = f"step size below {options.min_step:g} s at t = {t:.6g} s ({why})", False
            break
    return recorder.trajectory(converged=converged, message=message, final_time=t, stopped_by=stopped,
                               wall_time_s=time.perf_counter() - start, step_sizes=sizes, **stats)


def _check_step(check, recorder, t, q, v, h, q1, v1):
    """StepFailed unless the end-of-step state and the output states inside the step are admissible."""
    try:
        check(q1, t + h)
        for tk in recorder.pending(t + h):
            if t < tk < t + h:
                check(hermite(t, q, v, t + h, q1, v1, tk)[0], tk)
    except InadmissibleState as err:
        raise StepFailed(f"state inside or at the end of the step: {err}") from None


def _alpha_step(problem, solver, q0, v0, a0, t0, h, am, af, gamma, beta, M, options, norm, pressure=None):
    """Newton solve of one generalized-alpha step; returns q1, a1, the iterations and the
    penalty's pressure at the balance point.

    For problems with ``linearize`` (:class:`ancf.model.DynamicProblem`) the iteration
    carries the penalty's pressure (as :mod:`ancf.solvers.statics` does), starting from that of
    the previous step; a plain problem gives ``force_and_stiffness``.
    """
    t_mid = t0 + (1 - af) * h
    predictor = q0 + h * v0 + h * h * (0.5 - beta) * a0
    inertia = am * (M @ a0)
    q1 = predictor + h * h * beta * a0                 # start from a1 = a0
    scale, mixed = None, hasattr(problem, "linearize")
    for iteration in range(1, options.max_iterations + 1):
        a1 = (q1 - predictor) / (beta * h * h)
        try:
            if mixed:
                F, K, constraint = problem.linearize((1 - af) * q1 + af * q0, t_mid, pressure)
            else:
                (F, K), constraint = problem.force_and_stiffness((1 - af) * q1 + af * q0, t_mid), None
        except InadmissibleState as err:
            raise StepFailed(str(err)) from None
        R = (1 - am) * (M @ a1) + inertia + F
        if not np.all(np.isfinite(R)):
            raise StepFailed("non-finite residual")
        try:
            dq = solver.factor((1 - am) / (beta * h * h) * M + (1 - af) * K)(-R)
        except RuntimeError as err:
            raise StepFailed(f"singular iteration matrix ({err})") from None
        if not np.all(np.isfinite(dq)):                # a non-finite state is rejected like J <= 0
            raise StepFailed("non-finite Newton correction")
        q1 = q1 + dq
        if constraint is not None:
            pressure = constraint.pressure(problem.element_increments((1 - af) * dq))
        # converged when the correction is far below the integration tolerance
        size = norm(dq, norm.scale(q1))
        scale = size if scale is None else scale
        if size <= 1e-3 or (iteration > 1 and size <= 1e-12 * max(scale, 1.0)):
            return q1, (q1 - predictor) / (beta * h * h), iteration, pressure
    raise StepFailed(f"Newton did not converge in {options.max_iterations} iterations")
