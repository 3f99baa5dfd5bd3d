"""Run one resolved scene: check it, size it, then statics, dynamics or modal (imported when asked for).

``run_scene(scene) -> dict`` is the entry point of the CLI and of the study
worker (which calls it in process: it is silent unless ``progress``).  The
dict is strict JSON (no NaN, no infinity: :func:`ancf.run.report.complete`) and
always says whether the run converged; a quantity of a state that did not
converge is ``None``.  A scene this code refuses raises
:class:`scene.SceneError` before anything is built (exit status 2).

Long runs (docs/ancf.md "Long runs"): a signal (:mod:`scene.interruption`) stops
a static or dynamic run after its current step; the result then has
``"status": "interrupted"``, ``interrupted_at`` (the time or load factor
reached) and ``signal``.  A dynamic run writes its checkpoint
(:mod:`scene.checkpoint`) into ``checkpoint_dir`` (by default
``output.directory``; none without one) every ``analysis.checkpoint_every``
seconds of wall time and when interrupted; ``resume=True`` continues from the
checkpoint there.
"""
from __future__ import annotations

from pathlib import Path

from scene import SceneError
from scene.checkpoint import long_run
from scene.progress import bar
from scene.resources import check_memory

from ancf.model.budget import memory_estimate, trajectory_bytes_per_sample


def check_scene(scene: dict) -> None:
    """The cheap ANCF checks of a resolved scene that need no model; SceneError if refused."""
    from ancf.element.treatments import check_treatment     # noqa: PLC0415 (only it reads the treatment)
    from ancf.element.quadrature import check_rule          # noqa: PLC0415
    from ancf.element.shape import ELEMENTS                 # noqa: PLC0415
    beam = scene["beam"]
    check_treatment(scene["locking"]["treatment"], beam["element"], scene["quadrature"]["axial"], beam["elements"])
    check_rule(scene["quadrature"]["axial"], scene["quadrature"]["cross"], ELEMENTS[beam["element"]].smallest_cross)
    asked = [] if scene["analysis"]["type"] == "modal" else [   # a modal run reads no probes or lines
        f"{kind}.{n}.quantity" for kind in ("probes", "lines") for n, item in enumerate(scene[kind])
        if item["quantity"] == "stress-recovered"]
    if asked and beam["elements"] < 2:
        raise SceneError(asked[0], "the recovered stress needs beam.elements >= 2 (it differentiates along the "
                                   "beam across neighbouring elements, docs/ancf.md \"Stresses\")")
    if scene["analysis"]["type"] == "static":
        if not scene["supports"]["clamp"] and not scene["joints"]:
            raise SceneError("supports.clamp", "a free body has no static equilibrium: set supports.clamp = "
                                               "true or add a [[joints]] entry (dynamics and modal runs may be free)")
        for n, joint in enumerate(scene["joints"]):
            if joint["base_motion"] is not None:
                raise SceneError(f"joints.{n}.base_motion", "base motion needs analysis.type = dynamic")


def check_samples_memory(scene: dict) -> None:
    """Refuse a time series the machine cannot hold: every output state keeps q and v."""
    if scene["analysis"]["type"] != "dynamic":
        return
    from scene.definition import output_samples     # noqa: PLC0415
    samples = output_samples(scene)
    check_memory(samples * trajectory_bytes_per_sample(scene), "analysis.output_step",
                 f"{samples:.4g} output states (analysis.end_time / analysis.output_step)")


def run_scene(scene: dict, progress: bool = False, checkpoint_dir=None, resume: bool = False) -> dict:
    """Run a resolved scene (:func:`scene.load_scene`); see the module docstring for the dict."""
    check_scene(scene)
    control = long_run(scene, "ancf", Path(__file__).parents[1], checkpoint_dir, resume)   # ancf/: its code
    check_samples_memory(scene)
    check_memory(memory_estimate(scene), "beam.elements",
                 f"{scene['beam']['elements']} elements x {scene['beam']['layers'] * scene['beam']['layers_z']} "
                 f"layer(s) x {scene['quadrature']['axial'] * scene['quadrature']['cross'] ** 2} points")
    kind = scene["analysis"]["type"]
    if kind == "static":
        from .statics import run_static              # noqa: PLC0415
        meter = bar(1.0, "ancf statics", "load", progress)
        run = run_static
    elif kind == "dynamic":
        from .dynamics import run_dynamic            # noqa: PLC0415
        meter = bar(scene["analysis"]["end_time"], "ancf dynamics", "s", progress, forecast=True)
        run = run_dynamic
    else:                                            # "modal": small vibrations, SPEC section 9
        from .modal import run_modal                 # noqa: PLC0415
        meter = bar(1.0, "ancf modal", "", progress)
        run = run_modal
    try:
        return run(scene, meter) if kind == "modal" else run(scene, meter, control)
    finally:
        meter.close()
