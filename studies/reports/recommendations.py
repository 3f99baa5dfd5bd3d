"""Report of the ``recommendations`` study: which model, for which quantity, at what cost.

The study's answer in one table.  For every quantity of
:mod:`studies.reports.quantities` (its owner's error measure, divided by its
scale) and for a tolerance of 1 % and of 5 % of that scale, the cheapest
stored ANCF configuration within it -- the one with the shortest wall time
among those within it by the robust rule of :mod:`studies.reports.robust`
(its model stays within the tolerance at every finer stored resolution) --
with its model's error from its resolution on, wall time and DOFs, and the
cheapest solid run within it; ``none`` where no stored run reaches it.  The
runs the rule removes (cheaper, within the tolerance by their own error) are
listed with the reason.  Nothing is rerun: the study has no cases of its own and reads the
records of the studies that own the quantities, so it runs after them (last
in ``main``).

Where no ANCF configuration is within 5 %, the gap is named: the closest
run, and whether its model's error falls as its elements are refined (the
next sweep adds more elements of that model to the owning study) or does not
(the model does not reach the tolerance; another model would have to).

``results/recommendations.md``/``.csv`` (one row per quantity) and
``results/recommendations.png`` (error against wall time, a panel per
quantity, the two tolerances drawn).  The README's summary quotes the table.
"""
from __future__ import annotations

import math

from studies.reports import all_round, held_out, models, plots, robust
from studies.reports.settings import command_line, key, settings
from studies.reports.quantities import Point, Quantity, every_quantity
from scene.files import write_text_atomic
from studies.reports.reporting import Table, number, other_study, provenance, stamp

TOLERANCES = robust.TOLERANCES   # fractions of the quantity's scale
ONLY_REFERENCE = "(the reference is the only solid run)"


def cheapest(points, tolerance: float, solid: bool) -> Point | None:
    """The run of the shortest wall time within ``tolerance`` (None if there is none): for ANCF by
    the robust rule (:func:`studies.reports.robust.cheapest_robust`), for the solid by its error."""
    if not solid:
        pick = robust.cheapest_robust(points, tolerance)
        return pick.point if pick else None
    within = [p for p in points if p.solid and p.time is not None and p.error <= tolerance]
    return min(within, key=lambda p: (p.time, p.error), default=None)


def closest(points, solid: bool = False) -> Point | None:
    return min((p for p in points if p.solid == solid), key=lambda p: p.error, default=None)


def gap(quantity: Quantity) -> str | None:
    """What is missing where no ANCF run is within the largest tolerance, from the records."""
    if cheapest(quantity.points, TOLERANCES[-1], solid=False) is not None:
        return None
    best = closest(quantity.points)
    if best is None:
        return f"no ANCF run measures it: study `{quantity.owner}` would have to add one"
    runs = sorted((p for p in quantity.points if not p.solid and p.model == best.model), key=lambda p: p.elements)
    said = f"closest: {best.label} at {100 * best.error:.3g} %"
    if len(runs) < 2 or runs[0].elements == runs[-1].elements:
        return (f"{said}, the only resolution of its model stored: study `{quantity.owner}` would add it with "
                "more elements, to see whether it converges there")
    coarse, fine = runs[0], runs[-1]
    if fine.error < coarse.error and fine is best:
        return (f"{said}; its error falls under refinement ({100 * coarse.error:.3g} % at {coarse.elements} el. to "
                f"{100 * fine.error:.3g} % at {fine.elements}): study `{quantity.owner}` would add it with more "
                "elements")
    return (f"{said}; refining its model does not approach the tolerance ({100 * coarse.error:.3g} % at "
            f"{coarse.elements} el., {100 * fine.error:.3g} % at {fine.elements}): the model does not reach it, "
            f"another model would have to (study `{quantity.owner}`)")


