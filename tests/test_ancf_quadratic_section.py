"""The 42-coordinate element with a quadratic section (SPEC section 11).

What the element represents exactly (patch tests), what its treatments penalize (the
zero-energy modes the 24-coordinate rules would leave), and how one layer of it bends
and twists at small loads against beam theory and Saint-Venant, with the bounds
measured on this code (docs/ancf.md "The quadratic section").
"""
import numpy as np
import pytest

import scene
from ancf.element.invariants import Kinematics, PointSet
from ancf.element.materials import Penalty
from ancf.element.quadrature import box_rule
from ancf.element.shape import ELEMENTS, LINEAR_SECTION, QUADRATIC_SECTION
from ancf.element.treatments import PenaltyRule, axial_basis
from ancf.element.volumetric import ProjectedPenalty, ReducedPenalty
from ancf.model.beam import LayeredBeam
from ancf.model.inertia import mass_matrix
from ancf.model.points import deformation_gradient_at, position
from ancf.run import run_scene

from ancf_helpers import (elastic, free_spectrum, homogeneous_displacement, scene as study_scene, small_load,
                          torsion_constant)

BEAM = LayeredBeam(0.5, 0.04, 0.03, elements=3, element=QUADRATIC_SECTION)


def test_the_quadratic_section_is_spec_section_11():
    assert (LINEAR_SECTION.coordinates, QUADRATIC_SECTION.coordinates) == (24, 42)
    assert QUADRATIC_SECTION.node_vectors == ("r", "r_x", "r_y", "r_z", "r_yy", "r_yz", "r_zz")
    cantilever = study_scene("cantilever", "beam.element=quadratic-section")
    assert cantilever["quadrature"]["cross"] == 5
    assert study_scene("cantilever", "beam.element=quadratic-section", "quadrature.cross=4")["quadrature"]["cross"] == 4


def test_the_linear_section_is_spec_section_1():
    """s1 ... s8 of SPEC 1 at random points, written out."""
    rng = np.random.default_rng(1)
    l = 0.3
    x, y, z = rng.uniform(0, l, 10), rng.uniform(-0.02, 0.02, 10), rng.uniform(-0.01, 0.01, 10)
    xi, eta, zeta = x / l, y / l, z / l
    spec = np.stack([1 - 3 * xi**2 + 2 * xi**3, l * (xi - 2 * xi**2 + xi**3), l * (eta - xi * eta),
                     l * (zeta - xi * zeta), 3 * xi**2 - 2 * xi**3, l * (-xi**2 + xi**3), l * xi * eta,
                     l * xi * zeta], -1)
    assert np.allclose(LINEAR_SECTION.shape_values(x, y, z, l), spec, rtol=0, atol=1e-15)


def dilatation_mode(beam, amplitude=1.0):
    """u = a (X Y, (Y^2 - Z^2 - X^2) / 2, Y Z) on a one-layer beam (centre line Y = Z = 0):
    strain a Y I, a pure dilatation varying across the section, zero on the centre line.
    Its node vectors: r = (0, -X^2/2, 0), r_x = (0, -X, 0), r_y = (X, 0, 0), r_z = 0,
    r_yy = (0, 1, 0), r_yz = (0, 0, 1), r_zz = (0, -1, 0), times a."""
    X = np.linspace(0.0, beam.length, beam.n_nodes)
    u = np.zeros((beam.n_nodes, beam.slots_per_node, 3))
    u[:, 0, 1], u[:, 1, 1], u[:, 2, 0] = -X**2 / 2, -X, X
    u[:, 4, 1], u[:, 5, 2], u[:, 6, 1] = 1.0, 1.0, -1.0
    return amplitude * u.ravel()


