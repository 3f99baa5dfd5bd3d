"""What the three command lines (``ancf``, ``reference-fem``, ``ancf-study``) share.

Bad usage is one line and exit status 2, like every other bad input: the
parser raises :class:`UsageError` instead of printing its usage, and each
command prints the line once (under ``mpirun``, on rank 0 only).  So is a
bad environment that a solver refuses when it is imported (``ANCF_KERNELS``:
:func:`refusal`, :func:`refusals`), in every entry point that imports one --
the study runner, the benchmarks, the examples.
"""
from __future__ import annotations

import argparse
import contextlib
import signal
import sys
from pathlib import Path

from scene.files import json_text
from scene.interruption import exit_status, stopped_message

SET_HELP = ("override a scene value by its dotted key; VALUE is a TOML literal, a bare word is a string; "
            "array items by index, and the index one past the end appends an entry "
            "(e.g. --set beam.layers=3 --set 'loads.0.at=[\"L\",0,0]' --set 'loads.0.force=[0,-1,0]'); "
            "repeatable; see the `keys` command for every key")

EXIT_STATUS = ("exit status: 0 converged; 1 ran but did not converge or was inadmissible (the result "
               "says why; quantities of a failed state are null); 2 bad input (one line on stderr "
               "naming the key; nothing computed or written)")


class UsageError(ValueError):
    """The command line itself is wrong; ``str(err)`` is one line."""


class ArgumentParser(argparse.ArgumentParser):
    """argparse with one-line errors raised as :class:`UsageError` (no usage dump, no exit here)."""

    def error(self, message):
        raise UsageError(f"{message} (see {self.prog} --help)")


def add_scene_arguments(parser: argparse.ArgumentParser, long_runs: bool = True) -> None:
    """``SCENE``, ``--set``, ``--json`` and ``--progress``: how every solver command takes a scene;
    with ``long_runs`` also ``--checkpoints DIR`` and ``--resume DIR`` (a run command's)."""
    parser.add_argument("scene", help="scene file (TOML)")
    parser.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                        help=SET_HELP)
    parser.add_argument("--json", action="store_true",
                        help="print the result as one strict JSON object on stdout (no progress bar "
                             "unless --progress)")
    parser.add_argument("--progress", action="store_true",
                        help="show progress on stderr even with --json")
    if not long_runs:
        return
    parser.add_argument("--checkpoints", metavar="DIR",
                        help="write a dynamic run's checkpoints into DIR (default: output.directory)")
    parser.add_argument("--resume", metavar="DIR",
                        help="continue a dynamic run from its checkpoint in DIR (and checkpoint there)")


def checkpoint_folder(args) -> str | None:
    """Where the run's checkpoints go: ``--resume DIR``, else ``--checkpoints DIR``, else None
    (the scene's ``output.directory``)."""
    return getattr(args, "resume", None) or getattr(args, "checkpoints", None)


def stopped(prog: str, result: dict, args, scene: dict, speak: bool = True) -> int:
    """Say how a run a signal stopped ended: one line on stderr (where, its checkpoint, how to
    go on) and, with ``--json``, the partial result on stdout (``speak``: this process prints;
    under MPI rank 0).  Returns the exit status, 128 + the signal (the same on every rank)."""
    signum = int(signal.Signals[result["signal"]])
    if speak:
        checkpoint = (result.get("checkpoints") or {}).get("file")
        folder = checkpoint_folder(args) or scene["output"]["directory"]
        then = (f"checkpoint {checkpoint}; continue with the same command and --resume {folder}" if checkpoint
                else "no checkpoint (a dynamic run with output.directory or --checkpoints DIR keeps one)")
        message = stopped_message(signum, result["interrupted_at"], result["analysis"] == "dynamic")
        print(f"{prog}: {message}; {then}", file=sys.stderr)
        if args.json:
            print(json_text(result, indent=None, sort_keys=False))
    return exit_status(signum)


def wants_progress(args) -> bool:
    """A bar on stderr unless the output is machine-read (``--json``) and not asked for."""
    return bool(getattr(args, "progress", False) or not getattr(args, "json", False))


# This repository's packages: an ImportError subclass defined in one of them is a deliberate refusal.
PACKAGES = ("ancf", "reference_fem", "scene", "studies", "benchmarks")


def refusal(err: BaseException) -> str | None:
    """The one line of an import refused on purpose (bad input), None for any other error.

    ``ancf.element.kernels`` raises ``BackendError`` (``ancf.element.backend``), an ImportError, when it is
    imported with an unknown ``ANCF_KERNELS`` (or ``compiled`` without numba).
    It is recognised here by its class -- an ImportError subclass defined in
    one of this repository's packages -- and not by importing that class:
    importing its module raises the same error again, and the module may
    move.  A missing or broken library (``ModuleNotFoundError``, a plain
    ``ImportError``) is not bad input and keeps its traceback."""
    kind = type(err)
    if not isinstance(err, ImportError) or isinstance(err, ModuleNotFoundError) or kind is ImportError:
        return None
    if kind.__module__.split(".")[0] not in PACKAGES:
        return None
    return " ".join(str(err).split())


@contextlib.contextmanager
def refusals(prog: str | None = None):
    """A refused import inside the block is one line on stderr and exit status 2::

        with refusals():
            from ancf.model import build_model      # ANCF_KERNELS=bogus: one line, not a traceback

    The line starts with ``prog``, by default the name of the program that
    runs (``bench_kernels`` for ``python -m benchmarks.bench_kernels``, even
    when the refusal comes from a module it imports)."""
    try:
        yield
    except ImportError as err:
        line = refusal(err)
        if line is None:
            raise
        print(f"{prog or Path(sys.argv[0]).stem or 'python'}: {line}", file=sys.stderr)
        raise SystemExit(2) from None
