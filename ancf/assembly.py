"""Sparse assembly of element matrices.

Element matrices are (n_el, 24, 24) in coordinate order 3 k + a (slot k,
component a); element e owns 24 contiguous coordinates (:mod:`ancf.beam`).
"""
from __future__ import annotations

import numpy as np
import scipy.sparse as sp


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
