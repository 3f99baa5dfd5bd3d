"""What of a stored result is reproducible on another CPU: ``--verify`` under several CPU kinds.

    python -m benchmarks.verify_cross_cpu measure default
    NUMBA_CPU_NAME=generic python -m benchmarks.verify_cross_cpu measure numba-generic
    ANCF_KERNELS=numpy python -m benchmarks.verify_cross_cpu measure numpy-kernels
    OPENBLAS_CORETYPE=SkylakeX python -m benchmarks.verify_cross_cpu measure openblas-skylakex
    python -m benchmarks.verify_cross_cpu write      # results/verify/cross_cpu.md from what was measured

``measure LABEL`` recomputes the stored cases of the static studies (every
ANCF case, and the solid's short ones) and a few dynamic ones exactly as
``python -m studies NAME --verify all --only ...`` does, compares them with
the committed records (:func:`studies.runner.verify.compare`) and stores,
under LABEL in ``results/verify/cross_cpu.json``, the largest relative
difference of the quantities per study and field, and how the diagnostics
(the solvers' paths) differ.  The kind of CPU is chosen by the command line's
environment, never by this script: numba's target (``NUMBA_CPU_NAME=generic``
compiles the kernels without AVX, FMA or AVX-512), the NumPy path of the
kernels (``ANCF_KERNELS=numpy``) and OpenBLAS's kernels
(``OPENBLAS_CORETYPE``); each entry records them and what they selected.
The records were solved on this machine with the default kind, so the
``default`` entry checks that a rerun here is identical and the others
stand for another CPU.  ``write`` turns the stored entries into the Markdown
table that docs/studies.md cites for ``--verify``'s default tolerance.
Nothing else is written; the cases run one at a time (``--jobs 1``) unless
told otherwise.
"""
from __future__ import annotations

import argparse
import ctypes
import io
import json
import os
import sys
import time
from pathlib import Path

from scene import provenance
from scene.cli import refusals
from scene.files import write_json_atomic, write_text_atomic

OUT = provenance.REPOSITORY / "results" / "verify"
# study -> --only patterns (none: every case); the solid's long static cases are left out.
STATIC = {"cantilever": (), "convergence": (), "cost": (), "modal": (),
          "out_of_plane": ("ancf-2/*", "ancf-3/*"), "stresses": ("ancf/*",)}
DYNAMIC = {"pendulum": ("ancf/material=NH/model=sri-1", "ancf/material=NH/model=sri-3"),
           "whip": ("ancf/model=sri-1", "ancf/model=sri-3", "ancf/model=sri-3-surface-shear")}
VARIABLES = ("NUMBA_CPU_NAME", "NUMBA_CPU_FEATURES", "ANCF_KERNELS", "OPENBLAS_CORETYPE")
DIAGNOSTICS_KEPT = 3      # phrases of how a case's diagnostics differ, per case


def compact(stored: dict) -> dict:
    """The stored kinds without what no table reads: a case's per-field differences (its study keeps
    their largest per field) and all but its first diagnostics phrases; ``write`` drops them from
    measurements that kept them."""
    for kind in stored["kinds"].values():
        for part in ("studies", "dynamic"):
            for study in kind[part].values():
                for case in study["cases_detail"].values():
                    case.pop("fields", None)
                    case["diagnostics"] = case["diagnostics"][:DIAGNOSTICS_KEPT]
    return stored


def numba_target() -> str:
    """The CPU name and the vector features numba compiles the kernels for."""
    try:
        from numba.core import config
        import llvmlite.binding as ll
    except ImportError:
        return "numba not installed"
    ll.initialize()
    ll.initialize_native_target()
    name = config.CPU_NAME or ll.get_host_cpu_name()
    features = config.CPU_FEATURES if config.CPU_NAME else ll.get_host_cpu_features().flatten()
    wide = [f[1:] for f in (features or "").split(",") if f in ("+avx2", "+fma", "+avx512f")]
    return f"{name} ({', '.join(wide) if wide else 'no AVX2, FMA or AVX-512'})"


