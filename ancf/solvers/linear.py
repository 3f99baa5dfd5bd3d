"""Direct solves for the reduced matrices of a beam (fixed sparsity pattern).

The reduced tangents T^T K T (and M, and Newmark/Radau iteration matrices
g M + K) of a beam are banded once their unknowns are ordered along the
beam.  Reverse Cuthill-McKee finds that order from the pattern, once per
pattern, and so are the places of the entries in LAPACK's band storage; the
matrix is then factored by LAPACK's banded LU with partial pivoting
(gbtrf/gbtrs, real or complex), which costs n b^2 for bandwidth b: a few
milliseconds for the 3-layer cantilever (n = 1440, b = 56).
Small matrices (n <= 200, e.g. the 4-element pendulum) are factored dense,
where SuperLU's set-up costs more than the factorization; matrices whose
ordered bandwidth is not small (b > n/8) go to SuperLU.
"""
from __future__ import annotations

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from scipy.linalg import get_lapack_funcs, lu_factor, lu_solve
from scipy.sparse.csgraph import reverse_cuthill_mckee

from ancf.model.assembly import canonical_csr, same_pattern


DENSE_SIZE = 200


class SparseSolver:
    """``factor(K)`` returns ``solve(b)``; raises RuntimeError for an exactly singular K.

    ``ordering``: a bandwidth-reducing permutation of the unknowns known from
    the model (e.g. station by station along the beam); reverse Cuthill-McKee
    of the pattern otherwise.  ``symmetric``: the caller's matrices are
    symmetric (tangents, iteration matrices g M + K), so a banded Cholesky is
    tried before the LU.
    """

    def __init__(self, ordering=None, symmetric=False):
        self._pattern = None
        self._given = None if ordering is None else np.asarray(ordering)
        self.symmetric = symmetric
        self._spd, self._since_cholesky = True, 0

    def state(self) -> dict:
        """What decides the next factorization's kind (Cholesky tried or not), for a checkpoint:
        a resumed run must factor as the uninterrupted one did, to the bit."""
        return {"spd": self._spd, "since_cholesky": self._since_cholesky}

    def restore(self, state: dict) -> None:
        self._spd, self._since_cholesky = bool(state["spd"]), int(state["since_cholesky"])

    def _ordering(self, K: sp.csr_matrix):
        """perm, inverse, bandwidth and where K's entries go in the band storages (LU, and
        the lower triangle for Cholesky), computed once per sparsity pattern."""
        if self._pattern is None or not same_pattern(K, self._pattern[0], self._pattern[1]):
            perm = (self._given if self._given is not None and self._given.size == K.shape[0]
                    else reverse_cuthill_mckee(K, symmetric_mode=True))
            inverse = np.argsort(perm)
            rows = inverse[np.repeat(np.arange(K.shape[0]), np.diff(K.indptr))]
            cols = inverse[K.indices]
            b = int(np.abs(rows - cols).max(initial=0))
            lower = rows >= cols
            places = (_band_places(2 * b + rows - cols, cols, 3 * b + 1),           # kl = ku = b
                      lower, _band_places(rows[lower] - cols[lower], cols[lower], b + 1))
            self._pattern = (K.indptr, K.indices, perm, inverse, b, places)
        return self._pattern[2:]

    def factor(self, K: sp.spmatrix):
        n = K.shape[0]
        if n <= DENSE_SIZE:
            lu = lu_factor(K.toarray() if sp.issparse(K) else np.asarray(K), check_finite=False)
            if np.any(np.diag(lu[0]) == 0.0):
                raise RuntimeError("singular matrix")
            return lambda rhs: lu_solve(lu, rhs, check_finite=False)
        K = canonical_csr(K)
        perm, inverse, bandwidth, (lu_places, lower, cholesky_places) = self._ordering(K)
        if bandwidth > max(n // 8, 8):
            lu = spla.splu(K.tocsc())
            return lu.solve
        factors = None
        # Cholesky when the last one worked or every few factorizations (Newton tangents of
        # a rotating beam are often indefinite, and a failed attempt is wasted time)
        if self.symmetric and (self._spd or self._since_cholesky >= 4):
            factors = _banded_cholesky(cholesky_places, K.data[lower], n, bandwidth, K.dtype)
            self._spd, self._since_cholesky = factors is not None, 0
        if factors is None:
            self._since_cholesky += 1
            factors = _banded_lu(lu_places, K.data, n, bandwidth, K.dtype)
        dtype, solve_permuted = factors

        def solve_real(rhs):
            return solve_permuted(rhs[perm])[inverse]

        def solve(rhs):
            rhs = np.asarray(rhs)
            if np.iscomplexobj(rhs) and not np.issubdtype(dtype, np.complexfloating):
                return solve_real(rhs.real) + 1j * solve_real(rhs.imag)
            return solve_real(rhs.astype(dtype, copy=False))
        return solve


def _band_places(band_rows, cols, band_height):
    """Flat places of entries in LAPACK band storage ab[band_row, col], column-major as
    LAPACK wants it."""
    return cols * band_height + band_rows


def _band_storage(places, values, shape, dtype):
    """The band storage with the (unique) entries ``values`` at ``places``."""
    ab = np.zeros(shape[0] * shape[1], dtype)
    ab[places] = values
    return ab.reshape(shape[1], shape[0]).T


def _banded_cholesky(places, values, n, b, dtype):
    """pbtrf/pbtrs of a symmetric positive definite banded matrix (lower storage: the
    entries on and below the diagonal at ``places``), or None if the matrix is not
    (numerically) SPD, at about a quarter of the cost of the LU.  (Static tangents of
    position-tied layers are often not: docs/ancf.md, "Performance".)"""
    if np.issubdtype(dtype, np.complexfloating):
        return None
    ab = _band_storage(places, values, (b + 1, n), dtype)
    pbtrf, pbtrs = get_lapack_funcs(("pbtrf", "pbtrs"), (ab,))
    c, info = pbtrf(ab, lower=1, overwrite_ab=True)
    if info != 0:
        return None

    def solve(rhs):
        x, info = pbtrs(c, rhs, lower=1)
        if info != 0:
            raise RuntimeError(f"banded solve failed (pbtrs info {info})")
        return x
    return dtype, solve


def _banded_lu(places, values, n, b, dtype):
    """gbtrf/gbtrs with partial pivoting (any nonsingular banded matrix; kl = ku = b)."""
    ab = _band_storage(places, values, (3 * b + 1, n), dtype)
    gbtrf, gbtrs = get_lapack_funcs(("gbtrf", "gbtrs"), (ab,))
    lu, piv, info = gbtrf(ab, b, b, overwrite_ab=True)
    if info != 0:
        raise RuntimeError(f"singular matrix (gbtrf info {info})")

    def solve(rhs):
        x, info = gbtrs(lu, b, b, rhs, piv)
        if info != 0:
            raise RuntimeError(f"banded solve failed (gbtrs info {info})")
        return x
    return lu.dtype, solve
