"""The solid's small vibrations (SPEC section 9) against beam theory, and the modal run's interface.

The clamped beam of scene 2 (1 m x 40 mm x 40 mm, rho = 7200, neo-Hookean
mu10 = 1 MPa, k = 1e9 Pa) and the rubber strip of scene 3 (0.35 m x h 5 mm x
w 7 mm, rho = 2150, mu10 = 0.955 MPa) on small meshes, compared with
Euler-Bernoulli bending (E = 3G), Saint-Venant torsion and the axial rod.
Every tolerance below is what was measured (numbers in the comments), with
some head-room, never widened to make a test pass.

What the measurements show (scene 2, Hz; ``[nx, ny, nz]`` divisions, uniform):

====================  ==========  ==========  ==========  ==========  =========
mode                  q2-q1 40x4  q2-q1 160x4 q2-dpc1 40x4 q2-dpc1 80x4 analytic
====================  ==========  ==========  ==========  ==========  =========
bending 1 (both)      0.187067    0.187240    0.187400    0.187286    0.186530
bending 2             1.162790    1.163816    1.164815    1.164088    1.168966
torsion 1             3.832108    3.831907    3.831888    3.831549    3.826675
axial 1               7.236700    7.241259    7.243667    7.241834    7.216878
====================  ==========  ==========  ==========  ==========  =========

Refined along X, Q2/Q1 approaches from below and Q2/DPC1 from above; both
converge to bending 1 = 0.18726 Hz, +0.39 % above Euler-Bernoulli: the
clamped face of a nearly incompressible solid cannot contract laterally, so
(J = 1) it cannot stretch either, and the clamp stiffens the beam over a
length ~h.  The same restraint puts the axial frequency +0.34 % and (warping
restrained) the torsion +0.08 % (3.8300 Hz on 40 x 8 x 8) above the
one-dimensional values; bending 2 is -0.44 % below Euler-Bernoulli, the
shear and rotary inertia of Timoshenko's beam.
"""
import math
import os
import shutil
import subprocess
import sys
from functools import lru_cache

import numpy as np
import pytest

from reference_helpers import MPI_ENV, ROOT, SCENES, needs_dolfinx

pytestmark = [pytest.mark.solid, needs_dolfinx]
CANTILEVER = os.path.join(SCENES, "cantilever.toml")
RUBBER = os.path.join(SCENES, "rubber_cantilever.toml")

# scene 2 and scene 3: length, height (Y), width (Z), density, mu10
SCENE2 = (1.0, 0.04, 0.04, 7200.0, 1.0e6)
SCENE3 = (0.35, 0.005, 0.007, 2150.0, 0.955e6)


# -- beam theory (SPEC section 9) ----------------------------------------------------------------
BETA_L = (1.87510, 4.69409, 7.85476, 10.99554)


def euler_bernoulli(n, length, side, density, mu10):
    """Clamped-free bending, ``side`` the section's side in the direction of the deflection."""
    E = 3 * 2 * mu10
    return BETA_L[n - 1] ** 2 / (2 * math.pi * length**2) * math.sqrt(E * side**2 / 12 / density)


def torsion_constant(h, w, terms=50):
    """Saint-Venant's J_t of an a x b rectangle, a >= b (SPEC section 9)."""
    a, b = max(h, w), min(h, w)
    series = sum(math.tanh(n * math.pi * a / (2 * b)) / n**5 for n in range(1, 2 * terms, 2))
    return a * b**3 / 3 * (1 - 192 / math.pi**5 * (b / a) * series)


def saint_venant(n, length, h, w, density, mu10):
    polar = (w * h**3 + h * w**3) / 12
    return (2 * n - 1) / (4 * length) * math.sqrt(2 * mu10 * torsion_constant(h, w) / (density * polar))


def axial(n, length, density, mu10):
    return (2 * n - 1) / (4 * length) * math.sqrt(3 * 2 * mu10 / density)


def test_the_analytic_values_are_those_of_the_spec():
    """The square's J_t = 0.1406 a^4 (the textbook constant) and scene 2's 0.1865 Hz."""
    assert torsion_constant(1.0, 1.0) == pytest.approx(0.140577, abs=1e-6)
    assert torsion_constant(2.0, 1.0) / 2.0 == pytest.approx(0.228682, abs=1e-6)
    assert euler_bernoulli(1, *SCENE2[:2], *SCENE2[3:]) == pytest.approx(0.186530, abs=1e-6)