def openblas_core() -> str:
    """The kernels OpenBLAS chose (``openblas_get_corename`` of the library numpy loaded)."""
    import numpy  # noqa: F401  (loads the BLAS)
    for line in Path("/proc/self/maps").read_text().splitlines():
        path = line.split()[-1]
        if "blas" in path and path.startswith("/"):
            try:
                get = ctypes.CDLL(path).openblas_get_corename
            except (OSError, AttributeError):
                continue
            get.restype = ctypes.c_char_p
            return f"OpenBLAS {get().decode()}"
    return "not OpenBLAS"


def _group(field: str) -> str:
    """The table column of a quantity field: its first key (``probes``, ``lines``, ``tip_displacement``)."""
    return field.split(".")[0]


def summarise(drifts: list) -> dict:
    """One study's comparison: the largest relative difference of its quantities, per field group."""
    summary = {"cases": len(drifts), "quantities": sum(d.compared for _, d in drifts), "largest": 0.0,
               "where": "", "groups": {}, "problems": [],
               "diagnostics_differ": 0, "iterations_differ": 0, "largest_diagnostic": 0.0, "cases_detail": {}}
    for case, drift in drifts:
        for field, value in drift.fields.items():
            group = _group(field)
            summary["groups"][group] = max(summary["groups"].get(group, 0.0), value)
        if drift.largest > summary["largest"]:
            summary["largest"], summary["where"] = drift.largest, f"{case.name}: {drift.where}"
        summary["problems"] += [f"{case.name}: {p}" for p in drift.problems]
        summary["diagnostics_differ"] += bool(drift.diagnostics)
        summary["iterations_differ"] += any(k.endswith("newton_iterations") for k in drift.diagnostics)
        for phrase in drift.diagnostics.values():
            if "up to " in phrase:
                summary["largest_diagnostic"] = max(summary["largest_diagnostic"],
                                                    float(phrase.rsplit("up to ", 1)[1]))
        summary["cases_detail"][case.name] = {"largest": drift.largest, "where": drift.where,
                                              "problems": drift.problems,
                                              "eigenspaces": {str(k): v for k, v in drift.eigenspaces.items()},
                                              "diagnostics": list(drift.diagnostics.values())[:DIAGNOSTICS_KEPT]}
    return summary


# Cases run twice under one kind: a rerun on one machine is bit-identical (`repeat`).
REPEATED = {"cantilever": "ancf/material=NH/treatment=sri/layers=3", "pendulum": "ancf/material=NH/model=sri-1",
            "whip": "ancf/model=sri-3"}


def repeat() -> dict:
    """Run each of :data:`REPEATED` twice here and compare the two results (every number, diagnostics too)."""
    from studies.runner.definition import load_study
    from studies.runner.execution import Options, _execute, plan_run
    from studies.runner.progress import Progress
    from studies.runner.verify import compare
    git = provenance.git_state()
    entry = {"command": " ".join(["python -m benchmarks.verify_cross_cpu", *sys.argv[1:]]),
             "environment": {v: os.environ[v] for v in VARIABLES if v in os.environ},
             "commit": git["commit"], "dirty": git["dirty"], "modified": git.get("modified", []),
             "started": provenance.now(), "cases": {}}
    for name, pattern in REPEATED.items():
        options = Options(verify=0, only=(pattern,), jobs=1)
        outcome, _, _, _ = plan_run(load_study(name), options)
        results = []
        for _ in range(2):
            progress = Progress(name, len(outcome.cached))
            results += [envelope.get("result") for _, envelope in _execute(outcome.cached, options, progress)]
            progress.close()
        drift = compare(results[0], results[1], rtol=0.0)
        entry["cases"][f"{name} {pattern}"] = {
            "identical": results[0] == results[1] or (drift.largest == 0.0 and not drift.diagnostics
                                                      and not drift.problems),
            "largest": drift.largest, "diagnostics": list(drift.diagnostics.values())}
    entry["finished"] = provenance.now()
    return entry


def tip_history(stored: dict, fresh: dict) -> dict:
    """How far a dynamic case's tip moved from the stored one (m), in the plane and out of it, by time."""
    a = (stored or {}).get("time_series", {}).get("tip_displacement")
    b = (fresh or {}).get("time_series", {}).get("tip_displacement")
    t = (stored or {}).get("time_series", {}).get("t")
    if not (a and b and t and len(a) == len(b) == len(t)):
        return {}
    out = {}
    for upto in (0.2, 0.4, 0.6, 1.0):
        rows = [(p, q) for time, p, q in zip(t, a, b) if time <= upto + 1e-12]
        out[f"{upto:g}"] = {"xy": max(max(abs(p[0] - q[0]), abs(p[1] - q[1])) for p, q in rows),
                            "z": max(abs(p[2] - q[2]) for p, q in rows),
                            "max_abs_z": max(abs(p[2]) for p, _ in rows)}
    return out


