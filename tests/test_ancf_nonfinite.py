"""Non-finite loads, tolerances and states are inadmissible.

Statics never reports "converged" for a load whose norm overflows (the force
tolerance tol |T^T Q_e| would be infinite, and 0 iterations would pass it);
the time integrators reject a step with a non-finite state like one with
J <= 0, and a run that cannot go on ends not converged, saying why.  The
progress hook ``monitor`` of the three solvers is tested here too.
"""
import dataclasses
import subprocess
import sys

import numpy as np
import pytest

from ancf.solvers.generalized_alpha import DynamicOptions, integrate_generalized_alpha
from ancf.solvers.error_norm import ErrorNorm
from ancf.model import DynamicProblem, StaticProblem, build_model
from ancf.solvers.radau import integrate_radau
from ancf.solvers.statics import StaticOptions, solve_static

from ancf_helpers import ROOT, SCENES, scene

INTEGRATORS = {"generalized-alpha": integrate_generalized_alpha, "radau": integrate_radau}


def static_solve(*overrides, loads=None, monitor=None):
    s = scene("cantilever", "beam.elements=4", *overrides, loads=loads)
    model = build_model(s)
    problem = StaticProblem(model)
    return problem, solve_static(problem, model.initial_free_coordinates(), StaticOptions.from_scene(s),
                                 monitor=monitor)


@pytest.mark.parametrize("overrides,loads,reason", [
    (["material.density=1e300"], None, "overflows"),                                 # rho g V ~ 1e298 N
    (["gravity.enabled=false"], [{"at": ["L", 0, 0], "force": [0, -1e160, 0]}], "overflows"),
    (["analysis.tolerance=1e307"], None, "force tolerance 1e+307"),                  # tol |load| = inf
])
def test_a_load_or_tolerance_that_overflows_is_refused_before_the_first_step(overrides, loads, reason):
    problem, result = static_solve(*overrides, loads=loads)
    assert np.all(np.isfinite(problem.load))                  # each entry is a number, the norm is not
    assert not result.converged and reason in result.message and "\n" not in result.message
    assert result.newton_iterations == 0 and result.load_steps == 0 and result.load_factor == 0.0


def test_the_cli_reports_the_overflow_as_not_converged():
    cli = subprocess.run([sys.executable, "-m", "ancf", "run", str(SCENES / "cantilever.toml"),
                          "--set", "beam.elements=4", "--set", "material.density=1e300"],
                         capture_output=True, text=True, timeout=120, cwd=ROOT)
    assert cli.returncode == 1, cli.stdout + cli.stderr
    assert "converged" not in cli.stdout.replace("NOT CONVERGED", "").lower()
    assert "Traceback" not in cli.stderr


class NonFinite:
    """A problem that is its wrapped problem except where ``bad(x, t)``: there its
    residual (statics) or force (dynamics) is NaN, as an overflow would make it."""

    def __init__(self, problem, bad):
        self.problem, self.bad, self.calls = problem, bad, 0

    def __getattr__(self, name):
        return getattr(self.problem, name)

    def _spoil(self, F, x, t):
        self.calls += 1
        return np.full_like(F, np.nan) if self.bad(x, t, self.calls) else F

    def linearize(self, q, t, pressure=None):
        F, K, constraint = self.problem.linearize(q, t, pressure)
        return self._spoil(F, q, t), K, constraint

    def force(self, q, t):
        return self._spoil(self.problem.force(q, t), q, t)

    def force_and_stiffness(self, q, t):
        F, K = self.problem.force_and_stiffness(q, t)
        return self._spoil(F, q, t), K

    def pressure_force(self, q, t, pressure):            # Radau's forces (the index-1 form)
        F, g = self.problem.pressure_force(q, t, pressure)
        return self._spoil(F, q, t), g

    def linearize_pressure(self, q, t, pressure):
        F, K, constraint = self.problem.linearize_pressure(q, t, pressure)
        return self._spoil(F, q, t), K, constraint


def test_a_residual_that_is_never_finite_beyond_half_the_load_ends_the_solve_there():
    s = scene("cantilever", "beam.elements=4")
    model = build_model(s)
    problem = NonFinite(StaticProblem(model), lambda q, lam, calls: lam > 0.5)
    result = solve_static(problem, model.initial_free_coordinates(), StaticOptions.from_scene(s))
    assert not result.converged and result.load_factor <= 0.5
    assert "non-finite residual" in result.message and result.rejected_steps > 0


