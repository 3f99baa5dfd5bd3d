"""Linear constraints D e = d(t) and their elimination e = T q + e_p(t) (SPEC sections 4, 5).

Every constraint of the scenes -- the clamp, a spherical joint (optionally
with prescribed base motion) and the layer ties -- says that some linear
combination of slots (3-vectors r, r_x, r_y, r_z of nodes, see
:mod:`ancf.beam`) equals a given 3-vector, the same weights for all three
components.  So the constraint matrix is D = D_s (x) I_3 on the slot array,
and so is the null-space basis: T = T_s (x) I_3.  Working with D_s keeps the
elimination three times smaller and keeps the three components alike.

The elimination is rank revealing, because tie rules repeat equations (the
same position equation from the two elements of a station): D_s splits into
independent blocks (connected components of the slots it couples), and each
block B is factored by QR with column pivoting, B P = Q R.  Its numerical
rank r (|R_ii| > 1e-10 |R_00|) picks r well-conditioned *dependent* slots;
the others are free coordinates, and the dependent ones follow as

    x_dep = R11^-1 (Q1^T d - R12 x_free).

Rows beyond the rank must be consistent (Q2^T d = 0, for the constant part
and for every prescribed motion): contradicting constraints are an error, not
a least-squares compromise.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import scipy.linalg as la
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components

from .beam import LayeredBeam

RANK_TOLERANCE = 1e-10


class ConstraintError(ValueError):
    """Constraints that contradict each other."""


@dataclass
class Constraints:
    """Rows of D_s X = d(t): each row has slots, weights, a 3-vector and a label."""

    slots: list = field(default_factory=list)
    weights: list = field(default_factory=list)
    values: list = field(default_factory=list)
    labels: list = field(default_factory=list)
    motions: list = field(default_factory=list)   # (row indices, amplitude, frequency, phase)

    def add(self, slots, weights, value=(0.0, 0.0, 0.0), label=""):
        slots, weights = np.asarray(slots), np.asarray(weights, float)
        keep = np.abs(weights) > 1e-14 * np.abs(weights).max()
        self.slots.append(slots[keep])
        self.weights.append(weights[keep])
        self.values.append(np.asarray(value, float))
        self.labels.append(label)
        return len(self.labels) - 1

    def __len__(self):
        return len(self.labels)

    def matrix(self, n_slots) -> sp.csr_matrix:
        rows = np.repeat(np.arange(len(self)), [s.size for s in self.slots])
        return sp.csr_matrix((np.concatenate(self.weights), (rows, np.concatenate(self.slots))),
                             shape=(len(self), n_slots))

    def right_hand_sides(self):
        """The constant part of d and one pattern per prescribed motion: (1 + n_motions, m, 3)."""
        parts = [np.array(self.values).reshape(len(self), 3)]
        for rows, amplitude, _, _ in self.motions:
            part = np.zeros((len(self), 3))
            part[rows] = amplitude
            parts.append(part)
        return np.stack(parts)


# ---------------------------------------------------------------------------
# The constraints of SPEC sections 4 and 5.

def clamp(constraints: Constraints, beam: LayeredBeam, label="supports.clamp"):
    """All 12 coordinates of the X = 0 node of every layer keep their reference values."""
    X0 = beam.reference_slots()
    for b in range(beam.n_beams):
        for k in range(4):
            s = beam.slot(b, 0, k)
            constraints.add([s], [1.0], X0[s], label)


def spherical_joint(constraints: Constraints, beam: LayeredBeam, at, base_motion=None, label="joint"):
    """r(at) is prescribed: at + amplitude sin(2 pi f t + phase) with base motion, else at."""
    slots, weights = beam.point_operator(at)
    rows = [constraints.add(slots, weights, at, label)]
    if base_motion is not None:
        constraints.motions.append((rows, np.asarray(base_motion["amplitude"], float),
                                    float(base_motion["frequency"]), float(base_motion.get("phase", 0.0))))


def _interfaces(beam: LayeredBeam):
    """(lower, upper, offset of the lower side, offset of the upper side) per interface."""
    hl, wl, nz = beam.layer_height, beam.layer_width, beam.layers_z
    for iy in range(beam.layers_y):
        for iz in range(nz):
            b = iy * nz + iz
            if iy + 1 < beam.layers_y:
                yield b, b + nz, (hl / 2, 0.0), (-hl / 2, 0.0)
            if iz + 1 < nz:
                yield b, b + 1, (0.0, wl / 2), (0.0, -wl / 2)


def layer_ties(constraints: Constraints, beam: LayeredBeam, continuity="position", label="ties"):
    """Tie adjacent layers at the stations of their common interface (SPEC section 4).

    ``position``: r_lower = r_upper at every station.  ``slope``: also r_x, the
    mean of the two adjacent elements' values at an interior station.
    ``slope-ends``: position and r_x at both ends of every element, each with
    its own element's values.
    """
    N, l = beam.elements, beam.element_length

    def side(b, j, x, offset, derivative=None):
        return beam.local_operator(b * N + j, (x, *offset), derivative)

    def tie(lower, upper):
        constraints.add(np.concatenate([lower[0], upper[0]]), np.concatenate([lower[1], -upper[1]]),
                        label=label)

    def mean(a, b):
        return np.concatenate([a[0], b[0]]), 0.5 * np.concatenate([a[1], b[1]])

    for lo, up, off_lo, off_up in _interfaces(beam):
        if continuity == "slope-ends":
            for j in range(N):
                for x in (0.0, l):
                    tie(side(lo, j, x, off_lo), side(up, j, x, off_up))
                    tie(side(lo, j, x, off_lo, 0), side(up, j, x, off_up, 0))
            continue
        for n in range(N + 1):
            j, x = (0, 0.0) if n == 0 else (n - 1, l)
            tie(side(lo, j, x, off_lo), side(up, j, x, off_up))
            if continuity == "slope":
                if 0 < n < N:
                    tie(mean(side(lo, n - 1, l, off_lo, 0), side(lo, n, 0.0, off_lo, 0)),
                        mean(side(up, n - 1, l, off_up, 0), side(up, n, 0.0, off_up, 0)))
                else:
                    tie(side(lo, j, x, off_lo, 0), side(up, j, x, off_up, 0))


# ---------------------------------------------------------------------------
# Elimination

class NullSpace:
    """u = T q + u_p(t): the displacements u = e - e_ref that satisfy D e = d(t) for any q.

    With the reference slots ``reference`` (e_ref), the constant part of the
    right-hand side becomes d_0 - D e_ref, which is zero (to round-off) when
    the reference satisfies the constraints at t = 0; q = 0 is the reference.
    """

    def __init__(self, constraints: Constraints, n_slots: int, reference=None):
        self.n_slots = n_slots
        self.motions = [(f, ph) for _, _, f, ph in constraints.motions]
        dependent, T_rows, T_cols, T_vals, G_rows, G_cols, G_vals = _eliminate(constraints, n_slots)
        free = np.setdiff1d(np.arange(n_slots), dependent)
        self.free_slots = free
        index = np.full(n_slots, -1)
        index[free] = np.arange(free.size)
        rows = np.concatenate([free, T_rows])
        cols = np.concatenate([np.arange(free.size), index[T_cols]])
        vals = np.concatenate([np.ones(free.size), T_vals])
        self.T_slots = sp.csr_matrix((vals, (rows, cols)), shape=(n_slots, free.size))
        G = sp.csr_matrix((G_vals, (G_rows, G_cols)), shape=(n_slots, len(constraints)))
        rhs = constraints.right_hand_sides()
        if reference is not None and len(constraints):
            rhs[0] -= constraints.matrix(n_slots) @ np.asarray(reference).reshape(n_slots, 3)
        self._particular = np.stack([G @ d for d in rhs])
        self.T = sp.kron(self.T_slots, sp.identity(3), format="csr")
        self.Tt = self.T.T.tocsr()

    @property
    def n_free(self) -> int:
        """Free coordinates after elimination."""
        return 3 * self.free_slots.size

    @property
    def rheonomic(self) -> bool:
        return bool(self.motions)

    def particular(self, t=0.0, derivative=0):
        """u_p (or its time derivative) at time t, a coordinate vector."""
        X = self._particular[0] if derivative == 0 else np.zeros((self.n_slots, 3))
        for (f, phase), P in zip(self.motions, self._particular[1:]):
            omega = 2.0 * np.pi * f
            arg = omega * t + phase
            X = X + P * ((np.sin(arg), omega * np.cos(arg), -omega**2 * np.sin(arg))[derivative])
        return X.ravel()

    def expand(self, q, t=0.0):
        return self.T @ q + self.particular(t)

    def reduce(self, Q):
        """T^T Q, by slots."""
        return (self.T_slots.T @ np.asarray(Q).reshape(self.n_slots, 3)).ravel()

    def reduce_matrix(self, K):
        return (self.Tt @ K @ self.T).tocsr()

    def free_values(self, u):
        """q of a displacement vector (the free slots are coordinates themselves)."""
        return np.asarray(e).reshape(self.n_slots, 3)[self.free_slots].ravel()


def _eliminate(constraints: Constraints, n_slots: int):
    """Dependent slots and the sparse rows of T_s and of the particular-solution map G."""
    empty = np.zeros(0, int)
    if len(constraints) == 0:
        return empty, empty, empty, np.zeros(0), empty, empty, np.zeros(0)
    D = constraints.matrix(n_slots)
    rhs = constraints.right_hand_sides()
    used = np.unique(D.indices)
    coupling = (D[:, used].T @ D[:, used]).tocsr()
    _, component = connected_components(coupling, directed=False)
    row_component = component[np.searchsorted(used, D.indices[D.indptr[:-1]])]
    dependent, T_parts, G_parts = [], [], []
    for c in range(component.max() + 1):
        cols = used[component == c]
        rows = np.flatnonzero(row_component == c)
        B = D[rows][:, cols].toarray()
        Q, R, piv = la.qr(B, mode="economic", pivoting=True)
        diag = np.abs(np.diag(R))
        rank = int(np.sum(diag > RANK_TOLERANCE * diag[0])) if diag.size and diag[0] > 0 else 0
        dep, indep = cols[piv[:rank]], cols[piv[rank:]]
        C = la.solve_triangular(R[:rank, :rank], R[:rank, rank:])            # x_dep = -C x_free
        G = la.solve_triangular(R[:rank, :rank], Q[:, :rank].T)              # x_dep = G d
        _check_consistent(B, G, rows, rhs, piv[:rank], constraints.labels)
        C[np.abs(C) < 1e-13 * max(1.0, np.abs(C).max(initial=0.0))] = 0.0
        i, j = np.nonzero(C)
        T_parts.append((dep[i], indep[j], -C[i, j]))
        i, j = np.nonzero(G)
        G_parts.append((dep[i], rows[j], G[i, j]))
        dependent.append(dep)
    T_rows, T_cols, T_vals = (np.concatenate(p) for p in zip(*T_parts))
    G_rows, G_cols, G_vals = (np.concatenate(p) for p in zip(*G_parts))
    return np.concatenate(dependent), T_rows, T_cols, T_vals, G_rows, G_cols, G_vals


def _check_consistent(B, G, rows, rhs, dep_local, labels):
    for d in rhs[:, rows]:                     # (m_c, 3) per part of d(t)
        x = np.zeros((B.shape[1], 3))
        x[dep_local] = G @ d
        scale = np.abs(d).max() + np.abs(B).max() * np.abs(x).max() + 1e-300
        if np.abs(B @ x - d).max() > 1e-9 * scale:
            names = sorted({labels[r] for r in rows})
            raise ConstraintError(f"{' and '.join(names)}: the constraints contradict each other")
