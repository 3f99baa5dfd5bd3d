"""The compiled element kernels (ancf.element.kernels) and the fixed-pattern sparse products
(ancf.model.assembly) give today's results to round-off.

The NumPy path of ancf.element.invariants (``ANCF_KERNELS=numpy``) is the reference: the
same mathematics summed in another order.  The bound 1e-12 of the largest entry
is ~1000 times the round-off measured between the two paths (at most 2.4e-15 for
the forces, 7e-16 for the tangents, 4e-16 for the energies, over every material,
treatment and beam below): any wrong term is of the order of the entries.
"""
import csv
import json
import os
from pathlib import Path

import numpy as np
import pytest
import scipy.sparse as sp

from ancf.element import kernels as kernels
from ancf.model.assembly import Congruence
from ancf.element.shape import CUBIC_SECTION, QUADRATIC_SECTION, WARPING_SECTION
from ancf.model.beam import LayeredBeam
from ancf.element.invariants import Kinematics
from ancf.model import build_model
from ancf.run import run_scene
from scene import TREATMENTS, resolve_scene

from ancf_helpers import elastic, random_rotation, rigid_displacement, scene

ROOT = Path(__file__).resolve().parents[1]
ROUNDOFF = 1e-12

BEAMS = {
    "1 layer": LayeredBeam(0.6, 0.04, 0.03, elements=3),
    "3 layers": LayeredBeam(0.6, 0.04, 0.03, elements=2, layers_y=3),
    "2x2 grid": LayeredBeam(0.6, 0.04, 0.03, elements=2, layers_y=2, layers_z=2),
    "quadratic section": LayeredBeam(0.6, 0.04, 0.03, elements=2, element=QUADRATIC_SECTION),
    "quadratic section, 2 layers": LayeredBeam(0.6, 0.04, 0.03, elements=2, layers_y=2, element=QUADRATIC_SECTION),
    "warping section": LayeredBeam(0.6, 0.04, 0.03, elements=2, element=WARPING_SECTION),
    "cubic section, 2 layers": LayeredBeam(0.6, 0.04, 0.03, elements=2, layers_y=2, element=CUBIC_SECTION),
}
CASES = [(m, t) for m in ("NH", "MR", "MR-general") for t in TREATMENTS] + [("SVK", "full")]

needs_numba = pytest.mark.skipif(kernels.njit is None, reason="numba is not installed")


def admissible_state(beam, seed):
    """A rigid rotation of 60 degrees plus random displacements of 3 % of the element size."""
    rng = np.random.default_rng(seed)
    u = rigid_displacement(beam, random_rotation(seed, angle=1.0), [0.1, -0.2, 0.3])
    return u + 0.03 * beam.element_length * rng.standard_normal(u.size)


def close(new, old):
    return np.abs(np.asarray(new) - np.asarray(old)).max() <= ROUNDOFF * np.abs(old).max()


def both_backends(monkeypatch, evaluate):
    """evaluate() on the NumPy path, then on the compiled one."""
    results = []
    for backend in ("numpy", "compiled"):
        monkeypatch.setattr(kernels, "BACKEND", backend)
        results.append(evaluate())
    return results


@needs_numba
@pytest.mark.skipif("ANCF_KERNELS" in os.environ, reason="ANCF_KERNELS chooses the backend of this run")
def test_the_compiled_kernels_are_the_default():
    beam = BEAMS["1 layer"]
    energy = elastic(beam, "NH", "sri")
    assert kernels.BACKEND == "compiled"
    assert Kinematics(beam.element_coordinates(np.zeros(beam.n_coordinates)), energy.volume, False).compiled


@needs_numba
@pytest.mark.parametrize("material,treatment", CASES)
@pytest.mark.parametrize("beam_name", list(BEAMS))
def test_energy_force_tangent_equal_the_numpy_path(monkeypatch, material, treatment, beam_name):
    beam = BEAMS[beam_name]
    energy = elastic(beam, material, treatment, k=5e8)
    u = admissible_state(beam, 3)
    old, new = both_backends(monkeypatch, lambda: energy.element_terms(u, 2))
    assert new[0] == pytest.approx(old[0], rel=ROUNDOFF, abs=0.0)
    assert close(new[1], old[1]) and close(new[2], old[2])
    if old[3] is not None:                                   # the penalty's constraint g, dg/de
        assert close(new[3].g, old[3].g) and close(new[3].dg, old[3].dg)
    (e0, f0), (e1, f1) = both_backends(monkeypatch, lambda: (energy.energy(u), energy.force(u)))
    assert e1 == pytest.approx(e0, rel=ROUNDOFF, abs=0.0) and close(f1, f0)


@needs_numba
@pytest.mark.parametrize("treatment", TREATMENTS)
@pytest.mark.parametrize("material", ["NH", "MR"])
@pytest.mark.parametrize("beam_name", ["3 layers", "quadratic section, 2 layers", "warping section",
                                       "cubic section, 2 layers"])
