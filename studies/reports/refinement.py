"""Convergence of dynamic runs under refinement, for any dynamic study.

A *model* is a set of runs that differ only in how finely they are resolved
(elements, tolerance); its finest run is the last of them.  Each run is
compared with its model's finest run and with the solid reference, per tip
component, over growing spans 0-t: how far it is from its own limit (ANCF
self-convergence), and how far from the solid.  If the distance to the solid
stops falling while the distance to the finest run does, the model converges
to an answer of its own.

The out-of-plane component is compared as |Z|: every scene is symmetric
about Z = 0, and a beam that leaves the plane by itself does so on a side
set by round-off, so two resolutions of the same motion can have Z of
opposite signs.
"""
from __future__ import annotations

from studies.reports.reporting import Table
from studies.reports.series import Run, difference, from_case

SPANS = (0.2, 0.5, 0.8, 1.0)   # s
COMPONENTS = (("X", 0), ("Y", 1), ("|Z|", 2))


def distance(a: Run, b: Run, key: str, component: int, until: float) -> float | None:
    """max |a - b| of one tip component (|Z| for the third) over 0-``until``
    (:func:`studies.reports.series.difference`); None unless both runs cover the span."""
    d = difference(a, b, key, component, until=until, magnitude=component == 2)
    return None if d is None or d["span"][1] < until - 1e-9 else d["max"]


def planar_distance(a: Run, b: Run, key: str, until: float) -> float | None:
    """The larger of the X and Y :func:`distance` (m)."""
    d = [distance(a, b, key, i, until) for i in (0, 1)]
    return None if None in d else max(d)


UNCERTAINTY_ROW = "the solid reference's own uncertainty (results/reference/budget.md)"


def refinement_table(models, solid: Run | None, key: str, columns, title: str,
                     spans=SPANS, uncertainty: dict | None = None) -> tuple[Table, list]:
    """The table of :func:`distance` for ``models`` = [(label, [cases, coarse to fine])].

    ``columns`` = [(header, scene -> value)]: what tells a model's runs apart
    (elements, rtol).  ``uncertainty`` ({span: m or None}, :func:`studies.reports.budget.uncertainty`):
    the solid reference's error budget, the first row, in the columns to the solid, so that
    each distance is read beside it.  Returns the table and the cases shown (for the provenance)."""
    header = ["model", *(name for name, _ in columns), "component"]
    header += [f"max |d| to the finest, 0-{t:g} s (mm)" for t in spans]
    header += [f"max |d| to the solid, 0-{t:g} s (mm)" for t in spans]
    table = Table(header + ["steps", "Newton it.", "wall (s)"], title=title)
    if uncertainty is not None:
        budget = [uncertainty.get(t) for t in spans]
        table.add([UNCERTAINTY_ROW, *("" for _ in columns), "X, Y", *(None for _ in spans),
                   *(None if b is None else 1e3 * b for b in budget), None, None, None])
    shown = []
    for label, cases in models:
        finest = from_case(cases[-1], "finest")
        for case in cases:
            run = from_case(case, label)
            for name, i in COMPONENTS:
                to_finest = [None if case is cases[-1] else distance(run, finest, key, i, t) for t in spans]
                to_solid = [distance(run, solid, key, i, t) if solid else None for t in spans]
                table.add([label, *(value(case.scene) for _, value in columns), name,
                           *(None if d is None else 1e3 * d for d in to_finest + to_solid),
                           case.result.get("steps"), case.result.get("newton_iterations"), case.wall_time_s])
            shown.append(case)
    return table, shown
