"""Running a study: plan, skip what is stored, run the rest in parallel, store, report.

The master (this process; rank 0 under MPI) expands the study, reads the
store, and submits every case that has no valid record to an executor: a
thread pool whose threads each launch one case process (``--executor
local``, the default, ``--jobs`` at a time), or an ``MPIPoolExecutor`` whose
worker ranks do the same (``--executor mpi``).  As each case finishes the
master writes its record atomically, so a sweep killed at any moment keeps
every finished case and redoes only the unfinished ones.

A record is reused while its case id is in the study (the same solver on the
same keys that it reads), the solver files it ran are unchanged (its code
fingerprint) and its status does not say that the machine, not the inputs,
decided it (``crashed``, ``timeout``: retried).  ``--force`` redoes the
selected cases anyway; ``--verify N`` recomputes N of the reused ones and
reports any drift from the stored numbers (:mod:`studies.runner.verify`).

What it writes into the repository's ``results/`` must come from a commit:
with uncommitted changes outside ``results/`` a run refuses before writing
anything, unless ``allow_dirty`` (then every table says so,
:func:`check_committed`).
"""
from __future__ import annotations

import importlib
import os
import random
import sys
import tempfile
import time
import traceback
from concurrent.futures import ThreadPoolExecutor, as_completed
from dataclasses import dataclass, field
from pathlib import Path

from scene import provenance
from studies.runner import launch, plan
from studies.runner.definition import Study, StudyError
from studies.runner.progress import Progress, summary
from studies.reports.results import StudyResults
from studies.runner import solvers, verify
from studies.runner.verify import DEFAULT_RTOL
from studies.runner.store import RECORD_FORMAT, RETRIED, Store
from studies.reports.tables import write_tables

RESULTS = provenance.REPOSITORY / "results"


@dataclass
class Options:
    jobs: int = field(default_factory=lambda: os.cpu_count() or 1)
    executor: str = "local"          # "local" or "mpi"
    force: bool = False
    dry_run: bool = False
    only: tuple[str, ...] = ()       # glob patterns on case names, or case id prefixes
    timeout_s: float | None = None   # for sweeps that set no timeout_s
    prune: bool = False
    report: bool = True
    results: Path = RESULTS
    verify: int | None = None        # recompute this many reused cases (0: all selected) and compare
    verify_rtol: float = DEFAULT_RTOL
    allow_dirty: bool = False        # write into the repository's results/ from uncommitted code (stamped)


@dataclass
class Outcome:
    study: str
    executor: str
    cases: list = field(default_factory=list)
    selected: list = field(default_factory=list)
    ran: list = field(default_factory=list)        # records written by this run
    cached: list = field(default_factory=list)     # cases whose stored record was reused
    why: dict = field(default_factory=dict)        # case id -> why it runs ("new", "code changed: ...")
    drift: list = field(default_factory=list)      # (case, Drift) of --verify
    fresh: dict = field(default_factory=dict)      # --verify: case id -> the recomputed result
    failures: list = field(default_factory=list)   # (case, record, run now?) without a value
    stale: list = field(default_factory=list)      # case ids stored but not in the study
    pruned: bool = False
    warnings: list = field(default_factory=list)
    written: list = field(default_factory=list)
    wall_time_s: float = 0.0
    report_failed: bool = False
    uncommitted: str = ""            # the loud line of tables written from a dirty tree ('' if clean)

    @property
    def exit_status(self) -> int:
        drifted = any(d.drifted for _, d in self.drift)
        return 1 if self.failures or self.report_failed or drifted else 0


def why_run(case: plan.Case, record: dict | None, force: bool, hashes: dict, store: Store | None = None) -> str:
    """Why the case must run ('' if its stored record is reused); ``hashes`` caches file hashes."""
    resumes = store is not None and store.checkpoint(case.case_id) is not None
    if force:
        return "forced"
    if record is None:
        return "new" + ("; resumes from its checkpoint" if resumes else "")
    if record["status"] in RETRIED:
        return f"{record['status']} before" + ("; resumes from its checkpoint" if resumes else "")
    changed = solvers.changed_files(solvers.get(case.solver), record["code"], hashes)
    if changed:
        return f"code changed: {', '.join(changed[:3])}{', ...' if len(changed) > 3 else ''}"
    return ""


