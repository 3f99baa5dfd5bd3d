"""What a scene costs before it is built: the memory its model and solver need.

The memory estimate (issue 14 item 5) is a lower bound measured on this code:
about 1.5 kB per volume integration point (kinematics and the invariants'
derivatives of one evaluation) and 40 kB per element (element tangents, the
assembled and reduced matrices, the mass matrix), plus the banded factor of
the reduced tangent, n (3 b + 1) doubles for n unknowns of bandwidth b.  It
only has to be right in order of magnitude: it refuses 10^8 elements at once
instead of dying in a MemoryError after minutes.
"""
from __future__ import annotations

PER_POINT_BYTES = 1500.0
PER_ELEMENT_BYTES = 40e3


def memory_estimate(scene: dict) -> float:
    """Bytes a run of ``scene`` needs at least (see the module docstring)."""
    beam, quad = scene["beam"], scene["quadrature"]
    beams = beam["layers"] * beam["layers_z"]
    elements = beam["elements"] * beams
    points = elements * quad["axial"] * quad["cross"] ** 2
    unknowns = 12.0 * (beam["elements"] + 1) * beams      # 4 slots x 3 per node and layer
    bandwidth = 12.0 * beams + 12.0                       # a station couples to the next
    return PER_POINT_BYTES * points + PER_ELEMENT_BYTES * elements + 8.0 * unknowns * (3 * bandwidth + 1)

