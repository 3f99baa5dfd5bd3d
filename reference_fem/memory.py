"""The memory a solid run needs, estimated from its unknowns and its quadrature before anything is built.

A run that cannot fit must be refused before gmsh meshes it (``[100000,
1000, 1000]`` used to mesh for half a minute and abort in C++).  The box is
structured (SPEC section 7, :mod:`.mesh`), so its counts are exact
functions of ``reference.divisions``: ``nx ny nz`` hexahedra (6 tetrahedra
each with ``cell = "tetrahedron"``), ``(nx+1)(ny+1)(nz+1)`` vertices and
``(2nx+1)(2ny+1)(2nz+1)`` quadratic nodes (the same count for P2 on the
split hexahedra: vertices, edge, face-diagonal and body-diagonal midpoints).

The estimate is deliberately a *lower* bound of what the run will take, so
that it refuses only runs that certainly do not fit:

* the tangent: at least one cell's worth of couplings per row
  (``nnz >= dofs * dofs_per_cell``), 32 bytes per entry for PETSc's AIJ
  matrix, MUMPS's copy of it and a factor no sparser than the matrix;
* about 30 vectors of all unknowns (state, increments, the three dynamic
  states, residuals, collapsed views);
* the quadrature-point arrays of the smallest-``det F`` diagnostic
  (position and ``J`` per point, 32 bytes);
* the mesh in gmsh and in dolfinx, ~500 bytes per cell and ~200 per vertex.
"""
from __future__ import annotations

import math

from scene.resources import check_memory

# pressure unknowns: on the vertices (continuous Q1/P1) or so many per cell (DPC1/DG1: 4, DG0: 1)
_PRESSURE = {"q2-q1": "vertices", "q2-dpc1": 4, "s2-dpc1": 4, "q1-dg0": 1, "q1": 0, "q2": 0}
_DEGREE = {"q2-q1": 2, "q2-dpc1": 2, "s2-dpc1": 2, "q1-dg0": 1, "q1": 1, "q2": 2}
# nodes of one cell by (shape, degree); the serendipity S2 brick has 20
_NODES = {("hexahedron", 1): 8, ("hexahedron", 2): 27, ("tetrahedron", 1): 4, ("tetrahedron", 2): 10}
BYTES_PER_COUPLING = 32
VECTORS = 30
BYTES_PER_QUADRATURE_POINT = 32
BYTES_PER_CELL, BYTES_PER_VERTEX = 500, 200


def counts(reference: dict) -> dict:
    """Cells, vertices, unknowns, unknowns per cell and quadrature points of a ``[reference]`` table."""
    element, cell = reference["element"], reference["cell"]
    nx, ny, nz = (int(n) for n in reference["divisions"])
    hexahedra = nx * ny * nz
    cells = hexahedra * (6 if cell == "tetrahedron" else 1)
    vertices = (nx + 1) * (ny + 1) * (nz + 1)
    edges = nx * (ny + 1) * (nz + 1) + (nx + 1) * ny * (nz + 1) + (nx + 1) * (ny + 1) * nz
    degree, serendipity = _DEGREE[element], element == "s2-dpc1" and cell == "hexahedron"
    if degree == 1:
        nodes = vertices
    elif serendipity:
        nodes = vertices + edges
    else:
        nodes = (2 * nx + 1) * (2 * ny + 1) * (2 * nz + 1)
    u_per_cell = 20 if serendipity else _NODES[cell, degree]
    kind = _PRESSURE[element]
    pressure = vertices if kind == "vertices" else kind * cells
    p_per_cell = _NODES[cell, 1] if kind == "vertices" else kind
    # Gauss-Jacobi rule of basix: ceil((q + 1) / 2) points per direction
    per_direction = math.ceil((reference["quadrature_degree"] + 1) / 2)
    return {"cells": cells, "vertices": vertices, "dofs": 3 * nodes + pressure,
            "dofs_per_cell": 3 * u_per_cell + p_per_cell, "quadrature_points": cells * per_direction ** 3}


def estimate_bytes(reference: dict) -> float:
    """A lower bound of the run's memory in bytes (see the module docstring)."""
    c = counts(reference)
    return float(BYTES_PER_COUPLING * c["dofs"] * c["dofs_per_cell"] + VECTORS * 8 * c["dofs"]
                 + BYTES_PER_QUADRATURE_POINT * c["quadrature_points"]
                 + BYTES_PER_CELL * c["cells"] + BYTES_PER_VERTEX * c["vertices"])


def check(scene: dict) -> None:
    """SceneError on ``reference.divisions`` (exit 2, with the estimate) if the run cannot fit."""
    reference = scene["reference"]
    c = counts(reference)
    check_memory(estimate_bytes(reference), "reference.divisions",
                 f"the {reference['element']} mesh {list(reference['divisions'])} ({c['cells']:.3g} cells, "
                 f"{c['dofs']:.3g} unknowns, {c['quadrature_points']:.3g} quadrature points)")
