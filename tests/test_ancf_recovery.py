"""The recovered stress of the ANCF beam (``stress-recovered``, ancf/model/recovery.py).

Against closed forms in the linear range: Jourawski's width-averaged shear
stress 3 V / (2 A) (1 - 4 y^2 / h^2) of an end-loaded cantilever, Saint-
Venant's distribution of it across the width (Timoshenko & Goodier's table),
and the pressure of a bent beam, a third of its fibre stress M y / I.  Then
what a recovery must not do: depend on the frame, change the element's own
outputs, be two-valued where the element's stress is, or be offered where it
cannot be computed.
"""
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from ancf.element.quadrature import gauss_legendre
from ancf.model.recovery import (CentreSection, antiderivative_weights, derivative_weights, flexure, patch,
                                   recovered_stresses, value_weights)
from ancf.model import build_model
from ancf.run import check_scene, run_scene
from reference_fem.scene_checks import check_scene as check_solid_scene
from scene import SceneError

from ancf_helpers import scene
from test_ancf_stress import _comparable

FORCE = 1e-3                  # N at the tip of the 1 m x 40 x 40 mm NH cantilever: the linear range
HEIGHT = WIDTH = 0.04
I = WIDTH * HEIGHT**3 / 12
STATION = 0.3                 # inside an element of a 16-element beam


def line(n, name, x, z, quantity, points=9, side=""):
    keys = [f"lines.{n}.name={name}", f"lines.{n}.start=[{x}, {-HEIGHT / 2}, {z}]",
            f"lines.{n}.end=[{x}, {HEIGHT / 2}, {z}]", f"lines.{n}.quantity={quantity}", f"lines.{n}.points={points}"]
    return keys + ([f"lines.{n}.side={side}"] if side else [])


def end_loaded(element, treatment, elements, *lines):
    return run_scene(scene("cantilever", "gravity.enabled=false", f"end_load.force=[0, {-FORCE}, 0]",
                           f"beam.element={element}", f"locking.treatment={treatment}", f"beam.elements={elements}",
                           *lines))


def section_components(values, result, reference_line):
    """sigma_nn, sigma_nt and tr / 3 of tensors on the deformed section whose normal is the
    chord normal of the displacement line ``reference_line`` (as studies/reports/stresses.py)."""
    u = np.asarray(result["lines"][reference_line]["values"], float)
    t = (u[-1] - u[0]) + [0.0, HEIGHT, 0.0]
    t /= np.linalg.norm(t)
    n = np.array([t[1], -t[0], 0.0])
    sigma = np.asarray(values, float)
    return sigma @ n @ n, sigma @ n @ t, np.trace(sigma, axis1=-2, axis2=-1) / 3


# -- the pieces -----------------------------------------------------------------------------------

def test_the_interpolation_weights_are_exact_for_polynomials():
    nodes, _ = gauss_legendre(5, 0.2, 1.4)
    p = np.polynomial.Polynomial([0.3, -1.0, 2.0, 0.5, -0.7])
    for x in (0.2, 0.77, 1.4, 1.9):              # inside, at the ends and beyond
        assert derivative_weights(nodes, 0.2, 1.4, x) @ p(nodes) == pytest.approx(p.deriv()(x), rel=1e-12)
        assert value_weights(nodes, 0.2, 1.4, x) @ p(nodes) == pytest.approx(p(x), rel=1e-12)
    upper = np.array([0.2, 0.9, 1.4])
    integral = p.integ(lbnd=0.2)
    assert antiderivative_weights(nodes, 0.2, 1.4, upper) @ p(nodes) == pytest.approx(integral(upper), abs=1e-13)


@pytest.mark.parametrize("width_over_height,centre,edge", [(0.5, 0.983, 1.033), (1.0, 0.940, 1.126),
                                                            (2.0, 0.856, 1.396), (4.0, 0.805, 1.988)])
def test_the_width_distribution_is_saint_venants(width_over_height, centre, edge):
    """Timoshenko & Goodier, Theory of Elasticity, section 124 (nu = 0.25): the shear stress at
    mid-height, at the centre and at the edges of the width, over Jourawski's 3 V / (2 A)."""
    c, b, nu = 0.5, width_over_height / 2, 0.25
    jourawski = c**2 / 2                                              # V / (2 I) c^2 with V / I = 1
    along, _ = flexure(0.0, np.array([0.0, b]), c, b, nu)
    assert 1.0 + along / jourawski == pytest.approx([centre, edge], abs=1.5e-3)


