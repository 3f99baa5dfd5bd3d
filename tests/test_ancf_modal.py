"""Small vibrations of the ANCF beam (SPEC section 9): :mod:`ancf.solvers.modal`.

Analytic values are SPEC 9's for a clamped-free beam, with E = 3G,
G = 2 (mu10 + mu01).  The tolerances are built from what was measured
(quoted at each test): the discretization errors converge at the orders
stated, and the Timoshenko corrections O((h/L)^2) are below them on the
slender rubber strip of scene 3 (h/L = 0.014).
"""
from __future__ import annotations

import json

import numpy as np
import pytest
import scipy.linalg

from ancf_helpers import SCENES
from ancf.solvers.modal import eigenpairs, reduced_pencil, sampled
from ancf.run.modal import run_modal, unloaded
from ancf.model import build_model
from scene import SceneError, load_scene
from scene.progress import bar

BETA = (1.87510, 4.69409)                 # clamped-free beta_n L (SPEC 9)
FREE_BETA = 4.73004                       # free-free beta_1 L


def modal(scene="rubber_cantilever", **keys):
    """(resolved scene, result) of a modal run; ``keys``: dotted key = value (``__`` for the dot)."""
    overrides = ["analysis.type=modal"] + [f"{k.replace('__', '.')}={v}" for k, v in keys.items()]
    s = load_scene(SCENES / f"{scene}.toml", overrides)
    return s, run_modal(s, bar(1.0, "", "", False))


def first(result, kind):
    """The frequency of the lowest mode of a class."""
    return next(m["frequency_hz"] for m in result["modes"] if m["class"] == kind)


def section(s):
    b, m = s["beam"], s["material"]
    G = 2.0 * (m["mu10"] + m["mu01"])
    return b["length"], b["height"], b["width"], G, m["k"], m["density"]


def bending_hz(s, modulus, direction, beta=BETA[0]):
    """Euler-Bernoulli f = (beta L)^2 / (2 pi L^2) sqrt(E I / (rho A)); in-plane I_z = w h^3 / 12."""
    L, h, w, _, _, rho = section(s)
    inertia = w * h**3 / 12 if direction == "in-plane bending" else h * w**3 / 12
    return beta**2 / (2 * np.pi * L**2) * np.sqrt(modulus * inertia / (rho * h * w))


def saint_venant_Jt(h, w):
    a, b = max(h, w), min(h, w)
    series = sum(np.tanh(n * np.pi * a / (2 * b)) / n**5 for n in range(1, 60, 2))
    return a * b**3 / 3 * (1 - 192 / np.pi**5 * (b / a) * series)


def torsion_hz(s, stiffness):
    """f_1 = sqrt(G J / (rho I_p)) / (4 L) with the torsion constant ``stiffness`` = J / I_p."""
    L, _, _, G, _, rho = section(s)
    return np.sqrt(G * stiffness / rho) / (4 * L)


# --------------------------------------------------------------------------
# Bending of one layer

@pytest.mark.parametrize("treatment", ["sri", "fbar-constant"])
@pytest.mark.parametrize("direction", ["in-plane bending", "out-of-plane bending"])
def test_one_layer_bending_converges_to_euler_bernoulli_with_four_thirds_G(treatment, direction):
    """One layer bends with E_eff = 4G/3, not E = 3G (docs/ancf.md "What one layer can
    represent": its transverse strains are constant over the layer): f -> (2/3) f_EB.
    k/G does not enter: the relaxed penalty sees only the layer's mean dilatation
    (for E = 9 K G / (3 K + G) instead of 3G, k/G = 500 would change f by 3e-4 only).
    Measured on scene 3 (sri and fbar-constant alike): relative errors 1.2e-2, 2.9e-3,
    6.7e-4 (in-plane) and 1.2e-2, 2.9e-3, 5.8e-4 (out-of-plane) with 4, 8, 16 elements:
    second order, from above.  Required: every refinement divides the error by more than
    3.5, and 16 elements are within 1e-3."""
    errors = []
    for n in (4, 8, 16):
        s, r = modal(beam__elements=n, locking__treatment=treatment, analysis__modes=4)
        f_eb = bending_hz(s, 3.0 * section(s)[3], direction)
        errors.append(first(r, direction) / (2.0 / 3.0 * f_eb) - 1.0)
    assert all(e > 0 for e in errors), errors
    assert errors[0] / errors[1] > 3.5 and errors[1] / errors[2] > 3.5, errors
    assert errors[2] < 1e-3, errors


