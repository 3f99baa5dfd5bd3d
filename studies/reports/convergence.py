"""Report of the ``convergence`` study: how the cantilever tip converges (SPEC 6 scene 2, NH).

* ``elements``: the ANCF tip error against the solid reference versus the
  elements per layer (6 ... 96) for each NoL and treatment, and the
  self-convergence |r(n) - r(96)| that shows the ANCF discretization error
  apart from the model error (``elements.png``, ``elements.md``).
* ``bases``: the four F-bar projection bases and ``sri`` on the same meshes
  (``bases.png``, ``bases.md``).
* ``layers``: sri and fbar-constant with NoL 1 ... 5 at 24, 48 and 96
  elements per layer: whether the layered beam tends to the solid when both
  are refined (``layers.png``, ``layers.md``).
* ``continuity``: the layer tie rules ``position``, ``slope``, ``slope-ends``
  (SPEC 4), ``surface``, ``surface-shear`` (docs/ancf.md) against the number
  of layers, NoL = 1 ... 5 at 48 elements per layer: which rule converges to
  the solid as layers are added, and which locks (``continuity.png``,
  ``continuity.md``).
* ``elements-E``, ``layers-E`` for each richer element E (:data:`studies.reports.
  models.RICHER`: 42, the quadratic section of SPEC 11; 54, the warping section
  (SPEC 12); 78, the cubic section (SPEC 12)): the same for that element, every
  treatment with one layer, and sri and fbar-linear with NoL 1-3
  (``elements_E.png``, ``elements-E.md``, ``layers-E.md``; the one-layer curves
  of every richer element are drawn in ``elements.png`` too).
* the solid tip versus the mesh for each element technology, with the
  change per level and the Richardson value, from the solid reference's
  stored runs (:mod:`studies.reports.solid_convergence`; ``solid.png``, ``solid.md``).

The reference is the converged NH tip of record (:func:`studies.reports.reference.
from_file`); without it the tables have no error columns.
"""
from __future__ import annotations

import math

from studies.reports import models, plots
from studies.reports.reference import from_file
from studies.reports.reporting import Table, not_shown, outcome, provenance, stamp
from studies.reports.solid_convergence import solid_figure, solid_table

FINEST = "96"


def tip(case):
    return None if case is None else case.value("tip_displacement")[:2]


def self_change(results, sweep, case, finest=None):
    """|r(n) - r(finest)| / |r(finest)| in per cent: the discretization error's estimate
    (``finest``: the sweep's last ``elements`` label)."""
    finest = finest or results.labels(sweep, "elements")[-1]
    best = results.one(sweep, treatment=case.label("treatment"), layers=case.label("layers"),
                       elements=finest)
    if best is None or best.case_id == case.case_id:
        return None
    a, b = tip(case), tip(best)
    return 100.0 * math.hypot(a[0] - b[0], a[1] - b[1]) / math.hypot(*b)


def ancf_table(results, sweep, reference, title) -> tuple[Table, list]:
    finest = results.labels(sweep, "elements")[-1]
    t = Table(["treatment", "NoL", "elements", "tip X (m)", "tip Y (m)", "error vs solid (%)",
               f"change to {finest} el. (%)", "DOFs", "Newton it.", "wall (s)", "status"], title=title)
    cases = []
    for treatment in results.labels(sweep, "treatment"):
        for layers in results.labels(sweep, "layers"):
            for elements in results.labels(sweep, "elements"):
                case, status = outcome(results, sweep, treatment=treatment, layers=layers, elements=elements)
                if case is None:
                    if status:
                        t.add([treatment, layers, elements] + [None] * 7 + [status])
                    continue
                x, y = tip(case)
                t.add([treatment, layers, elements, x, y, reference.error((x, y)) if reference else None,
                       self_change(results, sweep, case), case.value("dofs"), case.value("newton_iterations"),
                       case.wall_time_s, status])
                cases.append(case)
    return t, cases


def curve_name(name: str, element: str = "24") -> str:
    """A curve's legend entry: ``name``, prefixed ``42: `` (``54: ``, ``78: ``) for a richer
    element, as :func:`studies.reports.models.describe` names its configurations."""
    return f"{element}: {name}" if element in models.RICHER else name


