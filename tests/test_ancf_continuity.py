"""Layer ties over the whole interface: ``surface`` and ``surface-shear``.

What each rule ties, and why, is in :func:`ancf.model.constraints._tangent_ties` and
docs/ancf.md "Ties across the width".  The kinematic tests evaluate each
layer's own field on both sides of every interface, independently of the tie
code; the stiffness tests quote what was measured (scene 3, the rubber strip
5 mm x 7 mm, unless said otherwise).
"""
from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from ancf.model.beam import LayeredBeam
from ancf.model.constraints import Constraints, NullSpace, layer_ties
from ancf.run.modal import run_modal
from ancf.model import StaticProblem, build_model
from ancf.solvers.statics import StaticOptions, solve_static
from scene import CONTINUITY, load_scene
from scene.progress import bar

from ancf_helpers import SCENES, scene

# a 3 x 2 grid: interfaces across the height and across the width, three stations per sub-beam
GRID = LayeredBeam(1.0, 0.09, 0.05, elements=3, layers_y=3, layers_z=2)
ACROSS = np.linspace(-0.5, 0.5, 5)        # sample points across an interface, in units of its size


def admissible(beam, continuity, seed=0, size=0.1):
    """(constraints, null space, slot array of a random admissible state: e_ref + T q)."""
    c = Constraints()
    layer_ties(c, beam, continuity)
    ns = NullSpace(c, beam.n_slots, beam.reference_slots())
    q = size * np.random.default_rng(seed).standard_normal(ns.n_free)
    return c, ns, (beam.reference_slots().ravel() + ns.expand(q)).reshape(-1, 3)


def interface_gaps(beam, X):
    """r_lower - r_upper at every station of every interface at the points ACROSS it, from
    each sub-beam's own field: (interface, station, point, 3) and each interface's
    transverse tangent (2: Z, an interface across the height; 1: Y, across the width)."""
    hl, wl, nz, l = beam.layer_height, beam.layer_width, beam.layers_z, beam.element_length
    gaps, tangents = [], []
    for b in range(beam.n_beams):
        iy, iz = divmod(b, nz)
        pairs = []
        if iy + 1 < beam.layers_y:
            pairs.append((b + nz, 2, lambda s: ((hl / 2, s * wl), (-hl / 2, s * wl))))
        if iz + 1 < nz:
            pairs.append((b + 1, 1, lambda s: ((s * hl, wl / 2), (s * hl, -wl / 2))))
        for other, tangent, points in pairs:
            per_station = []
            for n in range(beam.n_nodes):
                j, x = (0, 0.0) if n == 0 else (n - 1, l)
                row = []
                for s in ACROSS:
                    lo, up = points(s)
                    values = [w @ X[slots] for slots, w in
                              (beam.local_operator(sub * beam.elements + j, (x, *yz))
                               for sub, yz in ((b, lo), (other, up)))]
                    row.append(values[0] - values[1])
                per_station.append(row)
            gaps.append(per_station)
            tangents.append(tangent)
    return np.array(gaps), tangents


def test_surface_ties_close_every_interface_over_its_whole_width():
    """``surface``: r + (+-h_l/2) r_y + z r_z is linear across the interface, so position and
    r_z tied at a station make it continuous at every z (and with r_y across the width).
    ``position`` alone leaves it open away from the centre line (measured: at least
    8.9e-4 m at the edges, for a random state of size 0.1 on interfaces 25 and 30 mm wide)."""
    _, _, X = admissible(GRID, "surface")
    gaps, _ = interface_gaps(GRID, X)
    assert np.abs(gaps).max() < 1e-14
    _, _, X = admissible(GRID, "position")
    gaps, _ = interface_gaps(GRID, X)
    centre = ACROSS.size // 2
    assert np.abs(gaps[:, :, centre]).max() < 1e-14
    assert np.linalg.norm(gaps[:, :, 0], axis=-1).min() > 1e-4        # open at the edges


