"""The stage equations of one Radau IIA step and their simplified Newton iteration.

The driver (step sizes, acceptance, output) is :mod:`ancf.solvers.radau`; here is
what one step solves.  Hairer & Wanner II, Sec. IV.8 and VI.1 (index-1 problems).

The system.  The beam's equations of motion in mass-matrix form, with the
penalty k/2 sum_p c_p g_p^2 of the locking treatment written as its mixed,
index-1 form: the pressure p at the treatment's points is an algebraic unknown,

    q' = v,    M v' = -F(q, p),    0 = g(q) - p / k,

F(q, p) = T^T (Q_dev + sum_p c_p p_p dg_p/de) - loads (at p = k g the penalty's
force; :meth:`ancf.model.problems.DynamicProblem.pressure_force`).  Radau IIA is
stiffly accurate, so the step's end is its last stage, pressures included.

Why the pressure is an unknown.  Written as a penalty, the stage forces carry
k g(Q_i) at every Newton iterate, and inside a step a rotating section changes
g by O(dtheta^2): a spurious pressure k O(dtheta^2) in directions the frozen
Jacobian (the penalty's rank-one k dg dg^T where it was taken) cannot follow,
which stalls the simplified Newton iteration at steps far below those the error
allows (docs/ancf.md "Radau IIA").  As an unknown, the pressure changes only by
its own Newton update, p <- k (g + dg . dq), so the spurious part enters only as
a residual of the algebraic equation, scaled as a volume change, not as a force.
A problem without a penalty (St. Venant-Kirchhoff, the tests' linear chains) is
the ODE alone.

Simplified Newton (``analysis.radau_newton = "simplified"``, the default; the
iteration with a tangent per stage is :mod:`ancf.solvers.radau_coupled`).  The
Jacobian is frozen for the step at the state q0 the integrator chooses (the step's predicted middle, :mod:`ancf.solvers.radau`):
the tangent K_p = T^T (K_dev + sum_p c_p p0_p d2g_p + k sum_p c_p dg_p dg_p^T) T
with the carried pressure p0 there
(:meth:`~ancf.model.problems.DynamicProblem.linearize_pressure`) and the
constraint gradient G0 = dg(q0).  With W = (T^-1 x I) Z the stage system
decouples into one real and one complex system (eigenvalues gamma, alpha +- i beta
of A^-1, g = eigenvalue / h), and each condenses to n unknowns: for the residual
(a, b) of the rows q' = v, M v' = -F and rho of the algebraic rows,

    (g^2 M + K_p) x = b + g M a - k G0^T C rho,    u = g x - a,    dp = k (G0 x + rho),

one banded matrix per eigenvalue, factored once per step (station ordering; the
real one by Cholesky when it is positive definite).  Convergence as RADAU5 (the
rate THETA, the tolerance FNEWT, the prediction of the remaining iterations), with
two changes: a step takes at least two iterations, so that its rate is measured
on itself (accepting after one, on the previous step's rate, let the
extrapolated start values amplify components far below the tolerance -- an
out-of-plane motion of a planar beam grew from round-off at 170 1/s on the
pendulum); and the rate tests begin at the second correction but reject there
only a correction that grew (a stalled first ratio that then contracts is not
a divergence).
"""
from __future__ import annotations

import numpy as np

from ancf.element.admissible import InadmissibleState

from .error_norm import ErrorNorm
from .linear import SparseSolver
from .radau_tableau import ALPHA, BETA, C, E, GAMMA, LAMBDA, TI, T
from .time_integration import StepFailed

UROUND = np.finfo(float).eps
MIN_ITERATIONS = 2
NEGLIGIBLE = 1e-6          # a correction this small (in units of the tolerance) is round-off


class NewtonFailed(StepFailed):
    """A rejected step, with the factor to apply to h (1/2 unless RADAU5 predicts better)."""

    def __init__(self, message, factor=0.5):
        super().__init__(message)
        self.factor = factor


class NewtonTest:
    """RADAU5's test of one step's Newton iteration (module docstring): the rate THETA from
    the sizes of successive corrections, a diverging or too slow iteration rejected
    (NewtonFailed, with RADAU5's step factor for the latter), and convergence when
    FACCON |dW| <= FNEWT after at least MIN_ITERATIONS.  FACCON lives on ``stages``: it
    carries over from step to step."""

    def __init__(self, stages):
        self.stages = stages
        stages.faccon = max(stages.faccon, UROUND) ** 0.8
        self.theta, self.last, self.last_ratio = 1e-3, None, None

    def converged(self, newt: int, size: float) -> bool:
        """After the newt-th correction, of size ``size`` in the error norm."""
        s, nit = self.stages, self.stages.nit
        if not np.isfinite(size):
            raise NewtonFailed("non-finite Newton correction")
        if 1 < newt < nit and self.last <= NEGLIGIBLE:
            self.theta = 0.0     # the first correction was round-off: the next ratio is noise
        elif 1 < newt < nit:
            ratio = size / self.last
            self.theta = ratio if self.last_ratio is None else np.sqrt(ratio * self.last_ratio)
            self.last_ratio = ratio
            if self.theta >= 0.99 and (newt > 2 or ratio >= 1.0):
                raise NewtonFailed(f"Newton iteration diverges (rate {self.theta:.3g})")
            if self.theta < 0.99:
                s.faccon = self.theta / (1.0 - self.theta)
                # predicted error after the remaining iterations, relative to FNEWT
                dyth = s.faccon * size * self.theta ** (nit - 1 - newt) / s.fnewt
                if dyth >= 1.0:
                    qnewt = max(1e-4, min(20.0, dyth))
                    raise NewtonFailed(f"Newton iteration too slow (rate {self.theta:.3g})",
                                       0.8 * qnewt ** (-1.0 / (4.0 + nit - 1 - newt)))
        self.last = max(size, UROUND)
        return newt >= MIN_ITERATIONS and s.faccon * size <= s.fnewt


