"""Gauss-Legendre rules on the element box.

Default orders (``[quadrature]`` of a scene), chosen so that what is a
polynomial is integrated exactly:

* ``axial = 5``: the St. Venant-Kirchhoff energy density of either element is a
  polynomial of degree 8 in x (F has degree 2 in x), which 5 points integrate
  exactly; ``cross``, per transverse direction, the element's own
  (:attr:`ancf.element.shape.Element.cross_points`): F is of degree d in y and z
  for a section of degree d, the density of degree 4 d, so 3 points for the linear
  section and 5 for the quadratic one.  The hyperelastic densities (rational in J)
  use the same rule.
* the penalty rules of ``sri`` and F-bar (``penalty = 0``, "exact"): on the
  centre line J is of degree 4 in x, so k/2 (J - 1)^2 needs 5 points; after an
  F-bar projection onto a basis of degree d in x, k/2 (Jbar - 1)^2 has degree 6 d
  and needs 3 d + 1 points (1, 4, 7, 10 for constant ... cubic); across the
  section see :mod:`ancf.element.volumetric`.
* mass matrix and gravity (degree 6 and 3 in x, 2 d and d in y and z):
  4 x (d + 1) x (d + 1) points, exact (:mod:`ancf.model.inertia`).
"""
from __future__ import annotations

import numpy as np


def gauss_legendre(n: int, a: float, b: float):
    """n-point Gauss-Legendre rule on [a, b]: points and weights (sum b - a)."""
    t, w = np.polynomial.legendre.leggauss(n)
    return 0.5 * (b - a) * t + 0.5 * (a + b), 0.5 * (b - a) * w


def box_rule(n_axial: int, n_cross: int, l: float, height: float, width: float):
    """Tensor Gauss rule over the element box [0, l] x [-h/2, h/2] x [-w/2, w/2].

    Returns local points (q, 3) and volume weights (q,).
    """
    x, wx = gauss_legendre(n_axial, 0.0, l)
    y, wy = gauss_legendre(n_cross, -height / 2, height / 2)
    z, wz = gauss_legendre(n_cross, -width / 2, width / 2)
    X, Y, Z = np.meshgrid(x, y, z, indexing="ij")
    W = np.einsum("i,j,k->ijk", wx, wy, wz)
    return np.stack([X.ravel(), Y.ravel(), Z.ravel()], axis=1), W.ravel()


#: The smallest rule whose free, unloaded element has no zero-energy mode but the six rigid
#: ones, in every treatment: fewer points leave modes the rule does not see (one point across:
#: bending and the section's stretch, whose strain vanishes on the centre line; two along: the
#: element's curvature varying along it).  Across it is the element's own
#: (:attr:`ancf.element.shape.Element.smallest_cross`: 2, or 3 for the warping and cubic
#: sections); ``cross`` here is the smallest of any element.  Measured with the tangent's
#: spectrum, which tests/test_long_runs.py checks at the limit and below it.
SMALLEST_RULE = {"axial": 3, "cross": 2}


def check_rule(axial: int, cross: int, smallest_cross: int = SMALLEST_RULE["cross"]) -> None:
    """Refuse (:class:`scene.SceneError`, one line) a rule below :data:`SMALLEST_RULE` (across:
    below ``smallest_cross``, the element's own): its tangent is singular and the run could only
    end in a singular-tangent failure."""
    from scene import SceneError                     # noqa: PLC0415 (the kernels import this module)
    for key, points, least in (("axial", axial, SMALLEST_RULE["axial"]), ("cross", cross, smallest_cross)):
        if points < least:
            raise SceneError(f"quadrature.{key}", f"{points} point(s) leave zero-energy modes (a "
                                                  f"rank-deficient element); at least {least}")
