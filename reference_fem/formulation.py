"""Element technologies and the discrete problem (SPEC section 7).

A technology is a displacement element and, for the mixed ones, a pressure
element.  The unknown is ``w = u`` or ``w = (u, p)`` and the total potential
of a static state at load factor ``lam`` is

    Pi(w) = int_V W dV - lam int_V rho g . u dV,

with ``W = U_dev + k/2 theta^2`` (displacement form) or the perturbed
Lagrangian ``W = U_dev + p theta - p^2/(2k)`` (mixed form); see
:mod:`reference_fem.materials`.  Residual and tangent are the exact UFL
derivatives of ``Pi``, so the mixed tangent is symmetric (indefinite).

==========  ======================  ===================  ============================
name        displacement            pressure             stands for
==========  ======================  ===================  ============================
q2-q1       Q2 (27 nodes)           Q1, continuous       SOLID186 mixed u-P (default)
q2-dpc1     Q2                      DPC1, discontinuous  SOLID186 u-P, element-wise p
s2-dpc1     serendipity S2 (20)     DPC1, discontinuous  SOLID186's own 20-node brick
q1-dg0      Q1 (8 nodes)            DG0, per cell        SOLID185 (mean dilatation)
q1          Q1                      -                    locks: a result, not a reference
q2          Q2                      -                    displacement-only quadratic
==========  ======================  ===================  ============================

DPC1 is the full linear polynomial {1, x, y, z} on each cell (basix's
``DPC``); Q2/DPC1 is inf-sup stable, Q2/Q1 (Taylor-Hood) too.  On tetrahedra
Q becomes P and DPC becomes DG (``s2-dpc1`` has no tetrahedral counterpart).

Integrals use a Gauss rule of the fixed degree ``reference.quadrature_degree``
(dolfinx's own estimate for these rational integrands is ~20, far too
expensive); the convergence study shows the answer does not depend on it.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import ufl
from dolfinx import fem
from petsc4py import PETSc

from scene import SceneError

from .jit import FORM_PARAMS, JIT_PARAMS
from .materials import Material, mixed_energy, split_energy, strain_energy
from .mesh import CLAMP, TIP


@dataclass(frozen=True)
class DeadLoad:
    """The external loads of a loaded run (SPEC section 5): gravity and the end load.

    The end load (scene ``end_load``) is the dead traction over the X = L face
    with resultant F and couple M about the face's centre (L, 0, 0),

        t(Y, Z) = F / A + (M_y Z / I_y - M_z Y / I_z,  -M_x Z / I_p,  M_x Y / I_p),

    A = h w, I_y = h w^3 / 12, I_z = w h^3 / 12, I_p = I_y + I_z: the field the
    ANCF solver integrates too (docs/reference_fem.md, "End loads").  Its
    directions do not follow the deformation.
    """

    gravity: tuple                       # the acceleration; zero when gravity is off
    end_force: tuple = (0.0, 0.0, 0.0)
    end_moment: tuple = (0.0, 0.0, 0.0)

    @classmethod
    def from_scene(cls, scene: dict) -> "DeadLoad":
        gravity = scene["gravity"]["acceleration"] if scene["gravity"]["enabled"] else [0.0, 0.0, 0.0]
        end = scene["end_load"]
        return cls(tuple(gravity), tuple(end["force"]), tuple(end["moment"]))

    @property
    def has_end_load(self) -> bool:
        return any(self.end_force) or any(self.end_moment)

    def traction(self, x, beam_mesh):
        """t at the reference points ``x`` (a UFL SpatialCoordinate) of the end face."""
        h, w = beam_mesh.height, beam_mesh.width
        area, I_y, I_z = h * w, h * w**3 / 12, w * h**3 / 12
        I_p = I_y + I_z
        (Fx, Fy, Fz), (Mx, My, Mz) = self.end_force, self.end_moment
        Y, Z = x[1], x[2]
        return ufl.as_vector([Fx / area + My * Z / I_y - Mz * Y / I_z,
                              Fy / area - Mx * Z / I_p,
                              Fz / area + Mx * Y / I_p])


@dataclass(frozen=True)
class Technology:
    displacement: tuple        # (family, degree) on hexahedra
    pressure: tuple | None     # None: displacement-only


TECHNOLOGIES = {
    "q2-q1": Technology(("Q", 2), ("Q", 1)),
    "q2-dpc1": Technology(("Q", 2), ("DPC", 1)),
    "s2-dpc1": Technology(("S", 2), ("DPC", 1)),
    "q1-dg0": Technology(("Q", 1), ("DG", 0)),
    "q1": Technology(("Q", 1), None),
    "q2": Technology(("Q", 2), None),
}
_ON_TETRAHEDRA = {"Q": "P", "DPC": "DG", "DG": "DG"}


def _element(family_degree, cell, cell_name, vector=False):
    family, degree = family_degree
    if cell_name == "tetrahedron":
        if family not in _ON_TETRAHEDRA:
            raise SceneError("reference.element", f"{family}{degree} has no tetrahedral counterpart; "
                                                  "use a q2-* or q1-* element on tetrahedra")
        family = _ON_TETRAHEDRA[family]
    make = ufl.VectorElement if vector else ufl.FiniteElement
    return make(family, cell, degree)


def compile_form(expr):
    """``fem.form`` with the project's JIT cache (see :mod:`reference_fem.jit`)."""
    return fem.form(expr, form_compiler_params=FORM_PARAMS, jit_params=JIT_PARAMS)


