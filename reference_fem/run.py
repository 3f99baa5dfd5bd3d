"""``run_scene``: one resolved scene through the solid reference.

This is the interface the studies code against (see ``docs/reference_fem.md``):

    run_scene(scene: dict, *, comm=MPI.COMM_WORLD) -> dict

The scene is the resolved dict of :func:`scene.load_scene`.  The solid
reads ``beam.length/height/width``, ``material.*``, ``gravity.*``,
``supports.clamp``, ``joints``, ``analysis.*``, ``probes``, ``lines``,
``output.*`` and ``reference.*``; the ANCF-only keys (elements, layers,
locking, quadrature) do not concern it.
"""
from __future__ import annotations

import math
import time
from pathlib import Path

from mpi4py import MPI

from scene import SceneError

from . import jit
from .formulation import Discretization, set_constant
from .materials import Material
from .mesh import beam_mesh
from .output import FieldWriter, check_output_directory, provenance, write_json
from .probes import Probes


def supports(disc, scene):
    """Dirichlet conditions: the clamp and the joints (SPEC sections 5 and 7).

    Returns ``(bcs, moving)`` with ``moving`` a list of ``(value function,
    joint)`` whose prescribed displacement follows the joint's base motion."""
    bcs, moving = [], []
    if scene["supports"]["clamp"]:
        bcs.append(disc.clamp())
    for n, joint in enumerate(scene["joints"]):
        bc, value = disc.pin(joint["at"], scene["reference"]["pin"], key=f"joints.{n}.at")
        bcs.append(bc)
        if joint["base_motion"] is not None:
            moving.append((value, joint["base_motion"]))
    if not bcs:
        raise SceneError("supports.clamp", "the solid needs a clamp or a joint (a free body has no static state)")
    return bcs, moving


def base_displacement(motion, t):
    """``A sin(2 pi f t + phase)``: the joint's prescribed displacement (SPEC section 5)."""
    s = math.sin(2 * math.pi * motion["frequency"] * t + motion["phase"])
    return [a * s for a in motion["amplitude"]]


def _check_scene(scene):
    if scene["loads"]:
        raise SceneError("loads", "point forces are not supported by the solid reference "
                                  "(a point force on a 3D continuum is singular); use gravity")


def run_scene(scene: dict, *, comm=MPI.COMM_WORLD) -> dict:
    """Run one resolved scene; see the module docstring and docs/reference_fem.md."""
    from .dynamics import DynamicSolver
    from .statics import StaticSolver
    start = time.perf_counter()
    _check_scene(scene)
    ref, analysis = scene["reference"], scene["analysis"]
    out_dir = check_output_directory(scene["output"]["directory"]) if comm.rank == 0 else None
    out_dir = comm.bcast(str(out_dir) if out_dir else None)
    name = scene["scene"]["name"]
    gravity = scene["gravity"]["acceleration"] if scene["gravity"]["enabled"] else [0.0, 0.0, 0.0]
    material = Material.from_scene(scene["material"])

    with jit.compile_lock(comm):
        t0 = time.perf_counter()
        mesh = beam_mesh(scene, comm)
        t1 = time.perf_counter()
        disc = Discretization(mesh, ref["element"], material, ref["quadrature_degree"])
        bcs, moving = supports(disc, scene)
        if analysis["type"] == "static":
            solver = StaticSolver(disc, bcs, gravity, analysis, ref["load_steps"])
        else:
            def prescribe(t):
                for value, motion in moving:
                    set_constant(value, base_displacement(motion, t))
            solver = DynamicSolver(disc, bcs, gravity, analysis, ref, prescribe)
        probes = Probes(disc, scene)
        fields = None
        if out_dir and scene["output"]["vtk"]:
            fields = FieldWriter(disc, Path(out_dir) / f"{name}.reference.pvd")
        t2 = time.perf_counter()

    result = {"solver": "reference_fem", "scene": name, "analysis": analysis["type"],
              "element": ref["element"], "cell": ref["cell"], "divisions": list(ref["divisions"]),
              "quadrature_degree": ref["quadrature_degree"], "material": material.model,
              "dofs": disc.dofs}
    if analysis["type"] == "static":
        outcome = solver.solve()
        t3 = time.perf_counter()
        result.update(converged=outcome.converged, message=outcome.message,
                      newton_iterations=outcome.newton_iterations, load_steps=outcome.load_steps,
                      statistics={"load_steps": outcome.load_steps, "rejected_steps": outcome.rejected_steps,
                                  "newton_iterations": outcome.newton_iterations,
                                  "load_factor_reached": outcome.load_factor,
                                  "history": [[lam, its] for lam, its in outcome.history]})
        if outcome.converged:
            values = probes.evaluate()
            result["tip_displacement"] = values.pop("tip")
            result["lines"] = values.pop("lines")
            result["probes"] = values
            if fields:
                fields.write(1.0)
        else:
            result.update(tip_displacement=None, probes={}, lines={})
    else:
        outcome = solver.solve(probes, fields)
        t3 = time.perf_counter()
        result.update(converged=outcome.converged, message=outcome.message,
                      newton_iterations=outcome.statistics["newton_iterations"],
                      statistics=outcome.statistics, time_series=outcome.time_series,
                      lines=outcome.lines,
                      probes={k: v for k, v in outcome.time_series.items() if k not in ("t",)},
                      tip_displacement=outcome.time_series["tip_displacement"][-1] if outcome.converged else None)
    if fields:
        fields.close()
    t4 = time.perf_counter()
    result["wall_time_s"] = t4 - start
    result["timings"] = {"mesh_s": t1 - t0, "jit_s": t2 - t1, "solve_s": t3 - t2, "output_s": t4 - t3}
    result["provenance"] = provenance(comm.size)
    if out_dir and comm.rank == 0:
        write_json(Path(out_dir) / f"{name}.reference.json", result)
        if analysis["type"] == "dynamic":
            from .dynamics import write_time_series
            write_time_series(Path(out_dir) / f"{name}.reference.csv", result["time_series"])
    return result
