"""``python -m studies NAME`` (or ``ancf-study NAME``): run a verification study.

Exit status: 0 every case has a value, 1 some case has none (recorded and
listed) or the report failed, 2 bad input (one line on stderr, nothing
written), 130 interrupted (finished cases are kept).
"""
from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

from scene import SceneError
from studies.runner.definition import DEFINITIONS, StudyError, describe, list_names, load_study, resolve_alias
from studies.runner.plan import expand
from studies.runner.execution import RESULTS, Options, run_study

PROG = "ancf-study"


class _Parser(argparse.ArgumentParser):
    def error(self, message):   # one line, not usage + message
        raise StudyError(f"{message} (see --help)")


def _positive(kind):
    def parse(text):
        value = kind(text)
        if not value > 0:
            raise argparse.ArgumentTypeError(f"must be > 0 (got {text})")
        return value
    parse.__name__ = kind.__name__
    return parse


def parser() -> argparse.ArgumentParser:
    p = _Parser(prog=PROG, description="Run a verification study: expand it into cases, run those "
                "without a stored result, store each as it finishes, tabulate and report.",
                epilog="Under MPI: mpirun -n N python -m mpi4py.futures -m studies NAME --executor mpi")
    p.add_argument("name", nargs="?", help="the study (see --list); 'main' is the default study")
    p.add_argument("--list", action="store_true", help="list the studies and exit")
    p.add_argument("--jobs", "-j", type=_positive(int), default=os.cpu_count() or 1,
                   help="cases run at once by the local executor (default: the number of cores)")
    p.add_argument("--executor", choices=("local", "mpi"), default="local",
                   help="local: a process per case on this machine; mpi: on the ranks of "
                        "`mpirun ... python -m mpi4py.futures`")
    p.add_argument("--force", action="store_true", help="rerun the selected cases even if stored")
    p.add_argument("--dry-run", action="store_true", help="list the cases and what would run; write nothing")
    p.add_argument("--only", action="append", default=[], metavar="PATTERN",
                   help="run only cases whose name matches this glob (e.g. '*treatment=sri*') or "
                        "whose id starts with it; repeatable")
    p.add_argument("--timeout", type=_positive(float), metavar="SECONDS",
                   help="per-case time limit where the sweep sets no timeout_s")
    p.add_argument("--prune", action="store_true", help="delete stale records (cases no longer in the study)")
    p.add_argument("--no-report", action="store_true", help="do not run the study's report function")
    p.add_argument("--definitions", type=Path, default=DEFINITIONS, metavar="DIR",
                   help=f"where study files are (default: {DEFINITIONS})")
    p.add_argument("--results", type=Path, default=RESULTS, metavar="DIR",
                   help=f"where results go, as DIR/STUDY/ (default: {RESULTS})")
    return p


def _list(definitions: Path) -> None:
    names = list_names(definitions)
    width = max(map(len, names), default=0)
    for name in names:
        print(f"{name:<{width}}  {describe(name, definitions)}")


def main(argv=None) -> int:
    try:
        args = parser().parse_args(argv)
        if args.list:
            _list(args.definitions)
            return 0
        if not args.name:
            allowed = ", ".join(list_names(args.definitions)) or "none"
            raise StudyError(f"name a study to run (or --list); allowed: {allowed}")
        names = resolve_alias(args.name, args.definitions)
        studies = [load_study(name, args.definitions) for name in names]
        for study in studies:   # every study checked (scenes resolved) before any runs
            expand(study)
        options = Options(jobs=args.jobs, executor=args.executor, force=args.force, dry_run=args.dry_run,
                          only=tuple(args.only), timeout_s=args.timeout, prune=args.prune,
                          report=not args.no_report, results=args.results)
        status = 0
        for study in studies:
            status = max(status, run_study(study, options).exit_status)
        return status
    except (StudyError, SceneError) as err:
        print(f"{PROG}: {' '.join(str(err).split())}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"{PROG}: interrupted; finished cases are stored, a rerun does the rest", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
