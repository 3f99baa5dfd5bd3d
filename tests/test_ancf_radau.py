"""Radau IIA (ancf.solvers.radau): the tableau, the order, stiffness, the ANCF pendulum, rejections.

Linear problems have exact solutions by modal decomposition; the pendulum
tests use a 2-element beam so that the file stays well under a minute.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import scipy.linalg as sl
import scipy.sparse as sp

from ancf.solvers.generalized_alpha import integrate_generalized_alpha
from ancf.element.admissible import InadmissibleState
from ancf.model import DynamicProblem, build_model
from ancf.run.probes import position
from ancf.solvers import radau_tableau as radau
from ancf.solvers.radau import integrate_radau
from scene import load_scene, tip_point

from ancf_helpers import dynamic_options

PENDULUM = Path(__file__).resolve().parents[1] / "studies" / "scenes" / "pendulum.toml"


class LinearChain:
    """M q'' + K q = f sin(omega t): a chain of unit masses (consistent mass matrix,
    both sparse and tridiagonal), springs k_i, fixed at one end, free at the other."""

    def __init__(self, springs, load=None, omega=0.0):
        k = np.asarray(springs, float)
        n = k.size
        self.K = sp.diags([-k[1:], k + np.r_[k[1:], 0.0], -k[1:]], [-1, 0, 1], format="csr")
        self.mass = sp.diags([np.full(n - 1, 1 / 6), np.full(n, 4 / 6), np.full(n - 1, 1 / 6)],
                             [-1, 0, 1], format="csr")
        self.n, self.omega = n, omega
        self.load = np.zeros(n) if load is None else np.asarray(load, float)
        self.w2, self.modes = sl.eigh(self.K.toarray(), self.mass.toarray())   # modes^T M modes = I

    def force(self, q, t):
        return self.K @ q - self.load * np.sin(self.omega * t)

    def force_and_stiffness(self, q, t):
        return self.force(q, t), self.K

    def modal(self, q):
        return np.asarray(q) @ (self.mass @ self.modes)

    def exact_modal(self, a0, t, velocity=False):
        """Modal coordinates (or their rates) from q = modes a0, v = 0: free vibration
        plus the forced response."""
        t = np.asarray(t, float)[:, None]
        w, Om = np.sqrt(self.w2), self.omega
        forced = (self.modes.T @ self.load) / (self.w2 - Om ** 2)
        if velocity:
            return -a0 * w * np.sin(w * t) - forced * Om * np.cos(w * t) + forced * Om * np.cos(Om * t)
        return a0 * np.cos(w * t) - forced * Om / w * np.sin(w * t) + forced * np.sin(Om * t)

    def exact(self, a0, t, velocity=False):
        return self.exact_modal(a0, t, velocity) @ self.modes.T


def chain_run(problem, a0, **options):
    """Radau from q = modes a0 at rest; velocity_scale = 1 s since the slow
    frequencies are ~1 rad/s (see the tolerances in ancf.solvers.radau)."""
    q0 = problem.modes @ a0
    return integrate_radau(problem, q0, np.zeros_like(q0), dynamic_options(**options), velocity_scale=1.0)


@pytest.fixture(scope="module")
def chain():
    return LinearChain(np.ones(10))


A0 = np.linspace(1.0, 0.1, 10)      # every mode excited, the highest the least


# -- the tableau -----------------------------------------------------------

def test_tableau_transformation_and_embedded_formula():
    # the decoupling rests on T^-1 A^-1 T = Lambda; the error estimate on Hairer's e_i
    assert np.allclose(radau.TI @ np.linalg.inv(radau.A) @ radau.T, radau.LAMBDA, atol=1e-12)
    s6 = np.sqrt(6.0)
    assert np.allclose(radau.E, np.array([-13 - 7 * s6, -13 + 7 * s6, -1]) / (3 * radau.GAMMA))
    # order 5 quadrature (b = last row of A), stage order 3 (C(3))
    b, c = radau.A[2], radau.C
    assert np.allclose([b @ c ** k for k in range(5)], [1 / (k + 1) for k in range(5)])
    assert np.allclose([radau.A @ c ** k for k in range(3)], [c ** (k + 1) / (k + 1) for k in range(3)])
    # the collocation polynomial interpolates the stages and passes through y0
    assert np.allclose(radau.collocation_weights(c), np.eye(3))
    assert np.allclose(radau.collocation_weights(0.0), 0.0)


# -- order and accuracy ----------------------------------------------------

def test_fixed_step_convergence_is_fifth_order(chain):
    steps = (0.2, 0.1, 0.05)
    errors = []
    for h in steps:
        run = chain_run(chain, A0, end_time=10.0, time_step=h, adaptive=False, rtol=1e-12, atol=1e-12)
        assert run.converged and run.steps == round(10.0 / h)
        errors.append(np.abs(run.q[-1] - chain.exact(A0, [10.0])[0]).max())
    rates = np.log2(np.array(errors[:-1]) / errors[1:])
    assert np.all((rates > 4.7) & (rates < 5.3)), rates


def test_adaptive_error_follows_tolerance_on_the_dense_output(chain):
    times = np.linspace(0.0, 10.0, 37)          # almost never step points: dense output
    tolerances = (1e-4, 1e-6, 1e-8)
    errors = []
    for tol in tolerances:
        run = chain_run(chain, A0, end_time=10.0, time_step=1e-2, rtol=tol, atol=tol, output_times=tuple(times))
        assert run.converged and np.allclose(run.t, times)
        errors.append(np.abs(run.q - chain.exact(A0, times)).max())
        velocity_error = np.abs(run.v - chain.exact(A0, times, velocity=True)).max()
        assert errors[-1] < 20 * tol and velocity_error < 100 * tol, (tol, errors[-1], velocity_error)
    slope = np.polyfit(np.log10(tolerances), np.log10(errors), 1)[0]
    assert 0.7 < slope < 1.3, slope


# -- stiffness -------------------------------------------------------------

def test_stiff_chain_takes_steps_far_above_the_fast_period():
    # one spring 1e8 times stiffer than the others: omega_fast ~ 2e4 rad/s against
    # omega_slow ~ 0.16 ... 3; a slow load drives the stiff spring quasi-statically.
    # The fast mode starts with an amplitude far below the tolerance, but its force
    # is not small: the unfiltered estimate gamma0 h f(y0) + sum e_i Z_i would
    # be ~200 x tolerance on the first step, the filtered one is ~0.01
    springs = np.ones(10)
    springs[5] = 1e8
    load = np.zeros(10)
    load[5] = 1.0
    problem = LinearChain(springs, load, omega=0.3)
    fast_period = 2 * np.pi / np.sqrt(problem.w2[-1])
    a0 = np.r_[1.0, np.zeros(8), 1e-9]
    times = np.linspace(0.0, 20.0, 41)
    run = chain_run(problem, a0, end_time=20.0, time_step=0.1, rtol=1e-6, atol=1e-6, output_times=tuple(times))
    assert run.converged
    assert run.step_sizes[0] == 0.1                   # 300 fast periods, accepted at once
    assert np.median(run.step_sizes) > 300 * fast_period
    assert run.steps < 200
    error = np.abs(problem.modal(run.q) - problem.exact_modal(a0, times))
    assert error[:, :-1].max() < 1e-4                 # the slow modes, within the tolerance
    assert error[:, -1].max() < 2e-9                  # the fast mode: quasi-static, the 1e-9 noise damped


# -- rejected steps --------------------------------------------------------

class GuardedChain:
    """The chain of ``LinearChain`` whose force "reaches J <= 0" (raises
    InadmissibleState, or returns NaN) wherever a state strays farther than
    ``margin`` from the exact motion: large steps, whose Newton iterates start
    far from the solution, fail; the accepted states are never affected."""

    def __init__(self, chain, a0, margin, mode="raise", wall=np.inf):
        self.chain, self.a0, self.margin, self.mode, self.wall = chain, a0, margin, mode, wall
        self.mass, self.n, self.modes, self.refused = chain.mass, chain.n, chain.modes, 0

    def _guard(self, q, t):
        if t > self.wall or np.abs(q - self.chain.exact(self.a0, [t])[0]).max() > self.margin:
            self.refused += 1
            if self.mode == "raise":
                raise InadmissibleState(f"J <= 0 or not finite at 1 integration point(s) (t = {t:.4g})")
            return True
        return False

    def force(self, q, t):
        bad = self._guard(q, t)
        F = self.chain.force(q, t)
        return np.full_like(F, np.nan) if bad else F

    def force_and_stiffness(self, q, t):
        return self.force(q, t), self.chain.K


@pytest.mark.parametrize("mode", ["raise", "nan"])
def test_inadmissible_or_nonfinite_stages_are_rejected_and_the_run_recovers(chain, mode):
    problem = GuardedChain(chain, A0, margin=1e-3, mode=mode)
    times = np.linspace(0.0, 5.0, 11)
    run = chain_run(problem, A0, end_time=5.0, time_step=1.0, rtol=1e-6, atol=1e-6, output_times=tuple(times))
    assert run.converged, run.message
    assert problem.refused > 0 and run.rejected_steps >= 3      # 1 s -> 1/2 -> 1/4 -> ... at least
    assert np.abs(run.q - chain.exact(A0, times)).max() < 1e-4


def test_below_min_step_the_run_stops_with_where_and_why(chain):
    # beyond t = 0.5 every state is inadmissible: the step shrinks to min_step there
    problem = GuardedChain(chain, A0, margin=np.inf, wall=0.5)
    times = np.linspace(0.0, 1.0, 11)
    run = chain_run(problem, A0, end_time=1.0, time_step=0.05, rtol=1e-6, atol=1e-6, min_step=1e-7,
                    output_times=tuple(times))
    assert not run.converged
    assert "below min_step" in run.message and "J <= 0" in run.message
    assert 0.5 - 1e-6 < run.final_time <= 0.5
    assert f"t = {run.final_time:.6g} s" in run.message
    # what was computed before is returned, and is right
    assert np.allclose(run.t, times[times <= run.final_time])
    assert np.abs(run.q - chain.exact(A0, run.t)).max() < 1e-4


@pytest.mark.parametrize("mode", ["raise", "nan"])
def test_an_inadmissible_initial_state_ends_the_run_before_its_first_step(chain, mode):
    problem = GuardedChain(chain, A0, margin=np.inf, wall=-1.0, mode=mode)
    run = chain_run(problem, A0, end_time=1.0)
    assert not run.converged and run.steps == 0 and run.final_time == 0.0
    assert run.message.startswith("the initial state is inadmissible: ")
    assert ("J <= 0" if mode == "raise" else "non-finite force") in run.message
    assert run.t.tolist() == [0.0] and np.array_equal(run.q[0], chain.modes @ A0)


# -- the ANCF pendulum (2 elements, stiff material, no base motion: conservative) --

@pytest.fixture(scope="module")
def pendulum():
    overrides = ["beam.elements=2", "joints.0.base_motion.amplitude=[0,0,0]", "material.mu10=1e8",
                 "analysis.end_time=0.3"]
    scene = load_scene(PENDULUM, overrides)
    model = build_model(scene, dynamic=True)
    problem = DynamicProblem(model)
    q0 = model.initial_free_coordinates()
    times = tuple(np.linspace(0.0, 0.3, 21))
    run = integrate_radau(problem, q0, np.zeros_like(q0),
                          # 1e-8: the material-point norm (ancf/solvers/error_norm.py) leaves the stiff modes'
                          # strain energy freer than the per-coordinate norm did at 1e-7
                          dynamic_options(end_time=0.3, rtol=1e-8, atol=1e-8, time_step=1e-4, output_times=times))
    assert run.converged, run.message

    def tips(trajectory):
        return np.array([position(model.beam, model.coordinates(q, t), tip_point(scene))
                         for t, q in zip(trajectory.t, trajectory.q)])
    return problem, q0, run, tips


def test_pendulum_conserves_energy_at_tight_tolerance(pendulum):
    problem, _, run, tips = pendulum
    energies = [problem.energy(q, v, t) for t, q, v in zip(run.t, run.q, run.v)]
    total = np.array([e["total"] for e in energies])
    kinetic = max(e["kinetic"] for e in energies)
    assert kinetic > 5.0                              # it has fallen: about 8.6 J
    assert tips(run)[-1][1] < -0.5
    # stated tolerance: the total energy within 2e-6 of the largest kinetic energy
    assert np.abs(total - total[0]).max() < 2e-6 * kinetic


def test_pendulum_agrees_with_generalized_alpha(pendulum):
    problem, q0, run, tips = pendulum
    times = run.t[run.t <= 0.15 + 1e-12]
    # material-point norm (ancf/solvers/error_norm.py): at rtol 1e-5 the tips differ by 1.6e-4 m, at 1e-6 within the bound
    alpha = integrate_generalized_alpha(problem, q0, np.zeros_like(q0), dynamic_options(
        end_time=0.15, rtol=1e-6, atol=1e-6, time_step=1e-4, rho_inf=1.0, output_times=tuple(times)))
    assert alpha.converged and np.allclose(alpha.t, times)
    difference = np.abs(tips(alpha) - tips(run)[: times.size]).max()
    assert difference < 5e-5, difference              # the tip moves by ~0.2 m in this time


# -- the 3-layer rubber whip (surface-shear ties, planar), 10 elements, 0-0.5 s ------------
# Measured (docs/ancf.md "Radau IIA"): rtol 1e-3 / 1e-4 / 1e-5 / 1e-7: 106 / 118 / 100 / 91
# steps with 4-5 rejected (at most 4.8 %), 226 / 257 / 257 / 266 Newton iterations, tips
# within 0.083 / 0.013 / 0.017 mm of the 1e-7 run.  The step is held by the Newton rate at
# every tolerance here, not by the error estimate, so a looser tolerance saves iterations,
# not steps; before the pressure was an unknown and the Jacobian sat at the step's middle,
# the same beam took twice the steps at rtol 1e-3 that it took at 1e-4.

RUBBER = Path(__file__).resolve().parents[1] / "studies" / "scenes" / "rubber_cantilever.toml"
RTOLS = (1e-3, 1e-4, 1e-5, 1e-7)


@pytest.fixture(scope="module")
def whip():
    scene = load_scene(RUBBER, ["beam.elements=10", "beam.layers=3", "locking.treatment=fbar-constant",
                                "beam.continuity=surface-shear", "analysis.end_time=0.5"])
    model = build_model(scene, dynamic=True)
    problem = DynamicProblem(model)
    q0 = model.initial_free_coordinates()
    times = tuple(np.linspace(0.0, 0.5, 51))
    runs = {}
    for rtol in RTOLS:
        run = integrate_radau(problem, q0, np.zeros_like(q0), dynamic_options(
            end_time=0.5, rtol=rtol, atol=1e-6, time_step=1e-3, output_times=times))
        assert run.converged, run.message
        tips = np.array([position(model.beam, model.coordinates(q, t), tip_point(scene))
                         for t, q in zip(run.t, run.q)])
        runs[rtol] = run, tips
    return runs


def test_the_whip_at_every_tolerance_is_within_its_tolerance_of_a_fine_run(whip):
    _, fine = whip[1e-7]
    for rtol in RTOLS[:-1]:
        _, tips = whip[rtol]
        assert np.abs(tips - fine).max() < 3e-4, rtol          # measured at most 0.083 mm


def test_the_whip_rejects_few_steps(whip):
    for rtol, (run, _) in whip.items():
        assert run.rejected_steps < 0.1 * (run.steps + run.rejected_steps), (rtol, run.rejected_steps, run.steps)
        assert 0.5 / run.steps > 3e-3, (rtol, run.steps)        # a mean step above 3 ms (measured 4.2-5.5 ms)


def test_a_looser_tolerance_costs_no_more(whip):
    loose, _ = whip[1e-3]
    for rtol in (1e-5, 1e-7):
        tight, _ = whip[rtol]
        # "no more" within the spread of round-off paths: the NumPy kernels took 247 and 247
        # iterations at 1e-3 and 1e-5 where the compiled ones took 226 and 257; the steps at
        # 1e-3 against 1e-7 were 106 and 91 (compiled) and 118 and 93 (NumPy kernels on
        # another machine, 1.27 times).  The defect this guards against cost 2.2 times the
        # steps at the looser tolerance (2027 against 920 at commit 2da63d6), which 1.5 still catches.
        assert loose.newton_iterations <= 1.1 * tight.newton_iterations, rtol
        assert loose.steps <= 1.5 * tight.steps, rtol
