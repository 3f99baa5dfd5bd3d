"""Report of the ``pendulum`` study: the physical pendulum on a moving base (SPEC 6 scene 1).

For NH and MR: the tip's vertical position Y(t) (``tip_y.png``), how far it
leaves the plane of the motion, |Z|(t) on a log axis (``tip_z.png``; the
table flags a run whose tip leaves it by more than 1 mm), J at the
point A = (L/2, h/2, 0) over time (``J_A.png``) and J across the thickness
from A to B = (L/2, -h/2, 0) at t = 0.2 s (``J_AB.png``), for ``full``
against ``fbar-constant``, ``fbar-linear`` and ``fbar-cubic`` with 1 and 3
layers and ``sri``, and one layer of each richer element -- the 42-coordinate
element (SPEC 11), the warping section (SPEC 12, 54 coordinates) and the cubic
section (SPEC 12, 78 coordinates) -- with ``sri`` and ``fbar-linear`` (models
``42-...``, ``54-...``, ``78-...``, each drawn with its element's own look,
:func:`studies.reports.models.style_of`, and named in the tables' notes,
:func:`label_key`), beside the solid.  ``pendulum.md``/``.csv`` tabulates
the maximum and RMS differences of tip Y from the solid over 0 <= t <= 1 s
and the range of J.  With the scene's 4 elements A lies on a node station, where
the ANCF field, and so J, is two-valued: ``J_A`` is the element below A
(``side = "minus"``, the one the figures draw), ``J_A_plus`` the element above;
the table gives both ranges.

What J means differs by design: ANCF reports det F of the element's own
field (before any F-bar projection), so a one-layer F-bar or sri element,
whose penalty acts on a mean or centre-line J only, shows the volume change
across its thickness that it cannot avoid; ``full`` keeps J = 1 everywhere
and locks instead.

The solid is the solid reference's own runs (the records of the study ``reference``, sweep ``pendulum``)
(the finest that reaches 1 s is the reference: NH q2-q1 [40, 2, 2], MR
[20, 2, 2], fixed 2 ms steps, the line X = 0, Y = 0 pinned along Z and moved
with the base; a point-pin run and a 1 ms run are the checks, drawn dashed
and listed with their differences); this study does not rerun them.  The solid's J is its
volume change 1 + p/k (docs/reference_fem.md, "Probes"), compared like the
ANCF runs'.  ``solid.md`` is the solid's own convergence (mesh, time step,
pin).

The ``refined`` sweep repeats the F-bar and sri models with 16 elements
instead of the scene's 4 (NH): ``refined.png`` and the table's 16-element
rows show how much of the ANCF-solid difference, and of the excursions of J
at A, is the coarse mesh.  The ``elements`` sweep (NH, 4 / 8 / 16 / 32
elements) is the convergence in the elements (``elements.md``,
:func:`convergence_table`): each run's largest distance from its model's
32-element run and from the solid reference over 0-0.2, 0-0.5, 0-0.8 and
0-1 s, per tip component; the ``tolerances`` sweep (16 elements, rtol 1e-4,
1e-5, 1e-6, 1e-7; the other sweeps run at 1e-6) the same in time (``tolerances.md``).
"""
from __future__ import annotations

from studies.reports import budget, models, plots
from studies.reports.reference import RESULTS, model_of
from studies.reports.refinement import refinement_table
from studies.reports.reporting import Table, not_shown, outcome, provenance, stamp
from studies.reports.series import (PLANE_HEADER, SOLID_TABLE_NOTE, difference, from_case, model_label,
                                    plane_columns, plot_out_of_plane, plot_runs, solid_table, stored_solid_runs)

LINE_TIME = 0.2
SPANS = (0.2, 0.6)   # s: the solid's convergence table also up to these times


def runs(results, material):
    """``(ANCF runs, solid runs)`` of one material; the first solid run is the reference."""
    ancf = [from_case(c, f"ANCF {c.label('model')}") for c in results.converged("ancf", material=material)]
    return ancf, stored_solid_runs("pendulum", model_of(results, "ancf", material))


def refined(results, material) -> list:
    """The ``refined`` sweep's runs (16 elements, NH) if ``material`` is their material."""
    if "refined" not in results.sweeps:
        return []
    model = model_of(results, "ancf", material)
    return [from_case(c, f"ANCF {c.label('model')}, {c.scene['beam']['elements']} el.")
            for c in results.converged("refined") if c.scene["material"]["model"] == model]


def label_key(cases) -> list[str]:
    """Notes lines saying what the prefixes ``42-``, ``54-``, ``78-`` of the sweeps' model labels
    mean, for the richer elements among ``cases`` only (then a blank line); none without any."""
    shown = models.richer_among(cases)
    if not shown:
        return []
    named = "; ".join(f"`{e}-...`: one layer of {models.ELEMENT_NAMES[e]}" for e in shown)
    return [f"Models {named}; the others: the 24-coordinate element.", ""]


def J_range(run, probe: str) -> tuple:
    """(min, max) of a J probe over time; (None, None) for a run without it (the solid's stored runs
    have one J_A: its pressure field is continuous, there is no other side)."""
    if probe not in run.result["time_series"]:
        return None, None
    j = run.values(probe)
    return float(j.min()), float(j.max())