def test_surface_shear_frees_only_the_stretch_along_the_interface():
    """``surface-shear``: continuous in all but the transverse tangent's own component (Z
    across the height, Y across the width) at every point, that one at the centre line
    only -- the layers keep their own width strain (Poisson contraction; measured: at
    least 2.5e-4 m at the edges in that component)."""
    _, _, X = admissible(GRID, "surface-shear")
    gaps, tangents = interface_gaps(GRID, X)
    for gap, tangent in zip(gaps, tangents):
        tied = [a for a in range(3) if a != tangent]
        assert np.abs(gap[..., tied]).max() < 1e-14
        assert np.abs(gap[:, ACROSS.size // 2, tangent]).max() < 1e-14
        assert np.abs(gap[:, 0, tangent]).min() > 1e-4


def homogeneous(beam, F, c):
    """The slot array of r -> F r + c applied to the reference (a rigid motion for F a rotation)."""
    X = beam.reference_slots().reshape(-1, 4, 3).copy()
    X[:, 0] = X[:, 0] @ F.T + c
    X[:, 1:] = X[:, 1:] @ F.T
    return X.reshape(-1, 3)


@pytest.mark.parametrize("continuity", CONTINUITY)
def test_rigid_motions_and_homogeneous_deformations_are_admissible(continuity):
    """Patch test: every rule keeps rigid-body motions and homogeneous deformations in the
    null space (u = T q reproduces them from their own free coordinates)."""
    _, ns, _ = admissible(GRID, continuity)
    rng = np.random.default_rng(1)
    reference = GRID.reference_slots().ravel()
    for F in (Rotation.from_rotvec([0.7, -1.1, 0.4]).as_matrix(), np.eye(3) + 0.2 * rng.standard_normal((3, 3))):
        u = homogeneous(GRID, F, rng.standard_normal(3)).ravel() - reference
        assert np.abs(ns.expand(ns.free_values(u)) - u).max() < 1e-13 * np.abs(u).max()


def test_surface_shear_ties_are_invariant_under_rotations_about_z_only():
    """The rule ties global components, so it is exact for large rotations about Z (the
    scenes' planar bending) and not invariant under others: an admissible state rotated
    by 1 rad about Z stays admissible, about X it does not (it had different width
    strains in its layers, which a rotation about X turns into Y components)."""
    beam = LayeredBeam(1.0, 0.09, 0.05, elements=3, layers_y=3)
    _, ns, X = admissible(beam, "surface-shear")
    reference = beam.reference_slots().ravel()

    def defect(axis):
        R = Rotation.from_rotvec(np.eye(3)[axis]).as_matrix()
        Y = X.reshape(-1, 4, 3) @ R.T
        u = Y.ravel() - reference
        return np.abs(ns.expand(ns.free_values(u)) - u).max()
    assert defect(2) < 1e-13
    assert defect(0) > 1e-3


# --------------------------------------------------------------------------
# Stiffness: modal ratios to beam theory (SPEC 9) and the small-load bending ratio

def modal(layers, continuity, scene_name="rubber_cantilever", elements=16):
    s = load_scene(SCENES / f"{scene_name}.toml",
                   ["analysis.type=modal", "analysis.modes=30", "locking.treatment=sri",
                    f"beam.elements={elements}", f"beam.layers={layers}", f"beam.continuity={continuity}"])
    result = run_modal(s, bar(1.0, "", "", False))
    return s, {kind: next((m["frequency_hz"] for m in result["modes"] if m["class"] == kind), None)
               for kind in ("in-plane bending", "out-of-plane bending", "torsion", "axial", "cross-section")}


def beam_theory(s):
    """Euler-Bernoulli in- and out-of-plane, Saint-Venant torsion (E = 3G, SPEC 9)."""
    b, m = s["beam"], s["material"]
    L, h, w, rho, G = b["length"], b["height"], b["width"], m["density"], 2 * (m["mu10"] + m["mu01"])
    a, c = max(h, w), min(h, w)
    J = a * c**3 / 3 * (1 - 192 / np.pi**5 * (c / a) * sum(np.tanh(n * np.pi * a / (2 * c)) / n**5
                                                           for n in range(1, 60, 2)))
    I_p = (w * h**3 + h * w**3) / 12

    def bending(inertia):
        return 1.87510**2 / (2 * np.pi * L**2) * np.sqrt(3 * G * inertia / (rho * h * w))
    return {"in-plane bending": bending(w * h**3 / 12), "out-of-plane bending": bending(h * w**3 / 12),
            "torsion": np.sqrt(G * J / (rho * I_p)) / (4 * L), "no-warping": np.sqrt(I_p / J)}


def test_surface_shear_stiffens_torsion_and_leaves_bending_alone():
    """Three layers, scene 3.  ``position``: torsion 0.946 of Saint-Venant and a spurious
    cross-section mode above it (test_ancf_modal).  ``surface-shear`` ties the layers'
    warping slopes r_z . X together, so the section cannot warp: torsion tends to
    sqrt(I_p / J_t) = 1.1488 of Saint-Venant, one layer's value.  Measured (relative to
    it): +5.9e-3, +2.6e-3, +1.25e-3, +6.0e-4 at 8, 16, 32, 64 elements -- first order
    (the clamp holds each layer's section: a boundary layer of one element, as in
    bending), Richardson of 32 and 64 -3.9e-5; no cross-section mode below the axial one
    from 32 elements on.  Bending (32 elements): in-plane 0.98582 = position's to 2e-10
    (a planar state has r_z along Z, which the new ties do not touch); out-of-plane
    0.66668 = one layer's to 4e-11 (no tie across the height can stiffen it: one layer's
    deformations satisfy them all).  Required: the torsion error halves (ratio in
    [1.8, 2.3]) and extrapolates within 3e-4, position's torsion below 0.95, in-plane equal
    to position's (1e-8) and below 1, out-of-plane equal to one layer's (1e-8)."""
    errors = []
    for n in (32, 64):
        s, tied = modal(3, "surface-shear", elements=n)
        theory = beam_theory(s)
        errors.append(tied["torsion"] / theory["torsion"] / theory["no-warping"] - 1.0)
        assert tied["cross-section"] is None or tied["cross-section"] > tied["axial"]
    assert 1.8 < errors[0] / errors[1] < 2.3, errors
    assert abs(2 * errors[1] - errors[0]) < 3e-4, errors
    s, tied = modal(3, "surface-shear", elements=32)
    _, plain = modal(3, "position", elements=32)
    _, one = modal(1, "position", elements=32)
    assert plain["torsion"] / theory["torsion"] < 0.95
    assert tied["in-plane bending"] == pytest.approx(plain["in-plane bending"], rel=1e-8)
    assert tied["in-plane bending"] < theory["in-plane bending"]
    assert tied["out-of-plane bending"] == pytest.approx(one["out-of-plane bending"], rel=1e-8)


def bending_ratio(layers, continuity, elements):
    """Small-load tip deflection over Euler-Bernoulli (docs/ancf.md: L/h = 100, NH, sri)."""
    G, K, h, force = 2e6, 1e9, 0.01, 1.5e-7
    s = scene("cantilever", f"beam.height={h}", f"beam.width={h}", f"beam.layers={layers}",
              f"beam.elements={elements}", f"beam.continuity={continuity}", "locking.treatment=sri",
              "gravity.enabled=false", "analysis.load_steps=1",
              loads=[{"at": ["L", 0, 0], "force": [0, -force, 0]}])
    model = build_model(s)
    result = solve_static(StaticProblem(model), model.initial_free_coordinates(), StaticOptions.from_scene(s))
    assert result.converged, result.message
    slots, w = model.beam.point_operator([1.0, 0.0, 0.0])
    E = 9 * K * G / (3 * K + G)
    return -(w @ model.coordinates(result.q).reshape(-1, 3)[slots])[1] / (force / (3 * E * h**4 / 12))


def test_surface_ties_put_in_plane_bending_in_plane_strain():
    """``surface`` gives all layers of a station one r_z, hence one width strain: in in-plane
    bending the layers' offsets bend with the plane-strain modulus E / (1 - nu^2) (4G in
    the incompressible limit) instead of E, so delta / delta_EB = E NoL^2 / (E (NoL^2 - 1)
    / (1 - nu^2) + 4G/3) (the derivation of docs/ancf.md with the offset term changed),
    0.8110 for NoL 3 at K/G = 500.  Measured: 0.78966, 0.80032 at 32, 64 elements
    (position 1.0377, 1.0516); Richardson 0.81098.  Required: converging from below, the
    extrapolation within 1e-3; ``surface-shear`` equal to ``position`` (1e-9)."""
    G, K, n = 2e6, 1e9, 3
    E, nu = 9 * K * G / (3 * K + G), (3 * K - 2 * G) / (2 * (3 * K + G))
    expected = E * n**2 / (E / (1 - nu**2) * (n**2 - 1) + 4 * G / 3)
    coarse, fine = bending_ratio(n, "surface", 32), bending_ratio(n, "surface", 64)
    assert coarse < fine < expected
    assert 2 * fine - coarse == pytest.approx(expected, abs=1e-3)
    assert bending_ratio(n, "surface-shear", 32) == pytest.approx(bending_ratio(n, "position", 32), rel=1e-9)
