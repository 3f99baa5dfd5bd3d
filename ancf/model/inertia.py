"""Mass matrix and the dead loads: gravity, point forces, the end traction (SPEC sections 1 and 5).

M = int_V rho S^T S dV and Q_g = int_V rho S^T g dV are constant.  Because
S = [s_1 I, ..., s_n I], both are slot-level objects times the identity:
M = m (x) I_3 with m_kl = int_V rho s_k s_l dV.  The shape functions are cubic in
x and of the section's degree d in y and in z (:mod:`ancf.element.shape`), so
4 x (d + 1) x (d + 1) Gauss points are exact for both (4 x 2 x 2 for the linear
section, 4 x 3 x 3 for the quadratic one, 4 x 4 x 4 for the warping and cubic ones).

The end load (scene key ``end_load``) is a dead traction over the X = L face,
the field both solvers integrate (docs/ancf.md, "End loads"): for a
resultant F and a couple M about the face's centre (L, 0, 0),

    t(Y, Z) = F / A + (M_y Z / I_y - M_z Y / I_z,  -M_x Z / I_p,  M_x Y / I_p),

A = h w, I_y = h w^3 / 12, I_z = w h^3 / 12, I_p = I_y + I_z; its resultant
and moment about the centre are F and M exactly.  Q_t = int_A S(L, Y, Z)^T t dA:
S is of degree d in Y and in Z on each layer (1, 2 or 3) and t linear, so
(d + 3) // 2 Gauss points per direction (2 x 2, or 3 x 3 for the warping and cubic
sections) are exact.
"""
from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from ancf.element.quadrature import box_rule, gauss_legendre

from .assembly import SparseAssembler
from .beam import LayeredBeam

AXIAL_MASS_POINTS = 4                  # s_k s_l is of degree 6 in x


def _shape_values_on_box(beam: LayeredBeam):
    """The shape functions at the rule that integrates s_k s_l exactly (module docstring)."""
    cross = beam.element.cross_degree + 1
    points, weights = box_rule(AXIAL_MASS_POINTS, cross, beam.element_length, beam.layer_height,
                               beam.layer_width)
    return beam.element.shape_values(points[:, 0], points[:, 1], points[:, 2], beam.element_length), weights


def slot_mass_matrix(beam: LayeredBeam, density: float) -> sp.csr_matrix:
    """m = int_V rho s s^T dV, assembled over all elements (n_slots x n_slots)."""
    s, w = _shape_values_on_box(beam)
    m = density * (s.T * w) @ s                                 # (slots, slots), all elements alike
    n = beam.element.slots
    assembler = SparseAssembler(beam.element_first_coordinate // 3, n, beam.n_slots)
    return assembler.assemble(np.broadcast_to(m, (beam.n_elements, n, n)))


def mass_matrix(beam: LayeredBeam, density: float) -> sp.csr_matrix:
    return sp.kron(slot_mass_matrix(beam, density), sp.identity(3), format="csr")


def gravity_force(beam: LayeredBeam, density: float, acceleration) -> np.ndarray:
    """Q_g = int_V rho S^T g dV (a coordinate vector)."""
    s, w = _shape_values_on_box(beam)
    per_element = density * np.outer(s.T @ w, np.asarray(acceleration, float))   # (slots, 3)
    return beam.scatter(np.broadcast_to(per_element, (beam.n_elements,) + per_element.shape))


def point_force(beam: LayeredBeam, at, force) -> np.ndarray:
    """Q = S(at)^T f for a dead force f at a material point."""
    slots, weights = beam.point_operator(at)
    Q = np.zeros((beam.n_slots, 3))
    np.add.at(Q, slots, np.outer(weights, np.asarray(force, float)))
    return Q.ravel()


def end_traction_field(height: float, width: float, force, moment):
    """t(Y, Z) of the end load (module docstring): a function of arrays Y, Z -> (..., 3)."""
    force, moment = np.asarray(force, float), np.asarray(moment, float)
    area, I_y, I_z = height * width, height * width**3 / 12, width * height**3 / 12
    I_p = I_y + I_z

    def traction(Y, Z):
        linear = np.stack([moment[1] * Z / I_y - moment[2] * Y / I_z,
                           -moment[0] * Z / I_p, moment[0] * Y / I_p], axis=-1)
        return force / area + linear
    return traction


def end_traction(beam: LayeredBeam, force, moment) -> np.ndarray:
    """Q_t = int_{X = L} S^T t dA over the end face of every layer (a coordinate vector)."""
    traction = end_traction_field(beam.height, beam.width, force, moment)
    l, N = beam.element_length, beam.elements
    points = (beam.element.cross_degree + 3) // 2                 # exact for S t, of degree d + 1
    y, wy = gauss_legendre(points, -beam.layer_height / 2, beam.layer_height / 2)
    z, wz = gauss_legendre(points, -beam.layer_width / 2, beam.layer_width / 2)
    y, z = (a.ravel() for a in np.meshgrid(y, z, indexing="ij"))
    w = np.outer(wy, wz).ravel()
    s = beam.element.shape_values(np.full_like(y, l), y, z, l)                  # (points^2, slots)
    Q = np.zeros((beam.n_slots, 3))
    for b, (cy, cz) in enumerate(beam.centres):
        t = traction(cy + y, cz + z)                                            # (points^2, 3)
        np.add.at(Q, beam.element_slots(b * N + N - 1), (s * w[:, None]).T @ t)
    return Q.ravel()
