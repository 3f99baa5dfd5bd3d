"""What each locking treatment means for each element type (SPEC sections 3 and 11).

The only reader of ``locking.treatment``: :func:`volumetric_treatment` turns a
name into a penalty object of :mod:`ancf.element.volumetric` (where the
penalty is evaluated, and onto which space an F-bar projection maps).

**Linear section** (24 coordinates), SPEC 3 as written: ``sri`` puts the
penalty on the element's centre line, A int_0^l U_p(J(x, 0, 0)) dx (5 axial
points, exact for J of degree 4 in x); ``fbar-<basis>`` projects J^(1/3) onto
S~(xi), a basis in x only, and integrates the penalty on the centre line
(3 d + 1 points for a basis of degree d).

**Quadratic section** (42 coordinates): these rules do not carry over.  The
section can now represent a dilatation that varies linearly across it, and a
pure one has no deviatoric energy: u = (x y, (y^2 - z^2 - x^2) / 2, y z) has the
strain y I, zero on the centre line and zero in the element mean, so a penalty
that sees only the centre line or only an x-dependent projection leaves it (and
its twin in z) as zero-energy modes, and the cantilever comes out hundreds of
times too soft (tests/test_ancf_quadratic_section.py).  A dilatation theta(x, y,
z) without deviatoric strain must be affine (theta = a + b x + c y + d z), so the
penalty must see {1, x, y, z}.  What it must not see is the x y (and x z) moment
of the dilatation: an element's bending strain comes from r_y, which is linear
along the element, so its curvature is constant per element and jumps between
elements, while the Poisson contraction (r_yy, r_yz) is nodal and continuous;
tying the contraction to the curvature at every x makes a continuous function
follow a piecewise constant one, which only a constant curvature can do -- the
beam locks (the same as full integration).  Hence, on the quadratic section:

``sri``
    the penalty at the reduced rule 1 x 2 x 2: one axial Gauss point (the
    element's mid-section) times 2 x 2 points across (exact for a J linear across
    it), against the 5 x 5 x 5 of the deviatoric part.  It sees the element mean
    of J and its linear (and bilinear) variation across the section, not its
    variation along x.
``fbar-<basis>``
    the projection of J^(1/3) onto S~(xi) + {y / h_l, z / w_l}: SPEC 3's basis in x
    for the section's mean, plus a linear variation across the section with
    coefficients constant along the element (not S~(xi) x {1, y, z}, which
    locks), integrated at (3 d + 1) x 4 x 4 points (Jbar^(1/3) is linear in y and
    z, so (Jbar - 1)^2 is of degree 6 there).

``fbar-linear`` and the richer bases see {1, x, y, z} and are stable in any mesh.
``sri`` and ``fbar-constant`` see {1, y, z} per element: a single element keeps
the dilatation b (x - l/2) as a zero-energy mode, which the nodal continuity of
two or more elements removes; they are refused for one element per layer.  At
small strains all of them give the same beam (docs/ancf.md "The quadratic
section").

**Warping and cubic sections** (54 and 78 coordinates, SPEC 12), derived the same way.
Both contain the quadratic section, so they represent its pure dilatations, and no
others: a dilatation without deviatoric strain is affine whatever the section, and
its displacement is quadratic.  The penalty must still see {1, x, y, z} (the free
element's spectrum says which rules do: tests/test_ancf_sections.py), and must not see
a moment that only an axial derivative carries.  Linearized, tr eps = u_x,x + u_y,y +
u_z,z; a monomial y^a z^b of it is balanced across the section if some section vector
contributes to it through u_y,y or u_z,z, and otherwise it is d/dx of the x component
of one vector, which the rule would tie to zero per element.

* The warping section's new vectors give tr eps the monomials y^2 z, y z^2 (through
  u_y,y and u_z,z), y^3, z^3 (through the other component) and y^3 z, y z^3 (axial
  only); nothing balances y^2, z^2 or y z.  Its dilatations across are, as the
  quadratic section's, of degree 1 (:func:`dilatation_degree`), and it keeps that
  section's rules: sri at 1 x 2 x 2, F-bar onto S~(xi) + {y, z} at 4 x 4 across.  Rules
  that see more lock or fail: 1 x 4 x 4 made the Table-1 tip (48 elements) 8.6 % stiff (it sees the
  unbalanced y^2 moment), 1 x 3 x 3 did not converge.  What 1 x 2 x 2 leaves free is
  the cubic transverse dilatation y^3 - h^2 y / 12 (and its twin in z), with deviatoric
  energy only: the tip converges to 0.28 % softer than the solid (docs/ancf.md "The
  warping section").  And 2 x 2 points see the y z moment, through which sri holds the
  y z warping of a flat section at the clamp's zero (tests/test_ancf_sections.py).
* The cubic section balances every monomial of degree 2 (y^2 through r_yyy, y z
  through r_yyz and r_yzz, z^2 through r_zzz): its dilatations vary quadratically
  across, degree 2.  sri gets 1 x 3 x 3 points (they see that variation; 1 x 2 x 2
  left y^2 - h^2 / 12 free and the tip 0.44 % soft at 48 elements), F-bar the space S~(xi) + {y, z,
  y^2, y z, z^2} at 7 x 7 points across (Jbar^(1/3) quadratic there, (Jbar - 1)^2 of
  degree 12).

On both, as on the quadratic section, sri and fbar-constant see the dilatation b (x -
l/2) only through two or more elements, and are refused for one.
"""
from __future__ import annotations

