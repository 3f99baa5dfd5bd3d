"""Migrate the solid reference's stored runs into records of the study ``reference`` (once).

Before the study existed, ``python -m reference_fem.benchmark`` stored its
runs in a store of its own: ``results/reference/cases/<material>/
<element>_<divisions>_q<degree>[_g<grading>].json`` (the cantilever) and
``results/reference/dynamics/<scene>_<...>.reference.json`` (+ ``.csv``, the
pendulum and the rubber cantilever), found again by file name.  This script
matches each file to its case of ``studies/definitions/reference.toml`` and
writes the record the runner would have written, without recomputing:

* ``result`` is the stored result, with ``converged`` as stored;
* ``provenance`` keeps the run's own date, command, machine, versions and
  wall time, and says ``migrated`` (from which file, when, by this script);
  the git commit of the run was never recorded (``null``);
* ``code`` is the fingerprint of the ``reference_fem`` files that a run
  imports *now* (the migration asserts that they compute what the stored
  code computed; ``python -m studies reference --verify N`` checks it);
* the one repair: the pendulum's stored ``tip_displacement`` (final value and
  time series) was the position of the probe named ``tip`` (fixed in commit 28a11d6),
  so it is replaced by that position minus (L, 0, 0), the displacement of the
  material point (L, 0, 0); the record says so under ``provenance.repaired``.

Run: ``python -m studies.migrations.solid_runs [--results DIR] [--dry-run]``.
A stored file that matches no case, or a case that matches no file, is listed.
It has run: the old files were removed after it (they are in the history,
e.g. ``git show 3ee0ee6:results/reference/dynamics/...``), and
``python -m studies reference --verify 2 --only 'graded/material=NH/*12x1x1'``
recomputed two records: 3e-15 from the stored numbers.
"""
from __future__ import annotations

import argparse
import json
import shlex
import sys
from pathlib import Path

from scene import provenance
from scene.files import write_json_atomic
from studies.runner import solvers
from studies.runner.definition import load_study
from studies.runner.execution import RESULTS
from studies.runner.plan import expand
from studies.runner.store import RECORD_FORMAT, Store, problem

MATERIALS = {"neo-hookean": "NH", "mooney-rivlin": "MR"}


def _static_key(scene: dict) -> tuple:
    ref = scene["reference"]
    return ("static", scene["material"]["model"], ref["element"], tuple(ref["divisions"]),
            ref["quadrature_degree"], round(ref["grading"], 4))


def _static_file_key(path: Path) -> tuple:
    element, divisions, degree, *graded = path.stem.split("_")
    grading = float(graded[0][1:]) if graded else 1.0
    return ("static", path.parent.name, element, tuple(int(n) for n in divisions.split("x")),
            int(degree[1:]), round(grading, 4))


def _dynamic_key(scene: dict) -> tuple:
    ref = scene["reference"]
    return ("dynamic", scene["scene"]["name"], scene["material"]["model"], tuple(ref["divisions"]),
            float(ref["time_step"]), ref["pin"])


def _dynamic_file_key(path: Path, stored: dict) -> tuple:
    """From the run's own command line: ``--set KEY=VALUE`` over the scene file's values."""
    from scene import load_scene
    words = shlex.split(stored["provenance"]["command"])
    scene_file = next(w for w in words if w.endswith(".toml"))
    overrides = [words[n + 1] for n, w in enumerate(words) if w == "--set"]
    scene = load_scene(provenance.REPOSITORY / scene_file, overrides)
    return _dynamic_key(scene)


def stored_files(folder: Path) -> dict[tuple, Path]:
    files = {}
    for path in sorted((folder / "cases").glob("*/*.json")):
        files[_static_file_key(path)] = path
    for path in sorted((folder / "dynamics").glob("*.reference.json")):
        files[_dynamic_file_key(path, json.loads(path.read_text()))] = path
    return files


def current_code() -> dict:
    """The fingerprint of the reference_fem files that a static and a dynamic run import now:
    measured, by running both on the smallest mesh in this process, as a worker records it."""
    from scene import load_scene
    from reference_fem.run import run_scene
    scenes = provenance.REPOSITORY / "studies" / "scenes"
    run_scene(load_scene(scenes / "cantilever.toml", ["reference.divisions=[2,1,1]", "reference.grading=1.0"]))
    run_scene(load_scene(scenes / "rubber_cantilever.toml", ["reference.divisions=[2,1,1]",
                                                             "analysis.end_time=0.002"]))
    return solvers.fingerprint(solvers.loaded_sources(solvers.get("reference_fem")))