def test_tangent_with_a_carried_pressure_equals_the_numpy_path(monkeypatch, material, treatment, beam_name):
    beam = BEAMS[beam_name]
    energy = elastic(beam, material, treatment, k=5e8)
    u = admissible_state(beam, 4)
    constraint = energy.element_terms(u, 2)[3]
    pressure = constraint.pressure() * (1.0 + 0.1 * np.random.default_rng(5).standard_normal(constraint.g.shape))
    old, new = both_backends(monkeypatch, lambda: energy.evaluate_mixed(u, pressure))
    assert close(new[1], old[1]) and close(new[2].toarray(), old[2].toarray())


@needs_numba
def test_invariants_and_gradients_equal_the_numpy_path():
    beam = BEAMS["2x2 grid"]
    energy = elastic(beam, "MR", "full")
    E = beam.element_coordinates(admissible_state(beam, 6))
    for need_I2, only_J in ((True, False), (False, False), (False, True)):
        old = Kinematics(E, energy.volume, need_I2, only_J, backend="numpy")
        new = Kinematics(E, energy.volume, need_I2, only_J, backend="compiled")
        for name in ("d1", "dJ") + (("d2",) if need_I2 else ()):
            assert close(getattr(new.x, name), getattr(old.x, name))
        assert close(new.H, old.H) and close(new.b, old.b) and close(new.cof, old.cof)
        # dJ/de alone (the penalties' constraint, F-bar): the J row of b, on the compiled
        # path computed without the other rows and equal to it bit for bit
        alone = Kinematics(E, energy.volume, need_I2, only_J, backend="compiled").b_J
        assert np.array_equal(alone, new.b[..., -1, :]) and close(alone, old.b_J)


def test_reduction_on_a_fixed_pattern_equals_the_sparse_product():
    """T^T K T through the precomputed map equals scipy's product, for the tangent and the
    mass matrix of a tied 3-layer beam (two patterns, one Congruence) and for a second
    pattern with the same number of entries (which must not reuse the first's map)."""
    model = build_model(scene("cantilever", "beam.elements=4", "beam.layers=3", "beam.continuity=slope",
                              "analysis.type=dynamic"))
    ns = model.null_space
    u = admissible_state(model.beam, 7)
    K = model.elastic.evaluate(u)[2]
    P = sp.identity(K.shape[0], format="csr")[np.random.default_rng(8).permutation(K.shape[0])]
    permuted = (P @ K @ P.T).tocsr()
    assert permuted.nnz == K.nnz and not np.array_equal(permuted.indices, K.indices)
    for A in (K, model.mass, K, permuted):
        reference = (ns.Tt @ A @ ns.T).toarray()
        assert np.abs(ns.reduce_matrix(A).toarray() - reference).max() <= ROUNDOFF * np.abs(reference).max()
    congruence = Congruence(ns.T)
    congruence(K), congruence(2.0 * K)                    # equal index arrays, not the same ones
    assert len(congruence._plans) == 1


def recorded_case(material, treatment, layers):
    """The cantilever study's record of one case of its sweep `ancf` (results/cantilever/cases) and its
    row of results/cantilever/table_ancf.csv."""
    labels = {"material": material, "treatment": treatment, "layers": str(layers)}
    records = [json.loads(p.read_text()) for p in sorted((ROOT / "results/cantilever/cases").glob("*.json"))]
    record, = [r for r in records if r["sweep"] == "ancf" and r["labels"] == labels]
    with open(ROOT / "results/cantilever/table_ancf.csv") as f:
        row, = [r for r in csv.DictReader(f)
                if (r["material"], r["treatment"], r["layers"]) == (material, treatment, str(layers))]
    return record, row


@pytest.mark.parametrize("material,treatment,layers", [("NH", "sri", 1), ("MR", "fbar-linear", 2)])
def test_static_cantilever_tip_equals_the_record(material, treatment, layers):
    """Table 1 of the cantilever study, solved again: the tip equals the record to 1e-9
    (summation order only).  The CSV prints 6 digits, so the full-precision tip is the
    case record's, which the CSV row must show."""
    record, row = recorded_case(material, treatment, layers)
    result = run_scene(resolve_scene(record["result"]["resolved_scene"]))
    assert result["converged"]
    for a in range(2):
        tip, recorded = result["tip_displacement"][a], record["result"]["tip_displacement"][a]
        assert tip == pytest.approx(recorded, rel=1e-9, abs=0.0)
        assert float(row[f"tip_displacement.{a}"]) == pytest.approx(tip, rel=1e-5)
    # (not the Newton iterations: their count moves by one with round-off where a step ends
    # at the noise floor, e.g. 56 recorded and 57 by the recorded code itself for MR fbar-linear)
