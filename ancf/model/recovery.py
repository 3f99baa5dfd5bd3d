"""Recovered stresses: the stress of a beam section from equilibrium (docs/ancf.md "Stresses").

The element's own stress (:mod:`ancf.element.stress`) is the material law at a
point.  Its bending stress converges with the mesh; its transverse shear and
its pressure need not (SPEC 12: the section's shear strain is of one degree
less than the beam's shear stress, and the pressure is what the treatment's
penalty makes of J).  Laminated-plate codes recover the transverse stresses by
integrating the equilibrium equations through the thickness from the in-plane
stresses; incompressible shells take the pressure from the free faces' zero
normal traction.  This module does both for the beam, as an output of its own
(``stress-recovered``) beside the element's.

**Where the element is accurate.**  Every element here interpolates its section
vectors linearly along x (:mod:`ancf.element.shape`), so the rotation of the
section, and with it the bending moment, is close to constant along an element:
the element's stress is most accurate at its centre (as a stress is at the
Barlow points of a displacement element), and d/dx of it inside the element is
nothing like the shear force.  The recovery therefore reads each element at its
centre and differentiates across elements: the three elements of a *patch*
(:func:`patch`: the point's element and its neighbours; two on a two-element
beam), through whose centres it interpolates with a quadratic.

**Equilibrium through the section.**  In the reference configuration
Div P + rho0 b = 0.  Integrate it over the part of the reference section below
a height y (all layers, the whole width; the faces Z = +-w/2 are free, P e_Z =
0 there, and so is the bottom face, P e_Y = 0 at Y = -h/2):

    T_Y(x, y) = int_{-w/2}^{w/2} P e_Y dZ = -d/dx G_Y(x, y) - rho0 b w (y + h/2),
    G_Y(x, y) = int_{Y < y} P e_X dA.

At the top face T_Y(x, h/2) must vanish too; with the discrete P it does not
exactly.  The residual R = -dN/dx - rho0 b A (N = G_Y(x, h/2), the section
force) is the section's imbalance; spreading it over the section as a uniform
body force makes both faces free:

    T_Y(x, y) = -d/dx [ G_Y(x, y) - (y + h/2) / h N(x) ],

in which the body force has cancelled: a body force uniform over the section
(gravity; in dynamics, to leading order in a slender beam, the inertia) enters
through dN/dx alone.  G_Y is taken at the element centres (:class:`CentreSection`:
P e_X at Gauss points of every layer's section) and d/dx is the patch's.  The same across the width gives T_Z(x, z) on the
planes Z = z.  Their means t_Y = T_Y / w and t_Z = T_Z / h are first Piola
tractions on the reference planes; with F at the point (Nanson) the Cauchy
traction on the deformed plane is t_Y / |r_z x r_x|, on the unit normal
(r_z x r_x) / |r_z x r_x| (and t_Z / |r_x x r_y|).  The shear force through
the height comes from the same samples, V_Y = d/dx int Y P e_X dA (= dM/dx).

**Across the width** equilibrium gives the mean only.  A beam's shear stress
varies across the width: Saint-Venant's flexure of a rectangle |y| <= c,
|z| <= b by a shear force V along Y (I = w h^3 / 12) is

    tau_y = V / (2 I) (c^2 - y^2) + V / I nu / (1 + nu) phi_y(y, z),
    phi_y = (3 z^2 - b^2) / 6 + (2 b^2 / pi^2) sum_n (-1)^(n+1) / n^2 cos(n pi z / b) cosh(n pi y / b) / cosh(n pi c / b),
    tau_z = V / I nu / (1 + nu) phi_z(y, z),
    phi_z = -(2 b^2 / pi^2) sum_n (-1)^(n+1) / n^2 sin(n pi z / b) sinh(n pi y / b) / cosh(n pi c / b)

(from a stress function psi, tau_y - tau_Jourawski = d psi/dz, tau_z = -d psi/dy,
laplacian psi = (V / I) nu / (1 + nu) z, psi = 0 on the boundary: phi_y has
zero mean across the width and cancels the Jourawski term on y = +-c, phi_z
vanishes on z = +-b; Timoshenko & Goodier's table of the centre and edge
values is reproduced by tests/test_ancf_recovery.py).  For a square section
and nu = 1/2 the centre is 10 % below the mean.  The recovery adds this linear,
small-strain distribution to the mean, for both shear forces V_Y and V_Z, with
the material's small-strain nu (:attr:`ancf.model.elastic.ElasticEnergy.poisson_ratio`).

**The recovered Cauchy stress** sigma_R at a point is the symmetric tensor
that carries the recovered tractions on the deformed Y and Z planes (six
equations; the in-section shear is in both and is averaged) and, on the
deformed section (normal n), the element's own normal stress sigma_nn, which
carries the section's force and moment (F and the own stress at the point's
y and z, interpolated through the patch's centres).  Seven equations, six
components: a least-squares solve.  The pressure is tr sigma_R / 3: at the
free faces sigma_nn / 3, as an incompressible shell takes it, and inside the
section with the recovered transverse normal stress (in a curved beam the
radial one, from the turning of the section force: d/dx of P e_X).

**Limits.**  A load applied inside the patch (a point force, a joint; the end
load at the tip face for the last elements) is a jump in the shear force that
the patch's quadratic smooths over three elements.  At the clamp the solid's
stress is singular and the patch is one-sided.  The width distribution is
linear elasticity's for a homogeneous rectangle; the frame of the recovered
tractions is the element's F, whose shear is the element's own.  Across the
width, equilibrium gives the transverse normal stress sigma_zz only as its
mean over the height on each plane Z = z; its distribution over the height is
statically indeterminate (the anticlastic constraint: in a wide section
sigma_zz at the centre line is close to linear in y with zero mean, in the
plate limit nu sigma_xx), and the recovery takes it as that mean.  The
recovered pressure therefore assumes a narrow section; docs/ancf.md "Stresses"
gives what that costs on a wide one.
"""
from __future__ import annotations

