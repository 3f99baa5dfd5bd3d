"""Hard cases stay numerically stable (marker ``hard``): each test asserts the outcome."""
import numpy as np
import pytest

from ancf.model.beam import LayeredBeam
from ancf.solvers.generalized_alpha import integrate_generalized_alpha
from ancf.element.admissible import InadmissibleState
from ancf.model import DynamicProblem, StaticProblem, build_model
from ancf.run import run_scene

from ancf_helpers import dynamic_options, elastic, homogeneous_displacement, scene

pytestmark = pytest.mark.hard
G = 2.0e6                                     # NH mu10 = 1 MPa


def run(*overrides, loads=None, name="cantilever"):
    return run_scene(scene(name, *overrides, loads=loads))


def tips_over_penalty(treatment, ratios):
    tips = []
    for ratio in ratios:
        result = run("beam.elements=8", f"locking.treatment={treatment}", f"material.k={1e6 * ratio}",
                     "analysis.max_iterations=100")
        assert result["converged"], (ratio, result["message"])
        # near 1 on average (sri and F-bar constrain the centre line or the element means,
        # so the volume points of a coarse bent beam keep a k-independent spread)
        assert abs(result["J"]["mean"] - 1.0) < 5e-3
        tips.append(np.array(result["tip_displacement"]))
    return tips


@pytest.mark.parametrize("treatment", ["sri", "fbar-constant"])
def test_penalty_ratios_from_1e2_to_1e6(treatment):
    """k/mu = 1e2 ... 1e6 (k/G = 50 ... 5e5): the solve converges, and the tip changes
    smoothly with k toward its incompressible limit (the mixed Newton iteration converges
    independently of k, docs/ancf.md "Statics"; the iteration limit is generous)."""
    tips = tips_over_penalty(treatment, [1e2, 1e3, 1e4, 1e5, 1e6])
    changes = [np.abs(b - a).max() for a, b in zip(tips, tips[1:])]
    assert all(c < 0.5 * changes[0] + 1e-5 for c in changes[1:])   # smaller and smaller
    assert changes[-1] < 5e-5                                 # 1e5 -> 1e6: at round-off level


@pytest.mark.parametrize("treatment", ["fbar-linear", "fbar-quadratic"])
def test_linear_and_quadratic_projections_at_extreme_penalties(treatment):
    low, high = tips_over_penalty(treatment, [1e3, 1e6])
    assert np.abs(high - low).max() < 1e-2          # quadratic: 5e-3, a slight stiffening


def test_the_cubic_projection_stiffens_as_the_penalty_grows():
    """A finding, not a tolerance: on 8 elements the cubic basis imposes four volumetric
    moments per element, more than the element's axial field can follow without strain, and
    it stiffens measurably from k/mu = 1e4 on (docs/ancf.md, "F-bar bases"): by 10 % at 1e6."""
    tips = tips_over_penalty("fbar-cubic", [1e3, 1e4, 1e5, 1e6])
    dx = [-t[0] for t in tips]
    assert dx[0] > dx[1] > dx[2] > dx[3]
    assert dx[2] < 0.99 * dx[0] and dx[3] < 0.95 * dx[0]


@pytest.mark.parametrize("height,elements,expected", [
    (0.001, 48, 2.2485),                  # L/h = 1000: the beam-theory ratio of one layer
    (0.5, 48, 2.2485 + 2.9975 / 16),      # L/h = 2: plus shear, 3 E I / (G A L^2) = (E/G) (h/L)^2 / 4
])
def test_very_slender_and_stubby_beams(height, elements, expected):
    E = 9 * 1e9 * G / (3 * 1e9 + G)
    inertia = height**4 / 12
    force = 1e-5 * 3 * E * inertia
    result = run(f"beam.height={height}", f"beam.width={height}", f"beam.elements={elements}",
                 "locking.treatment=sri", "gravity.enabled=false", "analysis.load_steps=1",
                 loads=[{"at": ["L", 0, 0], "force": [0, -force, 0]}])
    assert result["converged"], result["message"]
    assert -result["tip_displacement"][1] / (force / (3 * E * inertia)) == pytest.approx(expected, rel=1e-3)


def test_stubby_beam_under_self_weight():
    result = run("beam.height=0.5", "beam.width=0.5", "beam.elements=12", "locking.treatment=fbar-constant")
    assert result["converged"], result["message"]
    assert -0.2 < result["tip_displacement"][1] < -0.1            # 17 cm: moderate, shear-dominated


def test_one_element_per_layer_and_two_hundred():
    coarse = run("beam.elements=1", "locking.treatment=fbar-constant")
    assert coarse["converged"], coarse["message"]
    assert -0.6 < coarse["tip_displacement"][1] < -0.3            # far too stiff, but a state
    # 200 elements: small-deflection tip load against the one-layer ratio (second-order convergence)
    E = 9 * 1e9 * G / (3 * 1e9 + G)
    inertia = 0.04**4 / 12
    force = 1e-5 * 3 * E * inertia
    fine = run("beam.elements=200", "locking.treatment=sri", "gravity.enabled=false", "analysis.load_steps=1",
               loads=[{"at": ["L", 0, 0], "force": [0, -force, 0]}])
    assert fine["converged"], fine["message"]
    shear = 3 * E * inertia / (G * 0.04**2)                       # L = 1
    assert -fine["tip_displacement"][1] / (force / (3 * E * inertia)) == pytest.approx(2.2485 + shear, rel=2e-4)


