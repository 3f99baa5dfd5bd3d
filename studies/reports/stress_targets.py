"""The stresses study's targets against the solid's cost: ``targets.md``/``.csv``.

For each target of the study (:data:`studies.reports.stress_refinement.TARGETS`: sigma_nn,
sigma_nt and p within 5 % at 0.1 L, sigma_nn and p within 2 % at 0.5 L), with the element's
own stress and with the recovered one (docs/ancf.md "Stresses"), the cheapest ANCF run within
the target by the robust rule (:mod:`studies.reports.robust`: it and every finer run of its
model within it; the error quoted is the model's from there on) beside the cheapest run of the
solid's sequence within it, and the ratio of their wall times.  The errors are those of the
recommendations (:func:`studies.reports.quantities.stress_quantities`, the worse side at the
node 0.5 L), so the two tables agree where their tolerances meet.

This module is the study's report entry: it writes the tables of
:func:`studies.reports.stress_refinement.report` and then its own.
"""
from __future__ import annotations

from pathlib import Path

from studies.reports import robust, stress_refinement
from studies.reports.quantities import STRESS_ROWS, stress_quantities
from studies.reports.recommendations import cheapest
from studies.reports.reporting import Table, provenance

#: (station, quantity) of the targets -> the name of their own and recovered rows in STRESS_ROWS
ROWS = {(names[0].split("_")[0], quantity, recovered): name for name, names, quantity, recovered in STRESS_ROWS
        if "mean" not in name}
NOTES = [
    "The cheapest ANCF run within each target by the robust rule (it and every stored finer run of its model "
    "within the target, docs/studies.md \"Robust picks\"; e_M the model's largest error from that resolution on, "
    "confirmed to the finest one stored) beside the cheapest run of the solid's sequence within it, against the "
    "solid's reference mesh; the wall times as the records measured them on a shared 2-core machine. At the node "
    "0.5 L the worse side counts. \"own\": the element's stress; \"recovered\": the stress recovered from "
    "equilibrium over the section (docs/ancf.md \"Stresses\"), reported by lines of quantity stress-recovered.",
]


def targets_table(found) -> Table:
    """The table of the module docstring from the stress quantities ``found`` (by name)."""
    table = Table(["station", "quantity", "target T (%)", "stress", "ANCF within T", "e_M (%)", "confirmed to (el.)",
                   "ANCF wall (s)", "solid within T", "solid error (%)", "solid wall (s)",
                   "solid wall time over the ANCF run's"],
                  title="Cantilever stresses: the cheapest ANCF run within each target against the cheapest solid run")
    for station, quantity, tolerance in stress_refinement.TARGETS:
        for recovered in (False, True):
            q = found.get(ROWS[station, quantity, recovered])
            if q is None:
                continue
            pick = robust.cheapest_robust(q.points, tolerance)
            solid = cheapest(q.points, tolerance, solid=True)
            ratio = solid.time / pick.point.time if pick is not None and solid is not None else None
            table.add([stress_refinement.STATION_NAMES[station], quantity, 100 * tolerance,
                       "recovered" if recovered else "own",
                       pick.point.label if pick else "none", 100 * pick.error if pick else None,
                       pick.confirmed_to if pick else None, pick.point.time if pick else None,
                       solid.label if solid else "none", 100 * solid.error if solid else None,
                       solid.time if solid else None, ratio])
    return table


def report(results) -> list[Path]:
    """The stresses study's report: :func:`studies.reports.stress_refinement.report` and ``targets.md``."""
    written = stress_refinement.report(results)
    found = {q.name: q for q in stress_quantities(results)}
    if not found:                                     # no converged solid reference stored
        return written
    cases = list({id(p.case): p.case for q in found.values() for p in q.points if p.case is not None}.values())
    return written + targets_table(found).write(results.output_dir / "targets", notes=NOTES,
                                                footer=provenance(results, cases))
