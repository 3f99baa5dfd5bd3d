"""The solid cantilever: beam theory, locking, mixed = displacement form, refinement.

All cases are small (at most a few thousand DOFs) so the suite stays fast;
the converged runs are in results/reference/.
"""
import os

import numpy as np
import pytest

from reference_helpers import SCENES, needs_dolfinx

pytestmark = [pytest.mark.solid, needs_dolfinx]
CANTILEVER = os.path.join(SCENES, "cantilever.toml")


def run(*overrides):
    from scene import load_scene
    from reference_fem.run import run_scene
    return run_scene(load_scene(CANTILEVER, list(overrides)))


def beam_theory_tip(scene_density=7.2, L=1.0, h=0.04, mu10=1e6, k=1e9):
    """Timoshenko cantilever under a uniform load q = rho g A (Euler-Bernoulli + shear)."""
    G = 2 * mu10
    E = 9 * k * G / (3 * k + G)
    nu = (3 * k - 2 * G) / (2 * (3 * k + G))
    A, I = h * h, h ** 4 / 12
    q = scene_density * 9.81 * A
    kappa = 10 * (1 + nu) / (12 + 11 * nu)
    return q * L ** 4 / (8 * E * I) + q * L ** 2 / (2 * kappa * G * A)


SMALL = ["material.density=7.2", "reference.load_steps=1", "reference.grading=1"]   # q L^3/(EI) = 0.18: linear


@pytest.fixture(scope="module")
def small_deflection():
    return {element: run(*SMALL, f"reference.element={element}", f"reference.divisions={div}")
            for element, div in (("q2-q1", "[20,2,2]"), ("q2-dpc1", "[20,2,2]"), ("q1-dg0", "[40,4,4]"),
                                 ("q1", "[40,4,4]"))}


def test_mixed_quadratic_elements_match_beam_theory(small_deflection):
    theory = beam_theory_tip()
    for element in ("q2-q1", "q2-dpc1"):
        result = small_deflection[element]
        assert result["converged"]
        assert -result["tip_displacement"][1] == pytest.approx(theory, rel=0.02), element
        assert abs(result["tip_displacement"][2]) < 1e-9


def test_displacement_only_linear_hex_locks(small_deflection):
    theory = beam_theory_tip()
    locked = -small_deflection["q1"]["tip_displacement"][1]
    mean_dilatation = -small_deflection["q1-dg0"]["tip_displacement"][1]
    # measured: q1 0.51, q1-dg0 0.88 of beam theory on [40, 4, 4]
    assert locked < 0.6 * theory                          # volumetric locking: far too stiff
    assert mean_dilatation > 0.85 * theory                # the DG0 pressure removes it, up to
    assert mean_dilatation - locked > 0.3 * theory        # Q1's own bending error on this mesh


def test_mixed_form_has_the_penalty_energy_and_pressure():
    """On a compressible case (k = 3 mu10, nu ~ 0.2) the mixed Q2/Q1 and the
    displacement-only Q2 element solve the same energy: same tip, and the mixed
    pressure is k (J - 1)."""
    import ufl
    from scene import load_scene
    from dolfinx import fem
    from reference_fem.formulation import DeadLoad, Discretization
    from reference_fem.materials import Material
    from reference_fem.mesh import beam_mesh
    from reference_fem.run import supports
    from reference_fem.statics import StaticSolver

    energies, tips = {}, {}
    for element in ("q2-q1", "q2"):
        scene = load_scene(CANTILEVER, ["material.k=3e6", "material.density=72", "reference.divisions=[10,2,2]",
                                        f"reference.element={element}"])
        disc = Discretization(beam_mesh(scene), element, Material.from_scene(scene["material"]), 4)
        bcs, _ = supports(disc, scene)
        solver = StaticSolver(disc, bcs, DeadLoad.from_scene(scene), scene["analysis"], 5)
        assert solver.solve().converged
        comm = disc.mesh.comm
        energies[element] = comm.allreduce(fem.assemble_scalar(fem.form(solver.energy)))
        from reference_fem.probes import PointSet
        tips[element] = PointSet(disc, [[1.0, 0.0, 0.0]]).displacement()[0]
        if disc.mixed:
            u, p = ufl.split(disc.w)
            J = ufl.det(ufl.Identity(3) + ufl.grad(u))
            k = disc.material.k
            # p is k (J - 1) in the discrete sense: its L2 projection onto the pressure space
            # (pointwise the two differ by the interpolation error of J, which is discontinuous)
            from dolfinx.fem.petsc import LinearProblem
            Q = disc.Q
            r, q = ufl.TrialFunction(Q), ufl.TestFunction(Q)
            projected = LinearProblem(r * q * disc.dx, k * (J - 1) * q * disc.dx,
                                      petsc_options={"ksp_type": "preonly", "pc_type": "lu"}).solve()
            p_h = disc.pressure()
            assert np.max(np.abs(p_h.x.array - projected.x.array)) < 1e-6 * np.max(np.abs(projected.x.array))
            # the pressure equation holds weakly: int (J - 1 - p/k) q dV = 0 for q = 1
            assert abs(fem.assemble_scalar(fem.form((J - 1 - p / k) * disc.dx))) < 1e-10
    assert np.allclose(tips["q2-q1"], tips["q2"], rtol=0.01, atol=1e-6)
    assert energies["q2-q1"] == pytest.approx(energies["q2"], rel=0.01)
    assert energies["q2"] < 0


def test_refinement_under_self_weight_converges():
    """The hard case (SPEC 8) on three meshes refined along the beam: the
    changes shrink level by level, for dx and dy."""
    from scene import load_scene
    from reference_fem.convergence import converge
    table = converge(load_scene(CANTILEVER, ["reference.divisions=[4,2,2]"]), levels=3, refine="x")
    assert all(row["converged"] for row in table["levels"])
    changes = [row["change"] for row in table["levels"][1:]]
    for c in (0, 1):
        assert abs(changes[1][c]) < 0.5 * abs(changes[0][c])
    tip = table["levels"][-1]["tip_displacement"]
    assert -1.0 < tip[0] < -0.5 and -1.0 < tip[1] < -0.5       # SPEC 8: almost a metre in X and Y
    assert table["reference"]["dx"]["richardson"] and table["reference"]["dy"]["richardson"]
