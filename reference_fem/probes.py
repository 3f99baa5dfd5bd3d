"""Probes: the displacement, ``J = det F``, the stresses and the pressure at material
points and lines, and the smallest ``det F`` of the mesh (:class:`SmallestVolumeRatio`).

A probe point is a *material* point ``X`` of the reference configuration (the
tip ``(L, 0, 0)``, point ``A = (L/2, h/2, 0)``, ...).  Its displacement is
``u(X)`` and its volume ratio ``J(X) = det(I + grad u)(X)``, evaluated in the
finite-element fields themselves (no smoothing): ``u`` with dolfinx's point
evaluation; ``J`` of a mixed element as ``1 + p/k`` from its pressure field
(see :meth:`PointSet.volume_ratio`), of a displacement-only element as
``det F`` by a compiled UFL expression at the point's reference coordinates in
its cell.  The stresses (SPEC section 10) are compiled the same way
(:func:`.stress.piola_and_pressure`): ``P = dW/dF`` of the run's own energy density at
``(u, p)``, ``sigma = J^-1 P F^T``, exact at the point (no projection).

A point on a face between cells takes the cell found first, unless its
``side`` asks for the cell below (``"minus"``, smaller X) or above
(``"plus"``) a face normal to X (at the beam's ends, where only one cell
exists, that one).  A point with a side or a stress quantity takes, among the
cells containing it (on its side), the one with the lowest centre (X, then Y,
then Z): ``grad u`` jumps across every face, also those normal to Y and Z
(a line across the section crosses them), and "the first found" depends on
the partition.

In parallel each point is evaluated by the lowest rank that holds its cell,
and the values are summed over the ranks, so every rank gets every value and
the result does not depend on the partition.
"""
from __future__ import annotations

import basix
import numpy as np
import ufl
from dolfinx import fem, geometry
from mpi4py import MPI

from scene import SceneError, tip_point

from .jit import FORM_PARAMS, JIT_PARAMS
from .stress import STRESS_QUANTITIES, STRESS_SIZE, TENSORS, TOUCH, reference_coordinates, stress_vector

