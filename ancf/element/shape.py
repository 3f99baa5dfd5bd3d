"""The ANCF beam elements: their nodal vectors and shape functions (SPEC sections 1 and 11).

Both elements have two nodes, A at x = 0 and B at x = l, and interpolate the
position of a material point at local coordinates (x along the element; y, z
across the section from its centre line) as

    r(x, y, z) = h1 r_A + h2 r_xA + h3 r_B + h4 r_xB + (1 - xi) c_A(y, z) + xi c_B(y, z)

with xi = x / l, the cubic Hermite functions of SPEC section 1

    h1 = 1 - 3 xi^2 + 2 xi^3      h2 = l (xi - 2 xi^2 + xi^3)
    h3 = 3 xi^2 - 2 xi^3          h4 = l (-xi^2 + xi^3)

and each node's *section field* c_i(y, z) = sum_k p_k(y, z) d_ki, a polynomial in
y and z whose coefficients are the node's section vectors.  The monomials are the
Taylor basis p_k = y^a z^b / (a! b!), so the vector of p_k is the derivative
d^(a+b) r / dy^a dz^b at the node's section centre:

* ``linear-section`` (SPEC 1, 24 coordinates): p = (y, z), vectors r_y, r_z.  The
  section moves as a plane; its transverse strains are constant over it.
* ``quadratic-section`` (SPEC 11, 42 coordinates): p = (y, z, y^2/2, y z, z^2/2),
  vectors r_y, r_z, r_yy, r_yz, r_zz: the complete quadratic, so the transverse
  strains vary linearly across the section (the Poisson effect of bending).
* ``warping-section`` (SPEC 12, 54 coordinates): the quadratic section plus
  y^3 z / 6 and y z^3 / 6 (vectors r_yyyz, r_yzzz), the lowest monomials odd in y and
  in z besides y z: the Saint-Venant warping of a doubly symmetric section, which the
  quadratic section cannot represent for a square (its twist is G I_p's).
* ``cubic-section`` (SPEC 12, 78 coordinates): the complete cubic (r_yyy, r_yyz,
  r_yzz, r_zzz for y^3/6, y^2 z/2, y z^2/2, z^3/6) and the two warping vectors: the
  shear strain can then vary quadratically over the height, as a bent beam's shear
  stress does.

For the linear section these are exactly SPEC 1's s1 ... s8 (s3 = l (eta - xi eta)
= (1 - xi) y, ...).  Each node carries [r, r_x, d_1, ..., d_m]: 2 + m *slots* of
3-vectors, and the element's coordinates are the slots of A then those of B, an
array E (2 (2 + m), 3); S = [s_1 I, ..., s_n I] is never formed, because every
operator acts on the three components alike: r = sum_k s_k E_k.  For the straight
reference (r_x, r_y, r_z the unit vectors, higher vectors zero) dr0/dx_local = I, so
the deformation gradient is F = E^T G with G_k = ds_k/d(x, y, z).  Rigid motions
are exact (a rotation turns every vector, a translation moves r only), and the
mass matrix int rho S^T S dV is constant.

:class:`Element` is the one description of an element type that the rest of the
solver reads (slots, reference vectors, shape functions, default section rule);
:data:`ELEMENTS` names them as ``beam.element`` does.
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from math import factorial

import numpy as np


@dataclass(frozen=True)
class Element:
    """An element type: its section monomials and the quadrature its energy needs.

    ``section`` lists the section vectors as (name, a, b): the vector multiplying
    y^a z^b / (a! b!).  ``cross_points`` is the default Gauss rule per transverse
    direction (the schema's default of ``quadrature.cross``).  For a section of degree
    d in y and in z (:attr:`cross_degree`) F is of degree d there and the St.
    Venant-Kirchhoff density of degree 4 d, which :attr:`exact_cross_points` = 2 d + 1
    points integrate exactly: the default for the linear (3) and quadratic (5) sections.
    The warping and cubic sections (d = 3) default to 5 rather than 7: exact to degree 9,
    which includes the tangent at the reference (degree 2 d = 6, so the small-strain
    stiffness and the free element's spectrum are exact), at half the points; what the
    cheaper rule leaves out is measured in docs/ancf.md "The warping section".
    ``smallest_cross`` is the fewest points across whose free, unloaded element has no
    zero-energy mode but the six rigid ones (:func:`ancf.element.quadrature.check_rule`):
    2 for the linear and quadratic sections, 3 for the warping and cubic ones (with 2 they
    keep 14 and 34 zero modes, measured by tests/test_long_runs.py).
    """

    name: str
    section: tuple
    cross_points: int
    smallest_cross: int = 2

    # ---- the slot layout -------------------------------------------------
    @property
    def node_vectors(self) -> tuple:
        """Names of a node's slots: r, r_x, then the section vectors."""
        return ("r", "r_x") + tuple(name for name, _, _ in self.section)

    @property
    def slots_per_node(self) -> int:
        return 2 + len(self.section)

    @property
    def slots(self) -> int:
        """Slots (3-vectors) of one element: both nodes'."""
        return 2 * self.slots_per_node

    @property
    def coordinates(self) -> int:
        """Coordinates of one element (24, 42, 54 or 78)."""
        return 3 * self.slots

    @property
    def exact_cross_points(self) -> int:
        """Gauss points per direction across that integrate the St. Venant-Kirchhoff
        density (degree 4 d in y and in z) exactly: 2 d + 1."""
        return 2 * self.cross_degree + 1

    @property
    def section_degree(self) -> int:
        """The total degree of the section field: 1, 2, 4 (y^3 z) and 4."""
        return max(a + b for _, a, b in self.section)

    @property
    def cross_degree(self) -> int:
        """The degree of the section field in y alone and in z alone (1, 2, 3, 3): what a
        tensor Gauss rule across the section sees."""
        return max(self.degree_in(1), self.degree_in(2))

    def degree_in(self, axis: int) -> int:
        """The section field's degree in y (``axis`` 1) or in z (2): along an interface
        across the height it is a polynomial of this degree in z."""
        return max(a if axis == 1 else b for _, a, b in self.section)

    def slot_index(self, name: str) -> int:
        """The place of a node vector (``"r_y"``, ...) among the node's slots."""
        return self.node_vectors.index(name)

    @cached_property
    def reference_node(self) -> np.ndarray:
        """(slots_per_node, 3): a node's vectors in the straight reference, r = 0 (the beam
        adds the node's position): r_x, r_y, r_z the unit vectors, higher vectors zero."""
        vectors = np.zeros((self.slots_per_node, 3))
        vectors[1, 0] = 1.0
        for k, (_, a, b) in enumerate(self.section):
            if a + b == 1:
                vectors[2 + k, 1 if a else 2] = 1.0
        return vectors

    # ---- shape functions -------------------------------------------------
    def section_polynomials(self, y, z, dy: int = 0, dz: int = 0) -> list:
        """d^(dy + dz) p_k / dy^dy dz^dz at (y, z), one array per section vector."""
        return [_taylor(y, a - dy) * _taylor(z, b - dz) if a >= dy and b >= dz else 0.0 * y
                for _, a, b in self.section]

    def shape_values(self, x, y, z, l) -> np.ndarray:
        """s_k at local points: arrays x, y, z (any common shape) -> (..., slots)."""
        xi, y, z = _local(x, y, z, l)
        p = self.section_polynomials(y, z)
        return np.stack([1 - 3 * xi**2 + 2 * xi**3, l * (xi - 2 * xi**2 + xi**3)]
                        + [(1 - xi) * pk for pk in p]
                        + [3 * xi**2 - 2 * xi**3, l * (-xi**2 + xi**3)]
                        + [xi * pk for pk in p], axis=-1)

    def shape_gradients(self, x, y, z, l) -> np.ndarray:
        """ds_k/d(x, y, z) at local points -> (..., slots, 3)."""
        xi, y, z = _local(x, y, z, l)
        zero = np.zeros_like(xi)
        p = self.section_polynomials(y, z)
        p_y, p_z = self.section_polynomials(y, z, dy=1), self.section_polynomials(y, z, dz=1)
        d_dx = ([(-6 * xi + 6 * xi**2) / l, 1 - 4 * xi + 3 * xi**2] + [-pk / l for pk in p]
                + [(6 * xi - 6 * xi**2) / l, -2 * xi + 3 * xi**2] + [pk / l for pk in p])
        d_dy = [zero, zero] + [(1 - xi) * pk for pk in p_y] + [zero, zero] + [xi * pk for pk in p_y]
        d_dz = [zero, zero] + [(1 - xi) * pk for pk in p_z] + [zero, zero] + [xi * pk for pk in p_z]
        return np.stack([np.stack(d_dx, -1), np.stack(d_dy, -1), np.stack(d_dz, -1)], axis=-1)

    def section_mean_values(self, x, l, height, width) -> np.ndarray:
        """(..., slots): the mean of each shape function over a section of ``height`` x
        ``width`` centred on the centre line, at local x: the mean of y^a z^b / (a! b!) is
        h^a w^b / (2^a (a + 1) 2^b (b + 1) a! b!) for even a and b, else 0 (the linear
        section's shape functions at (x, 0, 0))."""
        xi = np.asarray(x, float) / l
        means = [_centred_mean(height, a) * _centred_mean(width, b) / (factorial(a) * factorial(b))
                 for _, a, b in self.section]
        return np.stack([1 - 3 * xi**2 + 2 * xi**3, l * (xi - 2 * xi**2 + xi**3)]
                        + [(1 - xi) * m for m in means]
                        + [3 * xi**2 - 2 * xi**3, l * (-xi**2 + xi**3)]
                        + [xi * m for m in means], axis=-1)

    def section_derivative(self, x, y, z, l, dy: int = 0, dz: int = 0) -> np.ndarray:
        """d^(dy + dz) s_k / dy^dy dz^dz at local points (dy + dz >= 1) -> (..., slots): the
        transverse derivatives along a layer interface that the layer ties use."""
        xi, y, z = _local(x, y, z, l)
        zero = np.zeros_like(xi)
        p = self.section_polynomials(y, z, dy=dy, dz=dz)
        return np.stack([zero, zero] + [(1 - xi) * pk for pk in p] + [zero, zero] + [xi * pk for pk in p],
                        axis=-1)


def _local(x, y, z, l):
    xi = np.asarray(x, float) / l
    return np.broadcast_arrays(xi, np.asarray(y, float), np.asarray(z, float))


def _centred_mean(size: float, n: int) -> float:
    """The mean of t^n over [-size/2, size/2]."""
    return 0.0 if n % 2 else (size / 2) ** n / (n + 1)


def _taylor(t, n: int):
    """t^n / n!, without arithmetic where it is exact (n = 0, 1)."""
    if n == 0:
        return np.ones_like(t)
    if n == 1:
        return t
    return t**n / factorial(n)


LINEAR_SECTION = Element("linear-section", (("r_y", 1, 0), ("r_z", 0, 1)), cross_points=3)
QUADRATIC_SECTION = Element("quadratic-section", (("r_y", 1, 0), ("r_z", 0, 1), ("r_yy", 2, 0),
                                                   ("r_yz", 1, 1), ("r_zz", 0, 2)), cross_points=5)
WARPING_SECTION = Element("warping-section", QUADRATIC_SECTION.section + (("r_yyyz", 3, 1), ("r_yzzz", 1, 3)),
                          cross_points=5, smallest_cross=3)
CUBIC_SECTION = Element("cubic-section", QUADRATIC_SECTION.section + (("r_yyy", 3, 0), ("r_yyz", 2, 1),
                                                                       ("r_yzz", 1, 2), ("r_zzz", 0, 3))
                        + WARPING_SECTION.section[5:], cross_points=5, smallest_cross=3)
#: the element types by the names of ``beam.element`` (scene.ELEMENTS lists the same)
ELEMENTS = {element.name: element for element in (LINEAR_SECTION, QUADRATIC_SECTION, WARPING_SECTION,
                                                   CUBIC_SECTION)}


def deformation_gradient(E, G):
    """F_ij = sum_k E_ki G_kj for element coordinates ``E`` (n, slots, 3) and
    shape gradients ``G`` (q, slots, 3): returns (n, q, 3, 3), as one matrix product."""
    n, q, slots = E.shape[0], G.shape[0], G.shape[1]
    F = np.swapaxes(E, 1, 2).reshape(3 * n, slots) @ G.transpose(1, 0, 2).reshape(slots, 3 * q)
    # a contiguous copy: numpy's elementwise arithmetic on (n, q, 3, 3) views with permuted
    # strides is 20-30x slower than on contiguous arrays
    return np.ascontiguousarray(F.reshape(n, 3, q, 3).transpose(0, 2, 1, 3))