def test_the_width_distribution_leaves_the_faces_free_and_the_mean_to_equilibrium():
    c, b, nu = 0.02, 0.03, 0.499
    y, z = np.linspace(-c, c, 7), np.linspace(-b, b, 9)
    along_faces, _ = flexure(np.array([-c, c])[:, None], z[None, :], c, b, nu)
    _, across_sides = flexure(y[:, None], np.array([-b, b])[None, :], c, b, nu)
    assert np.abs(along_faces).max() < 2e-3 * c**2 / 2               # the series' tail on the faces
    assert np.abs(across_sides).max() < 1e-12
    zq, wq = gauss_legendre(40, -b, b)
    along, across = flexure(y[:, None], zq[None, :], c, b, nu)
    assert np.abs(along @ wq).max() < 1e-6 * c**2 * b                 # no net shear force of its own


def test_a_patch_is_the_element_and_its_neighbours_inside_the_beam():
    assert [list(patch(j, 6)) for j in (0, 1, 4, 5)] == [[0, 1, 2], [0, 1, 2], [3, 4, 5], [3, 4, 5]]
    assert list(patch(1, 2)) == [0, 1]


# -- closed forms ---------------------------------------------------------------------------------

@pytest.mark.parametrize("element,treatment", [("cubic-section", "fbar-linear"), ("quadratic-section", "fbar-constant"),
                                               ("warping-section", "sri")])
def test_the_recovered_shear_of_an_end_loaded_cantilever_is_jourawskis(element, treatment):
    """Averaged over the width (Gauss), the recovered shear stress on the section is
    3 V / (2 A) (1 - 4 y^2 / h^2); at z = 0 it is that plus Saint-Venant's correction."""
    z, w = gauss_legendre(5, -WIDTH / 2, WIDTH / 2)
    lines = [key for k, zk in enumerate(z) for key in line(k, f"r{k}", STATION, zk, "stress-recovered", 5)]
    lines += line(5, "u", STATION, 0.0, "displacement", 5) + line(6, "r_centre", STATION, 0.0, "stress-recovered", 5)
    result = end_loaded(element, treatment, 16, *lines)
    y = np.linspace(-HEIGHT / 2, HEIGHT / 2, 5)
    jourawski = -1.5 * FORCE / (HEIGHT * WIDTH) * (1.0 - 4.0 * y**2 / HEIGHT**2)
    shear = np.array([section_components(result["lines"][f"r{k}"]["values"], result, "u")[1] for k in range(5)])
    assert w / WIDTH @ shear == pytest.approx(jourawski, abs=0.01 * abs(jourawski).max())
    nu = build_model(scene("cantilever")).elastic.poisson_ratio
    correction, _ = flexure(y, 0.0, HEIGHT / 2, WIDTH / 2, nu)
    at_centre = section_components(result["lines"]["r_centre"]["values"], result, "u")[1]
    assert at_centre == pytest.approx(jourawski - FORCE / I * correction, abs=0.01 * abs(jourawski).max())
    assert at_centre[2] / jourawski[2] == pytest.approx(0.90, abs=0.01)     # a square at nu = 1/2: 10 % below


@pytest.mark.parametrize("element,treatment", [("cubic-section", "fbar-linear"), ("quadratic-section", "full"),
                                               ("linear-section", "full")])
def test_the_recovered_pressure_of_a_bent_beam_is_a_third_of_its_fibre_stress(element, treatment):
    """The transverse normal stresses of a straight bent beam vanish, so p = sigma_nn / 3 =
    M y / (3 I) through the height.  The recovered p is within 1 % of it; the element's own p
    is not (measured: 11 % off with fbar-linear, 2-4 times M y / (3 I) with the full penalty)."""
    result = end_loaded(element, treatment, 16, *line(0, "r", STATION, 0.0, "stress-recovered"),
                        *line(1, "u", STATION, 0.0, "displacement"))
    _, _, pressure = section_components(result["lines"]["r"]["values"], result, "u")
    y = np.linspace(-HEIGHT / 2, HEIGHT / 2, 9)
    third = FORCE * (1.0 - STATION) * y / (3 * I)
    assert pressure == pytest.approx(third, abs=0.01 * abs(third).max())


