"""Benchmarks of the ANCF solver, recorded in results/ancf/.

    python -m benchmarks.bench_ancf statics      # assembly, static solves, the 30 cantilever cases
    python -m benchmarks.bench_ancf penalty      # Newton iterations against k: mixed and penalty iteration

(the dynamics benchmark is :mod:`benchmarks.bench_dynamics`).

The machine is shared and noisy: every timing is the median of repeated runs,
and the load average at the start is recorded with the results.
"""
from __future__ import annotations

import json
import os
import statistics
import sys
import time
from pathlib import Path

import numpy as np

from scene.cli import refusals

with refusals():                 # ANCF_KERNELS=bogus: one line and exit status 2
    from ancf.model import StaticProblem, build_model
    from ancf.run import run_scene
from scene import load_scene
from scene.provenance import git_state, library_versions, machine, now

ROOT = Path(__file__).resolve().parents[1]
SCENES = ROOT / "studies" / "scenes"
OUT = ROOT / "results" / "ancf"
MATERIALS = {"NH": ["material.model=neo-hookean", "material.mu10=1e6", "material.mu01=0"],
             "MR": ["material.model=mooney-rivlin", "material.mu10=0.8e6", "material.mu01=0.2e6"]}


def median_time(fn, repeat=15):
    fn()
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def provenance(command):
    return {"command": command, "date": now(), "git": git_state(), "versions": library_versions(),
            "machine": machine(), "load_average_at_start": os.getloadavg()}


def provenance_line(p: dict) -> str:
    """One Markdown line of a :func:`provenance`: command, date, commit, machine, load."""
    return (f"`{p['command']}`, {p['date']}, commit {p['git']['commit'][:12]}"
            f"{' (dirty)' if p['git'].get('dirty') else ''}, {p['machine'].get('cpu')} "
            f"({p['machine'].get('system')}), load average at start {p['load_average_at_start'][0]:.1f}")


def assembly_times():
    rows = []
    for layers in (1, 2, 3):
        for material in ("NH", "MR"):
            for treatment in ("sri", "fbar-constant", "fbar-cubic", "full"):
                scene = load_scene(SCENES / "cantilever.toml",
                                   [f"beam.layers={layers}", f"locking.treatment={treatment}", *MATERIALS[material]])
                model = build_model(scene)
                problem = StaticProblem(model)
                rng = np.random.default_rng(0)
                q = 1e-3 * rng.standard_normal(model.null_space.n_free)
                u = model.displacements(q)
                rows.append({"layers": layers, "material": material, "treatment": treatment,
                             "elements": model.beam.n_elements,
                             "assembly_ms": 1e3 * median_time(lambda: model.elastic.evaluate(u)),
                             "reduced_system_ms": 1e3 * median_time(lambda: problem.residual_and_tangent(q, 1.0)),
                             "energy_ms": 1e3 * median_time(lambda: model.elastic.energy(u))})
    return rows


def static_solves(cases, repeat=1):
    rows = []
    for material, treatment, layers in cases:
        scene = load_scene(SCENES / "cantilever.toml",
                           [f"beam.layers={layers}", f"locking.treatment={treatment}", *MATERIALS[material]])
        runs = [run_scene(scene) for _ in range(repeat)]
        r = runs[0]
        rows.append({"material": material, "treatment": treatment, "layers": layers, "dofs": r["dofs"],
                     "converged": all(x["converged"] for x in runs), "tip_dx": r["tip_displacement"] and r["tip_displacement"][0],
                     "tip_dy": r["tip_displacement"] and r["tip_displacement"][1],
                     "newton_iterations": r["newton_iterations"], "load_steps": r["load_steps"],
                     "rejected_steps": r["rejected_steps"],
                     "wall_time_s": statistics.median(x["wall_time_s"] for x in runs)})
    return rows


def markdown_table(rows, columns, formats):
    lines = ["| " + " | ".join(columns) + " |", "|" + "---|" * len(columns)]
    for row in rows:
        lines.append("| " + " | ".join(format(row[c], formats.get(c, "")) if row[c] is not None else "-"
                                       for c in columns) + " |")
    return "\n".join(lines)


def write(name, data, markdown):
    OUT.mkdir(parents=True, exist_ok=True)
    (OUT / f"{name}.json").write_text(json.dumps(data, indent=1))
    (OUT / f"{name}.md").write_text(markdown)
    print(markdown)


