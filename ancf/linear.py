"""Sparse direct solves for matrices of a fixed sparsity pattern.

The reduced tangents T^T K T of a beam are banded once their unknowns are
ordered along the beam; reverse Cuthill-McKee finds that order from the
pattern (computed once), and SuperLU then factors in the natural order with
symmetric-mode pivoting -- about half the time of its default COLAMD here.
"""
from __future__ import annotations

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from scipy.sparse.csgraph import reverse_cuthill_mckee


class SparseSolver:
    def __init__(self):
        self._perm = None
        self._inverse = None

    def factor(self, K: sp.spmatrix):
        """Factor K; returns solve(b).  Raises RuntimeError for an exactly singular K."""
        K = K.tocsr()
        if self._perm is None or self._perm.size != K.shape[0]:
            self._perm = reverse_cuthill_mckee(K, symmetric_mode=True)
            self._inverse = np.argsort(self._perm)
        p = self._perm
        lu = spla.splu(K[p][:, p].tocsc(), permc_spec="NATURAL", diag_pivot_thresh=0.1,
                       options={"SymmetricMode": True})

        def solve(b):
            return lu.solve(np.asarray(b)[p])[self._inverse]
        return solve