def _curves(ax, results, sweep, reference, group, series, measure, element="24"):
    """One curve per label of axis ``series`` at fixed ``group`` labels, error versus elements
    (``element`` "42", "54", "78": the sweep is of that richer element, drawn and named so)."""
    for label in results.labels(sweep, series):
        where = {**group, series: label}
        cases = [c for c in results.converged(sweep, **where)]
        xs = [int(c.label("elements")) for c in cases]
        ys = [measure(c) for c in cases]
        pairs = [(x, y) for x, y in zip(xs, ys) if y is not None and y > 0]
        if not pairs:
            continue
        treatment = where.get("treatment")
        kw = plots.style(treatment, where.get("layers"), marker=True, element=element)
        name = f"{series} {label}" if series != "treatment" else label
        ax.plot(*zip(*pairs), label=curve_name(name, element), **kw)
    if reference is not None:
        ax.axhline(reference.relative_uncertainty, color="gray", linestyle="--", label="reference uncertainty")
    ax.set_xscale("log", base=2)
    ax.set_yscale("log")


def elements_figure(results, reference):
    treatments = results.labels("elements", "treatment")
    fig, axes = plots.figure(2, len(treatments), width=4.8, height=4.0)
    for n, treatment in enumerate(treatments):
        top, bottom = axes[n], axes[len(treatments) + n]
        _error_and_change(top, bottom, results, "elements", reference, {"treatment": treatment}, "layers")
        for element in models.RICHER:
            _error_and_change(top, bottom, results, f"elements-{element}", reference, {"treatment": treatment},
                              "layers", band=False, element=element)
        plots.decorate(top, "elements per layer", "tip error against the solid (%)",
                       f"{treatment}: error against the solid")
        plots.decorate(bottom, "elements per layer", f"|r(n) - r({FINEST})| / |r({FINEST})| (%)",
                       f"{treatment}: change to {FINEST} elements")
    return fig


def _error_and_change(top, bottom, results, sweep, reference, where, by, band=True, **style):
    """A sweep's curves against the elements: the error against the solid on ``top`` (with the
    reference's band unless ``band`` is False), the change to the finest mesh on ``bottom``."""
    _curves(top, results, sweep, reference if band else None, where, by,
            lambda c: reference.error(tip(c)) if reference else None, **style)
    _curves(bottom, results, sweep, None, where, by, lambda c: self_change(results, sweep, c), **style)


def bases_figure(results, reference):
    layers = results.labels("bases", "layers")
    fig, axes = plots.figure(1, len(layers), width=5.6, height=4.4)
    for ax, nol in zip(axes, layers):
        _curves(ax, results, "bases", reference, {"layers": nol}, "treatment",
                lambda c: reference.error(tip(c)) if reference else None)
        plots.decorate(ax, "elements per layer", "tip error against the solid (%)", f"F-bar bases and sri, NoL {nol}")
    return fig


def richer_figure(results, reference, element: str):
    """One layer of a richer element (``element`` "42", "54" or "78"): the error against the
    solid and the change to the finest mesh versus the elements, one curve per treatment."""
    fig, (top, bottom) = plots.figure(1, 2, width=5.6, height=4.4)
    _error_and_change(top, bottom, results, f"elements-{element}", reference, {"layers": "1"}, "treatment",
                      element=element)
    plots.decorate(top, "elements", "tip error against the solid (%)", f"{element}-coordinate element, one layer")
    plots.decorate(bottom, "elements", f"|r(n) - r({FINEST})| / |r({FINEST})| (%)",
                   f"{element}-coordinate element: change to {FINEST} elements")
    return fig


def layers_figure(results, reference):
    """Error against NoL, one line per mesh (elements per layer), one panel per treatment."""
    treatments = results.labels("layers", "treatment")
    fig, axes = plots.figure(1, len(treatments), width=5.6, height=4.4)
    dashes = dict(zip(results.labels("layers", "elements"), (":", "--", "-")))
    for ax, treatment in zip(axes, treatments):
        for elements in results.labels("layers", "elements"):
            cases = results.converged("layers", treatment=treatment, elements=elements)
            pairs = [(int(c.label("layers")), reference.error(tip(c))) for c in cases] if reference else []
            if pairs:
                ax.plot(*zip(*sorted(pairs)), marker="o", linestyle=dashes.get(elements, "-"),
                        color=plots.COLOURS.get(treatment), label=f"{elements} elements per layer")
        if reference:
            ax.axhline(reference.relative_uncertainty, color="gray", linestyle="--", label="reference uncertainty")
        ax.set_yscale("log")
        ax.set_xticks([int(n) for n in results.labels("layers", "layers")])
        plots.decorate(ax, "layers NoL", "tip error against the solid (%)", f"{treatment}: layers and elements")
    return fig