# --------------------------------------------------------------------------
# Axial and torsion, one and three layers

@pytest.mark.parametrize("layers", [1, 3])
def test_first_axial_frequency(layers):
    """f = sqrt(E / rho) / (4 L) with E = 9 K G / (3 K + G) (the axial mode stretches the
    penalty uniformly).  The clamp holds the cross-section, so the first element cannot
    contract: a boundary layer of one element, first order.  Measured on scene 3: +1.84e-2
    and +9.3e-3 at 16 and 32 elements, for 1 and 3 layers; Richardson 2 f(32) - f(16)
    within 1.5e-4.  Required: the error halves (ratio in [1.8, 2.2]) and the extrapolation
    is within 1e-3."""
    errors = []
    for n in (16, 32):
        s, r = modal(beam__elements=n, beam__layers=layers, analysis__modes=30, locking__treatment="sri")
        L, _, _, G, K, rho = section(s)
        E = 9 * K * G / (3 * K + G)
        errors.append(first(r, "axial") / (np.sqrt(E / rho) / (4 * L)) - 1.0)
    assert 1.8 < errors[0] / errors[1] < 2.2, errors
    assert abs(2 * errors[1] - errors[0]) < 1e-3, errors


def test_one_layer_torsion_is_saint_venant_without_warping():
    """A layer's cross-section cannot warp (r_y, r_z constant over it), so it twists with
    G I_p instead of G J_t: f = sqrt(I_p / J_t) f_SV, 1.15 f_SV for 5 x 7 mm.  Measured
    (scene 3, one layer): +1.6e-3, +4.0e-4 at 8, 16 elements (second order).  Required:
    below 2e-3 at 8, divided by more than 3.5 at 16."""
    errors = []
    for n in (8, 16):
        s, r = modal(beam__elements=n, analysis__modes=30, locking__treatment="sri")
        errors.append(first(r, "torsion") / torsion_hz(s, 1.0) - 1.0)
    assert 0 < errors[0] < 2e-3 and errors[0] / errors[1] > 3.5, errors
    L, h, w, *_ = section(s)
    I_p = (w * h**3 + h * w**3) / 12
    f_sv = torsion_hz(s, saint_venant_Jt(h, w) / I_p)
    assert first(r, "torsion") / f_sv == pytest.approx(np.sqrt(I_p / saint_venant_Jt(h, w)), rel=2e-3)


@pytest.mark.parametrize("scene, measured", [("cantilever", 0.797), ("rubber_cantilever", 0.946)])
def test_three_layers_are_soft_out_of_the_plane(scene, measured):
    """FINDING: three layers tied by ``position`` ties are soft out of the plane.

    * Torsion drops below Saint-Venant: f / f_SV = 0.797 (scene 2, 40 x 40 mm) and 0.946
      (scene 3), where one layer gives 1.089 and 1.150 and a consistent refinement of the
      section would tend to 1 from above; five layers drop further (0.760, 0.920).  The
      ratio does not change with the elements (-26.8 % of G I_p at 4 ... 32 elements,
      scene 2): it is the ties, which join two layers only along the line z = 0 of their
      interface, a hinge about X.  A spurious 'cross-section' mode appears just above the
      torsion (3.98 Hz, 20.75 Hz; one layer has none below its axial mode).
    * Out-of-plane bending keeps the one layer's 4G/3 for every NoL (f = 2/3 f_EB): layers
      across the height do nothing for bending about Y, while in-plane bending tends to
      beam theory (0.98 f_EB for three layers).  On scene 3 the strip's lowest mode is then
      out of the plane (0.318 Hz < in-plane 0.333 Hz), although its width 7 mm > height 5 mm.
    Asserted as measured (16 elements; the ratios move by < 2e-3 from 8 to 32 elements).
    """
    s, r = modal(scene, beam__elements=16, beam__layers=3, analysis__modes=30, locking__treatment="sri")
    L, h, w, G, *_ = section(s)
    I_p = (w * h**3 + h * w**3) / 12
    assert first(r, "torsion") / torsion_hz(s, saint_venant_Jt(h, w) / I_p) == pytest.approx(measured, abs=5e-3)
    out_of_plane = first(r, "out-of-plane bending") / bending_hz(s, 3.0 * G, "out-of-plane bending")
    in_plane = first(r, "in-plane bending") / bending_hz(s, 3.0 * G, "in-plane bending")
    assert out_of_plane == pytest.approx(2.0 / 3.0, rel=2e-3)
    assert in_plane > 0.97
    # measured: 1.30 (scene 2) and 1.18 (scene 3) times the torsion; one layer has none below axial
    assert first(r, "torsion") < first(r, "cross-section") < 1.5 * first(r, "torsion")
    _, one = modal(scene, beam__elements=16, analysis__modes=30, locking__treatment="sri")
    below_axial = [m["class"] for m in one["modes"] if m["frequency_hz"] < first(one, "axial")]
    assert "cross-section" not in below_axial