import numpy as np

from scene import SceneError

from .invariants import PointSet
from .shape import ELEMENTS, Element, LINEAR_SECTION
from .volumetric import FullPenalty, NoPenalty, PenaltyRule, ProjectedPenalty, ReducedPenalty

#: polynomial degree of each F-bar projection basis: the only map from names to degrees
FBAR_DEGREE = {"fbar-constant": 0, "fbar-linear": 1, "fbar-quadratic": 2, "fbar-cubic": 3}
#: the treatments of SPEC 3 (``scene.TREATMENTS``, the schema's choices, lists the same)
TREATMENTS = ("full", "sri") + tuple(FBAR_DEGREE)
#: axial points of the sri penalty rule on the sections richer than the linear one
SRI_AXIAL_POINTS = 1


def axial_basis(degree: int, xi, l):
    """S~ of SPEC section 3 at xi = x/l: (..., n_basis)."""
    xi = np.asarray(xi, float)
    if degree == 0:
        return np.ones(xi.shape + (1,))
    if degree == 1:
        return np.stack([1 - xi, xi], -1)
    if degree == 2:
        return np.stack([2 * xi**2 - 3 * xi + 1, 4 * xi - 4 * xi**2, 2 * xi**2 - xi], -1)
    if degree == 3:
        return np.stack([1 - 3 * xi**2 + 2 * xi**3, l * (xi - 2 * xi**2 + xi**3),
                         3 * xi**2 - 2 * xi**3, l * (-xi**2 + xi**3)], -1)
    raise ValueError(f"no F-bar basis of degree {degree}")


def dilatation_degree(element: Element) -> int:
    """The degree across the section of the dilatations the section represents: one less
    than its complete part (every y^a z^b up to that total degree is a section monomial):
    0 for the linear section, 1 for the quadratic and warping ones, 2 for the cubic one
    (module docstring)."""
    degree = 0
    while all(any(a == i and b == degree + 1 - i for _, a, b in element.section) for i in range(degree + 2)):
        degree += 1
    return degree - 1


def cross_monomials(degree: int, height, width):
    """(y / h)^a (z / w)^b for 1 <= a + b <= ``degree``, as a function of local points
    (p, 3) -> (p, m): the variation across the section of an F-bar projection space."""
    powers = [(a, total - a) for total in range(1, degree + 1) for a in range(total, -1, -1)]
    return lambda points: np.stack([(points[:, 1] / height) ** a * (points[:, 2] / width) ** b
                                    for a, b in powers], axis=-1)


