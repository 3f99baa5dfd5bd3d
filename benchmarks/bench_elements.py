"""The cost of the four elements, recorded in results/ancf/benchmark_elements.{md,json}.

    nice -n 5 python -m benchmarks.bench_elements [--repeat 7]

Measured, NH and MR, one BLAS thread (as the study runner runs every case):

* one force + tangent of the Table-1 cantilever's beam (48 elements per layer):
  one layer of the 42-, 54- and 78-coordinate elements (quadratic, warping and
  cubic sections) against the 24-coordinate one (one and three layers), per
  assembly and per element;
* the whole static Table-1 solve of each, with where its time goes: the element
  terms (every evaluation of the energy's force and tangent), the factorizations
  of the reduced tangent, and the rest (set-up, constraint elimination, Newton
  bookkeeping), per solve and per Newton iteration, and the sizes that decide
  them: coordinates per station, free coordinates, the reduced tangent's
  bandwidth; the warping section also with the exact section rule (7 x 7 points
  across instead of the default 5 x 5, docs/ancf.md "The warping section");
* each richer element's solve over the 42-coordinate element's with the same
  treatment and material, measured in the same repetitions.

The machine is shared and noisy: every time is the median of ``--repeat`` runs,
the configurations measured in turn within each repetition (so a slow spell of the
machine hits all alike), and the load average at the start is recorded.
"""
from __future__ import annotations

import os

for _variable in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS"):   # before numpy is imported
    os.environ.setdefault(_variable, "1")

import argparse            # noqa: E402
import statistics          # noqa: E402
import time                # noqa: E402

import numpy as np         # noqa: E402

from ancf.model import StaticProblem, build_model                   # noqa: E402
from ancf.solvers import linear                                       # noqa: E402
from ancf.solvers.statics import StaticOptions, solve_static         # noqa: E402
from benchmarks.bench_ancf import MATERIALS, SCENES, markdown_table, provenance, write   # noqa: E402
from scene import load_scene                                          # noqa: E402

CONFIGURATIONS = {
    "42: sri NoL 1": ["beam.element=quadratic-section", "locking.treatment=sri", "beam.layers=1"],
    "42: fbar-linear NoL 1": ["beam.element=quadratic-section", "locking.treatment=fbar-linear", "beam.layers=1"],
    "54: sri NoL 1": ["beam.element=warping-section", "locking.treatment=sri", "beam.layers=1"],
    "54: fbar-linear NoL 1": ["beam.element=warping-section", "locking.treatment=fbar-linear", "beam.layers=1"],
    "54: sri NoL 1, 7 x 7 across": ["beam.element=warping-section", "locking.treatment=sri", "beam.layers=1",
                                    "quadrature.cross=7"],
    "78: sri NoL 1": ["beam.element=cubic-section", "locking.treatment=sri", "beam.layers=1"],
    "78: fbar-linear NoL 1": ["beam.element=cubic-section", "locking.treatment=fbar-linear", "beam.layers=1"],
    "24: sri NoL 3": ["locking.treatment=sri", "beam.layers=3"],
    "24: fbar-constant NoL 3": ["locking.treatment=fbar-constant", "beam.layers=3"],
    "24: sri NoL 1": ["locking.treatment=sri", "beam.layers=1"],
}


def scene(name, material):
    return load_scene(SCENES / "cantilever.toml", [*CONFIGURATIONS[name], *MATERIALS[material]])


class Timed:
    """A callable that adds its calls' wall time to ``seconds`` and counts them."""

    def __init__(self, fn):
        self.fn, self.seconds, self.calls = fn, 0.0, 0

    def __call__(self, *args, **kwargs):
        start = time.perf_counter()
        try:
            return self.fn(*args, **kwargs)
        finally:
            self.seconds += time.perf_counter() - start
            self.calls += 1


def sizes(model) -> dict:
    """Coordinates per station (all layers), free coordinates, bandwidth of the reduced tangent
    in the station ordering."""
    beam = model.beam
    problem = StaticProblem(model)
    _, K, _ = problem.linearize(model.initial_free_coordinates(), 0.0)
    perm = np.argsort(problem.ordering)
    rows, cols = K.nonzero()
    return {"coordinates per station": 3 * beam.slots_per_node * beam.n_beams, "free": model.null_space.n_free,
            "bandwidth": int(np.abs(perm[rows] - perm[cols]).max())}


def force_tangent(name, material) -> float:
    """One force + tangent of the whole beam (s) at a random small displacement."""
    model = build_model(scene(name, material))
    u = model.displacements(1e-3 * np.random.default_rng(0).standard_normal(model.null_space.n_free))
    model.elastic.evaluate(u)
    start = time.perf_counter()
    model.elastic.evaluate(u)
    return time.perf_counter() - start


def static_solve(name, material) -> dict:
    """One whole solve (set-up included) with its split: element terms, factorizations, the rest."""
    start = time.perf_counter()
    s = scene(name, material)
    model = build_model(s)
    elastic = model.elastic
    terms = elastic.element_terms = Timed(elastic.element_terms)
    factor = Timed(linear.SparseSolver.factor)
    linear.SparseSolver.factor = lambda self, K: factor(self, K)
    try:
        problem = StaticProblem(model)
        result = solve_static(problem, model.initial_free_coordinates(), StaticOptions.from_scene(s))
    finally:
        linear.SparseSolver.factor = factor.fn
    total = time.perf_counter() - start
    assert result.converged, result.message
    return {"total_s": total, "element_terms_s": terms.seconds, "evaluations": terms.calls,
            "factorizations_s": factor.seconds, "factorizations": factor.calls,
            "rest_s": total - terms.seconds - factor.seconds, "newton_iterations": result.newton_iterations}


