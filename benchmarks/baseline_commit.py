"""The solver goals' "before" figures, re-measured on this machine from the commit they come from.

The solver goals (:data:`benchmarks.solver_goals.GOALS`, docs/ancf.md "Performance") are
wall times on the machine their "before" figures were measured on; the machines that run
this repository differ by factors of two to four on the same code.  So the goals are
judged on this machine after scaling them by the ratio of the two machines, measured
here: the code of commit :data:`GOALS_COMMIT` (the commit those figures were measured
on) runs in a temporary git worktree, in a subprocess with this interpreter, on the
cases of those figures:

* the 3-layer Table-1 cantilever (the cantilever scene with ``beam.layers=3``),
  ``run_scene`` set-up included, median of ``--repeat`` runs after one warm-up;
* the 30 Table-1 cases (NH and MR x five treatments x 1-3 layers), each the median of
  three runs, summed;
* one generalized-alpha Newton iteration of the 3-layer rubber (fixed 1 ms steps over
  0.1 s: solve time over Newton iterations), median of ``--repeat`` runs;
* the 3-layer rubber with surface-shear ties and sri at that commit's scene defaults
  over the second, and the 3-layer fbar-constant rubber with surface-shear ties
  integrated by Radau IIA to 0.5 s, one run each.

Each figure's ratio to the "before" figure (:data:`GOALS_FIGURES`; a range by its middle)
is that figure's machine ratio; their median is :func:`machine_factor`.  Written to
results/ancf/baseline_commit.{json,md} with provenance.  ``benchmarks.solver_goals``
calls :func:`measure` itself, just before and just after its sections, and divides
the goals' wall-time bounds by the factor of both (:func:`pooled_factor`): the
machine's speed drifts by tens of per cent within an hour, so a factor measured in
another run does not judge a section.

Usage::

    .venv/bin/python -m benchmarks.baseline_commit [--repeat 5]
"""
from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

from benchmarks.bench_ancf import provenance, provenance_line
from benchmarks.step_control import CASES

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "results" / "ancf"
GOALS_COMMIT = "2da63d6"       # main when the solver goals were set (2026-12-21)
# figure: (what, the "before" figure as it reads, its value in the measured unit)
GOALS_FIGURES = {
    "table1_3layer": ("3-layer static Table-1 cantilever (s)", "1.0-1.4 s", 1.2),
    "table1_all": ("all 30 Table-1 cases (s)", "29 s", 29.0),
    "ga_iteration": ("one GA Newton iteration, 3-layer rubber (ms)", "9 ms", 9.0),
    "rubber_defaults": ("3-layer rubber, surface-shear, scene defaults, 1 s (s)", "7.6 s", 7.6),
    "rubber_radau": ("3-layer fbar-constant rubber, surface-shear, Radau IIA, 0.5 s (s)", "30.6 s", 30.6),
}

# the cases of those figures, the one definition solver_goals measures too: the 30 Table-1 cases
# (material, treatment, layers), and the overrides of the cantilever and rubber scenes
TREATMENTS = ("sri", "fbar-constant", "fbar-linear", "fbar-quadratic", "fbar-cubic")
TABLE1 = [(m, t, n) for m in ("NH", "MR") for t in TREATMENTS for n in (1, 2, 3)]
TABLE1_3LAYER = ["beam.layers=3"]
GA_ITERATION = ["beam.layers=3", "analysis.end_time=0.1", "analysis.integrator=generalized-alpha",
                "analysis.adaptive=false", "analysis.time_step=1e-3"]
RUBBER_DEFAULTS = CASES["rubber-ss"][1]
RUBBER_RADAU = CASES["rubber-fbar"][1] + ["analysis.integrator=radau", "analysis.end_time=0.5"]