def _cells(point: Point | None, with_dofs: bool, alone: bool = False) -> list:
    """A solid pick's cells; ``alone``: the reference is the only solid run of the quantity."""
    if point is None:
        return [ONLY_REFERENCE if alone else "none", None, None] + ([None] if with_dofs else [])
    return [point.label, 100.0 * point.error, point.time] + ([point.dofs] if with_dofs else [])


def _pick_cells(pick: robust.Pick | None) -> list:
    """An ANCF pick's cells: its label, its own error, its model's error to the finest stored
    resolution (e_M) and that resolution, wall time, DOFs."""
    if pick is None:
        return ["none", None, None, None, None, None]
    p = pick.point
    return [p.label, 100.0 * p.error, 100.0 * pick.error, pick.confirmed_to, p.time, p.dofs]


def _percent(error: float) -> str:
    """An error in % of scale to two significant digits, or as many more as it takes not to
    read as a tolerance it misses (1.0009 % is "1.001", not "1")."""
    for digits in (2, 3, 4, 5):
        text = number(100.0 * error, digits)
        if not any(float(text) == 100 * t != 100.0 * error for t in TOLERANCES):
            break
    return text


def _seconds(time: float) -> str:
    return f"{time:.2g}" if time < 10 else f"{time:.0f}"


def time_ratio(points, tolerance: float) -> float | None:
    """The cheapest solid run's wall time within ``tolerance`` over the ANCF pick's (None: no pair),
    rounded to two digits: what accuracy costs with the solid instead (a ratio of shared-machine times)."""
    solid, pick = cheapest(points, tolerance, solid=True), robust.cheapest_robust(points, tolerance)
    if solid is None or pick is None or not pick.point.time:
        return None
    return float(f"{solid.time / pick.point.time:.2g}")


def _text(point: Point | None, alone: bool = False, ratio: float | None = None) -> str:
    """One Markdown cell: the configuration with its error, wall time (and DOFs; for a solid run
    beside an ANCF pick, its wall time over the pick's)."""
    if point is None:
        return ONLY_REFERENCE if alone else "none"
    dofs = f", {point.dofs} DOFs" if point.dofs and not point.solid else ""
    times = f"; {ratio:g}x the ANCF pick's time" if ratio is not None else ""
    return f"{point.label} ({_percent(point.error)} %, {_seconds(point.time)} s{dofs}{times})"


def _pick_text(pick: robust.Pick | None) -> str:
    """One Markdown cell of an ANCF pick: its model's error up to the finest stored resolution."""
    if pick is None:
        return "none"
    p = pick.point
    return (f"{p.label} ({_percent(pick.error)} % up to {pick.confirmed_to} el., {_seconds(p.time)} s, "
            f"{p.dofs} DOFs)")


def _all_round_text(row: all_round.AllRound) -> str:
    """The Markdown cell of a class's all-round model at one tolerance."""
    if not row.model:
        return "no model is measured on every quantity"
    span = sorted({p.point.elements for _, p in row.picks})
    elements = f"{span[0]}" if len(span) == 1 else f"{span[0]}-{span[-1]}"
    said = f"{row.model}, {elements} el. (worst {_percent(row.worst)} %: {row.worst_quantity}"
    if not row.holds:
        return f"none; the smallest worst case: {said})"
    return f"{said}; {_seconds(row.time)} s for all {len(row.picks)})"


def _verdict(verdicts: dict, name: str, tolerance: float) -> str | None:
    """The held-out verdict of a quantity's or an all-round row's pick at ``tolerance`` (held_out.md)."""
    return verdicts[(name, tolerance)].text() if (name, tolerance) in verdicts else None


def _held(verdicts: dict, name: str) -> str:
    """The held-out cell of a quantity or an all-round row: its picks' verdicts, both tolerances."""
    return "; ".join(f"{100 * t:g} %: {_verdict(verdicts, name, t)}" for t in TOLERANCES
                     if _verdict(verdicts, name, t) is not None)


