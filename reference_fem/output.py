"""Files: atomic JSON/CSV writes, provenance, and fields for viewing.

Every result file is written to a temporary name in the same folder and
renamed, so a killed run never leaves half a file.  Fields go to VTK
(``.pvd`` + ``.vtu``, which ParaView and pyvista open): the *deformed* mesh
(geometry moved by ``u``), ``u`` itself (so a viewer can warp back) and the
cell-wise ``J`` at the cell centres.
"""
from __future__ import annotations

import csv
import datetime
import io
import json
import os
import platform
import sys
import tempfile
from pathlib import Path

import numpy as np

from scene import SceneError


def atomic_write(path: Path, text: str) -> None:
    path = Path(path)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "w") as f:
            f.write(text)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def write_json(path, data) -> None:
    atomic_write(path, json.dumps(data, indent=1, sort_keys=False) + "\n")


def write_csv(path, header, rows) -> None:
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(header)
    writer.writerows(rows)
    atomic_write(path, buffer.getvalue())


def check_output_directory(directory: str) -> Path | None:
    """The scene's output folder, created and checked before any work is done."""
    if not directory:
        return None
    path = Path(directory)
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise SceneError("output.directory", f"cannot create {path}: {err.strerror}") from None
    if not os.access(path, os.W_OK | os.X_OK):
        raise SceneError("output.directory", f"{path} is not writable")
    return path


def versions() -> dict:
    import basix
    import dolfinx
    import gmsh
    import petsc4py
    import ufl
    from petsc4py import PETSc
    return {"dolfinx": dolfinx.__version__, "basix": basix.__version__, "ufl": ufl.__version__,
            "petsc": ".".join(map(str, PETSc.Sys.getVersion())), "petsc4py": petsc4py.__version__,
            "gmsh": gmsh.__version__, "numpy": np.__version__, "python": platform.python_version()}


def provenance(comm_size: int = 1) -> dict:
    return {"command": " ".join([Path(sys.argv[0]).name, *sys.argv[1:]]),
            "date": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
            "machine": {"node": platform.node(), "platform": platform.platform(),
                        "processor": platform.processor() or platform.machine(),
                        "cpus": os.cpu_count(), "mpi_ranks": comm_size},
            "versions": versions()}


class FieldWriter:
    """VTK output of the deformed mesh with ``u`` and ``J`` (rank-parallel)."""

    def __init__(self, disc, path: Path):
        import ufl
        from dolfinx import fem
        from dolfinx.io import VTKFile
        from .jit import FORM_PARAMS, JIT_PARAMS
        mesh = disc.mesh
        self.disc, self.mesh = disc, mesh
        cell = mesh.ufl_cell()        # the gmsh meshes are first order: Q1/P1 dofs = geometry nodes
        self.V1 = fem.FunctionSpace(mesh, ufl.VectorElement("Lagrange", cell, 1), jit_params=JIT_PARAMS)
        self.D0 = fem.FunctionSpace(mesh, ufl.FiniteElement("DG", cell, 0), jit_params=JIT_PARAMS)
        self.u1 = fem.Function(self.V1, name="u")
        self.J0 = fem.Function(self.D0, name="J")
        u, _ = disc.split(disc.w)
        J = ufl.det(ufl.Identity(3) + ufl.grad(u))
        self.J_expression = fem.Expression(J, self.D0.element.interpolation_points(),
                                           form_compiler_params=FORM_PARAMS, jit_params=JIT_PARAMS)
        # geometry node <-> Q1 dof, cell by cell (same element, same local order)
        ncells = mesh.topology.index_map(3).size_local
        g = mesh.geometry.dofmap.array.reshape(-1, self.V1.dofmap.dof_layout.num_dofs)[:ncells]
        d = self.V1.dofmap.list.array.reshape(-1, self.V1.dofmap.dof_layout.num_dofs)[:ncells]
        self.geometry_nodes, self.dofs = g.ravel(), d.ravel()
        self.file = VTKFile(mesh.comm, str(path), "w")

    def write(self, t: float) -> None:
        self.u1.interpolate(self.disc.displacement())
        self.J0.interpolate(self.J_expression)
        x = self.mesh.geometry.x
        reference = x.copy()
        values = self.u1.x.array.reshape(-1, 3)
        x[self.geometry_nodes] += values[self.dofs]
        try:
            self.file.write_function([self.u1, self.J0], t)
        finally:
            x[:] = reference

    def close(self) -> None:
        self.file.close()
