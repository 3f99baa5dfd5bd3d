"""A scene's mechanical model: the terms it composes and nothing else.

SPEC section 5.  The equations of motion on the constraint manifold
e = T q + e_p(t),

    T^T M T q'' + T^T Q_s(e) = T^T (Q_e - M e_p''),

are assembled from the terms the scene calls for: elasticity always; the
dead load Q_e only if gravity, point forces or an end load act; the mass matrix only for
dynamics; e_p(t) only with prescribed base motion; layer ties only with more
than one layer.  ``Model.effects`` lists what was composed, and the result
files report it.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from .beam import LayeredBeam
from .constraints import Constraints, NullSpace, clamp, layer_ties, spherical_joint
from .elastic import ElasticEnergy, Quadrature, material_energies
from .inertia import end_traction, gravity_force, mass_matrix, point_force
from .admissible import InadmissibleState


@dataclass
class Model:
    """The composed terms; the unknowns q are free *displacements*: q = 0 is the reference."""

    beam: LayeredBeam
    elastic: ElasticEnergy
    null_space: NullSpace
    external: np.ndarray | None          # dead load Q_e (coordinate vector), or None
    mass: sp.csr_matrix | None           # M, only for dynamics
    effects: tuple

    def displacements(self, q, t=0.0):
        """u = e - e_ref = T q + u_p(t)."""
        return self.null_space.expand(q, t)

    def coordinates(self, q, t=0.0):
        return self.beam.reference_slots().ravel() + self.displacements(q, t)

    def initial_free_coordinates(self):
        """q of the straight reference configuration: zero."""
        return np.zeros(self.null_space.n_free)

    def station_ordering(self):
        """The free coordinates sorted station by station along the beam (then layer,
        slot, component): a banded order for the reduced matrices."""
        coordinate = self.null_space.free
        slot, component = np.divmod(coordinate, 3)
        node, k = np.divmod(slot, 4)
        beam, station = np.divmod(node, self.beam.n_nodes)
        return np.lexsort((component, k, beam, station))


def build_model(scene: dict, dynamic: bool | None = None) -> Model:
    """The model of a resolved scene (:func:`scene.load_scene`)."""
    if dynamic is None:
        dynamic = scene["analysis"]["type"] == "dynamic"
    b, m = scene["beam"], scene["material"]
    beam = LayeredBeam(b["length"], b["height"], b["width"], b["elements"], b["layers"], b["layers_z"])
    terms = tuple((int(ij[0]), int(ij[1]), mu) for ij, mu in sorted(m["terms"].items()))
    deviatoric, penalty = material_energies(m["model"], m["mu10"], m["mu01"], m["k"], terms)
    elastic = ElasticEnergy(beam, deviatoric, penalty, scene["locking"]["treatment"],
                            Quadrature.from_scene(scene))
    effects = ["elasticity"]
    constraints = Constraints()
    if scene["supports"]["clamp"]:
        clamp(constraints, beam)
        effects.append("clamp")
    for n, joint in enumerate(scene["joints"]):
        spherical_joint(constraints, beam, joint["at"], joint["base_motion"], label=f"joints.{n}")
        effects.append("spherical joint" + (" with base motion" if joint["base_motion"] else ""))
    if beam.n_beams > 1:
        layer_ties(constraints, beam, b["continuity"], label="beam.continuity")
        effects.append(f"layer ties ({b['continuity']})")
    external = None
    if scene["gravity"]["enabled"]:
        external = gravity_force(beam, m["density"], scene["gravity"]["acceleration"])
        effects.append("gravity")
    for load in scene["loads"]:
        f = point_force(beam, load["at"], load["force"])
        external = f if external is None else external + f
        effects.append("point force")
    end = scene["end_load"]
    if any(end["force"]) or any(end["moment"]):
        f = end_traction(beam, end["force"], end["moment"])
        external = f if external is None else external + f
        effects.append("end load")
    mass = None
    if dynamic:
        mass = mass_matrix(beam, m["density"])
        effects.append("inertia")
    null_space = NullSpace(constraints, beam.n_slots, reference=beam.reference_slots())
    return Model(beam, elastic, null_space, external, mass, tuple(effects))


def body_mass(model: Model) -> float:
    """m = u^T M u for the unit translation u along X (every node's r, no slope): the
    beam's mass, the weight of the error norm (:mod:`ancf.error_norm`)."""
    translation = np.zeros((model.beam.n_slots, 3))
    translation[0::4, 0] = 1.0                   # slot 4 n + 0 is node n's position r
    u = translation.ravel()
    return float(u @ (model.mass @ u))


class _ReducedProblem:
    """What the static and dynamic problems share: a model and its null space."""

    model: Model

    def _elastic_terms(self, q, t, pressure):
        """(Q_s, T^T K_p T, constraint) at q, t: the elastic force (a coordinate vector),
        the reduced tangent with the carried ``pressure`` in its curvature term, and the
        penalty's constraint (:meth:`ancf.elastic.ElasticEnergy.evaluate_mixed`)."""
        _, Q, K, constraint = self.model.elastic.evaluate_mixed(self.model.displacements(q, t), pressure)
        return Q, self.model.null_space.reduce_matrix(K), constraint

    def element_increments(self, dq):
        """The element coordinate increments (n_el, 24) of a change dq of q (the
        carried pressure's update, :class:`ancf.volumetric.VolumetricConstraint`)."""
        return self.model.beam.element_coordinates(self.model.null_space.T @ dq).reshape(-1, 24)


class StaticProblem(_ReducedProblem):
    """Pi(q, lambda), its gradient and Hessian on the constraint manifold (for :mod:`ancf.statics`)."""

    def __init__(self, model: Model, t: float = 0.0):
        self.model, self.t = model, t
        ns = model.null_space
        self.external = model.external if model.external is not None else np.zeros(ns.T.shape[0])
        self.load = ns.reduce(self.external)
        self.energy_scale = 0.0         # Pi is measured from the reference, where it is zero
        self.ordering = model.station_ordering()

    def potential(self, q, lam) -> float:
        """Pi = U - lambda Q_e . u, or +inf where the state is inadmissible (J <= 0)."""
        u = self.model.displacements(q, self.t)
        try:
            return self.model.elastic.energy(u) - lam * float(self.external @ u)
        except InadmissibleState:
            return np.inf

    def residual_and_tangent(self, q, lam):
        """r = T^T (Q_s - lambda Q_e) and T^T K T: :meth:`linearize` without a pressure."""
        return self.linearize(q, lam)[:2]

    def linearize(self, q, lam, pressure=None):
        """(r, T^T K_p T, constraint): the residual, the tangent with the carried
        ``pressure`` in its curvature term, and the penalty's constraint
        (:meth:`ancf.elastic.ElasticEnergy.evaluate_mixed`)."""
        Q, K, constraint = self._elastic_terms(q, self.t, pressure)
        return self.model.null_space.reduce(Q - lam * self.external), K, constraint

    def displacement_scale(self, q) -> float:
        """max |q| + h: what a Newton correction is measured against."""
        return float(np.abs(q).max(initial=0.0)) + self.model.beam.height


class DynamicProblem(_ReducedProblem):
    """M q'' + F(q, t) = 0 on the constraint manifold (SPEC section 5), with

        M       = T^T M T                                   (constant, SPD)
        F(q, t) = T^T (Q_s(e) - Q_e + M e_p''(t)),   e = T q + e_p(t).

    ``force`` and ``force_and_stiffness`` raise
    :class:`ancf.admissible.InadmissibleState` where J <= 0: an integrator
    must then reject the step.
    """

    def __init__(self, model: Model):
        if model.mass is None:
            raise ValueError("the model has no mass matrix: build it with dynamic=True")
        self.model = model
        ns = model.null_space
        self.mass = ns.reduce_matrix(model.mass)
        self.n = self.mass.shape[0]
        self.external = model.external if model.external is not None else np.zeros(ns.T.shape[0])
        self._static_load = ns.reduce(self.external)
        self.reference = ns.free_values(model.beam.reference_slots().ravel())
        self.body_mass = body_mass(model)
        self.ordering = model.station_ordering()

    def _load(self, t):
        ns = self.model.null_space
        if not ns.rheonomic:
            return self._static_load
        return self._static_load - ns.reduce(self.model.mass @ ns.particular(t, 2))

    def force(self, q, t):
        u = self.model.displacements(q, t)
        return self.model.null_space.reduce(self.model.elastic.force(u)) - self._load(t)

    def force_and_stiffness(self, q, t):
        """F and T^T K T: :meth:`linearize` without a pressure (what Radau IIA needs)."""
        return self.linearize(q, t)[:2]

    def linearize(self, q, t, pressure=None):
        """(F, T^T K_p T, constraint) with the carried ``pressure`` in the tangent's
        curvature term (see :meth:`StaticProblem.linearize`)."""
        Q, K, constraint = self._elastic_terms(q, t, pressure)
        return self.model.null_space.reduce(Q) - self._load(t), K, constraint

    def velocities(self, v, t):
        """e' = u' = T v + u_p'(t)."""
        ns = self.model.null_space
        return ns.T @ v + ns.particular(t, 1)

    def energy(self, q, v, t) -> dict:
        """Kinetic, strain and dead-load potential energy, measured from the reference
        (their sum is conserved when no prescribed motion acts)."""
        u = self.model.displacements(q, t)
        de = self.velocities(v, t)
        kinetic = 0.5 * float(de @ (self.model.mass @ de))
        strain = self.model.elastic.energy(u)
        potential = -float(self.external @ u)
        return {"kinetic": kinetic, "strain": strain, "potential": potential,
                "total": kinetic + strain + potential}