def pendulum(*overrides):
    # steps set by the error control alone (the scene's default caps them at 5 ms): the tests
    # compare tolerances
    s = scene("pendulum", "beam.elements=4", "analysis.end_time=0.05", "lines.0.times=[]", "analysis.adaptive=true",
              "analysis.time_step=1e-3", "analysis.max_step=0", *overrides)
    problem = DynamicProblem(build_model(s))
    q0 = problem.model.initial_free_coordinates()
    return problem, q0, DynamicOptions.from_scene(s)


@pytest.mark.parametrize("name", INTEGRATORS)
def test_a_non_finite_force_once_rejects_the_step_and_the_run_recovers(name):
    """The recovered run is as accurate as the clean one: both measured against a run at a
    100 times tighter tolerance, in the integrators' own norm (the material points'
    positions, :mod:`ancf.solvers.error_norm`)."""
    problem, q0, options = pendulum()
    integrate = INTEGRATORS[name]
    clean = integrate(problem, q0, np.zeros_like(q0), options)
    spoiled = NonFinite(problem, lambda q, t, calls: calls == 5)
    run = integrate(spoiled, q0, np.zeros_like(q0), options)
    fine = integrate(problem, q0, np.zeros_like(q0), dataclasses.replace(options, rtol=options.rtol / 100,
                                                                         atol=options.atol / 100))
    assert clean.converged and run.converged and fine.converged, run.message
    assert spoiled.calls >= 5 and run.rejected_steps >= 1       # the NaN was met and its step refused
    norm = ErrorNorm(problem, rtol=1.0, atol=0.0)
    error_clean, error_run = norm.size(clean.q[-1] - fine.q[-1]), norm.size(run.q[-1] - fine.q[-1])
    assert error_clean > 0.0
    assert error_run < 3.0 * error_clean, (error_run, error_clean)


@pytest.mark.parametrize("name", INTEGRATORS)
def test_a_state_that_is_never_finite_again_ends_the_run_not_converged(name):
    problem, q0, options = pendulum()
    spoiled = NonFinite(problem, lambda q, t, calls: t > 0.02)
    run = INTEGRATORS[name](spoiled, q0, np.zeros_like(q0), options)
    # generalized-alpha evaluates F at t0 + (1 - alpha_f) h: its last step may end past 0.02
    assert not run.converged and 0.019 < run.final_time < 0.02 + options.time_step
    assert "below" in run.message and "non-finite" in run.message and "\n" not in run.message
    assert np.all(np.isfinite(run.q)) and run.t[-1] <= run.final_time


@pytest.mark.parametrize("name", INTEGRATORS)
def test_a_non_finite_initial_state_ends_the_run_before_its_first_step(name):
    problem, q0, options = pendulum()
    start = q0.copy()
    start[0] = np.nan
    run = INTEGRATORS[name](problem, start, np.zeros_like(q0), options)
    assert not run.converged and run.steps == 0 and run.final_time == 0.0
    assert run.message == "the initial state is inadmissible: the initial state is not finite"


def test_the_static_monitor_sees_every_accepted_load_step():
    seen = []
    _, result = static_solve(monitor=lambda value, newton: seen.append((value, newton)))
    assert result.converged and len(seen) == result.load_steps
    assert [lam for lam, _ in seen] == [h["load_factor"] for h in result.history] and seen[-1][0] == 1.0
    assert seen[-1][1] == result.newton_iterations and np.all(np.diff([n for _, n in seen]) > 0)


@pytest.mark.parametrize("name", INTEGRATORS)
def test_the_dynamic_monitor_sees_every_accepted_time_step(name):
    problem, q0, options = pendulum()
    seen = []
    run = INTEGRATORS[name](problem, q0, np.zeros_like(q0), options,
                            monitor=lambda value, newton: seen.append((value, newton)))
    assert run.converged and len(seen) == run.steps
    times = np.array([t for t, _ in seen])
    assert np.all(np.diff(times) > 0) and times[-1] == pytest.approx(options.end_time)
    assert np.allclose(np.diff(np.r_[0.0, times]), run.step_sizes, rtol=1e-9)
    assert seen[-1][1] == run.newton_iterations
