"""Stresses at material points of a configuration (SPEC section 10).

At a point of an element with the local deformation gradient F (J = det F):

    sigma = sigma_iso + p I,     sigma_iso = J^-1 P_iso F^T,   P_iso = dU_s/dF (local F),
    P     = J sigma F^-T = P_iso + p cof F                    (cof F = J F^-T),

where U_s is the isochoric (Mooney-Rivlin) energy and p, the pressure (tension
positive), is the derivative U_p'(J*) = k (J* - 1) of the treatment's own
penalty at the J* that penalty uses (:meth:`pressure_at` of the objects of
:mod:`ancf.element.volumetric`):

``full``
    J* = J, the local J at the point itself; then P = dW/dF exactly.
``sri``
    J* = the field the reduced rule penalizes, the interpolant of J through
    the rule's points: on the linear section J(x, 0, 0), on the centre line of
    the same element of the same layer (the J of A int U_p(J(x, 0, 0)) dx),
    whatever the point's y and z; on the quadratic section the J of the
    element's 1 x 2 x 2 mid-section points, constant along the element and
    bilinear across it.  The J at the point's own x is not what the rule
    controls: on the quadratic section it is free of the penalty away from
    the mid-section, and k (J - 1) there is no pressure (docs/ancf.md "The
    quadratic section").
``fbar-<basis>``
    J* = Jbar = (S~ j~)^3 at the point, from the element's own projection j~ of
    J^(1/3) over its volume points (SPEC 3): on the linear section a function of
    x only (S~(xi)), on the quadratic one also linear in y and z;
    discontinuous across elements and layers.

Because U_s depends on F only through I1bar and I2bar, sigma_iso is traceless
and p = tr(sigma) / 3 for every treatment.  St. Venant-Kirchhoff has no split
(``full`` only): P = F S = dW/dF, sigma = J^-1 P F^T, and the reported
pressure is the mean stress tr(sigma) / 3.

Sigma and P carry the local F of the element: at a node station (an element
boundary along X) F is two-valued, and :mod:`ancf.run.probes` says which element
is meant (``side``).

Section resultants (:func:`section_resultants`, :func:`beyond`): the force and
the moment about the deformed centroid of P n0 over a reference cross-section,
and the mass and deformed centre of mass of the part beyond it, against which
they balance for a cantilever under self-weight.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .invariants import Kinematics, PointSet
from .materials import first_piola
from .quadrature import gauss_legendre


@dataclass(frozen=True)
class Stresses:
    """P, sigma (..., 3, 3) and the pressure p (...) at a set of points."""

    piola: np.ndarray
    cauchy: np.ndarray
    pressure: np.ndarray


def stresses(elastic, U, local) -> Stresses:
    """The stresses of the beam's material and treatment (``elastic``, an
    :class:`ancf.model.elastic.ElasticEnergy`) at the local points ``local`` (q, 3) of the
    elements whose displacements from the straight reference are ``U`` (n, slots, 3):
    arrays of shape (n, q, 3, 3) and (n, q)."""
    local = np.asarray(local, float)
    beam = elastic.beam
    kin = Kinematics(U, PointSet.at(local, np.ones(len(local)), beam.element_length, beam.element), False)
    F, J = kin.F, kin.J[..., None, None]
    Ft = np.swapaxes(F, -1, -2)
    # elastic.volume_energies is (isochoric,) + the treatment's own volume energies (ancf.model.elastic)
    _, P_iso = first_piola(elastic.volume_energies[:1], F)
    p = elastic.volumetric.pressure_at(U, local, kin)
    if p is None:                                  # St. Venant-Kirchhoff: P_iso is the whole dW/dF
        sigma = P_iso @ Ft / J
        return Stresses(P_iso, sigma, np.trace(sigma, axis1=-2, axis2=-1) / 3.0)
    sigma = P_iso @ Ft / J + p[..., None, None] * np.eye(3)
    return Stresses(P_iso + p[..., None, None] * kin.cof, sigma, p)


# ---------------------------------------------------------------------------
# Section resultants (SPEC 10)


def section_resultants(elastic, U, E, x, n_points: int) -> dict:
    """Force, moment about the deformed centroid, centroid and area of the reference
    cross-section at local x of one element per layer (displacements ``U`` and
    coordinates ``E``, (n_layers, slots, 3); together they cover the whole section):

        N = int_A0 P n0 dA0,   M = int_A0 (r - r_c) x (P n0) dA0,   r_c = int_A0 r dA0 / A0,

    n0 = (1, 0, 0), by an ``n_points`` x ``n_points`` Gauss rule over each layer's
    section (r is a polynomial of degree <= 3 in y and in z, so r_c is exact; P is rational
    in them).
    """
    beam = elastic.beam
    y, wy = gauss_legendre(n_points, -beam.layer_height / 2, beam.layer_height / 2)
    z, wz = gauss_legendre(n_points, -beam.layer_width / 2, beam.layer_width / 2)
    Y, Z = (a.ravel() for a in np.meshgrid(y, z, indexing="ij"))
    w = np.outer(wy, wz).ravel()
    local = np.stack([np.full_like(Y, x), Y, Z], axis=1)
    traction = stresses(elastic, U, local).piola[..., :, 0]                         # P n0: (n, q, 3)
    r = np.einsum("qk,nkc->nqc", beam.element.shape_values(local[:, 0], Y, Z, beam.element_length), E)
    area = w.sum() * len(E)
    centroid = np.einsum("q,nqc->c", w, r) / area
    return {"force": np.einsum("q,nqc->c", w, traction),
            "moment": np.einsum("q,nqc->c", w, np.cross(r - centroid, traction)),
            "centroid": centroid, "area": area}


def beyond(beam, E, j: int, x, density: float) -> dict:
    """Mass and deformed centre of mass of the part X > j l + x of the beam (all
    layers; element coordinates ``E`` (n_elements, slots, 3)): the elements after j and
    the part [x, l] of element j.  r is cubic in x, and across a layer's section a
    polynomial whose odd monomials (y, z, y z) have zero mean: the centroid of a
    section is r(x, 0, 0) plus, for the richer sections, (h_l^2 r_yy + w_l^2 r_zz) / 24
    interpolated linearly in x (their cubic and warping monomials are odd: mean zero).  A
    two-point Gauss rule along x is exact for both.  At the end face X = L nothing is
    beyond: the mass is 0 and the centre the limit, the face's centroid."""
    l, A = beam.element_length, beam.layer_height * beam.layer_width
    element = beam.element
    E = E.reshape(beam.n_beams, beam.elements, element.slots, 3)
    whole, w_whole = gauss_legendre(2, 0.0, l)
    part, w_part = gauss_legendre(2, x, l)

    def centroids(x):                                   # (q, slots): the section mean of s_k at x
        return element.section_mean_values(x, l, beam.layer_height, beam.layer_width)

    def first_moment(elements, points, weights):        # int r_c(x) dx over the pieces
        return np.einsum("q,qk,nkc->c", weights, centroids(points), elements.reshape(-1, element.slots, 3))

    length = beam.n_beams * ((beam.elements - j - 1) * l + w_part.sum())
    if length == 0.0:                   # the end face X = L: the limit, the face's centroid
        centre = np.mean(centroids(np.atleast_1d(float(x)))[0] @ E[:, j], axis=0)
    else:
        centre = (first_moment(E[:, j + 1:], whole, w_whole) + first_moment(E[:, j], part, w_part)) / length
    return {"mass_beyond": density * A * length, "centre_of_mass_beyond": centre}