@pytest.mark.parametrize("layers,layers_z", [(1, 1), (5, 1), (3, 3)])
def test_layer_counts_and_grids_under_self_weight(layers, layers_z):
    result = run("beam.elements=8", f"beam.layers={layers}", f"beam.layers_z={layers_z}", "locking.treatment=sri")
    assert result["converged"], result["message"]
    dx, dy, dz = result["tip_displacement"]
    assert -0.9 < dx < -0.6 and -1.0 < dy < -0.85 and abs(dz) < 1e-7


def test_an_inverted_element_is_not_a_state():
    beam = LayeredBeam(1.0, 0.04, 0.04, elements=2)
    u = homogeneous_displacement(beam, np.diag([1.0, -0.5, 1.0]))            # J = -0.5
    for treatment in ("full", "sri", "fbar-constant"):
        with pytest.raises(InadmissibleState, match="<= 0"):
            elastic(beam, "NH", treatment).energy(u)
    model = build_model(scene("cantilever", "beam.elements=2"))
    problem = StaticProblem(model)
    q = model.null_space.free_values(homogeneous_displacement(model.beam, np.diag([1.0, -0.5, 1.0])))
    assert problem.potential(q, 1.0) == np.inf


def test_compressive_overload_near_J_zero_stays_admissible():
    """1e8 N on a 4 cm x 4 cm, 10 cm long block of a compressible (k/mu = 2) NH: it is crushed to
    J ~ 1e-8 at some points; steps that would invert an element are refused, and the result
    is an admissible equilibrium."""
    result = run("beam.elements=2", "beam.length=0.1", "locking.treatment=sri", "gravity.enabled=false",
                 "material.k=2e6", loads=[{"at": ["L", 0, 0], "force": [-1e8, 0, 0]}])
    assert result["converged"], result["message"]
    assert result["rejected_steps"] > 0
    assert 0.0 < result["J"]["min"] < 1e-4
    assert -0.1 < result["tip_displacement"][0] < -0.08


def test_a_solve_that_cannot_finish_reports_no_numbers():
    result = run("beam.elements=2", "beam.length=0.1", "locking.treatment=sri", "gravity.enabled=false",
                 "material.k=2e6", "analysis.max_load_steps=3", loads=[{"at": ["L", 0, 0], "force": [-1e8, 0, 0]}])
    assert not result["converged"]
    assert "load increments" in result["message"]
    assert result["tip_displacement"] is None and result["J"] is None and result["load_factor"] < 1


def test_ten_seconds_of_pendulum_without_blow_up():
    """One layer of fbar-constant lets the point values of J swing far from 1 (only the
    element means are constrained, see the pendulum study), but they stay bounded.

    Error-controlled steps at the default tolerance rtol 1e-4 and the scene's rho_inf 0.  With rho_inf 0.5 at rtol 1e-3
    the material-point norm's large steps let generalized-alpha gain energy here (without base
    motion the total reached 25 J, 1.8 times m g L/2; docs/ancf.md "Step control"); the
    per-coordinate norm it replaced needed 33 thousand steps there."""
    result = run("analysis.end_time=10", "analysis.output_step=0.05", "analysis.atol=1e-5", "analysis.adaptive=true",
                 "analysis.time_step=1e-3", name="pendulum")
    assert result["converged"], result["message"]
    series = result["time_series"]
    assert series["t"][-1] == pytest.approx(10.0)
    energy = np.array([e["total"] for e in series["energy"]])
    assert np.all(np.isfinite(energy))
    released = 7200 * 1.0 * 0.02**2 * 9.81 * 0.5                  # m g L/2
    assert np.abs(energy).max() < 3 * released                   # bounded (the base does work)
    assert 0.02 < min(series["J_min"]) and max(series["J_max"]) < 10.0
    tip = np.array(series["tip_displacement"])
    assert np.all(np.linalg.norm(tip[:, :2] + [1.0, 0.0], axis=1) < 1.0 + 0.1)   # stays a pendulum


def test_a_ten_times_too_large_step_is_controlled_or_stopped_cleanly():
    model = build_model(scene("pendulum"), dynamic=True)
    problem = DynamicProblem(model)
    q0 = model.initial_free_coordinates()
    for adaptive in (True, False):
        options = dynamic_options(end_time=0.5, time_step=1e-2, adaptive=adaptive, rtol=1e-4, atol=1e-6,
                                 output_times=(0.5,))
        trajectory = integrate_generalized_alpha(problem, q0, np.zeros_like(q0), options)
        if trajectory.converged:
            assert trajectory.t[-1] == pytest.approx(0.5) and np.all(np.isfinite(trajectory.q))
        else:
            assert "step size below" in trajectory.message and "t =" in trajectory.message
        if adaptive:
            assert trajectory.converged and min(trajectory.step_sizes) < 1e-2
