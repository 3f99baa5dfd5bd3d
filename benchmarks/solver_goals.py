"""The solver goals (:data:`GOALS`), measured: each goal's figure, and where the time goes.

Written to results/ancf/solver_goals.{json,md} with provenance (commit, machine, load
average at the start of each section).  Three sections, each replacing its stored one:

``statics``
    The 3-layer Table-1 cantilever (the scene as it is, ``beam.layers=3``: NH,
    fbar-constant, 48 elements) as ``run_scene`` runs it, set-up included: median of
    ``--repeat`` runs; and the 30 Table-1 cases (NH and MR x five treatments x 1-3
    layers), each the median of three runs, summed.
``dynamics``
    One generalized-alpha Newton iteration of the 3-layer rubber cantilever (the scene
    with ``beam.layers=3``: position ties, fbar-constant), all included: solve time over
    Newton iterations of 0.1 s at fixed 1 ms steps, median of ``--repeat`` runs.
``accuracy``
    Whole seconds against a time-converged run, generalized-alpha at fixed 0.125 ms
    steps (its distance from 0.25 ms steps is in results/ancf/step_control.md: 0.70 mm
    on the rubber, 0.14 mm on the pendulum over the second), for two models of each
    dynamic scene (:data:`MODELS`: the scene as it is, and the goals' 3-layer case:
    the rubber with surface-shear ties and sri, the 16-element pendulum with sri and
    NH), along a ladder of settings (:data:`LADDER`: the scene's defaults, tighter
    generalized-alpha tolerances, fixed steps, Radau IIA).  One run each (the scene
    defaults, which the goals judge: the median wall time of three): read the
    ratios.  From it, per scene, the cheapest setting that keeps every model that stays
    in its plane within 1 mm (docs/ancf.md "The scenes' defaults").

A wall-time goal is judged against its bound divided by a machine factor measured in
the same run: the code the "before" figures were measured on (commit
:data:`benchmarks.baseline_commit.GOALS_COMMIT`, run by :mod:`benchmarks.baseline_commit`)
runs just before the run's first section and just after its last, and the median of the
ten ratios of the "before" figures to those re-measurements is the factor of every
section of the run (stored with it, beside the two factors it pools, whose difference
shows how far the machine drifted meanwhile).  A section measured without it
(``--no-baseline``) leaves its goals unscaled, and the report says so.

Where a goal is not met, the profile says where the time of a Newton iteration goes: the
element sums (``ElasticEnergy.element_terms``), the factorization and solves of the
linear systems (``SparseSolver.factor`` and its solves), and the rest (reduction
T^T K T, assembly, the solver's own work), from one run with those two wrapped by
timers.

Usage::

    .venv/bin/python -m benchmarks.solver_goals [--sections statics dynamics accuracy] [--repeat 5] [--no-baseline]
"""
from __future__ import annotations

import os

for _variable in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS"):   # one BLAS thread, as the studies run
    os.environ.setdefault(_variable, "1")

import argparse
import json
import statistics
import sys
import time
from contextlib import contextmanager
from pathlib import Path

from scene.cli import refusals

with refusals():               # ANCF_KERNELS=bogus: one line and exit status 2
    from ancf.model import elastic
    from ancf.run import run_scene
    from ancf.solvers import linear
from benchmarks import baseline_commit
from benchmarks.bench_ancf import provenance, provenance_line, static_solves
from benchmarks.step_control import CASES, Case, distances
from scene import load_scene

