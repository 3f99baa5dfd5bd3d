"""Compiled element kernels: the sums of :mod:`ancf.element.invariants` fused per element.

The mathematics is that of :mod:`ancf.element.invariants` (SPEC sections 1-3), term
for term: F = I + U^T G at every point, the invariant excesses of
:class:`ancf.element.materials.Invariants`, their e-gradients b_a = (dx_a/dF) G^T, the
force sum_q sum_a W_a b_a and the tangent

    sum_q [ sum_ab W_ab b_a b_b^T + sum_a W_a d2x_a/de2 ]

with the invariant Hessians written through G_k . G_l, G_ki G_lj and
G_k x G_l (the formulas of the :mod:`ancf.element.invariants` docstring), for either
element (n = 8 or 14 slots: the loops take n from the shape gradients G).  The NumPy
code there forms them for all elements at once with (n, q, m, 3 n)
intermediates and permuted copies, which is where a force + tangent spent
its time (docs/ancf.md, "Performance").  Here one compiled loop per element
visits its points once, with F, dx/dF and b in registers, and produces

* the force, and the rank-one part as one matrix product per element,
  B^T (W B) with the rows of B the b_a of every point (BLAS through np.dot:
  hand-written loops over the 3 n x 3 n entries run at a tenth of its speed),
* the per-point coefficients of the Hessian part (2 W_1 + 2 W_2 I1, W_2 B_ab,
  W_2 C_ij, W_J F_cn), which are contracted with the (q, n^2) point structures
  of :class:`ancf.element.invariants.PointSet` in one matrix product for all elements
  and added to the slot blocks by :func:`add_hessian_terms`.

Different summation order only: the results equal the NumPy path's to
round-off (tests/test_ancf_kernels.py).

``BACKEND`` is the one switch (:mod:`ancf.element.backend`): ``"compiled"`` (the
default where numba imports; ANCF_KERNELS=numpy selects the other) or ``"numpy"``.  The flags of
the kernels are those of :class:`ancf.element.invariants.Kinematics`: I1 is used
unless only J is (``has_I1``), I2 for Mooney-Rivlin with I2 terms
(``has_I2``), J always.
"""
from __future__ import annotations

import numpy as np

from .backend import BackendError, chosen_backend  # noqa: F401 (BackendError: the entry points' catch)

try:
    from numba import njit
except ImportError:                       # pragma: no cover - numba is in run.sh's packages
    njit = None

BACKEND = chosen_backend()


def _jit(fn):
    return fn if njit is None else njit(cache=True, nogil=True)(fn)


@_jit
def kinematics(U, G, with_I2):
    """H = U^T G (n, q, 3, 3) and the invariant excesses d1, d2, dJ (n, q) of
    :class:`ancf.element.materials.Invariants` (d2 zero unless ``with_I2``).

    The nine sums H_ij = sum_k U_ki G_kj run over the slots in nine registers (an
    (i, j, k) loop over the arrays ran at a third of the speed); each is summed in
    slot order, and every other sum in the order of the loops it replaced, so the values
    are those of the earlier kernel bit for bit (no fast-math: the compiler keeps the order)."""
    n, q, slots = U.shape[0], G.shape[0], G.shape[1]
    Hs = np.empty((n, q, 3, 3))
    d1, d2, dJ = np.empty((n, q)), np.zeros((n, q)), np.empty((n, q))
    S = np.empty((3, 3))
    for e in range(n):
        Ue = U[e]
        for p in range(q):
            Gp = G[p]
            h00 = h01 = h02 = h10 = h11 = h12 = h20 = h21 = h22 = 0.0
            for k in range(slots):
                u0, u1, u2, g0, g1, g2 = Ue[k, 0], Ue[k, 1], Ue[k, 2], Gp[k, 0], Gp[k, 1], Gp[k, 2]
                h00 += u0 * g0
                h01 += u0 * g1
                h02 += u0 * g2
                h10 += u1 * g0
                h11 += u1 * g1
                h12 += u1 * g2
                h20 += u2 * g0
                h21 += u2 * g1
                h22 += u2 * g2
            H = Hs[e, p]
            H[0, 0], H[0, 1], H[0, 2] = h00, h01, h02
            H[1, 0], H[1, 1], H[1, 2] = h10, h11, h12
            H[2, 0], H[2, 1], H[2, 2] = h20, h21, h22
            trH = h00 + h11 + h22
            HH = (0.0 + h00 * h00 + h01 * h10 + h02 * h20 + h10 * h01 + h11 * h11 + h12 * h21
                  + h20 * h02 + h21 * h12 + h22 * h22)                              # tr H^2
            det = (h00 * (h11 * h22 - h12 * h21) - h01 * (h10 * h22 - h12 * h20)
                   + h02 * (h10 * h21 - h11 * h20))
            dJ[e, p] = trH + 0.5 * (trH * trH - HH) + det
            # S = C - I = H + H^T + H^T H; its trace from the diagonal
            trS = ((h00 + h00 + h00 * h00 + h10 * h10 + h20 * h20)
                   + (h11 + h11 + h01 * h01 + h11 * h11 + h21 * h21)
                   + (h22 + h22 + h02 * h02 + h12 * h12 + h22 * h22))
            d1[e, p] = trS
            if with_I2:
                for i in range(3):
                    for j in range(3):
                        S[i, j] = H[i, j] + H[j, i] + H[0, i] * H[0, j] + H[1, i] * H[1, j] + H[2, i] * H[2, j]
                SS = 0.0
                for i in range(3):
                    for j in range(3):
                        SS += S[i, j] * S[i, j]
                d2[e, p] = 2.0 * trS + 0.5 * (trS * trS - SS)
    return Hs, d1, d2, dJ


