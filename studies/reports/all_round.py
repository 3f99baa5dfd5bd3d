"""All-round picks: one configuration for every quantity of a class, with its worst error.

A user rarely wants one quantity.  For each class of the recommendation table
(in-plane statics, out of the plane, stresses -- the element's own, and the
recovered ones --, frequencies, dynamics) this
module names the ANCF model -- element, treatment, layers and ties,
:func:`studies.reports.models.describe` -- that is within a tolerance on
*every* quantity of the class by the robust rule (:mod:`studies.reports.robust`),
each quantity at the cheapest of that model's runs that holds it (its
resolution, and in dynamics its step control, may differ from quantity to
quantity: the scenes differ), and the cheapest such model by the summed wall
time of those runs.  Where no model holds the tolerance everywhere, the model
of the smallest worst-case error is named instead, with that error:

    worst(M) = max over the class's quantities q of  min over M's runs P of q that have a finer run of  e_M(P),

so only models measured at two resolutions on every quantity of the class
take part.  The all-round row's settings, for ``--recommended``, are those of
its run on the quantity that needs the most elements.
"""
from __future__ import annotations

from dataclasses import dataclass

from studies.reports import models, robust

#: the classes, in the table's order: (name, a test on the quantity's name)
CLASSES = (
    ("in-plane statics", lambda name: name.startswith("static tip")),
    ("out of the plane", lambda name: name.startswith(("tip twist", "lateral tip deflection"))),
    ("stresses", lambda name: name.startswith(("bending stress", "pressure", "shear stress", "section resultants"))
     and ", recovered" not in name),
    # the same with the recovered stress (docs/ancf.md "Stresses") in place of the element's own
    ("stresses, recovered", lambda name: (", recovered" in name) or name.startswith("section resultants")),
    ("frequencies", lambda name: name.startswith("first ")),
    ("dynamics", lambda name: " over 0-" in name or name.startswith("J at A")),
)


@dataclass(frozen=True)
class AllRound:
    """A class's all-round model at one tolerance."""

    name: str                   # the class
    tolerance: float
    model: str                  # models.describe of its runs ("" where no model is measured on every quantity)
    holds: bool                 # within the tolerance on every quantity (else: the smallest worst case)
    worst: float | None         # the largest e_M over the class's quantities
    worst_quantity: str
    picks: tuple                # (quantity name, robust.Pick) per quantity
    time: float | None          # summed wall time of the picks

    @property
    def title(self) -> str:
        """The row's name in the tables (its ``key`` for ``--recommended``, its held-out verdict's)."""
        return f"all-round: {self.name}"

    @property
    def demanding(self):
        """The pick with the most elements: its settings are the row's."""
        return max((p for _, p in self.picks), key=lambda p: (p.point.elements, p.point.time), default=None)


def structure(point) -> str:
    return models.describe(point.case) if point.case is not None else point.model


def _best(points, tolerance: float | None) -> robust.Pick | None:
    """The cheapest pick within ``tolerance``, or (None) the run of the smallest e_M that has a finer one."""
    if tolerance is not None:
        return robust.cheapest_robust(points, tolerance)
    timed = [p for p in points if not p.solid and p.time is not None and robust.finer_runs(p, points)]
    best = min(timed, key=lambda p: (robust.model_error(p, points), p.time), default=None)
    return None if best is None else robust.pick_of(best, points)


def _rows(quantities, model: str, tolerance: float | None):
    picks = []
    for q in quantities:
        pick = _best([p for p in q.points if not p.solid and structure(p) == model], tolerance)
        if pick is None:
            return None
        picks.append((q.name, pick))
    return picks


def all_round(name: str, quantities, tolerance: float) -> AllRound:
    """The all-round model of one class at ``tolerance`` (module docstring)."""
    candidates = sorted({structure(p) for q in quantities for p in q.points if not p.solid})
    holding = [(m, picks) for m in candidates if (picks := _rows(quantities, m, tolerance))]
    holds = bool(holding)
    if not holds:
        holding = [(m, picks) for m in candidates if (picks := _rows(quantities, m, None))]
    if not holding:
        return AllRound(name, tolerance, "", False, None, "", (), None)

    def total(entry):
        return sum(p.point.time for _, p in entry[1])

    def worst(entry):
        return max(p.error for _, p in entry[1])
    model, picks = min(holding, key=(lambda e: (total(e), worst(e))) if holds else (lambda e: (worst(e), total(e))))
    quantity, pick = max(picks, key=lambda qp: qp[1].error)
    return AllRound(name, tolerance, model, holds, pick.error, quantity, tuple(picks), sum(p.point.time for _, p in picks))


def by_class(rows) -> dict[str, dict[float, AllRound]]:
    """:func:`every_class`'s rows as {class: {tolerance: row}}, in their order."""
    out = {}
    for row in rows:
        out.setdefault(row.name, {})[row.tolerance] = row
    return out


def every_class(found, tolerances=robust.TOLERANCES) -> list[AllRound]:
    """The all-round rows of every class that has quantities, per tolerance, in :data:`CLASSES` order."""
    out = []
    for name, belongs in CLASSES:
        mine = [q for q in found if belongs(q.name)]
        if mine:
            out += [all_round(name, mine, t) for t in tolerances]
    return out
