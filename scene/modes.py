"""Naming a mode shape of a straight beam (SPEC section 9), the same way for both solvers.

A solver reports a mode by its displacement at the material points of
:func:`sample_points`: at ``stations`` cross-sections X = 0..L, the centre
and the four mid-edge points (0, +-h/2, 0), (0, 0, +-w/2) of the section.
:func:`classify` fits, section by section, a rigid motion of the section
(translation t and small rotation omega) to those five displacements and
names the mode after the largest share of its squared amplitude:

* ``axial``: t_x, stretching along the beam;
* ``in-plane bending``: t_y (bending in the X-Y plane, about Z);
* ``out-of-plane bending``: t_z (bending in the X-Z plane, about Y);
* ``torsion``: omega_x times the section's radius of gyration sqrt((h^2 + w^2) / 12);
* ``cross-section``: what no rigid motion of the section explains (the section
  deforms: the breathing and volumetric modes of the ANCF slopes, the solid's
  section modes);

and a mode whose frequency is below ``rigid_hz`` is a ``rigid body`` mode
(a free beam has six).  Bending rotations omega_y, omega_z go with their
bending translation; they carry no share of their own.  This is kinematics
only, no physics: it lives with the scene so that both solvers name a mode
by one rule.
"""
from __future__ import annotations

import numpy as np

CLASSES = ("axial", "in-plane bending", "out-of-plane bending", "torsion", "cross-section")
RIGID = "rigid body"


def section_offsets(h: float, w: float) -> np.ndarray:
    """The five points of a section relative to its centre: centre, +-h/2 in Y, +-w/2 in Z."""
    return np.array([[0.0, 0.0, 0.0], [0.0, h / 2, 0.0], [0.0, -h / 2, 0.0], [0.0, 0.0, w / 2],
                     [0.0, 0.0, -w / 2]])


def sample_points(length: float, h: float, w: float, stations: int = 11) -> np.ndarray:
    """``(stations * 5, 3)`` material points, station by station (X = 0 ... L)."""
    x = np.linspace(0.0, length, stations)
    offsets = section_offsets(h, w)
    return np.concatenate([offsets + [xi, 0.0, 0.0] for xi in x])


def _rigid_fit(offsets: np.ndarray, u: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Least-squares ``u ~ t + omega x p`` over the section's points: ``(t, omega, residual)``."""
    rows = []
    for p in offsets:
        skew = np.array([[0.0, p[2], -p[1]], [-p[2], 0.0, p[0]], [p[1], -p[0], 0.0]])  # omega x p = skew @ omega
        rows.append(np.hstack([np.eye(3), skew]))
    a = np.vstack(rows)
    solution, *_ = np.linalg.lstsq(a, u.ravel(), rcond=None)
    return solution[:3], solution[3:], (u.ravel() - a @ solution).reshape(u.shape)


def shares(displacements: np.ndarray, h: float, w: float) -> dict[str, float]:
    """The fraction of the mode's squared amplitude in each class (summing to 1)."""
    offsets = section_offsets(h, w)
    u = np.asarray(displacements, float).reshape(-1, len(offsets), 3)
    gyration = np.sqrt((h**2 + w**2) / 12.0)
    parts = dict.fromkeys(CLASSES, 0.0)
    for section in u:
        t, omega, residual = _rigid_fit(offsets, section)
        parts["axial"] += t[0] ** 2
        parts["in-plane bending"] += t[1] ** 2
        parts["out-of-plane bending"] += t[2] ** 2
        parts["torsion"] += (omega[0] * gyration) ** 2
        parts["cross-section"] += float(np.sum(residual**2)) / len(offsets)
    total = sum(parts.values()) or 1.0
    return {name: value / total for name, value in parts.items()}


def classify(displacements: np.ndarray, h: float, w: float, frequency_hz: float,
             rigid_hz: float = 1e-3) -> str:
    """The class of one mode from its displacements at :func:`sample_points` (same order)."""
    if abs(frequency_hz) < rigid_hz:
        return RIGID
    fractions = shares(displacements, h, w)
    return max(fractions, key=fractions.get)