def test_a_dilatation_varying_across_the_section_is_represented_exactly():
    """The patch test of the quadratic section: F = I + a [[Y, X, 0], [-X, Y, -Z], [0, Z, Y]]
    at every material point (the 24-coordinate element cannot: its transverse strains are
    constant across the section)."""
    a = 0.01
    e = BEAM.reference_slots().ravel() + dilatation_mode(BEAM, a)
    rng = np.random.default_rng(2)
    for X, Y, Z in rng.uniform([0, -0.02, -0.015], [0.5, 0.02, 0.015], (20, 3)):
        exact = np.eye(3) + a * np.array([[Y, X, 0], [-X, Y, -Z], [0, Z, Y]])
        assert np.allclose(deformation_gradient_at(BEAM, e, [X, Y, Z]), exact, rtol=0, atol=1e-15)
        u = a * np.array([X * Y, (Y**2 - Z**2 - X**2) / 2, Y * Z])
        assert np.allclose(position(BEAM, e, [X, Y, Z]), np.array([X, Y, Z]) + u, rtol=0, atol=1e-15)


@pytest.mark.parametrize("element", ELEMENTS.values(), ids=list(ELEMENTS))
def test_a_homogeneous_deformation_is_represented_exactly(element):
    beam = LayeredBeam(0.5, 0.04, 0.03, elements=2, layers_y=2, element=element)
    F = np.array([[1.2, 0.1, -0.05], [0.03, 0.9, 0.02], [-0.04, 0.06, 1.1]])
    e = beam.reference_slots().ravel() + homogeneous_displacement(beam, F)
    for point in ([0.1, 0.015, -0.01], [0.37, -0.004, 0.012], [0.5, 0.02, 0.0]):
        assert np.allclose(deformation_gradient_at(beam, e, point), F, rtol=0, atol=1e-14)


def test_the_mass_matrix_integrates_the_quadratic_fields_exactly():
    """int rho Y^4 dV = m h^4 / 80 and int rho Y^2 Z^2 dV = m h^2 w^2 / 144, through the
    fields Y^2/2 e_y (r_yy = e_y) and Y Z e_z (r_yz = e_z)."""
    rho = 1000.0
    M = mass_matrix(BEAM, rho)
    m, h, w = rho * 0.5 * 0.04 * 0.03, 0.04, 0.03
    quadratic = np.zeros((BEAM.n_nodes, BEAM.slots_per_node, 3))
    quadratic[:, 4, 1] = 1.0                                   # u = Y^2/2 e_y
    mixed = np.zeros_like(quadratic)
    mixed[:, 5, 2] = 1.0                                       # u = Y Z e_z
    assert quadratic.ravel() @ M @ quadratic.ravel() == pytest.approx(m * h**4 / 80 / 4, rel=1e-13)
    assert mixed.ravel() @ M @ mixed.ravel() == pytest.approx(m * h**2 * w**2 / 144, rel=1e-13)


def literal_rules(beam):
    """SPEC 3's rules as written, on the quadratic section: sri on the centre line and the
    constant F-bar basis in x only."""
    energy = elastic(beam, "NH", "full", k=1e9)
    l, h, w = beam.element_length, beam.layer_height, beam.layer_width
    volume_points, _ = box_rule(5, 5, l, h, w)
    return {"sri on the centre line": ReducedPenalty(Penalty(1e9), PenaltyRule.centre_line(beam.element, l, h * w, 5)),
            "fbar-constant in x only": ProjectedPenalty(Penalty(1e9), lambda p: axial_basis(0, p[:, 0] / l, l),
                                                        energy.volume, volume_points,
                                                        PenaltyRule.centre_line(beam.element, l, h * w, 1))}


def mode_penalty(a, beam=BEAM):
    """int k/2 (J - 1)^2 dV of the dilatation mode to first order: J - 1 = 3 a Y."""
    return 0.5 * 1e9 * 9 * a**2 * beam.height**2 / 12 * beam.length * beam.height * beam.width


