"""Stresses and section resultants of the solid reference (SPEC section 10).

(a) Patch test: the state is *set* (no solve) to a deformation that is
    homogeneous on each side of a face X = x_b of the mesh, F = F_a below and
    F_b = F_a + d (x) e1 above (continuous across the face), with a constant
    pressure field that is deliberately not k (J - 1).  P, sigma and p at points
    and the section resultants must be those of the material law, evaluated
    here independently: numpy finite differences of W(F) (at the fixed p for
    mixed elements), on the side the probe asks for.
(b) The uniaxial Mooney-Rivlin pull solved by the solid (the symmetric block of
    tests/test_reference_material.py): P, sigma and the section force against
    the closed form.
(c) Equilibrium of the section resultants of the self-weight cantilever (scene 2):
    N = m g and M = (c - r_c) x m g for the part beyond the station.
(d) Stress probes do not change the solution.
"""
import os

import numpy as np
import pytest

from reference_helpers import SCENES, needs_dolfinx

pytestmark = [pytest.mark.solid, needs_dolfinx]
CANTILEVER = os.path.join(SCENES, "cantilever.toml")
G = np.array([0.0, -9.81, 0.0])


# -- the material law in numpy (independent of reference_fem.materials) ---------
def energy(model, coefficients, k, F, p=None):
    """W(F) of SPEC section 2, or the mixed U_dev + p theta - p^2/(2k) at a fixed p."""
    C = F.T @ F
    J = np.linalg.det(F)
    if model == "saint-venant-kirchhoff":
        Gm = 2 * (coefficients.get((1, 0), 0.0) + coefficients.get((0, 1), 0.0))
        E = (C - np.eye(3)) / 2
        dev, theta = Gm * np.sum(E * E) - Gm / 3 * np.trace(E) ** 2, np.trace(E)
    else:
        I1 = np.trace(C)
        I2 = (I1 ** 2 - np.trace(C @ C)) / 2
        I1b, I2b = J ** (-2 / 3) * I1, J ** (-4 / 3) * I2
        dev = sum(mu * (I1b - 3) ** i * (I2b - 3) ** j for (i, j), mu in coefficients.items())
        theta = J - 1
    return dev + k / 2 * theta ** 2 if p is None else dev + p * theta - p ** 2 / (2 * k)


def piola_fd(W, F, h=1e-4):
    """dW/dF by fourth-order central differences."""
    P = np.zeros((3, 3))
    for i in range(3):
        for j in range(3):
            E = np.zeros((3, 3))
            E[i, j] = h
            P[i, j] = (-W(F + 2 * E) + 8 * W(F + E) - 8 * W(F - E) + W(F - 2 * E)) / (12 * h)
    return P


F_A = np.array([[1.08, 0.04, -0.03], [0.05, 0.95, 0.02], [-0.02, 0.03, 0.975]])
D = np.array([0.03, -0.02, 0.01])                       # F_b = F_a + D e1^T
F_B = F_A + np.outer(D, [1.0, 0.0, 0.0])
P_FIELD = 3.0e5                                         # Pa: not k (J - 1) of either side

CASES = {   # element: (material overrides, model, coefficients)
    "q2-q1": (["material.model=mooney-rivlin", "material.mu10=0.8e6", "material.mu01=0.2e6"],
              "mooney-rivlin", {(1, 0): 0.8e6, (0, 1): 0.2e6}),
    "q2": ([], "neo-hookean", {(1, 0): 1.0e6}),
    "q1-dg0": (["material.model=saint-venant-kirchhoff", "material.mu10=1e6", "locking.treatment=full"],
               "saint-venant-kirchhoff", {(1, 0): 1.0e6}),
}


def _scene(*overrides):
    from scene import load_scene
    return load_scene(CANTILEVER, ["reference.divisions=[8,2,2]", *overrides])


def _set_state(disc, x_b):
    """u = (F_a - I) X + D max(X - x_b, 0) (exact in Q1 and Q2: x_b is a node layer), p = P_FIELD."""
    from dolfinx import fem
    u = fem.Function(disc.V)
    u.interpolate(lambda X: (F_A - np.eye(3)) @ X + np.outer(D, np.maximum(X[0] - x_b, 0.0)))
    if disc.mixed:
        disc.w.x.array[disc.u_dofs] = u.x.array
        disc.w.x.array[disc.p_dofs] = P_FIELD
    else:
        disc.w.x.array[:] = u.x.array
    disc.w.x.scatter_forward()