ROOT = Path(__file__).resolve().parents[1]
SCENES = ROOT / "studies" / "scenes"
OUT = ROOT / "results" / "ancf"
ACCURACY_MM = 1.0          # the goals' "within 1 mm over the second"
DEFAULT_REPEATS = 3        # the scene defaults' wall time, which the goals judge, is a median of 3 runs
# the goals' table: what was measured before ("now") and the goal
# key: (what, the "before" figure, the goal as it reads, its wall-time bound or None, the section measuring it)
GOALS = {
    "table1_3layer": ("3-layer static Table-1 cantilever", "1.0-1.4 s", "< 0.3 s", 0.3, "statics"),
    "table1_all": ("all 30 Table-1 cases", "29 s", "< 6 s", 6.0, "statics"),
    "ga_iteration": ("one Newton iteration, 3-layer rubber, all included (GA)", "9 ms", "< 3 ms", 3.0, "dynamics"),
    "rubber_defaults": ("3-layer rubber (surface-shear), 1 s within 1 mm, scene defaults", "7.6 s but 12 mm off",
                        "< 10 s at 1 mm", 10.0, "accuracy"),
    "rubber_radau": ("Radau, same case and accuracy", "30.6 s for 0.5 s, 27 % rejected",
                     "at most GA's cost, < 10 % rejected, fewer steps at looser rtol", None, "accuracy"),
    "pendulum": ("pendulum NoL 3, 16 elements, 1 s within 1 mm", "14-20 s", "< 3 s", 3.0, "accuracy"),
}


@contextmanager
def profiled():
    """Time spent in the element sums and in the linear solves while the block runs."""
    spent = {"element_s": 0.0, "element_calls": 0, "linear_s": 0.0, "factorizations": 0}
    element_terms, factor = elastic.ElasticEnergy.element_terms, linear.SparseSolver.factor

    def timed_element_terms(self, *args, **kwargs):
        start = time.perf_counter()
        try:
            return element_terms(self, *args, **kwargs)
        finally:
            spent["element_s"] += time.perf_counter() - start
            spent["element_calls"] += 1

    def timed_factor(self, K):
        start = time.perf_counter()
        solve = factor(self, K)
        spent["linear_s"] += time.perf_counter() - start
        spent["factorizations"] += 1

        def timed_solve(rhs):
            begin = time.perf_counter()
            try:
                return solve(rhs)
            finally:
                spent["linear_s"] += time.perf_counter() - begin
        return timed_solve

    elastic.ElasticEnergy.element_terms, linear.SparseSolver.factor = timed_element_terms, timed_factor
    try:
        yield spent
    finally:
        elastic.ElasticEnergy.element_terms, linear.SparseSolver.factor = element_terms, factor


def per_iteration(spent: dict, total_s: float, iterations: int) -> dict:
    """The profile of one Newton iteration (ms): element sums, linear solves, the rest."""
    ms = 1e3 / max(iterations, 1)
    return {"iterations": iterations, "element_calls": spent["element_calls"],
            "factorizations": spent["factorizations"], "total_ms": total_s * ms,
            "element_ms": spent["element_s"] * ms, "linear_ms": spent["linear_s"] * ms,
            "rest_ms": (total_s - spent["element_s"] - spent["linear_s"]) * ms}


def statics(repeat: int) -> dict:
    scene = load_scene(SCENES / "cantilever.toml", baseline_commit.TABLE1_3LAYER)
    run_scene(scene)                                       # compile and load once
    runs = [run_scene(scene) for _ in range(repeat)]
    with profiled() as spent:
        profile_run = run_scene(scene)
    solve = profile_run["timings"]["solve_s"]
    all_cases = static_solves(baseline_commit.TABLE1, repeat=3)
    return {"table1_3layer": {"wall_time_s": statistics.median(r["wall_time_s"] for r in runs),
                              "setup_s": statistics.median(r["timings"]["setup_s"] for r in runs),
                              "newton_iterations": runs[0]["newton_iterations"], "load_steps": runs[0]["load_steps"],
                              "rejected_steps": runs[0]["rejected_steps"], "dofs": runs[0]["dofs"],
                              "profile": per_iteration(spent, solve, profile_run["newton_iterations"])},
            "table1_all": {"wall_time_s": sum(c["wall_time_s"] for c in all_cases),
                           "newton_iterations": sum(c["newton_iterations"] for c in all_cases),
                           "all_converged": all(c["converged"] for c in all_cases), "cases": all_cases}}