from functools import lru_cache

import numpy as np
from numpy.polynomial import legendre

from ancf.element.invariants import Kinematics, PointSet
from ancf.element.quadrature import gauss_legendre
from ancf.element.stress import stresses

#: Gauss points per direction over each layer's section (P is rational in y and z, as for the
#: section resultants, ancf.run.probes.SECTION_POINTS)
SECTION_POINTS = 8
#: terms of the Saint-Venant series (they fall off as 1/n^2 on the faces, faster inside)
FLEXURE_TERMS = 200


def _unit_interval(x, a, b):
    """x in [a, b] as t in [-1, 1]."""
    return (2.0 * np.asarray(x, float) - (a + b)) / (b - a)


def _legendre_rows(nodes, a, b):
    """Legendre-Vandermonde matrix of ``nodes`` on [a, b] and the map to t in [-1, 1]."""
    def t(x):
        return _unit_interval(x, a, b)
    return legendre.legvander(t(nodes), len(nodes) - 1), t


def derivative_weights(nodes, a, b, x) -> np.ndarray:
    """w with p'(x) = w . p(nodes) for every polynomial p of degree < len(nodes)."""
    V, t = _legendre_rows(nodes, a, b)
    rows = np.stack([legendre.legval(t(x), legendre.legder(np.eye(len(nodes))[j])) for j in range(len(nodes))])
    return np.linalg.solve(V.T, rows * 2.0 / (b - a))


def value_weights(nodes, a, b, x) -> np.ndarray:
    """w with p(x) = w . p(nodes) for every polynomial p of degree < len(nodes) (Lagrange)."""
    V, t = _legendre_rows(nodes, a, b)
    return np.linalg.solve(V.T, legendre.legvander(t(x), len(nodes) - 1).reshape(-1))