@pytest.mark.parametrize("element", list(CASES))
def test_patch_stresses_and_sections_are_the_laws(element):
    from reference_fem.formulation import Discretization
    from reference_fem.materials import Material
    from reference_fem.mesh import beam_mesh
    from reference_fem.probes import Probes

    overrides, model, coefficients = CASES[element]
    base = _scene(*overrides, f"reference.element={element}")
    mesh = beam_mesh(base)
    X = mesh.mesh.geometry.x[:, 0]
    layers = [X[np.argmin(np.abs(X - x))] for x in np.unique(np.round(X, 9))]      # the nodes' own values
    x_b, x_in, x_out = layers[4], (layers[2] + layers[3]) / 2, (layers[5] + layers[6]) / 2
    L, h, w, k, rho = 1.0, 0.04, 0.04, base["material"]["k"], base["material"]["density"]
    probes = []
    for n, (name, at, q, side) in enumerate([
            ("s_in", [x_in, 0.01, -0.005], "stress", ""), ("P_in", [x_in, 0.01, -0.005], "piola", ""),
            ("p_in", [x_in, -0.02, 0.02], "pressure", ""),          # a corner of the beam: on its surface
            ("P_minus", [x_b, 0.0, 0.0], "piola", "minus"), ("P_plus", [x_b, 0.0, 0.0], "piola", "plus"),
            ("p_plus", [x_b, 0.005, 0.0], "pressure", "plus"), ("s_out", [x_out, 0.0, 0.01], "stress", "")]):
        probes += [f'probes.{n}.name="{name}"', f"probes.{n}.at={at!r}", f'probes.{n}.quantity="{q}"']
        probes += [f'probes.{n}.side="{side}"'] if side else []
    lines = ['lines.0.name="across"', f"lines.0.start=[{x_b}, -0.02, 0.0]", f"lines.0.end=[{x_b}, 0.02, 0.0]",
             "lines.0.points=3", 'lines.0.quantity="piola"', 'lines.0.side="minus"']
    sections = []
    for n, (x, side) in enumerate([(x_in, ""), (x_b, "minus"), (x_b, "plus"), (x_out, ""), (0.0, ""), (L, "")]):
        sections += [f'sections.{n}.name="S{n}"', f"sections.{n}.x={x!r}"]
        sections += [f'sections.{n}.side="{side}"'] if side else []
    scene = _scene(*overrides, f"reference.element={element}", *probes, *lines, *sections)
    disc = Discretization(mesh, element, Material.from_scene(scene["material"]), 4)
    _set_state(disc, x_b)
    values = Probes(disc, scene).evaluate()

    p = P_FIELD if disc.mixed else None

    def law(F):
        P = piola_fd(lambda G_: energy(model, coefficients, k, G_, p), F)
        theta = np.linalg.det(F) - 1 if model != "saint-venant-kirchhoff" else np.trace((F.T @ F - np.eye(3)) / 2)
        return P, P @ F.T / np.linalg.det(F), P_FIELD if disc.mixed else k * theta

    (P_a, s_a, p_a), (P_b, s_b, p_b) = law(F_A), law(F_B)
    scale = np.abs(P_a).max()
    # measured: |UFL - finite differences| <= 9e-12 of max |P| (the differences' own error), a moment
    # <= 5e-14 of max|P| A0 h; the tolerances are ten and twenty times that
    tol = 1e-10 * scale
    got = values["probes"]
    for name, expected in (("s_in", s_a), ("P_in", P_a), ("P_minus", P_a), ("P_plus", P_b), ("s_out", s_b)):
        assert np.shape(got[name]) == (3, 3)
        assert np.abs(np.array(got[name]) - expected).max() < tol, name
    assert isinstance(got["p_in"], float)
    assert got["p_in"] == pytest.approx(p_a, rel=1e-12) and got["p_plus"] == pytest.approx(p_b, rel=1e-12)
    if disc.mixed:                                        # the field, not k (J - 1) of the displacements
        assert not np.isclose(p_a, k * (np.linalg.det(F_A) - 1), rtol=1e-3)
    line = values["lines"]["across"]
    assert line["s"] == pytest.approx([0.0, 0.02, 0.04])
    assert np.abs(np.array(line["values"]) - P_a).max() < tol

    A0 = h * w
    for n, (x, F, P) in enumerate([(x_in, F_A, P_a), (x_b, F_A, P_a), (x_b, F_A, P_b), (x_out, F_B, P_b),
                                   (0.0, F_A, P_a), (L, F_B, P_b)]):
        sec = values["sections"][f"S{n}"]
        centroid = F_A @ [x, 0, 0] + D * max(x - x_b, 0.0)
        # the deformed centre of mass of X > x: the mean of X + u over [x, L]
        if x < L:
            jump = ((L - x_b) ** 2 - max(x - x_b, 0.0) ** 2) / 2 / (L - x)
            centre = F_A @ [(L + x) / 2, 0, 0] + D * jump
        else:                                             # nothing beyond: the centroid (docs)
            centre = centroid
        assert sec["x"] == x and sec["area"] == pytest.approx(A0, rel=1e-13)
        assert np.abs(np.array(sec["force"]) - P[:, 0] * A0).max() < tol * A0, n
        assert np.abs(sec["moment"]).max() < 1e-12 * scale * A0 * h, n
        assert np.allclose(sec["centroid"], centroid, rtol=0, atol=1e-13), n
        assert sec["mass_beyond"] == pytest.approx(rho * A0 * (L - x), rel=1e-12, abs=1e-12), n
        assert np.allclose(sec["centre_of_mass_beyond"], centre, rtol=0, atol=1e-12), n