def dynamics(repeat: int) -> dict:
    scene = load_scene(SCENES / "rubber_cantilever.toml", baseline_commit.GA_ITERATION)
    run_scene(scene)
    runs = [run_scene(scene) for _ in range(repeat)]
    with profiled() as spent:
        profile_run = run_scene(scene)
    ms = [1e3 * r["timings"]["solve_s"] / r["newton_iterations"] for r in runs]
    return {"ga_iteration": {"ms_per_iteration": statistics.median(ms), "dofs": runs[0]["dofs"],
                             "steps": runs[0]["steps"], "newton_iterations": runs[0]["newton_iterations"],
                             "profile": per_iteration(spent, profile_run["timings"]["solve_s"],
                                                      profile_run["newton_iterations"])}}


def ladder(name: str, spec, runs) -> dict:
    """The reference (fixed 0.125 ms) and each run's distance from it over the second."""
    case = Case(name, 1.0, spec)
    reference, ref_tips = case.run(**fixed(1.25e-4))
    out_of_plane = bool(abs(ref_tips[:, 2]).max() > 1e-3)
    case.run("radau", end_time=0.02)    # Radau's own code loaded once, not charged to its first row
    rows = []
    for label, changes in runs:
        with profiled() as spent:
            trajectory, tips = case.run(**changes)
        d = distances(tips, ref_tips, reference.t, out_of_plane)
        repeats = DEFAULT_REPEATS - 1 if label == LADDER[0][0] else 0     # the row the goals judge
        walls = [trajectory.wall_time_s] + [case.run(**changes)[0].wall_time_s for _ in range(repeats)]
        rows.append({"run": label, "converged": trajectory.converged, "steps": trajectory.steps,
                     "rejected": trajectory.rejected_steps, "newton": trajectory.newton_iterations,
                     "wall_s": statistics.median(walls), "wall_s_runs": walls,
                     "xy_mm_1s": d["xy_mm"][-1], "z_mm": d["z_mm"],
                     "profile": per_iteration(spent, trajectory.wall_time_s, trajectory.newton_iterations)})
        print(f"  {name} {label}: {rows[-1]['wall_s']:.1f} s, {rows[-1]['xy_mm_1s']:.2f} mm", flush=True)
    return {"case": name, "scene": spec[0], "overrides": spec[1], "dofs": case.problem.n,
            "out_of_plane": out_of_plane, "reference_z_mm": float(1e3 * abs(ref_tips[:, 2]).max()),
            "reference": {"steps": reference.steps, "wall_s": reference.wall_time_s}, "rows": rows}


# the models of each dynamic scene: the scene as it is and the goals' 3-layer case
MODELS = {"rubber_cantilever": {"rubber (scene)": [], "rubber-ss": CASES["rubber-ss"][1]},
          "pendulum": {"pendulum (scene)": [], "pendulum-3": CASES["pendulum"][1]}}
# the candidate settings (scene defaults first): generalized-alpha at the scene's rho_inf
GA = "generalized-alpha"


def adaptive(integrator: str, rtol: float, max_step: float = float("inf"), radau_newton: str = "simplified") -> dict:
    """Error-controlled steps from a first step of 1 ms, at most ``max_step`` (every key named:
    a scene's default may be fixed, or limited); Radau's stage iteration ``radau_newton``."""
    return {"integrator": integrator, "adaptive": True, "time_step": 1e-3, "rtol": rtol, "max_step": max_step,
            "radau_newton": radau_newton}


def fixed(step: float) -> dict:
    return {"integrator": GA, "adaptive": False, "time_step": step, "max_step": float("inf")}


