"""Stresses and section resultants of the ANCF solver (SPEC section 10).

The material law is checked against finite differences of an energy density
written out here from SPEC 2 (not the package's), the uniaxial pull against
its closed form, the section resultants against the equilibrium of the part
beyond the section, and P inside a deformed beam against the discrete
equilibrium of the element equations themselves.
"""
import json
import subprocess
import sys

import numpy as np
import pytest
from scipy.optimize import brentq

from ancf.model.beam import LayeredBeam
from ancf.model.constraints import Constraints, NullSpace
from ancf.model import Model, StaticProblem, build_model
from ancf.run.probes import State, probe, section
from ancf.element.quadrature import box_rule
from ancf.run import run_scene
from ancf.solvers.statics import StaticOptions, solve_static
from ancf.element.stress import stresses

from ancf_helpers import COMBINATIONS, MATERIALS, ROOT, SCENES, elastic, homogeneous_displacement, scene
from test_ancf_uniaxial import K as UNIAXIAL_K, bar_in_tension, nominal_stresses

G = np.array([0.0, -9.81, 0.0])


def energy_density(material, F, k):
    """W(F) of SPEC 2, written from F directly: C, I1, I2, J, the isochoric invariants."""
    model, mu10, mu01, terms = MATERIALS[material]
    C = F.T @ F
    I1, J = np.trace(C), np.linalg.det(F)
    I2 = 0.5 * (I1**2 - np.trace(C @ C))
    if model == "saint-venant-kirchhoff":
        mu = 2.0 * (mu10 + mu01)
        E = 0.5 * (C - np.eye(3))
        return mu * np.sum(E * E) + 0.5 * (k - 2.0 * mu / 3.0) * np.trace(E)**2
    a, b = J**(-2 / 3) * I1 - 3.0, J**(-4 / 3) * I2 - 3.0
    iso = mu10 * a + mu01 * b + sum(mu * a**i * b**j for i, j, mu in terms)
    return iso + 0.5 * k * (J - 1.0)**2


def piola_by_differences(material, F, k, h=1e-4):
    """dW/dF by fourth-order central differences."""
    P = np.zeros((3, 3))
    for i in range(3):
        for j in range(3):
            dF = np.zeros((3, 3))
            dF[i, j] = h
            P[i, j] = (-energy_density(material, F + 2 * dF, k) + 8 * energy_density(material, F + dF, k)
                       - 8 * energy_density(material, F - dF, k) + energy_density(material, F - 2 * dF, k)) / (12 * h)
    return P


def unconstrained_model(beam, energy):
    """A model without supports: q = u (its null space is the identity)."""
    return Model(beam, energy, NullSpace(Constraints(), beam.n_slots, beam.reference_slots()), None, None, ())


# ---------------------------------------------------------------------------
# (a) patch test: an affine configuration r = F0 X + c

F0 = np.array([[1.12, 0.09, -0.05], [-0.07, 0.93, 0.04], [0.06, -0.03, 0.97]])
C0 = np.array([0.3, -0.2, 0.1])
PATCH_K = 1e8
# points of a 3-element, 2 x 2 layer grid beam (L = 1, h = 0.1, w = 0.08): inside, on a
# station (both sides), on the layer interfaces Y = 0 and Z = 0, on the outer faces and ends
PATCH_POINTS = [([0.41, 0.013, -0.021], ""), ([1 / 3, 0.02, 0.01], "minus"), ([1 / 3, 0.02, 0.01], "plus"),
                ([2 / 3, 0.0, 0.0], "plus"), ([0.5, 0.05, -0.04], ""), ([0.0, -0.05, 0.04], ""),
                ([1.0, 0.03, 0.0], "plus")]


def patch():
    beam = LayeredBeam(1.0, 0.1, 0.08, elements=3, layers_y=2, layers_z=2)
    u = homogeneous_displacement(beam, F0).reshape(-1, 4, 3)
    u[:, 0] += C0                                   # positions F0 X + c, slopes the columns of F0
    return beam, u.ravel()


