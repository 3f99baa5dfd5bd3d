"""Checking a cache hit: recompute a stored case and compare the numbers (``--verify``).

A stored record is reused on trust: the same solver on the same keys, the
same files of its code.  ``--verify N`` takes N of the reused cases at random
(or all of them, or those chosen with ``--only``), runs them again exactly as
a sweep would, writes nothing, and compares every number of the fresh result
with the stored one.  What cannot be the same twice is left out: wall and
CPU times (keys ``wall_time_s``, ``timings``, anything ending in ``_s``),
provenance and the echo of the scene.

Each number is compared relative to the largest magnitude of its field (the
top-level result key, e.g. ``time_series.tip_displacement``), so a component
that is round-off (a tip Z of 1e-17 m) is judged against the field's scale,
not against itself.  Counts (integers: Newton iterations, steps) must be
equal, and a stored number the code no longer computes is drift; a number
the code computes now that the record lacks (a field added to the solver's
result since) is only noted.  The outcome says how far apart the two results
are, not only whether they pass.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

IGNORED = frozenset({"wall_time_s", "timings", "provenance", "resolved_scene", "message", "log_tail"})


def _ignored(key: str) -> bool:
    return key in IGNORED or key.endswith("_s")


def leaves(value, path=""):
    """``(dotted path, number)`` of every number in a result (bools and strings are not numbers)."""
    if isinstance(value, dict):
        for key, item in value.items():
            if not _ignored(str(key)):
                yield from leaves(item, f"{path}.{key}" if path else str(key))
    elif isinstance(value, list):
        for n, item in enumerate(value):
            yield from leaves(item, f"{path}.{n}")
    elif isinstance(value, (int, float)) and not isinstance(value, bool):
        yield path, value


def _field(path: str) -> str:
    """The field a number belongs to: its path without list indices."""
    return ".".join(part for part in path.split(".") if not part.isdigit())


@dataclass
class Drift:
    """How a fresh result differs from the stored one."""
    compared: int = 0
    largest: float = 0.0              # largest relative difference of a real number
    where: str = ""
    problems: list = field(default_factory=list)   # one line each: counts, shapes, status
    notes: list = field(default_factory=list)      # not drift: numbers the code reports now that the record lacks
    rtol: float = 1e-9

    @property
    def drifted(self) -> bool:
        return bool(self.problems) or self.largest > self.rtol

    def line(self, name: str) -> str:
        head = "DRIFT   " if self.drifted else "verified"
        text = f"{head}  {name}: {self.compared} numbers, largest relative difference {self.largest:.1e}"
        text += f" (at {self.where})" if self.where and self.largest > 0 else ""
        return text + "".join(f"; {p}" for p in self.problems[:3] + self.notes[:1])


def compare(stored: dict | None, fresh: dict | None, rtol: float = 1e-9,
            stored_status: str = "converged", fresh_status: str = "converged") -> Drift:
    drift = Drift(rtol=rtol)
    if stored_status != fresh_status:
        drift.problems.append(f"status {stored_status} stored, {fresh_status} now")
    old, new = dict(leaves(stored or {})), dict(leaves(fresh or {}))
    if old.keys() != new.keys():
        missing, extra = sorted(old.keys() - new.keys()), sorted(new.keys() - old.keys())
        if missing:
            drift.problems.append(f"{len(missing)} stored numbers not computed now (e.g. {missing[0]})")
        if extra:   # a field added to the solver's result since: nothing stored has changed
            drift.notes.append(f"{len(extra)} numbers computed now are not in the record (e.g. {extra[0]})")
    scale: dict[str, float] = {}
    for path, value in old.items():
        scale[_field(path)] = max(scale.get(_field(path), 0.0), abs(float(value)))
    for path in sorted(old.keys() & new.keys()):
        a, b = old[path], new[path]
        drift.compared += 1
        if isinstance(a, int) and isinstance(b, int):
            if a != b:
                drift.problems.append(f"{path}: {a} stored, {b} now")
            continue
        difference = abs(float(a) - float(b))
        if not math.isfinite(difference):
            drift.problems.append(f"{path}: {a} stored, {b} now")
            continue
        relative = difference / (scale[_field(path)] or 1.0)
        if relative > drift.largest:
            drift.largest, drift.where = relative, f"{path}: {a!r} stored, {b!r} now"
    return drift