@_jit
def _mat3(A):
    return (A[0, 0], A[0, 1], A[0, 2], A[1, 0], A[1, 1], A[1, 2], A[2, 0], A[2, 1], A[2, 2])


@_jit
def _gradient_factors(H, I1, has_I2):
    """F = I + H and dx/dF for x = I1, I2, J as 9-tuples (row-major; dI2/dF zero unless
    ``has_I2``): scalars, which the compiler keeps in registers."""
    h = _mat3(H)
    F = (h[0] + 1.0, h[1], h[2], h[3], h[4] + 1.0, h[5], h[6], h[7], h[8] + 1.0)
    cof = (F[4] * F[8] - F[5] * F[7], F[5] * F[6] - F[3] * F[8], F[3] * F[7] - F[4] * F[6],
           F[2] * F[7] - F[1] * F[8], F[0] * F[8] - F[2] * F[6], F[1] * F[6] - F[0] * F[7],
           F[1] * F[5] - F[2] * F[4], F[2] * F[3] - F[0] * F[5], F[0] * F[4] - F[1] * F[3])
    D1 = (2.0 * F[0], 2.0 * F[1], 2.0 * F[2], 2.0 * F[3], 2.0 * F[4], 2.0 * F[5],
          2.0 * F[6], 2.0 * F[7], 2.0 * F[8])
    D2 = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    if has_I2:
        # dI2/dF = 2 (I1 F - F C) = 2 (I1 F - B F), B = F F^T
        B00 = F[0] * F[0] + F[1] * F[1] + F[2] * F[2]
        B01 = F[0] * F[3] + F[1] * F[4] + F[2] * F[5]
        B02 = F[0] * F[6] + F[1] * F[7] + F[2] * F[8]
        B11 = F[3] * F[3] + F[4] * F[4] + F[5] * F[5]
        B12 = F[3] * F[6] + F[4] * F[7] + F[5] * F[8]
        B22 = F[6] * F[6] + F[7] * F[7] + F[8] * F[8]
        D2 = (2.0 * (I1 * F[0] - (B00 * F[0] + B01 * F[3] + B02 * F[6])),
              2.0 * (I1 * F[1] - (B00 * F[1] + B01 * F[4] + B02 * F[7])),
              2.0 * (I1 * F[2] - (B00 * F[2] + B01 * F[5] + B02 * F[8])),
              2.0 * (I1 * F[3] - (B01 * F[0] + B11 * F[3] + B12 * F[6])),
              2.0 * (I1 * F[4] - (B01 * F[1] + B11 * F[4] + B12 * F[7])),
              2.0 * (I1 * F[5] - (B01 * F[2] + B11 * F[5] + B12 * F[8])),
              2.0 * (I1 * F[6] - (B02 * F[0] + B12 * F[3] + B22 * F[6])),
              2.0 * (I1 * F[7] - (B02 * F[1] + B12 * F[4] + B22 * F[7])),
              2.0 * (I1 * F[8] - (B02 * F[2] + B12 * F[5] + B22 * F[8])))
    return F, D1, D2, cof


@_jit
def _rows(has_I1, has_I2):
    """m, the number of used invariants, and the rows of I1, I2, J among them."""
    m = (1 if has_I1 else 0) + (1 if has_I2 else 0) + 1
    return m, 0, (1 if has_I2 else 0), m - 1


@_jit
def _b(D, i, g0, g1, g2):
    """Component i of D G_k^T, for a 9-tuple D and the shape gradient G_k = (g0, g1, g2)."""
    return D[3 * i] * g0 + D[3 * i + 1] * g1 + D[3 * i + 2] * g2


