"""What every ANCF run reports, static or dynamic: the configuration at material
points, J statistics, and the header, provenance and strict-JSON finish of a result.

A run module (:mod:`ancf.run.statics`, :mod:`ancf.run.dynamics`, :mod:`ancf.run.modal`) builds its own
fields and hands them to :func:`complete`; nothing here knows which analysis ran.
"""
from __future__ import annotations

import inspect
import time
from pathlib import Path

import numpy as np

from scene import tip_point
from scene.files import finite
from scene.provenance import git_state, library_versions, machine, now

from ancf import __version__
from ancf.element.kernels import BACKEND

from .probes import RECOVERED, STRESS_QUANTITIES, State, line_points, probe, recovered_at, section, stresses_along


def jacobian_statistics(model, u) -> dict:
    """Volume-weighted mean, min and max of J over all volume integration points."""
    J = model.elastic.jacobians(u)
    w = model.elastic.volume.w
    return {"mean": float(np.sum(J * w) / (w.sum() * J.shape[0])), "min": float(J.min()),
            "max": float(J.max())}


def configuration(model, scene, q, t=0.0) -> dict:
    """Tip displacement (SPEC section 4), probes, lines, J statistics and, if the scene
    asks for them, section resultants (SPEC 10) of one state."""
    state = State(model, q, t)
    out = {"tip_displacement": probe(state, tip_point(scene), "displacement"),
           "probes": {p["name"]: probe_value(state, p) for p in scene["probes"]},
           "lines": {}, "J": jacobian_statistics(model, model.displacements(q, t))}
    for line in scene["lines"]:
        s, _ = line_points(line["start"], line["end"], line["points"])
        out["lines"][line["name"]] = {"s": s.tolist(), "values": line_values(state, line)}
    if scene["sections"]:
        out["sections"] = {sec["name"]: section_values(state, sec, scene) for sec in scene["sections"]}
    return out


def probe_value(state: State, probe_item: dict):
    """The value of one of the scene's ``[[probes]]`` in a state."""
    return probe(state, probe_item["at"], probe_item["quantity"], probe_item["side"])


def line_values(state: State, line: dict) -> list:
    """The values of one of the scene's ``[[lines]]`` at its points in a state."""
    _, points = line_points(line["start"], line["end"], line["points"])
    side = line["side"]
    if line["quantity"] == RECOVERED:               # the points of one element at once
        return recovered_at(state, points, side)
    if line["quantity"] in STRESS_QUANTITIES:
        return stresses_along(state, points, line["quantity"], side)
    return [probe(state, p, line["quantity"], side) for p in points]


def section_values(state: State, sec: dict, scene: dict) -> dict:
    """The resultants of one of the scene's ``[[sections]]`` in a state (:func:`ancf.run.probes.section`)."""
    return section(state, sec["x"], sec["side"], scene["material"]["density"])


def provenance() -> dict:
    """Where a result came from (:mod:`scene.provenance`): code version, commit, libraries, machine, date."""
    git = git_state()
    return {"ancf": __version__, "git_commit": git["commit"], "git_dirty": git["dirty"], "date": now(),
            "versions": library_versions(), "machine": machine(), "kernels": BACKEND}


def complete(result: dict, model, scene: dict, start: float) -> dict:
    """The header, wall time, provenance and resolved scene around ``result``, as strict JSON values.

    A NaN or an infinity anywhere becomes null and is named in ``nonfinite``;
    a run whose result holds one is not reported as converged (an overflow is
    never a success: tests/test_ancf_nonfinite.py).
    """
    out = {"solver": "ancf", "version": __version__, "scene": scene["scene"]["name"],
           "analysis": scene["analysis"]["type"], "dofs": model.null_space.n_free,
           "coordinates": model.beam.n_coordinates, "effects": list(model.effects),
           "treatment": scene["locking"]["treatment"], "layers": scene["beam"]["layers"],
           "elements": scene["beam"]["elements"]}
    out.update(result)
    out["wall_time_s"] = time.perf_counter() - start + out.get("timings", {}).get("before_resume_s", 0.0)
    bad = []
    for key in list(out):
        replaced = []
        out[key] = finite(out[key], replaced)
        if replaced:
            bad.append(key)
    if bad:
        out["nonfinite"] = f"not finite, reported as null: {', '.join(bad)}"
        if out.get("converged"):
            out["converged"] = False
            out["message"] = f"inadmissible: the result overflowed ({', '.join(bad)} not finite)"
    out["provenance"] = provenance()
    out["resolved_scene"] = finite(scene)
    return out


def monitored(solve, bar):
    """``solve`` reporting each accepted step to ``bar`` through its ``monitor`` argument, if it has one."""
    if "monitor" not in inspect.signature(solve).parameters:
        return solve

    def call(*args, **kwargs):
        return solve(*args, monitor=lambda value, newton=0: bar.update_to(value, newton=newton), **kwargs)
    return call


def write_vtk(scene: dict, model, states) -> list[str]:
    """The VTK files of ``(time, q)`` states in ``output.directory`` (:mod:`ancf.run.vtk`); their names."""
    from .vtk import write_states                  # noqa: PLC0415 (only when asked for)
    return write_states(Path(scene["output"]["directory"]), scene["scene"]["name"], model, states)