def report_function(spec: str):
    """The study's ``module:function``; a missing module or function is bad input."""
    module_name, _, function = spec.partition(":")
    try:
        module = importlib.import_module(module_name)
    except ModuleNotFoundError as err:
        if err.name and (module_name == err.name or module_name.startswith(err.name + ".")):
            raise StudyError(f"report {spec!r}: no module {module_name!r}") from None
        raise
    if not callable(getattr(module, function, None)):
        raise StudyError(f"report {spec!r}: module {module_name!r} has no function {function!r}")
    return getattr(module, function)


def make_record(case: plan.Case, envelope: dict, run: dict) -> dict:
    """A case's stored record: what ran, what came out, and where it came from."""
    return {
        "format": RECORD_FORMAT, "study": case.study, "case_id": case.case_id, "name": case.name,
        "sweep": case.sweep, "labels": case.labels, "solver": case.solver,
        "code": envelope.get("code") or solvers.fingerprint(solvers.all_sources(solvers.get(case.solver))),
        "scene": case.scene, "status": envelope["status"], "reason": envelope["reason"],
        "result": envelope.get("result"),
        "provenance": {
            **run, "launch": case.launch,
            "started": envelope.get("started"), "finished": envelope.get("finished") or provenance.now(),
            "wall_time_s": envelope.get("wall_time_s"),
            "launch_wall_time_s": envelope.get("launch_wall_time_s"),
            "versions": envelope.get("versions"), "machine": envelope.get("machine"),
            **({"resumed_from": (envelope.get("result") or {}).get("resumed_from")}
               if (envelope.get("result") or {}).get("resumed_from") else {}),
            **({"checkpoint_discarded": envelope["checkpoint_discarded"]}
               if envelope.get("checkpoint_discarded") else {}),
        },
        "traceback": envelope.get("traceback"), "log_tail": envelope.get("log_tail", ""),
    }


def check_executor(kind: str) -> None:
    """``mpi`` needs the worker ranks of ``mpirun -n N python -m mpi4py.futures``: check first.

    (Without them MPIPoolExecutor would try MPI_Comm_spawn, which a plain
    ``mpirun`` allocation usually refuses, and then wait forever.)
    """
    if kind != "mpi":
        return
    try:
        from mpi4py import MPI
        from mpi4py.futures import _lib
    except ImportError:
        raise StudyError("--executor mpi needs mpi4py; allowed without it: local") from None
    if MPI.COMM_WORLD.Get_size() < 2 or getattr(_lib, "SharedPool", True) is None:
        raise StudyError("--executor mpi must run as `mpirun -n N python -m mpi4py.futures -m studies "
                         "NAME --executor mpi` with N >= 2; allowed otherwise: --executor local")


def _executor(kind: str, jobs: int):
    if kind == "mpi":
        from mpi4py.futures import MPIPoolExecutor
        return MPIPoolExecutor()   # the worker ranks of `python -m mpi4py.futures`
    return ThreadPoolExecutor(max_workers=jobs, thread_name_prefix="case")


def _tracked(progress: Progress, name: str, task: dict) -> dict:
    progress.started(name)
    try:
        return launch.run_case(task)
    finally:
        progress.stopped(name)


def redirect_output(scene: dict, folder: Path) -> dict:
    """``scene`` with its result files (``output.directory``: VTK, NAME.json) sent to ``folder``."""
    if not (scene.get("output") or {}).get("directory"):
        return scene
    return {**scene, "output": {**scene["output"], "directory": str(folder)}}


def _execute(cases: list, options: Options, progress: Progress, scratch: Path | None = None,
             store: Store | None = None):
    """Yield ``(case, envelope)`` as cases finish, in whatever order they finish; with ``scratch``,
    the files a case would write beside its result (VTK) go to ``scratch/<case id>`` instead;
    with ``store``, a long case keeps its checkpoint in the store's folder for it, and resumes
    from one left there by an interrupted or timed-out run (docs/studies.md "Long cases")."""
    pool = _executor(options.executor, options.jobs)
    before = {}              # the code as it is now, hashed once per solver (the worker compares)
    with pool:
        futures = {}
        for case in cases:
            task = case.task()
            if case.solver not in before:
                before[case.solver] = solvers.fingerprint(solvers.all_sources(solvers.get(case.solver)))
            task["code_before"] = before[case.solver]
            if store is not None and task.get("long_runs"):
                task["checkpoint_dir"] = str(store.checkpoint_folder(case.case_id))
            if scratch is not None:
                task["scene"] = redirect_output(task["scene"], Path(scratch) / case.case_id)
            task["timeout_s"] = task.get("timeout_s") or options.timeout_s
            if options.executor == "local":   # threads share the bar: show what runs
                futures[pool.submit(_tracked, progress, case.name, task)] = case
            else:
                futures[pool.submit(launch.run_case, task)] = case
        try:
            for future in as_completed(futures):
                try:
                    envelope = future.result()
                except Exception as err:   # e.g. an MPI worker rank died
                    envelope = {"status": "crashed", "reason": f"the executor lost the case: {err}"}
                yield futures[future], envelope
        except BaseException:   # Ctrl-C, or the master failing: no orphan keeps running
            launch.kill_running()
            pool.shutdown(wait=False, cancel_futures=True)
            raise