@pytest.mark.parametrize("material,treatment", COMBINATIONS)
def test_an_affine_configuration_has_the_stresses_of_the_material_law(material, treatment):
    beam, u = patch()
    state = State(unconstrained_model(beam, elastic(beam, material, treatment, k=PATCH_K)), u)
    P_ref = piola_by_differences(material, F0, PATCH_K)
    J = np.linalg.det(F0)
    sigma_ref = P_ref @ F0.T / J
    for point, side in PATCH_POINTS:
        P = np.array(probe(state, point, "piola", side))
        sigma = np.array(probe(state, point, "stress", side))
        p = probe(state, point, "pressure", side)
        # the differences agree to 2.2e-12 of max |P| at worst (measured over all cases; their
        # rounding error grows as 1/h below h = 1e-4): tolerances 1e-11
        assert np.abs(P - P_ref).max() < 1e-11 * np.abs(P_ref).max()
        assert np.abs(sigma - sigma_ref).max() < 1e-11 * np.abs(sigma_ref).max()
        assert np.allclose(sigma, sigma.T, rtol=0, atol=1e-13 * np.abs(sigma).max())
        assert p == pytest.approx(np.trace(sigma_ref) / 3, rel=1e-11)
        if material != "SVK":                      # the split's pressure: k (J - 1) of the affine J
            assert p == pytest.approx(PATCH_K * (J - 1.0), rel=1e-12)


@pytest.mark.parametrize("material,treatment", [("MR", "sri"), ("NH", "fbar-cubic"), ("SVK", "full")])
def test_an_affine_configuration_has_homogeneous_section_resultants(material, treatment):
    beam, u = patch()
    state = State(unconstrained_model(beam, elastic(beam, material, treatment, k=PATCH_K)), u)
    P = np.array(probe(state, [0.5, 0.0, 0.0], "piola"))          # checked above: the material law
    area, density, scale = beam.height * beam.width, 1000.0, np.abs(P).max() * beam.height * beam.width
    for x, side in [(0.0, ""), (0.21, ""), (1 / 3, "minus"), (1 / 3, "plus"), (2 / 3, ""), (1.0, "")]:
        s = section(state, x, side, density)
        assert s["x"] == x and s["area"] == pytest.approx(area, rel=1e-14)
        # measured: 5e-15 of |P| A0 (force), 2e-15 of |P| A0 h (moment)
        assert np.allclose(s["force"], P[:, 0] * area, rtol=0, atol=5e-14 * scale)
        assert np.allclose(s["moment"], 0.0, atol=2e-14 * scale * beam.height)
        assert np.allclose(s["centroid"], F0 @ [x, 0, 0] + C0, atol=1e-14)
        assert s["mass_beyond"] == pytest.approx(density * area * (1.0 - x), rel=1e-13, abs=1e-13)
        assert np.allclose(s["centre_of_mass_beyond"], F0 @ [(1.0 + x) / 2, 0, 0] + C0, atol=1e-14)


# ---------------------------------------------------------------------------
# (b) the uniaxial pull of tests/test_ancf_uniaxial.py: the nominal stress of the closed form


@pytest.mark.parametrize("material,mu10,mu01", [("NH", 1.0e6, 0.0), ("MR", 0.8e6, 0.2e6)])
@pytest.mark.parametrize("treatment", ["full", "sri", "fbar-constant", "fbar-cubic"])
def test_the_uniaxial_pull_has_the_nominal_stress_of_the_closed_form(material, mu10, mu01, treatment):
    force = 2.0e4
    X, area = bar_in_tension(material, treatment, force)
    beam = LayeredBeam(1.0, 0.1, 0.1, elements=1)
    u = X.ravel() - beam.reference_slots().ravel()
    state = State(unconstrained_model(beam, elastic(beam, material, treatment, k=UNIAXIAL_K)), u)
    stretch = X[1, 0, 0]
    # the closed form at the bar's stretch: traction-free lateral faces, P22 = 0, fix the lateral stretch
    lateral = brentq(lambda l2: nominal_stresses(stretch, l2, mu10, mu01)[1], 0.5, 1.0, xtol=1e-15)
    P11 = nominal_stresses(stretch, lateral, mu10, mu01)[0]
    J = stretch * lateral**2
    # measured over the 8 cases (the solve's tolerance is 1e-10): P11 4.0e-11, the other
    # components 7.2e-11 of P11, sigma11 3.9e-11, p 1.2e-10, N 3.7e-11, M 1.2e-17 of N h
    for point in ([0.5, 0.0, 0.0], [0.2, 0.05, -0.03], [1.0, -0.05, 0.05]):
        P = np.array(probe(state, point, "piola"))
        sigma = np.array(probe(state, point, "stress"))
        assert P[0, 0] == pytest.approx(P11, rel=2e-10) and P11 == pytest.approx(force / area, rel=2e-10)
        off = P - np.diag([P[0, 0], 0.0, 0.0])            # uniaxial: nothing else
        assert np.abs(off).max() < 3e-10 * P11
        assert sigma[0, 0] == pytest.approx(P11 * stretch / J, rel=2e-10)
        assert probe(state, point, "pressure") == pytest.approx(UNIAXIAL_K * (J - 1.0), rel=5e-10)
    s = section(state, 0.37, "", 1000.0)
    assert np.allclose(s["force"], [force, 0.0, 0.0], rtol=0, atol=2e-10 * force)
    assert np.allclose(s["moment"], 0.0, atol=1e-16 * force * beam.height)