# --------------------------------------------------------------------------
# Free beam, classes, normalization, the eigensolver

def test_a_free_beam_has_six_rigid_body_modes():
    """No clamp, no joint: six modes at round-off (< 1e-4 of the bending scale), named so,
    then the free-free bending pair (beta_1 L = 4.73004) with the one layer's 4G/3."""
    s, r = modal(supports__clamp="false", beam__elements=16, analysis__modes=8)
    kinds = [m["class"] for m in r["modes"]]
    assert kinds[:6] == ["rigid body"] * 6
    assert max(r["frequencies_hz"][:6]) < r["eigensolver"]["rigid_below_hz"]
    assert set(kinds[6:]) == {"in-plane bending", "out-of-plane bending"}
    G = section(s)[3]
    f = first(r, "in-plane bending") / bending_hz(s, 4.0 / 3.0 * G, "in-plane bending", FREE_BETA)
    assert f == pytest.approx(1.0, rel=1e-2)


def test_the_classes_of_the_rubber_strip():
    """5 mm (Y) x 7 mm (Z): in-plane bending is the lowest, then out-of-plane; torsion and
    axial are among the first 20 (measured: 21.3 Hz, 37.2 Hz); each mode is pure."""
    _, r = modal(beam__elements=8, analysis__modes=20)
    kinds = [m["class"] for m in r["modes"]]
    assert kinds[:2] == ["in-plane bending", "out-of-plane bending"]
    assert {"torsion", "axial"} <= set(kinds)
    assert r["frequencies_hz"] == sorted(r["frequencies_hz"])
    for m in r["modes"]:
        assert m["shares"][m["class"]] > 0.98, m["shares"]


def test_a_degenerate_pair_is_separated_even_when_one_half_is_asked_for():
    """A square section's bending pairs share omega, and ARPACK returns them mixed (measured
    without :func:`ancf.solvers.modal.separate_degenerate`: shares down to 0.52 among the first 9
    modes, 0.989 for the third mode asked for alone): every mode is pure, the half of a
    pair at the end of the list too."""
    for count in (3, 9):
        _, r = modal("cantilever", beam__elements=4, analysis__modes=count)
        assert len(r["modes"]) == count
        assert min(max(m["shares"].values()) for m in r["modes"]) > 0.999
    _, r = modal("cantilever", beam__elements=4, analysis__modes=4)
    assert [m["class"] for m in r["modes"]] == ["in-plane bending", "out-of-plane bending"] * 2


def test_the_modes_are_m_orthonormal_and_match_a_dense_solve():
    """Phi^T M Phi = I, Phi^T K0 Phi = diag(omega^2); ARPACK's ends of the spectrum agree
    with scipy.linalg.eigh of the whole pencil (three layers, layer ties)."""
    s = load_scene(SCENES / "rubber_cantilever.toml", ["analysis.type=modal", "beam.elements=4",
                                                       "beam.layers=3"])
    model = build_model(unloaded(s), dynamic=True)
    K, M = reduced_pencil(model)
    values, phi = eigenpairs(K, M, 8, "lowest", sigma=-1e-3)
    top, _ = eigenpairs(K, M, 3, "highest")
    np.testing.assert_allclose(phi.T @ (M @ phi), np.eye(8), atol=1e-10)
    np.testing.assert_allclose(phi.T @ (K @ phi), np.diag(values), atol=1e-8 * values.max())
    dense = scipy.linalg.eigh(K.toarray(), M.toarray(), eigvals_only=True)
    # a dense solve is accurate to round-off of the largest eigenvalue (~1e-16 lambda_max
    # absolute; measured 5e-5 on omega^2 ~ 5 with lambda_max ~ 1e11), shift-invert to
    # round-off of the smallest: compare at the dense solve's accuracy
    np.testing.assert_allclose(values, dense[:8], rtol=1e-8, atol=1e-14 * dense[-1])
    np.testing.assert_allclose(top, dense[-3:], rtol=1e-10)
    residual = K @ phi - (M @ phi) * values
    assert np.abs(residual).max() < 1e-8 * np.abs(K @ phi).max()
    # the sampled shape is the field S(X) T phi: linear in phi
    points = [[0.1, 0.0, 0.0], [0.35, 0.0025, 0.0]]
    np.testing.assert_allclose(sampled(model, 2 * phi[:, 0], points), 2 * sampled(model, phi[:, 0], points))


