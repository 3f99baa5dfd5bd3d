"""The stress of the solid at a point (SPEC section 10), as UFL, and what locating a point needs.

``P = dW/dF`` is the derivative of the run's own energy density at ``(u, p)``
(:func:`piola_and_pressure`), ``sigma = J^-1 P F^T``; :mod:`.probes` compiles
them at the points' reference coordinates (:func:`reference_coordinates`,
exact for the affine box cells) and :mod:`.sections` integrates ``P n0`` over
a cross-section.  One module for both, so that neither imports the other.
"""
from __future__ import annotations

import numpy as np
import ufl

from .materials import mixed_energy, split_energy, strain_energy

# the reference cell's vertices used to pull a point back (box cells are affine)
_AXES = {"hexahedron": (1, 2, 4), "tetrahedron": (1, 2, 3)}
TENSORS = ("stress", "piola")              # 3 x 3 values, row i = component i
STRESS_QUANTITIES = TENSORS + ("pressure",)
STRESS_SIZE = 19                         # P (9), sigma (9), p (1) per point
# relative to L: a point or station this close to a face normal to X is on it (gmsh's graded nodes
# lie up to 4e-9 L off the exact progression (r^k - 1)/(r^n - 1) a user would write)
TOUCH = 1e-7


def reference_coordinates(mesh, cell_name, cell, x):
    """The reference coordinates of the physical point ``x`` in ``cell`` (affine cells)."""
    nodes = mesh.geometry.x[mesh.geometry.dofmap.links(cell)]
    x0 = nodes[0]
    A = np.column_stack([nodes[a] - x0 for a in _AXES[cell_name]])
    X = np.linalg.solve(A, np.asarray(x) - x0)
    return np.clip(X, 0.0, 1.0)


def piola_and_pressure(disc, w):
    """``(P, F, p)`` of the state ``w`` (SPEC section 10), UFL.

    ``P = dW/dF`` is the derivative of the run's own energy density: for mixed
    elements the perturbed Lagrangian ``U_dev + p theta - p^2/(2k)`` at the
    pressure *field* ``p`` (so ``P = dU_dev/dF + p dtheta/dF``, not ``k (J - 1)``
    of the displacements), for displacement-only elements the penalty form
    ``U_dev + k/2 theta^2``, whose pressure is ``k theta`` (``theta = J - 1``
    for the Mooney-Rivlin family, ``tr E`` for St. Venant-Kirchhoff)."""
    u, p = disc.split(w)
    F = ufl.variable(ufl.Identity(3) + ufl.grad(u))
    if disc.mixed:
        W = mixed_energy(disc.material, F, p)
    else:
        W = strain_energy(disc.material, F)
        p = disc.material.k * split_energy(disc.material, F)[1]
    return ufl.diff(W, F), F, p


def stress_vector(disc):
    """``[P (row-major), sigma (row-major), p]`` of the run's state as one UFL vector."""
    P, F, p = piola_and_pressure(disc, disc.w)
    sigma = P * F.T / ufl.det(F)
    return ufl.as_vector([P[i, j] for i in range(3) for j in range(3)]
                         + [sigma[i, j] for i in range(3) for j in range(3)] + [p])
