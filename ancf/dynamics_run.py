"""Run a dynamic scene: integrate, then report the time series the scene asks for."""
from __future__ import annotations

import time

import numpy as np

from scene import tip_point

from .dynamics import DynamicOptions, integrate_generalized_alpha
from .model import DynamicProblem, build_model
from .probes import line_points, probe
from .report import complete, jacobian_statistics, monitored, write_vtk


def integrator(name: str):
    if name == "radau":
        from .radau import integrate_radau          # noqa: PLC0415
        return integrate_radau
    return integrate_generalized_alpha


def run_dynamic(scene: dict, bar) -> dict:
    """Integrate ``scene`` (``analysis.type = dynamic``) and report it; ``bar`` shows the simulated time."""
    start = time.perf_counter()
    model = build_model(scene, dynamic=True)
    problem = DynamicProblem(model)
    analysis = scene["analysis"]
    line_times = [t for line in scene["lines"] for t in (line["times"] or [analysis["end_time"]])]
    options = DynamicOptions.from_scene(scene, line_times)
    setup = time.perf_counter() - start
    q0 = model.initial_free_coordinates()
    try:
        trajectory = monitored(integrator(analysis["integrator"]), bar)(problem, q0, np.zeros_like(q0), options)
    except ArithmeticError as err:          # a state the integrator refuses (J <= 0, not finite)
        return _not_solved(model, scene, start, setup, f"inadmissible: {err}")

    beam, tip = model.beam, tip_point(scene)
    series = {"t": trajectory.t.tolist(), "tip_displacement": [], "energy": [], "J_min": [], "J_max": []}
    series.update({p["name"]: [] for p in scene["probes"]})
    states = {}
    for t, q, v in zip(trajectory.t, trajectory.q, trajectory.v):
        e = model.coordinates(q, t)
        states[round(float(t), 12)] = e
        try:
            energy = problem.energy(q, v, t)
        except ArithmeticError as err:      # an output state that is no state (J <= 0): say where
            return _not_solved(model, scene, start, setup, f"the output state at t = {t:.6g} s is "
                               f"inadmissible: {err}")
        series["tip_displacement"].append(probe(beam, e, tip, "displacement"))
        for p in scene["probes"]:
            series[p["name"]].append(probe(beam, e, p["at"], p["quantity"]))
        series["energy"].append(energy)
        J = jacobian_statistics(model, model.displacements(q, t))
        series["J_min"].append(J["min"])
        series["J_max"].append(J["max"])
    lines = {}
    for line in scene["lines"]:
        s, points = line_points(line["start"], line["end"], line["points"])
        lines[line["name"]] = {"s": s.tolist(), "times": [], "values": []}
        for t in line["times"] or [analysis["end_time"]]:
            e = states.get(round(float(t), 12))
            if e is not None:                  # None: the integration stopped before t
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
    if scene["output"]["vtk"] and scene["output"]["directory"]:
        result["files"] = write_vtk(scene, model, list(zip(trajectory.t, trajectory.q)))
    return complete(result, model, scene, start)


def _not_solved(model, scene, start, setup, message) -> dict:
    """The result of an integration that raised: its counters are unknown (None)."""
    result = {"converged": False, "message": message, "integrator": scene["analysis"]["integrator"],
              "final_time": None, "tip_displacement": None, "newton_iterations": None, "steps": None,
              "rejected_steps": None, "factorizations": None, "probes": {}, "lines": {},
              "time_series": None, "timings": {"setup_s": setup, "solve_s": time.perf_counter() - start - setup}}
    return complete(result, model, scene, start)