# -- the solver, called directly on small meshes --------------------------------------------------
@lru_cache(maxsize=None)
def modal(geometry, divisions, element="q2-q1", modes=10, support="clamp"):
    """``(result, disc, solver)`` of one modal solve; ``support``: clamp, line or point (a pin)."""
    from reference_fem.formulation import Discretization
    from reference_fem.materials import Material
    from reference_fem.mesh import box_mesh
    from reference_fem.modal import ModalAnalysis
    L, h, w, rho, mu10 = geometry
    disc = Discretization(box_mesh(L, h, w, divisions), element,
                          Material("neo-hookean", 1e9, rho, {(1, 0): mu10}), 4)
    bcs = [disc.clamp()] if support == "clamp" else [disc.pin((0.0, 0.0, 0.0), support)[0]]
    solver = ModalAnalysis(disc, bcs, modes)
    result = solver.solve()
    assert result.converged, result.message
    return result, disc, solver


def by_class(result):
    """``{class: [frequencies, ascending]}``."""
    out = {}
    for mode in result.modes:
        out.setdefault(mode.name, []).append(mode.frequency_hz)
    return out


def test_the_bending_pair_of_the_square_beam_is_euler_bernoulli_stiffened_by_the_clamp():
    # measured f / f_EB - 1 on [40, 2, 2]: q2-q1 +0.314 %, q2-dpc1 +0.47 % (bending 1);
    # bending 2: q2-q1 -0.50 %, q2-dpc1 -0.30 %
    for element in ("q2-q1", "q2-dpc1"):
        f = by_class(modal(SCENE2, (40, 2, 2), element)[0])
        in_plane, out_of_plane = f["in-plane bending"], f["out-of-plane bending"]
        assert in_plane[:3] == pytest.approx(out_of_plane[:3], rel=1e-8)      # the square section
        ratio_1 = in_plane[0] / euler_bernoulli(1, *SCENE2[:2], *SCENE2[3:])
        ratio_2 = in_plane[1] / euler_bernoulli(2, *SCENE2[:2], *SCENE2[3:])
        assert 1.002 < ratio_1 < 1.006, (element, ratio_1)
        assert 0.993 < ratio_2 < 0.998, (element, ratio_2)


def test_the_two_mixed_elements_bracket_the_bending_and_axial_frequencies_and_close_in():
    """Refined along X, Q2/Q1 rises and Q2/DPC1 falls onto the same value."""
    # measured relative gaps f(q2-dpc1) / f(q2-q1) - 1 on [nx, 2, 2], nx = 10, 20, 40:
    # bending 1: 5.93e-3, 3.35e-3, 1.32e-3; axial: 4.02e-3, 2.36e-3, 0.85e-3
    gaps = {"in-plane bending": [], "axial": []}
    for nx in (10, 20, 40):
        low = by_class(modal(SCENE2, (nx, 2, 2), "q2-q1")[0])
        high = by_class(modal(SCENE2, (nx, 2, 2), "q2-dpc1")[0])
        for name, gap in gaps.items():
            assert low[name][0] < high[name][0], (name, nx)
            gap.append(high[name][0] / low[name][0] - 1)
    for name, gap in gaps.items():
        assert gap[2] < gap[1] < gap[0], (name, gap)


def test_torsion_converges_onto_saint_venant_under_section_refinement():
    # measured on [20, ny, ny]: ny = 1 4.16667 (+8.9 %), 2 3.85843 (+0.83 %), 4 3.83335 Hz (+0.175 %);
    # Saint-Venant 3.82668 Hz; on [40, 8, 8] 3.83002 (+0.087 %, the clamp restrains warping)
    exact = saint_venant(1, *SCENE2)
    errors = [by_class(modal(SCENE2, (20, n, n))[0])["torsion"][0] / exact - 1 for n in (1, 2, 4)]
    assert errors[2] < errors[1] < errors[0]
    assert 0.0 < errors[2] < 0.0025, errors


def test_the_axial_mode_is_the_rod_stiffened_by_the_clamp():
    # measured f / f_rod - 1: q2-q1 [20, 4, 4] +0.184 %, [160, 4, 4] +0.34 %; q2-dpc1 [20, 4, 4] +0.429 %
    exact = axial(1, SCENE2[0], *SCENE2[3:])
    for element in ("q2-q1", "q2-dpc1"):
        ratio = by_class(modal(SCENE2, (20, 4, 4), element)[0])["axial"][0] / exact
        assert 1.001 < ratio < 1.006, (element, ratio)