# ---------------------------------------------------------------------------
# P inside a deformed beam: the discrete equilibrium of the element equations


def ramp_balance(s, n):
    """The virtual work of the reported P and of gravity for the virtual displacement that
    translates every node from station n on by c (a ramp s5(xi) c over element n - 1,
    rigid beyond, admissible with the clamp and the position ties):

        sum_layers sum_q w_q P_q n0 s5'(x_q)   =   rho g A (L - x_n + l / 2).

    With the element's own volume rule it is the element equations' T^T (Q_s - Q_g) = 0 in
    that direction, exactly where the reported P is the one they integrate."""
    model = build_model(s)
    solution = solve_static(StaticProblem(model), model.initial_free_coordinates(), StaticOptions.from_scene(s))
    assert solution.converged, solution.message
    beam, quad = model.beam, s["quadrature"]
    l = beam.element_length
    points, weights = box_rule(quad["axial"], quad["cross"], l, beam.layer_height, beam.layer_width)
    U = beam.element_coordinates(State(model, solution.q).u)
    P = stresses(model.elastic, U[np.arange(beam.n_beams) * beam.elements + n - 1], points).piola
    xi = points[:, 0] / l
    internal = np.einsum("q,bqc->c", weights * (6 * xi - 6 * xi**2) / l, P[..., :, 0])
    external = s["material"]["density"] * G * beam.height * beam.width * (beam.length - n * l + l / 2)
    return internal, external


@pytest.mark.parametrize("overrides", [
    ("locking.treatment=full",), ("locking.treatment=sri",),
    ("locking.treatment=sri", "beam.layers=2", "material.model=mooney-rivlin", "material.mu10=0.8e6",
     "material.mu01=0.2e6"),
    ("locking.treatment=full", "beam.layers=2", "beam.layers_z=2")])
def test_the_reported_piola_stress_is_the_one_the_element_equations_balance(overrides):
    # full: P = dW/dF at the volume points; sri: the penalty's pressure at the centre line's
    # 5 Gauss points, which are the volume rule's 5 axial points (r_y x r_z, the first
    # column of cof F, does not depend on y, z); F-bar's P is a reconstruction (3e-3 off here)
    # solved to tolerance 1e-12, so that the imbalance measures the reported stress and not
    # where Newton stopped (at the default 1e-8 a stop on the displacement correction leaves
    # up to 2e-7 of the load in the penalty's stiff directions, 1e-14 m of displacement);
    # what remains is the penalty forces' round-off floor, k eps |H| A ~ 1e-9 N (ancf/solvers/
    # statics.py), measured at most 1.0e-10 of the load
    s = scene("cantilever", "beam.elements=8", "analysis.tolerance=1e-12", *overrides)
    assert s["quadrature"]["axial"] == 5 and s["quadrature"]["penalty"] == 0
    for n in (1, 4, 7):
        internal, external = ramp_balance(s, n)
        assert np.abs(internal - external).max() < 1e-9 * np.abs(external).max()


# ---------------------------------------------------------------------------
# (c) section resultants against the equilibrium of the part beyond the section

