"""One case in its own process: ``python -m studies.runner.worker`` (started by studies.runner.launch).

It reads a task (JSON, see ``Case.task``) on stdin, runs the solver, and
writes one JSON envelope ``{status, reason, result, ...}`` to stdout.  The
solver's own prints are moved to stderr (the case's log), so nothing it says
can corrupt the envelope.  Either the solver function is imported and called
in this process, or, with ``mpi_processes = K``, the solver's command line
runs as ``mpirun -n K python -m CLI run SCENE.toml --json`` and its stdout is
the result.  The process dies with its launcher (PR_SET_PDEATHSIG), so a
killed sweep leaves no orphan solving on.
"""
from __future__ import annotations

import copy
import ctypes
import importlib
import json
import os
import re
import signal
import subprocess
import sys
import tempfile
import time
import traceback
from pathlib import Path

from scene import interruption, provenance
from scene.checkpoint import CheckpointError
from scene.files import finite
from studies.runner import solvers



class CaseFailed(Exception):
    """The solver could not give a result; the text is the one-line reason."""


def _pdeathsig() -> bool:
    """Ask Linux to SIGKILL this process when its parent dies; False where it cannot."""
    try:
        return ctypes.CDLL(None, use_errno=True).prctl(1, signal.SIGKILL) == 0   # PR_SET_PDEATHSIG
    except (OSError, AttributeError):
        return False


def die_with_parent() -> None:
    """Die with the launcher, and now if it already died before we could ask."""
    launcher = os.environ.get("STUDIES_LAUNCHER_PID")
    if _pdeathsig() and launcher and os.getppid() != int(launcher):
        os._exit(1)


# --------------------------------------------------------------------------
# Judging what a solver returned.

def classify(result) -> tuple[str, str, dict | None]:
    """``(status, reason, JSON-ready result)`` of what a solver returned; a run a signal
    stopped (the launcher's at the case's timeout, docs/studies.md "Long cases") is a
    ``timeout``, which the next run of the study retries, from its checkpoint if it left one."""
    if not isinstance(result, dict):
        return "failed", f"the solver returned a {type(result).__name__}, not a dict", None
    nonfinite = []
    try:
        clean = finite(result, nonfinite)
    except TypeError as err:
        raise CaseFailed(f"the result is not JSON: {err}") from None
    converged = clean.get("converged")
    if not isinstance(converged, bool):
        return "failed", "the result has no 'converged': true/false", clean
    if clean.get("status") == "interrupted":
        kept = "its checkpoint is kept" if (clean.get("checkpoints") or {}).get("file") else "no checkpoint"
        return "timeout", one_line(f"{result.get('message') or 'interrupted'} ({kept})"), clean
    message = str(result.get("message") or "").strip()
    if not converged:
        return "not-converged", one_line(message or "the solver did not converge"), clean
    if nonfinite:
        return "failed", "the result claims convergence but holds NaN or inf", clean
    return "converged", one_line(message), clean


def one_line(text: str, limit: int = 300) -> str:
    text = " ".join(str(text).split())
    return text if len(text) <= limit else text[:limit - 3] + "..."


# --------------------------------------------------------------------------
# Running the solver.

def resumes(task: dict) -> bool:
    """Whether the case continues from a checkpoint an earlier run left in its folder."""
    folder = task.get("checkpoint_dir")
    return bool(folder) and any(Path(folder).glob("*.checkpoint.npz"))


def discard_checkpoint(task: dict) -> None:
    for path in Path(task["checkpoint_dir"]).glob("*.checkpoint.npz"):
        path.unlink(missing_ok=True)


def run_in_process(task: dict):
    module, _, function = task["run"].partition(":")
    solve = getattr(importlib.import_module(module), function)
    if not (task.get("long_runs") and task.get("checkpoint_dir")):
        return solve(copy.deepcopy(task["scene"]))
    for path in Path(task["checkpoint_dir"]).glob(".*.tmp"):     # a write killed half-way
        path.unlink(missing_ok=True)
    return solve(copy.deepcopy(task["scene"]), checkpoint_dir=task["checkpoint_dir"], resume=resumes(task))


_BARE_KEY = re.compile(r"^[A-Za-z0-9_-]+$")


def _toml_value(value) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (int, float)):
        return repr(value)
    if isinstance(value, str):
        return json.dumps(value)   # a JSON string is a TOML basic string
    if isinstance(value, list):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    if isinstance(value, dict):
        return "{" + ", ".join(f"{_toml_key(k)} = {_toml_value(v)}"
                               for k, v in value.items() if v is not None) + "}"
    raise TypeError(f"cannot write {type(value).__name__} to TOML")


def _toml_key(key: str) -> str:
    return key if _BARE_KEY.match(key) else json.dumps(key)


def scene_toml(scene: dict) -> str:
    """A resolved scene as a TOML scene file (``None``, i.e. absent optional tables, left out)."""
    lines = [f"{_toml_key(k)} = {_toml_value(v)}" for k, v in scene.items()
             if not isinstance(v, (dict, list)) and v is not None]
    for key, value in scene.items():
        if isinstance(value, dict):
            lines += ["", f"[{_toml_key(key)}]"]
            lines += [f"{_toml_key(k)} = {_toml_value(v)}" for k, v in value.items() if v is not None]
        elif isinstance(value, list) and value and all(isinstance(v, dict) for v in value):
            for item in value:
                lines += ["", f"[[{_toml_key(key)}]]"]
                lines += [f"{_toml_key(k)} = {_toml_value(v)}" for k, v in item.items() if v is not None]
    return "\n".join(lines) + "\n"


