"""The richer sections of SPEC 12: the warping section (54 coordinates) and the cubic one (78).

What each represents exactly (the Saint-Venant warping field, the complete cubic), the
constant mass matrix, the ties of layers of them, which treatments are stable on them
(the free element's spectrum) and which are refused, and how one layer twists against
Saint-Venant and bends against Euler-Bernoulli, with the bounds measured on this code
(docs/ancf.md "The warping section").  The finite-difference tangents of every material
x treatment on both are in tests/test_ancf_derivatives.py, the kernel paths in
tests/test_ancf_kernels.py, rigid motions in tests/test_ancf_element.py.
"""
from math import factorial

import numpy as np
import pytest

import scene
from ancf.element.shape import (CUBIC_SECTION, ELEMENTS, QUADRATIC_SECTION,
                                WARPING_SECTION)
from ancf.element.treatments import dilatation_degree
from ancf.model.beam import LayeredBeam
from ancf.model.constraints import Constraints, NullSpace, layer_ties
from ancf.model.inertia import mass_matrix
from ancf.model.points import deformation_gradient_at, position
from ancf.run import run_scene

from ancf_helpers import free_spectrum, scene as study_scene, small_load, torsion_constant

RICHER = {"warping-section": WARPING_SECTION, "cubic-section": CUBIC_SECTION}


def test_the_schema_and_the_elements_agree():
    assert tuple(ELEMENTS) == scene.ELEMENTS
    for name, element in ELEMENTS.items():
        assert scene.ELEMENT_CROSS_POINTS[name] == element.cross_points
        # the default rule is exact for the tangent at the reference (degree 2 d across) ...
        assert 2 * element.cross_points - 1 >= 2 * element.cross_degree
    # ... and for the St. Venant-Kirchhoff density (degree 4 d) on the linear and quadratic sections
    assert [e.exact_cross_points for e in ELEMENTS.values()] == [3, 5, 7, 7]
    assert [e.cross_points for e in ELEMENTS.values()] == [3, 5, 5, 5]
    assert [e.coordinates for e in ELEMENTS.values()] == [24, 42, 54, 78]
    assert [dilatation_degree(e) for e in ELEMENTS.values()] == [0, 1, 1, 2]
    assert WARPING_SECTION.node_vectors == QUADRATIC_SECTION.node_vectors + ("r_yyyz", "r_yzzz")
    assert CUBIC_SECTION.node_vectors == QUADRATIC_SECTION.node_vectors + ("r_yyy", "r_yyz", "r_yzz", "r_zzz",
                                                                           "r_yyyz", "r_yzzz")
    assert study_scene("cantilever", "beam.element=warping-section")["quadrature"]["cross"] == 5


def constant_section_field(beam, field):
    """Node vectors of u(x, y, z) = sum c_ab y^a z^b (``field``: {(a, b): 3-vector}) at every
    node: the Taylor coefficient of y^a z^b / (a! b!) is a! b! c_ab."""
    u = np.zeros((beam.n_nodes, beam.slots_per_node, 3))
    for k, (_, a, b) in enumerate(beam.element.section):
        u[:, 2 + k] = factorial(a) * factorial(b) * np.asarray(field.get((a, b), np.zeros(3)))
    return u.ravel()


def test_the_warping_section_represents_saint_venant_warping_exactly():
    """u = theta' (psi(y, z), -x z, x y) with psi = a y z + b y^3 z + c y z^3: uniform torsion
    at the rate theta' = 0.01 with the warping the Ritz estimate of SPEC 12 uses -- at every
    material point, not just at the nodes (the quadratic section has only a y z)."""
    beam = LayeredBeam(0.5, 0.04, 0.03, elements=3, element=WARPING_SECTION)
    rate, a, b, c = 0.01, -0.3, 40.0, -25.0
    X = np.linspace(0.0, beam.length, beam.n_nodes)
    u = constant_section_field(beam, {(1, 1): [rate * a, 0, 0], (3, 1): [rate * b, 0, 0],
                                      (1, 3): [rate * c, 0, 0]}).reshape(beam.n_nodes, -1, 3)
    u[:, 2] += rate * X[:, None] * np.array([0, 0, 1.0])             # r_y turns: dz/dy = theta' x
    u[:, 3] -= rate * X[:, None] * np.array([0, 1.0, 0])             # r_z turns: dy/dz = -theta' x
    e = beam.reference_slots().ravel() + u.ravel()
    rng = np.random.default_rng(3)
    for x, y, z in rng.uniform([0, -0.02, -0.015], [0.5, 0.02, 0.015], (20, 3)):
        psi = a * y * z + b * y**3 * z + c * y * z**3
        exact = np.array([x, y, z]) + rate * np.array([psi, -x * z, x * y])
        assert np.allclose(position(beam, e, [x, y, z]), exact, rtol=0, atol=1e-15)
    quadratic = LayeredBeam(0.5, 0.04, 0.03, elements=3, element=QUADRATIC_SECTION)
    assert quadratic.slots_per_node == WARPING_SECTION.slots_per_node - 2