def projection_basis(element: Element, degree: int, l, height, width):
    """The F-bar projection space of ``element`` as a function of local points (p, 3) ->
    (p, n_basis): S~(xi) on the linear section, S~(xi) + {y / h, z / w} on the quadratic and
    warping ones, S~(xi) + the monomials of degree 1 and 2 across on the cubic one (module
    docstring)."""
    across_degree = dilatation_degree(element)
    if across_degree == 0:
        return lambda points: axial_basis(degree, points[:, 0] / l, l)
    across = cross_monomials(across_degree, height, width)

    def basis(points):
        return np.concatenate([axial_basis(degree, points[:, 0] / l, l), across(points)], axis=-1)
    return basis


def penalty_rule(treatment: str, element: Element, l, height, width, line_points=0) -> PenaltyRule:
    """Where the penalty of sri or an F-bar treatment is evaluated (module docstring);
    ``line_points`` (``quadrature.penalty``) replaces the default number of axial points.
    Across the section: d + 1 Gauss points per direction for sri, which see the dilatations
    of degree d = :func:`dilatation_degree` across, and 3 d + 1 for F-bar, exact for
    (Jbar - 1)^2 when Jbar^(1/3) is of degree d there."""
    degree = FBAR_DEGREE.get(treatment)
    across = dilatation_degree(element)
    if across == 0:
        return PenaltyRule.centre_line(element, l, height * width,
                                       line_points or (5 if degree is None else 3 * degree + 1))
    if degree is None:
        return PenaltyRule.section_gauss(element, l, height, width, line_points or SRI_AXIAL_POINTS, across + 1)
    return PenaltyRule.section_gauss(element, l, height, width, line_points or 3 * degree + 1, 3 * across + 1)


def check_quadrature(treatment: str, axial: int) -> None:
    """An F-bar basis of degree d needs d + 1 axial points: with fewer its Gram matrix
    int_V S~^T S~ dV is singular.  Raises :class:`scene.SceneError` on ``quadrature.axial``."""
    degree = FBAR_DEGREE.get(treatment)
    if degree is not None and axial < degree + 1:
        raise SceneError("quadrature.axial", f"{treatment} needs at least {degree + 1} axial points")


def check_treatment(treatment: str, element: str, axial: int, elements: int) -> None:
    """The checks of a scene's treatment that need no model: the F-bar basis has enough
    axial points, and on the quadratic section sri and fbar-constant have at least two
    elements per layer (module docstring).  Raises :class:`scene.SceneError`."""
    check_quadrature(treatment, axial)
    if ELEMENTS[element].section_degree > 1 and treatment in ("sri", "fbar-constant") and elements < 2:
        raise SceneError("beam.elements", f"{treatment} on a {element} leaves a zero-energy mode (a "
                                          "dilatation varying along the element) in a single element: "
                                          "use at least 2 elements or fbar-linear")


def volumetric_treatment(treatment: str, penalty, volume: PointSet, volume_points, l, height, width,
                         element: Element = LINEAR_SECTION, line_points=0):
    """The object that adds the penalty U_p of ``treatment`` to the element sum (SPEC 3).

    ``volume`` holds the element's volume points (``volume_points`` (q, 3)) of a layer of
    ``height`` x ``width``; ``line_points`` is ``quadrature.penalty`` (0: the rule of
    :func:`penalty_rule`).  ``penalty`` None (St. Venant-Kirchhoff) allows ``full`` only.
    """
    if treatment not in TREATMENTS:
        raise ValueError(f"unknown locking treatment {treatment!r}; allowed: {', '.join(TREATMENTS)}")
    if penalty is None:
        if treatment != "full":
            raise ValueError(f"treatment {treatment!r} needs a penalty")
        return NoPenalty()
    if treatment == "full":
        return FullPenalty(penalty, volume)
    rule = penalty_rule(treatment, element, l, height, width, line_points)
    if treatment == "sri":
        return ReducedPenalty(penalty, rule)
    degree = FBAR_DEGREE[treatment]
    check_quadrature(treatment, np.unique(volume_points[:, 0]).size)    # distinct x = the axial points
    return ProjectedPenalty(penalty, projection_basis(element, degree, l, height, width), volume,
                            volume_points, rule)