class Stages:
    """The linear algebra and the pieces of one step: f, the Jacobian, the Newton
    iteration and the error estimate (module docstring)."""

    def __init__(self, problem, rtol: float, atol: float, max_iterations: int, velocity_scale: float):
        self.problem, self.M = problem, problem.mass.tocsr()
        self.solver = SparseSolver(getattr(problem, "ordering", None), symmetric=True)
        self.error_norm = ErrorNorm(problem, rtol, atol, velocity_scale)
        self.fnewt = max(10 * UROUND / rtol, min(0.03, rtol ** 0.5))
        self.nit = max_iterations
        self.indexed = getattr(problem, "penalty_weights", lambda: None)() is not None
        self.K = self.G0 = self.k = None
        self.jacobian_at = None     # (q, t, p) where K was taken, for a checkpoint
        self.solver_before = None   # the solver's state before the factorization in use
        self.faccon = 1.0
        self.matrices = None        # (h, real (g, solve), complex (g, solve))
        self.counts = dict(newton_iterations=0, factorizations=0, jacobian_evaluations=0)

    # -- y = (q, v) as (2, n) arrays, p as (n_el, points) or None -----------
    def scale(self, y):
        """What the errors of a step from y (2, n) are measured against (:mod:`ancf.solvers.error_norm`)."""
        return self.error_norm.scale(y[0])

    def norm(self, x, sc):
        return self.error_norm.of_state(x, sc)

    def mass_times(self, x):
        flat = x.reshape(-1, x.shape[-1])
        return np.asarray(self.M @ flat.T).T.reshape(x.shape)

    def consistent_pressure(self, q, t):
        """p = k g(q), the pressure of a state at rest in its penalty (None without one)."""
        if not self.indexed:
            return None
        _, g = self._force(q, t, None)
        return self.problem.penalty_stiffness() * g

    def _force(self, q, t, p):
        """(F, g) at (q, t) with the pressure p (the penalty's k g if None)."""
        try:
            if self.indexed:
                return self.problem.pressure_force(q, t, p)
            return self.problem.force(q, t), None
        except InadmissibleState as err:
            raise NewtonFailed(str(err)) from None

    def rhs(self, q, v, t, p):
        """(f(t, y) = (v, -F(q, p)), the algebraic residual g(q) - p/k); NewtonFailed where
        the state is inadmissible or not finite."""
        F, g = self._force(q, t, p)
        if not np.all(np.isfinite(F)):
            raise NewtonFailed("non-finite force")
        return np.stack([v, -F]), (None if g is None else g - p / self.k)

    def tangent(self, q, t, p):
        """(F, K_p, constraint) at (q, t) with the pressure p (the constraint None without a
        penalty); raises InadmissibleState, or NewtonFailed where F or K_p is not finite."""
        if self.indexed:
            F, K, constraint = self.problem.linearize_pressure(q, t, p)
        else:
            (F, K), constraint = self.problem.force_and_stiffness(q, t), None
        self.counts["jacobian_evaluations"] += 1
        if not (np.all(np.isfinite(F)) and np.all(np.isfinite(K.data))):
            raise NewtonFailed("non-finite force or stiffness")
        return F, K, constraint

    def jacobian(self, q, t, p):
        """F at (q, t, p), and the frozen Jacobian there (K_p, G0); raises NewtonFailed or
        InadmissibleState and then leaves the Jacobian as it was."""
        F, K, constraint = self.tangent(q, t, p)
        self.K, self.matrices = K, None
        self.jacobian_at = (np.array(q), float(t), None if p is None else np.array(p))
        self.G0, self.k = (None, None) if constraint is None else (constraint.dg, constraint.k)
        return F

    def factor(self, h):
        if self.matrices is not None and self.matrices[0] == h:
            return
        pairs, self.solver_before = [], self.solver.state()
        for g in (GAMMA / h, complex(ALPHA, BETA) / h):
            try:
                pairs.append((g, self.solver.factor(g * g * self.M + self.K)))
            except RuntimeError as err:
                raise NewtonFailed(f"singular iteration matrix ({err})") from None
        self.matrices = (h, *pairs)
        self.counts["factorizations"] += 1

    def snapshot(self) -> dict:
        """What a checkpoint keeps of the stages: where the frozen Jacobian was taken, the
        step its factorizations are for, FACCON, the counts and the solver's state."""
        q, t, p = self.jacobian_at
        return {"jacobian_at": {"q": q, "t": t, "p": p},
                "factored_h": None if self.matrices is None else self.matrices[0],
                "solver_before": self.solver_before, "solver": self.solver.state(),
                "faccon": self.faccon, "counts": dict(self.counts)}

    def resume(self, snapshot: dict) -> None:
        """The stages as :meth:`snapshot` saw them: the Jacobian evaluated at the same point
        and factored for the same step as before (the same bits), the counts as they were."""
        at = snapshot["jacobian_at"]
        self.jacobian(at["q"], at["t"], at.get("p"))
        if snapshot["factored_h"] is not None:
            self.solver.restore(snapshot["solver_before"])
            self.factor(snapshot["factored_h"])
        self.solver.restore(snapshot["solver"])
        self.faccon, self.counts = snapshot["faccon"], dict(snapshot["counts"])

    def solve(self, pair, a, b, rho=None):
        """(g B - J)(x, u, dp) = (a, b, rho), condensed (module docstring): x, u and dp."""
        g, lu = pair
        rhs = b + g * (self.M @ a)
        if rho is None:
            x = lu(rhs)
            return x, g * x - a, None
        x = lu(rhs - self.k * self.problem.constraint_force(self.G0, rho))
        return x, g * x - a, self.k * (self.problem.constraint_rate(self.G0, x) + rho)

    # -- one step ----------------------------------------------------------
    def newton(self, t, h, y, Z, p0, sc):
        """Simplified Newton for the stage increments Z (3, 2, n) and the stage pressures
        (from p0 at every stage).  Returns Z, the stage pressures (3, ...) or None, the
        iterations and THETA; raises NewtonFailed.  FACCON carries over from step to step."""
        test = NewtonTest(self)
        W = np.tensordot(TI, Z, 1)
        P = None if p0 is None else np.stack([p0] * 3)
        PW = None if p0 is None else np.tensordot(TI, P, 1)
        _, real, cplx = self.matrices
        for newt in range(1, self.nit + 1):
            stages = [self.rhs(y[0] + Z[i, 0], y[1] + Z[i, 1], t + C[i] * h, None if P is None else P[i])
                      for i in range(3)]
            Fz = np.stack([f for f, _ in stages])
            BW = np.stack([W[:, 0], self.mass_times(W[:, 1])], axis=1)
            R = np.tensordot(TI, Fz, 1) - np.tensordot(LAMBDA, BW, 1) / h
            rho = None if P is None else np.tensordot(TI, np.stack([r for _, r in stages]), 1)
            dW = np.empty_like(W)
            x0, u0, dp0 = self.solve(real, R[0, 0], R[0, 1], None if rho is None else rho[0])
            x, u, dp = self.solve(cplx, R[1, 0] + 1j * R[2, 0], R[1, 1] + 1j * R[2, 1],
                                  None if rho is None else rho[1] + 1j * rho[2])
            dW[0, 0], dW[0, 1] = x0, u0
            dW[1:, 0], dW[1:, 1] = (x.real, x.imag), (u.real, u.imag)
            self.counts["newton_iterations"] += 1
            converged = test.converged(newt, self.norm(dW, sc))
            W += dW
            Z = np.tensordot(T, W, 1)
            if P is not None:
                PW += np.stack([dp0, dp.real, dp.imag])
                P = np.tensordot(T, PW, 1)
            if converged:
                return Z, P, newt, test.theta
        raise NewtonFailed(f"Newton did not converge in {self.nit} iterations")

    def error(self, t, y, f0, Z, p0, sc, refine):
        """The filtered error estimate of the differential part, refined once through
        f(y0 + err) if asked (Hairer & Wanner: Sec. IV.8; the algebraic part of an
        index-1 problem has no error estimate of its own)."""
        _, real, _ = self.matrices
        g = real[0]
        BeZ = g * np.stack([E @ Z[:, 0], self.mass_times(E @ Z[:, 1])])   # B sum e_i Z_i / (gamma0 h)
        err = np.stack(self.solve(real, *(f0 + BeZ))[:2])
        size = self.finite_norm(err, sc)
        if size >= 1.0 and refine:
            try:
                f1, _ = self.rhs(y[0] + err[0], y[1] + err[1], t, p0)
            except NewtonFailed:
                return size             # the first estimate already rejects the step
            err = np.stack(self.solve(real, *(f1 + BeZ))[:2])
            size = self.finite_norm(err, sc)
        return size

    def finite_norm(self, err, sc):
        """max(|err|, 1e-10); a non-finite estimate rejects the step (NewtonFailed)."""
        size = self.norm(err, sc)
        if not np.isfinite(size):
            raise NewtonFailed("non-finite error estimate")
        return max(size, 1e-10)
