"""What a scene costs before it is built: the memory its model and solver need.

The memory estimate is a lower bound measured on this code for
the 24-coordinate element: about 1.5 kB per volume integration point (kinematics
and the invariants' derivatives of one evaluation) and 40 kB per element (element
tangents, the assembled and reduced matrices, the mass matrix), plus the banded
factor of the reduced tangent, n (3 b + 1) doubles for n unknowns of bandwidth b.
The per-point and per-element parts grow with the element's coordinates c as c
and c^2 (the gradients and the tangent), scaled from the 24 measured.  It only
has to be right in order of magnitude: it refuses 10^8 elements at once instead
of dying in a MemoryError after minutes.
"""
from __future__ import annotations

from ancf.element.shape import ELEMENTS

PER_POINT_BYTES = 1500.0          # 24 coordinates
PER_ELEMENT_BYTES = 40e3


def unknowns(scene: dict) -> float:
    """Coordinates of the layered beam before the ties: 3 slots per node and layer."""
    beam = scene["beam"]
    per_node = 3.0 * ELEMENTS[beam["element"]].slots_per_node
    return per_node * (beam["elements"] + 1) * beam["layers"] * beam["layers_z"]


def trajectory_bytes_per_sample(scene: dict) -> float:
    """What one output state of a dynamic run keeps: q and v, and the state the reports
    evaluate (the full coordinates), 8 bytes each."""
    return 8.0 * 3 * unknowns(scene)


def memory_estimate(scene: dict) -> float:
    """Bytes a run of ``scene`` needs at least (see the module docstring)."""
    beam, quad = scene["beam"], scene["quadrature"]
    element = ELEMENTS[beam["element"]]
    growth = element.coordinates / 24.0
    beams = beam["layers"] * beam["layers_z"]
    elements = beam["elements"] * beams
    points = elements * quad["axial"] * quad["cross"] ** 2
    per_node = 3.0 * element.slots_per_node               # coordinates of a node of a layer
    unknowns = per_node * (beam["elements"] + 1) * beams
    bandwidth = per_node * (beams + 1)                    # a station couples to the next
    return (PER_POINT_BYTES * growth * points + PER_ELEMENT_BYTES * growth**2 * elements
            + 8.0 * unknowns * (3 * bandwidth + 1))