def test_the_lowest_ten_modes_are_named_in_the_order_of_beam_theory():
    result = modal(SCENE2, (20, 2, 2))[0]
    pair = ["in-plane bending", "out-of-plane bending"]
    assert [m.name for m in result.modes] == pair * 3 + ["torsion"] + pair + ["axial"]
    for mode in result.modes:
        assert mode.shares[mode.name] > 0.98, (mode.name, mode.shares)
    frequencies = [m.frequency_hz for m in result.modes]
    assert frequencies == sorted(frequencies)


def test_the_modes_are_mass_orthonormal_also_within_a_degenerate_pair():
    result, _, solver = modal(SCENE2, (20, 2, 2))
    K, M = solver.matrices
    Mx = result.vectors[0].duplicate()
    gram = np.empty((len(result.vectors),) * 2)
    for j, x in enumerate(result.vectors):
        M.mult(x, Mx)
        gram[:, j] = [y.dot(Mx) for y in result.vectors]
    assert np.allclose(gram, np.eye(len(gram)), atol=1e-8)
    for mode, x in zip(result.modes, result.vectors):       # K x = lambda M x
        Kx = x.duplicate()
        K.mult(x, Kx)
        M.mult(x, Mx)
        Kx.axpy(-mode.eigenvalue, Mx)
        assert Kx.norm() < 1e-6 * mode.eigenvalue * Mx.norm()


def test_the_rubber_strip_bends_in_plane_with_its_height_and_out_of_plane_with_its_width():
    # measured (scene 3, q2-q1 [60, 2, 2]; Hz): in-plane 0.34100, 2.13488 (EB 0.340385, 2.133164);
    # out-of-plane 0.47696, 2.98299 (EB 0.476539, 2.986430); torsion 18.6964 ([60, 4, 4]: 18.5645;
    # Saint-Venant 18.5321); axial 36.9041 (rod 36.8748)
    f = by_class(modal(SCENE3, (60, 2, 2), modes=14)[0])
    L, h, w, rho, mu10 = SCENE3
    assert f["in-plane bending"][0] / euler_bernoulli(1, L, h, rho, mu10) == pytest.approx(1.0018, abs=1e-3)
    assert f["out-of-plane bending"][0] / euler_bernoulli(1, L, w, rho, mu10) == pytest.approx(1.0009, abs=1e-3)
    assert f["in-plane bending"][1] / euler_bernoulli(2, L, h, rho, mu10) == pytest.approx(1.0008, abs=1e-3)
    assert f["torsion"][0] / saint_venant(1, *SCENE3) == pytest.approx(1.0089, abs=2e-3)
    assert f["axial"][0] / axial(1, L, rho, mu10) == pytest.approx(1.0008, abs=1e-3)


@pytest.mark.parametrize("support, rigid", [("line", 1), ("point", 3)])
def test_a_pin_leaves_its_rigid_rotations_as_rigid_body_modes(support, rigid):
    """The line pin X = 0, Y = 0 is a revolute joint about Z; the point pin a spherical one."""
    # measured [10, 2, 2]: rigid |f| <= 3.2e-6 Hz; next: line pin 0.17739 Hz out-of-plane bending,
    # point pin 0.81462 Hz (pinned-free beam, beta L = 3.9266: 0.81787 Hz, -0.40 %)
    result = modal(SCENE2, (10, 2, 2), modes=rigid + 1, support=support)[0]
    names = [m.name for m in result.modes]
    assert names[:rigid] == ["rigid body"] * rigid
    assert names[rigid] != "rigid body" and result.modes[rigid].frequency_hz > 0.01
    assert all(abs(m.frequency_hz) < 1e-4 for m in result.modes[:rigid])
    if support == "point":
        pinned_free = euler_bernoulli(1, *SCENE2[:2], *SCENE2[3:]) * (3.9266 / BETA_L[0]) ** 2
        assert result.modes[rigid].frequency_hz / pinned_free == pytest.approx(0.9960, abs=2e-3)


# -- the run: scene, command line, MPI -------------------------------------------------------------
def run_modal(*overrides):
    from scene import load_scene
    from reference_fem.run import run_scene
    return run_scene(load_scene(CANTILEVER, ["analysis.type=modal", "reference.grading=1", *overrides]))