LADDER = [("scene defaults", {}), ("GA rtol 1e-4", adaptive(GA, 1e-4)), ("GA rtol 1e-5", adaptive(GA, 1e-5)),
          ("GA rtol 1e-6", adaptive(GA, 1e-6)), ("GA fixed 0.5 ms", fixed(5e-4)), ("GA fixed 0.25 ms", fixed(2.5e-4)),
          ("Radau rtol 1e-3", adaptive("radau", 1e-3)), ("Radau rtol 1e-4", adaptive("radau", 1e-4)),
          ("Radau rtol 1e-4, h <= 5 ms", adaptive("radau", 1e-4, 5e-3))]
# Radau with a tangent per stage (analysis.radau_newton = "full"), unlimited steps
LADDER += [(f"Radau full rtol {label}", adaptive("radau", float(label), radau_newton="full"))
           for label in ("1e-3", "1e-4", "1e-5")]
# a 10 ms limit on the pendulum, 2 ms on the rubber: below the steps at which Radau's
# out-of-plane growth begins (docs/ancf.md "What sets the step")
_TEN = ("Radau rtol 1e-4, h <= 10 ms", adaptive("radau", 1e-4, 1e-2))
_TWO = ("Radau rtol 1e-4, h <= 2 ms", adaptive("radau", 1e-4, 2e-3))
EXTRA = {"rubber (scene)": [_TWO], "rubber-ss": [("Radau rtol 1e-5", adaptive("radau", 1e-5)), _TWO],
         "pendulum (scene)": [("Radau rtol 1e-5", adaptive("radau", 1e-5)), ("Radau rtol 1e-6", adaptive("radau", 1e-6)),
                              _TEN],
         "pendulum-3": [_TEN]}


def accuracy() -> dict:
    return {name: ladder(name, (scene, overrides), LADDER + EXTRA.get(name, []))
            for scene, models in MODELS.items() for name, overrides in models.items()}


def error_mm(case: dict, row: dict) -> float:
    """A run's distance from the reference over the second: in the plane and, for a model
    whose reference stays in its plane, out of it too (its Z is then an error)."""
    return row["xy_mm_1s"] if case["out_of_plane"] else max(row["xy_mm_1s"], row["z_mm"])


SAME_COST = 1.1   # wall times within 10 % are the same on the shared machine: the closer wins


def cheapest_within(data: dict, scene: str):
    """(setting, summed wall time over the scene's models, worst distance) of the ladder's
    cheapest setting that keeps every model that stays in its plane within ACCURACY_MM over
    the second, in the plane and out of it (a planar model's Z is an error too), costs
    within SAME_COST of the cheapest counting as equal (the most accurate of those is
    taken); None if no setting does."""
    cases = [data[name] for name in MODELS[scene] if name in data]
    found = []
    for label, _ in LADDER:
        rows = [next((r for r in c["rows"] if r["run"] == label), None) for c in cases]
        judged = [(c, r) for c, r in zip(cases, rows) if r is not None and not c["out_of_plane"]]
        if not judged or any(not r["converged"] or error_mm(c, r) > ACCURACY_MM for c, r in judged):
            continue
        found.append((label, sum(r["wall_s"] for r in rows if r is not None), max(error_mm(c, r) for c, r in judged)))
    if not found:
        return None
    cheapest = min(cost for _, cost, _ in found)
    return min((f for f in found if f[1] <= SAME_COST * cheapest), key=lambda f: f[2])


# -- the report ------------------------------------------------------------------------------------

def section_factor(data: dict, section: str) -> float | None:
    """The machine factor measured in the run of ``section`` (None: not measured with it)."""
    return ((data.get(section) or {}).get("machine") or {}).get("factor")