def test_the_recovered_bending_stress_converges_to_beam_theory():
    """The element's sigma_nn read at the centres and interpolated: M y / I at x = 0.3 within 0.2 %."""
    result = end_loaded("cubic-section", "fbar-linear", 32, *line(0, "r", STATION, 0.0, "stress-recovered", 3),
                        *line(1, "u", STATION, 0.0, "displacement", 3))
    normal, _, _ = section_components(result["lines"]["r"]["values"], result, "u")
    beam_theory = FORCE * (1.0 - STATION) * np.array([-HEIGHT / 2, 0.0, HEIGHT / 2]) / I
    assert normal == pytest.approx(beam_theory, abs=2e-3 * abs(beam_theory).max())


# -- what it must not do --------------------------------------------------------------------------

def test_the_recovery_is_frame_indifferent():
    """Turning a deformed configuration rigidly turns its recovered stress: sigma -> Q sigma Q^T."""
    sc = scene("cantilever", "beam.elements=6", "beam.element=quadratic-section", "beam.layers=2",
               "locking.treatment=fbar-linear")
    model = build_model(sc)
    beam = model.beam
    rng = np.random.default_rng(3)
    u = 0.01 * rng.standard_normal(beam.n_coordinates)             # a deformed configuration, not solved
    Q = Rotation.from_rotvec([0.3, -0.5, 0.8]).as_matrix()
    reference = beam.reference_slots()
    turned = ((reference + u.reshape(-1, 3)) @ Q.T - reference).ravel()
    stations, layer, local = patch(2, beam.elements), 1, np.array([0.04, 0.004, -0.011])

    def recovered(u):
        E = beam.element_coordinates(u)
        sections = [CentreSection(model.elastic, E[np.arange(beam.n_beams) * beam.elements + k]) for k in stations]
        return recovered_stresses(model.elastic, sections, stations, 2, layer,
                                  E[[layer * beam.elements + k for k in stations]], local)[0]
    sigma = recovered(u)
    assert np.abs(sigma).max() > 1e3                                   # a stressed state
    np.testing.assert_allclose(recovered(turned), Q @ sigma @ Q.T, atol=1e-9 * np.abs(sigma).max())


def test_asking_for_recovered_stresses_changes_nothing_else():
    overrides = ["beam.elements=8", "beam.element=cubic-section"]
    base = run_scene(scene("cantilever", *overrides))
    m = len(scene("cantilever")["lines"])
    other = run_scene(scene("cantilever", *overrides, *line(m, "recovered", 0.3, 0.0, "stress-recovered", 3),
                            "probes.0.name=r", "probes.0.at=[0.5, 0.01, 0]", "probes.0.quantity=stress-recovered"))
    assert base["converged"] and other["converged"]
    assert _comparable(other) == _comparable(base)                     # bit for bit
    for key in base["lines"]:
        assert other["lines"][key] == base["lines"][key]


def test_the_recovered_stress_is_one_valued_at_a_node():
    """At a node the element's stress is two-valued (its moment is close to constant along each
    element); the recovered one, read at the centres on both sides, nearly is one-valued."""
    lines = [*line(0, "own_minus", 0.5, 0.0, "stress", side="minus"), *line(1, "own_plus", 0.5, 0.0, "stress", side="plus"),
             *line(2, "r_minus", 0.5, 0.0, "stress-recovered", side="minus"),
             *line(3, "r_plus", 0.5, 0.0, "stress-recovered", side="plus"), *line(4, "u", 0.5, 0.0, "displacement")]
    result = end_loaded("cubic-section", "fbar-linear", 16, *lines)
    normal = {k: section_components(result["lines"][k]["values"], result, "u")[0]
              for k in ("own_minus", "own_plus", "r_minus", "r_plus")}
    scale = np.abs(normal["own_minus"]).max()
    assert np.abs(normal["own_minus"] - normal["own_plus"]).max() > 0.04 * scale
    assert np.abs(normal["r_minus"] - normal["r_plus"]).max() < 0.005 * scale


def test_the_recovered_stress_needs_two_elements_and_is_the_beams_alone():
    one = scene("cantilever", "beam.elements=1", *line(0, "r", 0.3, 0.0, "stress-recovered"))
    with pytest.raises(SceneError, match="beam.elements >= 2"):
        check_scene(one)
    solid = scene("cantilever", *line(0, "r", 0.3, 0.0, "stress-recovered"))
    with pytest.raises(SceneError) as refused:
        check_solid_scene(solid)
    assert "ANCF" in str(refused.value) and "\n" not in str(refused.value)
