"""Run a dynamic scene: integrate, then report the time series the scene asks for."""
from __future__ import annotations

import time

import numpy as np

from scene import interruption, tip_point

from ancf.model import DynamicProblem, build_model
from ancf.solvers import integrator
from ancf.solvers.time_integration import DynamicOptions

from .probes import State, line_points, probe
from .report import (complete, jacobian_statistics, line_values, monitored, probe_value, section_values,
                     write_vtk)


def run_dynamic(scene: dict, bar, long_run=None) -> dict:
    """Integrate ``scene`` (``analysis.type = dynamic``) and report it; ``bar`` shows the simulated time.

    ``long_run`` (:class:`scene.checkpoint.LongRun`): the checkpoints and the state a
    resumed run starts from; an interrupted run reports the time series it reached."""
    start = time.perf_counter()
    model = build_model(scene, dynamic=True)
    problem = DynamicProblem(model)
    analysis = scene["analysis"]
    sections = scene["sections"]
    line_times = [t for item in [*scene["lines"], *sections] for t in (item["times"] or [analysis["end_time"]])]
    options = DynamicOptions.from_scene(scene, line_times)
    setup = time.perf_counter() - start
    q0 = model.initial_free_coordinates()
    interruption.listen()             # from here a signal stops the run after a step
    try:
        trajectory = monitored(integrator(analysis["integrator"]), bar)(problem, q0, np.zeros_like(q0), options,
                                                                         long_run=long_run)
    except ArithmeticError as err:          # a state the integrator refuses (J <= 0, not finite)
        return _not_solved(model, scene, start, setup, f"inadmissible: {err}")

    tip = tip_point(scene)
    series = {"t": trajectory.t.tolist(), "tip_displacement": [], "energy": [], "J_min": [], "J_max": []}
    series.update({p["name"]: [] for p in scene["probes"]})
    states = {}
    for t, q, v in zip(trajectory.t, trajectory.q, trajectory.v):
        state = states[round(float(t), 12)] = State(model, q, t)
        try:
            energy = problem.energy(q, v, t)
        except ArithmeticError as err:      # an output state that is no state (J <= 0): say where
            return _not_solved(model, scene, start, setup, f"the output state at t = {t:.6g} s is "
                               f"inadmissible: {err}")
        series["tip_displacement"].append(probe(state, tip, "displacement"))
        for p in scene["probes"]:
            series[p["name"]].append(probe_value(state, p))
        series["energy"].append(energy)
        J = jacobian_statistics(model, model.displacements(q, t))
        series["J_min"].append(J["min"])
        series["J_max"].append(J["max"])
    lines = {}
    for line in scene["lines"]:
        s, _ = line_points(line["start"], line["end"], line["points"])
        lines[line["name"]] = {"s": s.tolist(), **at_times(states, line, analysis, line_values)}
    result = {
        "converged": trajectory.converged, "message": trajectory.message,
        "integrator": analysis["integrator"], "final_time": trajectory.final_time,
        "tip_displacement": series["tip_displacement"][-1] if trajectory.converged else None,
        "newton_iterations": trajectory.newton_iterations, "steps": trajectory.steps,
        "rejected_steps": trajectory.rejected_steps, "factorizations": trajectory.factorizations,
        "probes": {p["name"]: series[p["name"]] for p in scene["probes"]},
        "lines": lines, "time_series": series,
        "timings": {"setup_s": setup, "solve_s": trajectory.wall_time_s},
    }
    if trajectory.stopped_by is not None:
        result.update(interruption.stopped_keys(trajectory.stopped_by, trajectory.final_time))
    if long_run is not None:
        long_run.finished()
        result.update(long_run.summary())
        if long_run.resumed_from is not None:      # the wall time counts the runs it continues
            result["timings"]["before_resume_s"] = long_run.elapsed_before_s()
    if sections:
        def resultants(state, sec):
            return section_values(state, sec, scene)
        result["sections"] = {sec["name"]: at_times(states, sec, analysis, resultants) for sec in sections}
    if scene["output"]["vtk"] and scene["output"]["directory"]:
        result["files"] = write_vtk(scene, model, list(zip(trajectory.t, trajectory.q)))
    return complete(result, model, scene, start)


def at_times(states: dict, item: dict, analysis: dict, values) -> dict:
    """``{"times": [...], "values": [...]}`` of a line or section at its ``times`` (the
    final time if empty) that the integration reached; ``values(state, item)``."""
    out = {"times": [], "values": []}
    for t in item["times"] or [analysis["end_time"]]:
        state = states.get(round(float(t), 12))
        if state is not None:                  # None: the integration stopped before t
            out["times"].append(t)
            out["values"].append(values(state, item))
    return out


def _not_solved(model, scene, start, setup, message) -> dict:
    """The result of an integration that raised: its counters are unknown (None)."""
    result = {"converged": False, "message": message, "integrator": scene["analysis"]["integrator"],
              "final_time": None, "tip_displacement": None, "newton_iterations": None, "steps": None,
              "rejected_steps": None, "factorizations": None, "probes": {}, "lines": {},
              "time_series": None, "timings": {"setup_s": setup, "solve_s": time.perf_counter() - start - setup}}
    if scene["sections"]:
        result["sections"] = {}
    return complete(result, model, scene, start)
