"""Run a static scene: load-stepped equilibrium, then the configuration it reached.

The result always says whether the solve converged; a quantity computed from
a state that did not converge is reported as ``None``, never as a number.
"""
from __future__ import annotations

import time

from scene import interruption

from ancf.model import StaticProblem, build_model
from ancf.solvers.statics import StaticOptions, solve_static

from .report import complete, configuration, monitored, write_vtk


def run_static(scene: dict, bar, long_run=None) -> dict:
    """Solve ``scene`` (``analysis.type = static``) and report it; ``bar`` shows the load factor."""
    start = time.perf_counter()
    model = build_model(scene, dynamic=False)
    setup = time.perf_counter() - start
    problem = StaticProblem(model)
    options = StaticOptions.from_scene(scene)
    q0 = model.initial_free_coordinates()
    interruption.listen()             # from here a signal stops the run after a step
    try:
        solution = monitored(solve_static, bar)(problem, q0, options, long_run=long_run)
    except ArithmeticError as err:          # a state the statics refuse (J <= 0, not finite)
        return _not_solved(model, scene, start, setup, f"inadmissible: {err}")
    result = {
        "converged": solution.converged, "message": solution.message,
        "load_factor": solution.load_factor, "newton_iterations": solution.newton_iterations,
        "load_steps": solution.load_steps, "rejected_steps": solution.rejected_steps,
        "line_search_cuts": solution.line_search_cuts,
        "residual_history": solution.history,
    }
    if solution.stopped_by is not None:
        result.update(interruption.stopped_keys(solution.stopped_by, solution.load_factor))
    outputs = configuration(model, scene, solution.q)
    if not solution.converged:
        outputs = {key: None for key in outputs}
    elif scene["output"]["vtk"] and scene["output"]["directory"]:
        result["files"] = write_vtk(scene, model, [(1.0, solution.q)])
    result.update(outputs)
    result["timings"] = {"setup_s": setup, "solve_s": solution.wall_time_s}
    return complete(result, model, scene, start)


def _not_solved(model, scene, start, setup, message) -> dict:
    """The result of a solve that raised: its counters are unknown (None)."""
    result = {"converged": False, "message": message, "load_factor": None, "newton_iterations": None,
              "load_steps": None, "rejected_steps": None, "line_search_cuts": None,
              "residual_history": [], "timings": {"setup_s": setup, "solve_s": time.perf_counter() - start - setup}}
    result.update({key: None for key in configuration(model, scene, model.initial_free_coordinates())})
    return complete(result, model, scene, start)
