"""What a study's report function gets: the finished cases, converged ones apart.

``StudyResults`` is built from the study's plan and its records.  It hands
out values only through :class:`CaseResult`, which exists only for cases
whose solve converged; every other case is a :class:`Failure`, which has a
status and a reason but deliberately no ``result``, so a non-converged
number cannot end up in a table by accident.  Records of cases that are no
longer in the study (stale) are not part of it at all, and cases that have
not run yet (``--only``) are listed by ``missing()``.

Cases are selected by sweep and by axis labels, in declaration order::

    for material in results.labels("ancf", "material"):
        case = results.one("ancf", material=material, treatment="sri", layers=3)
        if case is not None:
            x, y, _ = case.result["tip_displacement"]
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from studies.runner.definition import Study, value_label
from studies.runner.plan import Case


def cost_time(result: dict) -> float | None:
    """What a run costs in time, the one rule of every cost table and Pareto front: its wall
    time without the one-off compilation of the solid's forms (``timings.jit_s``).  That term
    is 1-2 s for a form this machine has not compiled yet and a hundredth of it from dolfinx's
    cache, so it falls on whichever case of a sweep ran first: on the cantilever the graded
    [12,1,1] runs showed 1.8 s against 0.3 s for the uniform ones of the same size.  The ANCF
    solver has no such term (its numba kernels are loaded from their cache, compiled once per
    machine), so its time is the wall time."""
    wall = result.get("wall_time_s")
    if wall is None:
        return None
    return wall - ((result.get("timings") or {}).get("jit_s") or 0.0)


@dataclass(frozen=True)
class _Entry:
    name: str            # "sweep/axis=label/..."
    sweep: str
    labels: dict = field(hash=False)
    case_id: str = ""
    solver: str = ""
    scene: dict = field(default=None, hash=False)
    provenance: dict = field(default=None, hash=False)

    def label(self, axis: str) -> str:
        return self.labels[axis]


@dataclass(frozen=True)
class CaseResult(_Entry):
    """A converged case: ``result`` is the solver's dict (``tip_displacement``, ``dofs``, ...)."""
    result: dict = field(default=None, hash=False)

    @property
    def wall_time_s(self) -> float:
        return self.result.get("wall_time_s", self.provenance.get("wall_time_s"))

    @property
    def cost_time_s(self) -> float:
        """The wall time a cost table charges (:func:`cost_time`)."""
        return cost_time(self.result) if "wall_time_s" in self.result else self.wall_time_s

    def value(self, key: str):
        """A result entry by dotted key, list items by index: ``value("tip_displacement.1")``."""
        node = self.result
        for part in key.split("."):
            node = node[int(part)] if isinstance(node, list) else node[part]
        return node


@dataclass(frozen=True)
class Failure(_Entry):
    """A case without a value: status ``not-converged``, ``failed``, ``crashed`` or ``timeout``."""
    status: str = ""
    reason: str = ""
    diagnostics: dict | None = field(default=None, hash=False)   # the solver's dict, if any: not a value


class StudyResults:
    """The finished cases of one study, for its report function."""

    def __init__(self, study: Study, cases: list[Case], records: dict[str, dict], output_dir: Path,
                 git: dict | None = None):
        self.study = study
        # The git state of the code that writes the tables now ({"commit", "dirty", "modified"}; None when
        # only reading): a dirty one is stamped on everything written (studies.reports.reporting).
        self.git = git
        self.name = study.name
        self.description = study.description
        self.output_dir = Path(output_dir)   # where the report writes its tables and figures
        self._axes = {s.name: {a.name: list(a.labels) for a in s.axes} for s in study.sweeps}
        self._converged, self._failures, self._missing = [], [], []
        for case in cases:
            record = records.get(case.case_id)
            common = dict(name=case.name, sweep=case.sweep, labels=dict(case.labels),
                          case_id=case.case_id, solver=case.solver, scene=case.scene)
            if record is None:
                self._missing.append(_Entry(**common))
            elif record["status"] == "converged":
                self._converged.append(CaseResult(**common, provenance=record["provenance"],
                                                  result=record["result"]))
            else:
                self._failures.append(Failure(**common, provenance=record["provenance"],
                                              status=record["status"], reason=record["reason"],
                                              diagnostics=record.get("result")))

    @property
    def sweeps(self) -> list[str]:
        return list(self._axes)

    def axes(self, sweep: str) -> dict[str, list[str]]:
        """``{axis: [labels in declaration order]}`` of a sweep."""
        return {axis: list(labels) for axis, labels in self._axes[sweep].items()}

    def labels(self, sweep: str, axis: str) -> list[str]:
        return list(self._axes[sweep][axis])

    def _select(self, entries, sweep, where):
        if sweep is not None and sweep not in self._axes:
            raise KeyError(f"no sweep {sweep!r}; the study has {', '.join(self._axes)}")
        wanted = {axis: value_label(value) for axis, value in where.items()}
        return [e for e in entries if (sweep is None or e.sweep == sweep)
                and all(e.labels.get(axis) == label for axis, label in wanted.items())]

    def converged(self, sweep: str | None = None, **where) -> list[CaseResult]:
        """The converged cases of ``sweep`` (all sweeps if None) whose labels match ``where``."""
        return self._select(self._converged, sweep, where)

    def one(self, sweep: str | None = None, **where) -> CaseResult | None:
        """The one converged case matching; None if it failed or has not run; error if several."""
        found = self.converged(sweep, **where)
        if len(found) > 1:
            raise LookupError(f"{len(found)} cases match {where}: {', '.join(c.name for c in found)}")
        return found[0] if found else None

    def failures(self, sweep: str | None = None, **where) -> list[Failure]:
        """Cases that ran and gave no value, each with its status and reason."""
        return self._select(self._failures, sweep, where)

    def missing(self, sweep: str | None = None, **where) -> list[str]:
        """Names of cases of the study with no record yet."""
        return [e.name for e in self._select(self._missing, sweep, where)]
