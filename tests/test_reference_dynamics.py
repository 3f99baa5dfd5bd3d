"""Short dynamic runs: the falling rubber cantilever and the pendulum with base motion."""
import os

import numpy as np
import pytest

from reference_helpers import SCENES, needs_dolfinx

pytestmark = [pytest.mark.solid, needs_dolfinx]


def run(scene, *overrides):
    from scene import load_scene
    from reference_fem.run import run_scene
    return run_scene(load_scene(os.path.join(SCENES, scene), list(overrides)))


def test_rubber_cantilever_starts_falling_freely():
    """In the first milliseconds the tip falls as a free body, -g t^2 / 2 (the
    bending wave from the clamp has not arrived)."""
    result = run("rubber_cantilever.toml", "analysis.end_time=0.01", "analysis.output_step=0.005",
                 "reference.divisions=[20,1,1]", "reference.adaptive=true")
    assert result["converged"], result["message"]
    series = result["time_series"]
    assert series["t"] == pytest.approx([0.0, 0.005, 0.01])
    dy = np.array(series["tip_displacement"])[:, 1]
    assert dy[0] == 0.0
    assert dy[-1] == pytest.approx(-9.81 * 0.01 ** 2 / 2, rel=0.05)
    assert result["statistics"]["steps"] >= 2 and result["newton_iterations"] > 0
    assert len(result["statistics"]["rejections"]) == result["statistics"]["rejected_steps"]
    # the smallest det F at any quadrature point: exactly 1 at rest, and close to 1
    # in the free fall (a nearly rigid translation) but no longer exactly
    min_j = series["min_J"]
    assert len(min_j) == 3 and min_j[0] == 1.0
    assert 0.99 < min_j[-1] < 1.0


def test_pendulum_pin_line_and_point_agree_and_base_moves():
    common = ("analysis.end_time=0.04", "analysis.output_step=0.02", "reference.divisions=[8,2,2]",
              "lines.0.times=[0.02]", "reference.time_step=2e-3")
    line = run("pendulum.toml", *common, "reference.pin=line")
    point = run("pendulum.toml", *common, "reference.pin=point")
    assert line["converged"] and point["converged"]
    tip_line = np.array(line["time_series"]["tip"])
    tip_point = np.array(point["time_series"]["tip"])
    assert tip_line[0] == pytest.approx([1.0, 0.0, 0.0])        # "position" probe: X + u
    # the pendulum's output is the tip's vertical position; X differs by the local
    # compliance around the single pinned node (a point constraint is singular in 3D)
    assert np.allclose(tip_line[:, 1], tip_point[:, 1], atol=1e-5)
    assert np.allclose(tip_line[:, 0], tip_point[:, 0], atol=1e-3)
    assert tip_line[-1][1] < -1e-3                               # it falls
    assert len(line["time_series"]["J_A"]) == 3 and abs(line["time_series"]["J_A"][-1] - 1) < 0.01
    profile = line["lines"]["J_AB"]
    assert profile["times"] == pytest.approx([0.02]) and len(profile["values"][0]) == 21


@pytest.mark.parametrize("scene, divisions", [("rubber_cantilever.toml", "[6,1,1]"), ("pendulum.toml", "[6,2,2]")])
def test_initial_acceleration_solves_the_mass_system_with_the_supports_at_rest(scene, divisions):
    """a_0 from M a_0 = f_ext with a_0 = 0 on the supports, checked against a
    SciPy solve of the same assembled matrices on the free dofs."""
    import scipy.sparse as sp
    import scipy.sparse.linalg as sla
    import ufl
    from dolfinx.fem import petsc as fem_petsc
    from mpi4py import MPI

    from scene import load_scene
    from reference_fem.dynamics import DynamicSolver
    from reference_fem.formulation import DeadLoad, Discretization, compile_form
    from reference_fem.materials import Material
    from reference_fem.mesh import beam_mesh
    from reference_fem.run import supports

    scene = load_scene(os.path.join(SCENES, scene), [f"reference.divisions={divisions}"])
    disc = Discretization(beam_mesh(scene, MPI.COMM_SELF), "q2-q1", Material.from_scene(scene["material"]), 4)
    bcs, _ = supports(disc, scene)
    g = scene["gravity"]["acceleration"]
    solver = DynamicSolver(disc, bcs, DeadLoad.from_scene(scene), scene["analysis"], scene["reference"],
                           lambda t: None)
    (a, _), (v, _) = ufl.TrialFunctions(disc.W), ufl.TestFunctions(disc.W)
    rho = disc.material.density
    M = fem_petsc.assemble_matrix(compile_form(rho * ufl.inner(a, v) * disc.dx))
    M.assemble()
    M = sp.csr_matrix(M.getValuesCSR()[::-1])
    f = fem_petsc.assemble_vector(compile_form(rho * ufl.dot(ufl.as_vector(g), v) * disc.dx)).array
    fixed = np.concatenate([bc.dof_indices()[0] for bc in bcs])
    free = np.setdiff1d(disc.u_dofs, fixed)
    expected = np.zeros(len(f))
    expected[free] = sla.spsolve(M[free][:, free].tocsc(), f[free])
    a0 = solver.a_n.x.array
    assert np.abs(a0[fixed]).max() == 0.0
    assert np.allclose(a0[disc.u_dofs], expected[disc.u_dofs], rtol=0, atol=1e-9 * np.abs(g).max())
    assert np.abs(a0[disc.p_dofs]).max() < 1e-12 * np.abs(g).max()