def _row(material, run, ref, reference: str, steps, status: str) -> list:
    """A table row: ``run``'s tip Y against ``ref`` (none against itself) and its range of J."""
    dy = difference(run, ref, "tip", 1) if ref is not None and ref is not run else None
    line = run.line("J_AB", LINE_TIME)
    return [material, run.label, reference, dy and f"{dy['span'][0]:g}-{dy['span'][1]:g}",
            dy and dy["max"], dy and dy["rms"], dy and dy["t_max"], *J_range(run, "J_A"), *J_range(run, "J_A_plus"),
            None if line is None else float(line[1].min()), None if line is None else float(line[1].max()),
            *plane_columns(run), steps, run.result.get("newton_iterations"), run.result.get("wall_time_s"), status]


def table(results, materials) -> tuple[Table, list]:
    table = Table(["material", "model", "reference", "span (s)", "max |dY_tip| (m)", "RMS dY_tip (m)",
                   "t of max (s)", "J_A min", "J_A max", "J_A min (element above A)",
                   "J_A max (element above A)", f"J_AB min at {LINE_TIME} s",
                   f"J_AB max at {LINE_TIME} s", *PLANE_HEADER, "steps", "Newton it.", "wall (s)", "status"],
                  title="Pendulum: ANCF tip Y(t) against the solid, and the range of J")
    shown = []
    for material in materials:
        ancf, solids = runs(results, material)
        ref = solids[0] if solids else None
        for model in results.labels("ancf", "model"):
            case, status = outcome(results, "ancf", material=material, model=model)
            if case is None:
                if status:
                    table.add([material, f"ANCF {model}"] + [None] * (14 + len(PLANE_HEADER)) + [status])
                continue
            run = next(r for r in ancf if r.case.case_id == case.case_id)
            table.add(_row(material, run, ref, ref.label if ref else "none (no solid run for this material)",
                           run.result.get("steps"), status))
            shown.append(case)
        for run in refined(results, material):
            table.add(_row(material, run, ref, ref.label if ref else "-", run.result.get("steps"),
                           "converged (refined sweep)"))
            shown.append(run.case)
        for solid in solids:
            table.add(_row(material, solid, ref, "-" if solid is ref else ref.label,
                           solid.result.get("statistics", {}).get("steps"),
                           "the solid reference" if solid is ref else "stored solid run"))
    return table, shown


def panels(results, materials, draw, ylabel, xlabel="t (s)"):
    fig, axes = plots.figure(1, len(materials), width=6.4, height=4.6)
    for ax, material in zip(axes, materials):
        ancf, solids = runs(results, material)
        draw(ax, ancf, solids)
        plots.decorate(ax, xlabel, ylabel, f"Pendulum, {material}", legend=False)
    plots.figure_legend(fig, axes)   # the materials' panels share the ANCF models: one legend, below them
    return fig


def refined_figure(results, material):
    """Tip Y(t) and J_A(t) with the scene's 4 elements (dotted) and with 16 (solid lines), per NoL."""
    fine = refined(results, material)
    coarse, solids = runs(results, material)
    wanted = {r.case.label("model") for r in fine}
    layers = sorted({model_label(r.case)[1] for r in fine})
    fig, axes = plots.figure(2, max(len(layers), 1), width=6.4, height=4.2)
    for column, nol in enumerate(layers):
        for row, (key, component, ylabel) in enumerate((("tip", 1, "tip Y (m)"), ("J_A", None, "J at A"))):
            ax = axes[row * len(layers) + column]
            for group, dash, suffix in ((fine, "-", ""), (coarse, ":", ", 4 el.")):
                for run in group:
                    treatment, n = model_label(run.case)
                    if n == nol and run.case.label("model") in wanted:
                        ax.plot(run.times(), run.values(key, component), color=plots.COLOURS[treatment],
                                linestyle=dash, label=run.label + suffix)
            if solids and key == "tip":
                ax.plot(solids[0].times(), solids[0].values(key, component), label=solids[0].label, **plots.SOLID)
            plots.decorate(ax, "t (s)", ylabel, f"Pendulum, {material}, NoL {nol}: 4 and 16 elements",
                           legend=False)
    plots.figure_legend(fig, axes)
    return fig


def _j_at_a(ax, ancf, solids):
    plot_runs(ax, ancf, solids, "J_A")


def _j_line(run):
    """``(y, J)`` along A-B at LINE_TIME (A at y = h/2, B at y = -h/2), or None if not written then."""
    line = run.line("J_AB", LINE_TIME)
    if line is None:
        return None
    s, values = line
    return s[-1] / 2 - s, values


def _line_at(ax, ancf, solids):
    """J along A-B at LINE_TIME: the ANCF runs in their study-wide look with markers, the solid
    reference in the solid's (its run is a case of the study ``reference``, not an ANCF case)."""
    looks = [(run, models.style_of(run.case, marker=True)) for run in ancf]
    for run, look in looks + [(run, plots.SOLID) for run in solids[:1]]:
        line = _j_line(run)
        if line is not None:
            ax.plot(*line, label=run.label, **look)


