"""Static equilibrium by Newton's method with load stepping (SPEC sections 5 and 8).

The problem is the stationary point of the total potential energy on the
constraint manifold,

    Pi(q, lambda) = U(T q + e_p) - lambda Q_e . (T q + e_p),

for the load factor lambda in [0, 1] (dead loads: gravity, point forces).
The penalty part of U is k/2 sum_p c_p g_p^2, with g = J - 1 (or Jbar - 1)
at the treatment's points (:class:`ancf.element.volumetric.VolumetricConstraint`).

The iteration (``carry_pressure``, the default) is Newton's method for the
mixed form of that penalty, Pi_dev + sum_p c_p (p_p g_p - p_p^2 / 2k), with
the pressures p condensed out point by point.  Condensed, it is the penalty
iteration with one change: the tangent's curvature term sum_p c_p m_p d2g_p
takes the carried pressure m = p instead of m = k g, and the next pressure
comes from the linearized constraint, p = k (g + dg . de).  That matters
because a linearized rotation by dtheta changes g by O(dtheta^2): k g at the
new iterate is then a spurious pressure of order k dtheta^2 that the plain
penalty iteration feeds into its tangent and its energy line search (the
Maratos effect), so it can turn a cross-section by only ~(M / k V)^(1/3) per
iteration; the mixed iteration converges like Newton's method on a k-
independent problem (docs/ancf.md, "Newton").  It takes full steps, halved
only where J <= 0.  ``carry_pressure=False`` is the plain penalty iteration,
kept for comparison, with a backtracking (Armijo) line search on Pi.

Both start a load level from the last converged state and adapt the
increments: a step that fails (divergence, J <= 0, NaN, too many iterations)
is cut back and retried, a step that took at most 6 iterations doubles the
next one (docs/ancf.md "Statics": the measurements behind both rules).  No
extrapolation: a secant through the two previous levels moves the gradient
coordinates of a rotating cross-section along straight lines, which stretches
them, and its first residual is then about 1e6 times that of the last
converged state (3-layer Table-1 cantilever, 0.1 -> 0.17).
A load, tolerance or start that is not finite (forces of 1e160 N, whose norm
overflows, or a density of 1e300) ends the solve before its first step, not
converged, with the reason: the force criterion below would be infinite.

Convergence of a step, with tol = ``tolerance`` and the displacement scale
s = max|u| + h (h the beam height): the residual force is small,
||r|| <= tol ||lambda T^T Q_e||, or the Newton correction is, max|dq| <= tol s.
The second criterion matters for large k: rotations of order one put a
round-off noise of about k eps |H| A under the penalty forces (1e-9 N at
k = 2e11 Pa), which no relative force criterion at small load factors gets
below, while it moves the coordinates by far less than tol s.  A residual
that stops falling (by half) while the correction is below sqrt(tol) s is at
that noise floor and also counts as converged, and so does such a correction
whose decrease of Pi the line search cannot resolve.  Once the corrections
contract, theta = |dq_k| / |dq_(k-1)| < 1, the error left after the update is
about theta / (1 - theta) |dq_k| (Deuflhard's estimate, the one the Radau
iteration uses, :mod:`ancf.solvers.radau`); a step whose estimate is below
tol s is converged without the linearization that would only confirm it.
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np
from ancf.element.admissible import InadmissibleState
from scene.interruption import stopped_message

from .linear import SparseSolver


@dataclass(frozen=True)
class StaticOptions:
    """The scene's statics keys (``[analysis]``; their defaults are the schema's,
    scene/definition.py) and two constants of the line search that no scene sets."""

    load_steps: int                 # initial increment 1 / load_steps
    max_load_steps: int             # attempted increments, accepted or not
    min_increment: float
    tolerance: float
    max_iterations: int
    carry_pressure: bool            # the mixed (pressure-carrying) Newton iteration
    armijo: float = 1e-4            # sufficient-decrease constant of the penalty iteration
    min_step_length: float = 1.0 / 64

    @classmethod
    def from_scene(cls, scene: dict) -> "StaticOptions":
        """The options of a resolved scene (:func:`scene.load_scene`)."""
        a = scene["analysis"]
        return cls(load_steps=a["load_steps"], max_load_steps=a["max_load_steps"],
                   min_increment=a["min_increment"], tolerance=a["tolerance"],
                   max_iterations=a["max_iterations"], carry_pressure=a["newton"] == "mixed")


@dataclass
class StaticResult:
    q: np.ndarray
    converged: bool
    message: str
    load_factor: float
    newton_iterations: int = 0
    load_steps: int = 0             # accepted increments
    rejected_steps: int = 0
    line_search_cuts: int = 0
    history: list = field(default_factory=list)   # per accepted increment: lambda, residual norms
    wall_time_s: float = 0.0
    stopped_by: int | None = None   # the signal that interrupted the solve (scene.interruption)


class _StepFailed(Exception):
    pass


def solve_static(problem, q0, options: StaticOptions, monitor=None, long_run=None) -> StaticResult:
    """Load-stepped Newton solve of ``problem`` (see :class:`ancf.model.StaticProblem`).

    ``monitor(load_factor, newton=iterations so far)``, if given, is called after every
    accepted load increment (a progress bar).  A load, tolerance or start that is not
    finite ends the solve at once, not converged, with the reason (SPEC 8: the force
    criterion tol |lambda T^T Q_e| must be a number).  ``long_run``
    (:class:`scene.checkpoint.LongRun`): a signal stops the solve after the current
    increment, at the load factor reached (``stopped_by``; the statics are short and
    write no checkpoint).
    """
    start = time.perf_counter()
    result = StaticResult(q=np.array(q0, float), converged=False, message="", load_factor=0.0)
    load_norm = float(np.linalg.norm(problem.load))
    result.message = _inadmissible_input(problem.load, load_norm, options.tolerance, result.q)
    if result.message:
        result.wall_time_s = time.perf_counter() - start
        return result
    increment = 1.0 / options.load_steps
    pressure = None                                   # the penalty's pressure at result.q
    solver = SparseSolver(getattr(problem, "ordering", None), symmetric=True)
    attempts = 0
    while result.load_factor < 1.0:
        if attempts >= options.max_load_steps:
            result.message = f"no convergence within {options.max_load_steps} load increments"
            break
        attempts += 1
        lam = min(1.0, result.load_factor + increment)
        try:
            q, norms, cuts, new_pressure = _newton(problem, result.q, lam, lam * load_norm, options,
                                                   solver, pressure)
        except _StepFailed as failure:
            result.rejected_steps += 1
            increment *= 0.25 if result.load_factor == 0.0 else 0.5
            if increment < options.min_increment:
                result.message = (f"load increment below {options.min_increment:g} at load factor "
                                  f"{result.load_factor:.6g}: {failure}")
                break
            continue
        result.q, result.load_factor, pressure = q, lam, new_pressure
        result.load_steps += 1
        result.newton_iterations += len(norms) - 1
        result.line_search_cuts += cuts
        result.history.append({"load_factor": lam, "residuals": norms})
        increment = min(increment * _growth(len(norms) - 1), 1.0)
        if monitor is not None:
            monitor(lam, newton=result.newton_iterations)
        if long_run is not None and lam < 1.0 and long_run.after_step(lam, lambda: None):
            result.stopped_by = long_run.stopped_by
            result.message = stopped_message(result.stopped_by, lam, dynamic=False)
            break
    else:
        result.converged = True
        result.message = "converged"
    result.wall_time_s = time.perf_counter() - start
    return result


def _inadmissible_input(load, load_norm, tolerance, q) -> str:
    """Why a solve cannot start ('' if it can): non-finite loads, tolerance or state."""
    if not np.all(np.isfinite(load)):
        return "the load vector T^T Q_e is not finite"
    if not np.isfinite(load_norm):
        return "the load's norm |T^T Q_e| overflows: the forces or the density are too large"
    if not np.isfinite(tolerance * load_norm):
        return f"the force tolerance {tolerance:g} x |T^T Q_e| = {load_norm:.3g} N is not finite"
    if not np.all(np.isfinite(q)):
        return "the initial state is not finite"
    return ""


def _growth(iterations: int) -> float:
    """The next increment over this one, from this step's Newton iterations.  A step
    from the last converged state takes about 5 iterations whatever its size
    (the first correction's linearized rotation stretches the gradients), so
    up to 6 counts as easy."""
    return 2.0 if iterations <= 6 else 1.25 if iterations <= 10 else 0.7


def _newton(problem, q, lam, load_scale, options, solver, pressure=None):
    """Newton iterations at a fixed load factor.

    Returns (q, residual norms, line-search cuts, pressure).  With
    ``options.carry_pressure`` the penalty's pressure is an iterate of its own (see the
    module docstring); otherwise every tangent takes it as k g at the current state.
    """
    force_tolerance = options.tolerance * (load_scale if load_scale > 0.0 else 1.0)
    carry = options.carry_pressure
    r, K, constraint = _evaluate(problem, q, lam, pressure if carry else None)
    potential = None if carry else problem.potential(q, lam)
    norms, cuts, last_correction = [float(np.linalg.norm(r))], 0, np.inf

    def finish(q, dq=None):
        if constraint is None:
            return q, norms, cuts, None
        return q, norms, cuts, constraint.pressure(None if dq is None else problem.element_increments(dq))

    for _ in range(options.max_iterations):
        if norms[-1] <= force_tolerance:
            return finish(q)
        try:
            dq = solver.factor(K)(-r)
        except RuntimeError as err:                       # exactly singular tangent
            raise _StepFailed(f"singular tangent ({err})") from None
        if not np.all(np.isfinite(dq)):
            raise _StepFailed("non-finite Newton correction")
        correction = np.abs(dq).max() / problem.displacement_scale(q)
        theta = correction / last_correction          # the contraction rate (0 at the first)
        if correction <= options.tolerance or (0.0 < theta < 1.0 and
                                               theta / (1.0 - theta) * correction <= options.tolerance):
            return finish(q + dq, dq)
        last_correction = correction
        at_noise_floor = correction <= np.sqrt(options.tolerance)
        if at_noise_floor and len(norms) > 1 and norms[-1] > 0.5 * norms[-2]:
            return finish(q + dq, dq)
        try:
            if carry:
                q, pressure, r, K, constraint, n_cuts = _admissible_step(problem, q, dq, lam, pressure,
                                                                         constraint, options)
            else:
                alpha, n_cuts, potential = _line_search(problem, q, dq, r, lam, potential, options)
                q = q + alpha * dq
                r, K, constraint = _evaluate(problem, q, lam, None)
        except _StepFailed:
            if at_noise_floor:
                return finish(q + dq, dq)
            raise
        cuts += n_cuts
        norms.append(float(np.linalg.norm(r)))
    raise _StepFailed(f"no convergence in {options.max_iterations} iterations "
                      f"(residual {norms[-1]:.3g}, tolerance {force_tolerance:.3g})")


def _evaluate(problem, q, lam, pressure, admissible=True):
    """(r, K, constraint) at q; a state with J <= 0 fails the step, or with
    ``admissible=False`` raises :class:`InadmissibleState` for the caller to handle."""
    try:
        r, K, constraint = problem.linearize(q, lam, pressure)
    except InadmissibleState as err:
        if not admissible:
            raise
        raise _StepFailed(str(err)) from None
    if not np.isfinite(np.linalg.norm(r)):            # a NaN, an inf, or |r| overflowing
        raise _StepFailed("non-finite residual")
    return r, K, constraint


def _admissible_step(problem, q, dq, lam, pressure, constraint, options):
    """The mixed iteration's update: the largest alpha in 1, 1/2, ... whose state is
    admissible (J > 0), with the pressure moved by alpha along its own Newton step.

    Returns the new q and pressure, r, K and the constraint there, and the number of cuts.
    """
    if constraint is not None:
        old = constraint.pressure() if pressure is None else pressure
        target = constraint.pressure(problem.element_increments(dq))
    alpha, cuts = 1.0, 0
    while alpha >= options.min_step_length:
        new_pressure = None if constraint is None else old + alpha * (target - old)
        try:
            r, K, new_constraint = _evaluate(problem, q + alpha * dq, lam, new_pressure, admissible=False)
            return q + alpha * dq, new_pressure, r, K, new_constraint, cuts
        except InadmissibleState:
            alpha, cuts = 0.5 * alpha, cuts + 1
    raise _StepFailed("no admissible step along the Newton direction")


def _line_search(problem, q, dq, r, lam, pi0, options):
    """Backtracking on Pi: largest alpha in 1, 1/2, ... with sufficient decrease and J > 0.

    Returns alpha, the number of cuts and Pi at the accepted point.
    """
    slope = float(r @ dq)
    roundoff = 1e-12 * (abs(pi0) + problem.energy_scale)
    alpha, cuts = 1.0, 0
    while alpha >= options.min_step_length:
        pi = problem.potential(q + alpha * dq, lam)
        if slope >= 0.0:                                  # not a descent direction: admissibility only
            if np.isfinite(pi):
                return alpha, cuts, pi
        elif pi <= pi0 + options.armijo * alpha * slope + roundoff:
            return alpha, cuts, pi
        alpha, cuts = 0.5 * alpha, cuts + 1
    raise _StepFailed("line search found no admissible decrease of the potential energy")
