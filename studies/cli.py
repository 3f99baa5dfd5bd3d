"""``python -m studies NAME`` (or ``ancf-study NAME``): run a verification study.

Exit status: 0 every case has a value, 1 some case has none (recorded and
listed) or the report failed, 2 bad input (one line on stderr, nothing
written: a bad study, option or scene, a bad ``ANCF_KERNELS``, uncommitted
code where the repository's results would be written), 130 interrupted, 143 terminated by SIGTERM (finished cases are kept in both).
"""
from __future__ import annotations

import argparse
import os
import signal
import sys
from pathlib import Path

from scene import SceneError
from scene.cli import ArgumentParser, UsageError, refusal
from studies.runner.definition import DEFINITIONS, StudyError, describe, list_names, load_study, resolve_alias
from studies.runner.plan import expand
from studies.runner.execution import RESULTS, Options, run_study
from studies.runner.verify import DEFAULT_RTOL

PROG = "ancf-study"


def _positive(kind):
    def parse(text):
        value = kind(text)
        if not value > 0:
            raise argparse.ArgumentTypeError(f"must be > 0 (got {text})")
        return value
    parse.__name__ = kind.__name__
    return parse


def _count(text: str) -> int:
    """``--verify``: a positive count, or ``all`` (0)."""
    if text == "all":
        return 0
    try:
        value = int(text)
    except ValueError:
        value = 0
    if value <= 0:
        raise argparse.ArgumentTypeError(f"must be a positive count or 'all' (got {text})")
    return value


def parser() -> argparse.ArgumentParser:
    p = ArgumentParser(prog=PROG, description="Run a verification study: expand it into cases, run those "
                "without a stored result, store each as it finishes, tabulate and report.",
                epilog="Under MPI: mpirun -n N python -m mpi4py.futures -m studies NAME --executor mpi")
    p.add_argument("name", nargs="?", default="main",
                   help="the study (see --list); default: main, the repository's verification")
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
    p.add_argument("--verify", type=_count, metavar="N|all",
                   help="recompute N randomly chosen reused cases (all: every one; narrow with --only), "
                        "compare their quantities with the stored record and report any drift (solver "
                        "diagnostics are shown, never drift); writes nothing")
    p.add_argument("--verify-rtol", type=_positive(float), default=DEFAULT_RTOL, metavar="R",
                   help=f"largest relative difference of a quantity --verify accepts (default {DEFAULT_RTOL:g}: "
                        "what is reproducible across CPUs, docs/studies.md)")
    p.add_argument("--allow-dirty", action="store_true",
                   help="write into the repository's results/ although the code has uncommitted changes; "
                        "every table and figure then says **WRITTEN FROM UNCOMMITTED CHANGES**")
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


class Terminated(BaseException):
    """SIGTERM arrived: stop like Ctrl-C (running cases are killed, finished ones are kept)."""


def _on_sigterm(signum, frame):
    raise Terminated


def main(argv=None) -> int:
    previous = signal.signal(signal.SIGTERM, _on_sigterm)
    try:
        return _main(argv)
    finally:
        signal.signal(signal.SIGTERM, previous)


def _main(argv=None) -> int:
    try:
        args = parser().parse_args(argv)
        if args.list:
            _list(args.definitions)
            return 0
        names = resolve_alias(args.name, args.definitions)
        studies = [load_study(name, args.definitions) for name in names]
        for study in studies:   # every study checked (scenes resolved) before any runs
            expand(study)
        options = Options(jobs=args.jobs, executor=args.executor, force=args.force, dry_run=args.dry_run,
                          only=tuple(args.only), timeout_s=args.timeout, prune=args.prune,
                          report=not args.no_report, results=args.results, verify=args.verify,
                          verify_rtol=args.verify_rtol, allow_dirty=args.allow_dirty)
        status = 0
        for study in studies:
            status = max(status, run_study(study, options).exit_status)
        return status
    except (StudyError, SceneError, UsageError) as err:
        print(f"{PROG}: {' '.join(str(err).split())}", file=sys.stderr)
        return 2
    except ImportError as err:   # a solver imported while planning refused its environment (ANCF_KERNELS)
        line = refusal(err)
        if line is None:
            raise
        print(f"{PROG}: {line}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"{PROG}: interrupted; finished cases are stored, long ones keep their checkpoints, a rerun does the rest",
              file=sys.stderr)
        return 130
    except BrokenPipeError:    # `... --dry-run | head`: the reader left, nothing to say
        sys.stderr.close()
        return 0
    except Terminated:
        print(f"{PROG}: terminated (SIGTERM); finished cases are stored, a rerun does the rest",
              file=sys.stderr)
        return 143


if __name__ == "__main__":
    sys.exit(main())
