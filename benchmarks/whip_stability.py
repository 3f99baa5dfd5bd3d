"""A linearized stability look along the ANCF rubber whip.

    python -m benchmarks.whip_stability [--layers 1 3] [--treatment sri] [--until 0.45]

Integrates the rubber cantilever (SPEC 6 scene 3, generalized-alpha as the
scene says) and, at every output time, solves the small-vibration problem of
the *deformed* state, K(q(t)) phi = omega^2 M phi (K the reduced tangent of
the state, M the mass), for its lowest eigenvalues.  omega^2 < 0 is a
direction in which the state is statically unstable: a perturbation along it
grows like exp(sqrt(-omega^2) t).  Each eigenvector is named by how much of
its tip motion is out of the plane Z = 0 (``z share``: |dZ| / |d(X, Y, Z)| of
the tip).  Written to ``results/whip/stability.json`` (and printed), with
provenance.  A diagnostic, not a study: it needs the states, which a run's
result does not keep.
"""
from __future__ import annotations

import argparse
import sys

import numpy as np
import scipy.sparse.linalg as spla

from scene.cli import refusals

with refusals():             # ANCF_KERNELS=bogus: one line and exit status 2
    from ancf.solvers.generalized_alpha import DynamicOptions, integrate_generalized_alpha
    from ancf.model import DynamicProblem, build_model
    from ancf.run.probes import displacement
from scene import load_scene, provenance, tip_point
from scene.files import write_json_atomic

SCENE = provenance.REPOSITORY / "studies" / "scenes" / "rubber_cantilever.toml"
OUT = provenance.REPOSITORY / "results" / "whip" / "stability.json"


def lowest(problem, q, t, tip, count=4):
    """The ``count`` lowest omega^2 (1/s^2) of the state (q, t) and the Z shares of their tip motion."""
    _, K = problem.force_and_stiffness(q, t)
    M = problem.mass
    shift = -1e3       # below every positive omega^2 of interest, above the unstable ones we look for
    values, vectors = spla.eigsh(K.tocsc(), k=count, M=M.tocsc(), sigma=shift, which="LM")
    order = np.argsort(values)
    model = problem.model
    shares = []
    for i in order:
        du = model.null_space.expand(vectors[:, i], t) - model.null_space.expand(0 * vectors[:, i], t)
        d = displacement(model.beam, model.beam.reference_slots().ravel() + du, tip)
        shares.append(float(abs(d[2]) / (np.linalg.norm(d) or 1.0)))
    return values[order].tolist(), shares


def look(layers: int, treatment: str, until: float) -> dict:
    scene = load_scene(SCENE, [f"beam.layers={layers}", f"locking.treatment={treatment}",
                               f"analysis.end_time={until}", "analysis.output_step=0.01"])
    tip_at = tip_point(scene)
    model = build_model(scene, dynamic=True)
    problem = DynamicProblem(model)
    q0 = model.initial_free_coordinates()
    trajectory = integrate_generalized_alpha(problem, q0, np.zeros_like(q0), DynamicOptions.from_scene(scene))
    rows = []
    for t, q in zip(trajectory.t, trajectory.q):
        values, shares = lowest(problem, q, t, tip_at)
        tip = displacement(model.beam, model.coordinates(q, t), tip_at)
        rows.append({"t": float(t), "omega2": values, "z_share": shares, "tip_z": float(tip[2])})
        unstable = [f"{v:.3g} (z {s:.2f})" for v, s in zip(values, shares) if v < 0]
        print(f"NoL {layers} {treatment} t = {t:.2f} s: lowest omega^2 {values[0]:.4g} 1/s^2 "
              f"(z share {shares[0]:.2f}); tip Z {tip[2]:.3g} m" + (f"; UNSTABLE: {', '.join(unstable)}"
                                                                       if unstable else ""), flush=True)
    return {"layers": layers, "treatment": treatment, "converged": trajectory.converged, "states": rows}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m benchmarks.whip_stability")
    parser.add_argument("--layers", type=int, nargs="+", default=[1, 3])
    parser.add_argument("--treatment", default="sri")
    parser.add_argument("--until", type=float, default=0.45)
    args = parser.parse_args(argv)
    runs = [look(n, args.treatment, args.until) for n in args.layers]
    record = {"what": "lowest omega^2 of K(q(t)) phi = omega^2 M phi along the ANCF rubber whip",
              "command": " ".join(sys.argv), "runs": runs,
              "provenance": {"git": provenance.git_state(), "date": provenance.now(),
                             "versions": provenance.library_versions(), "machine": provenance.machine()}}
    OUT.parent.mkdir(parents=True, exist_ok=True)
    write_json_atomic(OUT, record)
    print(f"wrote {OUT}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
