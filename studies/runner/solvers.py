"""The solvers a study case may name, and the code version that identifies each.

A solver is known by name (``solver = "ancf"`` in a study file).  The registry
holds, for each name, only strings: which function runs a resolved scene in
process (``"module:function"``, imported lazily in the case's own process so
the runner never imports dolfinx), which packages' sources are "the code that
matters" (their hash is part of every case id, so editing the solver reruns
its cases and editing the studies' plotting code does not), and which module
has a command line ``python -m CLI run SCENE --json`` for cases that run
under ``mpirun``.

Register another solver with :func:`register` (tests register nothing: the
built-in ``fake`` solver sleeps, fails and crashes on demand).
"""
from __future__ import annotations

import hashlib
import importlib.util
from dataclasses import dataclass
from pathlib import Path

from studies.runner.definition import StudyError


@dataclass(frozen=True)
class Solver:
    name: str
    run: str                # "module:function"; function(scene: dict) -> dict
    code: tuple[str, ...]   # modules or packages whose *.py sources are hashed
    cli: str | None = None  # `python -m CLI run SCENE --json` prints one JSON object


SOLVERS: dict[str, Solver] = {}


def register(name: str, run: str, code: tuple[str, ...] | str, cli: str | None = None) -> Solver:
    """Add (or replace) a solver; ``code`` names the modules whose sources identify it."""
    module, sep, function = run.partition(":")
    if not (module and sep and function):
        raise ValueError(f"solver {name!r}: run must look like 'module:function' (got {run!r})")
    solver = Solver(name, run, (code,) if isinstance(code, str) else tuple(code), cli)
    SOLVERS[name] = solver
    return solver


register("ancf", "ancf.run:run_scene", "ancf", cli="ancf")
register("reference_fem", "reference_fem.run:run_scene", "reference_fem", cli="reference_fem")
# Exercises the machinery (the tests); see studies/runner/fake_solver.py.
register("fake", "studies.runner.fake_solver:run_scene", "studies.runner.fake_solver", cli="studies.runner.fake_solver")


def get(name: str) -> Solver:
    try:
        return SOLVERS[name]
    except KeyError:
        raise StudyError(f"unknown solver {name!r}; allowed: {', '.join(sorted(SOLVERS))}") from None


def source_files(module: str) -> list[tuple[str, Path]]:
    """``(name, path)`` of every ``*.py`` file of a module or package, without importing it."""
    try:
        spec = importlib.util.find_spec(module)
    except (ImportError, ValueError):
        spec = None
    if spec is None or (spec.origin is None and not spec.submodule_search_locations):
        raise StudyError(f"cannot find the code of {module!r} (needed for the case ids)")
    if spec.submodule_search_locations:          # a package: all of its sources
        files = []
        for location in spec.submodule_search_locations:
            root = Path(location)
            files += [(f"{module}/{p.relative_to(root).as_posix()}", p) for p in root.rglob("*.py")]
        return sorted(files)
    return [(f"{module}.py", Path(spec.origin))]


def code_hash(solver: Solver) -> str:
    """sha256 over the solver's entry point and its source files (names and bytes, sorted)."""
    digest = hashlib.sha256(f"run={solver.run}\n".encode())
    for module in solver.code:
        for name, path in source_files(module):
            content = path.read_bytes()
            digest.update(f"{name}\0{len(content)}\0".encode())
            digest.update(content)
    return digest.hexdigest()[:16]
