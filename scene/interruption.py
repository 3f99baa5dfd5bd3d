"""Stopping a long run where it stands: SIGINT and SIGTERM end it after the current step.

A signal is process-wide, so is its record here.  :func:`catching` installs
handlers for SIGINT (Ctrl-C) and SIGTERM (a time limit, ``kill``, the study
runner's timeout) that only note the signal; a solver asks
:func:`requested` after each accepted step (both solvers' time loops, both
statics' load steps) and, when it is set, stops there and returns what it
has, marked interrupted.  A second signal does not wait: it prints one line
and ends the process at once (``os._exit``) with the conventional status
128 + signal number (130 for SIGINT, 143 for SIGTERM), as does the first one
outside a solver's loop (no traceback of a ``KeyboardInterrupt`` raised deep
inside an assembly or a compiled kernel).

docs/ancf.md "Long runs" says what a user sees; :mod:`scene.checkpoint` is
what survives.
"""
from __future__ import annotations

import contextlib
import os
import signal
import sys

SIGNALS = (signal.SIGINT, signal.SIGTERM)

_state = {"requested": None, "listening": False, "installed": False, "prog": "run"}


def exit_status(signum: int) -> int:
    """128 + the signal's number: 130 after SIGINT, 143 after SIGTERM."""
    return 128 + int(signum)


def signal_name(signum: int) -> str:
    return signal.Signals(signum).name


def requested() -> int | None:
    """The number of the signal that asked the run to stop, or None."""
    return _state["requested"]


def request(signum: int = signal.SIGTERM) -> None:
    """Ask the run to stop as a signal would (a test's, or a caller's own time limit)."""
    _state["requested"] = int(signum)


def _handler(signum, frame):
    if _state["requested"] is not None or not _state["listening"]:
        again = "again" if _state["requested"] is not None else "before the first step"
        print(f"{_state['prog']}: {signal_name(signum)} {again}: stopped at once", file=sys.stderr, flush=True)
        os._exit(exit_status(signum))
    _state["requested"] = signum


@contextlib.contextmanager
def catching(prog: str):
    """Note SIGINT and SIGTERM inside the block instead of dying of them (main thread only).

    ``prog`` starts the one line printed when a second signal ends the process."""
    previous = {s: signal.getsignal(s) for s in SIGNALS}
    _state.update(requested=None, listening=False, installed=True, prog=prog)
    for s in SIGNALS:
        signal.signal(s, _handler)
    try:
        yield
    finally:
        _state.update(listening=False, installed=False)
        for s, handler in previous.items():
            signal.signal(s, handler)


def listen() -> None:
    """Called by a solver as its loop starts: from here on a first signal is noted and
    polled (:func:`requested`) instead of ending the process; before it (building the
    model, compiling forms) there is no step to stop after.  The handlers are installed
    again here: PETSc, imported with dolfinx after :func:`catching`, replaces them."""
    if _state["installed"]:
        for s in SIGNALS:            # again: a library imported since (PETSc) may have put its own
            signal.signal(s, _handler)
    _state["listening"] = _state["installed"]


def reset() -> None:
    """Forget a request (a test that interrupts one run and then starts another)."""
    _state["requested"] = None


def stopped_message(signum: int, reached: float, dynamic: bool) -> str:
    """The ``message`` of a run a signal stopped after the step that reached ``reached``
    (a time in dynamics, a load factor in statics); both solvers' words."""
    where = f"t = {reached:.6g} s" if dynamic else f"load factor {reached:.6g}"
    return f"interrupted by {signal_name(signum)} at {where}"


def stopped_keys(signum: int, reached: float) -> dict:
    """The keys that mark a result a signal cut short (docs/ancf.md "Long runs")."""
    return {"status": "interrupted", "interrupted_at": reached, "signal": signal_name(signum)}
