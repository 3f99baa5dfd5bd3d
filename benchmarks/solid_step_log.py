"""Every step attempt of a solid dynamic run, logged: why coarse rubber meshes stop at 0.9 s.

    python -m benchmarks.solid_step_log --label 30x2x2-rho0.9 \\
        --set 'reference.divisions=[30,2,2]' --set reference.time_step=1e-3

runs ``studies/scenes/rubber_cantilever.toml`` (or ``--scene``) with the
solid reference unchanged and writes, for each Newton solve of a step
(accepted or not), the time it starts from, the step, whether Newton
converged, its iterations and message, the smallest ``det F`` over the
quadrature points of the converged state, and the largest nodal |a| and |v|
it started from, to ``results/reference/step_logs/<label>.csv``, with the
run's outcome and provenance in ``<label>.json`` beside it.

It only observes: the solver's Newton solve is wrapped, not changed, so the
run is the one the study ``reference`` records (the same step sequence and
tip).  What it showed (docs/reference_fem.md, "Dynamics"): at the scenes'
``reference.rho_inf = 0.9`` the largest nodal acceleration of [30,2,2]
grows from about 1e3 to 1e5 m/s^2 between 0.83 and 0.89 s while |v| stays
near 3 m/s -- an unresolved vibration that generalized-alpha damps by a few
per cent a step only -- Newton fails at 1 ms, the halved steps feed it, and
a converged state with ``det F`` near 0 ends the run; at 0.5 the same mesh
runs through the second without a rejected step.
"""
from __future__ import annotations

import argparse
import csv
import json
import os
import sys
from pathlib import Path

import numpy as np

from scene import SceneError, load_scene, parse_override
from scene.files import write_json_atomic
from scene.provenance import git_state, library_versions, machine, now

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "results" / "reference" / "step_logs"
COLUMNS = ("t", "dt", "converged", "iterations", "message", "min_J", "max_abs_a", "max_abs_v")


def logged_run(scene: dict) -> tuple[dict, list[dict]]:
    """Run ``scene`` with the solid, each Newton solve of a step logged (module docstring)."""
    from reference_fem import dynamics
    from reference_fem.run import run_scene
    rows, original_init = [], dynamics.DynamicSolver.__init__

    def init(self, *args, **kwargs):
        original_init(self, *args, **kwargs)
        solve, owned = self.newton.solve, self.newton.u_owned

        def observed(force_scale):
            start = {"max_abs_a": float(np.max(np.abs(self.a_n.x.array[owned]))),
                     "max_abs_v": float(np.max(np.abs(self.v_n.x.array[owned])))}
            outcome = solve(force_scale)
            min_J = self.smallest_J()[0] if outcome.converged else None
            rows.append({**start, "dt": float(self.dt.value), "converged": outcome.converged,
                         "iterations": outcome.iterations, "message": outcome.message, "min_J": min_J})
            return outcome
        self.newton.solve = observed

    dynamics.DynamicSolver.__init__ = init
    try:
        result = run_scene(scene)
    finally:
        dynamics.DynamicSolver.__init__ = original_init
    return result, rows


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m benchmarks.solid_step_log", description=__doc__.split("\n")[0])
    parser.add_argument("--scene", default=str(ROOT / "studies" / "scenes" / "rubber_cantilever.toml"))
    parser.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="a scene override")
    parser.add_argument("--label", required=True, help="the log's file name")
    args = parser.parse_args(argv)
    try:
        scene = load_scene(args.scene, [parse_override(item) for item in args.set])
    except SceneError as err:        # bad input: one line, exit status 2
        print(f"solid_step_log: {err}", file=sys.stderr)
        return 2
    load, started = os.getloadavg(), now()
    result, rows = logged_run(scene)
    # a rejected attempt starts where the last accepted one ended; t is the start of each attempt
    t = 0.0
    for row in rows:
        row["t"] = t
        if row["converged"]:
            t += row["dt"]
    OUT.mkdir(parents=True, exist_ok=True)
    with open(OUT / f"{args.label}.csv", "w", newline="") as f:
        writer = csv.DictWriter(f, COLUMNS)
        writer.writeheader()
        writer.writerows({k: row[k] for k in COLUMNS} for row in rows)
    accepted = [r for r in rows if r["converged"]]
    summary = {"scene": args.scene, "overrides": args.set, "converged": result["converged"],
               "message": result["message"], "statistics": {k: v for k, v in result["statistics"].items()
                                                            if k != "rejections"},
               "attempts": len(rows), "max_abs_a": max(r["max_abs_a"] for r in rows),
               "min_J_of_accepted_steps": min((r["min_J"] for r in accepted), default=None),
               "provenance": {"command": " ".join(["python -m benchmarks.solid_step_log", *sys.argv[1:]]),
                              "date": started, "git": git_state(), "versions": library_versions(),
                              "machine": machine(), "load_average_at_start": load}}
    write_json_atomic(OUT / f"{args.label}.json", summary)
    print(json.dumps({k: summary[k] for k in ("converged", "message", "attempts", "max_abs_a",
                                              "min_J_of_accepted_steps")}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