def _last_json_object(text: str):
    try:
        return json.loads(text)
    except json.JSONDecodeError:
        pass
    for line in reversed(text.strip().splitlines()):   # tolerate chatter before the result
        if line.startswith("{"):
            try:
                return json.loads(line)
            except json.JSONDecodeError:
                break
    raise CaseFailed("the solver's command line printed no JSON object")


def run_command(task: dict):
    """``mpirun -n K python -m CLI run SCENE --json``; its stdout is the result."""
    with tempfile.TemporaryDirectory(prefix="studies-case-") as folder:
        scene = Path(folder) / f"{task['case_id']}.toml"
        scene.write_text(scene_toml(task["scene"]))
        launcher = [part.replace("{n}", str(task["mpi_processes"])) for part in task["mpirun"]]
        command = launcher + [sys.executable, "-m", task["cli"], "run", str(scene), "--json"]
        if task.get("long_runs") and task.get("checkpoint_dir"):
            command += ["--resume" if resumes(task) else "--checkpoints", task["checkpoint_dir"]]
        try:
            done = subprocess.run(command, capture_output=True, text=True, preexec_fn=_pdeathsig)
        except OSError as err:
            raise CaseFailed(f"cannot start {launcher[0]}: {err.strerror}") from None
    sys.stderr.write(done.stderr)   # the solver's log becomes the case's log
    if done.returncode in (130, 143) and done.stdout.strip():        # stopped by a signal: its partial result
        return _last_json_object(done.stdout)
    last = (done.stderr.strip().splitlines() or [""])[-1]
    if done.returncode == 2 and ": --resume: " in last:               # a checkpoint it cannot continue
        raise CheckpointError(last.split(": --resume: ", 1)[1])
    if done.returncode != 0:
        last = done.stderr.strip().splitlines()[-1:] or [""]
        raise CaseFailed(f"'{' '.join(launcher)} python -m {task['cli']} run' exited with status "
                         f"{done.returncode}: {one_line(last[0])}")
    return _last_json_object(done.stdout)


def _solver(task: dict) -> solvers.Solver:
    """The task's solver as the planner saw it (a solver registered only there, in tests, too)."""
    return solvers.Solver(task["solver"], task["run"], tuple(task["code"]), task.get("cli"))


def code_of_run(solver: solvers.Solver, before: dict, command_line: bool) -> tuple[dict, str]:
    """``(fingerprint of the code the case ran, why it is unusable or '')``.

    In process: the solver's files this process imported; through the command
    line (its ranks are other processes): all of the solver's files.  A file
    whose bytes differ from ``before`` (hashed before the solve) was edited
    while the case ran: its result belongs to neither version."""
    files = solvers.all_sources(solver) if command_line else solvers.loaded_sources(solver)
    code = solvers.fingerprint(files)
    edited = [name for name, sha in code["files"].items() if before["files"].get(name) != sha]
    if edited:
        return code, (f"the {solver.name} code changed while the case ran ({', '.join(edited[:3])}"
                      f"{', ...' if len(edited) > 3 else ''}): rerun the study")
    return code, ""


def run_task(task: dict) -> dict:
    """Run a task here and now; the envelope always comes back, whatever the solver does."""
    started, clock, trace = provenance.now(), time.perf_counter(), None
    solver = _solver(task)
    before = task.get("code_before") or solvers.fingerprint(solvers.all_sources(solver))
    discarded = ""
    try:
        try:
            raw = run_command(task) if task.get("mpi_processes") else run_in_process(task)
        except CheckpointError as err:        # of older code or another scene: start afresh
            discarded = str(err)
            discard_checkpoint(task)
            raw = run_command(task) if task.get("mpi_processes") else run_in_process(task)
        status, reason, result = classify(raw)
    except CaseFailed as err:
        status, reason, result = "failed", str(err), None
    except (Exception, SystemExit) as err:   # a solver bug is a failed case, not a failed sweep
        trace = traceback.format_exc()
        sys.stderr.write(trace)
        status, reason, result = "failed", one_line(f"{type(err).__name__}: {err}"), None
    code, changed = code_of_run(solver, before, bool(task.get("mpi_processes")))
    if changed:                  # retried on the next run, like a crash: not about the inputs
        status, reason, result = "crashed", changed, None
    return {"status": status, "reason": reason, "result": result, "traceback": trace, "code": code,
            **({"checkpoint_discarded": discarded} if discarded else {}),
            "started": started, "finished": provenance.now(),
            "wall_time_s": time.perf_counter() - clock,
            "versions": provenance.library_versions(), "machine": provenance.machine()}


def main() -> None:
    die_with_parent()
    task = json.load(sys.stdin)
    sys.stdout.flush()
    envelope_out = os.fdopen(os.dup(1), "w")
    os.dup2(2, 1)   # from here on, print() goes to the log
    with interruption.catching("case"):   # the launcher's SIGTERM at the timeout: stop after a step
        envelope = run_task(task)
    envelope_out.write(json.dumps(envelope, allow_nan=False))
    envelope_out.flush()


if __name__ == "__main__":
    main()