def goal_rows(data: dict) -> list[tuple[str, str, str]]:
    """(key, measured, met) of each goal from the stored sections, a wall-time goal met when
    below its bound divided by the machine factor of its section's run (1 if none)."""
    bound = {key: goal[3] / (section_factor(data, goal[4]) or 1.0)
             for key, goal in GOALS.items() if goal[3] is not None}
    out = {}
    s, d, a = data.get("statics"), data.get("dynamics"), data.get("accuracy")
    if s:
        c = s["table1_3layer"]
        out["table1_3layer"] = (f"{c['wall_time_s']:.2f} s ({c['newton_iterations']} Newton, set-up "
                                f"{c['setup_s']:.2f} s)", c["wall_time_s"] < bound["table1_3layer"])
        out["table1_all"] = (f"{s['table1_all']['wall_time_s']:.1f} s", s["table1_all"]["wall_time_s"] < bound["table1_all"])
    if d:
        g = d["ga_iteration"]
        out["ga_iteration"] = (f"{g['ms_per_iteration']:.1f} ms ({g['dofs']} DOFs)", g["ms_per_iteration"] < bound["ga_iteration"])
    if a and "rubber-ss" in a:
        case = a["rubber-ss"]
        rows = case["rows"]
        default = rows[0]
        out["rubber_defaults"] = (f"{default['wall_s']:.1f} s at {error_mm(case, default):.2f} mm",
                                  default["wall_s"] < bound["rubber_defaults"]
                                  and error_mm(case, default) <= ACCURACY_MM)
        # generalized-alpha's cost at that accuracy: its cheapest run within 1 mm
        ga = [r["wall_s"] for r in rows if r["run"].startswith("GA") and r["converged"]
              and error_mm(case, r) <= ACCURACY_MM]
        judged = [radau_goal(case, rows, family, min(ga, default=float("inf"))) for family in RADAU_FAMILIES]
        judged = [j for j in judged if j is not None]
        if judged:
            against = f"GA within 1 mm: {min(ga):.1f} s" if ga else "no GA run within 1 mm"
            out["rubber_radau"] = ("; ".join(text for text, _ in judged) + f" ({against})",
                                   any(met for _, met in judged))
    if a and "pendulum-3" in a:
        case = a["pendulum-3"]
        within = [r for r in case["rows"] if r["converged"] and error_mm(case, r) <= ACCURACY_MM]
        best = min(within, key=lambda r: r["wall_s"], default=None)
        out["pendulum"] = ((f"{best['run']}: {best['wall_s']:.1f} s at {error_mm(case, best):.2f} mm",
                            best["wall_s"] < bound["pendulum"]) if best else ("no run within 1 mm", False))
    return [(key, *out[key]) for key in GOALS if key in out]


# Radau's tolerance rungs by stage iteration: the rows' label prefix and the family's name
RADAU_FAMILIES = (("Radau rtol", "simplified"), ("Radau full rtol", "full"))


def radau_goal(case: dict, rows: list[dict], family: tuple[str, str], ga_cost: float):
    """(measured, met) of the Radau goal for one stage iteration: its cheapest tolerance rung
    within 1 mm costs at most generalized-alpha's cheapest within 1 mm (``ga_cost``),
    rejects fewer than 10 % of its steps, and the rungs take fewer steps the looser the
    tolerance (loosest first); None if the family has no converged rung."""
    prefix, name = family
    rungs = [r for r in rows if r["run"].startswith(prefix + " ") and "h <=" not in r["run"] and r["converged"]]
    if not rungs:
        return None
    steps = ", ".join(str(r["steps"]) for r in rungs)
    looser_fewer = all(a["steps"] <= b["steps"] for a, b in zip(rungs, rungs[1:]))
    best = min((r for r in rungs if error_mm(case, r) <= ACCURACY_MM), key=lambda r: r["wall_s"], default=None)
    if best is None:
        return f"{name}: no rung within 1 mm; steps from the loosest rtol on: {steps}", False
    share = best["rejected"] / max(best["steps"] + best["rejected"], 1)
    return (f"{best['run']}: {best['wall_s']:.1f} s at {error_mm(case, best):.2f} mm, {100 * share:.0f} % rejected; "
            f"{name}, steps from the loosest rtol on: {steps}",
            best["wall_s"] <= ga_cost and share < 0.1 and looser_fewer)


