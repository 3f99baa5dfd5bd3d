"""Kernel speed of the ANCF solver, recorded in results/ancf/benchmark_kernels.*

    nice -n 5 python -m benchmarks.bench_kernels            # this tree against the baseline commit
    python -m benchmarks.bench_kernels --measure            # one side only, JSON on stdout

The goals (:data:`GOALS`; NH, medians): one force + tangent of 3 layers
x 48 elements < 5 ms, the 3-layer static cantilever (Table 1) < 0.5 s, all 30
Table-1 cases < 8 s.  The machine is shared and noisy, so "now" is measured
in the same session: the code of the baseline commit (``git archive``, read
only) runs the same measurements in a subprocess, and the tables give both
sides and their ratio.  Where a goal is missed, the split of the time below
shows what limits it.

Both sides run with one BLAS thread, as the study runner runs every case
(studies/runner/launch.py): with the other core busy, a threaded BLAS call
waits for a thread that is not scheduled, which made the large products several
times slower in a trial run.
"""
from __future__ import annotations

import os

for _variable in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS"):   # before numpy is imported
    os.environ.setdefault(_variable, "1")

import collections
import io
import json
import shutil
import statistics
import subprocess
import sys
import tarfile
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
SCENE = ROOT / "studies" / "scenes" / "cantilever.toml"
BASELINE = "f48716bb2163d771ad16b4a2e3ea715a1960cfcf"     # the last commit before the kernels
MATERIALS = {"NH": ["material.model=neo-hookean", "material.mu10=1e6", "material.mu01=0"],
             "MR": ["material.model=mooney-rivlin", "material.mu10=0.8e6", "material.mu01=0.2e6"]}
TABLE1 = [(m, t, n) for m in ("NH", "MR")
          for t in ("sri", "fbar-constant", "fbar-linear", "fbar-quadratic", "fbar-cubic") for n in (1, 2, 3)]
GOALS = {"force_tangent_ms": 5.0, "static_3_layers_s": 0.5, "table1_s": 8.0}


def scene(material, treatment, layers):
    from scene import load_scene
    return load_scene(SCENE, [f"beam.layers={layers}", f"locking.treatment={treatment}", *MATERIALS[material]])


def median_ms(fn, repeat):
    from benchmarks.bench_ancf import median_time    # imports ancf: that of the tree being measured
    return 1e3 * median_time(fn, repeat)


def force_tangent_times(repeat=25):
    """One assembled force + tangent (ElasticEnergy.evaluate) and the reduced system
    (StaticProblem.linearize: + T^T K T, T^T Q) of 3 layers x 48 elements, ms."""
    from ancf.model import StaticProblem, build_model
    rows = []
    for material in ("NH", "MR"):
        for treatment in ("sri", "fbar-constant"):
            model = build_model(scene(material, treatment, 3))
            problem = StaticProblem(model)
            q = 1e-3 * np.random.default_rng(0).standard_normal(model.null_space.n_free)
            u = model.displacements(q)
            rows.append({"material": material, "treatment": treatment,
                         "force_tangent_ms": median_ms(lambda: model.elastic.evaluate(u), repeat),
                         "reduced_system_ms": median_ms(lambda: problem.linearize(q, 1.0), repeat),
                         "energy_ms": median_ms(lambda: model.elastic.energy(u), repeat)})
    return rows


def solve(material, treatment, layers):
    from ancf.run import run_scene
    r = run_scene(scene(material, treatment, layers))
    return {"material": material, "treatment": treatment, "layers": layers, "converged": r["converged"],
            "newton_iterations": r["newton_iterations"], "wall_time_s": r["wall_time_s"],
            "tip_dx": r["tip_displacement"][0], "tip_dy": r["tip_displacement"][1]}


def measure() -> dict:
    """The three measurements of the goal table, for the code this process imports."""
    try:
        from ancf.element import kernels as kernels
        backend = kernels.BACKEND
    except ImportError:
        backend = "numpy (no ancf.element.kernels)"
    solve("NH", "sri", 1)                                     # load (or compile) the kernels first
    headline = []
    for treatment in ("sri", "fbar-constant"):
        runs = [solve("NH", treatment, 3) for _ in range(3)]
        row = runs[0]
        row["wall_time_s"] = statistics.median(r["wall_time_s"] for r in runs)
        headline.append(row)
    start = time.perf_counter()
    table1 = [solve(*case) for case in TABLE1]
    table1_s = time.perf_counter() - start
    return {"backend": backend, "force_tangent": force_tangent_times(), "static_3_layers": headline,
            "table1": table1, "table1_s": table1_s, "split_of_a_solve": split_of_a_solve()}