@pytest.mark.parametrize("treatment", scene.TREATMENTS)
def test_every_treatment_penalizes_the_dilatation_mode(treatment):
    """Its penalty sees the mode (the deviatoric part does not: strain a Y I): full, the
    reduced 1 x 2 x 2 rule and every projection onto S~ + {y, z} give its volume penalty."""
    U = elastic(BEAM, "NH", treatment, k=1e9).energy(dilatation_mode(BEAM, 1e-5))
    assert U == pytest.approx(mode_penalty(1e-5), rel=2e-2)


@pytest.mark.parametrize("rule", ["sri on the centre line", "fbar-constant in x only"])
def test_spec_3_as_written_leaves_the_dilatation_mode_without_energy(rule):
    energy = elastic(BEAM, "NH", "full", k=1e9)
    energy.volumetric = literal_rules(BEAM)[rule]
    energy.volume_energies = energy.volume_energies[:1]
    assert abs(energy.energy(dilatation_mode(BEAM, 1e-5))) < 1e-6 * mode_penalty(1e-5)


@pytest.mark.parametrize("treatment", scene.TREATMENTS)
def test_a_free_beam_of_two_elements_has_six_rigid_modes_and_no_other_zero_energy_mode(treatment):
    values = free_spectrum("quadratic-section", treatment, 2)
    assert np.all(np.abs(values[:6]) < 1e-13) and values[6] > 1e-10, values


@pytest.mark.parametrize("treatment", ["sri", "fbar-constant"])
def test_one_element_keeps_the_axial_dilatation_mode_and_is_refused(treatment):
    values = free_spectrum("quadratic-section", treatment, 1)
    assert np.all(np.abs(values[:7]) < 1e-13) and values[7] > 1e-10, values
    assert free_spectrum("quadratic-section", "fbar-linear", 1)[6] > 1e-10
    with pytest.raises(scene.SceneError, match="beam.elements: .* single element"):
        run_scene(study_scene("cantilever", "beam.element=quadratic-section", f"locking.treatment={treatment}",
                              "beam.elements=1"))


