"""What a run reports about a configuration: positions, displacements, J and stresses at
material points, and section resultants (SPEC section 10, :mod:`ancf.element.stress`).

The points and their ``side`` at a node station are :mod:`ancf.model.points`'.
"""
from __future__ import annotations

from functools import cached_property

import numpy as np

from ancf.model.recovery import CentreSection, patch, recovered_stresses
from ancf.element.stress import beyond, section_resultants, stresses
from ancf.model.points import displacement, jacobian_at, material_point, position, station

#: Gauss points per direction over each layer's cross-section for the section
#: resultants (P is rational in y and z): docs/ancf.md, "Stresses"
SECTION_POINTS = 8

STRESS_QUANTITIES = ("stress", "piola", "pressure")
#: the stress recovered from equilibrium over the section (:mod:`ancf.model.recovery`), an output of
#: its own beside the element's "stress"
RECOVERED = "stress-recovered"


class State:
    """A configuration of a model at the free coordinates q and time t: its coordinates
    e and, only when asked for (stresses), its displacements u = e - e_ref, from which F - I
    is formed without cancellation (:class:`ancf.element.invariants.Kinematics`)."""

    def __init__(self, model, q, t=0.0):
        self.model, self.beam, self.q, self.t = model, model.beam, q, t
        self.columns = {}

    def centre_section(self, j: int) -> CentreSection:
        """The section at the centre of station j (element j of every layer) for the recovery, once."""
        if j not in self.columns:
            elements = np.arange(self.beam.n_beams) * self.beam.elements + j
            U = self.beam.element_coordinates(self.u)[elements]
            self.columns[j] = CentreSection(self.model.elastic, U)
        return self.columns[j]

    @cached_property
    def e(self):
        return self.model.coordinates(self.q, self.t)

    @cached_property
    def u(self):
        return self.model.displacements(self.q, self.t)


def stress_at(state: State, point, quantity: str, side: str = ""):
    """Cauchy sigma ("stress") or P ("piola") as nested lists (row i = component i), or
    the pressure p (a float) at a material point (:func:`ancf.element.stress.stresses`)."""
    return stresses_along(state, [point], quantity, side)[0]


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
    if quantity == RECOVERED:
        return recovered_at(state, [point], side)[0]
    raise ValueError(f"unknown probe quantity {quantity!r}")


def _by_element(state: State, points, side: str, evaluate) -> list:
    """``evaluate(element, locals)`` -> one value per local point, for the points of each element
    together (a line through a section lies in one), as JSON values in the points' order."""
    located = [material_point(state.beam, point, side) for point in points]
    out = [None] * len(points)
    for element in dict.fromkeys(e for e, _ in located):
        which = [n for n, (e, _) in enumerate(located) if e == element]
        for n, value in zip(which, evaluate(element, np.array([located[n][1] for n in which]))):
            out[n] = value.tolist() if isinstance(value, np.ndarray) else float(value)
    return out


def stresses_along(state: State, points, quantity: str, side: str = "") -> list:
    """:func:`stress_at` at many material points: one evaluation per element."""
    def evaluate(element, local):
        U = state.u.reshape(-1, 3)[state.beam.element_slots(element)]
        s = stresses(state.model.elastic, U[None], local)
        return s.pressure[0] if quantity == "pressure" else (s.cauchy if quantity == "stress" else s.piola)[0]
    return _by_element(state, points, side, evaluate)


def recovered_at(state: State, points, side: str = "") -> list:
    """The recovered stress (:func:`ancf.model.recovery.recovered_stresses`) at material points, as
    nested lists; the points of one element (a line through the section) are evaluated together."""
    beam = state.beam

    def evaluate(element, local):
        layer, j = divmod(element, beam.elements)
        stations = patch(j, beam.elements)
        U = [state.u.reshape(-1, 3)[beam.element_slots(layer * beam.elements + k)] for k in stations]
        return recovered_stresses(state.model.elastic, [state.centre_section(k) for k in stations], stations, j,
                                  layer, U, local)
    return _by_element(state, points, side, evaluate)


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
