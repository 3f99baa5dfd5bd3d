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

:func:`volumetric_treatment` is the one place that reads a treatment's name
(``locking.treatment``).  Every treatment object offers what the element sum
of :mod:`ancf.elastic` calls, so that sum has no branch on the name:
``volume_energies`` (point energies integrated with the deviatoric one: the
penalty itself for ``full``), ``weights`` (the c_p of U_p = k/2 sum_p c_p g_p^2)
and ``evaluate`` (its share of U, Q, K and the constraint).  For the stresses
(:mod:`ancf.stress`, SPEC 10) each also states ``pressure_at``: the pressure
U_p'(J*) = k (J* - 1) of its own penalty at given points of the elements.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from scene import SceneError

from .admissible import check_admissible
from .invariants import J, Kinematics, PointSet
from .quadrature import line_rule

#: polynomial degree of each F-bar projection basis: the only map from names to degrees
FBAR_DEGREE = {"fbar-constant": 0, "fbar-linear": 1, "fbar-quadratic": 2, "fbar-cubic": 3}
#: the treatments of SPEC 3 (``scene.TREATMENTS``, the schema's choices, lists the same)
TREATMENTS = ("full", "sri") + tuple(FBAR_DEGREE)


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


def check_quadrature(treatment: str, axial: int) -> None:
    """An F-bar basis of degree d needs d + 1 axial points: with fewer its Gram matrix
    int_V S~^T S~ dV is singular.  Raises :class:`scene.SceneError` on ``quadrature.axial``."""
    degree = FBAR_DEGREE.get(treatment)
    if degree is not None and axial < degree + 1:
        raise SceneError("quadrature.axial", f"{treatment} needs at least {degree + 1} axial points")


def volumetric_treatment(treatment: str, penalty, l, area, volume: PointSet, volume_x, line_points=0):
    """The object that adds the penalty U_p of ``treatment`` to the element sum (SPEC 3).

    ``volume`` holds the element's volume points (``volume_x`` their x), ``line_points``
    is the size of the centre-line rule of sri and F-bar, 0 for the exact rule: 5 for sri
    (J is of degree 4 on the centre line), 3 d + 1 for an F-bar basis of degree d
    (:mod:`ancf.quadrature`).  ``penalty`` None (St. Venant-Kirchhoff) allows ``full`` only.
    """
    if treatment not in TREATMENTS:
        raise ValueError(f"unknown locking treatment {treatment!r}; allowed: {', '.join(TREATMENTS)}")
    if penalty is None:
        if treatment != "full":
            raise ValueError(f"treatment {treatment!r} needs a penalty")
        return NoPenalty()
    if treatment == "full":
        return FullPenalty(penalty, volume)
    if treatment == "sri":
        return ReducedPenalty(penalty, l, area, line_points or 5)
    degree = FBAR_DEGREE[treatment]
    check_quadrature(treatment, np.unique(volume_x).size)    # distinct x = the axial Gauss points
    return ProjectedPenalty(penalty, degree, l, area, volume, volume_x, line_points or 3 * degree + 1)


@dataclass(frozen=True)
class VolumetricConstraint:
    """The penalty k/2 sum_p c_p g_p^2 seen as a constraint g = 0 at its points p.

    g_p is J - 1 at the volume points (``full``), J - 1 on the centre line
    (``sri``) or Jbar - 1 on the centre line (``fbar-*``); ``dg`` = dg_p/de.
    The pressure-carrying Newton iteration (:mod:`ancf.statics`) takes the
    pressure of its next iterate from the linearized constraint,
    p_p = k (g_p + dg_p . de), instead of k g_p at the new state, which a
    linearized rotation spoils by k O(de^2) (docs/ancf.md, "Newton").
    """

    k: float
    g: np.ndarray          # (n_el, p)
    dg: np.ndarray         # (n_el, p, 24)

    def pressure(self, dE=None):
        """k (g + dg . dE) for element coordinate increments dE (n_el, 24), or k g."""
        if dE is None:
            return self.k * self.g
        return self.k * (self.g + (self.dg @ dE[..., None])[..., 0])


