"""Hard cases of the solid reference: whole load in one step, refused states, a run through the whip."""
import os

import numpy as np
import pytest

from reference_helpers import SCENES, needs_dolfinx

pytestmark = [pytest.mark.solid, pytest.mark.hard, needs_dolfinx]
CANTILEVER = os.path.join(SCENES, "cantilever.toml")


def run(*overrides):
    from scene import load_scene
    from reference_fem.run import run_scene
    return run_scene(load_scene(CANTILEVER, list(overrides)))


def test_whole_gravity_in_one_step_is_reached_by_cut_back():
    fine = run("reference.divisions=[6,1,1]", "reference.load_steps=10")
    one = run("reference.divisions=[6,1,1]", "reference.load_steps=1")
    assert fine["converged"] and one["converged"]
    assert one["statistics"]["rejected_steps"] >= 1          # the full step alone fails ...
    assert np.allclose(one["tip_displacement"], fine["tip_displacement"], rtol=1e-7, atol=1e-9)


def test_a_failed_solve_returns_no_numbers():
    """A load far beyond what the mesh can follow within a few increments: the run
    says it did not converge, why, and gives no tip value."""
    result = run("reference.divisions=[4,1,1]", "gravity.acceleration=[0.0, -1.0e5, 0.0]",
                 "analysis.max_load_steps=4")
    assert result["converged"] is False
    assert result["tip_displacement"] is None and result["probes"] == {}
    assert "load stepping stopped" in result["message"] or "increment below" in result["message"]


def test_inverting_the_material_is_refused():
    """Compressing a block to a negative length: no admissible state exists, and
    Newton refuses rather than evaluating J^(-2/3) of a negative J."""
    import ufl
    from dolfinx import fem
    from dolfinx.mesh import locate_entities_boundary
    from petsc4py import PETSc
    from reference_fem.formulation import Discretization
    from reference_fem.materials import Material
    from reference_fem.mesh import box_mesh
    from reference_fem.newton import Newton

    disc = Discretization(box_mesh(1.0, 1.0, 1.0, (1, 1, 1)), "q2-q1",
                          Material("neo-hookean", 1e8, 1000.0, {(1, 0): 1e6}), 4)
    U = disc.U
    left = locate_entities_boundary(disc.mesh, 2, lambda x: np.isclose(x[0], 0.0))
    right = locate_entities_boundary(disc.mesh, 2, lambda x: np.isclose(x[0], 1.0))
    bcs = [fem.dirichletbc(PETSc.ScalarType(0.0), fem.locate_dofs_topological(U.sub(0), 2, left), U.sub(0)),
           fem.dirichletbc(PETSc.ScalarType(-1.2), fem.locate_dofs_topological(U.sub(0), 2, right), U.sub(0))]
    residual = ufl.derivative(disc.energy_density(disc.w) * disc.dx, disc.w, ufl.TestFunction(disc.W))
    outcome = Newton(disc, residual, bcs).solve(0.0)
    assert not outcome.converged
    assert "J <= 0" in outcome.message or "diverges" in outcome.message or "no convergence" in outcome.message


@pytest.mark.slow
def test_a_coarse_rubber_beam_runs_through_the_whip_when_its_unresolved_vibrations_are_damped(tmp_path,
                                                                                              monkeypatch):
    """The rubber cantilever on [30,2,2] at 1 ms (about 2 min): at the scenes' rho_inf = 0.9
    it stops near 0.89 s, where an unresolved vibration has grown until no step is admissible
    (docs/reference_fem.md, "Dissipation and the runs that stop"); at 0.5 it runs through the
    second with no step cut back (measured: 1000 steps, none rejected, smallest det F 0.30 at a
    corner quadrature point, largest nodal acceleration 490 m/s^2)."""
    from scene import load_scene
    from reference_fem.run import run_scene
    scene = load_scene(os.path.join(SCENES, "rubber_cantilever.toml"),
                       ["reference.divisions=[30,2,2]", "reference.time_step=1e-3", "reference.rho_inf=0.5"])
    result = run_scene(scene)
    stats = result["statistics"]
    assert result["converged"], result["message"]
    assert stats["end_time_reached"] == pytest.approx(1.0)
    assert stats["rejected_steps"] <= 10 and stats["min_step"] > 0.25e-3
    assert min(result["time_series"]["min_J"]) > 0.2
    tip = np.array(result["time_series"]["tip_displacement"])
    assert np.all(np.isfinite(tip)) and np.abs(tip[:, 2]).max() < 1e-9     # and it stays in its plane

    # Interrupted in the whip (at 0.86 s, where the [30,2,2] run at rho_inf 0.9 fails) and
    # resumed from its checkpoint, the run ends where the uninterrupted one ends (docs/ancf.md
    # "Long runs"; a signal is simulated by the request a signal handler makes).
    from scene import checkpoint, interruption
    after_step = checkpoint.LongRun.after_step

    def in_the_whip(self, t, state):
        if t >= 0.86:
            interruption.request()
        return after_step(self, t, state)
    monkeypatch.setattr(checkpoint.LongRun, "after_step", in_the_whip)
    try:
        stopped = run_scene(scene, checkpoint_dir=str(tmp_path))
    finally:
        interruption.reset()
    monkeypatch.setattr(checkpoint.LongRun, "after_step", after_step)
    assert stopped["status"] == "interrupted" and stopped["interrupted_at"] == pytest.approx(0.86)
    resumed = run_scene(scene, checkpoint_dir=str(tmp_path), resume=True)
    assert resumed["converged"] and resumed["resumed_from"]["time"] == pytest.approx(0.86)
    again = np.array(resumed["time_series"]["tip_displacement"])
    assert resumed["statistics"]["steps"] == stats["steps"]
    assert np.max(np.abs(again - tip)) <= 1e-9 * np.max(np.abs(tip))