def test_the_run_reports_the_reference_state():
    s, r = modal(beam__elements=4, analysis__modes=3, gravity__enabled="true")
    assert r["converged"] and r["analysis"] == "modal" and r["tip_displacement"] == [0.0, 0.0, 0.0]
    assert "gravity" not in r["effects"] and "inertia" in r["effects"]
    assert len(r["modes"]) == len(r["frequencies_hz"]) == 3 and len(r["highest_frequencies_hz"]) == 3
    assert len(r["modes"][0]["displacement"]) == 55              # 11 stations x 5 points
    assert r["highest_frequencies_hz"][-1] > 100 * r["frequencies_hz"][-1]


# --------------------------------------------------------------------------
# Requests that cannot be met

def test_more_modes_than_free_coordinates_is_refused():
    s = load_scene(SCENES / "rubber_cantilever.toml", ["analysis.type=modal", "beam.elements=1",
                                                       "analysis.modes=13"])
    with pytest.raises(SceneError, match="analysis.modes.*only 12 free coordinates"):
        run_modal(s, bar(1.0, "", "", False))
    _, r = modal(beam__elements=1, analysis__modes=12)               # all of them: the dense path
    assert len(r["modes"]) == 12 and "dense" in r["eigensolver"]["lowest"]


def test_no_modes_is_refused_by_the_schema():
    with pytest.raises(SceneError, match="analysis.modes"):
        load_scene(SCENES / "rubber_cantilever.toml", ["analysis.type=modal", "analysis.modes=0"])


# --------------------------------------------------------------------------
# The command line (ancf run, in process)

def test_ancf_run_modal_on_the_cantilever_scene(capsys):
    """Scene 2 as it is, with analysis.type = modal: gravity is in the scene, not in the run."""
    from ancf.cli import main
    assert main(["run", str(SCENES / "cantilever.toml"), "--set", "analysis.type=modal", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["converged"] is True and out["tip_displacement"] == [0.0, 0.0, 0.0]
    assert len(out["frequencies_hz"]) == 6 and out["frequencies_hz"] == sorted(out["frequencies_hz"])
    assert [m["frequency_hz"] for m in out["modes"]] == out["frequencies_hz"]
    assert {"class", "shares", "displacement"} <= set(out["modes"][0])
    assert len(out["highest_frequencies_hz"]) == 3 and out["dofs"] == 576
    assert {"git_commit", "versions"} <= set(out["provenance"]) and out["wall_time_s"] > 0
    assert main(["run", str(SCENES / "cantilever.toml"), "--set", "analysis.type=modal",
                 "--set", "beam.elements=4", "--set", "analysis.modes=2"]) == 0
    summary = capsys.readouterr().out
    assert "mode 1: " in summary and "Hz, in-plane bending" in summary and "highest" in summary


@pytest.mark.parametrize("override, words", [
    ("analysis.modes=13", "analysis.modes: 13 modes asked for, but the model has only 12 free coordinates"),
    ("analysis.modes=0", "analysis.modes"),
    ("analysis.modes=two", "analysis.modes"),
])
def test_a_request_that_cannot_be_met_is_one_line_and_exit_2(capsys, override, words):
    from ancf.cli import main
    status = main(["run", str(SCENES / "rubber_cantilever.toml"), "--set", "analysis.type=modal",
                   "--set", "beam.elements=1", "--set", override, "--json"])
    captured = capsys.readouterr()
    assert status == 2 and captured.out == ""
    assert captured.err.count("\n") == 1 and words in captured.err, captured.err
