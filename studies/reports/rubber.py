"""Report of the ``rubber`` study: the falling rubber cantilever (SPEC 6 scene 3).

The tip displacement X(t), Y(t) and |Z|(t) (log axis: the scene is symmetric
about Z = 0, so any Z breaks the symmetry) of the ANCF beam with 1 and 3
layers, ``sri`` and ``fbar-constant``, and one layer of each richer element --
the 42-coordinate element (SPEC 11), the warping section (SPEC 12, 54
coordinates) and the cubic section (SPEC 12, 78 coordinates) -- with ``sri``
and ``fbar-linear`` (:data:`ANCF_SWEEPS`), beside the solid (``tip.png``; a run
whose tip leaves the plane by more than 1 mm is flagged in its table row), and the maximum and RMS
differences from the solid over the time both cover (``differences.md`` /
``.csv``, in metres and in per cent of the length L).

The solid runs are the records of the study ``reference`` (its sweep
``rubber``, results/reference/cases/): a whole second of this whipping
motion takes the solid far longer than the ANCF runs, so this study does not
repeat it.  The finest stored run that reached the end is the
reference (:func:`studies.reports.series.stored_solid_runs`); the others are drawn
dashed.  Without any stored solid run the figure shows ANCF alone and
the table has no differences.  ``solid.md`` is the solid's own convergence:
every stored run (meshes, time steps) against the reference run.

The first 0.2 s (the fall before the whip) is what
``tests/test_cross_validation.py`` checks: ``short.md``/``.csv`` gives, over
0 <= t <= 0.2 s, the difference of every ANCF run from the stored solid and
that of the small solid mesh the test runs (the ``short_solid`` sweep, q2-q1
[15, 1, 1] with 2 ms steps) from the same stored solid, i.e. the CI mesh's
own error: the numbers behind the test's tolerance.

The convergence sweeps (NoL 1, 3, 5 x sri, fbar-constant,
fbar-linear x 30 / 60 / 120 elements per layer at rtol 1e-5, ``convergence``;
30 and 120 elements again at rtol 1e-6, ``convergence_time``; with position
ties; ``convergence_ties`` sri and fbar-constant with surface-shear ties, NoL
3 and 5, at rtol 1e-5; ``convergence-42``, ``convergence-54`` and
``convergence-78`` one layer of each richer element, sri and fbar-linear) give
``convergence.md``, ``convergence_ties.md`` and ``convergence_42.md``,
``convergence_54.md``, ``convergence_78.md`` (:data:`CONVERGENCE`)
(:func:`studies.reports.refinement.refinement_table`: each run against its
model's finest run and the solid, per component, over 0-0.2, 0-0.5, 0-0.8 and
0-1 s) and ``convergence_summary.md``: per model, the largest X-Y distance
of the tip from the solid at each mesh, from its own finest run, and the
time error (rtol 1e-5 against 1e-6 on one mesh).
"""
from __future__ import annotations

from studies.reports import budget, models, plots
from studies.reports.reference import RESULTS
from studies.reports.refinement import UNCERTAINTY_ROW, planar_distance, refinement_table
from studies.reports.reporting import Table, not_shown, provenance, stamp
from studies.reports.series import (PLANE_HEADER, SOLID_TABLE_NOTE, difference, from_case, key_lines,
                                    plane_columns, plot_out_of_plane, plot_runs, solid_table, stored_solid_runs)

COMPONENTS = {"X": 0, "Y": 1}
SPANS = (0.2, 0.5, 0.8)   # s: the differences up to these times as well (the whip starts after 0.6 s)


def ancf_sweep(element: str) -> str:
    """The sweep of the ``element``'s runs at 30 elements (the scene's mesh): ``ancf`` for the
    24-coordinate element, ``ancf-42``, ``ancf-54``, ``ancf-78`` for the richer ones (rubber.toml;
    the whip study finds its unseeded twins here)."""
    return "ancf" if element == "24" else f"ancf-{element}"


ANCF_SWEEPS = tuple(ancf_sweep(e) for e in ("24", *models.RICHER))   # every element at 30 elements


def runs(results):
    ancf = [from_case(c, f"ANCF {models.describe(c)}")
            for sweep in ANCF_SWEEPS if sweep in results.sweeps for c in results.converged(sweep)]
    model = ancf[0].case.scene["material"]["model"] if ancf else "neo-hookean"
    return ancf, stored_solid_runs("rubber_cantilever", model)


