"""The elastic energy of a layered beam, its generalized forces and tangent.

Its methods take the displacement u = e - e_ref from the straight reference
(see :class:`ancf.element.invariants.Kinematics` for why).

SPEC sections 1-3.  For every element of every layer

    U_e = int_V W_vol(F) dV  +  (the penalty of the treatment)

where W_vol = U_s + U_p for ``full`` and W_vol = U_s otherwise (the penalty
then lives at the treatment's own points, :mod:`ancf.element.volumetric`); St. Venant-Kirchhoff
is a W_vol of its own (``full`` only).  Q_s = dU/de and K = d2U/de2 are exact
derivatives of the same discrete U, for all elements and points at once
(:mod:`ancf.element.invariants`).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ancf.element.admissible import check_admissible
from ancf.element.invariants import Kinematics, PointSet
from ancf.element.materials import MooneyRivlin, Penalty, SaintVenantKirchhoff
from ancf.element.quadrature import box_rule
from ancf.element.treatments import volumetric_treatment

from .assembly import SparseAssembler
from .beam import LayeredBeam


@dataclass(frozen=True)
class Quadrature:
    """Gauss points per element (the scene's ``[quadrature]``; why these orders:
    :mod:`ancf.element.quadrature`)."""

    axial: int
    cross: int
    penalty: int          # 0: the exact rule of the treatment

    @classmethod
    def from_scene(cls, scene: dict) -> "Quadrature":
        """The rule of a resolved scene (:func:`scene.load_scene`)."""
        quad = scene["quadrature"]
        return cls(quad["axial"], quad["cross"], quad["penalty"])


class ElasticEnergy:
    """U(e) of a layered beam for one material and one volumetric treatment."""

    def __init__(self, beam: LayeredBeam, deviatoric, penalty: Penalty | None, treatment: str,
                 quadrature: Quadrature):
        if isinstance(deviatoric, SaintVenantKirchhoff) and penalty is not None:
            raise ValueError("St. Venant-Kirchhoff has no separate penalty: use treatment 'full'")
        self.beam, self.deviatoric, self.penalty = beam, deviatoric, penalty
        l, height, width = beam.element_length, beam.layer_height, beam.layer_width
        points, weights = box_rule(quadrature.axial, quadrature.cross, l, height, width)
        self.volume = PointSet.at(points, weights, l, beam.element)
        self.need_I2 = deviatoric.uses_I2
        self.volumetric = volumetric_treatment(treatment, penalty, self.volume, points, l, height, width,
                                               beam.element, quadrature.penalty)
        self.volume_energies = (deviatoric,) + self.volumetric.volume_energies
        self.assembler = SparseAssembler(beam.element_first_coordinate, beam.element.coordinates,
                                         beam.n_coordinates)

    @property
    def poisson_ratio(self) -> float:
        """The material's small-strain nu = (3 K - 2 G) / (2 (3 K + G)) (SPEC 2: G = 2 (mu10 + mu01),
        K = k; St. Venant-Kirchhoff: its mu and lambda + 2 mu / 3)."""
        if isinstance(self.deviatoric, SaintVenantKirchhoff):
            G, K = self.deviatoric.mu, self.deviatoric.lam + 2.0 * self.deviatoric.mu / 3.0
        else:
            G, K = self.deviatoric.shear_modulus, self.penalty.k
        return poisson_ratio(G, K)

    def element_terms(self, u, order=2, pressure=None, force_pressure=None):
        """U, element forces (n_el, c), element tangents (n_el, c, c) (c = 24 or 42) and the
        :class:`~ancf.element.volumetric.VolumetricConstraint` of the penalty (forces at order
        1 and up, the tangents and the constraint's dg at order 2) for the displacement
        u = e - e_ref from the straight reference.

        ``pressure`` (the shape of the constraint's g) replaces k g in the tangent's
        curvature term: the tangent of the pressure-carrying Newton iteration;
        ``force_pressure`` replaces it in the force: the force of the index-1 form.
        """
        E = self.beam.element_coordinates(u)
        kin = Kinematics(E, self.volume, self.need_I2)
        check_admissible(kin.J)
        w = self.volume.w
        W, W_x, W_xx = 0.0, 0.0, 0.0
        for model in self.volume_energies:
            parts = model.invariant_energy(kin.x, order)
            W = W + parts[0]
            if order >= 1:
                W_x = W_x + parts[1] * w[:, None]
            if order >= 2:
                W_xx = W_xx + parts[2] * w[:, None, None]
        U = float(np.sum(W * w))
        # with a carried pressure the tangent's first-derivative weights are not the force's
        W_x_tangent = np.array(W_x) if order >= 2 and pressure is not None else W_x
        U_v, Q_v, K_v, constraint = self.volumetric.evaluate(E, kin, W_x, W_xx, W_x_tangent, order,
                                                             pressure, force_pressure)
        U += U_v
        Q = K = None
        if order >= 2:
            Q, K = kin.force_and_tangent(W_x, W_x_tangent, W_xx)
        elif order == 1:
            Q = kin.force(W_x)
        if Q_v is not None:
            Q += Q_v                          # (Q and K are new arrays of this call)
        if K_v is not None:
            K += K_v
        return U, Q, K, constraint

    def energy(self, u) -> float:
        return self.element_terms(u, 0)[0]

    def force(self, u) -> np.ndarray:
        """Q_s = dU/de (a coordinate vector), at the displacement u = e - e_ref."""
        return self.beam.scatter(self.element_terms(u, 1)[1])

    def evaluate(self, u):
        """(U, Q_s, K) with K the sparse tangent d2U/de2, at the displacement u = e - e_ref."""
        return self.evaluate_mixed(u)[:3]

    def evaluate_mixed(self, u, pressure=None, force_pressure=None):
        """(U, Q_s, K_p, constraint): K_p the tangent with the carried ``pressure`` in its
        curvature term (K_p = K for pressure None), Q_s the force with ``force_pressure`` in
        place of k g (the penalty's own for None), and the penalty's
        :class:`~ancf.element.volumetric.VolumetricConstraint` (None without a penalty)."""
        U, Q, K, constraint = self.element_terms(u, 2, pressure, force_pressure)
        return U, self.beam.scatter(Q), self.assembler.assemble(K), constraint

    def pressure_force(self, u, force_pressure):
        """(Q_s, constraint): the force with ``force_pressure`` at the penalty's points in
        place of k g (the index-1 form's force) and the constraint g there (no tangent)."""
        _, Q, _, constraint = self.element_terms(u, 1, force_pressure=force_pressure)
        return self.beam.scatter(Q), constraint

    def jacobians(self, u):
        """J at every volume integration point, (n_el, q)."""
        return Kinematics(self.beam.element_coordinates(u), self.volume, False).J


def material_energies(model: str, mu10: float, mu01: float, k: float, terms=()):
    """(deviatoric, penalty) of a scene's material (SPEC section 2).

    ``terms``: extra Mooney-Rivlin terms ((i, j, mu_ij), ...).  St. Venant-
    Kirchhoff gets the same small-strain moduli: G = 2 (mu10 + mu01), K = k.
    """
    if model == "saint-venant-kirchhoff":
        return SaintVenantKirchhoff.from_moduli(2.0 * (mu10 + mu01), k), None
    base = ((1, 0, mu10),) + (((0, 1, mu01),) if mu01 else ())
    return MooneyRivlin(base + tuple(terms)), Penalty(k)


def youngs_modulus(shear_modulus: float, bulk_modulus: float) -> float:
    """E = 9 K G / (3 K + G), the small-strain Young's modulus."""
    return 9.0 * bulk_modulus * shear_modulus / (3.0 * bulk_modulus + shear_modulus)


def poisson_ratio(shear_modulus: float, bulk_modulus: float) -> float:
    """nu = (3 K - 2 G) / (2 (3 K + G)), the small-strain Poisson ratio."""
    return (3.0 * bulk_modulus - 2.0 * shear_modulus) / (2.0 * (3.0 * bulk_modulus + shear_modulus))
