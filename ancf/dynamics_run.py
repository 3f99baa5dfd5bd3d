"""Run a dynamic scene: integrate, then report the time series the scene asks for."""
from __future__ import annotations

import time

import numpy as np

from .dynamics import DynamicOptions, integrate_generalized_alpha
from .model import DynamicProblem, build_model
from .probes import line_points, probe
from .run import _finish, jacobian_statistics
from scene import tip_point


def dynamic_options(analysis: dict, extra_times=()) -> DynamicOptions:
    end, step = analysis["end_time"], analysis["output_step"]
    grid = np.arange(0.0, end + 0.5 * step, step)
    times = np.unique(np.concatenate([np.clip(grid, 0.0, end), [end], np.asarray(extra_times, float)]))
    return DynamicOptions(end_time=end, time_step=analysis["time_step"], adaptive=analysis["adaptive"],
                          rtol=analysis["rtol"], atol=analysis["atol"], rho_inf=analysis["rho_inf"],
                          output_times=tuple(times))


def integrator(name: str):
    if name == "radau":
        from .radau import integrate_radau          # noqa: PLC0415
        return integrate_radau
    return integrate_generalized_alpha


def run_dynamic(scene: dict) -> dict:
    start = time.perf_counter()
    model = build_model(scene, dynamic=True)
    problem = DynamicProblem(model)
    analysis = scene["analysis"]
    line_times = [t for line in scene["lines"] for t in (line["times"] or [analysis["end_time"]])]
    options = dynamic_options(analysis, line_times)
    setup = time.perf_counter() - start
    q0 = model.initial_free_coordinates()
    trajectory = integrator(analysis["integrator"])(problem, q0, np.zeros_like(q0), options)

    beam, tip = model.beam, tip_point(scene)
    series = {"t": trajectory.t.tolist(), "tip_displacement": [], "energy": [], "J_min": [], "J_max": []}
    series.update({p["name"]: [] for p in scene["probes"]})
    states = {}
    for t, q, v in zip(trajectory.t, trajectory.q, trajectory.v):
        e = model.coordinates(q, t)
        states[round(float(t), 12)] = e
        series["tip_displacement"].append(probe(beam, e, tip, "displacement"))
        for p in scene["probes"]:
            series[p["name"]].append(probe(beam, e, p["at"], p["quantity"]))
        series["energy"].append(problem.energy(q, v, t))
        J = jacobian_statistics(model, model.displacements(q, t))
        series["J_min"].append(J["min"])
        series["J_max"].append(J["max"])
    lines = {}
    for line in scene["lines"]:
        s, points = line_points(line["start"], line["end"], line["points"])
        lines[line["name"]] = {"s": s.tolist(), "times": [], "values": []}
        for t in line["times"] or [analysis["end_time"]]:
            e = states.get(round(float(t), 12))
            if e is not None:
                lines[line["name"]]["times"].append(t)
                lines[line["name"]]["values"].append([probe(beam, e, p, line["quantity"]) for p in points])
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
    return _finish(result, model, scene, start)
