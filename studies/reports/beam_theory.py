"""Analytic natural frequencies of a clamped-free straight beam (SPEC section 9).

The values the modal study sets beside both solvers.  Nearly incompressible
material: shear modulus G = 2 (mu10 + mu01), bulk modulus k, Young's modulus
E = 9 k G / (3 k + G) (-> 3G as k -> infinity; the difference is G/(3k), 7e-4
at k = 1e9 Pa and G = 2 MPa, so SPEC's E = 3G would do as well).

* bending (Euler-Bernoulli): f_n = (beta_n L)^2 / (2 pi L^2) sqrt(E I / (rho A)),
  in-plane (about Z, in the X-Y plane) with I = w h^3 / 12, out-of-plane with
  I = h w^3 / 12.  Timoshenko's shear and rotary-inertia corrections lower them
  by O((r / L)^2) with r the radius of gyration: about (beta_n r)^2 (1 + E / (kappa G)),
  below 0.1 % for the first mode of scene 2 (L/h = 25) and scene 3 (L/h = 70);
  not tabulated;
* torsion (Saint-Venant, free warping): f_n = (2n - 1)/(4L) sqrt(G J_t / (rho I_p)),
  I_p = (w h^3 + h w^3)/12, J_t of the rectangle from its series;
* axial: f_n = (2n - 1)/(4L) sqrt(E / rho).
"""
from __future__ import annotations

import math

BETA_L = (1.87510407, 4.69409113, 7.85475744, 10.99554073)   # cos(bL) cosh(bL) = -1


def moduli(material: dict) -> tuple[float, float]:
    """``(G, E)`` of the scene's material in the small-strain limit."""
    shear = 2.0 * (material["mu10"] + material["mu01"])
    bulk = material["k"]
    return shear, 9.0 * bulk * shear / (3.0 * bulk + shear)


def torsion_constant(h: float, w: float, terms: int = 50) -> float:
    """Saint-Venant's J_t of an h x w rectangle (sides a >= b)."""
    a, b = max(h, w), min(h, w)
    series = sum(math.tanh(n * math.pi * a / (2.0 * b)) / n**5 for n in range(1, 2 * terms, 2))
    return a * b**3 / 3.0 * (1.0 - 192.0 / math.pi**5 * (b / a) * series)


def frequencies(scene: dict, n: int = 1) -> dict[str, float]:
    """The n-th analytic frequency (Hz) of each class of the scene's clamped beam."""
    beam, material = scene["beam"], scene["material"]
    L, h, w, rho = beam["length"], beam["height"], beam["width"], material["density"]
    G, E = moduli(material)
    area = h * w

    def bending(inertia):
        return BETA_L[n - 1] ** 2 / (2.0 * math.pi * L**2) * math.sqrt(E * inertia / (rho * area))

    polar = (w * h**3 + h * w**3) / 12.0
    odd = (2 * n - 1) / (4.0 * L)
    return {"in-plane bending": bending(w * h**3 / 12.0),
            "out-of-plane bending": bending(h * w**3 / 12.0),
            "torsion": odd * math.sqrt(G * torsion_constant(h, w) / (rho * polar)),
            "axial": odd * math.sqrt(E / rho)}