@_jit
def gradients(Hs, G, I1, has_I1, has_I2):
    """b = dx/de of the used invariants: (n, q, m, 3 slots)."""
    n, q, slots = Hs.shape[0], Hs.shape[1], G.shape[1]
    m, i1, i2, iJ = _rows(has_I1, has_I2)
    out = np.empty((n, q, m, 3 * slots))
    for e in range(n):
        for p in range(q):
            _, D1, D2, DJ = _gradient_factors(Hs[e, p], I1[e, p], has_I2)
            for k in range(slots):
                g0, g1, g2 = G[p, k, 0], G[p, k, 1], G[p, k, 2]
                for i in range(3):
                    out[e, p, iJ, 3 * k + i] = _b(DJ, i, g0, g1, g2)
                    if has_I1:
                        out[e, p, i1, 3 * k + i] = _b(D1, i, g0, g1, g2)
                    if has_I2:
                        out[e, p, i2, 3 * k + i] = _b(D2, i, g0, g1, g2)
    return out


@_jit
def _force_weights(W, has_I1, has_I2):
    """(W_1, W_2, W_J) of one point, zero for an invariant the energy does not use."""
    return (W[0] if has_I1 else 0.0), (W[1] if has_I2 else 0.0), W[2]


@_jit
def forces(Hs, G, I1, W_x, has_I1, has_I2):
    """sum_q sum_a W_a b_a (n, 3 slots) for W_x (n, q, 3) with the weights included."""
    n, q, slots = Hs.shape[0], Hs.shape[1], G.shape[1]
    Q = np.zeros((n, 3 * slots))
    for e in range(n):
        for p in range(q):
            _, D1, D2, DJ = _gradient_factors(Hs[e, p], I1[e, p], has_I2)
            f1, f2, fJ = _force_weights(W_x[e, p], has_I1, has_I2)
            for k in range(slots):
                g0, g1, g2 = G[p, k, 0], G[p, k, 1], G[p, k, 2]
                for i in range(3):
                    Q[e, 3 * k + i] += (f1 * _b(D1, i, g0, g1, g2) + f2 * _b(D2, i, g0, g1, g2)
                                        + fJ * _b(DJ, i, g0, g1, g2))
    return Q