def curvature_multiplier(penalty_k, g, pressure):
    """What multiplies d2g/de2 in the tangent: k g (the penalty's exact Hessian) or a
    carried pressure (the mixed iteration's)."""
    return penalty_k * g if pressure is None else pressure


class NoPenalty:
    """No volumetric penalty (St. Venant-Kirchhoff has its own bulk term)."""

    volume_energies = ()
    weights = None

    def evaluate(self, E, kin, W_x, W_xx, W_x_tangent, order, pressure=None):
        return 0.0, None, None, None

    def pressure_at(self, U, local, kin):
        """None: no penalty, no pressure of its own."""
        return None


class FullPenalty:
    """``full``: U_p integrated at the volume points, like the deviatoric energy."""

    def __init__(self, penalty, volume: PointSet):
        self.volume_energies, self.k, self.weights = (penalty,), penalty.k, volume.w
        self.penalty = penalty

    def evaluate(self, E, kin, W_x, W_xx, W_x_tangent, order, pressure=None):
        """Nothing to add to U and Q (the penalty is one of the volume energies); at order
        2 the constraint g = J - 1, and a carried ``pressure`` replaces k (J - 1) in the
        tangent's first-derivative weights ``W_x_tangent``."""
        if order < 2:
            return 0.0, None, None, None
        if pressure is not None:
            W_x_tangent[..., J] += (pressure - self.k * kin.x.dJ) * self.weights
        return 0.0, None, None, VolumetricConstraint(self.k, kin.x.dJ, kin.b[..., -1, :])

    def pressure_at(self, U, local, kin):
        """k (J - 1) with the local J of ``kin`` (the :class:`Kinematics` of the element
        displacements U (n, 8, 3) at the points ``local`` (q, 3)): (n, q)."""
        return self.penalty.of_excess(kin.x.dJ, 1)[1]


class ReducedPenalty:
    """``sri``: the penalty on the centre line, A int_0^l U_p(J(x, 0, 0)) dx."""

    def __init__(self, penalty, l, area, n_points):
        points, weights = line_rule(n_points, l)
        self.points = PointSet.at(points, area * weights, l)
        self.penalty, self.weights, self.l = penalty, self.points.w, l

    volume_energies = ()

    def evaluate(self, E, kin, W_x, W_xx, W_x_tangent, order, pressure=None):
        """U, element forces (n, 24), tangents (n, 24, 24) of the line integral and the
        :class:`VolumetricConstraint` (order 2), from the element coordinates E alone (the
        volume terms are not touched); ``pressure`` (n, p) replaces k (J - 1) in the
        tangent's curvature term."""
        line = Kinematics(E, self.points, need_I2=False, only_J=True)      # not the volume's kin
        check_admissible(line.J, "J on the centre line")
        U_p, dU, d2U = self.penalty.of_excess(line.x.dJ, order)
        w = self.points.w
        U = float(np.sum(U_p * w))
        if order == 0:
            return U, None, None, None
        line_x = np.zeros(line.J.shape + (3,))
        line_x[..., J] = dU * w
        Q = line.force(line_x)
        if order == 1:
            return U, Q, None, None
        line_xx = np.zeros(line.J.shape + (3, 3))
        line_xx[..., J, J] = d2U * w
        line_x[..., J] = curvature_multiplier(self.penalty.k, line.x.dJ, pressure) * w
        constraint = VolumetricConstraint(self.penalty.k, line.x.dJ, line.b[..., 0, :])
        return U, Q, line.tangent(line_x, line_xx), constraint

    def pressure_at(self, U, local, kin):
        """k (J(x, 0, 0) - 1): the J that the line integral penalizes, on the centre line of
        the same element at the x of each of the points ``local`` (q, 3): (n, q)."""
        centre = np.zeros_like(np.asarray(local, float))
        centre[:, 0] = np.asarray(local, float)[:, 0]
        line = Kinematics(U, PointSet.at(centre, np.ones(len(centre)), self.l), need_I2=False, only_J=True)
        return self.penalty.of_excess(line.x.dJ, 1)[1]


