"""What a checkpoint costs: wall time per write and size, for the largest dynamic models of the studies.

    python -m benchmarks.checkpoint_cost [--steps 20]

Runs the first ``--steps`` steps of the largest dynamic meshes the studies
use -- the solid rubber cantilever on q2-q1 [120,3,3] (1080 hexahedra, the
``reference`` study's largest dynamic mesh) and [240,2,2], and the ANCF
rubber beam with the 42-coordinate element and 120 elements (the largest
dynamic ANCF model of the ``rubber`` study) -- with
``analysis.checkpoint_every`` so small that a checkpoint is written after
every step, through the solvers' own code (:mod:`scene.checkpoint`).  Each
write's cost is the gathering of the state (every rank's arrays to rank 0 for
the solid), its encoding and the atomic write with its fsyncs; the steps'
own cost is the run's wall time without the checkpoints.  Writes
``results/reference/checkpoint_cost.{json,md}`` with the machine
(docs/ancf.md "Long runs" quotes it).
"""
from __future__ import annotations

import argparse
import os
import sys
import tempfile
from pathlib import Path

from scene import load_scene
from scene.files import write_json_atomic, write_text_atomic
from scene.provenance import git_state, library_versions, machine, now

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "results" / "reference"
RUBBER = ROOT / "studies" / "scenes" / "rubber_cantilever.toml"
MODELS = (
    ("solid q2-q1 [120,3,3]", "reference_fem", ["reference.divisions=[120,3,3]"]),
    ("solid q2-q1 [240,2,2]", "reference_fem", ["reference.divisions=[240,2,2]"]),
    ("ANCF 42-coordinate, 120 elements", "ancf", ["beam.element=quadratic-section", "beam.elements=120",
                                                  "analysis.integrator=generalized-alpha", "analysis.adaptive=false"]),
)


def measure(solver: str, overrides: list, steps: int) -> dict:
    """The first ``steps`` steps at 1 ms with a checkpoint after each: what they cost."""
    with tempfile.TemporaryDirectory(prefix="checkpoint-cost-") as folder:
        scene = load_scene(RUBBER, [*overrides, f"analysis.end_time={steps * 1e-3}", "analysis.output_step=1e-3",
                                    "analysis.time_step=1e-3", "analysis.checkpoint_every=1e-9"])
        if solver == "ancf":
            from ancf.run import run_scene
            result = run_scene(scene, checkpoint_dir=folder)
        else:
            from reference_fem.run import run_scene
            result = run_scene(scene, checkpoint_dir=folder)
    written = result["checkpoints"]
    solve = result["timings"]["solve_s"]
    return {"dofs": result["dofs"], "writes": written["writes"], "bytes": written["bytes"],
            "write_s": written["write_s"] / written["writes"],
            "step_s": (solve - written["write_s"]) / written["writes"]}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m benchmarks.checkpoint_cost", description=__doc__.split("\n")[0])
    parser.add_argument("--steps", type=int, default=20)
    args = parser.parse_args(argv)
    load, started = os.getloadavg(), now()
    rows = {label: measure(solver, overrides, args.steps) for label, solver, overrides in MODELS}
    record = {"rows": rows, "provenance": {
        "command": " ".join(["python -m benchmarks.checkpoint_cost", *sys.argv[1:]]), "date": started,
        "git": git_state(), "versions": library_versions(), "machine": machine(), "load_average_at_start": load}}
    OUT.mkdir(parents=True, exist_ok=True)
    write_json_atomic(OUT / "checkpoint_cost.json", record)
    m = record["provenance"]["machine"]
    lines = ["# What a checkpoint costs", "",
             f"The first {args.steps} steps (1 ms) of the rubber cantilever with a checkpoint after every step "
             "(`python -m benchmarks.checkpoint_cost`); per write: the state gathered, encoded and written "
             "atomically (fsync), against one step of the run itself.", "",
             "| model | unknowns | checkpoint size | per write | one step | write / step |",
             "|---|---:|---:|---:|---:|---:|"]
    for label, r in rows.items():
        lines.append(f"| {label} | {r['dofs']} | {r['bytes'] / 2**20:.2f} MiB | {1e3 * r['write_s']:.1f} ms | "
                     f"{1e3 * r['step_s']:.1f} ms | {r['write_s'] / r['step_s']:.3f} |")
    lines += ["", f"Machine: {m.get('cpu', '?')}, {m.get('cores', '?')} cores; load average at start "
                  f"{load[0]:.2f}; {started}; commit {record['provenance']['git'].get('commit')}."]
    write_text_atomic(OUT / "checkpoint_cost.md", "\n".join(lines) + "\n")
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main())
