"""Section resultants of the solid at reference cross-sections X = x (SPEC section 10).

For a station ``x`` with ``n0 = (1, 0, 0)``:

    N   = int_A0 P n0 dA0                       (force),
    r_c = (1/A0) int_A0 r dA0,   r = X + u      (deformed centroid),
    M   = int_A0 (r - r_c) x (P n0) dA0         (moment about r_c),

and of the part ``X > x``: its mass ``m = rho V0`` and its deformed centre of
mass ``c = (1/V0) int_{X > x} (X + u) dV0`` (mass is conserved, so the
reference density weighs the reference volume).  Under self-weight alone the
part beyond the station is in equilibrium: ``N = m g`` and
``M = (c - r_c) x (m g)``.

The hexahedra of :mod:`.mesh` are axis-aligned boxes in the reference
configuration, so the section cuts each cell of one X-layer in a rectangle and
the part beyond cuts a cell in a box: each *piece* gets a tensor Gauss rule
(:data:`SECTION_POINTS` per direction on a rectangle, :data:`VOLUME_POINTS` on a
box).  ``P`` is the exact derivative of the run's energy density
(:func:`.stress.piola_and_pressure`), compiled as a UFL expression at the
pieces' reference points (the pull-back of a box is affine, so the points
are exact); ``u`` is dolfinx's point evaluation.  ``P n0`` is not a
polynomial, so the rectangle rule was chosen by measured convergence
(docs/reference_fem.md, "Stresses and section resultants"); ``u`` of Q2 is
quadratic per direction, so the 3-point volume rule integrates the centre of
mass exactly.

A station on a face between two layers of cells takes the layer above it
(``side = "plus"``, the part whose equilibrium the section expresses) or
below it (``"minus"``); ``side = ""`` is ``"plus"``, except at ``x = L`` where
only the layer below exists (and at ``x = 0`` only the one above).  At
``x = L`` the part beyond is empty: ``mass_beyond = 0`` and its centre of mass
is the centroid ``r_c`` (the limit of a vanishing slice).

Tetrahedral meshes are refused (their cut is a polygon per cell, which this
module does not build): :func:`.scene_checks.check_scene` says so first.
"""
from __future__ import annotations

import numpy as np
import ufl
from dolfinx import fem
from mpi4py import MPI

from scene import SceneError

from .jit import FORM_PARAMS, JIT_PARAMS
from .stress import TOUCH, piola_and_pressure, reference_coordinates

SECTION_POINTS = 6     # Gauss points per direction on a rectangle piece (measured, see the docs)
VOLUME_POINTS = 3      # per direction on a box piece: exact for Q2 displacements


def gauss_box(lo, hi, n):
    """Tensor Gauss-Legendre points and weights on the box ``[lo, hi]`` (a degenerate
    direction, ``lo == hi``, gets the single point with weight 1: a face)."""
    nodes, weights = np.polynomial.legendre.leggauss(n)
    axes = []
    for a, b in zip(lo, hi):
        if b == a:
            axes.append((np.array([a]), np.array([1.0])))
        else:
            axes.append((a + (b - a) * (nodes + 1) / 2, (b - a) / 2 * weights))
    grids = np.meshgrid(*(p for p, _ in axes), indexing="ij")
    w = np.einsum("i,j,k->ijk", *(w for _, w in axes))
    return np.column_stack([g.ravel() for g in grids]), w.ravel()


class _Blocks:
    """One compiled expression evaluated at the reference points of many pieces.

    ``fem.Expression`` evaluates at the same reference points in every cell;
    pieces whose pulled-back points differ (another station, another cell
    orientation) get their own block of the expression's points, and each
    piece reads its own block.  Collective: every rank builds the same blocks."""

    def __init__(self, comm, expr, references):
        keys = [(np.round(r, 12) + 0.0).tobytes() for r in references]     # + 0.0: no -0.0
        local = {key: r for key, r in zip(keys, references)}
        blocks = {}
        for part in comm.allgather(local):        # first occurrence in rank order: the same on every rank
            for key, r in part.items():
                blocks.setdefault(key, r)
        order = {key: i for i, key in enumerate(blocks)}
        self.block_of = np.array([order[key] for key in keys], dtype=int)
        self.points_per_block = len(references[0]) if references else next(iter(blocks.values())).shape[0]
        self.n_blocks = len(blocks)
        self.expression = fem.Expression(expr, np.vstack(list(blocks.values())),
                                         form_compiler_params=FORM_PARAMS, jit_params=JIT_PARAMS)
        self.size = int(np.prod(expr.ufl_shape)) if expr.ufl_shape else 1

    def evaluate(self, cells, pieces) -> np.ndarray:
        """Values at the points of the local pieces ``pieces`` (indices), shape (m, points, size)."""
        if not len(pieces):
            return np.zeros((0, self.points_per_block, self.size))
        values = self.expression.eval(np.asarray(cells, dtype=np.int32)[pieces])
        values = values.reshape(len(pieces), self.n_blocks, self.points_per_block, self.size)
        return values[np.arange(len(pieces)), self.block_of[pieces]]


