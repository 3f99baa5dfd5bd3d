"""ANCF dynamics with generalized-alpha; Radau IIA has its own tests."""
import numpy as np
from scipy.integrate import solve_ivp

from ancf.solvers.generalized_alpha import DynamicOptions, integrate_generalized_alpha
from ancf.model import DynamicProblem, build_model
from ancf.run.probes import position
from ancf.run import run_scene

from ancf_helpers import dynamic_options, scene

NO_BASE_MOTION = "joints.0.base_motion.amplitude=[0, 0, 0]"


def pendulum(*overrides):
    model = build_model(scene("pendulum", *overrides), dynamic=True)
    problem = DynamicProblem(model)
    q0 = model.initial_free_coordinates()
    return model, problem, q0, np.zeros_like(q0)


def energy_drift(step, end=0.2):
    """max |E(t) - E(0)| of the conservative pendulum, trapezoidal rule (rho_inf = 1)."""
    model, problem, q0, v0 = pendulum(NO_BASE_MOTION, "material.mu10=1e7", "material.k=1e9")
    options = dynamic_options(end_time=end, time_step=step, adaptive=False, rho_inf=1.0,
                             rtol=1e-10, atol=1e-12, output_times=tuple(np.linspace(0, end, 11)))
    trajectory = integrate_generalized_alpha(problem, q0, v0, options)
    assert trajectory.converged, trajectory.message
    energies = [problem.energy(q, v, t)["total"] for t, q, v in zip(trajectory.t, trajectory.q, trajectory.v)]
    return np.max(np.abs(np.array(energies) - energies[0]))


def test_generalized_alpha_conserves_energy_to_second_order():
    drifts = [energy_drift(h) for h in (4e-3, 2e-3, 1e-3)]
    scale = 7200 * 1.0 * 0.02**2 * 9.81 * 0.5                 # m g L/2: the potential energy released
    assert drifts[-1] < 1e-3 * scale
    orders = np.log2(np.array(drifts[:-1]) / np.array(drifts[1:]))
    assert np.all(orders > 1.7), orders


def tip_at(step, end=0.15, rho=0.5):
    """Tip at t = end; rho_inf = 0.5 damps the unresolved volumetric modes at every step size."""
    model, problem, q0, v0 = pendulum(NO_BASE_MOTION, "material.mu10=1e7")
    options = dynamic_options(end_time=end, time_step=step, adaptive=False, rho_inf=rho,
                             rtol=1e-10, atol=1e-12, output_times=(end,))
    trajectory = integrate_generalized_alpha(problem, q0, v0, options)
    assert trajectory.converged, trajectory.message
    return position(model.beam, model.coordinates(trajectory.q[-1], end), [1.0, 0, 0])


def test_halving_the_step_converges_at_second_order():
    tips = [tip_at(h) for h in (2e-3, 1e-3, 5e-4)]
    errors = [np.linalg.norm(tips[0] - tips[1]), np.linalg.norm(tips[1] - tips[2])]
    assert errors[1] < errors[0] / 3.0                         # ratio 4 for second order
    assert errors[1] < 1e-3


def test_a_very_stiff_pendulum_moves_like_the_rigid_physical_pendulum():
    L, h, g, end = 1.0, 0.02, 9.81, 0.4
    # mu10 = 1e12: first bending mode near 100 Hz against a pendulum period near 2 s
    model, problem, q0, v0 = pendulum(NO_BASE_MOTION, "material.mu10=1e12", "material.k=1e14",
                                      "locking.treatment=sri")
    times = np.linspace(0, end, 9)
    options = dynamic_options(end_time=end, time_step=1e-3, rtol=1e-6, atol=1e-8, rho_inf=0.8,
                             output_times=tuple(times))
    trajectory = integrate_generalized_alpha(problem, q0, v0, options)
    assert trajectory.converged, trajectory.message
    # rigid bar pinned at one end: I theta'' = -m g L/2 cos(theta), I = m (L^2/3 + h^2/12)
    def rigid(t, y):
        return [y[1], -(g * L / 2) * np.cos(y[0]) / (L**2 / 3 + h**2 / 12)]
    exact = solve_ivp(rigid, (0, end), [0.0, 0.0], t_eval=times, rtol=1e-11, atol=1e-12)
    theta = exact.y[0]
    for t, q, angle in zip(trajectory.t, trajectory.q, theta):
        tip = position(model.beam, model.coordinates(q, t), [L, 0, 0])
        assert np.allclose(tip[:2], [L * np.cos(angle), L * np.sin(angle)], atol=2e-4 * L)
    assert theta[-1] < -0.5                                     # it really swung


def test_the_joint_follows_the_prescribed_base_motion_exactly():
    s = scene("pendulum", "analysis.end_time=0.1", "analysis.output_step=0.01", "lines.0.times=[0.1]")
    model = build_model(s, dynamic=True)
    problem = DynamicProblem(model)
    q0 = model.initial_free_coordinates()
    trajectory = integrate_generalized_alpha(problem, q0, np.zeros_like(q0), DynamicOptions.from_scene(s))
    assert trajectory.converged and np.allclose(trajectory.t, np.linspace(0, 0.1, 11))
    for t, q in zip(trajectory.t, trajectory.q):
        joint = position(model.beam, model.coordinates(q, t), [0, 0, 0])
        assert np.allclose(joint, [-0.02 * np.sin(2 * np.pi * t), 0, 0], atol=1e-14)


def test_dynamic_scene_report():
    result = run_scene(scene("pendulum", "analysis.end_time=0.05", "analysis.output_step=0.01",
                             "lines.0.times=[0.03]"))
    assert result["converged"], result["message"]
    series = result["time_series"]
    assert np.allclose(series["t"], np.linspace(0, 0.05, 6))
    assert result["tip_displacement"] == series["tip_displacement"][-1]
    assert len(result["probes"]["J_A"]) == 6 and 0.9 < result["probes"]["J_A"][-1] < 1.1
    line = result["lines"]["J_AB"]
    assert line["times"] == [0.03] and len(line["values"][0]) == 21
    assert 0.9 < min(line["values"][0]) and max(line["values"][0]) < 1.1
    assert result["effects"] == ["elasticity", "spherical joint with base motion", "gravity", "inertia"]
    assert result["steps"] > 0 and result["newton_iterations"] >= result["steps"]
