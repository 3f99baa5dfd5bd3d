"""Command line: ``reference-fem run`` and ``reference-fem converge``.

    python -m reference_fem run SCENE.toml [--set KEY=VALUE ...] [--json] [--progress]
    python -m reference_fem converge SCENE.toml [--set ...] [--levels N]
                            [--ratio R] [--refine x|yz|xyz] [--output FILE] [--json] [--progress]

``--set`` values are TOML literals (``reference.divisions=[20,2,2]``); a bare
word is a string.  Bad input (an unknown key, a wrong value, a missing or
malformed file, a mesh that does not fit in memory) prints one line
``reference-fem: error: key: message`` on stderr (the style of ``ancf``) and exits with status 2 before
anything is computed or written.  A run whose solve does not converge exits
with status 1 (its result says why).  A progress bar goes to stderr unless
``--json`` is given without ``--progress``.  Under ``mpirun -n N`` only rank
0 prints.
"""
from __future__ import annotations

import sys

from scene import SceneError, describe_keys, load_scene, parse_override
from scene import interruption
from scene.cli import (EXIT_STATUS, ArgumentParser, UsageError, add_scene_arguments, checkpoint_folder, stopped,
                       wants_progress)
from scene.files import json_text

_EXAMPLES = {
    "run": "example: reference-fem run studies/scenes/cantilever.toml --set 'reference.divisions=[24,2,2]' "
           "--set reference.element=q2-dpc1 --set output.vtk=true",
    "converge": "example: reference-fem converge studies/scenes/cantilever.toml "
                "--set 'reference.divisions=[12,2,2]' --levels 3 --refine x",
}


def _parser():
    import argparse
    parser = ArgumentParser(prog="reference-fem", description="dolfinx solid reference (SPEC section 7)",
                            epilog=EXIT_STATUS)
    sub = parser.add_subparsers(dest="command", required=True, parser_class=ArgumentParser)
    for name, text in (("run", "run one scene"), ("converge", "mesh-convergence sequence of a scene")):
        p = sub.add_parser(name, help=text, description=text, epilog=f"{_EXAMPLES[name]}\n\n{EXIT_STATUS}",
                           formatter_class=argparse.RawDescriptionHelpFormatter)
        add_scene_arguments(p, long_runs=name == "run")
        if name == "converge":
            p.add_argument("--levels", type=int, default=3, help="number of meshes (default 3)")
            p.add_argument("--ratio", type=int, default=2, help="refinement ratio per level (default 2)")
            p.add_argument("--refine", default="xyz", choices=("x", "yz", "xyz"),
                           help="directions refined (default all)")
            p.add_argument("--output", help="write the convergence table as JSON here")
    sub.add_parser("keys", help="list every key the solid reads: type, default, unit, meaning")
    return parser


def _summary(result) -> str:
    tip = result["tip_displacement"]
    lines = [f"{result['scene']}: {result['element']} {result['divisions']} "
             f"({result['dofs']} dofs), {result['analysis']}"]
    modal = result["analysis"] == "modal"
    if not result["converged"]:
        lines.append(f"NOT CONVERGED: {result['message']}")
    elif modal:
        lines.append(f"lowest {len(result['modes'])} natural frequencies: " + ", ".join(
            f"{mode['frequency_hz']:.6g} Hz {mode['class']}" for mode in result["modes"]))
    else:
        lines.append(f"tip displacement dx = {tip[0]:.6g} m, dy = {tip[1]:.6g} m, dz = {tip[2]:.3g} m")
    work = (f"eigensolver iterations {result['statistics']['iterations']}" if modal
            else f"Newton iterations {result['newton_iterations']}")
    lines.append(f"{work}, wall time {result['wall_time_s']:.1f} s "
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
    if list(argv if argv is not None else sys.argv[1:])[:1] == ["keys"]:   # no MPI, no dolfinx for a list
        try:
            _parser().parse_args(argv)
        except UsageError as err:
            print(f"reference-fem: error: {err}", file=sys.stderr)
            return 2
        print(describe_keys("reference_fem"))
        return 0
    from mpi4py import MPI
    comm = MPI.COMM_WORLD
    if comm.size > 1:
        _abort_all_ranks_on_error(comm)
    try:
        args = _parser().parse_args(argv)
        overrides = [parse_override(item) for item in args.overrides]
        scene = load_scene(args.scene, overrides)
        progress = wants_progress(args)
        # refuse what the solid cannot run before dolfinx is even imported (run_scene checks again)
        from .output import on_rank0
        from .scene_checks import check_scene
        on_rank0(comm, check_scene, scene)
        if args.command == "run":
            from .run import run_scene
            with interruption.catching("reference-fem"):
                result = run_scene(scene, comm=comm, progress=progress, checkpoint_dir=checkpoint_folder(args),
                                   resume=bool(args.resume))
            if result.get("status") == "interrupted":
                return stopped("reference-fem", result, args, scene, speak=comm.rank == 0)
            text = json_text(result, indent=None, sort_keys=False) if args.json else _summary(result)
            ok = result["converged"]
        else:
            from .convergence import converge, format_table
            if args.levels < 1 or args.ratio < 2:
                raise SceneError("--levels" if args.levels < 1 else "--ratio",
                                 "must be >= 1" if args.levels < 1 else "must be >= 2")
            with interruption.catching("reference-fem"):    # a signal ends the level, and the sequence
                table = converge(scene, levels=args.levels, ratio=args.ratio, refine=args.refine,
                                 comm=comm, output=args.output, progress=progress)
            if interruption.requested():
                if comm.rank == 0:
                    print(json_text(table, indent=None, sort_keys=False) if args.json else format_table(table))
                    done = sum(row["converged"] for row in table["levels"])
                    print(f"reference-fem: interrupted by {interruption.signal_name(interruption.requested())} "
                          f"in level {len(table['levels']) - 1}; {done} level(s) finished"
                          + (f", the table is in {args.output}" if args.output else ""), file=sys.stderr)
                return interruption.exit_status(interruption.requested())
            text = json_text(table, indent=None, sort_keys=False) if args.json else format_table(table)
            ok = all(level["converged"] for level in table["levels"])
    except (SceneError, UsageError) as err:
        if comm.rank == 0:
            print(f"reference-fem: error: {err}", file=sys.stderr)
        return 2
    if comm.rank == 0:
        print(text)
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