# the refinement sweeps: (what is refined, how finely: larger is finer, as a column)
REFINEMENTS = {"elements": ("elements", lambda scene: scene["beam"]["elements"]),
               "tolerances": ("rtol", lambda scene: -scene["analysis"]["rtol"])}


def convergence_table(results, sweep: str) -> tuple[Table, list]:
    """Each run of a refinement sweep against its model's finest run and against the solid
    (:func:`studies.reports.refinement.refinement_table`)."""
    column, fineness = REFINEMENTS[sweep]
    models = []
    for model in results.labels(sweep, "model"):
        cases = sorted(results.converged(sweep, model=model), key=lambda c: fineness(c.scene))
        if cases:
            models.append((f"ANCF {model}", cases))
    solids = stored_solid_runs("pendulum", "neo-hookean")
    return refinement_table(models, solids[0] if solids else None, "tip",
                            [(column, lambda scene: abs(fineness(scene)))],
                            f"Pendulum (NH): the tip against the {column} -- to the finest ANCF run and to the solid",
                            uncertainty=budget.uncertainty("pendulum", "neo-hookean", RESULTS))


def j_convergence_table(results) -> tuple[Table, list]:
    """J at A over the second for every run of the ``elements`` sweep: does the pointwise volume
    change of a model settle near 1 as its elements are refined?  On every richer element (42,
    54, 78) sri holds J at each element's mid-section only (one axial point,
    ``ancf/element/treatments.py``; docs/ancf.md, "The quadratic section": "What sri does not
    control"); fbar-linear's projection sees J's variation along the element too."""
    table = Table(["model", "elements", "J_A min", "J_A max", "J_A min (element above A)",
                   "J_A max (element above A)"], title="Pendulum (NH): J at A = (L/2, h/2, 0) over 0-1 s against the elements")
    shown = []
    for model in results.labels("elements", "model"):
        for case in sorted(results.converged("elements", model=model), key=lambda c: c.scene["beam"]["elements"]):
            run = from_case(case, model)
            table.add([f"ANCF {model}", case.scene["beam"]["elements"], *J_range(run, "J_A"), *J_range(run, "J_A_plus")])
            shown.append(case)
    return table, shown


def report(results):
    out, source = results.output_dir, stamp(results)
    materials = results.labels("ancf", "material")
    t, shown = table(results, materials)
    notes = ["dY: ANCF minus the solid reference's tip Y over the span both cover (on the ANCF output "
             "times, the solid interpolated). J: det F of the ANCF field at A and along A-B (before any F-bar "
             "projection); the solid's J is its volume change 1 + p/k (docs/reference_fem.md).", ""]
    notes += label_key(shown) + not_shown(results)
    written = t.write(out / "pendulum", notes=notes, footer=provenance(results, shown))
    for sweep in (s for s in REFINEMENTS if s in results.sweeps):
        convergence, cases = convergence_table(results, sweep)
        written += convergence.write(out / sweep, footer=provenance(results, cases), notes=[
            "The tip is the position of (L, 0, 0); the finest run is each model's last (32 elements; "
            "rtol 1e-7), its own row empty; the solid is the reference of the study `reference` (NH q2-q1 "
            "[40,2,2], line pin). |Z|: the motion out of the plane Z = 0 (the scene is symmetric about it), "
            "compared as a magnitude (studies/reports/refinement.py). Distances in mm.", ""] + label_key(cases))
    if "elements" in results.sweeps:
        j_table, cases = j_convergence_table(results)
        written += j_table.write(out / "J_A_elements", footer=provenance(results, cases), notes=[
            "J: det F of the ANCF field at A (before any F-bar projection); A lies on a node station for "
            "every even element count, where J is two-valued: the element below A and the one above.", ""]
            + label_key(cases))
    figures = {
        "tip_y.png": (lambda ax, a, s: plot_runs(ax, a, s, "tip", 1), "tip Y (m)", "t (s)"),
        "tip_z.png": (plot_out_of_plane, "|tip Z| (m), log; dotted: 1 mm", "t (s)"),
        "J_A.png": (_j_at_a, "J at A = (L/2, h/2, 0)", "t (s)"),
        "J_AB.png": (_line_at, f"J at t = {LINE_TIME} s", "y (m), from A (y = h/2) to B (y = -h/2)"),
    }
    for material in materials:
        solids = runs(results, material)[1]
        if solids:
            suffix = "" if len(materials) == 1 else "_" + material.replace(" ", "_").lower()
            written += solid_table(solids, SPANS, f"Pendulum ({material}): the solid reference's own convergence "
                                                  "(mesh, time step, pin), every stored run against the first").write(
                out / f"solid{suffix}", notes=[SOLID_TABLE_NOTE, ""], footer=provenance(results))
    for name, (draw, ylabel, xlabel) in figures.items():
        written.append(plots.save(panels(results, materials, draw, ylabel, xlabel), out / name, source))
    if materials and refined(results, materials[0]):
        written.append(plots.save(refined_figure(results, materials[0]), out / "refined.png", source))
    return written