def test_uniaxial_mooney_rivlin_pull_gives_the_closed_form_stress():
    """(b) The block of tests/test_reference_material.py stretched to lambda = 1.6 by the
    solid itself (displacement-controlled, symmetry supports, free lateral faces): the
    state is homogeneous, P = diag(P11, 0, 0) and sigma = diag(P11 lambda / J, 0, 0)."""
    from test_reference_material import K, MATERIALS, closed_form, stretch_block
    from reference_fem.probes import PointSet
    from reference_fem.sections import Sections

    coefficients, lam = MATERIALS["mooney-rivlin"], 1.6
    s_exact, P11 = closed_form(coefficients, lam)
    disc, force, _ = stretch_block("mooney-rivlin", coefficients, "q2-q1", lam)
    points = PointSet(disc, [[0.3, 0.1, -0.2], [0.5, 0.5, 0.5]], stressed=[0, 1])
    P, sigma, p = points.stresses([0, 1])
    J = lam * s_exact ** 2
    for n in range(2):
        assert P[n] == pytest.approx(np.diag([P11, 0.0, 0.0]), abs=1e-7 * P11)
        assert sigma[n] == pytest.approx(np.diag([P11 * lam / J, 0.0, 0.0]), abs=1e-7 * P11)
    assert p == pytest.approx([K * (J - 1)] * 2, rel=1e-6)
    sections = Sections(disc, [{"name": "mid", "x": 0.5}, {"name": "quarter", "x": 0.25}])
    for name, x in (("mid", 0.5), ("quarter", 0.25)):
        sec = sections.evaluate(disc.displacement())[name]
        assert sec["force"] == pytest.approx([P11, 0.0, 0.0], abs=1e-7 * P11)
        assert sec["force"][0] == pytest.approx(force, rel=1e-7)          # the support's reaction
        shift = -(1 - s_exact) / 2        # the faces Y, Z = -1/2 are held: the section contracts towards them
        assert sec["centroid"] == pytest.approx([lam * x, shift, shift], abs=1e-9)
        assert np.abs(sec["moment"]).max() < 1e-9 * P11


# -- (c) equilibrium of the self-weight cantilever's sections --------------------------------
GRADED = ["reference.divisions=[24,2,2]", "reference.grading=1.1"]     # a level of the graded sweep


def _layers(n=24, ratio=1.1):
    """Node stations of gmsh's X progression (mesh.py): x_k = (r^k - 1) / (r^n - 1)."""
    return (ratio ** np.arange(n + 1) - 1) / (ratio ** n - 1)


def _stations():
    x = _layers()
    faces = [(x[k], side) for k in (1, 7, 15, 19, 22) for side in ("minus", "plus")]
    return [(0.0, ""), *faces, (0.05, ""), (0.2, ""), (0.5, ""), (0.7, ""), (0.95, ""), (1.0, "")]