def table(ancf, solids) -> Table:
    header = ["model", "reference", "span (s)"]
    for c in COMPONENTS:
        header += [f"max |d{c}| (m)", f"max |d{c}| (% L)", f"RMS d{c} (m)", f"t of max |d{c}| (s)"]
    header += [f"max |dX|, |dY| over 0-{t:g} s (mm)" for t in SPANS]
    table = Table(header + PLANE_HEADER + ["steps", "Newton it.", "wall (s)"],
                  title="Rubber cantilever: ANCF tip against the solid over the interval both cover")
    ref = solids[0] if solids else None
    for run in ancf:
        length = run.case.scene["beam"]["length"]
        row = [run.label, ref.label if ref else "-"]
        diffs = [difference(run, ref, "tip_displacement", i) if ref else None for i in COMPONENTS.values()]
        row.append(f"{diffs[0]['span'][0]:g}-{diffs[0]['span'][1]:g}" if diffs[0] else "-")
        for d in diffs:
            row += [d and d["max"], d and 100 * d["max"] / length, d and d["rms"], d and d["t_max"]]
        for until in SPANS:
            part = [difference(run, ref, "tip_displacement", i, until=until) if ref else None
                    for i in COMPONENTS.values()]
            row.append(None if None in part else f"{1e3 * part[0]['max']:.1f}, {1e3 * part[1]['max']:.1f}")
        table.add(row + plane_columns(run) + [run.result.get("steps"), run.result.get("newton_iterations"),
                                              run.result.get("wall_time_s")])
    return table


SHORT = 0.2   # s: the span of the cross-validation test


def short_table(results, ancf, solids) -> tuple[Table, list]:
    """Over 0 <= t <= SHORT: every ANCF run and the small solid runs against the stored solid."""
    small = [from_case(c, f"solid {c.label('mesh')}") for c in results.converged("short_solid")]
    t = Table(["run", "reference", "span (s)", "max |dX| (mm)", "max |dY| (mm)", "RMS dX (mm)", "RMS dY (mm)",
               "wall (s)"], title=f"Rubber cantilever, 0 <= t <= {SHORT} s: differences from the stored solid run")
    ref = solids[0] if solids else None
    for run in (small + ancf) if ref else []:
        d = [difference(run, ref, "tip_displacement", i, until=SHORT) for i in COMPONENTS.values()]
        if None in d:
            continue
        t.add([run.label, ref.label, f"{d[0]['span'][0]:g}-{d[0]['span'][1]:g}", *(1e3 * x["max"] for x in d),
               *(1e3 * x["rms"] for x in d), run.result.get("wall_time_s")])
    return t, [r.case for r in small + ancf]


def figure(ancf, solids):
    fig, axes = plots.figure(1, 3, width=6.0, height=4.8)
    for ax, (name, i) in zip(axes, COMPONENTS.items()):
        plot_runs(ax, ancf, solids, "tip_displacement", i)
        plots.decorate(ax, "t (s)", f"tip displacement {name} (m)", f"Rubber cantilever: tip {name}(t)",
                       legend=False)
    plot_out_of_plane(axes[2], ancf, solids)   # the scene is symmetric about Z = 0: any Z breaks it
    plots.decorate(axes[2], "t (s)", "|tip Z| (m), log; dotted: 1 mm", "Out of the plane: |Z|(t)", legend=False)
    plots.figure_legend(fig, axes)   # the panels draw the same runs: one legend, below them
    return fig


# table: (its sweeps, what their models share); a table per richer element, its sweep convergence-<label>
CONVERGENCE = {"convergence": (("convergence", "convergence_time"), "position ties"),
               "convergence_ties": (("convergence_ties",), "surface-shear ties"),
               **{f"convergence_{e}": ((f"convergence-{e}",), models.ELEMENT_NAMES[e]) for e in models.RICHER}}


def convergence_models(results, table: str) -> list:
    """[(label, cases coarse to fine)] of a convergence table: one model per treatment and NoL,
    its runs (of all the table's sweeps) by elements, then by tolerance (tighter is finer)."""
    sweeps, _ = CONVERGENCE[table]
    sweeps = [s for s in sweeps if s in results.sweeps]
    out = []
    for treatment in results.labels(sweeps[0], "treatment"):
        for layers in results.labels(sweeps[0], "layers"):
            found = {c.case_id: c for s in sweeps for c in results.converged(s, treatment=treatment, layers=layers)}
            cases = sorted(found.values(), key=lambda c: (c.scene["beam"]["elements"], -c.scene["analysis"]["rtol"]))
            if cases:
                out.append((f"ANCF {models.describe(cases[0])}", cases))
    return out