def split_of_a_solve(material="NH", treatment="sri", layers=3) -> dict:
    """Wall time of the stages of one static solve (this tree's code): timers around them."""
    import ancf.model.constraints as constraints
    import ancf.model.elastic as elastic
    import ancf.solvers.linear as linear
    from ancf.run import run_scene
    stages = (("element terms (kinematics, materials, treatment, kernels)", elastic.ElasticEnergy,
               "element_terms"),
              ("assembly into the CSR pattern", elastic.SparseAssembler, "assemble"),
              ("reduction T^T K T", constraints.NullSpace, "reduce_matrix"),
              ("banded LU (gbtrf)", linear, "_banded_lu"),
              ("banded Cholesky attempts (pbtrf)", linear, "_banded_cholesky"))
    totals, calls, failed, originals = collections.Counter(), collections.Counter(), collections.Counter(), []

    def timed(label, fn):
        def wrapper(*args, **kwargs):
            start = time.perf_counter()
            result = None
            try:
                result = fn(*args, **kwargs)
                return result
            finally:
                totals[label] += time.perf_counter() - start
                calls[label] += 1
                failed[label] += result is None             # a Cholesky of an indefinite tangent
        return wrapper

    for label, owner, name in stages:
        originals.append((owner, name, getattr(owner, name)))
        setattr(owner, name, timed(label, getattr(owner, name)))
    try:
        case = scene(material, treatment, layers)
        run_scene(case)
        totals.clear(), calls.clear(), failed.clear()
        start = time.perf_counter()
        result = run_scene(case)
        wall = time.perf_counter() - start
    finally:
        for owner, name, fn in originals:
            setattr(owner, name, fn)
    setup = result["timings"]["setup_s"]
    rows = [{"stage": "setup (build_model: constraints and their elimination, the plans)", "s": setup,
             "calls": 1, "ms_per_call": 1e3 * setup}]
    rows += [{"stage": label, "s": totals[label], "calls": calls[label],
              "ms_per_call": 1e3 * totals[label] / max(calls[label], 1)} for label, _, _ in stages]
    cholesky = stages[-1][0]
    rows[-1]["stage"] += f" ({calls[cholesky] - failed[cholesky]} of {calls[cholesky]} succeed)"
    rows.append({"stage": "the rest (Newton bookkeeping, T q, T^T Q, triangular solves)",
                 "s": wall - setup - sum(totals.values()), "calls": None, "ms_per_call": None})
    return {"case": f"{material} {treatment} NoL {layers}", "wall_s": wall,
            "newton_iterations": result["newton_iterations"], "stages": rows}


def converged_tangent_spectrum(material="NH", treatment="sri", layers=3) -> dict:
    """The extreme eigenvalues of the reduced tangent at the converged state of the solve
    (why the banded Cholesky rarely applies)."""
    from ancf.model import StaticProblem, build_model
    from ancf.solvers.statics import StaticOptions, solve_static
    case = scene(material, treatment, layers)
    model = build_model(case)
    problem = StaticProblem(model)
    result = solve_static(problem, model.initial_free_coordinates(), StaticOptions.from_scene(case))
    eigenvalues = np.linalg.eigvalsh(problem.linearize(result.q, 1.0)[1].toarray())
    return {"case": f"{material} {treatment} NoL {layers}", "lowest": eigenvalues[:3].tolist(),
            "highest": float(eigenvalues[-1]), "negative": int(np.sum(eigenvalues < 0))}


