"""The penalty U_p = k/2 (J - 1)^2 of the volumetric-locking treatments (SPEC section 3).

``full`` integrates U_s + U_p over the volume (see :mod:`ancf.model.elastic`); the
other treatments integrate U_s over the volume and evaluate the penalty at a rule
of their own (:class:`PenaltyRule`: the centre line, weighted by the area A, on
the linear section; which rule and which projection space each name means for
each element is :mod:`ancf.element.treatments`'):

``sri`` (selective reduced integration), :class:`ReducedPenalty`
    sum_p c_p U_p(J(x_p)) at the reduced rule: A int_0^l U_p(J(x, 0, 0)) dx on
    the linear section.

``fbar-<basis>`` (F-bar projection of J^(1/3) onto a basis S~), :class:`ProjectedPenalty`
    j~ = [int_V S~^T S~ dV]^-1 int_V S~^T J^(1/3) dV,   Jbar^(1/3) = S~ j~,
    sum_p c_p k/2 ((Jbar^(1/3))^3 - 1)^2 at its rule's points.

With phi_q = J_q^(1/3) at the volume points, the projection is linear,
theta_p = sum_q R_pq phi_q at the rule's points, so for U = sum_p c_p u(theta_p),
u(theta) = k/2 (theta^3 - 1)^2:

    dU/dJ_q = g_q phi'_q,       g_q = sum_p c_p u'(theta_p) R_pq
    d2U/de2 = sum_q g_q (phi''_q b_q b_q^T + phi'_q d2J_q/de2)
              + sum_p c_p u''(theta_p) beta_p beta_p^T,   beta_p = sum_q R_pq phi'_q b_q

(b_q = dJ_q/de).  The first line is a per-point J-energy like any other and
joins the deviatoric part in :mod:`ancf.model.elastic`; the last term couples every
volume point of the element, which is what an exact F-bar tangent must do.  The
projection is local to each element of each layer, so Jbar is discontinuous
across elements and layers.

Every treatment's force can also carry a given pressure instead of k g
(``force_pressure``): the force of the mixed, index-1 form of the penalty, in which
the pressure p at the treatment's points is an unknown of its own, tied to the
constraint by g - p/k = 0 (Radau IIA, :mod:`ancf.solvers.radau`).  At p = k g it is
the penalty's force.

Every treatment object offers what the element sum
of :mod:`ancf.model.elastic` calls, so that sum has no branch on the name:
``volume_energies`` (point energies integrated with the deviatoric one: the
penalty itself for ``full``), ``weights`` (the c_p of U_p = k/2 sum_p c_p g_p^2)
and ``evaluate`` (its share of U, Q, K and the constraint).  For the stresses
(:mod:`ancf.element.stress`, SPEC 10) each also states ``pressure_at``: the pressure
U_p'(J*) = k (J* - 1) of its own penalty at given points of the elements.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .admissible import check_admissible
from .invariants import J, Kinematics, PointSet
from .quadrature import gauss_legendre
from .shape import Element

@dataclass(frozen=True)
class PenaltyRule:
    """Where a treatment evaluates its penalty: a tensor rule of axial Gauss points and
    points of the layer's section, in one element's local coordinates.

    ``section_points`` (s, 2) are (y, z) with ``section_weights`` summing to the layer's
    area: the centre line [(0, 0)] with weight A for the linear section (SPEC 3), or a
    Gauss rule across the section.
    """

    element: Element
    length: float
    axial_points: np.ndarray
    axial_weights: np.ndarray
    section_points: np.ndarray
    section_weights: np.ndarray

    @classmethod
    def centre_line(cls, element, l, area, n_axial):
        x, w = gauss_legendre(n_axial, 0.0, l)
        return cls(element, l, x, w, np.zeros((1, 2)), np.array([area]))

    @classmethod
    def section_gauss(cls, element, l, height, width, n_axial, n_cross):
        x, w = gauss_legendre(n_axial, 0.0, l)
        y, wy = gauss_legendre(n_cross, -height / 2, height / 2)
        z, wz = gauss_legendre(n_cross, -width / 2, width / 2)
        Y, Z = np.meshgrid(y, z, indexing="ij")
        return cls(element, l, x, w, np.stack([Y.ravel(), Z.ravel()], 1), np.outer(wy, wz).ravel())

    @property
    def points(self) -> np.ndarray:
        """(p, 3), axial index outer."""
        x = np.repeat(self.axial_points, len(self.section_points))
        yz = np.tile(self.section_points, (len(self.axial_points), 1))
        return np.concatenate([x[:, None], yz], axis=1)

    @property
    def weights(self) -> np.ndarray:
        return np.repeat(self.axial_weights, len(self.section_weights)) * np.tile(
            self.section_weights, len(self.axial_weights))

    def section_interpolation(self, y, z) -> np.ndarray:
        """(q, s): the tensor Lagrange basis through the section points at (y, z) -- the
        field across the section that the rule sees (a constant for the centre line)."""
        ys, zs = np.unique(self.section_points[:, 0]), np.unique(self.section_points[:, 1])
        ly, lz = _lagrange(ys, np.asarray(y, float)), _lagrange(zs, np.asarray(z, float))
        iy = np.searchsorted(ys, self.section_points[:, 0])
        iz = np.searchsorted(zs, self.section_points[:, 1])
        return ly[:, iy] * lz[:, iz]

    def interpolation(self, local) -> np.ndarray:
        """(q, p): the tensor Lagrange basis through all the rule's points (:attr:`points`
        order) at the local points (q, 3) -- the field the rule sees.  Along x it is the
        polynomial through the axial points (a constant for one point); on the linear
        section's 5-point centre line it reproduces J(x, 0, 0), which is of degree 4."""
        local = np.asarray(local, float)
        along = _lagrange(self.axial_points, local[:, 0])                     # (q, a)
        across = self.section_interpolation(local[:, 1], local[:, 2])         # (q, s)
        return (along[:, :, None] * across[:, None, :]).reshape(len(local), -1)


