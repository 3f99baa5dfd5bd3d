"""Expanding a study into cases, and what identifies a case.

A case is one run: a solver on one fully resolved scene.  Its id is a hash of
the canonical JSON of the solver's name and the part of the resolved scene
that this solver reads for this kind of analysis
(:func:`scene.definition.identity_view`): so it changes exactly when an input
of the run changes, and not when a label is renamed, an override is spelled
differently (``1e6`` or ``1000000``), keys are reordered, a key that only the
other solver reads changes (``reference.*`` for ANCF), or the studies' own
code is edited.  How a case is launched (``mpi_processes``, a timeout) is not
part of the id either: it must not change the answer.

The code is the other half of a result's identity; it is not in the id
because it is known exactly only after the run (the solver's files that the
case's process imported, :mod:`studies.runner.solvers`).  Each record carries
that fingerprint, and a stored record is reused only while those files are
unchanged.
"""
from __future__ import annotations

import hashlib
import importlib
import itertools
import json
from dataclasses import dataclass, field

from scene import SceneError, read_toml, resolve_scene
from scene.definition import identity_view
from studies.runner import solvers
from studies.runner.definition import Study, StudyError, Sweep


def canonical_json(value) -> str:
    """One text per value: sorted keys, no whitespace, no NaN (a scene has none)."""
    return json.dumps(value, sort_keys=True, separators=(",", ":"), ensure_ascii=True, allow_nan=False)


def case_id(scene: dict, solver: str) -> str:
    """The id of ``solver`` run on the resolved ``scene``: what that solver reads of it, hashed."""
    # (A solver the schema does not know, the tests' fake, is taken to read everything.)
    text = canonical_json({"scene": identity_view(scene, solver), "solver": solver})
    return hashlib.sha256(text.encode()).hexdigest()[:16]


@dataclass(frozen=True)
class Case:
    study: str
    sweep: str
    name: str                 # "sweep/axis=label/...", what --only matches and tables show
    labels: dict = field(hash=False)
    solver: str
    scene: dict = field(hash=False)
    case_id: str
    launch: dict = field(hash=False)

    def task(self) -> dict:
        """What a worker process needs to run the case (plain JSON)."""
        solver = solvers.get(self.solver)
        return {"case_id": self.case_id, "name": self.name, "solver": solver.name,
                "run": solver.run, "cli": solver.cli, "code": list(solver.code), "scene": self.scene,
                "long_runs": solver.long_runs, **self.launch}


def matches(matcher: dict, labels: dict) -> bool:
    return all(labels[axis] in wanted for axis, wanted in matcher.items())


def _checker(solver: solvers.Solver):
    """The solver's cheap check of a resolved scene (``check = "module:function"``), or None."""
    if not solver.check:
        return None
    module, _, function = solver.check.partition(":")
    check = getattr(importlib.import_module(module), function, None)
    if not callable(check):
        raise StudyError(f"solver {solver.name!r}: its check {solver.check!r} is not a function")
    return check


def _sweep_cases(study: Study, sweep: Sweep) -> list[Case]:
    where = f"study {study.name!r}, sweep {sweep.name!r}"
    try:
        raw = read_toml(sweep.scene)
    except SceneError as err:
        raise StudyError(f"{where}: {err}") from None
    check = _checker(solvers.get(sweep.solver))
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
            if check is not None:
                check(scene)
        except SceneError as err:
            raise StudyError(f"{where}, case {name}: {err}") from None
        cases.append(Case(study.name, sweep.name, name, labels, sweep.solver, scene,
                          case_id(scene, sweep.solver), sweep.launch))
    return cases


def expand(study: Study) -> list[Case]:
    """Every case of the study, in declaration order (sweeps, then axes as nested loops)."""
    cases = []
    for sweep in study.sweeps:
        try:
            solver = solvers.get(sweep.solver)
        except StudyError as err:
            raise StudyError(f"study {study.name!r}, sweep {sweep.name!r}: {err}") from None
        if sweep.launch["mpi_processes"] and not solver.cli:
            raise StudyError(f"study {study.name!r}, sweep {sweep.name!r}: solver {sweep.solver!r} has "
                             "no command line to run under mpirun; remove mpi_processes")
        cases += _sweep_cases(study, sweep)
    return cases


def select(cases: list[Case], patterns: list[str]) -> list[Case]:
    """The cases whose name matches a glob pattern or whose id starts with one (no patterns: all)."""
    from fnmatch import fnmatchcase
    if not patterns:
        return list(cases)
    return [c for c in cases
            if any(fnmatchcase(c.name, p) or c.case_id.startswith(p) for p in patterns)]