def continuity_table(results, reference) -> tuple[Table, list]:
    t = Table(["treatment", "ties", "NoL", "tip X (m)", "tip Y (m)", "dX (%)", "dY (%)", "error (%)",
               "DOFs", "wall (s)"], title="Cantilever: the layer tie rules against NoL (48 elements per layer)")
    cases = results.converged("continuity")
    for case in cases:
        x, y = tip(case)
        row = [case.label("treatment"), case.label("continuity"), case.label("layers"), x, y]
        if reference:
            row += [100 * (x - reference.value[0]) / abs(reference.value[0]),
                    100 * (y - reference.value[1]) / abs(reference.value[1]), reference.error((x, y))]
        else:
            row += [None] * 3
        t.add(row + [case.value("dofs"), case.wall_time_s])
    return t, cases


def continuity_figure(results, reference):
    treatments = results.labels("continuity", "treatment")
    fig, axes = plots.figure(1, len(treatments), width=5.6, height=4.4)
    rules = {"position": "-", "slope": "--", "slope-ends": ":", "surface": "-.", "surface-shear": (0, (1, 3))}
    for ax, treatment in zip(axes, treatments):
        for rule, dash in rules.items():
            cases = results.converged("continuity", treatment=treatment, continuity=rule)
            if rule != "position":   # one layer has no ties: every rule starts there
                cases = results.converged("continuity", treatment=treatment, continuity="position",
                                          layers=1) + cases
            pairs = [(int(c.label("layers")), reference.error(tip(c))) for c in cases] if reference else []
            if pairs:
                ax.plot(*zip(*sorted(pairs)), linestyle=dash, marker="o",
                        color=plots.COLOURS[treatment], label=f"ties: {rule}")
        if reference:
            ax.axhline(reference.relative_uncertainty, color="gray", linestyle="--",
                       label="reference uncertainty")
        ax.set_yscale("log")
        ax.set_xticks([int(n) for n in results.labels("continuity", "layers")])
        plots.decorate(ax, "layers NoL", "tip error against the solid (%)",
                       f"Layer tie rules, {treatment}, 48 el./layer")
    return fig


def table_titles() -> dict:
    """``{sweep: title}`` of the ANCF tables, in the order written: the 24-coordinate element's
    sweeps, then ``elements-E`` and ``layers-E`` of each richer element E, named as
    models.ELEMENT_NAMES names it."""
    titles = {"elements": "Cantilever (NH): ANCF tip against elements per layer",
              "bases": "Cantilever (NH): F-bar projection bases and sri against elements per layer",
              "layers": "Cantilever (NH): ANCF tip against NoL 1-5 at 24, 48, 96 elements per layer"}
    for element in models.RICHER:
        name = models.ELEMENT_NAMES[element]
        titles[f"elements-{element}"] = f"Cantilever (NH): {name}, tip against elements"
        titles[f"layers-{element}"] = f"Cantilever (NH): layers of {name} at 24, 48, 96 elements per layer"
    return titles


def report(results):
    out, source = results.output_dir, stamp(results)
    reference = from_file("neo-hookean")
    ref_note = ([f"Reference: X = {reference.value[0]:.5f} +- {reference.uncertainty[0]:.1e} m, "
                 f"Y = {reference.value[1]:.5f} +- {reference.uncertainty[1]:.1e} m; source: {reference.source}.",
                 ""] if reference else ["No solid reference yet.", ""])
    written = []
    for sweep, title in table_titles().items():
        t, cases = ancf_table(results, sweep, reference, title)
        written += t.write(out / sweep, notes=ref_note + not_shown(results, sweep), footer=provenance(results, cases))
    t, cases = continuity_table(results, reference)
    written += t.write(out / "continuity", notes=ref_note + not_shown(results, "continuity"),
                       footer=provenance(results, cases))
    written += solid_table(reference).write(out / "solid", notes=ref_note + [
        "Read from the records of the study `reference` (`results/reference/cases/`, "
        "`python -m studies reference`); this study runs no solid case."],
        footer=provenance(results))
    for name, make in (("elements", elements_figure), ("bases", bases_figure), ("layers", layers_figure),
                       ("continuity", continuity_figure)):
        written.append(plots.save(make(results, reference), out / f"{name}.png", source))
    for element in models.RICHER:
        written.append(plots.save(richer_figure(results, reference, element), out / f"elements_{element}.png",
                                  source))
    written.append(plots.save(solid_figure(reference), out / "solid.png", source))
    return written