def split_of_a_force_tangent(material="NH", treatment="sri", repeat=25) -> list:
    """The parts of one force + tangent of 3 layers x 48 elements (this tree's code), ms."""
    from ancf.element import kernels as kernels
    from ancf.element.invariants import Kinematics
    from ancf.model import build_model
    model = build_model(scene(material, treatment, 3))
    el = model.elastic
    u = model.displacements(1e-3 * np.random.default_rng(0).standard_normal(model.null_space.n_free))
    E, p, w = el.beam.element_coordinates(u), el.volume, el.volume.w
    kin = Kinematics(E, p, el.need_I2)
    W_x = sum(m.invariant_energy(kin.x, 2)[1] for m in el.volume_energies) * w[:, None]
    W_xx = sum(m.invariant_energy(kin.x, 2)[2] for m in el.volume_energies) * w[:, None, None]
    K = el.element_terms(u, 2)[2]
    parts = {
        "F and the invariants (compiled)": lambda: Kinematics(E, p, el.need_I2),
        "materials: W_x, W_xx at the points (NumPy)": lambda: [m.invariant_energy(kin.x, 2)
                                                              for m in el.volume_energies],
        f"the treatment's share ({treatment})": lambda: el.volumetric.evaluate(E, kin, W_x.copy(), W_xx.copy(),
                                                                               W_x, 2, None),
        "force + tangent kernel, contractions, placement": lambda: kin.force_and_tangent(W_x, W_x, W_xx),
        "  of which the compiled point loop": lambda: kernels.forces_and_tangents(
            kin.H, p.G, kin.I1, W_x, W_x, W_xx, True, el.need_I2),
        "assembly into the CSR pattern": lambda: el.assembler.assemble(K),
        "reduction T^T K T": lambda: model.null_space.reduce_matrix(el.assembler.assemble(K)),
        "whole force + tangent (ElasticEnergy.evaluate)": lambda: el.evaluate(u),
    }
    return [{"part": name, "ms": median_ms(fn, repeat)} for name, fn in parts.items()]


def baseline_tree(commit: str) -> Path:
    """The ancf and scene packages of ``commit`` in a temporary folder (git archive: read only)."""
    folder = Path(tempfile.mkdtemp(prefix="ancf-baseline-"))
    archive = subprocess.run(["git", "archive", commit, "ancf", "scene"], cwd=ROOT, check=True,
                             capture_output=True).stdout
    tarfile.open(fileobj=io.BytesIO(archive)).extractall(folder)
    return folder


def measure_in(tree: Path) -> dict:
    """:func:`measure` in a subprocess that imports ancf and scene from ``tree``."""
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    out = subprocess.run([sys.executable, "-m", "benchmarks.bench_kernels", "--measure"], cwd=tree, env=env,
                         check=True, capture_output=True, text=True).stdout
    return json.loads(out.splitlines()[-1])


def provenance():
    from benchmarks.bench_ancf import provenance as common
    prov = common("nice -n 5 python -m benchmarks.bench_kernels")
    try:
        import llvmlite
        import numba
        prov["versions"].update(numba=numba.__version__, llvmlite=llvmlite.__version__)
    except ImportError:
        pass
    prov["baseline_commit"] = BASELINE
    prov["blas_threads"] = os.environ.get("OPENBLAS_NUM_THREADS", "default")
    return prov