def dry_run_lines(outcome: Outcome, to_run: list, store: Store) -> list[str]:
    lines = [f"study {outcome.study}: {len(outcome.cases)} cases, {len(to_run)} to run, "
             f"{len(outcome.cached)} cached, {len(outcome.stale)} stale records (results in {store.cases_dir})"]
    run_ids = {c.case_id for c in to_run}
    for c in outcome.selected:
        why = outcome.why.get(c.case_id, "")
        lines.append(f"  {'run' if c.case_id in run_ids else 'cached':>6}  {c.case_id}  {c.name}"
                     + (f"  ({why})" if why and c.case_id in run_ids else ""))
    return lines


def plan_run(study: Study, options: Options) -> tuple[Outcome, Store, dict, list]:
    """What a run would do: ``(outcome so far, store, stored records, cases to run)``; writes nothing."""
    check_executor(options.executor)
    outcome = Outcome(study.name, options.executor if options.executor == "mpi" else f"{options.jobs} local jobs")
    outcome.cases = plan.expand(study)
    outcome.selected = plan.select(outcome.cases, list(options.only))
    if options.only and not outcome.selected:
        example = f"names look like {outcome.cases[0].name!r}" if outcome.cases else "the study has none"
        raise StudyError(f"--only {' '.join(options.only)}: no case matches; {example}")
    store = Store(options.results, study.name)
    store.check()
    records, outcome.warnings = store.records()
    # Two labellings of one resolved scene are one case: run it once.
    unique = {c.case_id: c for c in reversed(outcome.selected)}
    hashes = {}
    for c in outcome.selected:
        if unique[c.case_id] is c:
            why = why_run(c, records.get(c.case_id), options.force, hashes, store)
            if why:
                outcome.why[c.case_id] = why
    to_run = [c for c in outcome.selected if c.case_id in outcome.why and unique[c.case_id] is c]
    run_ids = {c.case_id for c in to_run}
    outcome.cached = [c for c in outcome.selected if c.case_id not in run_ids]
    planned = {c.case_id for c in outcome.cases}
    # Invalid records of cases no longer planned are stale too (an invalid record of a planned
    # case is redone and replaced); a short warning for them instead of one line each.
    invalid = set(store.invalid) - planned
    outcome.stale = sorted((set(records) - planned) | invalid)
    if len(invalid) > 3:
        outcome.warnings = [w for w in outcome.warnings if Path(w.split(":", 1)[0]).stem not in invalid]
        outcome.warnings.append(f"{len(invalid)} invalid records of cases no longer in the study "
                                "(e.g. of an older record format) count as stale")
    return outcome, store, records, to_run


def verify_cached(outcome: Outcome, records: dict, options: Options, out) -> Outcome:
    """Recompute a sample of the reused cases (``options.verify`` of them, 0: all) and compare;
    nothing is written."""
    clock = time.perf_counter()
    unique = list({c.case_id: c for c in outcome.cached}.values())
    count = len(unique) if not options.verify else min(options.verify, len(unique))
    sample = sorted(random.sample(unique, count), key=unique.index)
    print(f"study {outcome.study}: verifying {count} of {len(unique)} reused cases "
          f"(relative tolerance {options.verify_rtol:g})", file=out)
    progress = Progress(outcome.study, count)
    scratch = tempfile.TemporaryDirectory(prefix="verify-")   # what the cases write beside their results
    try:
        for case, envelope in _execute(sample, options, progress, Path(scratch.name)):
            stored = records[case.case_id]
            drift = verify.compare(stored.get("result"), envelope.get("result"), options.verify_rtol,
                                   stored["status"], envelope["status"])
            outcome.fresh[case.case_id] = envelope.get("result")
            outcome.drift.append((case, drift))
            progress.finished(case.name, "drift" if drift.drifted else "verified",
                              envelope.get("wall_time_s") or 0.0)
    finally:
        progress.close()
        scratch.cleanup()
    lines = [drift.line(case.name) for case, drift in outcome.drift]
    drifted = sum(d.drifted for _, d in outcome.drift)
    paths = sum(bool(d.diagnostics) for _, d in outcome.drift)
    lines.append(f"{count - drifted} of {count} verified, {drifted} drifted"
                 + (f" ({paths} took another path to their answer: diagnostics differ, for information)"
                    if paths else "")
                 + f"; wall time {time.perf_counter() - clock:.1f} s; nothing written")
    print("\n".join(lines), file=out)
    return outcome