def _lagrange(nodes, t):
    """(len(t), len(nodes)): the Lagrange polynomials through ``nodes`` at t (1 for one node)."""
    L = np.ones((t.size, nodes.size))
    for i, a in enumerate(nodes):
        for j, b in enumerate(nodes):
            if i != j:
                L[:, i] *= (t - b) / (a - b)
    return L


@dataclass(frozen=True)
class VolumetricConstraint:
    """The penalty k/2 sum_p c_p g_p^2 seen as a constraint g = 0 at its points p.

    g_p is J - 1 at the volume points (``full``), J - 1 on the centre line
    (``sri``) or Jbar - 1 on the centre line (``fbar-*``); ``dg`` = dg_p/de.
    The pressure-carrying Newton iteration (:mod:`ancf.solvers.statics`) takes the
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

    def evaluate(self, E, kin, W_x, W_xx, W_x_tangent, order, pressure=None, force_pressure=None):
        return 0.0, None, None, None

    def pressure_at(self, U, local, kin):
        """None: no penalty, no pressure of its own."""
        return None


class FullPenalty:
    """``full``: U_p integrated at the volume points, like the deviatoric energy."""

    def __init__(self, penalty, volume: PointSet):
        self.volume_energies, self.k, self.weights = (penalty,), penalty.k, volume.w
        self.penalty = penalty

    def evaluate(self, E, kin, W_x, W_xx, W_x_tangent, order, pressure=None, force_pressure=None):
        """Nothing to add to U and Q (the penalty is one of the volume energies) but the
        constraint g = J - 1 (dg at order 2); a carried ``pressure`` replaces k (J - 1) in the
        tangent's first-derivative weights ``W_x_tangent``, a ``force_pressure`` in the
        force's ``W_x``."""
        if order < 1:
            return 0.0, None, None, None
        if force_pressure is not None:
            W_x[..., J] += (force_pressure - self.k * kin.x.dJ) * self.weights
        if order < 2:
            return 0.0, None, None, VolumetricConstraint(self.k, kin.x.dJ, None)
        if pressure is not None:
            W_x_tangent[..., J] += (pressure - self.k * kin.x.dJ) * self.weights
        return 0.0, None, None, VolumetricConstraint(self.k, kin.x.dJ, kin.b_J)

    def pressure_at(self, U, local, kin):
        """k (J - 1) with the local J of ``kin`` (the :class:`Kinematics` of the element
        displacements U (n, 8, 3) at the points ``local`` (q, 3)): (n, q)."""
        return self.penalty.of_excess(kin.x.dJ, 1)[1]