class ProjectedPenalty:
    """``fbar-*``: the penalty of the projected Jbar^(1/3), integrated on the centre line."""

    def __init__(self, penalty, degree, l, area, volume: PointSet, volume_x, n_points):
        basis_volume = projection_basis(degree, volume_x / l, l)                   # (q, nb)
        gram = basis_volume.T @ (volume.w[:, None] * basis_volume)                 # int_V S~^T S~
        projection = np.linalg.solve(gram, basis_volume.T * volume.w)              # (nb, q)
        line_x, line_w = line_rule(n_points, l)
        self.R = projection_basis(degree, line_x[:, 0] / l, l) @ projection        # (p, q)
        self.c = self.weights = area * line_w
        self.k = penalty.k
        self.degree, self.l, self.volume, self.projection = degree, l, volume, projection

    volume_energies = ()

    def evaluate(self, E, kin: Kinematics, W_x, W_xx, W_x_tangent, order, pressure=None):
        """Add the penalty's per-point J derivatives to W_x, W_xx (weights included);
        return U, no force of its own (None), the coupling tangent sum_p c_p u'' beta_p
        beta_p^T and the :class:`VolumetricConstraint` g = Jbar - 1 (both at order 2).

        For the tangent, ``W_x_tangent`` receives the first derivatives with the carried
        ``pressure`` (n, p) in place of k (Jbar - 1) (when it is W_x itself, nothing more)."""
        phi_excess, theta_excess = projected_excess(kin.x.dJ, self.R)
        phi, theta = 1.0 + phi_excess, 1.0 + theta_excess
        check_admissible(theta, "Jbar")
        theta3_excess = cube_excess(theta_excess)
        U = 0.5 * self.k * float(np.sum(theta3_excess**2 * self.c))
        if order == 0:
            return U, None, None, None
        g = (3.0 * self.k * theta**2 * theta3_excess * self.c) @ self.R                   # dU/dphi_q
        dphi = phi / (3.0 * kin.J)
        W_x[..., J] += g * dphi
        if order == 1:
            return U, None, None, None
        # U = sum_p c_p psi(theta_p^3 - 1): its Hessian is sum_p c_p [m_p d2(theta^3) +
        # k d(theta^3) d(theta^3)^T], m_p = k (theta_p^3 - 1) or the carried pressure
        m = curvature_multiplier(self.k, theta3_excess, pressure)
        g_tangent = (3.0 * theta**2 * m * self.c) @ self.R
        if W_x_tangent is not W_x:
            W_x_tangent[..., J] += g_tangent * dphi
        W_xx[..., J, J] += g_tangent * (-2.0 * phi / (9.0 * kin.J**2))
        beta = (self.R[None] * dphi[:, None, :]) @ kin.b[..., -1, :]                     # (n, p, 24)
        d2u = (9.0 * self.k * theta**4 + 6.0 * theta * m) * self.c
        constraint = VolumetricConstraint(self.k, theta3_excess, 3.0 * theta[..., None]**2 * beta)
        return U, None, np.swapaxes(beta * d2u[..., None], 1, 2) @ beta, constraint

    def pressure_at(self, U, local, kin):
        """k (Jbar - 1) at the x of each of the points ``local`` (q, 3) from the element's own
        projection of its volume points' J^(1/3) (what :meth:`evaluate` penalizes, there at the
        line points): (n, q).  Jbar depends on x only, not on y, z."""
        volume = Kinematics(U, self.volume, need_I2=False, only_J=True)
        R = projection_basis(self.degree, np.asarray(local, float)[:, 0] / self.l, self.l) @ self.projection
        return self.k * cube_excess(projected_excess(volume.x.dJ, R)[1])


def projected_excess(dJ, R):
    """(phi - 1, theta - 1): phi = J^(1/3) at the volume points from their dJ = J - 1 (n, q),
    theta = R phi its projection at the points of R (p, q); theta - 1 = R (phi - 1) because
    the bases reproduce constants, so neither loses the digits of a small volume change."""
    phi_excess = np.expm1(np.log1p(dJ) / 3.0)
    return phi_excess, phi_excess @ R.T


def cube_excess(t):
    """(1 + t)^3 - 1 without cancellation."""
    return t * (3.0 + t * (3.0 + t))