def test_the_cubic_section_represents_a_complete_cubic_field_exactly():
    """Every monomial of degree <= 3 in y and z, in every component, constant along x: the
    deformation gradient is the field's own at every point."""
    beam = LayeredBeam(0.5, 0.04, 0.03, elements=2, element=CUBIC_SECTION)
    rng = np.random.default_rng(4)
    powers = [(a, n - a) for n in range(1, 4) for a in range(n, -1, -1)]
    coefficients = {p: rng.uniform(-1, 1, 3) * 0.05**(1 - sum(p)) * 0.01 for p in powers}
    e = beam.reference_slots().ravel() + constant_section_field(beam, coefficients)
    for x, y, z in rng.uniform([0, -0.02, -0.015], [0.5, 0.02, 0.015], (10, 3)):
        grad = np.eye(3)
        for (a, b), c in coefficients.items():
            grad[:, 1] += c * (a * y**(a - 1) * z**b if a else 0.0)
            grad[:, 2] += c * (b * y**a * z**(b - 1) if b else 0.0)
        assert np.allclose(deformation_gradient_at(beam, e, [x, y, z]), grad, rtol=0, atol=1e-14)


@pytest.mark.parametrize("element", RICHER.values(), ids=list(RICHER))
def test_the_mass_matrix_integrates_the_warping_field_exactly(element):
    """int rho (y^3 z / 6)^2 dV = rho L (h^7 / 448) (w^3 / 12) / 36 through r_yyyz = e_x."""
    beam = LayeredBeam(0.5, 0.04, 0.03, elements=3, element=element)
    rho, h, w = 1000.0, 0.04, 0.03
    field = np.zeros((beam.n_nodes, beam.slots_per_node, 3))
    field[:, element.slot_index("r_yyyz"), 0] = 1.0
    M = mass_matrix(beam, rho)
    assert field.ravel() @ M @ field.ravel() == pytest.approx(rho * 0.5 * h**7 / 448 * w**3 / 12 / 36, rel=1e-12)


@pytest.mark.parametrize("continuity", ["surface", "surface-shear"])
@pytest.mark.parametrize("element", RICHER.values(), ids=list(RICHER))
def test_surface_ties_close_the_interface_of_richer_layers_at_every_z(element, continuity):
    """Along an interface across the height the field is a cubic in z: the ties take every
    derivative up to the third (a fourth would be a zero row, a singular constraint)."""
    beam = LayeredBeam(0.6, 0.04, 0.03, elements=2, layers_y=2, element=element)
    c = Constraints()
    layer_ties(c, beam, continuity)
    ns = NullSpace(c, beam.n_slots, beam.reference_slots())
    X = (beam.reference_slots().ravel() + ns.expand(0.1 * np.random.default_rng(0).standard_normal(ns.n_free)))
    free = (0, 1, 2) if continuity == "surface" else (0, 1)
    for j, x in ((0, 0.0), (0, beam.element_length), (1, beam.element_length)):
        for z in np.linspace(-0.015, 0.015, 5):
            lo_slots, lo_w = beam.local_operator(j, (x, beam.layer_height / 2, z))
            up_slots, up_w = beam.local_operator(beam.elements + j, (x, -beam.layer_height / 2, z))
            gap = lo_w @ X.reshape(-1, 3)[lo_slots] - up_w @ X.reshape(-1, 3)[up_slots]
            assert np.abs(gap[list(free)]).max() < 1e-13


@pytest.mark.parametrize("treatment", scene.TREATMENTS)
@pytest.mark.parametrize("element", list(RICHER))
def test_a_free_beam_of_two_elements_has_six_rigid_modes_and_no_other_zero_energy_mode(element, treatment):
    """Measured: rigid modes below 1e-16 of the highest, the first flexible one 3e-9 or more."""
    values = free_spectrum(element, treatment, 2)
    assert np.all(np.abs(values[:6]) < 1e-13) and values[6] > 1e-10, values


@pytest.mark.parametrize("treatment", ["sri", "fbar-constant"])
@pytest.mark.parametrize("element", list(RICHER))
def test_one_element_keeps_the_axial_dilatation_mode_and_is_refused(element, treatment):
    """The dilatation b (x - l/2) that the quadratic section has is in every richer section too;
    sri and fbar-constant see only its element mean."""
    values = free_spectrum(element, treatment, 1)
    assert np.all(np.abs(values[:7]) < 1e-13) and values[7] > 1e-10, values
    assert free_spectrum(element, "fbar-linear", 1)[6] > 1e-10
    with pytest.raises(scene.SceneError, match=f"beam.elements: {treatment} on a {element} .* single element"):
        run_scene(study_scene("cantilever", f"beam.element={element}", f"locking.treatment={treatment}",
                              "beam.elements=1"))


# -- small loads against Saint-Venant and beam theory (measured bounds) -----------------

G, K = 2e6, 1e9
E = 9 * K * G / (3 * K + G)