# Runs inside the worktree of GOALS_COMMIT, on the cases above (argv[2], JSON): only what that
# commit already had (scene.load_scene, ancf.run.run_scene, benchmarks.bench_ancf.static_solves).
_MEASURE = r"""
import json, statistics, sys
from pathlib import Path
from scene import load_scene
from ancf.run import run_scene
from benchmarks.bench_ancf import static_solves
import ancf
assert Path(ancf.__file__).resolve().is_relative_to(Path.cwd().resolve()), ancf.__file__   # the old code
repeat, cases, scenes = int(sys.argv[1]), json.loads(sys.argv[2]), Path("studies/scenes")

def median_of(scene, value):
    run_scene(scene)
    return statistics.median(value(run_scene(scene)) for _ in range(repeat))

def rubber(overrides):
    return load_scene(scenes / "rubber_cantilever.toml", overrides)

out = {}
out["table1_3layer"] = median_of(load_scene(scenes / "cantilever.toml", cases["table1_3layer"]),
                                 lambda r: r["wall_time_s"])
out["table1_all"] = sum(c["wall_time_s"] for c in static_solves([tuple(c) for c in cases["table1"]], repeat=3))
out["ga_iteration"] = median_of(rubber(cases["ga_iteration"]),
                                lambda r: 1e3 * r["timings"]["solve_s"] / r["newton_iterations"])
out["rubber_defaults"] = run_scene(rubber(cases["rubber_defaults"]))["timings"]["solve_s"]
out["rubber_radau"] = run_scene(rubber(cases["rubber_radau"]))["timings"]["solve_s"]
print(json.dumps(out))
"""
CASE_SPECS = {"table1_3layer": TABLE1_3LAYER, "table1": TABLE1, "ga_iteration": GA_ITERATION,
              "rubber_defaults": RUBBER_DEFAULTS, "rubber_radau": RUBBER_RADAU}


def measure_at(commit: str, repeat: int) -> dict:
    """The figures of ``_MEASURE`` run at ``commit`` (a temporary worktree, removed after)."""
    with tempfile.TemporaryDirectory(prefix="baseline-commit-") as parent:
        tree = Path(parent) / "tree"
        added = subprocess.run(["git", "-C", str(ROOT), "worktree", "add", "--detach", str(tree), commit],
                               capture_output=True, text=True)
        if added.returncode:          # a shallow clone or an archive: say so in one line
            raise SystemExit(f"baseline_commit: cannot check out commit {commit} "
                             f"({(added.stderr.strip().splitlines() or ['no git'])[-1]})")
        try:
            env = {**os.environ, "PYTHONPATH": str(tree), "OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1"}
            done = subprocess.run([sys.executable, "-c", _MEASURE, str(repeat), json.dumps(CASE_SPECS)],
                                  cwd=tree, env=env,
                                  capture_output=True, text=True)
            if done.returncode:
                raise SystemExit(f"baseline_commit: the measurement at {commit} failed: "
                                 f"{(done.stderr.strip().splitlines() or ['?'])[-1]}")
        finally:
            subprocess.run(["git", "-C", str(ROOT), "worktree", "remove", "--force", str(tree)],
                           check=False, capture_output=True)
    return json.loads(done.stdout.strip().splitlines()[-1])


def machine_factor(data: dict) -> float:
    """How much faster the goals' machine ran the code of GOALS_COMMIT than this one (< 1: this one is faster)."""
    return statistics.median(GOALS_FIGURES[k][2] / v for k, v in data["figures"].items())


def pooled_factor(measurements: list[dict]) -> float:
    """The machine factor of several re-measurements (e.g. one before and one after a
    benchmark's section): the median of all their figures' ratios."""
    return statistics.median(GOALS_FIGURES[k][2] / v for m in measurements for k, v in m["figures"].items())


def measure(repeat: int, command: str) -> dict:
    """One re-measurement of the "before" figures here, with its provenance and factor."""
    data = {"commit": GOALS_COMMIT, "provenance": provenance(command),
            "figures": measure_at(GOALS_COMMIT, repeat)}
    data["machine_factor"] = machine_factor(data)
    return data


def markdown(data: dict) -> str:
    lines = ["# The solver goals' \"before\" figures on this machine\n",
             f"Written by `python -m benchmarks.baseline_commit` (its docstring says what is measured): the code "
             f"of commit {data['commit']}, on which the \"before\" figures were measured, run on this machine.\n",
             "| figure | before | commit " + data["commit"] + " here | before / here |", "|---|---|---|---|"]
    for key, value in data["figures"].items():
        what, quoted, number = GOALS_FIGURES[key]
        lines.append(f"| {what} | {quoted} | {value:.3g} | {number / value:.2f} |")
    lines += ["", f"Machine factor (the median ratio): {machine_factor(data):.2f}. The goals' wall-time bounds, "
              "divided by it, are the goals on this machine (`results/ancf/solver_goals.md`).\n",
              "## Provenance\n",
              f"* {provenance_line(data['provenance'])}"]
    return "\n".join(lines) + "\n"


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5, help="runs per median (default 5)")
    args = parser.parse_args(argv)
    command = "python -m benchmarks.baseline_commit " + " ".join(sys.argv[1:] if argv is None else argv)
    data = measure(args.repeat, command)
    OUT.mkdir(parents=True, exist_ok=True)
    (OUT / "baseline_commit.json").write_text(json.dumps(data, indent=1))
    (OUT / "baseline_commit.md").write_text(markdown(data))
    print(markdown(data))


if __name__ == "__main__":
    main()