def values_table(found: list[Quantity], verdicts: dict | None = None, classes=()) -> Table:
    """Every number of the answer, a column each (the CSV), and a row per class's all-round model."""
    verdicts = verdicts or {}
    header = ["quantity", "owner study", "error measure", "scale (100 %)"]
    for tolerance in TOLERANCES:
        t = f"{100 * tolerance:g} %"
        header += [f"ANCF within {t}", f"ANCF within {t}: error (%)",
                   f"ANCF within {t}: its model's largest error when refined (%)",
                   f"ANCF within {t}: refined up to (el.)", f"ANCF within {t}: wall (s)",
                   f"ANCF within {t}: DOFs", f"solid within {t}", f"solid within {t}: error (%)",
                   f"solid within {t}: wall (s)", f"solid within {t}: wall time over the ANCF pick's"]
    header += ["closest ANCF run", "closest ANCF run: error (%)", "ANCF runs", "solid runs", "reference",
               "reference's own uncertainty (%)", "caveat", "key"]
    header += [f"{who} within {100 * tolerance:g} %: settings" for tolerance in TOLERANCES for who in ("ANCF", "solid")]
    header += [f"ANCF within {100 * tolerance:g} %: on the held-out scenes" for tolerance in TOLERANCES]
    t = Table(header)
    for q in found:
        row, alone = [q.name, q.owner, q.measure, q.scale], not any(p.solid for p in q.points)
        for tolerance in TOLERANCES:
            row += _pick_cells(robust.cheapest_robust(q.points, tolerance))
            row += _cells(cheapest(q.points, tolerance, solid=True), False, alone)
            row.append(time_ratio(q.points, tolerance))
        best = closest(q.points)
        row += [best.label if best else "none", 100.0 * best.error if best else None,
                sum(not p.solid for p in q.points), sum(p.solid for p in q.points), q.reference,
                None if q.uncertainty is None else 100.0 * q.uncertainty, q.caveat, key(q.name)]
        row += [_settings(cheapest(q.points, tolerance, solid=solid)) for tolerance in TOLERANCES
                for solid in (False, True)]
        row += [_verdict(verdicts, q.name, tl) for tl in TOLERANCES]
        t.add(row)
    for mine in all_round.by_class(classes).values():
        title = next(iter(mine.values())).title
        row = [title, "recommendations", "every quantity of the class (studies/reports/all_round.py)",
               "each quantity's own"]
        tops = {tl: mine[tl].demanding if mine[tl].holds else None for tl in TOLERANCES}
        for tolerance, top in tops.items():
            c = mine[tolerance]
            row += ([top.point.label, 100 * c.worst, 100 * c.worst, top.confirmed_to, c.time, top.point.dofs] if top
                    else ["none", None, None, None, None, None]) + ["", None, None, None]
        smallest = next((c for c in mine.values() if c.model), None)
        row += [smallest.model if smallest else "none", 100 * smallest.worst if smallest else None,
                None, None, "", None, "", key(title)]
        for top in tops.values():
            row += [" ".join(settings(top.point.case.scene, False)) if top and top.point.case else None, None]
        row += [_verdict(verdicts, title, tl) for tl in TOLERANCES]
        t.add(row)
    return t


def _settings(point: Point | None) -> str | None:
    """A pick's settings as the ``--set`` items of its case's scene, space-separated (None: no pick)."""
    if point is None or point.case is None:
        return None
    return " ".join(settings(point.case.scene, point.solid))


