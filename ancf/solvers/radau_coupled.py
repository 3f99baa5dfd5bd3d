"""Radau IIA's stage equations solved by Newton's method with a tangent per stage.

``analysis.radau_newton = "full"``.  The stage equations are those of
:mod:`ancf.solvers.radau_stages` (the index-1 form, the pressure an unknown); only
the iteration differs.  The simplified iteration freezes one Jacobian for all three
stages and the whole step, which decouples the stages into one real and one complex
system of n unknowns.  When the sections rotate within a step the three stage
tangents differ from it, and what the frozen one cannot follow stays unconverged:
on the planar pendulum the out-of-plane part of the correction contracts by only
0.68 per iteration at 20 ms steps and diverges at 30 ms, while the in-plane part,
which the convergence test sees, converges; what is left grows, and the beam leaves
its plane (docs/ancf.md "What sets the step").

Here every iteration takes the tangent at each stage, so the stages stay coupled.
With D = A^-1 / h (A the Radau IIA matrix; D = T Lambda T^-1 / h), the stage
increments Z_i = (x_i, u_i) of the positions and velocities and the stage
pressures P_i solve

    sum_j D_ij x_j - u_i           = r_i^q = v_i - sum_j D_ij Z_j^q
    sum_j D_ij M u_j + K_i x_i + C_i^T dP_i = r_i^v = -F(q_i, P_i) - M sum_j D_ij Z_j^v
    G_i x_i - dP_i / k             = -rho_i = -(g(q_i) - P_i / k)

(K_i, G_i the tangent at fixed pressure and the constraint gradient at stage i).
Eliminating u_i = sum_j D_ij x_j - r_i^q and dP_i = k (G_i x_i + rho_i) leaves one
system of 3n unknowns,

    sum_j (D^2)_ij M x_j + K~_i x_i = r_i^v + M sum_j D_ij r_j^q - k C_i^T rho_i,

K~_i = K_i + k G_i^T C G_i the tangent with the condensed penalty (what
:meth:`ancf.model.problems.DynamicProblem.linearize_pressure` returns).  The stages
couple only through the mass, so in the station ordering with the three stages of a
coordinate side by side the matrix is banded, about three times as wide as one
stage's.  It costs per iteration three tangents and one banded LU of 3n unknowns,
several times the simplified iteration's, but the Newton iteration now converges
every part of the motion, so the error estimate sets the step.  The convergence
test and the step control are the simplified iteration's (:class:`NewtonTest`, the
driver in :mod:`ancf.solvers.radau`); the frozen Jacobian of the driver still gives
the error estimate's matrix.
"""
from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from ancf.element.admissible import InadmissibleState

from .linear import SparseSolver
from .radau_stages import NewtonFailed, NewtonTest, Stages
from .radau_tableau import C, LAMBDA, TI, T


class CoupledStages(Stages):
    """The stages of one Radau IIA step, solved by Newton with a tangent per stage."""

    def __init__(self, problem, rtol: float, atol: float, max_iterations: int, velocity_scale: float):
        super().__init__(problem, rtol, atol, max_iterations, velocity_scale)
        n = self.M.shape[0]
        order = getattr(problem, "ordering", None)
        order = np.arange(n) if order is None else np.asarray(order)
        # the stages of a coordinate side by side: unknown s n + i of the stage-major system
        self.coupled = SparseSolver((np.arange(3)[None, :] * n + order[:, None]).ravel())

    def _stage_tangent(self, q, t, p):
        """(F, K~, G, k, rho) at one stage: :meth:`Stages.tangent`, and the constraint's
        gradient, stiffness and residual g - p / k (G, k and rho None without a penalty)."""
        try:
            F, K, constraint = self.tangent(q, t, p)
        except InadmissibleState as err:
            raise NewtonFailed(str(err)) from None
        if constraint is None:
            return F, K, None, None, None
        return F, K, constraint.dg, constraint.k, constraint.g - p / constraint.k

    def newton(self, t, h, y, Z, p0, sc):
        """Newton for the stage increments Z (3, 2, n) and the stage pressures (from p0 at
        every stage), as :meth:`Stages.newton` returns them."""
        test = NewtonTest(self)
        D = T @ LAMBDA @ TI / h
        D2 = D @ D
        P = None if p0 is None else np.stack([p0] * 3)
        for newt in range(1, self.nit + 1):
            stages = [self._stage_tangent(y[0] + Z[i, 0], t + C[i] * h, None if P is None else P[i])
                      for i in range(3)]
            rq = y[1] + Z[:, 1] - np.tensordot(D, Z[:, 0], 1)                    # (3, n)
            rv = -np.stack([F for F, *_ in stages]) - self.mass_times(np.tensordot(D, Z[:, 1], 1))
            rhs = rv + self.mass_times(np.tensordot(D, rq, 1))
            if P is not None:
                rhs -= np.stack([k * self.problem.constraint_force(G, rho) for _, _, G, k, rho in stages])
            matrix = sp.bmat([[D2[i, j] * self.M + stages[i][1] if i == j else D2[i, j] * self.M
                               for j in range(3)] for i in range(3)], format="csr")
            try:
                x = self.coupled.factor(matrix)(rhs.ravel()).reshape(rhs.shape)
            except RuntimeError as err:
                raise NewtonFailed(f"singular iteration matrix ({err})") from None
            self.counts["factorizations"] += 1
            self.counts["newton_iterations"] += 1
            dZ = np.stack([x, np.tensordot(D, x, 1) - rq], axis=1)
            converged = test.converged(newt, self.norm(np.tensordot(TI, dZ, 1), sc))
            Z = Z + dZ
            if P is not None:
                P = P + np.stack([k * (self.problem.constraint_rate(G, x[i]) + rho)
                                  for i, (_, _, G, k, rho) in enumerate(stages)])
            if converged:
                return Z, P, newt, test.theta
        raise NewtonFailed(f"Newton did not converge in {self.nit} iterations")