@pytest.fixture(scope="module")
def cantilever():
    from scene import load_scene
    from reference_fem.run import run_scene
    sections = []
    for n, (x, side) in enumerate(_stations()):
        sections += [f'sections.{n}.name="S{n}"', f"sections.{n}.x={x!r}"]
        sections += [f'sections.{n}.side="{side}"'] if side else []
    result = run_scene(load_scene(CANTILEVER, [*GRADED, *sections]))
    assert result["converged"]
    return result


# (x below which, |N - m g| / W, |M - (c - r_c) x m g| / (W L)), W the whole beam's weight.  Measured on
# this mesh with the 6-point rule (max over the stations of each band, faces on both sides):
#   x < 0.05 (the clamp face and its first cells, the clamp edges' singularity): 0.235, 1.08e-2;
#   0.05 <= x < 0.3: 7.3e-2, 4.1e-4;   x >= 0.3: 2.0e-2, 1.4e-4.
# They are the pointwise stress error of the coarse solid, not of the quadrature (the rule's own
# error is below 3e-7 W, docs/reference_fem.md); N is a small net of bending stresses (each half of the
# clamp section carries 1.5 M / h, about 5 W).  The tolerances are three times the measured residuals.
BANDS = [(0.05, 0.7, 3e-2), (0.3, 0.22, 1.2e-3), (np.inf, 0.06, 4.5e-4)]


def test_cantilever_sections_balance_the_weight_beyond(cantilever):
    weight, L, A0 = 7200.0 * 0.04 * 0.04 * 9.81, 1.0, 0.04 * 0.04
    for n, (x, side) in enumerate(_stations()):
        sec = cantilever["sections"][f"S{n}"]
        assert sec["x"] == x and sec["area"] == pytest.approx(A0, rel=1e-12)
        assert sec["mass_beyond"] == pytest.approx(7200.0 * A0 * (L - x), rel=1e-12, abs=1e-12)
        W = sec["mass_beyond"] * G
        expected_M = np.cross(np.subtract(sec["centre_of_mass_beyond"], sec["centroid"]), W)
        dN = np.linalg.norm(np.subtract(sec["force"], W)) / weight
        dM = np.linalg.norm(np.subtract(sec["moment"], expected_M)) / (weight * L)
        tol_N, tol_M = next((tn, tm) for below, tn, tm in BANDS if x < below)
        assert dN < tol_N and dM < tol_M, (x, side, dN, dM)
    # the sides are honoured: the stress jumps across a face between cells
    faces = {(x, side): cantilever["sections"][f"S{n}"] for n, (x, side) in enumerate(_stations()) if side}
    for x in _layers()[[1, 7, 15, 19, 22]]:
        jump = np.subtract(faces[(x, "minus")]["force"], faces[(x, "plus")]["force"])
        assert np.linalg.norm(jump) > 1e-4 * weight
        # u is continuous; the station is up to 4e-9 L off gmsh's face, so each side extrapolates a hair
        assert faces[(x, "minus")]["centroid"] == pytest.approx(faces[(x, "plus")]["centroid"], abs=1e-10)
    # the deformed shape: the part beyond hangs below its section's centroid
    mid = cantilever["sections"][f"S{[x for x, _ in _stations()].index(0.5)}"]
    assert mid["centre_of_mass_beyond"][1] < mid["centroid"][1] - 0.1


# -- (d) stresses are outputs only; their formats in statics and dynamics -------------------------
def _outputs(probes=0, lines=0, sections=0, u_mid=True):
    """Overrides for stress probes, a piola line and a section, numbered from the scene's own counts."""
    items = [("s_root", '[0.1, "h/2", 0.0]', "stress"), ("p_root", "[0.1, 0.0, 0.0]", "pressure")]
    items += [("u_mid", "[0.5, 0.0, 0.0]", "displacement")] if u_mid else []
    out = []
    for n, (name, at, quantity) in enumerate(items, start=probes):
        out += [f'probes.{n}.name="{name}"', f"probes.{n}.at={at}", f'probes.{n}.quantity="{quantity}"']
    out += [f'lines.{lines}.name="P_root"', f'lines.{lines}.start=[0.25, "-h/2", 0.0]',
            f'lines.{lines}.end=[0.25, "h/2", 0.0]', f"lines.{lines}.points=4", f'lines.{lines}.quantity="piola"',
            f'lines.{lines}.side="plus"', f'sections.{sections}.name="root"', f"sections.{sections}.x=0.25"]
    return out


