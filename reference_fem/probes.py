"""Probes: the displacement and ``J = det F`` at material points and lines, and the
smallest ``det F`` of the mesh (:class:`SmallestVolumeRatio`).

A probe point is a *material* point ``X`` of the reference configuration (the
tip ``(L, 0, 0)``, point ``A = (L/2, h/2, 0)``, ...).  Its displacement is
``u(X)`` and its volume ratio ``J(X) = det(I + grad u)(X)``, evaluated in the
finite-element fields themselves (no smoothing): ``u`` with dolfinx's point
evaluation; ``J`` of a mixed element as ``1 + p/k`` from its pressure field
(see :meth:`PointSet.volume_ratio`), of a displacement-only element as
``det F`` by a compiled UFL expression at the point's reference coordinates in
its cell.  A point on a face between cells takes the cell found first.

In parallel each point is evaluated by the lowest rank that holds a cell
containing it, and the values are summed over the ranks, so every rank gets
every value and the result does not depend on the partition.
"""
from __future__ import annotations

import basix
import numpy as np
import ufl
from dolfinx import fem, geometry
from mpi4py import MPI

from scene import SceneError, tip_point

from .jit import FORM_PARAMS, JIT_PARAMS

# the reference cell's vertices used to pull a point back (box cells are affine)
_AXES = {"hexahedron": (1, 2, 4), "tetrahedron": (1, 2, 3)}


class PointSet:
    """Evaluate ``u`` and ``J`` at fixed material points of a :class:`Discretization`."""

    def __init__(self, disc, points, key="probes"):
        self.disc = disc
        mesh = disc.mesh
        comm = mesh.comm
        self.points = np.asarray(points, dtype=float).reshape(-1, 3)
        n = len(self.points)
        tree = geometry.BoundingBoxTree(mesh, mesh.topology.dim)
        colliding = geometry.compute_colliding_cells(
            mesh, geometry.compute_collisions(tree, self.points), self.points)
        cells = np.full(n, -1, dtype=np.int32)
        for i in range(n):
            links = colliding.links(i)
            if len(links):
                cells[i] = links[0]
        # owner: the lowest rank holding the point
        rank_or_size = np.where(cells >= 0, comm.rank, comm.size)
        owner = np.empty_like(rank_or_size)
        comm.Allreduce(rank_or_size, owner, op=MPI.MIN)
        if np.any(owner == comm.size):
            i = int(np.argmax(owner == comm.size))
            raise SceneError(key, f"point {tuple(self.points[i])} is not in the mesh")
        self.mine = np.flatnonzero(owner == comm.rank)
        self.cells = cells[self.mine]
        reference = np.zeros((n, 3))
        for i, c in zip(self.mine, self.cells):
            reference[i] = self._pull_back(c, self.points[i])
        comm.Allreduce(MPI.IN_PLACE, reference, op=MPI.SUM)
        u, _ = disc.split(disc.w)
        J = ufl.det(ufl.Identity(3) + ufl.grad(u))
        # collective: every rank compiles the same expression at all reference points
        self.J_expression = fem.Expression(J, reference, form_compiler_params=FORM_PARAMS,
                                           jit_params=JIT_PARAMS)
        self.comm = comm

    def _pull_back(self, cell, x):
        mesh = self.disc.mesh
        nodes = mesh.geometry.x[mesh.geometry.dofmap.links(cell)]
        x0 = nodes[0]
        A = np.column_stack([nodes[a] - x0 for a in _AXES[self.disc.beam_mesh.cell]])
        X = np.linalg.solve(A, x - x0)
        return np.clip(X, 0.0, 1.0)

    def _sum(self, local):
        out = np.zeros_like(local)
        self.comm.Allreduce(local, out, op=MPI.SUM)
        return out

    def displacement(self, u=None) -> np.ndarray:
        """``u`` at every point, shape ``(n, 3)``; pass a collapsed ``u`` to reuse it."""
        u = self.disc.displacement() if u is None else u
        local = np.zeros((len(self.points), 3))
        if len(self.mine):
            local[self.mine] = u.eval(self.points[self.mine], self.cells)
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
        if len(self.mine):
            local[self.mine] = pressure.eval(self.points[self.mine], self.cells)[:, 0]
        return 1.0 + self._sum(local) / disc.material.k

    def J(self) -> np.ndarray:
        """``det F`` at every point, shape ``(n,)``."""
        local = np.zeros(len(self.points))
        if len(self.mine):
            values = self.J_expression.eval(self.cells).reshape(len(self.mine), len(self.points))
            local[self.mine] = values[np.arange(len(self.mine)), self.mine]
        return self._sum(local)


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
    """The tip, the scene's ``[[probes]]`` and ``[[lines]]``, evaluated together.

    The tip is the material point ``scene.tip_point`` = (L, 0, 0) and its value
    is always a displacement (SPEC section 4); the probes are kept apart from
    it (under ``"probes"``), so a probe of any name or quantity, e.g. the
    pendulum's ``tip`` position, can never stand in for it."""

    def __init__(self, disc, scene):
        self.probes, self.lines = scene["probes"], scene["lines"]
        points = [list(tip_point(scene))] + [p["at"] for p in self.probes]
        self.line_s = []
        for line in self.lines:
            start, end = np.array(line["start"]), np.array(line["end"])
            s = np.linspace(0.0, 1.0, line["points"])
            points += list(start + s[:, None] * (end - start))
            self.line_s.append(s * np.linalg.norm(end - start))
        self.set = PointSet(disc, points)

    def evaluate(self) -> dict:
        """``{"tip": [dx, dy, dz], "probes": {name: value}, "lines": {name: {s, values}}}``."""
        u = self.set.displacement()
        J = self.set.volume_ratio() if self._needs_J() else None
        probes = {}
        for n, probe in enumerate(self.probes, start=1):
            q = probe["quantity"]
            if q == "J":
                probes[probe["name"]] = float(J[n])
            elif q == "position":
                probes[probe["name"]] = (np.asarray(probe["at"]) + u[n]).tolist()
            else:
                probes[probe["name"]] = u[n].tolist()
        start = 1 + len(self.probes)
        lines = {}
        for line, s in zip(self.lines, self.line_s):
            block = slice(start, start + len(s))
            values = J[block].tolist() if line["quantity"] == "J" else u[block].tolist()
            lines[line["name"]] = {"s": s.tolist(), "values": values}
            start += len(s)
        return {"tip": u[0].tolist(), "probes": probes, "lines": lines}

    def _needs_J(self):
        return any(p["quantity"] == "J" for p in self.probes) or any(
            ln["quantity"] == "J" for ln in self.lines)
