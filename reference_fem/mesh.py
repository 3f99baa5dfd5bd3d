"""gmsh meshes of the beam box (SPEC section 7).

The beam occupies ``X in [0, L], Y in [-h/2, h/2], Z in [-w/2, w/2]``: its
centre line is ``Y = Z = 0`` and the tip is the material point ``(L, 0, 0)``,
as on the ANCF side (SPEC section 4).  The box is meshed *structured*: every
edge is a transfinite curve with ``nx``, ``ny`` or ``nz`` divisions, the faces
and the volume are transfinite, and recombination turns the cells into
hexahedra (or, with ``cell = "tetrahedron"``, gmsh splits each of them into
tetrahedra).  ``grading`` is the ratio of consecutive element lengths along X
from the clamp (gmsh's ``Progression``): ``> 1`` refines towards the clamp,
where the bending strains are largest.

Physical groups of the gmsh model (written into a ``.msh`` with
:func:`write_msh`): volume ``beam`` (1); surfaces ``clamp`` (X = 0, 1) and
``tip`` (X = L, 2).  dolfinx 0.5's ``gmshio`` carries cell and facet tags
only, so the joint line ``X = 0, Y = 0`` (along Z) and the probe points are
located geometrically on the dolfinx side (:mod:`reference_fem.formulation`,
:mod:`reference_fem.probes`).
"""
from __future__ import annotations

from dataclasses import dataclass

import gmsh
from mpi4py import MPI

from scene import SceneError

CLAMP, TIP = 1, 2        # facet tags


@dataclass
class BeamMesh:
    mesh: object           # dolfinx.mesh.Mesh
    facet_tags: object     # dolfinx.mesh.MeshTags (CLAMP, TIP)
    length: float
    height: float
    width: float
    divisions: tuple
    cell: str


def _build_model(L, h, w, divisions, cell, grading):
    """Create the structured box in the current gmsh model (rank 0 only)."""
    nx, ny, nz = divisions
    occ = gmsh.model.occ
    box = occ.addBox(0.0, -h / 2, -w / 2, L, h, w)
    occ.synchronize()
    # OCC pads bounding boxes by ~1e-7; a curve runs along the axis of its largest extent
    eps = 1e-3 * min(L, h, w)
    for dim, curve in gmsh.model.getEntities(1):
        x0, y0, z0, x1, y1, z1 = gmsh.model.getBoundingBox(dim, curve)
        extent = (x1 - x0, y1 - y0, z1 - z0)
        axis = extent.index(max(extent))
        if axis == 0:               # along X: graded from the clamp outwards
            start, _ = gmsh.model.getBoundary([(1, curve)], oriented=False)
            sx = gmsh.model.getValue(0, abs(start[1]), [])[0]
            coef = grading if sx < eps else 1.0 / grading
            gmsh.model.mesh.setTransfiniteCurve(curve, nx + 1, "Progression", coef)
        elif axis == 1:
            gmsh.model.mesh.setTransfiniteCurve(curve, ny + 1)
        else:
            gmsh.model.mesh.setTransfiniteCurve(curve, nz + 1)
    for _, surface in gmsh.model.getEntities(2):
        gmsh.model.mesh.setTransfiniteSurface(surface)
        if cell == "hexahedron":
            gmsh.model.mesh.setRecombine(2, surface)
    gmsh.model.mesh.setTransfiniteVolume(box)
    if cell == "hexahedron":
        gmsh.model.mesh.setRecombine(3, box)

    faces = {"clamp": [], "tip": []}
    for _, surface in gmsh.model.getEntities(2):
        x0, _, _, x1, _, _ = gmsh.model.getBoundingBox(2, surface)
        if x1 - x0 < eps:
            faces["clamp" if x0 < eps else "tip"].append(surface)
    gmsh.model.addPhysicalGroup(3, [box], 1)
    gmsh.model.setPhysicalName(3, 1, "beam")
    for name, tag in (("clamp", CLAMP), ("tip", TIP)):
        gmsh.model.addPhysicalGroup(2, faces[name], tag)
        gmsh.model.setPhysicalName(2, tag, name)
    gmsh.model.mesh.generate(3)


def box_mesh(length, height, width, divisions, *, cell="hexahedron", grading=1.0,
             comm=MPI.COMM_WORLD, msh_file=None) -> BeamMesh:
    """Mesh the beam box with gmsh and hand it to dolfinx, distributed over ``comm``."""
    from dolfinx.io import gmshio
    if cell not in ("hexahedron", "tetrahedron"):
        raise SceneError("reference.cell", f"unknown value {cell!r}; allowed: hexahedron, tetrahedron")
    if grading <= 0.0:
        raise SceneError("reference.grading", f"must be > 0 (got {grading!r})")
    divisions = tuple(int(n) for n in divisions)
    if comm.rank == 0:
        gmsh.initialize()
        gmsh.option.setNumber("General.Terminal", 0)
        gmsh.model.add("beam")
        try:
            _build_model(length, height, width, divisions, cell, grading)
            if msh_file is not None:
                gmsh.write(str(msh_file))
        except Exception:
            gmsh.finalize()
            raise
    try:
        mesh, _, facet_tags = gmshio.model_to_mesh(gmsh.model, comm, 0, gdim=3)
    finally:
        if comm.rank == 0:
            gmsh.finalize()
    mesh.name = "beam"
    return BeamMesh(mesh, facet_tags, length, height, width, divisions, cell)


def beam_mesh(scene: dict, comm=MPI.COMM_WORLD, **kw) -> BeamMesh:
    """The mesh a resolved scene asks for (``beam.*`` and ``reference.*``)."""
    beam, ref = scene["beam"], scene["reference"]
    return box_mesh(beam["length"], beam["height"], beam["width"], ref["divisions"],
                    cell=ref["cell"], grading=ref.get("grading", 1.0), comm=comm, **kw)
