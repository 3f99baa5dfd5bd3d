"""Which CPU numba compiles the element kernels for: the host's, or a portable one.

numba compiles for the machine it runs on (its default: every instruction set
the CPU has, AVX-512 and FMA here).  ``NUMBA_CPU_NAME=generic`` compiles for a
baseline x86-64 instead.  The choice matters for two things, measured here in
one child process per target (numba reads the variable at start-up):

1. **Speed**: the median wall time of one force + tangent assembly of the
   Table-1 cantilever with 3 layers (sri, NH) and of its whole static solve.
2. **Agreement**: the tip of that solve and a hash of the assembled force and
   tangent, bit for bit.  The kernels are compiled without ``fastmath``, so LLVM
   may not reassociate sums or contract a * b + c into an FMA; if the two targets
   give the same bits, the target cannot be what makes another machine's
   results differ (OpenBLAS's kernels, chosen per CPU at run time, can:
   results/verify/cross_cpu.md).

Writes results/ancf/kernel_target.{json,md} with provenance.  Usage::

    .venv/bin/python -m benchmarks.kernel_target
"""
from __future__ import annotations

import hashlib
import json
import os
import subprocess
import sys
from pathlib import Path

from benchmarks.bench_ancf import median_time, provenance

OUT = Path(__file__).resolve().parents[1] / "results" / "ancf"
TARGETS = {"host": {}, "generic": {"NUMBA_CPU_NAME": "generic"}}
OVERRIDES = ["beam.layers=3", "locking.treatment=sri"]


def measure() -> dict:
    """In this process (its numba target set by the environment): timings, tip, hashes."""
    import numpy as np
    from ancf.model import StaticProblem, build_model
    from ancf.run import run_scene
    from scene import load_scene

    scene = load_scene(Path(__file__).resolve().parents[1] / "studies" / "scenes" / "cantilever.toml", OVERRIDES)
    model = build_model(scene)
    problem = StaticProblem(model)
    q = 1e-3 * np.random.default_rng(0).standard_normal(model.null_space.n_free)
    u = model.displacements(q)
    _, Q, K = model.elastic.evaluate(u)
    digest = hashlib.sha256(np.ascontiguousarray(Q).tobytes() + np.ascontiguousarray(K.data).tobytes()).hexdigest()
    result = run_scene(scene)
    return {"assembly_ms": 1e3 * median_time(lambda: model.elastic.evaluate(u)),
            "reduced_system_ms": 1e3 * median_time(lambda: problem.residual_and_tangent(q, 1.0)),
            "static_solve_s": median_time(lambda: run_scene(scene), repeat=5),
            "tip": [float.hex(float(x)) for x in result["tip_displacement"]],
            "newton_iterations": result["newton_iterations"], "force_tangent_sha256": digest[:16]}


def main() -> None:
    if os.environ.get("KERNEL_TARGET_CHILD"):
        print(json.dumps(measure()))
        return
    rows = {}
    for name, env in TARGETS.items():
        child = {k: v for k, v in os.environ.items() if k not in ("NUMBA_CPU_NAME", "NUMBA_CPU_FEATURES")}
        child.update(env, KERNEL_TARGET_CHILD="1")
        out = subprocess.run([sys.executable, "-m", "benchmarks.kernel_target"], env=child, check=True,
                             capture_output=True, text=True).stdout
        rows[name] = json.loads(out.strip().splitlines()[-1])
        print(name, rows[name], flush=True)
    same = rows["host"]["tip"] == rows["generic"]["tip"] and \
        rows["host"]["force_tangent_sha256"] == rows["generic"]["force_tangent_sha256"]
    record = {"targets": rows, "bit_identical": same, "scene": "cantilever.toml " + " ".join(OVERRIDES),
              "provenance": provenance("python -m benchmarks.kernel_target")}
    OUT.mkdir(parents=True, exist_ok=True)
    (OUT / "kernel_target.json").write_text(json.dumps(record, indent=1) + "\n")
    lines = ["# numba's target CPU: host against generic x86-64", "",
             f"Written by `python -m benchmarks.kernel_target` (module docstring: what is measured) on "
             f"{record['provenance']['date']}, commit {record['provenance']['git'].get('commit', '?')[:12]}, "
             f"load average at start {', '.join(f'{x:.1f}' for x in record['provenance']['load_average_at_start'])}. "
             f"Table-1 cantilever, {', '.join(OVERRIDES)}; medians.", "",
             "| target | assembly (ms) | reduced system (ms) | static solve (s) | Newton it. | force+tangent sha256 |",
             "|---|---|---|---|---|---|"]
    for name, r in rows.items():
        lines.append(f"| {name} | {r['assembly_ms']:.2f} | {r['reduced_system_ms']:.2f} | {r['static_solve_s']:.2f} | "
                     f"{r['newton_iterations']} | {r['force_tangent_sha256']} |")
    ratio = rows["generic"]["assembly_ms"] / rows["host"]["assembly_ms"]
    lines += ["", f"Assembly time generic / host: {ratio:.2f}. Tip and force+tangent bit-identical between the "
                  f"targets: {'yes' if same else 'no'}."]
    (OUT / "kernel_target.md").write_text("\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