def test_a_free_beam_reports_its_six_rigid_body_modes():
    # measured [10, 2, 2]: rigid |f| <= 4.4e-6 Hz; first flexible 1.18069 Hz (free-free Euler-Bernoulli,
    # beta L = 4.73004: 1.18693 Hz, -0.53 %), the in-plane/out-of-plane pair
    result = run_modal("supports.clamp=false", "reference.divisions=[10,2,2]", "analysis.modes=8")
    classes = [m["class"] for m in result["modes"]]
    assert classes == ["rigid body"] * 6 + ["in-plane bending", "out-of-plane bending"]
    free_free = euler_bernoulli(1, *SCENE2[:2], *SCENE2[3:]) * (4.73004 / BETA_L[0]) ** 2
    assert result["frequencies_hz"][6] / free_free == pytest.approx(0.9947, abs=2e-3)


def test_the_modal_result_has_the_fields_of_a_run():
    result = run_modal("reference.divisions=[10,1,1]", "analysis.modes=3")
    assert result["converged"] and result["analysis"] == "modal"
    assert result["tip_displacement"] == [0.0, 0.0, 0.0] and result["dofs"] > 0
    assert result["frequencies_hz"] == sorted(result["frequencies_hz"]) and len(result["modes"]) == 3
    mode = result["modes"][0]
    assert set(mode) == {"frequency_hz", "class", "shares", "samples"}
    assert len(mode["samples"]) == 55 and sum(mode["shares"].values()) == pytest.approx(1.0)
    assert {"mesh_s", "jit_s", "solve_s", "output_s"} <= set(result["timings"])
    assert result["provenance"]["machine"]["mpi_ranks"] == 1


def _cli(prefix, *overrides, json=False):
    argv = [*prefix, sys.executable, "-m", "reference_fem", "run", CANTILEVER, "--set", "analysis.type=modal",
            "--set", "reference.grading=1", *[a for o in overrides for a in ("--set", o)],
            *(["--json"] if json else [])]
    return subprocess.run(argv, cwd=ROOT, env=MPI_ENV, capture_output=True, text=True, timeout=300)


def test_the_command_line_summary_and_a_request_that_cannot_be_met():
    done = _cli([], "reference.divisions=[10,1,1]", "analysis.modes=2")
    assert done.returncode == 0, done.stderr[-2000:]
    assert "lowest 2 natural frequencies: 0.18" in done.stdout and "Hz in-plane bending" in done.stdout
    done = _cli([], "reference.divisions=[1,1,1]", "reference.element=q1", "analysis.modes=13")
    assert done.returncode == 2 and done.stdout == ""
    assert done.stderr.strip().splitlines() == ["reference-fem: error: analysis.modes: 13 modes asked, but the "
                                                "supported mesh has only 12 free displacement unknowns; "
                                                "ask fewer or refine"]


@pytest.mark.mpi
@pytest.mark.skipif(shutil.which("mpirun") is None, reason="mpirun is not installed")
def test_serial_and_two_ranks_give_the_same_modes():
    import json
    overrides = ("reference.divisions=[20,2,2]", "analysis.modes=10", "reference.element=q2-dpc1")
    runs = []
    for prefix in ([], ["mpirun", "-n", "2", "--oversubscribe"]):
        done = _cli(prefix, *overrides, json=True)
        assert done.returncode == 0, done.stderr[-2000:]
        runs.append(json.loads(done.stdout.strip().splitlines()[-1]))
    serial, parallel = runs
    assert parallel["provenance"]["machine"]["mpi_ranks"] == 2 and serial["dofs"] == parallel["dofs"]
    assert parallel["frequencies_hz"] == pytest.approx(serial["frequencies_hz"], rel=1e-9)
    assert [m["class"] for m in parallel["modes"]] == [m["class"] for m in serial["modes"]]
    for a, b in zip(serial["modes"], parallel["modes"]):           # the same shapes, the same sign
        assert np.allclose(a["samples"], b["samples"], rtol=1e-6, atol=1e-8 * np.abs(a["samples"]).max())


def test_more_modes_than_free_unknowns_is_a_scene_error():
    from scene import SceneError
    with pytest.raises(SceneError, match="analysis.modes.*12 free displacement unknowns"):
        modal(SCENE2, (1, 1, 1), "q1", modes=13)
    assert len(modal(SCENE2, (1, 1, 1), "q1", modes=12)[0].modes) == 12