class Sections:
    """Resultants at the scene's ``[[sections]]`` of a hexahedral :class:`Discretization`."""

    def __init__(self, disc, sections, section_points=SECTION_POINTS):
        if disc.beam_mesh.cell != "hexahedron":
            raise SceneError("sections.0.x", "section resultants need reference.cell = \"hexahedron\" "
                                             "(the solid does not cut tetrahedra)")
        self.disc, self.comm = disc, disc.mesh.comm
        mesh, length = disc.mesh, disc.beam_mesh.length
        owned = mesh.topology.index_map(3).size_local         # each cell counted by its owner alone
        nodes = mesh.geometry.x[np.array([mesh.geometry.dofmap.links(c) for c in range(owned)],
                                         dtype=np.int64).reshape(owned, -1)]
        self.lo, self.hi = nodes.min(axis=1), nodes.max(axis=1)
        tol = TOUCH * length
        self.names, self.xs = [sec["name"] for sec in sections], [sec["x"] for sec in sections]
        self.faces, self.boxes = [], []
        for sec in sections:
            layer = self._layer(sec["x"], sec.get("side", ""), tol)
            self.faces.append(self._pieces(layer, sec["x"], False, section_points))
            beyond = np.flatnonzero(self.hi[:, 0] > sec["x"])     # a sliver of a cell below counts too
            self.boxes.append(self._pieces(beyond, sec["x"], True, VOLUME_POINTS))
        per_piece = section_points ** 2
        references, self.face_pieces, first = [], [], 0
        for cells, points, _ in self.faces:
            pieces = len(cells) // per_piece
            for j in range(pieces):
                block = slice(j * per_piece, (j + 1) * per_piece)
                references.append(np.array([reference_coordinates(mesh, "hexahedron", c, x)
                                            for c, x in zip(cells[block], points[block])]))
            self.face_pieces.append(np.arange(first, first + pieces))
            first += pieces
        self.piece_cells = np.concatenate([cells[::per_piece] for cells, _, _ in self.faces]).astype(np.int32)
        P, _, _ = piola_and_pressure(disc, disc.w)
        # collective even on a rank without pieces: the expression is compiled everywhere
        self.traction = _Blocks(self.comm, ufl.as_vector([P[i, 0] for i in range(3)]), references)

    def _layer(self, x, side, tol):
        """The owned cells whose reference box the station X = x cuts (see the module docstring)."""
        lo, hi = self.lo[:, 0], self.hi[:, 0]
        inside = np.flatnonzero((lo < x - tol) & (hi > x + tol))
        if self.comm.allreduce(len(inside)):
            return inside
        above = np.flatnonzero(np.abs(lo - x) <= tol)
        below = np.flatnonzero(np.abs(hi - x) <= tol)
        has_above, has_below = self.comm.allreduce(len(above)), self.comm.allreduce(len(below))
        if side == "minus":
            return below if has_below else above
        return above if has_above else below

    def _pieces(self, cells, x, beyond, n):
        """Points of the rectangles X = x (or of the boxes X > x) of ``cells``, piece after
        piece: ``(cell of each point, points, weights)``."""
        rules = []
        for c in cells:
            lo, hi = self.lo[c].copy(), self.hi[c].copy()
            if beyond:
                lo[0] = max(lo[0], x)
            else:
                lo[0] = hi[0] = x
            rules.append(gauss_box(lo, hi, n))
        count = n ** (3 if beyond else 2)
        if not rules:
            return np.zeros(0, dtype=np.int32), np.zeros((0, 3)), np.zeros(0)
        return (np.repeat(np.asarray(cells, dtype=np.int32), count),
                np.vstack([p for p, _ in rules]), np.concatenate([w for _, w in rules]))

    def _sum(self, local):
        out = np.zeros_like(local)
        self.comm.Allreduce(np.ascontiguousarray(local), out, op=MPI.SUM)
        return out

    def evaluate(self, u, names=None) -> dict:
        """``{name: {"x", "force", "moment", "centroid", "area", "mass_beyond",
        "centre_of_mass_beyond"}}`` for ``names`` (None: all); ``u`` the collapsed
        displacement.  Collective."""
        out = {}
        for k, name in enumerate(self.names):
            if names is None or name in names:
                out[name] = self._resultants(k, u)
        return out

    def _resultants(self, k, u):
        cells, X, w = self.faces[k]
        t = self.traction.evaluate(self.piece_cells, self.face_pieces[k]).reshape(-1, 3)
        r = X + u.eval(X, cells) if len(X) else X
        first = self._sum(np.concatenate([[w.sum()], w @ r, w @ t]))
        area, force = first[0], first[4:7]
        centroid = first[1:4] / area
        moment = self._sum(w @ np.cross(r - centroid, t))
        cells, X, w = self.boxes[k]
        r = X + u.eval(X, cells) if len(X) else X
        beyond = self._sum(np.concatenate([[w.sum()], w @ r]))
        volume = beyond[0]
        centre = beyond[1:4] / volume if volume > 0 else centroid    # x = L: the vanishing slice
        return {"x": float(self.xs[k]), "force": force.tolist(), "moment": moment.tolist(),
                "centroid": centroid.tolist(), "area": float(area),
                "mass_beyond": float(self.disc.material.density * volume),
                "centre_of_mass_beyond": centre.tolist()}
