"""What the three command lines (``ancf``, ``reference-fem``, ``ancf-study``) share.

Bad usage is one line and exit status 2, like every other bad input: the
parser raises :class:`UsageError` instead of printing its usage, and each
command prints the line once (under ``mpirun``, on rank 0 only).
"""
from __future__ import annotations

import argparse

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


def add_scene_arguments(parser: argparse.ArgumentParser) -> None:
    """``SCENE``, ``--set``, ``--json`` and ``--progress``: how every solver command takes a scene."""
    parser.add_argument("scene", help="scene file (TOML)")
    parser.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                        help=SET_HELP)
    parser.add_argument("--json", action="store_true",
                        help="print the result as one strict JSON object on stdout (no progress bar "
                             "unless --progress)")
    parser.add_argument("--progress", action="store_true",
                        help="show progress on stderr even with --json")


def wants_progress(args) -> bool:
    """A bar on stderr unless the output is machine-read (``--json``) and not asked for."""
    return bool(getattr(args, "progress", False) or not getattr(args, "json", False))
