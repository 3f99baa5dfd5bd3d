"""The deformed beam as VTK files: one hexahedron per element and layer.

At a node the position across the section is the node's section field
(SPEC sections 1 and 11): r + y r_y + z r_z for the linear section, plus
y^2/2 r_yy + y z r_yz + z^2/2 r_zz for the quadratic one (and the cubic and
warping terms of SPEC 12), so the corners of an
element's box in the deformed state are exact, computed from the nodal
coordinates alone (a quadratic section's curved faces are drawn flat between them).  Each layer keeps its own corner points (layers tied in
position share them geometrically, layers tied otherwise need not).  Point
data: the displacement of each corner; cell data: J (mean over the element's
volume integration points) and its minimum.

Files are VTK XML (``.vtu``, ASCII) with a ``.pvd`` collection listing one
file per time (statics: one, at load factor 1), which ParaView and pyvista
read; each is written whole through :func:`scene.files.write_text_atomic`.
"""
from __future__ import annotations

from pathlib import Path
from xml.sax.saxutils import quoteattr

import numpy as np

from scene.files import write_text_atomic

_HEXAHEDRON = 12                  # VTK cell type
# corner offsets (y, z) in units of the half layer height and width, VTK order per face
_CORNERS = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]], float)


def corner_points(beam, e) -> np.ndarray:
    """(n_beams, n_nodes, 4, 3): the box corners of every layer at every station for coordinates e."""
    X = np.asarray(e, float).reshape(beam.n_beams, beam.n_nodes, beam.slots_per_node, 3)
    y = _CORNERS[:, 0] * beam.layer_height / 2
    z = _CORNERS[:, 1] * beam.layer_width / 2
    corners = X[:, :, None, 0]
    for k, p in enumerate(beam.element.section_polynomials(y, z)):        # the section vectors' weights
        corners = corners + p[None, None, :, None] * X[:, :, None, 2 + k]
    return corners


def hexahedra(beam) -> np.ndarray:
    """(n_elements, 8) point indices, element ``b N + j`` between stations j and j + 1 of layer b."""
    b, j = np.divmod(np.arange(beam.n_elements), beam.elements)
    first = (b * beam.n_nodes + j) * 4
    return np.concatenate([first[:, None] + np.arange(4), first[:, None] + 4 + np.arange(4)], axis=1)


def _array(name, values, components) -> str:
    text = " ".join(f"{v:.17g}" for v in np.asarray(values, float).ravel())
    return (f'<DataArray type="Float64" Name={quoteattr(name)} NumberOfComponents="{components}" '
            f'format="ascii">{text}</DataArray>')


def vtu_text(points, cells, point_data: dict, cell_data: dict) -> str:
    """An UnstructuredGrid of hexahedra; data values are (n,) or (n, 3) arrays."""
    cells = np.asarray(cells)
    def arrays(data):
        return "".join(_array(name, v, 1 if np.ndim(v) == 1 else np.shape(v)[1]) for name, v in data.items())
    connectivity = " ".join(map(str, cells.ravel()))
    offsets = " ".join(map(str, 8 * np.arange(1, len(cells) + 1)))
    types = " ".join([str(_HEXAHEDRON)] * len(cells))
    return ('<?xml version="1.0"?>\n<VTKFile type="UnstructuredGrid" version="1.0" byte_order="LittleEndian">'
            f'<UnstructuredGrid><Piece NumberOfPoints="{len(points)}" NumberOfCells="{len(cells)}">'
            f'<Points>{_array("Points", points, 3)}</Points><Cells>'
            f'<DataArray type="Int64" Name="connectivity" format="ascii">{connectivity}</DataArray>'
            f'<DataArray type="Int64" Name="offsets" format="ascii">{offsets}</DataArray>'
            f'<DataArray type="UInt8" Name="types" format="ascii">{types}</DataArray></Cells>'
            f'<PointData>{arrays(point_data)}</PointData><CellData>{arrays(cell_data)}</CellData>'
            '</Piece></UnstructuredGrid></VTKFile>\n')


def pvd_text(entries) -> str:
    """A ParaView collection of ``(time, file name)``."""
    rows = "".join(f'<DataSet timestep="{t:.17g}" part="0" file={quoteattr(name)}/>' for t, name in entries)
    return ('<?xml version="1.0"?>\n<VTKFile type="Collection" version="1.0"><Collection>'
            f'{rows}</Collection></VTKFile>\n')


def write_states(folder, name: str, model, states) -> list[str]:
    """Write ``NAME_NNNN.vtu`` per ``(time, q)`` of ``states`` and ``NAME.pvd``; the names written."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    beam, cells = model.beam, hexahedra(model.beam)
    reference = corner_points(beam, beam.reference_slots().ravel()).reshape(-1, 3)
    entries = []
    for k, (t, q) in enumerate(states):
        e = model.coordinates(q, t)
        points = corner_points(beam, e).reshape(-1, 3)
        J = model.elastic.jacobians(model.displacements(q, t))
        file = f"{name}_{k:04d}.vtu"
        write_text_atomic(folder / file, vtu_text(points, cells, {"displacement": points - reference},
                                                  {"J": J.mean(axis=1), "J_min": J.min(axis=1)}))
        entries.append((float(t), file))
    write_text_atomic(folder / f"{name}.pvd", pvd_text(entries))
    return [file for _, file in entries] + [f"{name}.pvd"]