L48 = 1.0 / 48
# inside elements and at nodes (both sides), away from the clamp's first elements, where the
# resultants of the reconstructed stresses are far from equilibrium (docs/ancf.md)
STATIONS = [(0.25, "minus"), (0.25, "plus"), (0.3 + 0.4 * L48, ""), (0.5, "minus"), (0.5, "plus"),
            (0.6 + 0.5 * L48, ""), (0.9 + 0.25 * L48, "")]
# measured max over the stations of |N - m g| / W and |M - (c - r_c) x m g| / M0 (W the whole
# weight, M0 the clamp's moment): sri NoL 1 1.13e-3, 5.61e-3; sri NoL 3 1.11e-3, 1.19e-3;
# fbar-constant NoL 1 3.49e-3, 5.76e-3; NoL 3 3.47e-3, 4.93e-3.  The residual is the
# discretization's (it halves with the element length); the tolerances are about 3 times it.
TOLERANCES = {("sri", 1): (4e-3, 2e-2), ("sri", 3): (4e-3, 4e-3), ("fbar-constant", 1): (1e-2, 2e-2),
              ("fbar-constant", 3): (1e-2, 1.5e-2)}


@pytest.mark.parametrize("treatment,layers", list(TOLERANCES))
def test_section_resultants_balance_the_weight_beyond_them(treatment, layers):
    overrides = [f"locking.treatment={treatment}", f"beam.layers={layers}", "sections.0.name=clamp",
                 "sections.0.x=0"]
    for n, (x, side) in enumerate(STATIONS, start=1):
        overrides += [f"sections.{n}.name=s{n}", f"sections.{n}.x={x!r}"] + ([f"sections.{n}.side={side}"] * bool(side))
    result = run_scene(scene("cantilever", *overrides))
    assert result["converged"], result["message"]
    assert scene("cantilever")["beam"]["elements"] == 48

    def expected(s):
        weight = s["mass_beyond"] * G
        return weight, np.cross(np.subtract(s["centre_of_mass_beyond"], s["centroid"]), weight)

    clamp = result["sections"]["clamp"]
    W, M0 = (np.linalg.norm(v) for v in expected(clamp))
    assert clamp["mass_beyond"] == pytest.approx(7200.0 * 0.04 * 0.04, rel=1e-14)
    tol_N, tol_M = TOLERANCES[treatment, layers]
    for n, (x, side) in enumerate(STATIONS, start=1):
        s = result["sections"][f"s{n}"]
        assert s["x"] == x and s["mass_beyond"] == pytest.approx(7200.0 * 0.04 * 0.04 * (1 - x), rel=1e-12)
        N, M = expected(s)
        assert np.linalg.norm(np.subtract(s["force"], N)) < tol_N * W, (x, side)
        assert np.linalg.norm(np.subtract(s["moment"], M)) < tol_M * M0, (x, side)


# ---------------------------------------------------------------------------
# sides, formats, bad input, and nothing changes for the runs that do not ask


def test_the_side_takes_the_element_below_or_above_a_station():
    h = 0.04
    at = [0.5, h / 2, 0.0]
    # fbar-constant: its pressure jumps at a station too (sri's does not: J(x, 0, 0) there is
    # det [r_x r_y r_z] of the node, the same from both elements)
    overrides = ["beam.elements=6", "locking.treatment=fbar-constant"]
    for n, (quantity, side, X) in enumerate([(q, s, X) for q in ("J", "pressure", "piola")
                                             for s, X in (("", 0.5), ("minus", 0.5), ("plus", 0.5),
                                                          ("", 0.5 - 1e-8), ("", 0.5 + 1e-8))]):
        overrides += [f"probes.{n}.name=p{n}", f"probes.{n}.at=[{X!r}, {at[1]}, 0]", f"probes.{n}.quantity={quantity}"]
        overrides += [f"probes.{n}.side={side}"] * bool(side)
    probes = run_scene(scene("cantilever", *overrides))["probes"]
    for q in range(3):
        default, minus, plus, below, above = (np.array(probes[f"p{5 * q + i}"]) for i in range(5))
        # measured: jumps of 1.4e-3 (J), 2.0 (p), 1.7 (P) of the value; each side within 1.3e-5
        # of the jump of the value 1e-8 m off the station on its side
        jump = np.abs(plus - minus).max()
        assert np.array_equal(default, minus) and jump > 3e-4 * np.abs(minus).max()   # two-valued
        assert np.abs(minus - below).max() < 1e-4 * jump and np.abs(plus - above).max() < 1e-4 * jump


