"""Small-deflection cantilever under a tip force against Euler-Bernoulli theory.

Expected ratio delta / delta_EB, derived in docs/ancf.md ("What one layer can
represent"): each layer of this element keeps its transverse strains constant
over its own height and width, and the relaxed penalty (sri, F-bar) enforces
the volume constraint only on the layer's centre line or element mean.  For
NoL equal layers the bending stiffness is then

    EI_eff = E sum_i A_i y_i^2 + (4/3) G sum_i I_i ,

so delta / delta_EB = E NoL^2 / (E (NoL^2 - 1) + 4 G / 3), with
E = 9 K G / (3 K + G): 2.249, 1.161, 1.066 for NoL = 1, 2, 3 at K/G = 500
(incompressible limit 9/4, 36/31, 81/76).  With the clamp holding the
cross-section, the layered beams have a boundary layer of one element, so
they converge to the ratio at first order in the element length: we compare
the Richardson extrapolation of 32 and 64 elements.  ``full`` locks.
"""
import pytest

from ancf.run import run_scene

from ancf_helpers import scene

L, H = 1.0, 0.01                    # L / h = 100: shear deformation is 1e-4 of bending
G, K = 2.0e6, 1.0e9                 # NH mu10 = 1 MPa, the scenes' penalty
E = 9 * K * G / (3 * K + G)
INERTIA = H**4 / 12
FORCE = 1e-5 * 3 * E * INERTIA / L**3          # delta_EB / L = 1e-5
DELTA_EB = FORCE * L**3 / (3 * E * INERTIA)


def expected_ratio(layers):
    return E * layers**2 / (E * (layers**2 - 1) + 4 * G / 3)


def tip_ratio(treatment, layers, elements):
    s = scene("cantilever", f"beam.height={H}", f"beam.width={H}", f"beam.layers={layers}",
              f"beam.elements={elements}", f"locking.treatment={treatment}", "gravity.enabled=false",
              "analysis.load_steps=1", loads=[{"at": ["L", 0, 0], "force": [0, -FORCE, 0]}])
    result = run_scene(s)
    assert result["converged"], result["message"]
    return -result["tip_displacement"][1] / DELTA_EB


@pytest.mark.parametrize("treatment", ["sri", "fbar-constant", "fbar-linear", "fbar-quadratic", "fbar-cubic"])
@pytest.mark.parametrize("layers", [1, 2, 3])
def test_relaxed_penalty_ratio_to_beam_theory(treatment, layers):
    coarse, fine = tip_ratio(treatment, layers, 32), tip_ratio(treatment, layers, 64)
    expected = expected_ratio(layers)
    if layers == 1:                                   # no boundary layer: second order, already there
        assert fine == pytest.approx(expected, rel=2e-4)
        return
    assert abs(fine - expected) < abs(coarse - expected)       # converging, from below
    assert fine < expected
    # fbar-constant averages the linearly varying moment over each element: a little stiffer
    tolerance = 3e-3 if treatment == "fbar-constant" else 1e-3
    assert 2 * fine - coarse == pytest.approx(expected, rel=tolerance)


@pytest.mark.parametrize("layers", [1, 3])
def test_full_integration_locks(layers):
    ratio = tip_ratio("full", layers, 32)
    assert ratio < 0.1 * expected_ratio(layers)         # 0.006 and 0.05: "far too stiff"