def main(argv=None):
    parser = argparse.ArgumentParser(prog="python -m benchmarks.bench_elements", description=__doc__.split("\n")[0])
    parser.add_argument("--repeat", type=int, default=7)
    args = parser.parse_args(argv)
    prov = provenance(f"python -m benchmarks.bench_elements --repeat {args.repeat}")
    for name in CONFIGURATIONS:                      # compile and warm every path once
        static_solve(name, "NH")
    assembly_rows, solve_rows, ratio_rows = [], [], []
    for material in MATERIALS:
        times = {name: [] for name in CONFIGURATIONS}
        solves = {name: [] for name in CONFIGURATIONS}
        for _ in range(args.repeat):
            for name in CONFIGURATIONS:
                times[name].append(force_tangent(name, material))
                solves[name].append(static_solve(name, material))
        for name in CONFIGURATIONS:
            model = build_model(scene(name, material))
            assembly = statistics.median(times[name])
            assembly_rows.append({"material": material, "model": name, "elements": model.beam.n_elements,
                                  "force + tangent (ms)": 1e3 * assembly,
                                  "per element (us)": 1e6 * assembly / model.beam.n_elements, **sizes(model)})
            runs = solves[name]
            median = {key: statistics.median(r[key] for r in runs) for key in runs[0]}
            solve_rows.append({"material": material, "model": name,
                               "solve (s)": median["total_s"], "element terms (s)": median["element_terms_s"],
                               "evaluations": int(median["evaluations"]),
                               "factorizations (s)": median["factorizations_s"],
                               "factorizations": int(median["factorizations"]), "rest (s)": median["rest_s"],
                               "Newton it.": int(median["newton_iterations"]),
                               "per evaluation (ms)": 1e3 * median["element_terms_s"] / median["evaluations"],
                               "per factorization (ms)": 1e3 * median["factorizations_s"] / median["factorizations"],
                               "element terms per it. (ms)": 1e3 * median["element_terms_s"]
                               / median["newton_iterations"],
                               "factorizations per it. (ms)": 1e3 * median["factorizations_s"]
                               / median["newton_iterations"]})
            print(solve_rows[-1], flush=True)
        ratio_rows += against_quadratic(material, solves)
    assembly_columns = ["material", "model", "elements", "force + tangent (ms)", "per element (us)",
                        "coordinates per station", "free", "bandwidth"]
    solve_columns = ["material", "model", "solve (s)", "Newton it.", "element terms (s)", "evaluations",
                     "per evaluation (ms)", "factorizations (s)", "factorizations", "per factorization (ms)",
                     "rest (s)", "element terms per it. (ms)", "factorizations per it. (ms)"]
    ratio_columns = ["material", "model", "against", "solve / the 42's (median)", "range over repetitions"]
    fmt = {c: ".3g" for c in assembly_columns + solve_columns + ratio_columns
           if c not in ("material", "model", "against", "range over repetitions")}
    md = "\n".join([
        "# The four elements: force + tangent and the static Table-1 solve", "",
        "The Table-1 cantilever (scene 2, 48 elements per layer). Medians of "
        f"{args.repeat} runs, the configurations in turn within each repetition; one BLAS thread.", "",
        "## One force + tangent of the whole beam", "", markdown_table(assembly_rows, assembly_columns, fmt), "",
        "## The static solve and where its time goes", "",
        "Element terms: every evaluation of the energy's force and tangent (Newton iterations, rejected "
        "increments, admissibility cuts); factorizations: the reduced tangent's (banded Cholesky or LU); "
        "rest: set-up, the constraint elimination, the reduction T^T K T and the Newton bookkeeping.", "",
        markdown_table(solve_rows, solve_columns, fmt), "",
        "## Each richer element against the 42-coordinate one", "",
        "The ratio of each repetition's two solves (same treatment and material, measured back to "
        "back), its median and range.", "", markdown_table(ratio_rows, ratio_columns, fmt), "", "---", "",
        f"Written by `{prov['command']}` at commit {(prov['git']['commit'] or '?')[:12]}"
        f"{' (with uncommitted changes)' if prov['git']['dirty'] else ''}, {prov['date']}, on "
        f"{prov['machine']['cpu']} ({prov['machine']['cores']} cores, load average "
        f"{prov['load_average_at_start'][0]:.1f} at the start: the machine is shared).", ""])
    write("benchmark_elements", {"provenance": prov, "assembly": assembly_rows, "solves": solve_rows,
                                 "against_quadratic": ratio_rows}, md)


def against_quadratic(material, solves) -> list:
    """Rows of each richer configuration's solve time over the 42-coordinate element's with the
    same treatment, per repetition (the two measured in the same repetition), median and range."""
    rows = []
    for name, runs in solves.items():
        element, _, rest = name.partition(": ")
        base = f"42: {rest.split(',')[0]}"
        if element in ("54", "78") and base in solves:
            ratios = sorted(a["total_s"] / b["total_s"] for a, b in zip(runs, solves[base]))
            rows.append({"material": material, "model": name, "against": base,
                         "solve / the 42's (median)": statistics.median(ratios),
                         "range over repetitions": f"{ratios[0]:.3g}-{ratios[-1]:.3g}"})
    return rows


if __name__ == "__main__":
    main()
