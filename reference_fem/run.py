"""``run_scene``: one resolved scene through the solid reference.

This is the interface the studies code against (see ``docs/reference_fem.md``):

    run_scene(scene: dict, *, comm=MPI.COMM_WORLD, progress=False) -> dict

The scene is the resolved dict of :func:`scene.load_scene`.  The solid
reads ``beam.length/height/width``, ``material.*``, ``gravity.*``, ``end_load.*``,
``supports.clamp``, ``joints``, ``analysis.*``, ``probes``, ``lines``,
``sections``, ``output.*`` and ``reference.*``; the ANCF-only keys (elements, layers,
locking, quadrature) do not concern it.  A modal run (``analysis.type =
"modal"``, SPEC 9, :mod:`.modal`) reads no gravity, base motion, probe, line
or VTK switch: it vibrates about the unloaded reference and reports
``frequencies_hz`` and ``modes`` (and ``tip_displacement = [0, 0, 0]``).

``tip_displacement`` is always the displacement of the material point
``scene.tip_point`` = (L, 0, 0) (SPEC section 4), the final value and, in
dynamics, ``time_series["tip_displacement"]``; the probes are under
``probes`` (and, in dynamics, beside the solid's own series in
``time_series``, whose names they may not take); stresses and pressures at
probes and lines and the section resultants (``sections``, present only when
the scene has sections) are :mod:`.probes` and :mod:`.sections` (SPEC 10).  The returned dict is the
JSON written (strict: see :func:`.output.strict`).  ``progress=True`` draws a
bar on stderr (rank 0) for a run longer than a few seconds; the study
runner's in-process call stays silent.
"""
from __future__ import annotations

import math
import time
from pathlib import Path

from mpi4py import MPI

from scene import SceneError, interruption
from scene.checkpoint import long_run
from scene.progress import bar

from . import jit
from .formulation import DeadLoad, Discretization, set_constant
from .materials import Material
from .mesh import beam_mesh
from .output import check_output_directory, on_rank0, provenance, strict, write_json
from .probes import Probes
from .scene_checks import check_scene


def supports(disc, scene):
    """Dirichlet conditions: the clamp and the joints (SPEC sections 5 and 7).

    Returns ``(bcs, moving)`` with ``moving`` a list of ``(value function,
    joint)`` whose prescribed displacement follows the joint's base motion.
    Small vibrations (``analysis.type = "modal"``) hold every joint at its
    reference point and may have no support at all (a free body's six
    rigid-body modes)."""
    bcs, moving = [], []
    modal = scene["analysis"]["type"] == "modal"
    if scene["supports"]["clamp"]:
        bcs.append(disc.clamp())
    for n, joint in enumerate(scene["joints"]):
        bc, value = disc.pin(joint["at"], scene["reference"]["pin"], key=f"joints.{n}.at")
        bcs.append(bc)
        if not modal and joint["base_motion"] is not None:
            moving.append((value, joint["base_motion"]))
    if not bcs and not modal:
        raise SceneError("supports.clamp", "the solid needs a clamp or a joint (a free body has no static state)")
    return bcs, moving


def base_displacement(motion, t):
    """``A sin(2 pi f t + phase)``: the joint's prescribed displacement (SPEC section 5)."""
    s = math.sin(2 * math.pi * motion["frequency"] * t + motion["phase"])
    return [a * s for a in motion["amplitude"]]


def _prepare_output(scene):
    out_dir = check_output_directory(scene["output"]["directory"])
    return str(out_dir) if out_dir else None


def agreeing(comm):
    """``agree(flags)``: each flag as its maximum over the ranks (they stop and write together)."""
    def agree(flags):
        return tuple(comm.allreduce(int(flag), op=MPI.MAX) for flag in flags)
    return agree