def markdown(data) -> str:
    from benchmarks.bench_ancf import markdown_table
    prov, new, old = data["provenance"], data["new"], data["baseline"]

    def worst(rows, key, material="NH"):
        return max(r[key] for r in rows if r.get("material", "NH") == material)

    def goal_row(what, now, value, goal, unit, digits):
        return {"what": what, "now": f"{now:.{digits}f} {unit}", "new": f"{value:.{digits}f} {unit}",
                "ratio": now / value, "goal": f"< {goal:g} {unit}", "reached": value < goal}

    goal_rows = [
        goal_row("force + tangent, 3 layers x 48 elements, NH (sri, fbar-constant; worse of the two)",
                 worst(old["force_tangent"], "force_tangent_ms"), worst(new["force_tangent"], "force_tangent_ms"),
                 GOALS["force_tangent_ms"], "ms", 1),
        goal_row("3-layer static cantilever, NH (sri, fbar-constant; worse of the two, median of 3)",
                 worst(old["static_3_layers"], "wall_time_s"), worst(new["static_3_layers"], "wall_time_s"),
                 GOALS["static_3_layers_s"], "s", 2),
        goal_row("all 30 Table-1 cases, one after another", old["table1_s"], new["table1_s"],
                 GOALS["table1_s"], "s", 1),
    ]
    ft = [dict(n, now_ms=o["force_tangent_ms"], now_reduced_ms=o["reduced_system_ms"])
          for n, o in zip(new["force_tangent"], old["force_tangent"])]
    cases = [dict(n, now_s=o["wall_time_s"], now_iterations=o["newton_iterations"],
                  tip_dy_change=abs(n["tip_dy"] - o["tip_dy"]) / abs(o["tip_dy"]))
             for n, o in zip(new["table1"], old["table1"])]
    split, parts = new["split_of_a_solve"], data["split_of_a_force_tangent"]
    stages = [dict(n, before_s=o["s"]) for n, o in zip(split["stages"], old["split_of_a_solve"]["stages"])]
    spectrum = data["converged_tangent"]
    fmt = {"ratio": ".1f", "force_tangent_ms": ".2f", "reduced_system_ms": ".2f", "energy_ms": ".2f",
           "now_ms": ".1f", "now_reduced_ms": ".1f", "wall_time_s": ".3f", "now_s": ".2f", "s": ".3f",
           "ms_per_call": ".2f", "ms": ".2f", "before_s": ".3f", "tip_dy_change": ".1e", "tip_dy": ".6f"}
    return "\n".join([
        "# ANCF kernel benchmark\n",
        f"`{prov['command']}`, {prov['date']}, {prov['machine']['cpu']} ({prov['machine']['cores']} cores, "
        f"shared), load average at start {prov['load_average_at_start'][0]:.1f}, commit "
        f"{prov['git']['commit']} (dirty: {prov['git']['dirty']}), kernels `{new['backend']}` "
        f"(numba {prov['versions'].get('numba', '-')}), numpy {prov['versions']['numpy']}, scipy "
        f"{prov['versions']['scipy']}.  \"now\" is the baseline commit {BASELINE[:12]} measured in the same "
        "session (its `ancf` and `scene` from `git archive`, in a subprocess).\n",
        "## Now vs goal\n",
        markdown_table(goal_rows, ["what", "now", "new", "ratio", "goal", "reached"], fmt),
        "\n## One force + tangent, 3 layers x 48 elements (median of 25)\n",
        markdown_table(ft, ["material", "treatment", "now_ms", "force_tangent_ms", "now_reduced_ms",
                            "reduced_system_ms", "energy_ms"], fmt),
        "\n`reduced_system` adds T^T K T and T^T Q (StaticProblem.linearize).\n",
        f"## Where the time of one 3-layer solve goes ({split['case']}: {split['wall_s']:.3f} s, "
        f"{split['newton_iterations']} Newton iterations; before {old['split_of_a_solve']['wall_s']:.3f} s)\n",
        markdown_table(stages, ["stage", "before_s", "s", "calls", "ms_per_call"], fmt),
        f"\nThe reduced tangent at the converged state ({spectrum['case']}) has {spectrum['negative']} "
        f"negative eigenvalue(s); the lowest are {', '.join(f'{x:.3g}' for x in spectrum['lowest'])}, the "
        f"highest {spectrum['highest']:.3g}: indefinite, so the banded LU does the work.\n",
        "\n## The parts of one force + tangent (NH sri, 3 layers x 48 elements, median of 25)\n",
        markdown_table(parts, ["part", "ms"], fmt),
        "\n## The 30 Table-1 cases\n",
        markdown_table(cases, ["material", "treatment", "layers", "newton_iterations", "now_iterations",
                               "wall_time_s", "now_s", "tip_dy", "tip_dy_change"], fmt),
        "\n`tip_dy_change`: relative change of the tip's Y displacement against the baseline (summation "
        "order only).\n"])


def main():
    if "--measure" in sys.argv[1:]:          # one side, in the tree it runs in (the baseline has no kernels)
        print(json.dumps(measure()))
        return
    from benchmarks.bench_ancf import write   # first: a bad ANCF_KERNELS is one line and exit 2 there
    prov = provenance()
    tree = baseline_tree(BASELINE)
    try:
        baseline = measure_in(tree)
    finally:
        shutil.rmtree(tree)
    new = measure()
    data = {"provenance": prov, "goals": GOALS, "baseline": baseline, "new": new,
            "split_of_a_force_tangent": split_of_a_force_tangent(),
            "converged_tangent": converged_tangent_spectrum()}
    write("benchmark_kernels", data, markdown(data))


if __name__ == "__main__":
    main()
