"""Forces and tangents are exact derivatives of each treatment's own energy (SPEC section 3)."""
import numpy as np
import pytest

from ancf.element.shape import CUBIC_SECTION, QUADRATIC_SECTION, WARPING_SECTION
from ancf.model.beam import LayeredBeam

from ancf_helpers import COMBINATIONS, elastic, random_rotation, rigid_displacement


def large_deformation(beam, seed):
    """A rigid rotation of 70 degrees plus random displacements of 3 % of the element size."""
    rng = np.random.default_rng(seed)
    u = rigid_displacement(beam, random_rotation(seed, angle=1.2), [0.1, 0.2, -0.3])
    return u + 0.03 * beam.element_length * rng.standard_normal(u.size)


BEAMS = {
    "1 layer": LayeredBeam(0.6, 0.04, 0.03, elements=2),
    "2 layers": LayeredBeam(0.6, 0.04, 0.03, elements=2, layers_y=2),
    "2x2 grid": LayeredBeam(0.6, 0.04, 0.03, elements=1, layers_y=2, layers_z=2),
    "1 layer, quadratic section": LayeredBeam(0.6, 0.04, 0.03, elements=2, element=QUADRATIC_SECTION),
    "2 layers, quadratic section": LayeredBeam(0.6, 0.04, 0.03, elements=1, layers_y=2, element=QUADRATIC_SECTION),
    "1 layer, warping section": LayeredBeam(0.6, 0.04, 0.03, elements=2, element=WARPING_SECTION),
    "2 layers, warping section": LayeredBeam(0.6, 0.04, 0.03, elements=1, layers_y=2, element=WARPING_SECTION),
    "1 layer, cubic section": LayeredBeam(0.6, 0.04, 0.03, elements=2, element=CUBIC_SECTION),
}


@pytest.mark.parametrize("material,treatment", COMBINATIONS)
@pytest.mark.parametrize("beam_name", list(BEAMS))
def test_force_and_tangent_match_finite_differences(material, treatment, beam_name):
    beam = BEAMS[beam_name]
    energy = elastic(beam, material, treatment, k=5e7)
    rng = np.random.default_rng(11)
    u = large_deformation(beam, 5)
    U, Q, K = energy.evaluate(u)
    assert abs(K - K.T).max() <= 1e-12 * abs(K).max()
    for _ in range(2):
        d = rng.standard_normal(u.size)
        d /= np.linalg.norm(d)
        h = 1e-6 * beam.element_length
        dU = (energy.energy(u + h * d) - energy.energy(u - h * d)) / (2 * h)
        dQ = (energy.force(u + h * d) - energy.force(u - h * d)) / (2 * h)
        assert dU == pytest.approx(Q @ d, rel=1e-6)
        assert np.linalg.norm(dQ - K @ d) <= 1e-6 * np.linalg.norm(K @ d)