class Discretization:
    """Function space, unknown, energy and constraints of one run."""

    def __init__(self, beam_mesh, element: str, material: Material, quadrature_degree: int):
        if element not in TECHNOLOGIES:
            raise SceneError("reference.element", f"unknown value {element!r}; "
                                                  f"allowed: {', '.join(TECHNOLOGIES)}")
        self.beam_mesh, self.mesh = beam_mesh, beam_mesh.mesh
        self.element, self.material = element, material
        tech = TECHNOLOGIES[element]
        cell, cell_name = self.mesh.ufl_cell(), beam_mesh.cell
        u_el = _element(tech.displacement, cell, cell_name, vector=True)
        self.mixed = tech.pressure is not None
        if self.mixed:
            p_el = _element(tech.pressure, cell, cell_name)
            self.W = fem.FunctionSpace(self.mesh, ufl.MixedElement([u_el, p_el]), jit_params=JIT_PARAMS)
            self.V, self.u_dofs = self.W.sub(0).collapse()
            self.Q, self.p_dofs = self.W.sub(1).collapse()
            self.U = self.W.sub(0)
        else:
            self.W = fem.FunctionSpace(self.mesh, u_el, jit_params=JIT_PARAMS)
            self.V, self.u_dofs = self.W, np.arange(self._local_size(self.W), dtype=np.int32)
            self.Q, self.p_dofs, self.U = None, np.zeros(0, dtype=np.int32), self.W
        self.u_dofs, self.p_dofs = np.asarray(self.u_dofs), np.asarray(self.p_dofs)
        self.w = fem.Function(self.W, name="state")
        self.dx = ufl.dx(domain=self.mesh, metadata={"quadrature_degree": quadrature_degree})
        self.quadrature_degree = quadrature_degree

    @staticmethod
    def _local_size(space):
        im = space.dofmap.index_map
        return (im.size_local + im.num_ghosts) * space.dofmap.index_map_bs

    @property
    def dofs(self) -> int:
        im = self.W.dofmap.index_map
        return im.size_global * self.W.dofmap.index_map_bs

    # -- kinematics and energy ------------------------------------------------
    def split(self, w):
        """``(u, p)`` of a state (``p`` is None for displacement-only elements)."""
        return ufl.split(w) if self.mixed else (w, None)

    def deformation_gradient(self, w):
        u, _ = self.split(w)
        return ufl.Identity(3) + ufl.grad(u)

    def energy_density(self, w):
        return self.energy_density_of(*self.split(w))

    def energy_density_of(self, u, p=None):
        """``W`` of a displacement (and pressure) expression."""
        F = ufl.Identity(3) + ufl.grad(u)
        return mixed_energy(self.material, F, p) if self.mixed else strain_energy(self.material, F)

    def volumetric_measure(self, w):
        """``theta`` (``J - 1`` for the Mooney-Rivlin family)."""
        return split_energy(self.material, self.deformation_gradient(w))[1]

    def load_work(self, v, load: "DeadLoad"):
        """The dead load's work on a displacement (or test function) ``v``:
        int_V rho g . v dV, plus int_{X=L} t . v dA for an end load (see :class:`DeadLoad`)."""
        work = self.material.density * ufl.dot(ufl.as_vector(load.gravity), v) * self.dx
        if load.has_end_load:
            tip = ufl.ds(domain=self.mesh, subdomain_data=self.beam_mesh.facet_tags,
                         metadata={"quadrature_degree": self.quadrature_degree})(TIP)
            work += ufl.dot(load.traction(ufl.SpatialCoordinate(self.mesh), self.beam_mesh), v) * tip
        return work

    # -- constraints ------------------------------------------------------------
    def clamp(self):
        """The whole X = 0 face fixed (SPEC sections 5 and 7)."""
        facets = self.beam_mesh.facet_tags.find(CLAMP)
        dofs = fem.locate_dofs_topological((self.U, self.V) if self.mixed else self.V, 2, facets)
        return self._support(fem.Function(self.V), dofs)

    def _support(self, value, dofs):
        """The condition ``u = value`` on ``dofs`` (a (W, V) pair for mixed elements)."""
        return fem.dirichletbc(value, dofs, self.U) if self.mixed else fem.dirichletbc(value, dofs)

    def pin(self, at, kind: str, key="reference.pin"):
        """A joint at material point ``at``: the line (X, Y) = at along Z ("line",
        a revolute joint, equivalent for the planar pendulum) or the node at
        ``at`` ("point", the spherical joint itself).  Returns the condition and
        the function holding its prescribed displacement (set it for base motion)."""
        tol = 1e-6 * min(self.beam_mesh.height, self.beam_mesh.width)
        x0, y0, z0 = at

        def on_joint(x):
            hit = np.isclose(x[0], x0, atol=tol) & np.isclose(x[1], y0, atol=tol)
            return hit if kind == "line" else hit & np.isclose(x[2], z0, atol=tol)

        dofs = fem.locate_dofs_geometrical((self.U, self.V) if self.mixed else self.V, on_joint)
        found = self.mesh.comm.allreduce(len(dofs[0] if self.mixed else dofs))
        if found == 0:
            raise SceneError(key, f"the mesh has no nodes on the joint {kind} at {tuple(at)}; "
                                  "use divisions that put nodes there (even ny, nz)")
        value = fem.Function(self.V)
        return self._support(value, dofs), value

    # -- views ----------------------------------------------------------------
    def displacement(self):
        """The displacement as a function of its own (collapsed) space."""
        return self.w.sub(0).collapse() if self.mixed else self.w

    def pressure(self):
        return self.w.sub(1).collapse() if self.mixed else None


def set_constant(function, vector):
    """Interpolate a constant vector into ``function`` (a prescribed displacement)."""
    vector = np.asarray(vector, dtype=PETSc.ScalarType)
    function.interpolate(lambda x: np.tile(vector[:, None], (1, x.shape[1])))