def ladders(data: dict) -> list[dict]:
    """The stored ladders of the accuracy section (its other keys: the provenance, the machine factor)."""
    return [case for name, case in data.get("accuracy", {}).items() if name not in ("provenance", "machine")]


def markdown(data: dict) -> str:
    lines = ["# Solver goals\n",
             "Written by `python -m benchmarks.solver_goals` (its docstring says what is measured). "
             "\"Before\" is the figure measured when the goals were set, on that machine. That code (commit "
             f"{baseline_commit.GOALS_COMMIT}) ran on this machine just before and just after each run of these "
             "sections (`benchmarks.baseline_commit`); the median ratio of the \"before\" figures to those is the "
             "run's machine factor, and a wall-time goal is met here below its bound divided by the factor of "
             "the section that measures it (\"goal here\").\n",
             "| what | before | measured | goal | goal here | met |", "|---|---|---|---|---|---|"]
    for key, measured, met in goal_rows(data):
        what, before, goal, bound, section = GOALS[key]
        factor = section_factor(data, section)
        here = ("the same" if bound is None else "not scaled" if factor is None
                else goal.replace(f"{bound:g}", f"{bound / factor:.2g}", 1))
        lines.append(f"| {what} | {before} | {measured} | {goal} | {here} | {'yes' if met else 'no'} |")
    lines += ["", "## Where a Newton iteration's time goes\n",
              "One run with the element sums and the linear solves timed (ms per Newton iteration; "
              "the rest is the reduction T^T K T, assembly and the solver's own work).\n",
              "| run | DOFs | Newton | element evaluations | factorizations | total | element sums | "
              "linear solves | rest |", "|---|---|---|---|---|---|---|---|---|"]

    def profile_line(label, dofs, p):
        lines.append(f"| {label} | {dofs} | {p['iterations']} | {p['element_calls']} | {p['factorizations']} | "
                     f"{p['total_ms']:.1f} | {p['element_ms']:.1f} | {p['linear_ms']:.1f} | {p['rest_ms']:.1f} |")
    if "statics" in data:
        c = data["statics"]["table1_3layer"]
        profile_line("3-layer Table-1 cantilever (statics)", c["dofs"], c["profile"])
    if "dynamics" in data:
        g = data["dynamics"]["ga_iteration"]
        profile_line("3-layer rubber, GA fixed 1 ms, 0.1 s", g["dofs"], g["profile"])
    for case in ladders(data):
        if case["case"] in ("rubber-ss", "pendulum-3"):
            for r in case["rows"]:
                profile_line(f"{case['case']}, {r['run']}", case["dofs"], r["profile"])
    if "accuracy" in data:
        lines += ["", "## The whole second against fixed 0.125 ms steps\n",
                  "| case | run | steps | rejected | Newton | wall (s) | max XY distance over 1 s (mm) | "
                  "Z (mm) |", "|---|---|---|---|---|---|---|---|"]
        for case in ladders(data):
            ref = case["reference"]
            lines.append(f"| {case['case']} | fixed 0.125 ms (reference) | {ref['steps']} | 0 | | "
                         f"{ref['wall_s']:.1f} | 0 | 0 |")
            for r in case["rows"]:
                status = "" if r["converged"] else " (stopped)"
                lines.append(f"| {case['case']} | {r['run']}{status} | {r['steps']} | {r['rejected']} | "
                             f"{r['newton']} | {r['wall_s']:.1f} | {r['xy_mm_1s']:.2f} | {r['z_mm']:.2f} |")
    if "accuracy" in data:
        lines += ["", "## Which settings meet 1 mm over the second\n",
                  "Per scene, the cheapest setting of the ladder (wall time summed over the scene's models) "
                  "that keeps every model that stays in its plane (the reference's |Z| below 1 mm) within "
                  f"{ACCURACY_MM:g} mm of the reference over the whole second, in the plane (XY) and out of it "
                  "(Z); wall times within "
                  f"{100 * (SAME_COST - 1):.0f} % of the cheapest count as equal, and the closest of those is "
                  "taken.\n",
                  "| scene | models judged | setting | wall (s), all models | worst distance, XY or Z (mm) |",
                  "|---|---|---|---|---|"]
        for scene, models in MODELS.items():
            judged = [n for n in models if n in data["accuracy"] and not data["accuracy"][n]["out_of_plane"]]
            best = cheapest_within(data["accuracy"], scene)
            lines.append(f"| {scene} | {', '.join(judged) or 'none'} | "
                         + (f"{best[0]} | {best[1]:.1f} | {best[2]:.2f} |" if best else "none of the ladder | | |"))
    if "statics" in data:
        lines += ["", "## The 30 Table-1 cases (each the median of three runs)\n",
                  "| material | treatment | layers | Newton | wall (s) |", "|---|---|---|---|---|"]
        lines += [f"| {c['material']} | {c['treatment']} | {c['layers']} | {c['newton_iterations']} | "
                  f"{c['wall_time_s']:.2f} |" for c in data["statics"]["table1_all"]["cases"]]
    lines += ["", "## The machine factor of each section\n",
              "How many times as fast as the goals' machine this one ran their code, just before and "
              "just after the run that measured the section, and the factor of both (the median of their "
              "figures' ratios).\n",
              "| section | before the run | after the run | factor |", "|---|---|---|---|"]
    for name in SECTIONS:
        if name in data:
            m = data[name].get("machine")
            lines.append(f"| {name} | {m['start']:.2f} | {m['end']:.2f} | {m['factor']:.2f} |" if m else
                         f"| {name} | not measured with it: its goals are not scaled | | |")
    lines += ["", "## Provenance\n"]
    for name in ("statics", "dynamics", "accuracy"):
        if name in data and data[name].get("provenance"):
            lines.append(f"* {name}: {provenance_line(data[name]['provenance'])}")
    return "\n".join(lines) + "\n"