def how_to_run(found: list[Quantity]) -> list[str]:
    """The Markdown section that turns each ANCF pick into a command (studies/reports/settings.py)."""
    lines = ["How to run a pick on a scene of your own: `python -m ancf run MY.toml --recommended KEY` applies "
             "the settings of the cheapest ANCF configuration within 1 % (`KEY@5`: within 5 %) before your own "
             "`--set` items and prints them; they are the configuration's keys of its case record "
             "(element, elements, layers, ties, treatment, quadrature; for dynamics the integrator and its "
             "steps), not the study's beam, material or load. A pick is the cheapest on its own scene; "
             "results/held_out/held_out.md says whether it held on beams it was not chosen on.", ""]
    for q in found:
        picks = [(tolerance, cheapest(q.points, tolerance, solid=False)) for tolerance in TOLERANCES]
        picks = [(t, p) for t, p in picks if p is not None and p.case is not None]
        if not picks:
            continue
        lines.append(f"- `{key(q.name)}` ({q.name}):")
        lines += [f"  - within {100 * t:g} %, {p.label}: `{command_line(settings(p.case.scene, False))}`"
                  for t, p in picks]
    return lines + [""]


RULE = ("A configuration counts as within a tolerance only if its model (element, treatment, layers, ties, "
        "quadrature; in dynamics also the integrator and its step control) stays within it at every finer "
        "stored resolution, and there is one; the error quoted is the largest of its own and of those finer "
        "runs, never closer by cancellation (studies/reports/robust.py, docs/studies.md \"Robust picks\"). "
        "Cheaper runs within a tolerance by their own error that the rule removes:")


def removed_lines(found: list[Quantity], shown: int = 3) -> list[str]:
    """The Markdown list of what the rule removes, per quantity and tolerance (the cheapest few)."""
    lines = []
    for q in found:
        for tolerance in TOLERANCES:
            gone = robust.removed(q.points, tolerance)
            if not gone:
                continue
            named = "; ".join(f"{p.label} ({_percent(p.error)} %: {why})" for p, why in gone[:shown])
            more = f"; and {len(gone) - shown} more" if len(gone) > shown else ""
            lines.append(f"- {q.name}, within {100 * tolerance:g} %: {named}{more}")
    return lines or ["- none"]


TITLE = ("Which model reaches which accuracy for which quantity, at what cost: the cheapest stored "
         "configuration within 1 % and 5 % of each quantity's scale")


def answer_table(found: list[Quantity], verdicts: dict | None = None, classes=()) -> Table:
    """The table people read (the Markdown): a cell per pick, its error, time and DOFs in it, then
    a row per class's all-round model."""
    verdicts = verdicts or {}
    header = ["quantity (owner study)", "scale (100 %)"]
    for tolerance in TOLERANCES:
        header += [f"cheapest ANCF within {100 * tolerance:g} %", f"cheapest solid within {100 * tolerance:g} %"]
    t = Table(header + ["closest ANCF run", "reference's own uncertainty", "the ANCF picks on the held-out scenes"],
              title=TITLE)
    for q in found:
        row, alone = [f"{q.name} ({q.owner})", q.scale], not any(p.solid for p in q.points)
        for tolerance in TOLERANCES:
            row += [_pick_text(robust.cheapest_robust(q.points, tolerance)),
                    _text(cheapest(q.points, tolerance, solid=True), alone, time_ratio(q.points, tolerance))]
        t.add(row + [_text(closest(q.points)), _uncertainty(q), _held(verdicts, q.name)])
    for mine in all_round.by_class(classes).values():
        title = next(iter(mine.values())).title
        row = [f"**{title}** (`{key(title)}`)", "each quantity's own"]
        for tolerance in TOLERANCES:
            row += [_all_round_text(mine[tolerance]), ""]
        t.add(row + ["", "", _held(verdicts, title)])
    return t


def _uncertainty(q) -> str:
    """The reference's own error budget as a share of the scale, and which tolerance it does
    not resolve ('' for a quantity without a budget: the statics' converged references)."""
    if not q.budgeted:
        return ""
    if q.uncertainty is None:
        return "not known (budget.md)"
    unresolved = [f"{100 * t:g} %" for t in TOLERANCES if q.uncertainty > t]
    return (f"{number(100.0 * q.uncertainty, 2)} %"
            + (f": finer than the reference resolves at {' and '.join(unresolved)}" if unresolved else ""))


FLOOR = 1e-4   # per cent: errors below are drawn here (log axis)