def twist_ratio(element, treatment, h, w, elements):
    """Tip twist under a couple over Saint-Venant's, G J_t theta' = M_x, from the chord of the end face."""
    L = 1.0 if h == w else 0.35
    M = 0.01 * G * torsion_constant(max(h, w), min(h, w)) / L
    result = small_load(element, treatment, [f"end_load.moment=[{M}, 0, 0]"], L=L, h=h, w=w, elements=elements)
    chord = np.subtract(result["probes"]["zp"], result["probes"]["zm"])
    return -np.arctan2(chord[1], w + chord[2]) / 0.01


@pytest.mark.parametrize("h,w,elements", [(0.04, 0.04, 48), (0.005, 0.007, 30)])
def test_the_warping_section_twists_as_saint_venant(h, w, elements):
    """Measured with fbar-linear: 0.9976 of Saint-Venant on the square (the quadratic section:
    0.8434, G I_p's), 0.9951 on the 5 x 7 mm strip; the solid's finest meshes give 0.9984
    and 0.9985 (results/out_of_plane/torsion.md).  The restrained warping at the clamp
    stiffens the square by the 0.24 % that remains."""
    assert 0.994 < twist_ratio("warping-section", "fbar-linear", h, w, elements) < 1.0


def test_sri_holds_the_y_z_warping_of_a_strip():
    """sri's 1 x 2 x 2 rule sees the y z moment of the dilatation, whose axial part is
    c'(x) y z for the warping u_x = c(x) y z: penalizing c' per element keeps c at the clamp's
    zero.  The square does not warp by y z (its warping is odd under y <-> z), so there sri
    equals fbar-linear; the strip loses its y z warping and twists 1.3 % short (measured
    0.9870, fbar-linear 0.9951; docs/ancf.md "The warping section").  The cubic section
    balances that dilatation with its own y^2 z / 2 r_yyz, and sri twists the strip as
    fbar-linear does (0.9949 both)."""
    assert twist_ratio("warping-section", "sri", 0.04, 0.04, 48) == pytest.approx(
        twist_ratio("warping-section", "fbar-linear", 0.04, 0.04, 48), rel=1e-4)
    strip_sri = twist_ratio("warping-section", "sri", 0.005, 0.007, 30)
    assert 0.98 < strip_sri < twist_ratio("warping-section", "fbar-linear", 0.005, 0.007, 30) - 0.005
    assert twist_ratio("cubic-section", "sri", 0.005, 0.007, 30) == pytest.approx(
        twist_ratio("cubic-section", "fbar-linear", 0.005, 0.007, 30), abs=1e-3)


@pytest.mark.parametrize("element", list(RICHER))
def test_one_layer_bends_as_euler_bernoulli_in_and_out_of_the_plane(element):
    """Measured with fbar-linear: 0.9890 (warping) and 0.9896 (cubic) of Euler-Bernoulli in
    both planes (L/h = 25, 48 elements; the quadratic section 0.9886): the richer terms add
    little to small bending."""
    I = 0.04**4 / 12
    F = 0.01 * 3 * E * I
    inplane = small_load(element, "fbar-linear", [f"end_load.force=[0, {-F}, 0]"])["tip_displacement"][1]
    lateral = small_load(element, "fbar-linear", [f"end_load.force=[0, 0, {F}]"])["tip_displacement"][2]
    for ratio in (-inplane / 0.01, lateral / 0.01):
        assert 0.985 < ratio < 0.995


@pytest.mark.parametrize("element", list(RICHER))
def test_the_default_section_rule_is_the_exact_one_to_a_millionth_on_the_table_1_tip(element):
    """The 5-point rule across (the default) against the exact 7-point one, 24 elements,
    sri: measured 2e-7 (warping) and 2e-8 (cubic) relative (docs/ancf.md "The warping section")."""
    tips = [np.array(run_scene(study_scene("cantilever", f"beam.element={element}", "locking.treatment=sri",
                                           "beam.elements=24", f"quadrature.cross={n}"))["tip_displacement"])
            for n in (5, 7)]
    assert np.linalg.norm(tips[0] - tips[1]) < 1e-5 * np.linalg.norm(tips[1])


@pytest.mark.parametrize("element", list(RICHER))
def test_both_integrators_carry_the_richer_sections(element):
    """The pendulum's first 0.25 s (SPEC 6 scene 1) with fbar-linear: Radau IIA and
    generalized-alpha at their defaults agree on the tip to 0.7 % (measured 0.63 % and 0.65 %,
    generalized-alpha's own error at its step), and the swing stays in its plane."""
    tips = []
    for integrator in ("radau", "generalized-alpha"):
        result = run_scene(study_scene("pendulum", f"beam.element={element}", "locking.treatment=fbar-linear",
                                       "analysis.end_time=0.25", f"analysis.integrator={integrator}"))
        assert result["converged"], result["message"]
        tips.append(np.array(result["time_series"]["tip_displacement"][-1]))
    assert np.linalg.norm(tips[0] - tips[1]) < 7e-3 * np.linalg.norm(tips[0])
    assert max(abs(tips[0][2]), abs(tips[1][2])) < 1e-8
