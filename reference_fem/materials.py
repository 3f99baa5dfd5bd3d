"""Strain energy densities in UFL (SPEC section 2), written once.

Every material is split into a deviatoric part and a volumetric measure
``theta`` with the volumetric energy ``k/2 theta^2``:

    W(F) = U_dev(F) + k/2 theta(F)^2.

* Mooney-Rivlin family (neo-Hookean: ``mu10`` only; two-parameter MR: ``mu10``,
  ``mu01``; higher terms from ``material.terms``, keys ``"ij"``):

      U_dev = sum_ij mu_ij (I1bar - 3)^i (I2bar - 3)^j,
      I1bar = J^(-2/3) I1,  I2bar = J^(-4/3) I2,  theta = J - 1,

  so ``W = U_s + U_p`` with the penalty ``U_p = k/2 (J - 1)^2`` exactly as the
  ANCF element has it.
* St. Venant-Kirchhoff, the linear-elastic baseline, on the Green-Lagrange
  strain E with shear modulus ``G = 2 (mu10 + mu01)`` and bulk modulus ``K = k``
  (``lambda = K - 2G/3``):

      W = G E:E + lambda/2 (tr E)^2 = [G E:E - G/3 (tr E)^2] + K/2 (tr E)^2,
      theta = tr E.

The split is what the mixed elements need: their perturbed Lagrangian (SPEC
section 7) replaces ``k/2 theta^2`` by ``p theta - p^2/(2k)``, which is
stationary at ``p = k theta`` (``p = k (J - 1)`` for the MR family) and there
equals ``k/2 theta^2``: the same energy.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import ufl


@dataclass(frozen=True)
class Material:
    model: str                 # one of scene.MATERIAL_MODELS
    k: float                   # penalty / bulk modulus, Pa
    density: float             # kg/m^3
    coefficients: dict = field(default_factory=dict)   # {(i, j): mu_ij}, Pa

    @classmethod
    def from_scene(cls, m: dict) -> "Material":
        coefficients = {(1, 0): m["mu10"], (0, 1): m["mu01"]}
        coefficients.update({(int(key[0]), int(key[1])): value for key, value in m["terms"].items()})
        coefficients = {ij: mu for ij, mu in coefficients.items() if mu != 0.0}
        return cls(m["model"], m["k"], m["density"], coefficients)

    @property
    def shear_modulus(self) -> float:
        """Small-strain shear modulus 2 (mu10 + mu01)."""
        return 2.0 * (self.coefficients.get((1, 0), 0.0) + self.coefficients.get((0, 1), 0.0))


def invariants(F):
    """J, I1bar, I2bar of SPEC section 2."""
    C = F.T * F
    J = ufl.det(F)
    I1 = ufl.tr(C)
    I2 = (I1 ** 2 - ufl.tr(C * C)) / 2
    return J, J ** (-2.0 / 3.0) * I1, J ** (-4.0 / 3.0) * I2


def split_energy(material: Material, F):
    """``(U_dev, theta)`` with ``W = U_dev + k/2 theta^2`` (see the module docstring)."""
    if material.model == "saint-venant-kirchhoff":
        G = material.shear_modulus
        E = (F.T * F - ufl.Identity(3)) / 2
        return G * ufl.inner(E, E) - G / 3 * ufl.tr(E) ** 2, ufl.tr(E)
    J, I1bar, I2bar = invariants(F)
    U_dev = 0
    for (i, j), mu in sorted(material.coefficients.items()):
        term = mu
        if i:
            term = term * (I1bar - 3) ** i
        if j:
            term = term * (I2bar - 3) ** j
        U_dev = U_dev + term
    return U_dev, J - 1


def strain_energy(material: Material, F):
    """The displacement form ``W(F) = U_dev + k/2 theta^2``."""
    U_dev, theta = split_energy(material, F)
    return U_dev + material.k / 2 * theta ** 2


def mixed_energy(material: Material, F, p):
    """The perturbed Lagrangian ``U_dev + p theta - p^2/(2k)`` (SPEC section 7)."""
    U_dev, theta = split_energy(material, F)
    return U_dev + p * theta - p ** 2 / (2 * material.k)