def test_a_run_reports_sections_only_when_asked_and_in_the_agreed_format():
    plain = run_scene(scene("cantilever", "beam.elements=4"))
    assert "sections" not in plain
    asked = run_scene(scene("cantilever", "beam.elements=4", "sections.0.name=mid", "sections.0.x=L/2",
                            "sections.0.side=plus"))["sections"]
    assert set(asked) == {"mid"} and set(asked["mid"]) == {"x", "force", "moment", "centroid", "area", "mass_beyond",
                                                           "centre_of_mass_beyond"}
    assert asked["mid"]["x"] == 0.5 and all(len(asked["mid"][k]) == 3 for k in ("force", "moment", "centroid"))
    dynamic = run_scene(scene("pendulum", "analysis.end_time=0.01", "analysis.output_step=0.005",
                              "lines.0.times=[]", "sections.0.name=a", "sections.0.x=L/3", "sections.0.times=[0.005]",
                              "sections.1.name=b", "sections.1.x=0.5", "probes.2.name=s", "probes.2.at=[0.3, 0, 0]",
                              "probes.2.quantity=stress"))
    assert dynamic["converged"], dynamic["message"]
    assert dynamic["sections"]["a"]["times"] == [0.005] and dynamic["sections"]["b"]["times"] == [0.01]
    assert set(dynamic["sections"]["b"]["values"][0]) == set(asked["mid"])
    stress = dynamic["probes"]["s"]
    assert len(stress) == 3 and np.shape(stress[-1]) == (3, 3)


def test_a_stress_probe_outside_the_beam_is_one_line_of_error():
    done = subprocess.run([sys.executable, "-m", "ancf", "run", str(SCENES / "cantilever.toml"), "--set",
                           "probes.0.name=s", "--set", "probes.0.at=[2,0,0]", "--set", "probes.0.quantity=stress"],
                          capture_output=True, text=True, cwd=ROOT, timeout=120)
    assert done.returncode == 2 and done.stdout == ""
    assert done.stderr.count("\n") == 1 and done.stderr.startswith("ancf: error: probes.0.at: ")


def _comparable(result, asked=()):
    """What a run computed, without what differs from run to run and the ``asked`` series."""
    drop = {"wall_time_s", "timings", "provenance", "resolved_scene", "probes", "lines", "sections"}
    out = {k: v for k, v in result.items() if k not in drop}
    if out.get("time_series"):
        out["time_series"] = {k: v for k, v in out["time_series"].items() if k not in asked}
    return json.dumps(out, sort_keys=True)


@pytest.mark.parametrize("name,overrides", [
    ("cantilever", ["beam.elements=6", "beam.layers=2"]),
    ("pendulum", ["analysis.end_time=0.01", "analysis.output_step=0.005", "lines.0.times=[0.005]"])])
def test_asking_for_stresses_changes_nothing_else(name, overrides):
    base = run_scene(scene(name, *overrides))
    n, m = len(scene(name)["probes"]), len(scene(name)["lines"])
    other = run_scene(scene(name, *overrides, f"probes.{n}.name=sigma", f"probes.{n}.at=[0.25, 0.005, 0]",
                            f"probes.{n}.quantity=stress", f"probes.{n + 1}.name=p", f"probes.{n + 1}.at=[0.5, 0, 0]",
                            f"probes.{n + 1}.quantity=pressure", f"probes.{n + 1}.side=plus",
                            f"lines.{m}.name=P", f"lines.{m}.start=[0.3, 0, 0]", f"lines.{m}.end=[0.3, 0.01, 0]",
                            f"lines.{m}.quantity=piola", f"lines.{m}.points=3", "sections.0.name=S",
                            "sections.0.x=0.4"))
    assert base["converged"] and other["converged"] and "sections" in other
    # bit for bit: the tip, J, the counters and the residuals or the time series
    assert _comparable(other, ("sigma", "p")) == _comparable(base)
    for key in base["probes"]:
        assert other["probes"][key] == base["probes"][key]
    for key in base["lines"]:
        assert other["lines"][key] == base["lines"][key]
