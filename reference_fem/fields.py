"""Fields for viewing: one VTK file of the deformed mesh per output time, and a ``.pvd`` of them.

Each written state is ``NAME.reference_KKKKKK.vtu`` (K counts the states):
the *deformed* mesh (the first-order geometry moved by ``u``), ``u`` at its
nodes (so a viewer can warp back) and the cell-wise ``J = det F`` at the cell
centres (SPEC section 2).  ``NAME.reference.pvd`` lists them with their time
(the load factor 1 for a static run, the simulated time for a dynamic one)
and is rewritten after every state, so a killed run leaves a valid
collection of the states it reached.

dolfinx 0.5.2's ``VTKFile`` is not used: it names every time's file alike
(a ``.pvd`` whose times all show the last state), lists each piece twice in
its ``.pvtu`` (pyvista reads 8 cells for a 4-cell mesh) and under MPI lets
the ranks' pieces share one name.  Here every rank sends its owned cells,
in the gmsh input numbering of cells and nodes, to rank 0, which writes one
whole mesh with pyvista: the file of a run on N ranks is the serial one.
"""
from __future__ import annotations

import os
import tempfile
from pathlib import Path
from xml.sax.saxutils import quoteattr

import numpy as np

from scene import SceneError
from scene.files import write_text_atomic

VTK_CELL = {"hexahedron": 12, "tetrahedron": 10}      # VTK_HEXAHEDRON, VTK_TETRA


def _pyvista():
    try:
        import pyvista
    except ImportError:
        raise SceneError("output.vtk", "needs pyvista (pip install pyvista), or set output.vtk = false") from None
    return pyvista


def collection_text(entries) -> str:
    """A ParaView ``.pvd`` collection of ``(time, file name)`` pairs."""
    rows = "".join(f'    <DataSet timestep="{t!r}" part="0" file={quoteattr(name)} />\n' for t, name in entries)
    return ('<?xml version="1.0"?>\n<VTKFile type="Collection" version="1.0">\n  <Collection>\n'
            f"{rows}  </Collection>\n</VTKFile>\n")


def save_grid(grid, path: Path) -> None:
    """Write a pyvista grid whole or not at all (VTK picks its writer by the suffix)."""
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.stem}.", suffix=path.suffix)
    os.close(fd)
    try:
        grid.save(tmp)
        mask = os.umask(0)
        os.umask(mask)
        os.chmod(tmp, 0o666 & ~mask)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


class FieldWriter:
    """The deformed mesh with ``u`` and ``J`` per state, gathered on rank 0 (see the module docstring)."""

    def __init__(self, disc, pvd: Path):
        import ufl
        from dolfinx import cpp, fem
        from .jit import FORM_PARAMS, JIT_PARAMS
        from .output import on_rank0
        mesh = disc.mesh
        self.disc, self.mesh, self.comm = disc, mesh, mesh.comm
        on_rank0(self.comm, lambda: _pyvista() is not None)     # before any work; only rank 0 writes
        self.pvd, self.entries = Path(pvd), []
        cell = mesh.ufl_cell()        # the gmsh meshes are first order: Q1/P1 dofs = geometry nodes
        self.V1 = fem.FunctionSpace(mesh, ufl.VectorElement("Lagrange", cell, 1), jit_params=JIT_PARAMS)
        self.D0 = fem.FunctionSpace(mesh, ufl.FiniteElement("DG", cell, 0), jit_params=JIT_PARAMS)
        self.u1 = fem.Function(self.V1, name="u")
        self.J0 = fem.Function(self.D0, name="J")
        u, _ = disc.split(disc.w)
        self.J_expression = fem.Expression(ufl.det(ufl.Identity(3) + ufl.grad(u)),
                                           self.D0.element.interpolation_points(),
                                           form_compiler_params=FORM_PARAMS, jit_params=JIT_PARAMS)
        owned = mesh.topology.index_map(3).size_local
        per_cell = self.V1.dofmap.dof_layout.num_dofs
        # geometry node <-> Q1 dof, cell by cell (same element, same local order)
        nodes = mesh.geometry.dofmap.array.reshape(-1, per_cell)[:owned]
        self.nodes, self.node_dofs = nodes.ravel(), self.V1.dofmap.list.array.reshape(-1, per_cell)[:owned].ravel()
        self.J_dofs = self.D0.dofmap.list.array[:owned]
        self.original_nodes = np.asarray(mesh.geometry.input_global_indices, dtype=np.int64)
        self.original_cells = np.asarray(mesh.topology.original_cell_index, dtype=np.int64)[:owned]
        permutation = cpp.io.perm_vtk(mesh.topology.cell_type, per_cell)
        # cells in the gmsh numbering of their nodes, in VTK's node order
        self.cells = self.original_nodes[nodes][:, permutation]
        self.cell_type = VTK_CELL[disc.beam_mesh.cell]

    def write(self, t: float) -> None:
        self.u1.interpolate(self.disc.displacement())
        self.u1.x.scatter_forward()
        self.J0.interpolate(self.J_expression)
        u = self.u1.x.array.reshape(-1, 3)[self.node_dofs]
        x = self.mesh.geometry.x[self.nodes]
        mine = (self.original_nodes[self.nodes], x + u, u, self.original_cells, self.cells,
                self.J0.x.array[self.J_dofs])
        gathered = self.comm.gather(mine, root=0)
        if self.comm.rank == 0:
            name = f"{self.pvd.name.removesuffix('.pvd')}_{len(self.entries):06d}.vtu"
            save_grid(self._grid(gathered), self.pvd.parent / name)
            self.entries.append((float(t), name))
            write_text_atomic(self.pvd, collection_text(self.entries))

    def _grid(self, parts):
        """One pyvista grid of every rank's part, points and cells in the gmsh input order."""
        pyvista = _pyvista()
        ids, points, u, cell_ids, cells, J = (np.concatenate(column) for column in zip(*parts))
        n = int(ids.max()) + 1
        X, U = np.zeros((n, 3)), np.zeros((n, 3))
        X[ids], U[ids] = points, u
        order = np.argsort(cell_ids, kind="stable")
        cells, J = cells[order], J[order]
        per_cell = cells.shape[1]
        connectivity = np.hstack([np.full((len(cells), 1), per_cell), cells]).ravel()
        grid = pyvista.UnstructuredGrid(connectivity, np.full(len(cells), self.cell_type, dtype=np.uint8), X)
        grid.point_data["u"] = U
        grid.cell_data["J"] = J
        return grid

    def close(self) -> None:
        pass