SECTIONS = {"statics": lambda args: statics(args.repeat), "dynamics": lambda args: dynamics(args.repeat),
            "accuracy": lambda args: accuracy()}


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sections", nargs="*", default=list(SECTIONS), choices=list(SECTIONS),
                        help="the sections to measure (none: rewrite the Markdown from the stored JSON)")
    parser.add_argument("--repeat", type=int, default=5, help="runs per median (default 5)")
    parser.add_argument("--no-baseline", action="store_true",
                        help="do not run the goals' code before and after the sections (their goals are then "
                             "not scaled)")
    args = parser.parse_args(argv)
    store = OUT / "solver_goals.json"
    data = json.loads(store.read_text()) if store.exists() else {}
    command = "python -m benchmarks.solver_goals " + " ".join(sys.argv[1:] if argv is None else argv)
    measure_baseline = args.sections and not args.no_baseline
    if measure_baseline:
        print("== the goals' code, before", flush=True)
        before = baseline_commit.measure(args.repeat, command)
    measured = {}
    for name in args.sections:
        print(f"== {name}", flush=True)
        prov = provenance(command)                            # the load average at the section's start
        measured[name] = {**SECTIONS[name](args), "provenance": prov}
        data[name] = measured[name]
        OUT.mkdir(parents=True, exist_ok=True)
        store.write_text(json.dumps(data, indent=1))          # each section kept as soon as it is measured
    if measure_baseline:
        print("== the goals' code, after", flush=True)
        after = baseline_commit.measure(args.repeat, command)
        machine = {"factor": baseline_commit.pooled_factor([before, after]), "start": before["machine_factor"],
                   "end": after["machine_factor"], "figures": [before["figures"], after["figures"]]}
        for section in measured.values():
            section["machine"] = machine
        store.write_text(json.dumps(data, indent=1))
    text = markdown(data)
    (OUT / "solver_goals.md").write_text(text)
    print(text)


if __name__ == "__main__":
    main()