def figure(found: list[Quantity]):
    """Error (% of scale) against wall time, one small panel per quantity, the tolerances dashed."""
    columns = 5
    fig, axes = plots.figure(math.ceil(len(found) / columns), columns, width=3.6, height=3.0)
    for ax, q in zip(axes, found):
        looks = {"24": "o", **{e: star for e, (_, star) in plots.RICHER_LOOKS.items()}}
        for (element, marker), color in zip(looks.items(), ("tab:blue", "tab:orange", "tab:green", "tab:purple")):
            style = {"color": color, "marker": marker}
            mine = [p for p in q.points if not p.solid and p.time and models.element(p.case) == element]
            ax.plot([p.time for p in mine], [max(100 * p.error, FLOOR) for p in mine], linestyle="none",
                    markersize=4, alpha=0.7, label=f"ANCF {element}-coordinate", **style)
        solid = [p for p in q.points if p.solid and p.time]
        ax.plot([p.time for p in solid], [max(100 * p.error, FLOOR) for p in solid], linestyle="none", marker="s",
                color="black", fillstyle="none", markersize=4, label="solid")
        for tolerance, dash in zip(TOLERANCES, (":", "--")):
            ax.axhline(100 * tolerance, color="tab:red", linewidth=1.0, linestyle=dash,
                       label=f"{100 * tolerance:g} % of scale")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_title(q.name, fontsize=6.5)
        ax.tick_params(which="both", labelsize=6)
    for ax in axes[len(found):]:
        ax.set_visible(False)
    axes[0].set_ylabel("error (% of scale)", fontsize=7)
    axes[0].set_xlabel("wall time (s)", fontsize=7)
    plots.figure_legend(fig, axes[:1], ncol=5)
    return fig


def report(results):
    found = every_quantity(results)
    held = other_study(results, "held_out")
    verdicts = held_out.verdicts(held, found) if held is not None else {}
    classes = all_round.every_class(found)
    gaps = [(q.name, gap(q)) for q in found]
    notes = ["Each quantity's error is its owner study's measure (studies/reports/quantities.py) divided by the "
             "scale named; \"cheapest\" is the shortest wall time of a stored run within the tolerance, as its "
             "record measured it on a shared 2-core machine (compare orders of magnitude). A solid run is "
             "measured against the same reference and is not the reference itself. \"none\": no stored run is "
             "within it. The runs were timed on the machines the footer lists: a time ratio between runs of two "
             "machines includes the machines' own ratio. The last column, for the dynamic tips, is the "
             "reference's own error budget (results/reference/budget.md: the sum of its length, section and "
             "step parts, an upper estimate) as a share of the scale: where it exceeds a tolerance, a pick "
             "within that tolerance is closer to the reference than the reference is known to be to the "
             "converged solid.", "",
             "Gaps (no ANCF configuration within 5 %), and what would close them:", "",
             *([f"- {name}: {text}" for name, text in gaps if text] or ["- none"])]
    cases = list({id(p.case): p.case for q in found for p in q.points if p.case is not None}.values())
    stem = results.output_dir.parent / "recommendations"
    measures = ["Error measures and references, quantity by quantity:", "",
                *(f"- {q.name}: {q.measure}, against {q.reference}" + (f". {q.caveat}." if q.caveat else ".")
                  for q in found), ""]
    answer = answer_table(found, verdicts, classes)
    md = [f"# {answer.title}", "", *answer.markdown(), "", *notes, "", RULE, "", *removed_lines(found), "",
          *how_to_run(found), *measures,
          *provenance(results, cases)]
    write_text_atomic(stem.with_suffix(".md"), "\n".join(md) + "\n")
    write_text_atomic(stem.with_suffix(".csv"), values_table(found, verdicts, classes).csv())
    written = [stem.with_suffix(".md"), stem.with_suffix(".csv")]
    written.append(plots.save(figure(found), stem.with_suffix(".png"), stamp(results, cases)))
    return written