@lru_cache(maxsize=None)
def _antiderivative_map(nodes: tuple, a: float, b: float) -> tuple[np.ndarray, np.ndarray]:
    """(the antiderivatives from t = -1 of the Legendre basis, as Legendre coefficients (n + 1, n);
    V^-T (b - a) / 2): what :func:`antiderivative_weights` applies, once per rule."""
    V, _ = _legendre_rows(np.asarray(nodes), a, b)
    n = len(nodes)
    integrals = np.stack([legendre.legint(np.eye(n)[j], lbnd=-1.0) for j in range(n)], axis=1)
    return integrals, np.linalg.inv(V.T) * (b - a) / 2.0


def antiderivative_weights(nodes, a, b, upper) -> np.ndarray:
    """w (..., n) with int_a^upper p = w . p(nodes) for every polynomial p of degree < n = len(nodes)."""
    integrals, to_weights = _antiderivative_map(tuple(np.asarray(nodes, float).tolist()), float(a), float(b))
    rows = legendre.legval(_unit_interval(upper, a, b), integrals)                         # (n, ...): each basis antiderivative at t
    return np.moveaxis(np.tensordot(to_weights, rows, axes=(1, 0)), 0, -1)


def flexure(y, z, c, b, nu) -> tuple[np.ndarray, np.ndarray]:
    """(nu / (1 + nu) phi_y, nu / (1 + nu) phi_z) of Saint-Venant's flexure of the rectangle
    |y| <= c, |z| <= b by a shear force along Y (module docstring): tau = V / I times these, on
    top of Jourawski's V / (2 I) (c^2 - y^2) along Y."""
    y, z = np.asarray(y, float), np.asarray(z, float)
    n = np.arange(1, FLEXURE_TERMS + 1)
    k = n * np.pi / b
    sign = (-1.0) ** (n + 1) / n**2
    ay = np.abs(y)[..., None]
    # cosh(k y) / cosh(k c) and sinh(k y) / cosh(k c) without overflow (|y| <= c)
    decay = np.exp(k * (ay - c)) / (1.0 + np.exp(-2.0 * k * c))
    cosh_ratio = decay * (1.0 + np.exp(-2.0 * k * ay))
    sinh_ratio = np.sign(y)[..., None] * decay * (1.0 - np.exp(-2.0 * k * ay))
    zz = z[..., None]
    series = 2.0 * b**2 / np.pi**2
    phi_y = (3.0 * z**2 - b**2) / 6.0 + series * np.sum(sign * np.cos(k * zz) * cosh_ratio, axis=-1)
    phi_z = -series * np.sum(sign * np.sin(k * zz) * sinh_ratio, axis=-1)
    factor = nu / (1.0 + nu)
    return factor * phi_y, factor * phi_z