def _run(scene_file, *overrides):
    from scene import load_scene
    from reference_fem.run import run_scene
    return run_scene(load_scene(os.path.join(SCENES, scene_file), list(overrides)))


def test_static_stress_outputs_leave_the_solution_bit_identical():
    coarse = ["reference.divisions=[4,1,1]"]
    plain = _run("cantilever.toml", *coarse, 'probes.0.name="u_mid"', "probes.0.at=[0.5, 0.0, 0.0]")
    stressed = _run("cantilever.toml", *coarse, *_outputs())
    assert plain["converged"] and stressed["converged"]
    assert "sections" not in plain                                        # no [[sections]]: no key
    assert stressed["tip_displacement"] == plain["tip_displacement"]
    assert stressed["probes"]["u_mid"] == plain["probes"]["u_mid"]
    assert stressed["statistics"]["history"] == plain["statistics"]["history"]
    assert np.shape(stressed["probes"]["s_root"]) == (3, 3) and isinstance(stressed["probes"]["p_root"], float)
    line = stressed["lines"]["P_root"]
    assert np.shape(line["values"]) == (4, 3, 3) and line["s"] == pytest.approx([0, 0.04 / 3, 0.08 / 3, 0.04])
    assert set(stressed["sections"]["root"]) == {"x", "force", "moment", "centroid", "area", "mass_beyond",
                                                 "centre_of_mass_beyond"}
    # bending under self-weight: tension on top of the root (sigma_xx > 0)
    assert stressed["probes"]["s_root"][0][0] > 1e5


def test_dynamic_stress_series_lines_and_sections(tmp_path):
    import csv
    short = ["reference.divisions=[4,2,2]", "analysis.end_time=0.004", "analysis.output_step=0.002",
             "reference.time_step=0.002", "lines.0.times=[0.002]"]
    plain = _run("pendulum.toml", *short)                 # its own probes tip, J_A and line J_AB
    extra = [*_outputs(probes=2, lines=1, u_mid=False), "lines.1.times=[0.004]", "sections.0.times=[0.0, 0.004]"]
    stressed = _run("pendulum.toml", *short, *extra, f'output.directory="{tmp_path}"')
    assert plain["converged"] and stressed["converged"] and "sections" not in plain
    for name in ("t", "tip_displacement", "min_J", "tip", "J_A"):
        assert stressed["time_series"][name] == plain["time_series"][name], name
    assert stressed["lines"]["J_AB"] == plain["lines"]["J_AB"]
    assert np.shape(stressed["time_series"]["s_root"]) == (3, 3, 3)          # 3 output times of a 3 x 3 value
    assert stressed["time_series"]["s_root"] == stressed["probes"]["s_root"]
    assert len(stressed["probes"]["p_root"]) == 3
    line = stressed["lines"]["P_root"]
    assert line["times"] == [0.004] and np.shape(line["values"]) == (1, 4, 3, 3)
    section = stressed["sections"]["root"]
    assert section["times"] == pytest.approx([0.0, 0.004]) and len(section["values"]) == 2
    at_rest = section["values"][0]                  # the straight beam at rest: no stress yet
    assert at_rest["force"] == pytest.approx([0.0] * 3, abs=1e-9) and at_rest["centroid"] == pytest.approx([0.25, 0, 0])
    assert np.linalg.norm(section["values"][1]["force"]) > 0.0
    header = next(csv.reader(open(tmp_path / "pendulum.reference.csv")))
    assert header[-10:] == [f"s_root_{a}{b}" for a in "xyz" for b in "xyz"] + ["p_root"]


def test_sections_on_tetrahedra_and_points_off_the_mesh_are_one_line_errors(capsys):
    from reference_fem.cli import main
    cases = [(["reference.cell=tetrahedron", 'sections.0.name="S"', "sections.0.x=0.5"],
              'sections.0.x: section resultants need reference.cell = "hexahedron"'),
             # inside the schema's round-off slack, outside every cell
             (['probes.0.name="s"', "probes.0.at=[0.5, 0.0200000000001, 0.0]", 'probes.0.quantity="stress"'],
              "probes.0.at: point (0.5, 0.0200000000001, 0.0) is not in the mesh")]
    for overrides, expected in cases:
        argv = ["run", CANTILEVER, "--set", "reference.divisions=[2,1,1]"]
        for item in overrides:
            argv += ["--set", item]
        assert main(argv) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and expected in err[0], err
