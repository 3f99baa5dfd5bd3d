"""What a run reports about a configuration: positions, displacements, J at material points."""
from __future__ import annotations

import numpy as np

from .beam import LayeredBeam


def position(beam: LayeredBeam, e, point) -> np.ndarray:
    """r(point) = S(point) e."""
    slots, weights = beam.point_operator(point)
    return weights @ np.asarray(e).reshape(-1, 3)[slots]


def displacement(beam: LayeredBeam, e, point) -> np.ndarray:
    return position(beam, e, point) - np.asarray(point, float)


def deformation_gradient_at(beam: LayeredBeam, e, point) -> np.ndarray:
    """F = [r_x r_y r_z] at a material point (straight reference, SPEC section 1)."""
    X = np.asarray(e).reshape(-1, 3)
    columns = []
    for d in range(3):
        slots, weights = beam.point_operator(point, derivative=d)
        columns.append(weights @ X[slots])
    return np.stack(columns, axis=1)


def jacobian_at(beam: LayeredBeam, e, point) -> float:
    """J = det F at a material point (the field of the element, before any F-bar projection)."""
    return float(np.linalg.det(deformation_gradient_at(beam, e, point)))


def probe(beam: LayeredBeam, e, point, quantity: str):
    if quantity == "position":
        return position(beam, e, point).tolist()
    if quantity == "displacement":
        return displacement(beam, e, point).tolist()
    if quantity == "J":
        return jacobian_at(beam, e, point)
    raise ValueError(f"unknown probe quantity {quantity!r}")


def line_points(start, end, n):
    start, end = np.asarray(start, float), np.asarray(end, float)
    s = np.linspace(0.0, 1.0, n)
    return s * np.linalg.norm(end - start), start + s[:, None] * (end - start)
