"""Command line: ``ancf run SCENE.toml [--set KEY=VALUE ...] [--json]``.

Exit status: 0 converged, 1 ran but did not converge, 2 bad input (a one-line
message on stderr naming the key; nothing is written).
"""
from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
from pathlib import Path

from .constraints import ConstraintError
from scene import SceneError, load_scene, schema_keys


class _Parser(argparse.ArgumentParser):
    def error(self, message):            # one line, exit status 2
        self.exit(2, f"{self.prog}: error: {message}\n")


def _parser():
    parser = _Parser(prog="ancf", description="ANCF beam solver (see README.md)")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    run = sub.add_parser("run", help="run a scene file")
    run.add_argument("scene", help="scene TOML file")
    run.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                     help="override a scene value by its dotted key (TOML literal or bare word)")
    run.add_argument("--json", action="store_true", help="print the result as one JSON object")
    sub.add_parser("keys", help="list every key a scene may set")
    return parser


def write_json_atomic(path: Path, data) -> None:
    """Write through a temporary file in the same folder, then rename."""
    with tempfile.NamedTemporaryFile("w", dir=path.parent, prefix=f".{path.name}.",
                                     suffix=".tmp", delete=False) as tmp:
        json.dump(data, tmp, indent=1)
        tmp.flush()
        os.fsync(tmp.fileno())
    os.replace(tmp.name, path)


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


def _summary(result) -> str:
    lines = [f"{result['scene']}: {result['analysis']}, {result['treatment']}, "
             f"{result['layers']} layer(s) x {result['elements']} elements, {result['dofs']} free coordinates"]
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
    args = _parser().parse_args(argv)
    if args.command == "keys":
        print("\n".join(schema_keys()))
        return 0
    from .run import run_scene                       # noqa: PLC0415 (keep `ancf keys` light)
    try:
        scene = load_scene(args.scene, args.set)
        folder = output_directory(scene)
        result = run_scene(scene)
    except (SceneError, ConstraintError) as err:
        print(f"ancf: error: {err}", file=sys.stderr)
        return 2
    if folder is not None:
        folder.mkdir(parents=True, exist_ok=True)
        write_json_atomic(folder / f"{scene['scene']['name']}.json", result)
    print(json.dumps(result) if args.json else _summary(result))
    return 0 if result["converged"] else 1


if __name__ == "__main__":
    sys.exit(main())