def run_scene(scene: dict, *, comm=MPI.COMM_WORLD, progress: bool = False, checkpoint_dir=None,
              resume: bool = False) -> dict:
    """Run one resolved scene; see the module docstring and docs/reference_fem.md."""
    from .dynamics import DynamicSolver
    from .statics import StaticSolver
    start = time.perf_counter()
    on_rank0(comm, check_scene, scene)
    ref, analysis = scene["reference"], scene["analysis"]
    out_dir = on_rank0(comm, _prepare_output, scene)
    # every rank reads the same checkpoint; rank 0 writes it, gathered (DynamicSolver.solve)
    control = long_run(scene, "reference", Path(__file__).parent, checkpoint_dir, resume,
                       ranks=comm.size, agree=agreeing(comm))
    name = scene["scene"]["name"]
    modal = analysis["type"] == "modal"     # reads no effect, probe, line or VTK switch (SPEC 9)
    if not modal:
        load = DeadLoad.from_scene(scene)
    material = Material.from_scene(scene["material"])

    with jit.compile_lock(comm):
        t0 = time.perf_counter()
        mesh = beam_mesh(scene, comm)
        t1 = time.perf_counter()
        disc = Discretization(mesh, ref["element"], material, ref["quadrature_degree"])
        bcs, moving = supports(disc, scene)
        probes = fields = None
        if modal:                                   # SPEC 9: the pencil (K0, M) at the reference
            from .modal import ModalAnalysis
            solver = ModalAnalysis(disc, bcs, analysis["modes"])
        elif analysis["type"] == "static":
            solver = StaticSolver(disc, bcs, load, analysis, ref["load_steps"])
        else:
            def prescribe(t):
                for value, motion in moving:
                    set_constant(value, base_displacement(motion, t))
            solver = DynamicSolver(disc, bcs, load, analysis, ref, prescribe)
        if not modal:
            probes = Probes(disc, scene)
        if out_dir and not modal and scene["output"]["vtk"]:
            from .fields import FieldWriter
            fields = FieldWriter(disc, Path(out_dir) / f"{name}.reference.pvd")
        t2 = time.perf_counter()

    result = {"solver": "reference_fem", "scene": name, "analysis": analysis["type"],
              "element": ref["element"], "cell": ref["cell"], "divisions": list(ref["divisions"]),
              "grading": ref.get("grading", 1.0),
              "quadrature_degree": ref["quadrature_degree"], "material": material.model,
              "dofs": disc.dofs}
    draw = progress and comm.rank == 0
    if modal:
        outcome = solver.solve()
        t3 = time.perf_counter()
        # small vibrations are about the unloaded reference: the tip is where it was
        result.update(outcome.fields(), tip_displacement=[0.0, 0.0, 0.0] if outcome.converged else None,
                      newton_iterations=0, probes={}, lines={})
    elif analysis["type"] == "static":
        shown = bar(1.0, f"{name}: load factor", "", draw)
        try:
            interruption.listen()
            outcome = solver.solve(shown, control)
        finally:
            shown.close()
        t3 = time.perf_counter()
        if outcome.stopped_by is not None:
            result.update(interruption.stopped_keys(outcome.stopped_by, outcome.load_factor))
        result.update(converged=outcome.converged, message=outcome.message,
                      newton_iterations=outcome.newton_iterations, load_steps=outcome.load_steps,
                      statistics={"load_steps": outcome.load_steps, "rejected_steps": outcome.rejected_steps,
                                  "newton_iterations": outcome.newton_iterations,
                                  "load_factor_reached": outcome.load_factor,
                                  "history": [[lam, its] for lam, its in outcome.history]})
        if outcome.converged:
            values = probes.evaluate()
            result.update(tip_displacement=values["tip"], probes=values["probes"], lines=values["lines"])
            if "sections" in values:            # only a scene with [[sections]] has the key
                result["sections"] = values["sections"]
            if fields:
                fields.write(1.0)
        else:
            result.update(tip_displacement=None, probes={}, lines={})
            if probes.sections:
                result["sections"] = {}
    else:
        shown = bar(analysis["end_time"], f"{name}: simulated time", "s", draw, forecast=comm.rank == 0)
        try:
            interruption.listen()
            outcome = solver.solve(probes, fields, shown, control)
        finally:
            shown.close()
        t3 = time.perf_counter()
        if outcome.stopped_by is not None:
            result.update(interruption.stopped_keys(outcome.stopped_by, outcome.statistics["end_time_reached"]))
        control.finished()
        result.update(control.summary())
        result.update(converged=outcome.converged, message=outcome.message,
                      newton_iterations=outcome.statistics["newton_iterations"],
                      statistics=outcome.statistics, time_series=outcome.time_series,
                      lines=outcome.lines, probes=outcome.probes,
                      tip_displacement=outcome.time_series["tip_displacement"][-1] if outcome.converged else None)
        if probes.sections:
            result["sections"] = outcome.sections
    if fields:
        fields.close()
    t4 = time.perf_counter()
    before = control.elapsed_before_s() if control.resumed_from is not None else 0.0
    result["wall_time_s"] = t4 - start + before
    result["timings"] = {"mesh_s": t1 - t0, "jit_s": t2 - t1, "solve_s": t3 - t2, "output_s": t4 - t3}
    if before:                                   # the wall time counts the runs it continues
        result["timings"]["before_resume_s"] = before
    result["provenance"] = provenance(comm)
    result = strict(result)
    if out_dir and comm.rank == 0:
        write_json(Path(out_dir) / f"{name}.reference.json", result)
        if analysis["type"] == "dynamic":
            from .dynamics import write_time_series
            write_time_series(Path(out_dir) / f"{name}.reference.csv", result["time_series"])
    return result