def measure(label: str, jobs: int, dynamic: bool, only_studies=()) -> dict:
    from studies.runner.definition import load_study
    from studies.runner.execution import Options, run_study
    from studies.runner.store import Store
    git = provenance.git_state()
    entry = {"label": label, "command": " ".join(["python -m benchmarks.verify_cross_cpu", *sys.argv[1:]]),
             "environment": {v: os.environ[v] for v in VARIABLES if v in os.environ},
             "numba": numba_target(), "blas": openblas_core(), "commit": git["commit"], "dirty": git["dirty"],
             "modified": git.get("modified", []),
             "machine": provenance.machine(), "versions": provenance.library_versions(),
             "started": provenance.now(), "studies": {}, "dynamic": {}}
    clock = time.perf_counter()
    for kind, selection in (("studies", STATIC), ("dynamic", DYNAMIC if dynamic else {})):
        for name, only in selection.items():
            if only_studies and name not in only_studies:
                continue
            log = io.StringIO()
            study = load_study(name)
            outcome = run_study(study, Options(verify=0, only=only, jobs=jobs), out=log)
            entry[kind][name] = summarise(outcome.drift)
            if kind == "dynamic":
                records, _ = Store(provenance.REPOSITORY / "results", name).records()
                for case, _ in outcome.drift:
                    entry[kind][name]["cases_detail"][case.name]["tip"] = tip_history(
                        records[case.case_id]["result"], outcome.fresh.get(case.case_id))
            print(f"{label} {name}: {len(outcome.drift)} cases, largest relative difference of a quantity "
                  f"{entry[kind][name]['largest']:.1e}", file=sys.stderr)
    entry["wall_time_s"] = round(time.perf_counter() - clock, 1)
    entry["finished"] = provenance.now()
    path = OUT / "cross_cpu.json"
    stored = json.loads(path.read_text()) if path.exists() else {"kinds": {}}
    stored["kinds"][label] = entry
    OUT.mkdir(parents=True, exist_ok=True)
    write_json_atomic(path, stored, sort_keys=False)
    return entry


def _e(value: float) -> str:
    return "0" if value == 0.0 else f"{value:.1e}"


def _environment(entry: dict) -> str:
    """The variables of a kind, a long feature list shortened (the numba target column says what it did)."""
    return " ".join(f"{v}={x}" if len(x) <= 40 else f"{v}='{x[:12]}...' ({x.count(',') + 1} features)"
                    for v, x in entry["environment"].items())


def summary(stored: dict) -> dict:
    """The numbers docs/studies.md quotes (docs/claims.toml): the largest differences over every kind."""
    kinds = list(stored["kinds"].values())
    static = [(s["largest"], k["label"], name, s["where"]) for k in kinds for name, s in k["studies"].items()]
    dynamic = [(d["largest"], k["label"], f"{name} {case}", d["where"]) for k in kinds
               for name, s in k["dynamic"].items() for case, d in s["cases_detail"].items()]
    out = {}
    for key, rows in (("static", static), ("dynamic", dynamic)):
        if rows:
            largest, smallest = max(rows), min(rows)
            out[key] = {"largest": largest[0], "kind": largest[1], "study": largest[2], "where": largest[3],
                        "smallest": smallest[0]}
    fields = {}
    for k in kinds:
        for s in k["studies"].values():
            for g, v in s["groups"].items():
                fields[g] = max(fields.get(g, 0.0), v)
    out["static_by_field"] = fields
    out["static_but_modes"] = max((v for g, v in fields.items() if g != "modes"), default=0.0)
    iterations = [(s["iterations_differ"], s["cases"]) for k in kinds for s in k["studies"].values()]
    out["static_iterations_differ_max"] = max(i for i, _ in iterations) if iterations else 0
    out["static_by_study"] = {name: max(k["studies"][name]["largest"] for k in kinds if name in k["studies"])
                              for name in STATIC}
    out["static_diagnostics_largest"] = max((s["largest_diagnostic"] for k in kinds
                                             for s in k["studies"].values()), default=0.0)
    # Dynamic cases: how much the Newton iterations changed, and how far the tip moved (over every kind)
    changes, tips = [], {}
    for k in kinds:
        for name, s in k["dynamic"].items():
            for case, d in s["cases_detail"].items():
                for phrase in d["diagnostics"]:
                    if phrase.startswith("newton_iterations "):
                        a, b = (int(w) for w in phrase.split()[1:4:2])
                        changes.append(abs(b - a) / a)
                tip = d.get("tip") or {}
                if "1" in tip:
                    mine = tips.setdefault(case, {"xy_1s": 0.0, "z_0p2": 0.0, "z_1s": 0.0,
                                                  "max_abs_z": tip["1"]["max_abs_z"]})
                    mine["xy_1s"] = max(mine["xy_1s"], tip["1"]["xy"])
                    mine["z_0p2"] = max(mine["z_0p2"], tip["0.2"]["z"])
                    mine["z_1s"] = max(mine["z_1s"], tip["1"]["z"])
    out["dynamic_iterations_change"] = [min(changes), max(changes)] if changes else None
    out["dynamic_tips"] = tips
    return out


