"""Command line: ``ancf run SCENE.toml [--set KEY=VALUE ...] [--json] [--progress]
[--checkpoints DIR] [--resume DIR] [--recommended KEY[@5]]`` and ``ancf keys``.

``--recommended KEY`` applies a pick of results/recommendations.md (its settings,
studies/reports/settings.py) before the ``--set`` items and says which on stderr.

Exit status (:data:`scene.cli.EXIT_STATUS`): 0 converged, 1 ran but did not
converge or was inadmissible (the result says why), 2 bad input (one line on
stderr naming the key; nothing is written), 130 / 143 stopped by SIGINT /
SIGTERM after a step (one line on stderr: where, the checkpoint, how to
resume; the partial result is written as usual, docs/ancf.md "Long runs").  With ``output.directory`` set,
the result goes to ``DIRECTORY/NAME.json`` (NAME = ``scene.name``, by default
the scene file's name) and, with ``output.vtk``, the deformed beam to
``DIRECTORY/NAME.pvd`` and ``DIRECTORY/NAME_NNNN.vtu``; nothing else is written.
"""
from __future__ import annotations

import csv
import sys
import tempfile
from pathlib import Path

from scene import SceneError, describe_keys, load_scene
from scene import interruption
from scene.cli import (EXIT_STATUS, ArgumentParser, UsageError, add_scene_arguments, checkpoint_folder, stopped,
                       wants_progress)
from scene.files import json_text, write_json_atomic
from scene.provenance import REPOSITORY


def _parser():
    parser = ArgumentParser(prog="ancf", description="ANCF beam solver (see README.md)", epilog=EXIT_STATUS)
    sub = parser.add_subparsers(dest="command", required=True, parser_class=ArgumentParser)
    run = sub.add_parser("run", help="run a scene file", epilog=EXIT_STATUS,
                         description="Solve a scene; print a summary (or --json), and with output.directory "
                                     "write NAME.json there (and NAME.pvd + NAME_NNNN.vtu with output.vtk).")
    add_scene_arguments(run)
    run.add_argument("--recommended", metavar="KEY[@5]",
                     help="apply the settings of the study's cheapest ANCF configuration within 1 %% (@5: 5 %%) "
                          "for quantity KEY of results/recommendations.md before the --set items, and print them")
    sub.add_parser("keys", help="list every key an ANCF scene may set: type, default, unit, meaning")
    return parser


def output_directory(scene) -> Path | None:
    """The scene's output folder, checked to be writable before anything runs (by
    creating and removing a temporary file in it or in its nearest existing parent)."""
    folder = scene["output"]["directory"]
    if not folder:
        return None
    path = Path(folder)
    if path.exists() and not path.is_dir():
        raise SceneError("output.directory", f"{folder} exists and is not a folder")
    parent = path
    while not parent.exists():
        parent = parent.parent
    try:
        with tempfile.TemporaryFile(dir=parent):
            pass
    except OSError:
        raise SceneError("output.directory", f"{folder} is not writable") from None
    return path


RECOMMENDATIONS = REPOSITORY / "results" / "recommendations.csv"


def recommended(choice: str, table: Path = RECOMMENDATIONS) -> tuple[list[str], str]:
    """(the ``KEY=VALUE`` items, what they are) of ``--recommended KEY[@5]``: the settings of the
    cheapest ANCF configuration within 1 % (5 %) of the quantity KEY, as the recommendations
    report wrote them (studies/reports/settings.py); SceneError on ``--recommended`` otherwise."""
    name, _, tolerance = choice.partition("@")
    tolerance = tolerance or "1"
    if tolerance not in ("1", "5"):
        raise SceneError("--recommended", f"{choice!r}: the tolerance after @ is 1 or 5 (per cent)")
    try:
        rows = list(csv.DictReader(table.open(newline="")))
    except OSError:
        raise SceneError("--recommended", f"{table} is missing: run `python -m studies recommendations`") from None
    row = next((r for r in rows if r.get("key") == name), None)
    if row is None:
        raise SceneError("--recommended", f"no quantity {name!r}; the keys are in {table.name} (e.g. "
                                          f"{rows[0]['key'] if rows else 'static-tip-table-1-cantilever-nh'})")
    items = (row.get(f"ANCF within {tolerance} %: settings") or "").split()
    if not items:
        hint = "; try @5" if tolerance == "1" else ""
        raise SceneError("--recommended", f"no stored ANCF configuration is within {tolerance} % for {name}{hint}")
    return items, f"{row[f'ANCF within {tolerance} %']}, within {tolerance} % of {row['quantity']} on its study's scene"