@pytest.mark.parametrize("element", [LINEAR_SECTION, QUADRATIC_SECTION])
def test_sri_reports_the_pressure_of_the_field_its_rule_penalizes(element):
    """The pressure of sri (SPEC 10) is k (J* - 1) with J* the field the reduced rule sees:
    J(x, 0, 0) on the linear section; on the quadratic section the J of the element's
    1 x 2 x 2 mid-section points, the same at every x of the element -- not the local J,
    which that rule leaves free away from the mid-section (docs/ancf.md)."""
    beam = LayeredBeam(0.5, 0.04, 0.03, elements=3, element=element)
    energy = elastic(beam, "NH", "sri", k=1e9)
    rng = np.random.default_rng(7)
    U = 1e-2 * rng.standard_normal((beam.n_elements, element.coordinates // 3, 3))
    l = beam.element_length
    X = np.array([0.0, 0.2, 0.5, 0.9, 1.0]) * l
    y, z = 0.013, -0.009
    local = np.stack([X, np.full(5, y), np.full(5, z)], axis=1)
    pressure = energy.volumetric.pressure_at(U, local, None)
    rule = energy.volumetric.rule
    if element is LINEAR_SECTION:
        on_line = np.stack([X, np.zeros(5), np.zeros(5)], axis=1)
        J_line = jacobian_at_points(beam, U, on_line)
        assert np.allclose(pressure, 1e9 * (J_line - 1), rtol=1e-9, atol=1e-6)
        return
    assert rule.points.shape == (4, 3) and np.allclose(rule.points[:, 0], l / 2)
    assert np.allclose(pressure, pressure[:, :1], rtol=1e-12, atol=0)       # constant along x
    at_mid = np.array([[l / 2, y, z]])
    J_corners = jacobian_at_points(beam, U, rule.points)        # (n, 4)
    weights = rule.section_interpolation(np.array([y]), np.array([z]))      # (1, 4)
    assert np.allclose(pressure[:, 0], 1e9 * (J_corners @ weights[0] - 1), rtol=1e-9)
    # the local J at the element ends is not what the rule controls
    assert not np.allclose(jacobian_at_points(beam, U, local[[0]])[:, 0],
                           jacobian_at_points(beam, U, at_mid)[:, 0], rtol=1e-3)


def jacobian_at_points(beam, U, local):
    """det F at the local points (q, 3) of every element of displacements U: (n, q)."""
    points = PointSet.at(np.asarray(local, float), np.ones(len(local)), beam.element_length, beam.element)
    return Kinematics(U, points, need_I2=False, only_J=True).J


# -- small loads against beam theory (measured bounds) ---------------------------------

G, K = 2e6, 1e9
E = 9 * K * G / (3 * K + G)


@pytest.mark.parametrize("treatment", ["sri", "fbar-constant", "fbar-linear", "fbar-cubic"])
def test_one_layer_bends_as_euler_bernoulli_in_and_out_of_the_plane(treatment):
    """Measured: 0.9886 of Euler-Bernoulli in both planes of the square section (L/h = 25,
    48 elements; the clamp holds the section's Poisson contraction, and the gap closes
    at first order in the element length), where one layer of the 24-coordinate element
    gives 2.248 in both."""
    L, h = 1.0, 0.04
    I = h**4 / 12
    F = 0.01 * L * 3 * E * I / L**3                             # a tip deflection of 0.01 L
    inplane = small_load("quadratic-section", treatment, [f"end_load.force=[0, {-F}, 0]"])["tip_displacement"][1]
    lateral = small_load("quadratic-section", treatment, [f"end_load.force=[0, 0, {F}]"])["tip_displacement"][2]
    for ratio in (-inplane / (0.01 * L), lateral / (0.01 * L)):
        assert 0.985 < ratio < 0.995


def test_full_integration_locks_the_quadratic_section():
    ratios = []
    for elements in (10, 20, 40):
        F = 0.01 * 3 * E * 0.04**4 / 12
        ratios.append(-small_load("quadratic-section", "full", [f"end_load.force=[0, {-F}, 0]"], elements=elements)
                      ["tip_displacement"][1] / 0.01)
    assert ratios[0] < 0.4 and ratios[1] < 0.6 and ratios[2] < 0.8 and ratios[0] < ratios[1] < ratios[2]


@pytest.mark.parametrize("h,w,elements,expected", [(0.04, 0.04, 48, (0.840, 0.846)),      # no warping
                                                   (0.005, 0.007, 30, (0.836, 0.850))])   # the y z warping
def test_torsion_against_saint_venant(h, w, elements, expected):
    """The quadratic section can warp by u_x = c theta' y z only.  A square's warping is
    odd under y <-> z, so it cannot warp at all: the twist is G I_p's, J_t / I_p = 0.8434
    of Saint-Venant's, as for one 24-coordinate layer.  For the 5 x 7 mm strip the best c
    gives the stiffness 4 I_z I_y / I_p: J_t / that = 0.8467 of Saint-Venant's (the
    24-coordinate layer: 0.7577)."""
    L = 1.0 if h == w else 0.35
    GJ = G * torsion_constant(max(h, w), min(h, w))
    M = 0.01 * GJ / L
    for treatment in ("sri", "fbar-linear"):
        result = small_load("quadratic-section", treatment, [f"end_load.moment=[{M}, 0, 0]"], L=L, h=h, w=w, elements=elements)
        chord = np.subtract(result["probes"]["zp"], result["probes"]["zm"])
        twist = -np.arctan2(chord[1], w)
        assert expected[0] < twist / 0.01 < expected[1], twist / 0.01
    Iz, Iy = w * h**3 / 12, h * w**3 / 12
    assert torsion_constant(max(h, w), min(h, w)) / (4 * Iz * Iy / (Iz + Iy)) == pytest.approx(0.8434 if h == w else 0.8467,
                                                                                 abs=1e-4)
