"""Invariants of F at integration points, and their derivatives in the element coordinates.

Every energy of this project is a function of x = (I1, I2, J) at points
(SPEC sections 2, 3), so the element force and tangent follow from the
derivatives of the invariants with respect to the element coordinates e (24 or
42, :mod:`ancf.element.shape`: n slots of 3-vectors):

    dU/de   = sum_q sum_a W_a b_a                        b_a = dx_a/de
    d2U/de2 = sum_q [ sum_ab W_ab b_a b_b^T  +  sum_a W_a d2x_a/de2 ]

With F = sum_k E_k (x) G_k (G_k the gradient of shape function k at the
point) the invariant Hessians contract to small shape-gradient products,
which depend on the point only and are computed once:

    d2I1/de_ka de_lb = 2 (G_k . G_l) delta_ab
    d2J /de_ka de_lb = eps_abc F_cn (G_k x G_l)_n
    d2I2/de_ka de_lb = 4 f_ka f_lb - 2 f_la f_kb
                       + 2 (I1 G_k . G_l - G_k^T C G_l) delta_ab - 2 B_ab G_k . G_l

(f_k = F G_k, C = F^T F, B = F F^T; b_I1 = 2 f, so the first I2 term is
W_2 b_I1 b_I1^T).  No fourth-order moduli tensor is ever formed.  Two
implementations of these sums, behind one switch (:data:`ancf.element.kernels.BACKEND`):
the compiled kernels of :mod:`ancf.element.kernels` (the default) loop over the points
of each element; the NumPy code below, the reference they are tested against,
does every contraction over the points as one matrix product for all elements.
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from . import kernels
from .materials import Invariants
from .shape import LINEAR_SECTION, deformation_gradient

I1, I2, J = 0, 1, 2


@dataclass(frozen=True)
class PointSet:
    """Integration points of one element (all elements are congruent): the shape
    gradients there, the weights and the point structures of the invariant Hessians."""

    G: np.ndarray        # (q, n, 3) shape gradients of the n slots
    w: np.ndarray        # (q,) weights

    @classmethod
    def at(cls, points, weights, l, element=LINEAR_SECTION):
        points = np.asarray(points, float)
        return cls(element.shape_gradients(points[:, 0], points[:, 1], points[:, 2], l),
                   np.asarray(weights, float))

    @property
    def size(self):
        return self.w.size

    @property
    def slots(self):
        return self.G.shape[1]

    @cached_property
    def dots(self):                               # (q, n^2): G_k . G_l
        return np.einsum("qki,qli->qkl", self.G, self.G).reshape(self.size, self.slots**2)

    @cached_property
    def crosses(self):                            # (3q, n^2): (G_k x G_l)_n, rows (q, n)
        X = np.cross(self.G[:, :, None, :], self.G[:, None, :, :])          # (q, n, n, 3)
        return X.transpose(0, 3, 1, 2).reshape(3 * self.size, self.slots**2)

    @cached_property
    def products(self):                           # (9q, n^2): G_ki G_lj, rows (q, i, j)
        return np.einsum("qki,qlj->qijkl", self.G, self.G).reshape(9 * self.size, self.slots**2)


def cofactor(F):
    """cof F = dJ/dF = J F^-T, written out (valid for any J, also J <= 0)."""
    a, b, c = F[..., 0, 0], F[..., 0, 1], F[..., 0, 2]
    d, e, f = F[..., 1, 0], F[..., 1, 1], F[..., 1, 2]
    g, h, i = F[..., 2, 0], F[..., 2, 1], F[..., 2, 2]
    return np.stack([np.stack([e * i - f * h, f * g - d * i, d * h - e * g], -1),
                     np.stack([c * h - b * i, a * i - c * g, b * g - a * h], -1),
                     np.stack([b * f - c * e, c * d - a * f, a * e - b * d], -1)], -2)


class Kinematics:
    """F, the invariants and their e-gradients at a point set, for all elements.

    Built from the element *displacements* U = E - E_ref: for the straight
    reference E_ref^T G = I exactly, so H = U^T G = F - I is formed without
    the cancellation that k (J - 1) would amplify (1e9 x 1e-15 is a force).

    ``backend`` (default :data:`ancf.element.kernels.BACKEND`): ``"compiled"`` sums per
    element in :mod:`ancf.element.kernels`, ``"numpy"`` for all elements at once below;
    the same mathematics.
    """

    def __init__(self, U, points: PointSet, need_I2: bool, only_J: bool = False, backend=None):
        self.points, self.need_I2, self.only_J = points, need_I2 and not only_J, only_J
        self.compiled = (kernels.BACKEND if backend is None else backend) == "compiled"
        if self.compiled:
            self.H, d1, d2, dJ = kernels.kinematics(_array(U), points.G, bool(need_I2))
            self.x = Invariants(3.0 + d1, 3.0 + d2 if need_I2 else None, 1.0 + dJ, d1,
                                d2 if need_I2 else None, dJ)
        else:
            self.H = deformation_gradient(U, points.G)                      # (n, q, 3, 3)
            self.x = Invariants.of(self.H, need_I2)
        self.I1, self.I2, self.J = self.x.I1, self.x.I2, self.x.J

    @cached_property
    def F(self):
        return self.H + np.eye(3)

    @cached_property
    def cof(self):
        return cofactor(self.F)

    @cached_property
    def C(self):
        return np.swapaxes(self.F, -1, -2) @ self.F

    @property
    def used(self):
        """The invariants the energy depends on, in the order of the rows of :attr:`b`."""
        return (J,) if self.only_J else (I1, I2, J) if self.need_I2 else (I1, J)

    @cached_property
    def b(self):
        """dx/de for the used invariants: (n, q, len(used), 3 slots)."""
        if self.compiled:
            return kernels.gradients(self.H, self.points.G, self.I1, not self.only_J, self.need_I2)
        dx_dF = ([] if self.only_J else [2.0 * self.F]) + (
            [2.0 * (self.I1[..., None, None] * self.F - self.F @ self.C)] if self.need_I2 else []) + [self.cof]
        n, q, m, slots = self.F.shape[0], self.points.size, len(dx_dF), self.points.slots
        # one (n m 3 x 3) @ (3 x slots) product per point: b[e, q, x, k, a] = sum_j D[e, q, x, a, j] G[q, k, j]
        D = np.stack(dx_dF, axis=0).transpose(2, 1, 0, 3, 4).reshape(q, n * m * 3, 3)
        b = (D @ np.swapaxes(self.points.G, 1, 2)).reshape(q, n, m, 3, slots)
        return b.transpose(1, 0, 2, 4, 3).reshape(n, q, m, 3 * slots)

    @cached_property
    def b_J(self):
        """dJ/de alone: (n, q, 3 slots), the row of :attr:`b` that the penalty's constraint
        and the F-bar projection need (compiled: without the other rows)."""
        if self.compiled and "b" not in self.__dict__:
            return kernels.gradients(self.H, self.points.G, self.I1, False, False)[..., 0, :]
        return self.b[..., -1, :]

    def force(self, W_x):
        """sum_q sum_a W_a b_a -> (n, 3 slots), for W_x (n, q, 3) with the weights included."""
        if self.compiled:
            return kernels.forces(self.H, self.points.G, self.I1, _array(W_x), not self.only_J, self.need_I2)
        n, q, m, c = self.b.shape
        return (W_x[..., self.used].reshape(n, 1, q * m) @ self.b.reshape(n, q * m, c))[:, 0]

    def tangent(self, W_x, W_xx):
        """sum_q [sum_ab W_ab b_a b_b^T + sum_a W_a d2x_a/de2] -> (n, 3 slots, 3 slots)."""
        if self.compiled:
            return self.force_and_tangent(W_x, W_x, W_xx)[1]
        used = list(self.used)
        return rank_one_terms(self.b, W_xx[..., used, :][..., used]) + self.hessian_terms(W_x)

    def force_and_tangent(self, W_x, W_x_tangent, W_xx):
        """(:meth:`force` of W_x, :meth:`tangent` of W_x_tangent and W_xx), in one pass over
        the points when compiled."""
        if not self.compiled:
            return self.force(W_x), self.tangent(W_x_tangent, W_xx)
        p, has_I1 = self.points, not self.only_J
        Q, K, Rd, Rp, Rc, S = kernels.forces_and_tangents(self.H, p.G, self.I1, _array(W_x),
                                                          _array(W_x_tangent), _array(W_xx),
                                                          has_I1, self.need_I2)
        # the point sums of the Hessian terms: one matrix product for all elements each
        n = K.shape[0]
        Hd = (Rd.reshape(-1, p.size) @ p.dots).reshape(n, -1, p.slots**2) if has_I1 else Rd
        Hp = Rp @ p.products if self.need_I2 else Rp
        Z = (Rc.reshape(3 * n, 3 * p.size) @ p.crosses).reshape(n, 3, p.slots**2)
        return Q, kernels.add_hessian_terms(K, Hd, Hp, Z, S, has_I1, self.need_I2)

    def hessian_terms(self, W_x):
        """sum_q sum_a W_a d2x_a/de2 for per-point coefficients W_x (n, q, 3) (weights included)."""
        n, q, s = W_x.shape[0], W_x.shape[1], self.points.slots
        c1, c2, cJ = W_x[..., I1], W_x[..., I2], W_x[..., J]
        eye = np.eye(3)[:, :, None]
        blocks = np.zeros((n, 3, 3, s * s))        # [a, b, (k l)]
        scalar = 0.0 if self.only_J else 2.0 * c1  # coefficient of (G_k . G_l) delta_ab
        if self.need_I2:
            scalar = scalar + 2.0 * c2 * self.I1
            blocks -= 2.0 * ((c2[..., None, None] * self.C).reshape(n, 9 * q)
                             @ self.points.products)[:, None, None, :] * eye          # G_k^T C G_l
            B = self.F @ np.swapaxes(self.F, -1, -2)
            blocks -= 2.0 * ((c2[..., None, None] * B).transpose(0, 2, 3, 1).reshape(n * 9, q)
                             @ self.points.dots).reshape(n, 3, 3, s * s)              # B_ab G_k . G_l
        if not self.only_J:
            blocks += (scalar @ self.points.dots)[:, None, None, :] * eye
        # eps_abc F_cn (G_k x G_l)_n
        Z = (cJ[..., None, None] * self.F).transpose(0, 2, 1, 3).reshape(n, 3, 3 * q) @ self.points.crosses
        for a, b, c in ((0, 1, 2), (1, 2, 0), (2, 0, 1)):
            blocks[:, a, b] += Z[:, c]
            blocks[:, b, a] -= Z[:, c]
        K = blocks.reshape(n, 3, 3, s, s).transpose(0, 3, 1, 4, 2).reshape(n, 3 * s, 3 * s)
        if self.need_I2:
            # 4 W_2 f_ka f_lb - 2 W_2 f_la f_kb = W_2 (b_ka b_lb - b_la b_kb / 2) with b = b_I1
            b1 = self.b[..., 0, :]
            S = np.swapaxes(c2[..., None] * b1, 1, 2) @ b1
            K += S - 0.5 * S.reshape(n, s, 3, s, 3).transpose(0, 3, 2, 1, 4).reshape(n, 3 * s, 3 * s)
        return K


def _array(x):
    """What the compiled kernels take: a contiguous float array."""
    return np.ascontiguousarray(x, float)


def rank_one_terms(b, W_xx):
    """sum_q sum_ab W_ab b_a b_b^T: (n, q, m, c) gradients, (n, q, m, m) coefficients -> (n, c, c)."""
    n, q, m, c = b.shape
    Wb = (W_xx @ b).reshape(n, q * m, c)
    return np.ascontiguousarray(np.swapaxes(b.reshape(n, q * m, c), 1, 2)) @ Wb
