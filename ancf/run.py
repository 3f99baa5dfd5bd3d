"""Run one resolved scene and report it as a JSON-serialisable dict.

The result always says whether the solve converged; a quantity computed from
a state that did not converge is reported as ``None``, never as a number.
"""
from __future__ import annotations

import datetime
import os
import platform
import socket
import subprocess
import time
from pathlib import Path

import numpy as np
import scipy

from . import __version__
from .model import StaticProblem, build_model
from .probes import line_points, probe
from scene import SceneError, tip_point
from .statics import StaticOptions, solve_static


def static_options(analysis: dict) -> StaticOptions:
    return StaticOptions(load_steps=analysis["load_steps"], max_load_steps=analysis["max_load_steps"],
                         min_increment=analysis["min_increment"], tolerance=analysis["tolerance"],
                         max_iterations=analysis["max_iterations"],
                         carry_pressure=analysis["newton"] == "mixed")


def jacobian_statistics(model, u) -> dict:
    """Volume-weighted mean, min and max of J over all volume integration points."""
    J = model.elastic.jacobians(u)
    w = model.elastic.volume.w
    return {"mean": float(np.sum(J * w) / (w.sum() * J.shape[0])), "min": float(J.min()),
            "max": float(J.max())}


def report_configuration(model, scene, q, t=0.0) -> dict:
    beam, e = model.beam, model.coordinates(q, t)
    tip = probe(beam, e, tip_point(scene), "displacement")
    out = {"tip_displacement": tip,
           "probes": {p["name"]: probe(beam, e, p["at"], p["quantity"]) for p in scene["probes"]},
           "lines": {}, "J": jacobian_statistics(model, model.displacements(q, t))}
    for line in scene["lines"]:
        s, points = line_points(line["start"], line["end"], line["points"])
        out["lines"][line["name"]] = {"s": s.tolist(),
                                      "values": [probe(beam, e, p, line["quantity"]) for p in points]}
    return out


def run_static(scene: dict) -> dict:
    start = time.perf_counter()
    for n, joint in enumerate(scene["joints"]):
        if joint["base_motion"] is not None:
            raise SceneError(f"joints.{n}.base_motion", "base motion needs analysis.type = dynamic")
    model = build_model(scene, dynamic=False)
    setup = time.perf_counter() - start
    problem = StaticProblem(model)
    solution = solve_static(problem, model.initial_free_coordinates(), static_options(scene["analysis"]))
    result = {
        "converged": solution.converged, "message": solution.message,
        "load_factor": solution.load_factor, "newton_iterations": solution.newton_iterations,
        "load_steps": solution.load_steps, "rejected_steps": solution.rejected_steps,
        "line_search_cuts": solution.line_search_cuts,
        "residual_history": solution.history,
    }
    outputs = report_configuration(model, scene, solution.q)
    if not solution.converged:
        outputs = {key: None for key in outputs}
    result.update(outputs)
    result["timings"] = {"setup_s": setup, "solve_s": solution.wall_time_s}
    return _finish(result, model, scene, start)


def provenance() -> dict:
    """Where a result came from: code version, libraries, machine, date."""
    root = Path(__file__).resolve().parents[1]
    try:
        commit = subprocess.run(["git", "-C", str(root), "rev-parse", "HEAD"], capture_output=True,
                                text=True, timeout=10, check=True).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        commit = None
    return {"ancf": __version__, "git_commit": commit,
            "date": datetime.datetime.now(datetime.timezone.utc).astimezone().isoformat(timespec="seconds"),
            "versions": {"python": platform.python_version(), "numpy": np.__version__,
                         "scipy": scipy.__version__},
            "machine": {"hostname": socket.gethostname(), "cores": os.cpu_count(),
                        "system": f"{platform.system()} {platform.release()}"}}


def _finish(result, model, scene, start) -> dict:
    header = {"solver": "ancf", "version": __version__, "scene": scene["scene"]["name"],
              "analysis": scene["analysis"]["type"], "dofs": model.null_space.n_free,
              "coordinates": model.beam.n_coordinates, "effects": list(model.effects),
              "treatment": scene["locking"]["treatment"], "layers": scene["beam"]["layers"],
              "elements": scene["beam"]["elements"]}
    header.update(result)
    header["wall_time_s"] = time.perf_counter() - start
    header["provenance"] = provenance()
    header["resolved_scene"] = scene
    return header


def run_scene(scene: dict) -> dict:
    """Run a resolved scene; see the module docstring for what the dict holds."""
    if scene["analysis"]["type"] == "static":
        return run_static(scene)
    from .dynamics_run import run_dynamic          # noqa: PLC0415 (dynamics only when asked for)
    return run_dynamic(scene)