@_jit
def forces_and_tangents(Hs, G, I1, W_x, W_x_tangent, W_xx, has_I1, has_I2):
    """The force sum_q sum_a W_a b_a (n, c) for W_x, the rank-one part of the tangent
    sum_q sum_ab W_ab b_a b_b^T (n, c, c) for W_xx (c = 3 slots), and the per-point coefficients of its
    Hessian part for W_x_tangent (all (n, q, ...) with the weights included), which
    :func:`add_hessian_terms` contracts with the point structures.

    Returns Q, K, Rd (n, 1 or 10, q): 2 W_1 + 2 W_2 I1 and -2 W_2 B_ab (coefficients of
    G_k . G_l), Rp (n, 9q): -2 W_2 C_ij (of G_ki G_lj), Rc (n, 3, 3q): W_J F_cn (of
    (G_k x G_l)_n, rows c of eps_abc), S (n, c, c): sum_q W_2 b_I1 b_I1^T.
    """
    n, q, slots = Hs.shape[0], Hs.shape[1], G.shape[1]
    c = 3 * slots
    m, i1, i2, iJ = _rows(has_I1, has_I2)
    Q, K = np.zeros((n, c)), np.empty((n, c, c))
    Rd = np.zeros((n, 10 if has_I2 else 1, q))
    Rp = np.zeros((n, 9 * q if has_I2 else 0))
    Rc = np.empty((n, 3, 3 * q))
    S = np.empty((n if has_I2 else 0, c, c))
    # the point sums of an element's rank-one parts are matrix products (BLAS through np.dot)
    B, WB = np.empty((m * q, c)), np.empty((m * q, c))             # rows (point, invariant)
    B1, C2B1 = np.empty((q, c)), np.empty((q, c))
    W = np.zeros((3, 3))                                            # W_xx of the used rows
    for e in range(n):
        for p in range(q):
            F, D1, D2, DJ = _gradient_factors(Hs[e, p], I1[e, p], has_I2)
            f1, f2, fJ = _force_weights(W_x[e, p], has_I1, has_I2)
            c1, c2, cJ = W_x_tangent[e, p, 0], W_x_tangent[e, p, 1], W_x_tangent[e, p, 2]
            if has_I1:
                W[i1, i1], W[i1, iJ] = W_xx[e, p, 0, 0], W_xx[e, p, 0, 2]
                W[iJ, i1] = W_xx[e, p, 2, 0]
            if has_I2:
                W[i1, i2], W[i2, i1], W[i2, i2] = W_xx[e, p, 0, 1], W_xx[e, p, 1, 0], W_xx[e, p, 1, 1]
                W[i2, iJ], W[iJ, i2] = W_xx[e, p, 1, 2], W_xx[e, p, 2, 1]
                W[i1, i1] += c2             # 4 W_2 f_ka f_lb = W_2 b_I1 b_I1^T (b_I1 = 2 f)
            W[iJ, iJ] = W_xx[e, p, 2, 2]
            # the rows of this point in B and W B, and its W_xx entries, read once
            row = p * m
            wJ1, wJ2, wJJ = W[iJ, i1], W[iJ, i2], W[iJ, iJ]
            w11, w12, w1J = W[i1, i1], W[i1, i2], W[i1, iJ]
            w21, w22, w2J = W[i2, i1], W[i2, i2], W[i2, iJ]
            BJ, WBJ, B_1, WB_1 = B[row + iJ], WB[row + iJ], B[row + i1], WB[row + i1]
            B_2, WB_2 = B[row + i2], WB[row + i2]
            Qe, Gp = Q[e], G[p]
            for k in range(slots):
                g0, g1, g2 = Gp[k, 0], Gp[k, 1], Gp[k, 2]
                for i in range(3):
                    r = 3 * k + i
                    bJ = _b(DJ, i, g0, g1, g2)
                    b1 = _b(D1, i, g0, g1, g2) if has_I1 else 0.0
                    b2 = _b(D2, i, g0, g1, g2) if has_I2 else 0.0
                    Qe[r] += f1 * b1 + f2 * b2 + fJ * bJ
                    BJ[r] = bJ
                    WBJ[r] = wJ1 * b1 + wJ2 * b2 + wJJ * bJ if has_I1 else wJJ * bJ
                    if has_I1:
                        B_1[r] = b1
                        WB_1[r] = w11 * b1 + w12 * b2 + w1J * bJ
                    if has_I2:
                        B_2[r] = b2
                        WB_2[r] = w21 * b1 + w22 * b2 + w2J * bJ
                        B1[p, r] = b1
                        C2B1[p, r] = c2 * b1
            if has_I1:
                Rd[e, 0, p] = 2.0 * c1
            if has_I2:
                Rd[e, 0, p] += 2.0 * c2 * I1[e, p]
                for i in range(3):
                    for j in range(3):
                        Rd[e, 1 + 3 * i + j, p] = -2.0 * c2 * (F[3 * i] * F[3 * j] + F[3 * i + 1] * F[3 * j + 1]
                                                               + F[3 * i + 2] * F[3 * j + 2])
                        Rp[e, 9 * p + 3 * i + j] = -2.0 * c2 * (F[i] * F[j] + F[3 + i] * F[3 + j]
                                                                + F[6 + i] * F[6 + j])
            for a in range(3):
                for j in range(3):
                    Rc[e, a, 3 * p + j] = cJ * F[3 * a + j]
        np.dot(B.T, WB, K[e])
        if has_I2:
            np.dot(B1.T, C2B1, S[e])
    return Q, K, Rd, Rp, Rc, S


@_jit
def add_hessian_terms(K, Hd, Hp, Z, S, has_I1, has_I2):
    """Add sum_q sum_a W_a d2x_a/de2 to K (n, c, c) in place, from the contractions of
    :func:`forces_and_tangents`' coefficients with the point structures (n, ., slots^2):
    Hd = Rd G_k . G_l, Hp = Rp G_ki G_lj, Z = Rc (G_k x G_l)_n, and S."""
    n, slots = K.shape[0], K.shape[1] // 3
    for e in range(n):
        Ke = K[e]
        if has_I1:
            for k in range(slots):
                for l in range(slots):
                    kl = slots * k + l
                    diagonal = Hd[e, 0, kl] + (Hp[e, kl] if has_I2 else 0.0)
                    for a in range(3):
                        Ke[3 * k + a, 3 * l + a] += diagonal
                    if has_I2:
                        for a in range(3):
                            for a2 in range(3):
                                # -2 W_2 B_ab G_k . G_l and -2 W_2 f_la f_kb = -S[(k, b), (l, a)] / 2
                                Ke[3 * k + a, 3 * l + a2] += (Hd[e, 1 + 3 * a + a2, kl]
                                                              - 0.5 * S[e, 3 * k + a2, 3 * l + a])
        # eps_abc F_cn (G_k x G_l)_n on the blocks (a, b) and (b, a)
        for a, a2, c in ((0, 1, 2), (1, 2, 0), (2, 0, 1)):
            for k in range(slots):
                for l in range(slots):
                    z = Z[e, c, slots * k + l]
                    Ke[3 * k + a, 3 * l + a2] += z
                    Ke[3 * k + a2, 3 * l + a] -= z
    return K
