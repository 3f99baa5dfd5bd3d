"""The solvers a study case may name, and the code that identifies a result of each.

A solver is known by name (``solver = "ancf"`` in a study file).  The registry
holds, for each name, only strings: which function runs a resolved scene in
process (``"module:function"``, imported lazily in the case's own process so
the runner never imports dolfinx), which packages hold the solver's code,
which module has a command line ``python -m CLI run SCENE --json`` for cases
that run under ``mpirun``, and optionally a cheap ``check`` of a resolved
scene that the planner calls, so that a combination the solver refuses is
bad input before anything runs.

*The code a result depends on* is the set of the solver's source files that
its process actually imported for that case, recorded by the worker with a
hash of each file's code (:func:`loaded_sources`, :func:`fingerprint`): its
syntax tree without docstrings and comments (:func:`scene.code.source_hash`),
so a docstring or a comment reruns nothing, while a changed constant,
default or statement reruns what loaded it.  Records written before that
rule hold byte hashes (no ``scheme`` in their fingerprint) and are judged by
them.  A stored result stays valid while those files are unchanged (:func:`changed_files`):
editing a module the case never loaded (the other integrator, the VTK
writer of a run without VTK, the command line's printing, a benchmark, the
other solver) reruns nothing, editing one it loaded reruns it.  A case run
through the command line under ``mpirun`` records every source file of the
solver's packages, since its ranks' imports are not visible here.

Register another solver with :func:`register` (tests register nothing: the
built-in ``fake`` solver sleeps, fails and crashes on demand).
"""
from __future__ import annotations

import hashlib
import importlib.util
import sys
from dataclasses import dataclass
from pathlib import Path

from scene.code import HASH_SCHEME, byte_hash, source_hash
from studies.runner.definition import StudyError


@dataclass(frozen=True)
class Solver:
    name: str
    run: str                # "module:function"; function(scene: dict) -> dict
    code: tuple[str, ...]   # packages or modules whose *.py sources can decide its results
    cli: str | None = None  # `python -m CLI run SCENE --json` prints one JSON object
    check: str | None = None  # "module:function"; function(scene) raises SceneError if the solver refuses it
    long_runs: bool = False   # run(scene, checkpoint_dir=DIR, resume=bool), and its CLI's --checkpoints/--resume


SOLVERS: dict[str, Solver] = {}


def register(name: str, run: str, code: tuple[str, ...] | str, cli: str | None = None,
             check: str | None = None, long_runs: bool = False) -> Solver:
    """Add (or replace) a solver; ``code`` names the packages whose sources identify its results."""
    for spec in filter(None, (run, check)):
        module, sep, function = spec.partition(":")
        if not (module and sep and function):
            raise ValueError(f"solver {name!r}: {spec!r} must look like 'module:function'")
    solver = Solver(name, run, (code,) if isinstance(code, str) else tuple(code), cli, check, long_runs)
    SOLVERS[name] = solver
    return solver


register("ancf", "ancf.run:run_scene", "ancf", cli="ancf", check="ancf.run:check_scene", long_runs=True)
register("reference_fem", "reference_fem.run:run_scene", "reference_fem", cli="reference_fem",
         check="reference_fem.scene_checks:check_scene", long_runs=True)
# Exercises the machinery (the tests); see studies/runner/fake_solver.py.
register("fake", "studies.runner.fake_solver:run_scene", "studies.runner.fake_solver",
         cli="studies.runner.fake_solver")


def get(name: str) -> Solver:
    try:
        return SOLVERS[name]
    except KeyError:
        raise StudyError(f"unknown solver {name!r}; allowed: {', '.join(sorted(SOLVERS))}") from None


def _roots(module: str) -> tuple[list[Path], bool]:
    """``(locations, is_package)`` of a module or package, without importing it."""
    try:
        spec = importlib.util.find_spec(module)
    except (ImportError, ValueError):
        spec = None
    if spec is None or (spec.origin is None and not spec.submodule_search_locations):
        raise StudyError(f"cannot find the code of {module!r} (needed for the case records)")
    if spec.submodule_search_locations:
        return [Path(p).resolve() for p in spec.submodule_search_locations], True
    return [Path(spec.origin).resolve()], False


def source_files(module: str) -> list[tuple[str, Path]]:
    """``(name, path)`` of every ``*.py`` file of a module or package (names like ``ancf/model/beam.py``)."""
    locations, package = _roots(module)
    if not package:
        return [(f"{module.replace('.', '/')}.py", locations[0])]
    prefix = module.replace(".", "/")
    return sorted((f"{prefix}/{p.relative_to(root).as_posix()}", p)
                  for root in locations for p in root.rglob("*.py"))


def all_sources(solver: Solver) -> dict[str, Path]:
    return {name: path for module in solver.code for name, path in source_files(module)}


def loaded_sources(solver: Solver) -> dict[str, Path]:
    """The solver's source files that this process has imported (``sys.modules``)."""
    known = {path: name for name, path in all_sources(solver).items()}
    loaded = {}
    for module in list(sys.modules.values()):
        origin = getattr(module, "__file__", None)
        if origin and (path := Path(origin).resolve()) in known:
            loaded[known[path]] = path
    return dict(sorted(loaded.items()))


def file_hash(path: Path, scheme: str | None = HASH_SCHEME) -> str | None:
    """The hash of a source file under ``scheme`` (:data:`scene.code.HASH_SCHEME`; None: its bytes)."""
    return source_hash(path) if scheme == HASH_SCHEME else byte_hash(path)


def fingerprint(files: dict[str, Path]) -> dict:
    """``{"files": {name: hash}, "hash": ..., "scheme": ...}``: what a record stores of the code it ran."""
    hashes = {name: file_hash(path) for name, path in sorted(files.items())}
    digest = hashlib.sha256("".join(f"{n}\0{h}\n" for n, h in hashes.items()).encode()).hexdigest()[:16]
    return {"files": hashes, "hash": digest, "scheme": HASH_SCHEME}


def changed_files(solver: Solver, code: dict, cache: dict | None = None) -> list[str]:
    """The files of a stored fingerprint that differ now (or are gone); [] if the code is the same.

    ``cache`` spares finding the solver's sources and rehashing a file for every record of a plan."""
    cache = {} if cache is None else cache
    if solver.name not in cache:
        cache[solver.name] = {"paths": all_sources(solver), "hashes": {}}
    paths, hashes = cache[solver.name]["paths"], cache[solver.name]["hashes"]
    scheme = code.get("scheme")
    changed = []
    for name, stored in (code.get("files") or {}).items():
        if (name, scheme) not in hashes:
            hashes[name, scheme] = file_hash(paths[name], scheme) if name in paths else None
        if hashes[name, scheme] is None or hashes[name, scheme] != stored:
            changed.append(name)
    return changed
