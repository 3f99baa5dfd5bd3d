"""Linear constraints D e = d(t) and their elimination u = T q + u_p(t) (SPEC sections 4, 5).

Every constraint row says that a linear combination of slots (the nodes'
3-vectors r, r_x, r_y, ..., see :mod:`ancf.model.beam`) equals a given 3-vector, for
all three components alike (clamp, spherical joint with optional prescribed
base motion, layer ties) or for some of them (e.g. a symmetry plane).  So
the elimination runs on slot-level matrices D_a, one per component a, which
for the scenes' constraints are all the same matrix: it is three times
smaller than working on coordinates, and keeps the components alike.

The elimination is rank revealing, because tie rules repeat equations (the
same position equation from the two elements of a station): D_a splits into
independent blocks (connected components of the slots it couples), and each
block B is factored by QR with column pivoting, B P = Q R.  Its numerical
rank r (|R_ii| > 1e-10 |R_00|) picks r well-conditioned *dependent* slots;
the others are free, and the dependent ones follow as

    x_dep = R11^-1 (Q1^T d - R12 x_free).

Rows beyond the rank must be consistent (Q2^T d = 0, for the constant part
and for every prescribed motion): contradicting constraints are an error, not
a least-squares compromise.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property

import numpy as np
import scipy.linalg as la
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components

from .assembly import Congruence
from .beam import LayeredBeam

RANK_TOLERANCE = 1e-10


class ConstraintError(ValueError):
    """Constraints that contradict each other."""


@dataclass
class Constraints:
    """Rows of D X = d(t) on the slot array X: slots, weights, a 3-vector, the
    components the row applies to, and a label (for messages)."""

    slots: list = field(default_factory=list)
    weights: list = field(default_factory=list)
    values: list = field(default_factory=list)
    components: list = field(default_factory=list)
    labels: list = field(default_factory=list)
    motions: list = field(default_factory=list)   # (row indices, amplitude, frequency, phase)

    def add(self, slots, weights, value=(0.0, 0.0, 0.0), label="", components=(0, 1, 2)):
        slots, weights = np.asarray(slots), np.asarray(weights, float)
        keep = np.abs(weights) > 1e-14 * np.abs(weights).max()
        self.slots.append(slots[keep])
        self.weights.append(weights[keep])
        self.values.append(np.asarray(value, float))
        self.components.append(np.isin(np.arange(3), components))
        self.labels.append(label)
        return len(self.labels) - 1

    def __len__(self):
        return len(self.labels)

    def matrix(self, n_slots, rows=None) -> sp.csr_matrix:
        rows = np.arange(len(self)) if rows is None else np.asarray(rows)
        lengths = [self.slots[r].size for r in rows]
        index = np.repeat(np.arange(rows.size), lengths)
        data = np.concatenate([self.weights[r] for r in rows]) if rows.size else np.zeros(0)
        cols = np.concatenate([self.slots[r] for r in rows]) if rows.size else np.zeros(0, int)
        return sp.csr_matrix((data, (index, cols)), shape=(rows.size, n_slots))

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
    """Every vector of the X = 0 node of every layer (12 or 21 coordinates) keeps its
    reference value."""
    X0 = beam.reference_slots()
    for b in range(beam.n_beams):
        for k in range(beam.slots_per_node):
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


def layer_ties(constraints: Constraints, beam: LayeredBeam, continuity: str, label="ties"):
    """Tie adjacent layers at the stations of their common interface (SPEC section 4).

    ``position``: r_lower = r_upper at every station.  ``slope``: also r_x, the
    mean of the two adjacent elements' values at an interior station.
    ``slope-ends``: position and r_x at both ends of every element, each with
    its own element's values.  ``surface`` and ``surface-shear``: position and
    (parts of) the slope along the interface across the beam, at every station
    (:func:`_tangent_ties`, docs/ancf.md "Ties across the width").
    """
    N, l = beam.elements, beam.element_length

    def side(b, j, x, offset, derivative=None, order=1):
        return beam.local_operator(b * N + j, (x, *offset), derivative, order)

    def tie(lower, upper, components=(0, 1, 2)):
        constraints.add(np.concatenate([lower[0], upper[0]]), np.concatenate([lower[1], -upper[1]]),
                        label=label, components=components)

    def mean(a, b):
        return np.concatenate([a[0], b[0]]), 0.5 * np.concatenate([a[1], b[1]])

    for lo, up, off_lo, off_up in _interfaces(beam):
        if continuity == "slope-ends":
            for j in range(N):
                for x in (0.0, l):
                    tie(side(lo, j, x, off_lo), side(up, j, x, off_up))
                    tie(side(lo, j, x, off_lo, 0), side(up, j, x, off_up, 0))
            continue
        tangent, components = _tangent_ties(continuity, off_lo)
        for n in range(N + 1):
            j, x = (0, 0.0) if n == 0 else (n - 1, l)
            tie(side(lo, j, x, off_lo), side(up, j, x, off_up))
            if continuity == "slope":
                if 0 < n < N:
                    tie(mean(side(lo, n - 1, l, off_lo, 0), side(lo, n, 0.0, off_lo, 0)),
                        mean(side(up, n - 1, l, off_up, 0), side(up, n, 0.0, off_up, 0)))
                else:
                    tie(side(lo, j, x, off_lo, 0), side(up, j, x, off_up, 0))
            else:
                for order in range(1, beam.element.degree_in(tangent) + 1) if components else ():
                    tie(side(lo, j, x, off_lo, tangent, order), side(up, j, x, off_up, tangent, order),
                        components)


def _tangent_ties(continuity: str, offset) -> tuple[int, tuple]:
    """(derivative, components) of the transverse-tangent tie of a rule at an interface.

    At a station a layer's field is linear across the section, r + y r_y + z r_z
    (SPEC 1), so on an interface across the height (y = +-h_l/2) it is
    r + (+-h_l/2) r_y + z r_z: ``position`` makes it continuous at z = 0 only, and
    the layers may still differ in r_z -- in r_z . X (each layer its own warping
    slope: a staircase of warping, soft torsion), r_z . Y (turning against each
    other about X: hinges) and r_z . Z (each its own width strain).

    ``surface`` ties all of r_z: the interface is continuous at every z of the
    station (the same as position ties at several points across the width).  But
    a layer's r_z is one value over its height, so then all layers share one
    width strain: no Poisson contraction varying over the height, plane strain
    across the width, in-plane bending over-stiffened.  ``surface-shear`` ties r_z
    but its Z component: continuity in X and Y over the whole interface, in Z at
    z = 0 only; a state symmetric about Z = 0 has r_z along Z and does not feel
    it.  Either way the layers can no longer warp, so torsion is one layer's
    (G I_p instead of G J_t).  The ties are on global components: exact for large
    rotations about Z (the scenes' planar bending), not invariant under large
    rotations about other axes.

    A quadratic section (SPEC 11) adds z^2/2 r_zz (and y z r_yz) along the interface:
    ``surface`` and ``surface-shear`` then tie the second derivative across it as
    well, with the same components, so that they mean the same continuity; the warping
    and cubic sections (SPEC 12) the third too (y z^3 / 6 r_yzzz, z^3 / 6 r_zzz): every
    derivative along the interface up to the field's degree in that direction.

    An interface across the width (z = +-w_l/2) is the same with y and z exchanged
    (r_y, its Y component free): right for layers across the width only.  In a
    grid these ties forbid the anticlastic distortion (dU_z/dY = nu kappa Z varies
    across the width) that the grid can otherwise represent, and over-stiffen its
    bending (docs/ancf.md "Ties across the width": grids keep ``position``).
    """
    tangent = 2 if offset[0] != 0.0 else 1            # r_z across the height, r_y across the width
    if continuity == "surface":
        return tangent, (0, 1, 2)
    if continuity == "surface-shear":
        return tangent, tuple(a for a in range(3) if a != tangent)
    return tangent, ()


# ---------------------------------------------------------------------------
# Elimination

class NullSpace:
    """u = T q + u_p(t): the displacements u = e - e_ref that satisfy D e = d(t) for any q.

    The free coordinates q are coordinates of u themselves (T has identity
    rows there), ordered as in u.  With the reference slots ``reference``
    (e_ref), the constant part of the right-hand side becomes d_0 - D e_ref,
    zero to round-off when the reference satisfies the constraints at t = 0:
    q = 0 is then the reference.
    """

    def __init__(self, constraints: Constraints, n_slots: int, reference=None):
        self.n_slots = n_slots
        self.motions = [(f, ph) for _, _, f, ph in constraints.motions]
        rhs = constraints.right_hand_sides()                       # (parts, m, 3)
        if reference is not None and len(constraints):
            D, X = constraints.matrix(n_slots), np.asarray(reference).reshape(n_slots, 3)
            roundoff = 1e-12 * (np.abs(rhs[0]) + abs(D) @ np.abs(X))
            rhs[0] -= D @ X
            rhs[0][np.abs(rhs[0]) <= roundoff] = 0.0               # the reference satisfies it
        comps = np.array(constraints.components).reshape(len(constraints), 3)
        dependent, T_parts, particular = [], [], np.zeros((rhs.shape[0], n_slots, 3))
        for a in range(3):
            rows = np.flatnonzero(comps[:, a])
            dep, T_a, G_a = _eliminate(constraints.matrix(n_slots, rows), rhs[:, rows, a],
                                       [constraints.labels[r] for r in rows])
            dependent.append(3 * dep + a)
            T_parts.append((3 * T_a[0] + a, 3 * T_a[1] + a, T_a[2]))
            G = sp.csr_matrix((G_a[2], (G_a[0], G_a[1])), shape=(n_slots, rows.size))
            particular[:, :, a] = (G @ rhs[:, rows, a].T).T
        n = 3 * n_slots
        self.free = np.setdiff1d(np.arange(n), np.concatenate(dependent))
        index = np.full(n, -1)
        index[self.free] = np.arange(self.free.size)
        T_rows, T_cols, T_vals = (np.concatenate(p) for p in zip(*T_parts))
        self.T = sp.csr_matrix((np.concatenate([np.ones(self.free.size), T_vals]),
                                (np.concatenate([self.free, T_rows]),
                                 np.concatenate([np.arange(self.free.size), index[T_cols]]))),
                               shape=(n, self.free.size))
        self.Tt = self.T.T.tocsr()
        self._particular = particular.reshape(rhs.shape[0], n)

    @property
    def n_free(self) -> int:
        """Free coordinates after elimination."""
        return self.free.size

    @property
    def rheonomic(self) -> bool:
        return bool(self.motions)

    def particular(self, t=0.0, derivative=0):
        """u_p (or its time derivative) at time t, a coordinate vector."""
        u = self._particular[0] if derivative == 0 else np.zeros(self._particular.shape[1])
        for (f, phase), P in zip(self.motions, self._particular[1:]):
            omega = 2.0 * np.pi * f
            arg = omega * t + phase
            u = u + P * ((np.sin(arg), omega * np.cos(arg), -omega**2 * np.sin(arg))[derivative])
        return u

    def expand(self, q, t=0.0):
        return self.T @ q + self.particular(t)

    def reduce(self, Q):
        """T^T Q."""
        return self.Tt @ Q

    def reduce_matrix(self, K):
        """T^T K T, on K's fixed sparsity pattern (:class:`ancf.model.assembly.Congruence`)."""
        return self._congruence(K)

    @cached_property
    def _congruence(self):
        return Congruence(self.T)

    def free_values(self, u):
        """q of a displacement vector."""
        return np.asarray(u)[self.free]


def _eliminate(D, rhs, labels):
    """Dependent slots, the triplets of T_s (dependent, free, value) and of the
    particular-solution map G (dependent, row, value) for D x = d (rhs: (parts, m))."""
    empty = (np.zeros(0, int), np.zeros(0, int), np.zeros(0))
    if D.shape[0] == 0:
        return np.zeros(0, int), empty, empty
    used = np.unique(D.indices)
    coupling = (D[:, used].T @ D[:, used]).tocsr()
    _, component = connected_components(coupling, directed=False)
    row_component = component[np.searchsorted(used, D.indices[D.indptr[:-1]])]
    # every block's dense matrix from D's triplets, grouped by component (no sparse slicing)
    entry_row = np.repeat(np.arange(D.shape[0]), np.diff(D.indptr))
    entry_component = row_component[entry_row]
    order = np.argsort(entry_component, kind="stable")
    bounds = np.searchsorted(entry_component[order], np.arange(component.max() + 2))
    dependent, T_parts, G_parts = [], [empty], [empty]
    for c in range(component.max() + 1):
        cols = used[component == c]
        rows = np.flatnonzero(row_component == c)
        entries = order[bounds[c]:bounds[c + 1]]
        B = np.zeros((rows.size, cols.size))
        B[np.searchsorted(rows, entry_row[entries]), np.searchsorted(cols, D.indices[entries])] = D.data[entries]
        Q, R, piv = la.qr(B, mode="economic", pivoting=True)
        diag = np.abs(np.diag(R))
        rank = int(np.sum(diag > RANK_TOLERANCE * diag[0])) if diag.size and diag[0] > 0 else 0
        dep, indep = cols[piv[:rank]], cols[piv[rank:]]
        C = la.solve_triangular(R[:rank, :rank], R[:rank, rank:])            # x_dep = -C x_free
        G = la.solve_triangular(R[:rank, :rank], Q[:, :rank].T)              # x_dep = G d
        _check_consistent(B, G, rhs[:, rows], piv[:rank], [labels[r] for r in rows])
        C[np.abs(C) < 1e-13 * max(1.0, np.abs(C).max(initial=0.0))] = 0.0
        i, j = np.nonzero(C)
        T_parts.append((dep[i], indep[j], -C[i, j]))
        i, j = np.nonzero(G)
        G_parts.append((dep[i], rows[j], G[i, j]))
        dependent.append(dep)
    T = tuple(np.concatenate(p) for p in zip(*T_parts))
    G = tuple(np.concatenate(p) for p in zip(*G_parts))
    return np.concatenate(dependent), T, G


def _check_consistent(B, G, rhs, dep_local, labels):
    for d in rhs:                              # (m_c,) per part of d(t)
        x = np.zeros(B.shape[1])
        x[dep_local] = G @ d
        scale = np.abs(d).max() + np.abs(B).max() * np.abs(x).max() + 1e-300
        if np.abs(B @ x - d).max() > 1e-9 * scale:
            raise ConstraintError(f"{' and '.join(sorted(set(labels)))}: the constraints contradict each other")
