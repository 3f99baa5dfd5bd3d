"""Command line: ``reference-fem run`` and ``reference-fem converge``.

    python -m reference_fem run SCENE.toml [--set KEY=VALUE ...] [--json]
    python -m reference_fem converge SCENE.toml [--set ...] [--levels N]
                            [--ratio R] [--refine x|yz|xyz] [--output FILE] [--json]

``--set`` values are TOML literals (``reference.divisions=[20,2,2]``); a bare
word is a string.  Bad input (an unknown key, a wrong value, a missing or
malformed file) prints one line ``reference-fem: key: message`` on stderr and
exits with status 2 before anything is computed or written.  A run whose
solve does not converge exits with status 1 (its result says why).
Under ``mpirun -n N`` only rank 0 prints.
"""
from __future__ import annotations

import argparse
import json
import sys

from scene import SceneError, load_scene, parse_override


class _Parser(argparse.ArgumentParser):
    def error(self, message):          # one line, status 2, like every other bad input
        raise SceneError("usage", message)


def _parser():
    parser = _Parser(prog="reference-fem", description="dolfinx solid reference (SPEC section 7)")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    for name, text in (("run", "run one scene"), ("converge", "mesh-convergence sequence of a scene")):
        p = sub.add_parser(name, help=text)
        p.add_argument("scene", help="scene file (TOML)")
        p.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE")
        p.add_argument("--json", action="store_true", help="print the result as one JSON object")
        if name == "converge":
            p.add_argument("--levels", type=int, default=3, help="number of meshes (default 3)")
            p.add_argument("--ratio", type=int, default=2, help="refinement ratio per level (default 2)")
            p.add_argument("--refine", default="xyz", choices=("x", "yz", "xyz"),
                           help="directions refined (default all)")
            p.add_argument("--output", help="write the convergence table as JSON here")
    return parser


def _summary(result) -> str:
    tip = result["tip_displacement"]
    lines = [f"{result['scene']}: {result['element']} {result['divisions']} "
             f"({result['dofs']} dofs), {result['analysis']}"]
    if result["converged"]:
        lines.append(f"tip displacement dx = {tip[0]:.6g} m, dy = {tip[1]:.6g} m, dz = {tip[2]:.3g} m")
    else:
        lines.append(f"NOT CONVERGED: {result['message']}")
    lines.append(f"Newton iterations {result['newton_iterations']}, wall time {result['wall_time_s']:.1f} s "
                 f"(JIT {result['timings']['jit_s']:.1f} s, solve {result['timings']['solve_s']:.1f} s)")
    return "\n".join(lines)


def _abort_all_ranks_on_error(comm):
    """An unexpected error on one rank would leave the others waiting forever in a
    collective call: print it and abort the whole MPI job."""
    default = sys.excepthook

    def hook(kind, value, tb):
        default(kind, value, tb)
        sys.stderr.flush()
        comm.Abort(1)
    sys.excepthook = hook


def main(argv=None) -> int:
    import logging
    from mpi4py import MPI
    comm = MPI.COMM_WORLD
    logging.getLogger().setLevel(logging.WARNING)   # distutils' compile chatter on the root logger
    if comm.size > 1:
        _abort_all_ranks_on_error(comm)
    try:
        args = _parser().parse_args(argv)
        overrides = [parse_override(item) for item in args.overrides]
        scene = load_scene(args.scene, overrides)
        if args.command == "run":
            from .run import run_scene
            result = run_scene(scene, comm=comm)
            text = json.dumps(result) if args.json else _summary(result)
            ok = result["converged"]
        else:
            from .convergence import converge, format_table
            if args.levels < 1 or args.ratio < 2:
                raise SceneError("--levels" if args.levels < 1 else "--ratio",
                                 "must be >= 1" if args.levels < 1 else "must be >= 2")
            table = converge(scene, levels=args.levels, ratio=args.ratio, refine=args.refine,
                             comm=comm, output=args.output)
            text = json.dumps(table) if args.json else format_table(table)
            ok = all(level["converged"] for level in table["levels"])
    except SceneError as err:
        if comm.rank == 0:
            print(f"reference-fem: {err}", file=sys.stderr)
        return 2
    if comm.rank == 0:
        print(text)
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