def summary_table(groups, solid, uncertainty: dict) -> Table:
    """Per model: the X-Y distance from the solid at each mesh, from the finest run, and in time;
    first the solid's own ``uncertainty`` ({span: m or None}, results/reference/budget.md)."""
    meshes = sorted({c.scene["beam"]["elements"] for _, cases in groups for c in cases})
    header = ["model"] + [f"{n} el. to the solid, 0-0.5 / 0-1 s (mm)" for n in meshes]
    header += [f"{meshes[0]} el. to the finest, 0-0.5 / 0-1 s (mm)", "rtol 1e-5 to 1e-6, finest mesh, 0-1 s (mm)"]
    table = Table(header, title="Rubber cantilever: does ANCF converge, and to the solid? (max of |dX|, |dY|)")

    def mm(d):
        return None if None in d else f"{1e3 * d[0]:.1f} / {1e3 * d[1]:.1f}"

    def pair(a, b):
        return mm([planar_distance(a, b, "tip_displacement", t) for t in (0.5, 1.0)])
    table.add([UNCERTAINTY_ROW] + [mm([uncertainty.get(t) for t in (0.5, 1.0)])] * len(meshes) + [None, None])
    for label, cases in groups:
        runs = {(c.scene["beam"]["elements"], c.scene["analysis"]["rtol"]): from_case(c, label) for c in cases}
        finest = from_case(cases[-1], label)

        def loosest(n):   # the sweep's default tolerance on mesh n, or None
            return max(((r, run) for (m, r), run in runs.items() if m == n), default=(None, None))[1]
        row = [label] + [pair(run, solid) if run and solid else None for run in map(loosest, meshes)]
        coarse = loosest(meshes[0])
        row.append(pair(coarse, finest) if coarse and coarse.case is not cases[-1] else None)
        loose, tight = runs.get((meshes[-1], 1e-5)), runs.get((meshes[-1], 1e-6))
        d = planar_distance(loose, tight, "tip_displacement", 1.0) if loose and tight else None
        row.append(None if d is None else f"{1e3 * d:.1f}")
        table.add(row)
    return table


def convergence_tables(results, solids) -> list:
    """convergence.md, convergence_ties.md, one convergence_<element>.md per richer element and
    convergence_summary.md (module docstring)."""
    out, solid, written, groups, cases = results.output_dir, (solids[0] if solids else None), [], [], []
    uncertainty = budget.uncertainty("rubber_cantilever", "neo-hookean", RESULTS)
    for name, (sweeps, shared) in CONVERGENCE.items():
        if sweeps[0] not in results.sweeps:
            continue
        found = convergence_models(results, name)
        table, shown = refinement_table(found, solid, "tip_displacement",
                                        [("elements", lambda sc: sc["beam"]["elements"]),
                                         ("rtol", lambda sc: sc["analysis"]["rtol"])],
                                        f"Rubber cantilever, {shared}: the tip against the elements "
                                        "and the tolerance -- to the finest ANCF run and to the solid",
                                        uncertainty=uncertainty)
        written += table.write(out / name, footer=provenance(results, shown), notes=[
            "The tip displacement of (L, 0, 0); the finest run is each model's last (120 elements per layer at "
            "the tightest tolerance), its own row empty; the solid is " + (solid.label if solid else "missing")
            + ". |Z| compared as a magnitude (a beam that leaves its plane by itself picks its side by "
            "round-off). Distances in mm; empty: the run did not reach the span's end.", ""]
            + key_lines(shown) + not_shown(results, *(s for s in sweeps if s in results.sweeps)))
        groups += found
        cases += shown
    if groups:
        written += summary_table(groups, solid, uncertainty).write(out / "convergence_summary", footer=provenance(results, cases),
                                                      notes=["Each mesh at the sweep's loosest tolerance (rtol "
                                                             "1e-5); the finest run: 120 elements at rtol 1e-6 "
                                                             "(NoL 1 and 3 of sri and fbar-constant with "
                                                             "position ties), else at 1e-5.", ""]
                                                      + key_lines(cases))
    return written


def report(results):
    out = results.output_dir
    ancf, solids = runs(results)
    stopped = " (the solid run stopped there)" if solids and not solids[0].result.get("converged") else ""
    notes = [f"Solid reference: {solids[0].label}, from {solids[0].source}. The differences are taken over "
             f"the interval both runs cover, 0-{solids[0].times()[-1]:.2f} s{stopped}, on the "
             "ANCF output times with the solid interpolated." if solids else
             "No stored solid run yet (the study reference, sweep rubber)."]
    notes += [""] + key_lines([r.case for r in ancf])
    written = table(ancf, solids).write(out / "differences", notes=notes + not_shown(results, *ANCF_SWEEPS),
                                        footer=provenance(results, [r.case for r in ancf]))
    written.append(plots.save(figure(ancf, solids), out / "tip.png", stamp(results)))
    convergence = solid_table(solids, SPANS, "Rubber cantilever: the solid reference's own convergence "
                                             "(mesh and time step), every stored run against the first")
    written += convergence.write(out / "solid", notes=[SOLID_TABLE_NOTE, ""], footer=provenance(results))
    table_short, cases = short_table(results, ancf, solids)
    written += table_short.write(out / "short", notes=notes + not_shown(results, "short_solid"),
                                 footer=provenance(results, cases))
    return written + convergence_tables(results, solids)