class CentreSection:
    """The section of the elements of every layer at one station j along the beam, at their
    centre x = l / 2: P e_X at :data:`SECTION_POINTS`^2 Gauss points of each layer's section,
    sampled once, and the section integrals of the module docstring from them."""

    def __init__(self, elastic, U_column):
        beam = self.beam = elastic.beam
        self.hl, self.wl = beam.layer_height, beam.layer_width
        self.eta, self.w_eta = gauss_legendre(SECTION_POINTS, -self.hl / 2, self.hl / 2)
        self.zeta, self.w_zeta = gauss_legendre(SECTION_POINTS, -self.wl / 2, self.wl / 2)
        Y, Z = (a.ravel() for a in np.meshgrid(self.eta, self.zeta, indexing="ij"))
        local = np.stack([np.full_like(Y, beam.element_length / 2), Y, Z], axis=1)
        traction = stresses(elastic, U_column, local).piola[..., :, 0]                # P e_X: (layers, q, 3)
        self.f = traction.reshape(beam.n_beams, SECTION_POINTS, SECTION_POINTS, 3)
        self.centres = beam.centres                                                 # (layers, 2): y_b, z_b

    def below(self, axis: int, c) -> np.ndarray:
        """int over {coordinate ``axis`` (1: Y, 2: Z) < c} of P e_X dA, for heights (widths) c (q,): (q, 3)."""
        nodes, size = (self.eta, self.hl) if axis == 1 else (self.zeta, self.wl)
        upper = np.clip(np.asarray(c, float)[:, None] - self.centres[None, :, axis - 1], -size / 2, size / 2)
        partial = antiderivative_weights(nodes, -size / 2, size / 2, upper)         # (q, layers, n), local
        if axis == 1:
            return np.einsum("qbi,k,bikc->qc", partial, self.w_zeta, self.f)
        return np.einsum("i,qbk,bikc->qc", self.w_eta, partial, self.f)

    def moment(self, axis: int) -> np.ndarray:
        """int Y P e_X dA (axis 1) or int Z P e_X dA (axis 2)."""
        arm = self.centres[:, axis - 1, None] + (self.eta if axis == 1 else self.zeta)[None, :]
        if axis == 1:
            return np.einsum("bi,i,k,bikc->c", arm, self.w_eta, self.w_zeta, self.f)
        return np.einsum("bk,i,k,bikc->c", arm, self.w_eta, self.w_zeta, self.f)

    def force(self) -> np.ndarray:
        """N = int_A P e_X dA."""
        return np.einsum("i,k,bikc->c", self.w_eta, self.w_zeta, self.f)


def patch(station: int, elements: int) -> range:
    """The stations whose centre sections give d/dx in element ``station``: it and its neighbours,
    three (two on a beam of two elements), shifted inwards at the ends."""
    size = min(3, elements)
    first = min(max(station - 1, 0), elements - size)
    return range(first, first + size)


def tractions(beam, sections, stations, X, y, z):
    """The mean reference tractions t_Y(X, y), t_Z(X, z) on the planes Y = y and Z = z and the
    shear forces V_Y, V_Z at X, for points (arrays (q,); results (q, 3)) (module docstring):
    d/dx of the interpolant through the centres of the elements ``stations`` of their sections
    ``sections`` (:class:`CentreSection`)."""
    centres = (np.asarray(stations, float) + 0.5) * beam.element_length
    d = _per_point(derivative_weights, centres, X)                                         # (q, patch)

    def slope(integral):                                       # integral(section) -> (q, 3) or (3,)
        values = np.array([np.broadcast_to(integral(section), (len(X), 3)) for section in sections])
        return np.einsum("qp,pqc->qc", d, values)
    N = slope(CentreSection.force)
    T_Y = -slope(lambda s: s.below(1, y)) + ((y + beam.height / 2) / beam.height)[:, None] * N
    T_Z = -slope(lambda s: s.below(2, z)) + ((z + beam.width / 2) / beam.width)[:, None] * N
    return (T_Y / beam.width, T_Z / beam.height, slope(lambda s: s.moment(1)), slope(lambda s: s.moment(2)))


def _per_point(weights, centres, X) -> np.ndarray:
    """(q, patch): the interpolation ``weights`` through the patch's centres at each X, once per
    distinct X (a line through a section has one)."""
    distinct = {x: weights(centres, centres[0], centres[-1], x) for x in dict.fromkeys(X.tolist())}
    return np.stack([distinct[x] for x in X.tolist()])


def _unit(v):
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


#: the symmetric 3 x 3 tensors of the six components (xx, yy, zz, yz, xz, xy)
_SYMMETRIC_BASIS = np.array([[[1, 0, 0], [0, 0, 0], [0, 0, 0]], [[0, 0, 0], [0, 1, 0], [0, 0, 0]],
                             [[0, 0, 0], [0, 0, 0], [0, 0, 1]], [[0, 0, 0], [0, 0, 1], [0, 1, 0]],
                             [[0, 0, 1], [0, 0, 0], [1, 0, 0]], [[0, 1, 0], [1, 0, 0], [0, 0, 0]]], float)