def inside_repository(folder: Path) -> bool:
    """Whether ``folder`` is in this repository's tree: what it holds is meant to be committed."""
    try:
        Path(folder).resolve().relative_to(provenance.REPOSITORY.resolve())
    except ValueError:
        return False
    return True


def check_committed(options: Options, git: dict) -> None:
    """Refuse to write the committed tables from uncommitted code (unless ``allow_dirty``).

    The results of the repository (``results/``, or any folder inside the
    repository) must be regenerable from a commit; results written elsewhere
    (``--results /tmp/x``) are a private copy.  Changes under ``results/``
    themselves are outputs and do not count (:func:`scene.provenance.modified_files`)."""
    if not git.get("dirty") or options.allow_dirty or not inside_repository(options.results):
        return
    edits = git.get("modified") or ["?"]
    more = f" and {len(edits) - 1} more" if len(edits) > 1 else ""
    raise StudyError(f"uncommitted changes ({edits[0]}{more}): the tables in {options.results} must come from "
                     "a commit; commit or stash them, or pass --allow-dirty to write them stamped "
                     "**WRITTEN FROM UNCOMMITTED CHANGES**")


def run_study(study: Study, options: Options, out=None) -> Outcome:
    """Run (or with ``dry_run`` only plan) one study; bad input raises StudyError before any write."""
    out = out or sys.stdout
    clock = time.perf_counter()
    outcome, store, records, to_run = plan_run(study, options)
    report = report_function(study.report) if study.report and options.report else None
    if options.dry_run:
        print("\n".join(dry_run_lines(outcome, to_run, store)), file=out)
        return outcome
    if options.verify is not None:
        return verify_cached(outcome, records, options, out)

    git = provenance.git_state()
    check_committed(options, git)
    store.prepare()
    if options.prune:
        for case_id in outcome.stale:
            store.remove(case_id)
            records.pop(case_id, None)
        planned = {c.case_id for c in outcome.cases}
        for folder in sorted(store.checkpoints_dir.glob("*")):   # of cases that left the study unfinished
            if folder.name not in planned:
                store.drop_checkpoint(folder.name)
        outcome.pruned = True
    run = {"git": git, "executor": options.executor,
           "command": " ".join(getattr(sys, "orig_argv", sys.argv))}
    progress = Progress(study.name, len(to_run))
    try:
        for case, envelope in _execute(to_run, options, progress, store=store):
            record = make_record(case, envelope, run)
            try:
                store.write(record)
            except OSError as err:
                raise StudyError(f"cannot write {store.path(case.case_id)}: {err.strerror}") from None
            if record["status"] not in RETRIED:      # finished: nothing is left to resume
                store.drop_checkpoint(case.case_id)
            records[case.case_id] = record
            outcome.ran.append(record)
            progress.finished(case.name, record["status"], record["provenance"]["wall_time_s"] or 0.0)
    finally:
        progress.close()

    ran_now = {r["case_id"] for r in outcome.ran}
    outcome.failures = [(c, records[c.case_id], c.case_id in ran_now) for c in outcome.cases
                        if c.case_id in records and records[c.case_id]["status"] != "converged"]
    results = StudyResults(study, outcome.cases, records, store.study_dir, git=git)
    outcome.uncommitted = provenance.uncommitted(git)
    outcome.written = write_tables(results, list(study.outputs))
    if report is not None:
        try:
            outcome.written += [Path(p) for p in (report(results) or [])]
        except StudyError as err:   # bad input the report found (a missing or unreadable file): one line
            outcome.warnings.append(f"report {study.report} failed: {err}; records are intact")
            outcome.report_failed = True
        except Exception:   # a bug in report code: the records are safe, say so
            traceback.print_exc()
            outcome.warnings.append(f"report {study.report} failed (traceback above); records are intact")
            outcome.report_failed = True
    outcome.wall_time_s = time.perf_counter() - clock
    print("\n".join(summary(outcome)), file=out)
    return outcome