def _repair_tip(scene: dict, result: dict) -> str:
    """The pendulum's tip_displacement was the position of probe ``tip``: make it a displacement."""
    probe = next((p for p in scene["probes"] if p["name"] == "tip"), None)
    if probe is None or probe["quantity"] != "position":
        return ""
    origin = [scene["beam"]["length"], 0.0, 0.0]
    series = result["time_series"]
    if series["tip_displacement"][0] != origin:     # not a position series: nothing to repair
        return ""
    series["tip_displacement"] = [[x - o for x, o in zip(p, origin)] for p in series["tip_displacement"]]
    if result.get("tip_displacement") is not None:
        result["tip_displacement"] = [x - o for x, o in zip(result["tip_displacement"], origin)]
    return ("tip_displacement (final and time series) was the position of the probe 'tip' "
            "(the series convention of the first stored solid runs); replaced by that position minus (L, 0, 0)")


def record_of(case, path: Path, code: dict, now: str) -> dict:
    stored = json.loads(path.read_text())
    result = {key: value for key, value in stored.items() if key != "provenance"}
    repaired = _repair_tip(case.scene, result) if "time_series" in result else ""
    original = stored.get("provenance") or {}
    converged = bool(result.get("converged"))
    return {
        "format": RECORD_FORMAT, "study": case.study, "case_id": case.case_id, "name": case.name,
        "sweep": case.sweep, "labels": case.labels, "solver": case.solver, "code": code,
        "scene": case.scene, "status": "converged" if converged else "not-converged",
        "reason": " ".join(str(result.get("message") or ("" if converged else "did not converge")).split()),
        "result": result,
        "provenance": {
            "git": {"commit": None, "dirty": None}, "executor": "reference_fem.benchmark",
            "command": original.get("command"), "launch": case.launch,
            "started": None, "finished": original.get("date"),
            "wall_time_s": result.get("wall_time_s"), "launch_wall_time_s": None,
            "versions": original.get("versions"), "machine": original.get("machine"),
            "migrated": {"from": str(path.relative_to(provenance.REPOSITORY)), "on": now,
                         "by": "studies/migrations/solid_runs.py", "code": "the fingerprint is of the "
                         "reference_fem files a run imported at migration time, not of the code that ran"},
            **({"repaired": repaired} if repaired else {}),
        },
        "traceback": None, "log_tail": "",
    }


def migrate(results: Path, dry_run: bool = False, out=sys.stdout) -> list[dict]:
    study = load_study("reference")
    cases = {c.case_id: c for c in expand(study)}
    files = stored_files(results / "reference")
    by_key = {(_static_key(c.scene) if c.scene["analysis"]["type"] == "static" else _dynamic_key(c.scene)): c
              for c in cases.values()}
    code, now = current_code(), provenance.now()
    store = Store(results, "reference")
    records = []
    for key, path in files.items():
        case = by_key.get(key)
        if case is None:
            print(f"no case for {path}: {key}", file=out)
            continue
        record = record_of(case, path, code, now)
        why = problem(record, case.case_id)
        if why and record["status"] == "converged":
            raise SystemExit(f"{path}: the migrated record would be invalid: {why}")
        records.append(record)
        print(f"{case.case_id}  {case.name:<40} <- {path.relative_to(results)}", file=out)
    missing = sorted(set(cases) - {r["case_id"] for r in records})
    for case_id in missing:
        print(f"no stored run for {cases[case_id].name}", file=out)
    if not dry_run:
        store.prepare()
        for record in records:
            write_json_atomic(store.path(record["case_id"]), record)
    return records


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m studies.migrations.solid_runs")
    parser.add_argument("--results", type=Path, default=RESULTS)
    parser.add_argument("--dry-run", action="store_true")
    args = parser.parse_args(argv)
    migrate(args.results, args.dry_run)
    return 0


if __name__ == "__main__":
    sys.exit(main())
