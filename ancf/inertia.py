"""Mass matrix, gravity and point forces (SPEC sections 1 and 5).

M = int_V rho S^T S dV and Q_g = int_V rho S^T g dV are constant.  Because
S = [s1 I, ..., s8 I], both are slot-level objects times the identity:
M = m (x) I_3 with m_kl = int_V rho s_k s_l dV.  The 4 x 2 x 2 rule is exact
for both (see :mod:`ancf.quadrature`).
"""
from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from .beam import LayeredBeam
from .assembly import SparseAssembler
from .quadrature import box_rule
from .shape import shape_values

MASS_RULE = (4, 2)


def _shape_values_on_box(beam: LayeredBeam):
    points, weights = box_rule(*MASS_RULE, beam.element_length, beam.layer_height, beam.layer_width)
    return shape_values(points[:, 0], points[:, 1], points[:, 2], beam.element_length), weights


def slot_mass_matrix(beam: LayeredBeam, density: float) -> sp.csr_matrix:
    """m = int_V rho s s^T dV, assembled over all elements (n_slots x n_slots)."""
    s, w = _shape_values_on_box(beam)
    m = density * (s.T * w) @ s                                          # (8, 8), all elements alike
    assembler = SparseAssembler(beam.element_first_coordinate // 3, 8, beam.n_slots)
    return assembler.assemble(np.broadcast_to(m, (beam.n_elements, 8, 8)))


def mass_matrix(beam: LayeredBeam, density: float) -> sp.csr_matrix:
    return sp.kron(slot_mass_matrix(beam, density), sp.identity(3), format="csr")


def gravity_force(beam: LayeredBeam, density: float, acceleration) -> np.ndarray:
    """Q_g = int_V rho S^T g dV (a coordinate vector)."""
    s, w = _shape_values_on_box(beam)
    per_element = density * np.outer(s.T @ w, np.asarray(acceleration, float))   # (8, 3)
    return beam.scatter(np.broadcast_to(per_element, (beam.n_elements, 8, 3)))


def point_force(beam: LayeredBeam, at, force) -> np.ndarray:
    """Q = S(at)^T f for a dead force f at a material point."""
    slots, weights = beam.point_operator(at)
    Q = np.zeros((beam.n_slots, 3))
    np.add.at(Q, slots, np.outer(weights, np.asarray(force, float)))
    return Q.ravel()