def recovered_stresses(elastic, sections, stations, station: int, layer: int, U_patch, local) -> np.ndarray:
    """sigma_R (q, 3, 3; global frame) at the local points ``local`` (q, 3) of element ``station`` of
    sub-beam ``layer``, from the sections ``sections`` (:class:`CentreSection`) of the elements
    ``stations`` (:func:`patch`) and the displacements ``U_patch`` (len(stations), slots, 3) of that
    layer's elements there (module docstring)."""
    beam, l = elastic.beam, elastic.beam.element_length
    local = np.atleast_2d(np.asarray(local, float))
    X = station * l + local[:, 0]
    y, z = local[:, 1] + beam.centres[layer, 0], local[:, 2] + beam.centres[layer, 1]
    t_Y, t_Z, V_Y, V_Z = tractions(beam, sections, stations, X, y, z)
    # F and the element's own stress at the same (y, z) at the patch's element centres, interpolated to X
    centres = (np.asarray(stations, float) + 0.5) * l
    weights = _per_point(value_weights, centres, X)                                        # (q, patch)
    middle = np.column_stack([np.full(len(local), l / 2), local[:, 1:]])
    U_patch = np.asarray(U_patch)
    F = np.einsum("qp,pqij->qij", weights, Kinematics(U_patch, PointSet.at(middle, np.ones(len(middle)), l,
                                                                           beam.element), False).F)
    own = np.einsum("qp,pqij->qij", weights, stresses(elastic, U_patch, middle).cauchy)
    r_x, r_y, r_z = F[..., 0], F[..., 1], F[..., 2]
    n_X, n_Y, n_Z = np.cross(r_y, r_z), np.cross(r_z, r_x), np.cross(r_x, r_y)
    normal, a, b = _unit(n_X), _unit(n_Y), _unit(n_Z)
    area_Y, area_Z = np.linalg.norm(n_Y, axis=-1), np.linalg.norm(n_Z, axis=-1)
    # Saint-Venant's distribution of the shear along the fibre across the width (and the height)
    nu, h, w = elastic.poisson_ratio, beam.height, beam.width
    along_y, across_y = flexure(y, z, h / 2, w / 2, nu)            # by the shear force along Y
    along_z, across_z = flexure(z, y, w / 2, h / 2, nu)            # along Z: the roles swapped
    per_I_y = np.einsum("qc,qc->q", normal, V_Y) / area_Y / (w * h**3 / 12.0)
    per_I_z = np.einsum("qc,qc->q", normal, V_Z) / area_Z / (h * w**3 / 12.0)
    s_Y = t_Y / area_Y[:, None] + normal * (per_I_y * along_y + per_I_z * across_z)[:, None]   # Nanson
    s_Z = t_Z / area_Z[:, None] + normal * (per_I_y * across_y + per_I_z * along_z)[:, None]
    sigma_nn = np.einsum("qi,qij,qj->q", normal, own, normal)
    # the six components of a symmetric sigma with sigma a = s_Y, sigma b = s_Z, n . sigma n = sigma_nn
    rows = np.concatenate([np.einsum("kij,qj->qik", _SYMMETRIC_BASIS, a), np.einsum("kij,qj->qik", _SYMMETRIC_BASIS, b),
                           np.einsum("qi,kij,qj->qk", normal, _SYMMETRIC_BASIS, normal)[:, None, :]], axis=1)
    values = np.concatenate([s_Y, s_Z, sigma_nn[:, None]], axis=1)
    components = np.linalg.solve(np.einsum("qik,qil->qkl", rows, rows), np.einsum("qik,qi->qk", rows, values))
    return np.einsum("qk,kij->qij", components, _SYMMETRIC_BASIS)
