"""What a run reports about a configuration: positions, displacements, J and stresses at
material points, and section resultants (SPEC section 10, :mod:`ancf.stress`).

Where a material point lies on an element boundary along X (a node station), F and
everything made of it is two-valued: ``side`` "minus" takes the element below the
station, "plus" the element above it, "" the solver's own choice, which is the
element below (:meth:`ancf.beam.LayeredBeam.locate`).  At the beam's ends there is
one element only, whatever the side.  A point on a layer interface (in Y or Z)
belongs to the layer below (left in Z), as :meth:`~ancf.beam.LayeredBeam.locate`
decides; positions agree there when the layers are tied, stresses need not.
"""
from __future__ import annotations

from functools import cached_property

import numpy as np

from .beam import LayeredBeam
from .stress import beyond, section_resultants, stresses

#: Gauss points per direction over each layer's cross-section for the section
#: resultants (P is rational in y and z): docs/ancf.md, "Stresses and section resultants"
SECTION_POINTS = 8

STRESS_QUANTITIES = ("stress", "piola", "pressure")


class State:
    """A configuration of a model at the free coordinates q and time t: its coordinates
    e and, only when asked for (stresses), its displacements u = e - e_ref, from which F - I
    is formed without cancellation (:class:`ancf.invariants.Kinematics`)."""

    def __init__(self, model, q, t=0.0):
        self.model, self.beam, self.q, self.t = model, model.beam, q, t

    @cached_property
    def e(self):
        return self.model.coordinates(self.q, self.t)

    @cached_property
    def u(self):
        return self.model.displacements(self.q, self.t)


def station(beam: LayeredBeam, X: float) -> int | None:
    """The index n of the node station x_n = n l at X (within the tolerance of
    :meth:`~ancf.beam.LayeredBeam.locate`), or None (inside an element)."""
    t = X / beam.element_length
    nearest = round(t)
    return nearest if abs(t - nearest) < 1e-9 else None


def material_point(beam: LayeredBeam, point, side: str = "") -> tuple[int, np.ndarray]:
    """Element and local (x, y, z) of a material point, on the ``side`` of a station."""
    element, local = beam.locate(point)
    n = station(beam, float(point[0]))
    if side == "plus" and n is not None and 0 < n < beam.elements:
        element = element - element % beam.elements + n
        local = np.array([float(point[0]) - n * beam.element_length, local[1], local[2]])
    return element, local


def position(beam: LayeredBeam, e, point, side: str = "") -> np.ndarray:
    """r(point) = S(point) e."""
    slots, weights = beam.local_operator(*material_point(beam, point, side))
    return weights @ np.asarray(e).reshape(-1, 3)[slots]


def displacement(beam: LayeredBeam, e, point, side: str = "") -> np.ndarray:
    return position(beam, e, point, side) - np.asarray(point, float)


def deformation_gradient_at(beam: LayeredBeam, e, point, side: str = "") -> np.ndarray:
    """F = [r_x r_y r_z] at a material point (straight reference, SPEC section 1)."""
    X = np.asarray(e).reshape(-1, 3)
    element, local = material_point(beam, point, side)
    columns = []
    for d in range(3):
        slots, weights = beam.local_operator(element, local, derivative=d)
        columns.append(weights @ X[slots])
    return np.stack(columns, axis=1)


def jacobian_at(beam: LayeredBeam, e, point, side: str = "") -> float:
    """J = det F at a material point (the field of the element, before any F-bar projection)."""
    return float(np.linalg.det(deformation_gradient_at(beam, e, point, side)))


def stress_at(state: State, point, quantity: str, side: str = ""):
    """Cauchy sigma ("stress") or P ("piola") as nested lists (row i = component i), or
    the pressure p (a float) at a material point (:func:`ancf.stress.stresses`)."""
    element, local = material_point(state.beam, point, side)
    U = state.u.reshape(-1, 3)[state.beam.element_slots(element)]
    s = stresses(state.model.elastic, U[None], local[None])
    if quantity == "pressure":
        return float(s.pressure[0, 0])
    return (s.cauchy if quantity == "stress" else s.piola)[0, 0].tolist()


def probe(state: State, point, quantity: str, side: str = ""):
    """The JSON value of ``quantity`` at a material point of a configuration."""
    if quantity == "position":
        return position(state.beam, state.e, point, side).tolist()
    if quantity == "displacement":
        return displacement(state.beam, state.e, point, side).tolist()
    if quantity == "J":
        return jacobian_at(state.beam, state.e, point, side)
    if quantity in STRESS_QUANTITIES:
        return stress_at(state, point, quantity, side)
    raise ValueError(f"unknown probe quantity {quantity!r}")


def section(state: State, x: float, side: str, density: float) -> dict:
    """The resultants of the reference cross-section X = x (SPEC 10) and the mass and
    deformed centre of mass of the part X > x, as JSON values."""
    beam = state.beam
    element, local = material_point(beam, [x, 0.0, 0.0], side)
    j = element % beam.elements
    n = station(beam, x)
    if n is not None:                   # the element's end exactly: nothing of it beyond x, or all
        local[0] = (n - j) * beam.element_length
    elements = np.arange(beam.n_beams) * beam.elements + j          # element j of every layer
    U = beam.element_coordinates(state.u)
    E = beam.element_coordinates(state.e)
    out = {"x": float(x)}
    out.update(section_resultants(state.model.elastic, U[elements], E[elements], local[0], SECTION_POINTS))
    out.update(beyond(beam, E, j, local[0], density))
    return {key: value.tolist() if isinstance(value, np.ndarray) else float(value) for key, value in out.items()}


def line_points(start, end, n):
    start, end = np.asarray(start, float), np.asarray(end, float)
    s = np.linspace(0.0, 1.0, n)
    return s * np.linalg.norm(end - start), start + s[:, None] * (end - start)