class ReducedPenalty:
    """``sri``: the penalty at a reduced rule, sum_p c_p U_p(J(x_p)) (:class:`PenaltyRule`):
    A int_0^l U_p(J(x, 0, 0)) dx on the linear section."""

    def __init__(self, penalty, rule: "PenaltyRule"):
        self.rule = rule
        self.points = PointSet.at(rule.points, rule.weights, rule.length, rule.element)
        self.penalty, self.weights, self.k = penalty, self.points.w, penalty.k

    volume_energies = ()

    def evaluate(self, E, kin, W_x, W_xx, W_x_tangent, order, pressure=None, force_pressure=None):
        """U, element forces (n, c), tangents (n, c, c) of the reduced penalty and the
        :class:`VolumetricConstraint` (dg at order 2), from the element coordinates E alone
        (the volume terms are not touched); ``pressure`` (n, p) replaces k (J - 1) in the
        tangent's curvature term, ``force_pressure`` in the force."""
        line = Kinematics(E, self.points, need_I2=False, only_J=True)      # not the volume's kin
        check_admissible(line.J, "J at the reduced points")
        U_p, dU, d2U = self.penalty.of_excess(line.x.dJ, order)
        w = self.points.w
        U = float(np.sum(U_p * w))
        if order == 0:
            return U, None, None, None
        line_x = np.zeros(line.J.shape + (3,))
        line_x[..., J] = (dU if force_pressure is None else force_pressure) * w
        Q = line.force(line_x)
        if order == 1:
            return U, Q, None, VolumetricConstraint(self.penalty.k, line.x.dJ, None)
        line_xx = np.zeros(line.J.shape + (3, 3))
        line_xx[..., J, J] = d2U * w
        line_x[..., J] = curvature_multiplier(self.penalty.k, line.x.dJ, pressure) * w
        constraint = VolumetricConstraint(self.penalty.k, line.x.dJ, line.b_J)
        return U, Q, line.tangent(line_x, line_xx), constraint

    def pressure_at(self, U, local, kin):
        """k (J* - 1) at the points ``local`` (q, 3): J* is the field the reduced rule
        penalizes, the interpolant of J through the rule's points
        (:meth:`PenaltyRule.interpolation`): J(x, 0, 0) on the linear section, whatever y
        and z; on the quadratic section's 1 x 2 x 2 rule the J of the element's
        mid-section points, constant along the element and bilinear across it -- not the
        J at the point's own x, which the rule does not control: (n, q)."""
        at_rule = Kinematics(U, self.points, need_I2=False, only_J=True).x.dJ     # (n, p)
        return self.penalty.of_excess(at_rule @ self.rule.interpolation(local).T, 1)[1]


class ProjectedPenalty:
    """``fbar-*``: the penalty of the projected Jbar^(1/3), integrated at its own rule."""

    def __init__(self, penalty, basis, volume: PointSet, volume_points, rule: "PenaltyRule"):
        basis_volume = basis(volume_points)                                        # (q, nb)
        gram = basis_volume.T @ (volume.w[:, None] * basis_volume)                 # int_V S~^T S~
        projection = np.linalg.solve(gram, basis_volume.T * volume.w)              # (nb, q)
        self.R = basis(rule.points) @ projection                                   # (p, q)
        self.c = self.weights = rule.weights
        self.k = penalty.k
        self.basis, self.volume, self.projection = basis, volume, projection

    volume_energies = ()

    def evaluate(self, E, kin: Kinematics, W_x, W_xx, W_x_tangent, order, pressure=None, force_pressure=None):
        """Add the penalty's per-point J derivatives to W_x, W_xx (weights included);
        return U, no force of its own (None), the coupling tangent sum_p c_p u'' beta_p
        beta_p^T (order 2) and the :class:`VolumetricConstraint` g = Jbar^3 - 1 (dg at order 2).

        For the tangent, ``W_x_tangent`` receives the first derivatives with the carried
        ``pressure`` (n, p) in place of k (Jbar - 1) (when it is W_x itself, nothing more);
        a ``force_pressure`` takes that place in the force's ``W_x``."""
        phi_excess, theta_excess = projected_excess(kin.x.dJ, self.R)
        phi, theta = 1.0 + phi_excess, 1.0 + theta_excess
        check_admissible(theta, "Jbar")
        theta3_excess = cube_excess(theta_excess)
        U = 0.5 * self.k * float(np.sum(theta3_excess**2 * self.c))
        if order == 0:
            return U, None, None, None
        force_m = self.k * theta3_excess if force_pressure is None else force_pressure
        g = (3.0 * theta**2 * force_m * self.c) @ self.R                                  # dU/dphi_q
        dphi = phi / (3.0 * kin.J)
        W_x[..., J] += g * dphi
        if order == 1:
            return U, None, None, VolumetricConstraint(self.k, theta3_excess, None)
        # U = sum_p c_p psi(theta_p^3 - 1): its Hessian is sum_p c_p [m_p d2(theta^3) +
        # k d(theta^3) d(theta^3)^T], m_p = k (theta_p^3 - 1) or the carried pressure
        m = curvature_multiplier(self.k, theta3_excess, pressure)
        g_tangent = (3.0 * theta**2 * m * self.c) @ self.R
        if W_x_tangent is not W_x:
            W_x_tangent[..., J] += g_tangent * dphi
        W_xx[..., J, J] += g_tangent * (-2.0 * phi / (9.0 * kin.J**2))
        beta = (self.R[None] * dphi[:, None, :]) @ kin.b_J                   # (n, p, c)
        d2u = (9.0 * self.k * theta**4 + 6.0 * theta * m) * self.c
        constraint = VolumetricConstraint(self.k, theta3_excess, 3.0 * theta[..., None]**2 * beta)
        return U, None, np.swapaxes(beta * d2u[..., None], 1, 2) @ beta, constraint

    def pressure_at(self, U, local, kin):
        """k (Jbar - 1) at the points ``local`` (q, 3) from the element's own projection of
        its volume points' J^(1/3) (what :meth:`evaluate` penalizes at its rule's points):
        (n, q).  On the linear section Jbar depends on x only."""
        volume = Kinematics(U, self.volume, need_I2=False, only_J=True)
        R = self.basis(np.asarray(local, float)) @ self.projection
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
