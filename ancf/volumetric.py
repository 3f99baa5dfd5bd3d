"""Volumetric-locking treatments of the penalty U_p = k/2 (J - 1)^2 (SPEC section 3).

``full`` integrates U_s + U_p over the volume (see :mod:`ancf.elastic`); the
other treatments integrate U_s over the volume and replace the penalty by a
line integral over the element's centre line, weighted by the cross-section
area A:

``sri`` (selective reduced integration)
    A int_0^l U_p(J(x, 0, 0)) dx -- J on the centre line only.

``fbar-<basis>`` (F-bar projection of J^(1/3) onto a basis S~(xi))
    j~ = [int_V S~^T S~ dV]^-1 int_V S~^T J^(1/3) dV,   Jbar^(1/3) = S~ j~,
    A int_0^l k/2 ((Jbar^(1/3))^3 - 1)^2 dx.

With phi_q = J_q^(1/3) at the volume points, the projection is linear,
theta_p = sum_q R_pq phi_q at the line points, so for U = sum_p c_p u(theta_p),
u(theta) = k/2 (theta^3 - 1)^2:

    dU/dJ_q = g_q phi'_q,       g_q = sum_p c_p u'(theta_p) R_pq
    d2U/de2 = sum_q g_q (phi''_q b_q b_q^T + phi'_q d2J_q/de2)
              + sum_p c_p u''(theta_p) beta_p beta_p^T,   beta_p = sum_q R_pq phi'_q b_q

(b_q = dJ_q/de).  The first line is a per-point J-energy like any other and
joins the deviatoric part in :mod:`ancf.elastic`; the last term couples every
volume point of the element, which is what an exact F-bar tangent must do.  The projection is local to each element of each
layer, so Jbar is discontinuous across elements and layers.
"""
from __future__ import annotations

import numpy as np

from .integrate import check_admissible
from .invariants import J, Kinematics, PointSet
from .quadrature import line_rule

#: polynomial degree of each F-bar projection basis
FBAR_DEGREE = {"fbar-constant": 0, "fbar-linear": 1, "fbar-quadratic": 2, "fbar-cubic": 3}


def projection_basis(degree: int, xi, l):
    """S~ of SPEC section 3 at xi = x/l: (..., n_basis)."""
    xi = np.asarray(xi, float)
    if degree == 0:
        return np.ones(xi.shape + (1,))
    if degree == 1:
        return np.stack([1 - xi, xi], -1)
    if degree == 2:
        return np.stack([2 * xi**2 - 3 * xi + 1, 4 * xi - 4 * xi**2, 2 * xi**2 - xi], -1)
    if degree == 3:
        return np.stack([1 - 3 * xi**2 + 2 * xi**3, l * (xi - 2 * xi**2 + xi**3),
                         3 * xi**2 - 2 * xi**3, l * (-xi**2 + xi**3)], -1)
    raise ValueError(f"no F-bar basis of degree {degree}")


def default_penalty_points(treatment: str) -> int:
    """Points of the exact line rule (see :mod:`ancf.quadrature`)."""
    return 5 if treatment == "sri" else 3 * FBAR_DEGREE[treatment] + 1


class ReducedPenalty:
    """``sri``: the penalty on the centre line, A int_0^l U_p(J(x, 0, 0)) dx."""

    def __init__(self, penalty, l, area, n_points):
        points, weights = line_rule(n_points, l)
        self.points = PointSet.at(points, area * weights, l)
        self.penalty = penalty

    def evaluate(self, E, order):
        """U, element forces (n, 24) and tangents (n, 24, 24) of the line integral."""
        kin = Kinematics(E, self.points, need_I2=False, only_J=True)
        check_admissible(kin.J, "J on the centre line")
        U_p, dU, d2U = self.penalty.of_excess(kin.x.dJ, order)
        U = float(np.sum(U_p * self.points.w))
        if order == 0:
            return U, None, None
        W_x = np.zeros(kin.J.shape + (3,))
        W_x[..., J] = dU * self.points.w
        Q = kin.force(W_x)
        if order == 1:
            return U, Q, None
        W_xx = np.zeros(kin.J.shape + (3, 3))
        W_xx[..., J, J] = d2U * self.points.w
        return U, Q, kin.tangent(W_x, W_xx)


class ProjectedPenalty:
    """``fbar-*``: the penalty of the projected Jbar^(1/3), integrated on the centre line."""

    def __init__(self, penalty, degree, l, area, volume: PointSet, volume_x, n_points):
        basis_volume = projection_basis(degree, volume_x / l, l)                   # (q, nb)
        gram = basis_volume.T @ (volume.w[:, None] * basis_volume)                 # int_V S~^T S~
        projection = np.linalg.solve(gram, basis_volume.T * volume.w)              # (nb, q)
        line_x, line_w = line_rule(n_points, l)
        self.R = projection_basis(degree, line_x[:, 0] / l, l) @ projection        # (p, q)
        self.c = area * line_w
        self.k = penalty.k

    def evaluate(self, kin: Kinematics, W_x, W_xx, order):
        """Add the penalty's per-point J derivatives to W_x, W_xx (weights included);
        return U and the coupling tangent sum_p c_p u'' beta_p beta_p^T (or None)."""
        # theta - 1 = R (phi - 1) (the bases reproduce constants), without cancellation
        phi_excess = np.expm1(np.log1p(kin.x.dJ) / 3.0)
        theta_excess = phi_excess @ self.R.T
        phi, theta = 1.0 + phi_excess, 1.0 + theta_excess
        check_admissible(theta, "Jbar")
        theta3 = theta**3
        theta3_excess = theta_excess * (3.0 + theta_excess * (3.0 + theta_excess))   # theta^3 - 1
        U = 0.5 * self.k * float(np.sum(theta3_excess**2 * self.c))
        if order == 0:
            return U, None
        g = (3.0 * self.k * theta**2 * theta3_excess * self.c) @ self.R                   # dU/dphi_q
        dphi = phi / (3.0 * kin.J)
        W_x[..., J] += g * dphi
        if order == 1:
            return U, None
        W_xx[..., J, J] += g * (-2.0 * phi / (9.0 * kin.J**2))
        beta = (self.R[None] * dphi[:, None, :]) @ kin.b[..., -1, :]                     # (n, p, 24)
        d2u = self.k * theta * (15.0 * theta3 - 6.0) * self.c
        return U, np.swapaxes(beta * d2u[..., None], 1, 2) @ beta
