"""Expanding a study into cases, and what identifies a case.

A case is one run: a solver on one fully resolved scene.  Its id is a hash of
the canonical JSON of (resolved scene, solver name, the solver's code hash),
so it changes exactly when the run's inputs change: not when a label is
renamed, an override is spelled differently (``1e6`` or ``1000000``), keys
are reordered, or the studies' own code is edited.  How a case is launched
(``mpi_processes``, a timeout) is not part of the id either: it must not
change the answer.
"""
from __future__ import annotations

import hashlib
import itertools
import json
from dataclasses import dataclass, field

from scene import SceneError, read_toml, resolve_scene
from studies.runner import solvers
from studies.runner.definition import Study, StudyError, Sweep


def canonical_json(value) -> str:
    """One text per value: sorted keys, no whitespace, no NaN (a scene has none)."""
    return json.dumps(value, sort_keys=True, separators=(",", ":"), ensure_ascii=True, allow_nan=False)


def case_id(scene: dict, solver: str, code_hash: str) -> str:
    text = canonical_json({"scene": scene, "solver": solver, "code": code_hash})
    return hashlib.sha256(text.encode()).hexdigest()[:16]


@dataclass(frozen=True)
class Case:
    study: str
    sweep: str
    name: str                 # "sweep/axis=label/...", what --only matches and tables show
    labels: dict = field(hash=False)
    solver: str
    scene: dict = field(hash=False)
    code_hash: str
    case_id: str
    launch: dict = field(hash=False)

    def task(self) -> dict:
        """What a worker process needs to run the case (plain JSON)."""
        solver = solvers.get(self.solver)
        return {"case_id": self.case_id, "name": self.name, "solver": solver.name,
                "run": solver.run, "cli": solver.cli, "scene": self.scene, "code_hash": self.code_hash,
                **self.launch}


def matches(matcher: dict, labels: dict) -> bool:
    return all(labels[axis] in wanted for axis, wanted in matcher.items())


def _sweep_cases(study: Study, sweep: Sweep, code_hash: str) -> list[Case]:
    where = f"study {study.name!r}, sweep {sweep.name!r}"
    try:
        raw = read_toml(sweep.scene)
    except SceneError as err:
        raise StudyError(f"{where}: {err}") from None
    cases = []
    for combo in itertools.product(*(axis.values for axis in sweep.axes)):
        labels = {axis.name: label for axis, (label, _) in zip(sweep.axes, combo)}
        if any(matches(m, labels) for m in sweep.exclude):
            continue
        overrides = list(sweep.overrides)
        for _, keys in combo:
            overrides += keys
        for matcher, keys in sweep.when:
            if matches(matcher, labels):
                overrides += keys
        name = "/".join([sweep.name] + [f"{axis}={label}" for axis, label in labels.items()])
        try:
            scene = resolve_scene(raw, overrides, name=sweep.scene.stem)
        except SceneError as err:
            raise StudyError(f"{where}, case {name}: {err}") from None
        cases.append(Case(study.name, sweep.name, name, labels, sweep.solver, scene, code_hash,
                          case_id(scene, sweep.solver, code_hash), sweep.launch))
    return cases


def expand(study: Study) -> list[Case]:
    """Every case of the study, in declaration order (sweeps, then axes as nested loops)."""
    hashes = {}
    cases = []
    for sweep in study.sweeps:
        if sweep.solver not in hashes:
            try:
                hashes[sweep.solver] = solvers.code_hash(solvers.get(sweep.solver))
            except StudyError as err:
                raise StudyError(f"study {study.name!r}, sweep {sweep.name!r}: {err}") from None
        if sweep.launch["mpi_processes"] and not solvers.get(sweep.solver).cli:
            raise StudyError(f"study {study.name!r}, sweep {sweep.name!r}: solver {sweep.solver!r} has "
                             "no command line to run under mpirun; remove mpi_processes")
        cases += _sweep_cases(study, sweep, hashes[sweep.solver])
    return cases


def select(cases: list[Case], patterns: list[str]) -> list[Case]:
    """The cases whose name matches a glob pattern or whose id starts with one (no patterns: all)."""
    from fnmatch import fnmatchcase
    if not patterns:
        return list(cases)
    return [c for c in cases
            if any(fnmatchcase(c.name, p) or c.case_id.startswith(p) for p in patterns)]