class PointSet:
    """Evaluate ``u``, ``J`` and the stresses at fixed material points of a :class:`Discretization`.

    ``sides``: per point "", "minus" or "plus" (default ""); ``keys``: per point
    the scene key named by an error (default ``key``); ``stressed``: indices of
    the points whose stresses are wanted (a compiled expression is built for
    them only)."""

    def __init__(self, disc, points, key="probes", sides=None, keys=None, stressed=()):
        self.disc = disc
        mesh = disc.mesh
        comm = mesh.comm
        self.points = np.asarray(points, dtype=float).reshape(-1, 3)
        n = len(self.points)
        sides = [""] * n if sides is None else list(sides)
        self.stressed = np.asarray(sorted(set(stressed)), dtype=int)
        self.mine, self.cells = self._choose_cells(sides, [key] * n if keys is None else keys)
        reference = np.zeros((n, 3))
        for i, c in zip(self.mine, self.cells):
            reference[i] = self._pull_back(c, self.points[i])
        comm.Allreduce(MPI.IN_PLACE, reference, op=MPI.SUM)
        u, _ = disc.split(disc.w)
        J = ufl.det(ufl.Identity(3) + ufl.grad(u))
        # collective: every rank compiles the same expression at all reference points
        self.J_expression = fem.Expression(J, reference, form_compiler_params=FORM_PARAMS,
                                           jit_params=JIT_PARAMS)
        # u and J are evaluated at the other points only: dolfinx's batched point evaluation may round
        # a point's value differently with other points in the batch, and stresses must change nothing
        keep = ~np.isin(self.mine, self.stressed)
        self.plain_points, self.plain_cells = self.mine[keep], self.cells[keep]
        self.stress_expression = None
        if len(self.stressed):       # only when asked for: a run without stresses compiles nothing new
            self.stress_expression = fem.Expression(stress_vector(disc), reference[self.stressed],
                                                    form_compiler_params=FORM_PARAMS, jit_params=JIT_PARAMS)
        self.comm = comm

    def _choose_cells(self, sides, keys):
        """``(mine, cells)``: the points this rank evaluates and their cells (module docstring).

        A side looks a hair (``TOUCH L``) past the face normal to X, and the point itself
        where nothing is there (the beam's ends).  A point with a side or a stress takes the
        candidate cell with the lowest centre (X, then Y, then Z), so that a value that jumps
        across a face does not depend on the partition; any other point the first cell found
        (as before sides and stresses existed).  The owner is the lowest rank holding the
        chosen cell."""
        mesh, comm, n = self.disc.mesh, self.disc.mesh.comm, len(self.points)
        step = TOUCH * self.disc.beam_mesh.length * np.array([{"minus": -1.0, "plus": 1.0}.get(s, 0.0)
                                                               for s in sides])
        grid = TOUCH * self.disc.beam_mesh.length
        tree = geometry.BoundingBoxTree(mesh, mesh.topology.dim)
        plain = self._links(tree, self.points)
        shifted = self._links(tree, self.points + np.outer(step, [1.0, 0.0, 0.0])) if np.any(step) else plain
        first_found = [not side for side in sides]
        for i in self.stressed:
            first_found[i] = False
        rank_key = np.full((n, 4), np.inf)        # (score, centre): score 0 on the side, 1 off it, 2 absent
        rank_key[:, 0] = 2
        cells = np.full(n, -1, dtype=np.int32)
        for i in range(n):
            links, score = (shifted[i], 0) if len(shifted[i]) else (plain[i], 1)
            if not len(links):
                continue
            if first_found[i]:
                cells[i], rank_key[i] = links[0], (score, 0.0, 0.0, 0.0)
                continue
            centres = mesh.geometry.x[np.array([mesh.geometry.dofmap.links(c) for c in links])].mean(axis=1)
            centres = np.round(centres / grid) * grid     # the cells of one layer tie in X: Y, Z decide
            j = np.lexsort(centres.T[::-1])[0]
            cells[i], rank_key[i] = links[j], (score, *centres[j])
        every = np.array(comm.allgather(rank_key))                    # (ranks, n, 4)
        owner = np.array([min(range(comm.size), key=lambda r: (tuple(every[r, i]), r)) for i in range(n)],
                         dtype=int)
        absent = every[owner, np.arange(n), 0] == 2
        if np.any(absent):
            i = int(np.argmax(absent))
            raise SceneError(keys[i], f"point {tuple(self.points[i])} is not in the mesh")
        mine = np.flatnonzero(owner == comm.rank)
        return mine, cells[mine]

    def _links(self, tree, points):
        """The local cells containing each point, in the order dolfinx finds them (a list of arrays)."""
        mesh = self.disc.mesh
        colliding = geometry.compute_colliding_cells(mesh, geometry.compute_collisions(tree, points), points)
        return [colliding.links(i) for i in range(len(points))]

    def _pull_back(self, cell, x):
        return reference_coordinates(self.disc.mesh, self.disc.beam_mesh.cell, cell, x)

    def _sum(self, local):
        out = np.zeros_like(local)
        self.comm.Allreduce(local, out, op=MPI.SUM)
        return out

    def displacement(self, u=None) -> np.ndarray:
        """``u`` at every point but the stressed ones, shape ``(n, 3)``; pass a collapsed ``u`` to reuse it."""
        u = self.disc.displacement() if u is None else u
        local = np.zeros((len(self.points), 3))
        if len(self.plain_points):
            local[self.plain_points] = u.eval(self.points[self.plain_points], self.plain_cells)
        return self._sum(local)

    def volume_ratio(self) -> np.ndarray:
        """The element's own ``J``: ``1 + p/k`` for mixed Mooney-Rivlin-family
        elements (the pressure equation makes ``p/k`` the L2 projection of
        ``J - 1``; it converges like ``p``, while the kinematic ``det F`` of a
        point on a cell face or the surface carries the derivative's
        interpolation error), else ``det F``."""
        disc = self.disc
        if not disc.mixed or disc.material.model == "saint-venant-kirchhoff":
            return self.J()
        pressure = disc.pressure()          # collective (collapse): on every rank, not only the owners
        local = np.zeros(len(self.points))
        if len(self.plain_points):
            local[self.plain_points] = pressure.eval(self.points[self.plain_points], self.plain_cells)[:, 0]
        return 1.0 + self._sum(local) / disc.material.k

    def J(self) -> np.ndarray:
        """``det F`` at every point, shape ``(n,)``."""
        local = np.zeros(len(self.points))
        if len(self.mine):
            values = self.J_expression.eval(self.cells).reshape(len(self.mine), len(self.points))
            local[self.mine] = values[np.arange(len(self.mine)), self.mine]
        return self._sum(local)

    def stresses(self, indices) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(P, sigma, p)`` at the points ``indices`` (a subset of ``stressed``), shapes
        ``(m, 3, 3)``, ``(m, 3, 3)``, ``(m,)``; collective (call it on every rank)."""
        indices = np.asarray(indices, dtype=int)
        local = np.zeros((len(indices), STRESS_SIZE))
        owned = np.flatnonzero(np.isin(indices, self.mine))
        if len(owned):
            cells = self.cells[np.searchsorted(self.mine, indices[owned])]
            values = self.stress_expression.eval(cells).reshape(len(owned), len(self.stressed), STRESS_SIZE)
            local[owned] = values[np.arange(len(owned)), np.searchsorted(self.stressed, indices[owned])]
        values = self._sum(local)
        return values[:, :9].reshape(-1, 3, 3), values[:, 9:18].reshape(-1, 3, 3), values[:, 18]


class SmallestVolumeRatio:
    """The smallest ``det F`` over every quadrature point of the mesh, and where it is.

    The mixed elements enforce the volume constraint only in the weak sense of
    their pressure space (``p/k`` is the projection of ``J - 1``), so a
    quadrature point whose ``det F`` is far from 1 is a discretization error:
    the first sign of an under-resolved region, long before a state with
    ``J <= 0`` stops a run (docs/reference_fem.md, "Dynamics")."""

    def __init__(self, disc):
        cell = basix.cell.string_to_type(disc.mesh.topology.cell_name())
        points, _ = basix.make_quadrature(cell, disc.quadrature_degree)   # FFCx's own rule
        params = {"form_compiler_params": FORM_PARAMS, "jit_params": JIT_PARAMS}
        self.J = fem.Expression(ufl.det(disc.deformation_gradient(disc.w)), points, **params)
        X = fem.Expression(ufl.SpatialCoordinate(disc.mesh), points, **params)
        self.cells = np.arange(disc.mesh.topology.index_map(disc.mesh.topology.dim).size_local, dtype=np.int32)
        self.X = X.eval(self.cells).reshape(-1, 3)      # material points: the mesh does not move
        self.comm = disc.mesh.comm

    def __call__(self) -> tuple[float, list]:
        """``(min det F, [X, Y, Z] of that quadrature point)``, the same on every rank."""
        values = self.J.eval(self.cells).ravel()
        local = (np.inf, [np.nan] * 3)
        if len(values):
            i = int(np.argmin(values))
            local = (float(values[i]), self.X[i].tolist())
        return min(self.comm.allgather(local), key=lambda pair: pair[0])


class Probes:
    """The tip, the scene's ``[[probes]]``, ``[[lines]]`` and ``[[sections]]``, evaluated together.

    The tip is the material point ``scene.tip_point`` = (L, 0, 0) and its value
    is always a displacement (SPEC section 4); the probes are kept apart from
    it (under ``"probes"``), so a probe of any name or quantity, e.g. the
    pendulum's ``tip`` position, can never stand in for it.  The sections
    (:mod:`.sections`) exist only when the scene has some."""

    def __init__(self, disc, scene):
        self.disc = disc
        self.probes, self.lines = scene["probes"], scene["lines"]
        self.sections = scene.get("sections", [])
        points = [list(tip_point(scene))] + [p["at"] for p in self.probes]
        sides = [""] + [p.get("side", "") for p in self.probes]
        keys = ["probes"] + [f"probes.{n}.at" for n in range(len(self.probes))]
        stressed = [n for n, p in enumerate(self.probes, start=1) if p["quantity"] in STRESS_QUANTITIES]
        self.line_s, self.line_points = [], []
        for n, line in enumerate(self.lines):
            start, end = np.array(line["start"]), np.array(line["end"])
            s = np.linspace(0.0, 1.0, line["points"])
            block = np.arange(len(points), len(points) + len(s))
            if line["quantity"] in STRESS_QUANTITIES:
                stressed += list(block)
            points += list(start + s[:, None] * (end - start))
            sides += [line.get("side", "")] * len(s)
            keys += [f"lines.{n}"] * len(s)
            self.line_s.append(s * np.linalg.norm(end - start))
            self.line_points.append(block)
        self.set = PointSet(disc, points, sides=sides, keys=keys, stressed=stressed)
        self.cuts = None
        if self.sections:
            from .sections import Sections      # here: sections.py builds on this module
            self.cuts = Sections(disc, self.sections)

    def evaluate(self, due=None) -> dict:
        """``{"tip": [dx, dy, dz], "probes": {name: value}, "lines": {name: {s, values}}}``, and
        ``"sections": {name: {...}}`` when the scene has sections.  ``due``: the names of
        the lines and sections wanted now (None: all); the probes are always evaluated."""
        u_field = self.disc.displacement()
        u = self.set.displacement(u_field)
        J = self.set.volume_ratio() if self._needs_J() else None
        wanted = [n for n, p in enumerate(self.probes, start=1) if p["quantity"] in STRESS_QUANTITIES]
        lines = [(line, s, block) for line, s, block in zip(self.lines, self.line_s, self.line_points)
                 if due is None or line["name"] in due]
        wanted += [i for line, _, block in lines if line["quantity"] in STRESS_QUANTITIES for i in block]
        stress = self._stresses(wanted)
        probes = {}
        for n, probe in enumerate(self.probes, start=1):
            q = probe["quantity"]
            if q == "J":
                probes[probe["name"]] = float(J[n])
            elif q == "position":
                probes[probe["name"]] = (np.asarray(probe["at"]) + u[n]).tolist()
            elif q in STRESS_QUANTITIES:
                probes[probe["name"]] = stress[q][n]
            else:
                probes[probe["name"]] = u[n].tolist()
        out_lines = {}
        for line, s, block in lines:
            q = line["quantity"]
            if q == "J":
                values = J[block].tolist()
            elif q in STRESS_QUANTITIES:
                values = [stress[q][i] for i in block]
            else:
                values = u[block].tolist()
            out_lines[line["name"]] = {"s": s.tolist(), "values": values}
        result = {"tip": u[0].tolist(), "probes": probes, "lines": out_lines}
        if self.cuts is not None:
            names = [sec["name"] for sec in self.sections if due is None or sec["name"] in due]
            result["sections"] = self.cuts.evaluate(u_field, names)
        return result

    def _stresses(self, indices) -> dict:
        """``{quantity: {point index: JSON value}}`` of the stress quantities at ``indices``."""
        if not len(indices):
            return {q: {} for q in STRESS_QUANTITIES}
        P, sigma, p = self.set.stresses(indices)
        return {"piola": {i: v.tolist() for i, v in zip(indices, P)},
                "stress": {i: v.tolist() for i, v in zip(indices, sigma)},
                "pressure": {i: float(v) for i, v in zip(indices, p)}}

    def _needs_J(self):
        return any(p["quantity"] == "J" for p in self.probes) or any(
            ln["quantity"] == "J" for ln in self.lines)