def _summary(result) -> str:
    element = result["resolved_scene"]["beam"]["element"]
    lines = [f"{result['scene']}: {result['analysis']}, {element} element, {result['treatment']}, "
             f"{result['layers']} layer(s) x {result['elements']} elements, {result['dofs']} free coordinates"]
    if result["analysis"] == "modal":            # small vibrations: frequencies, no Newton (SPEC 9)
        lines += [f"mode {n + 1}: {m['frequency_hz']:.6g} Hz, {m['class']}" for n, m in enumerate(result["modes"])]
        highest = ", ".join(f"{f:.6g}" for f in result["highest_frequencies_hz"])
        lines.append(f"highest frequencies: {highest} Hz, {result['wall_time_s']:.2f} s")
        return "\n".join(lines)
    if result["converged"]:
        tip = result["tip_displacement"]
        lines.append(f"tip displacement of (L, 0, 0): dx = {tip[0]:.6g} m, dy = {tip[1]:.6g} m, dz = {tip[2]:.3g} m")
    else:
        lines.append(f"NOT CONVERGED: {result['message']}")
    stats = [f"{result['newton_iterations']} Newton iterations"]
    if "load_steps" in result:
        stats.append(f"{result['load_steps']} load steps ({result['rejected_steps']} rejected)")
    if "steps" in result:
        stats.append(f"{result['steps']} time steps ({result['rejected_steps']} rejected)")
    lines.append(", ".join(stats) + f", {result['wall_time_s']:.2f} s")
    return "\n".join(lines)


def main(argv=None) -> int:
    try:
        args = _parser().parse_args(argv)
    except UsageError as err:
        print(f"ancf: error: {err}", file=sys.stderr)
        return 2
    if args.command == "keys":
        print(describe_keys("ancf"))
        return 0
    from .element.backend import BackendError, chosen_backend    # noqa: PLC0415 (light)
    try:
        chosen_backend()
    except BackendError as err:                      # a bad ANCF_KERNELS: name it, exit status 2
        print(f"ancf: error: {err}", file=sys.stderr)
        return 2
    from .model.constraints import ConstraintError  # noqa: PLC0415 (keep `ancf keys` light)
    from .run import check_scene, run_scene          # noqa: PLC0415
    with interruption.catching("ancf"):
        try:
            overrides = list(args.overrides)
            if args.recommended:
                items, what = recommended(args.recommended)
                print(f"ancf: --recommended {args.recommended} ({what}) applies: "
                      + " ".join(f"--set {item}" for item in items), file=sys.stderr)
                overrides = items + overrides                # the user's own --set items win
            scene = load_scene(args.scene, overrides)
            check_scene(scene)
            folder = output_directory(scene)
            result = run_scene(scene, progress=wants_progress(args), checkpoint_dir=checkpoint_folder(args),
                               resume=bool(args.resume))
        except (SceneError, ConstraintError) as err:
            print(f"ancf: error: {err}", file=sys.stderr)
            return 2
        except MemoryError:
            print("ancf: error: out of memory during the run (try fewer beam.elements or quadrature points)",
                  file=sys.stderr)
            return 1
        if folder is not None:
            folder.mkdir(parents=True, exist_ok=True)
            write_json_atomic(folder / f"{scene['scene']['name']}.json", result)
        if result.get("status") == "interrupted":
            return stopped("ancf", result, args, scene)
    print(json_text(result, indent=None, sort_keys=False) if args.json else _summary(result))
    return 0 if result["converged"] else 1


if __name__ == "__main__":
    sys.exit(main())