def statics():
    prov = provenance("python -m benchmarks.bench_ancf statics")
    assembly = assembly_times()
    headline = static_solves([("NH", t, n) for t in ("fbar-constant", "sri") for n in (1, 2, 3)], repeat=3)
    start = time.perf_counter()
    all_cases = static_solves([(m, t, n) for m in ("NH", "MR")
                               for t in ("sri", "fbar-constant", "fbar-linear", "fbar-quadratic", "fbar-cubic")
                               for n in (1, 2, 3)])
    total = time.perf_counter() - start
    fmt = {"assembly_ms": ".1f", "reduced_system_ms": ".1f", "energy_ms": ".1f", "wall_time_s": ".2f",
           "tip_dx": ".5f", "tip_dy": ".5f"}
    md = [f"# ANCF statics benchmark\n\n`{prov['command']}`, {prov['date']}, {prov['machine']['cpu']} "
          f"({prov['machine']['cores']} cores), load average at start {prov['load_average_at_start'][0]:.1f}, "
          f"commit {prov['git']['commit']} (dirty: {prov['git']['dirty']}).\n",
          "## One force + tangent assembly (cantilever, 48 elements per layer; median of 15)\n",
          markdown_table(assembly, ["layers", "material", "treatment", "elements", "assembly_ms",
                                    "reduced_system_ms", "energy_ms"], fmt),
          "\n`reduced_system_ms` adds the elimination T^T K T and T^T Q.\n",
          "## Whole static solve, NH (median of 3)\n",
          markdown_table(headline, ["treatment", "layers", "dofs", "newton_iterations", "load_steps",
                                    "rejected_steps", "wall_time_s", "tip_dx", "tip_dy"], fmt),
          f"\n## All 30 cantilever cases, one after another: {total:.1f} s\n",
          markdown_table(all_cases, ["material", "treatment", "layers", "newton_iterations", "load_steps",
                                     "wall_time_s", "tip_dx", "tip_dy"], fmt), ""]
    write("benchmark_statics", {"provenance": prov, "assembly": assembly, "solves": headline,
                                "all_cases": all_cases, "all_cases_total_s": total}, "\n".join(md))


def penalty():
    prov = provenance("python -m benchmarks.bench_ancf penalty")
    rows = []
    for k in (1e7, 1e8, 1e9, 1e10, 1e11):
        for newton in ("mixed", "penalty"):
            if newton == "penalty" and k > 1e10:
                continue                          # over 2000 iterations: the point is made
            scene = load_scene(SCENES / "cantilever.toml", ["locking.treatment=sri", f"material.k={k}",
                                                            f"analysis.newton={newton}",
                                                            "analysis.max_iterations=100"])
            r = run_scene(scene)
            rows.append({"k": k, "k_over_G": k / 2e6, "newton": newton, "converged": r["converged"],
                         "newton_iterations": r["newton_iterations"], "load_steps": r["load_steps"],
                         "wall_time_s": r["wall_time_s"],
                         "tip_dy": r["tip_displacement"] and r["tip_displacement"][1]})
    fmt = {"k_over_G": ".0e", "k": ".0e", "wall_time_s": ".1f", "tip_dy": ".6f"}
    md = (f"# Newton iterations against the penalty (cantilever, 1 layer, 48 elements, sri, NH)\n\n"
          f"`{prov['command']}`, {prov['date']}, load average {prov['load_average_at_start'][0]:.1f}, "
          f"commit {prov['git']['commit']}.\n\n"
          + markdown_table(rows, ["k", "k_over_G", "newton", "converged", "newton_iterations", "load_steps",
                                  "wall_time_s", "tip_dy"], fmt)
          + "\n\n`mixed` carries the penalty's pressure from iteration to iteration, `penalty` takes it "
            "as k g at every iterate (docs/ancf.md, 'Statics'): the first converges independently of k, "
            "the second needs ~k^(1/3) more iterations.\n")
    write("benchmark_penalty", {"provenance": prov, "rows": rows}, md)


BENCHMARKS = {"statics": statics, "penalty": penalty}

if __name__ == "__main__":
    names = sys.argv[1:] or ["statics"]
    unknown = [n for n in names if n not in BENCHMARKS]
    if unknown:
        sys.exit(f"bench_ancf: unknown benchmark {unknown[0]!r}; allowed: {', '.join(BENCHMARKS)}")
    for name in names:
        BENCHMARKS[name]()
