"""Element integrals of an energy density: energy, generalized force, tangent.

For a density W(F) integrated with points q and weights w_q, F = E^T G_q, so
with dF_aj / dE_kb = delta_ab G_qkj (SPEC section 1):

    U       = sum_q w_q W_q
    Q_ka    = sum_q w_q P_qaj G_qkj                         (force, dU/dE)
    K_kalb  = sum_q w_q G_qkj A_qajbm G_qlm                 (tangent, d2U/dE dE)

All elements of a layered beam are congruent, so the shape gradients ``G``
(q, 8, 3) are shared and the contractions are batched matrix products over
every element and point at once.  Element vectors are (n_el, 8, 3) slot
arrays; element matrices are (n_el, 24, 24) in coordinate order 3 k + a.
"""
from __future__ import annotations

import numpy as np
import scipy.sparse as sp


class InadmissibleState(ArithmeticError):
    """J <= 0 (or a non-finite value) at an integration point: not a state (SPEC section 2)."""


def check_admissible(J, what="J"):
    bad = ~(J > 0.0)   # catches NaN too
    if bad.any():
        raise InadmissibleState(f"{what} <= 0 or not finite at {int(bad.sum())} integration "
                                f"point(s) (min {np.nanmin(J):.3g})")


def integrate_energy(W, w):
    return float(np.einsum("eq,q->", W, w))


def integrate_force(P, G, w):
    """(n_el, q, 3, 3) stresses -> (n_el, 8, 3) element forces."""
    return np.einsum("eqaj,qkj->eka", P * w[:, None, None], G, optimize=True)


def integrate_gradient_vectors(P, G):
    """Per point: dX/dE for a scalar X with dX/dF = P: (n_el, q, 8, 3), not summed."""
    return np.einsum("eqaj,qkj->eqka", P, G, optimize=True)


def integrate_tangent(A, G, w):
    """(n_el, q, 3, 3, 3, 3) moduli -> (n_el, 24, 24) element tangents."""
    n_el, nq = A.shape[:2]
    # T[e, q, a, j, b, l] = sum_m A[e, q, a, j, b, m] G[q, l, m]
    T = A.reshape(n_el, nq, 27, 3) @ np.swapaxes(G, 1, 2)[None]
    T = T.reshape(n_el, nq, 3, 3, 24).transpose(0, 1, 3, 2, 4).reshape(n_el, nq * 3, 72)
    wG = (G * w[:, None, None]).transpose(1, 0, 2).reshape(8, nq * 3)   # [k, (q j)]
    K = (wG[None] @ T).reshape(n_el, 8, 3, 3, 8)                        # [k, a, b, l]
    return K.transpose(0, 1, 2, 4, 3).reshape(n_el, 24, 24)


class SparseAssembler:
    """Scatter (n_el, s, s) element matrices into a CSR matrix of fixed pattern.

    Element e occupies rows and columns first[e] ... first[e] + s - 1; the
    pattern and the scatter permutation are computed once.
    """

    def __init__(self, first, block, size):
        index = np.asarray(first)[:, None] + np.arange(block)
        lin = (index[:, :, None] * size + index[:, None, :]).ravel()
        unique, self._scatter = np.unique(lin, return_inverse=True)
        rows, self._cols = np.divmod(unique, size)
        self._indptr = np.searchsorted(rows, np.arange(size + 1))
        self.size, self._nnz = size, unique.size

    def assemble(self, element_matrices) -> sp.csr_matrix:
        data = np.bincount(self._scatter, weights=element_matrices.ravel(), minlength=self._nnz)
        return sp.csr_matrix((data, self._cols, self._indptr), shape=(self.size, self.size))
