"""Launching one case in a fresh process: what an executor's workers call.

``run_case(task)`` is the function both executors submit: a thread of the
local pool, or a worker rank of an ``MPIPoolExecutor``, starts
``python -m studies.runner.worker`` for the case, waits for it (with the case's
timeout), and returns its envelope.  A fresh process per case is what lets
one crashing case (segfault, ``os._exit``, out of memory) fail alone while
the sweep goes on.  The worker runs in a session of its own, so a timeout
kills the whole group, ``mpirun`` and its ranks included.

The worker's environment is scrubbed of the variables that tie a process to
the MPI job of the sweep itself: under ``mpirun ... -m mpi4py.futures`` a
case's own MPI (dolfinx, or a nested ``mpirun -n K``) must start a job of its
own, not join the launcher's.
"""
from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import threading
import time

# Set by mpirun / PMIx for the processes of one job (Open MPI, MPICH).
_JOB_PREFIXES = ("PMIX_", "PMI_", "HYDRA_", "HYDI_", "MPIR_", "OMPI_COMM_", "OMPI_MCA_orte_",
                 "OMPI_MCA_ess", "OMPI_MCA_pmix", "OMPI_FILE_LOCATION", "OMPI_APP_CTX",
                 "OMPI_NUM_APP_CTX", "OMPI_FIRST_RANKS", "OMPI_UNIVERSE_SIZE", "OMPI_COMMAND",
                 "OMPI_ARGV", "OMPI_MCA_initial_wdir", "OMPI_MCA_shmem_RUNTIME_QUERY_hint")

_running: set[subprocess.Popen] = set()
_lock = threading.Lock()


# One BLAS/OpenMP thread per case process unless the user's environment says otherwise:
# a multithreaded BLAS sums in an order that depends on thread timing, so the same case gave
# results differing at round-off from run to run, and a Newton iteration at its noise floor
# then took one iteration more or less (measured: cantilever MR fbar-linear NoL 2, 55 or 56).
# The parallelism of a sweep is its jobs; with one thread each, a rerun is bit-identical.
THREAD_VARIABLES = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")


def clean_environment(environ) -> dict:
    env = {k: v for k, v in environ.items() if not k.startswith(_JOB_PREFIXES)}
    for variable in THREAD_VARIABLES:
        env.setdefault(variable, "1")
    return env


def _signal_name(returncode: int) -> str:
    try:
        return f"killed by {signal.Signals(-returncode).name}"
    except ValueError:
        return f"killed by signal {-returncode}"


# How long a case stopped by SIGTERM (at its timeout, or the sweep's Ctrl-C) may take to finish
# its step and write its checkpoint before it is killed: a step of the largest solid mesh of the
# studies takes seconds (docs/studies.md "Long cases").
TERMINATE_GRACE_S = 60.0


def _kill(process: subprocess.Popen, how=signal.SIGKILL) -> None:
    try:
        os.killpg(process.pid, how)
    except (ProcessLookupError, PermissionError):
        pass


def kill_running(grace_s: float = TERMINATE_GRACE_S) -> None:
    """Stop every case this process launched (on Ctrl-C): SIGTERM, so that a long case stops
    after its step and keeps its checkpoint, then SIGKILL what is still running after
    ``grace_s`` seconds."""
    with _lock:
        running = list(_running)
    for process in running:
        _kill(process, signal.SIGTERM)
    deadline = time.monotonic() + grace_s
    for process in running:
        try:
            process.wait(timeout=max(0.0, deadline - time.monotonic()))
        except subprocess.TimeoutExpired:
            _kill(process)


def run_case(task: dict) -> dict:
    """Run one case in its own process and return its envelope; never raises."""
    env = clean_environment(os.environ)
    env["STUDIES_LAUNCHER_PID"] = str(os.getpid())
    clock = time.perf_counter()

    def envelope(status, reason, log=""):
        return {"status": status, "reason": reason, "result": None, "traceback": None,
                "wall_time_s": time.perf_counter() - clock, "log_tail": log[-2000:]}

    try:
        process = subprocess.Popen([sys.executable, "-m", "studies.runner.worker"], stdin=subprocess.PIPE,
                                   stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                                   env=env, start_new_session=True)
    except OSError as err:
        return envelope("crashed", f"cannot start a worker process: {err.strerror}")
    with _lock:
        _running.add(process)
    try:
        out, log = process.communicate(json.dumps(task), timeout=task.get("timeout_s"))
    except subprocess.TimeoutExpired:
        out, log = _terminate(process)
        stopped = _parsed(out)
        if isinstance(stopped, dict) and stopped.get("status") == "converged":   # it finished meanwhile
            stopped["launch_wall_time_s"] = time.perf_counter() - clock
            return stopped
        if not isinstance(stopped, dict):
            return envelope("timeout", f"no result within {task['timeout_s']:g} s; killed", log)
        stopped.update(status="timeout", log_tail=log[-2000:], launch_wall_time_s=time.perf_counter() - clock,
                       reason=f"no result within {task['timeout_s']:g} s; {stopped['reason']}")
        return stopped
    finally:
        with _lock:
            _running.discard(process)
    result = _parsed(out)
    if result is None:
        how = (_signal_name(process.returncode) if process.returncode < 0
               else f"exited with status {process.returncode}")
        last = log.strip().splitlines()[-1:] or ["no output"]
        return envelope("crashed", f"the case's process {how} ({last[0].strip()[:200]})", log)
    result["log_tail"] = log[-2000:] if result.get("status") != "converged" else ""
    result["launch_wall_time_s"] = time.perf_counter() - clock
    return result


def _terminate(process: subprocess.Popen, grace_s: float = TERMINATE_GRACE_S) -> tuple[str, str]:
    """SIGTERM the case's process group (a long case stops after its step, writes its
    checkpoint and its envelope), SIGKILL after ``grace_s``; what it printed."""
    _kill(process, signal.SIGTERM)
    try:
        return process.communicate(timeout=grace_s)
    except subprocess.TimeoutExpired:
        _kill(process)
        return process.communicate()


def _parsed(out: str) -> dict | None:
    try:
        return json.loads(out)
    except json.JSONDecodeError:
        return None