def drifted(summary: dict, rtol: float) -> int:
    """How many cases of a study would drift at ``rtol``."""
    return sum(bool(d["problems"]) or d["largest"] > rtol for d in summary["cases_detail"].values())


def markdown(stored: dict) -> str:
    from studies.runner.verify import DEFAULT_RTOL
    kinds = list(stored["kinds"].values())
    groups = sorted({g for k in kinds for s in k["studies"].values() for g in s["groups"]})
    lines = ["# What of a stored result another CPU reproduces", "",
             "`--verify` of the committed records, recomputed on one machine under several CPU kinds "
             "(`python -m benchmarks.verify_cross_cpu`; docs/studies.md \"Checking a cache hit\"). The records "
             "were solved on another machine; each kind here orders the sums in its own way, as another CPU "
             "does: numba's target for the compiled kernels, the NumPy path instead of them, OpenBLAS's "
             "kernels. A variable not listed was unset. Numbers are the largest relative difference of a "
             "quantity (relative to its field's largest magnitude, at least 1e-6, as `--verify` compares), "
             "over every case of the study.", "",
             "| kind | environment | numba target | BLAS |", "|---|---|---|---|"]
    for k in kinds:
        env = f"`{_environment(k)}`" if k["environment"] else "(none)"
        lines.append(f"| {k['label']} | {env} | {k['numba']} | {k['blas']} |")
    lines += ["", "## Static studies: quantities", "",
              "| kind | study | cases | quantities | largest | where | drift at the default tolerance |",
              "|---|---|---|---|---|---|---|"]
    for k in kinds:
        for name, s in k["studies"].items():
            lines.append(f"| {k['label']} | {name} | {s['cases']} | {s['quantities']} | {_e(s['largest'])} | "
                         f"{s['where'].split(':')[0] if s['largest'] else '-'} | "
                         f"{drifted(s, DEFAULT_RTOL)} |")
    lines += ["", "Per field (largest over the static studies):", "",
              "| kind | " + " | ".join(groups) + " |", "|---|" + "---|" * len(groups)]
    for k in kinds:
        cells = [_e(max((s["groups"].get(g, 0.0) for s in k["studies"].values()), default=0.0)) for g in groups]
        lines.append(f"| {k['label']} | " + " | ".join(cells) + " |")
    lines += ["", "## Static studies: diagnostics (information, never drift)", "",
              "| kind | study | cases whose diagnostics differ | Newton iterations differ | "
              "largest relative difference of a diagnostic |", "|---|---|---|---|---|"]
    for k in kinds:
        for name, s in k["studies"].items():
            lines.append(f"| {k['label']} | {name} | {s['diagnostics_differ']} | {s['iterations_differ']} | "
                         f"{_e(s['largest_diagnostic'])} |")
    if any(k["dynamic"] for k in kinds):
        lines += ["", "## Dynamic cases (not covered by the default tolerance, see docs/studies.md)", "",
                  "| kind | case | largest | where | diagnostics | tip moved in the plane, out of it (m): "
                  "up to 0.2 s; 0.6 s; 1 s | max abs Z (m) |", "|---|---|---|---|---|---|---|"]
        for k in kinds:
            for name, s in k["dynamic"].items():
                for case, d in s["cases_detail"].items():
                    where = d["where"].split(":")[0] if d["largest"] else "-"
                    diag = "; ".join(d["diagnostics"][:1]) or "identical"
                    tip = d.get("tip") or {}
                    moved = "; ".join(f"{_e(tip[t]['xy'])}, {_e(tip[t]['z'])}" for t in ("0.2", "0.6", "1")
                                      if t in tip) or "-"
                    top = _e(tip["1"]["max_abs_z"]) if "1" in tip else "-"
                    lines.append(f"| {k['label']} | {name} {case} | {_e(d['largest'])} | {where} | {diag} | "
                                 f"{moved} | {top} |")
    if stored.get("repeat"):
        r = stored["repeat"]
        lines += ["", "## The same case twice under one kind", "",
                  f"`{_environment(r)}{' ' if r['environment'] else ''}{r['command']}` at commit "
                  f"{(r['commit'] or '?')[:12]}{' (with uncommitted changes)' if r['dirty'] else ''}, "
                  f"{r['started']}:", "", "| case | identical | largest | diagnostics |", "|---|---|---|---|"]
        for case, c in r["cases"].items():
            lines.append(f"| {case} | {'yes' if c['identical'] else 'no'} | {_e(c['largest'])} | "
                         f"{'; '.join(c['diagnostics'][:1]) or '-'} |")
    largest = max((s["largest"] for k in kinds for s in k["studies"].values()), default=0.0)
    lines += ["", f"Largest difference of a static quantity over every kind: {_e(largest)}; "
              f"`--verify`'s default tolerance (studies/runner/verify.py `DEFAULT_RTOL`): {DEFAULT_RTOL:g}.",
              "", "---", ""]
    for k in kinds:
        m = k["machine"]
        lines.append(f"- {k['label']}: `{_environment(k)}{' ' if k['environment'] else ''}{k['command']}` at commit {(k['commit'] or '?')[:12]}"
                     f"{' (with uncommitted changes: ' + ', '.join(k.get('modified') or ['?']) + ')' if k['dirty'] else ''}"
                     f", {k['started']} to {k['finished']}, "
                     f"{m['cpu']}, {m['cores']} cores ({m['hostname']}), numpy {k['versions'].get('numpy')}, "
                     f"scipy {k['versions'].get('scipy')}; {k['wall_time_s']:.0f} s")
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="verify_cross_cpu", description=__doc__.split("\n")[0])
    sub = parser.add_subparsers(dest="command", required=True)
    m = sub.add_parser("measure", help="verify under this environment's CPU kind, store as LABEL")
    m.add_argument("label")
    m.add_argument("--jobs", type=int, default=1)
    m.add_argument("--no-dynamic", action="store_true", help="only the static studies")
    m.add_argument("--study", action="append", default=[], help="only this study (repeatable; a trial run)")
    sub.add_parser("repeat", help="run a static, a pendulum and a whip case twice here: is a rerun identical?")
    sub.add_parser("write", help="results/verify/cross_cpu.md from the stored kinds")
    args = parser.parse_args(argv)
    path = OUT / "cross_cpu.json"
    with refusals():        # ANCF_KERNELS=bogus: one line and exit status 2 (ancf refuses it while planning)
        if args.command == "measure":
            measure(args.label, args.jobs, not args.no_dynamic, tuple(args.study))
        if args.command == "repeat" and path.exists():
            stored = json.loads(path.read_text())
            stored["repeat"] = repeat()
            write_json_atomic(path, stored, sort_keys=False)
    if not path.exists():
        print("verify_cross_cpu: nothing measured yet (run `measure LABEL` first)", file=sys.stderr)
        return 2
    stored = compact(json.loads(path.read_text()))
    stored["summary"] = summary(stored)
    write_json_atomic(path, stored, sort_keys=False)
    write_text_atomic(OUT / "cross_cpu.md", markdown(stored))
    return 0


if __name__ == "__main__":
    sys.exit(main())
