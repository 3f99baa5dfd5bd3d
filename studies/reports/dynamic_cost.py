"""Report of the ``dynamic_cost`` study: what accuracy costs in time, in the two dynamic scenes.

Like the static ``cost`` study (studies/reports/cost.py), for the falling
rubber cantilever and the pendulum: every converged ANCF run (NH) of the
studies ``rubber`` and ``pendulum`` and of this study's own fixed-step
sweeps, and every stored solid run of the study ``reference``, is one point
-- its error, the largest distance of the tip from the solid reference in
the X-Y plane over the whole second (the solid interpolated on the run's
output times), against the wall time of its solve as its record measured
it (a solid run's without the compilation of its forms:
:func:`studies.reports.results.cost_time`).  A run that stopped before the end
has no error over the second: it is listed, not drawn.  The solid reference itself (the finest stored run,
:func:`studies.reports.series.stored_solid_runs`) has no error against
itself; its own uncertainty, its error budget (:mod:`studies.reports.budget`),
is drawn dashed and quoted under the table.

``rubber.md``/``pendulum.md`` list every point sorted by time with the Pareto
front (no other run both faster and closer), ``pareto.png`` draws both scenes.
The pendulum's 4-element runs (the scene of SPEC 6) are far from the solid
and slow to compare; they are points like any other.
"""
from __future__ import annotations

from studies.reports import budget, models, plots
from studies.reports.reference import RESULTS
from studies.reports.refinement import planar_distance
from studies.reports.reporting import Table, not_shown, other_study, provenance, stamp
from studies.reports.results import cost_time
from studies.reports.series import from_case, key_lines, stored_solid_runs

# scene: (the other studies whose ANCF runs are points, the tip's key in both solvers' series)
SCENES = {"rubber_cantilever": (("rubber",), "tip_displacement"),
          "pendulum": (("pendulum",), "tip")}
END = 1.0   # s: the error is over 0-END
TITLES = {"rubber_cantilever": "Rubber cantilever (NH): accuracy against time",
          "pendulum": "Pendulum (NH): accuracy against time"}


def ancf_cases(results, scene: str) -> list:
    """Converged NH ANCF runs of ``scene`` in the source studies and this one, each case id once."""
    sources, _ = SCENES[scene]
    found = {}
    for study in [other_study(results, name) for name in sources] + [results]:
        for case in (study.converged() if study is not None else []):
            if (case.solver == "ancf" and case.scene["scene"]["name"] == scene
                    and case.scene["material"]["model"] == "neo-hookean"):
                found.setdefault(case.case_id, (case, study.name))
    return list(found.values())


def stepping(case) -> str:
    """``rtol 1e-05`` or ``fixed 2 ms``: how a dynamic case chose its steps."""
    a = case.scene["analysis"]
    return f"rtol {a['rtol']:g}" if a["adaptive"] else f"fixed {1e3 * a['time_step']:g} ms"


def label(case) -> str:
    return f"ANCF {models.describe(case)}, {case.scene['beam']['elements']} el., {stepping(case)}"


def planar_error(run, reference, key, end: float = END) -> float | None:
    """The error of a point (mm): :func:`studies.reports.refinement.planar_distance` over 0-``end``."""
    d = planar_distance(run, reference, key, end)
    return None if d is None else 1e3 * d


def points(results, scene: str, end: float = END) -> tuple[list, list, object]:
    """(rows with an error over 0-``end`` and a time, sorted by time and marked on the front; rows
    without; the reference).  An ANCF row holds its case (``record``), a solid row its run."""
    _, key = SCENES[scene]
    solids = stored_solid_runs(scene, "neo-hookean")
    reference = solids[0] if solids else None
    rows = []
    for case, study in ancf_cases(results, scene):
        run = from_case(case, label(case))
        rows.append({"label": run.label, "kind": f"ANCF {case.scene['locking']['treatment']}",
                     "layers": case.scene["beam"]["layers"], "element": models.element(case),
                     "time": case.cost_time_s, "study": study,
                     "source": f"case {case.case_id}", "dofs": case.value("dofs"), "record": case,
                     "error": planar_error(run, reference, key, end) if reference else None})
    for run in solids[1:]:
        rows.append({"label": run.label, "kind": "solid", "layers": None, "element": None,
                     "time": cost_time(run.result),
                     "study": "reference", "source": run.source, "dofs": run.result.get("dofs"), "record": run,
                     "error": planar_error(run, reference, key, end) if run.result.get("converged") else None})
    unusable = [r for r in rows if r["time"] is None or r["error"] is None]
    rows = sorted((r for r in rows if r not in unusable), key=lambda r: r["time"])
    front = set(plots.pareto_front([(r["time"], r["error"]) for r in rows]))
    for n, row in enumerate(rows):
        row["pareto"] = n in front
    return rows, unusable, reference


def table(rows, scene: str) -> Table:
    t = Table(["configuration", f"max tip distance from the solid, 0-{END:g} s (mm)", "DOFs", "wall (s)",
               "Pareto front", "study", "record"],
              title=f"{scene}: tip error over the second against wall time, every stored configuration")
    for r in rows:
        t.add([r["label"], r["error"], r["dofs"], r["time"], "yes" if r["pareto"] else "", r["study"], r["source"]])
    return t


#: marker -> its size: the richer elements' markers (plots.RICHER_LOOKS) larger, of about one area
MARKER_SIZES = {"*": 8, "D": 6, "p": 7}


def point_style(row) -> dict:
    """The marker of a point: the solid an open black square; an ANCF run its treatment's colour and
    its layers' marker, a richer element (42, 54, 78) its own marker whatever its layers
    (:func:`studies.reports.plots.style`), drawn larger (:data:`MARKER_SIZES`)."""
    if row["kind"] == "solid":
        return {"color": "black", "marker": "s", "fillstyle": "none", "markersize": 5}
    treatment = row["kind"].removeprefix("ANCF ")
    look = plots.style(treatment, row["layers"], marker=True, element=row["element"])
    return {"color": look["color"], "marker": look["marker"], "markersize": MARKER_SIZES.get(look["marker"], 5)}


def legend_name(row) -> str:
    """A point's legend entry: ``solid``, ``ANCF sri, NoL 3`` or, for a richer element whatever its
    layers, ``54: sri`` (as :func:`studies.reports.models.describe` prefixes it)."""
    if row["kind"] == "solid":
        return "solid"
    if row["element"] in models.RICHER:
        return f"{row['element']}: {row['kind'].removeprefix('ANCF ')}"
    return f"{row['kind']}, NoL {row['layers']}"


def figure(panels):
    fig, axes = plots.figure(1, len(panels), width=9.0, height=6.0)
    for ax, (scene, (rows, reference, floor)) in zip(axes, panels.items()):
        seen = set()
        for r in rows:
            name = legend_name(r)
            ax.plot(r["time"], r["error"], linestyle="none", alpha=0.75,
                    label=None if name in seen else name, **point_style(r))
            seen.add(name)
        front = [r for r in rows if r["pareto"]]
        ax.step([r["time"] for r in front], [r["error"] for r in front], where="post", color="tab:red",
                linewidth=1.3, label="Pareto front")
        if floor:
            ax.axhline(floor, color="gray", linestyle="--", label="the reference's error budget (budget.md)")
        ax.set_xscale("log")
        ax.set_yscale("log")
        plots.decorate(ax, "wall time of the solve (s)", f"max tip distance from the solid, 0-{END:g} s (mm)",
                       TITLES[scene])   # the legend beside the panel: a point per configuration, no corner is empty
    return fig


def uncertainty(scene: str) -> float | None:
    """The reference's own uncertainty over 0-END (mm): its error budget (results/reference/budget.md)."""
    value = budget.reference_uncertainty(scene, "neo-hookean", RESULTS, END)
    return None if value is None else 1e3 * value


def report(results):
    out, written, panels, cases = results.output_dir, [], {}, []
    for scene in SCENES:
        rows, unusable, reference = points(results, scene)
        floor = uncertainty(scene)
        notes = [f"Reference: {reference.label}, {reference.source}." if reference else "No stored solid run.",
                 "The reference's own uncertainty over the second, its error budget (results/reference/budget.md): "
                 + ("not measured." if floor is None else f"{floor:.2f} mm; a distance below it is finer than "
                                                          "the reference decides."),
                 "The error is max(|dX|, |dY|) of the tip over the whole second; wall times are those the "
                 "records measured, on a shared 2-core machine with another case running: compare orders "
                 "of magnitude.", ""]
        if unusable:
            notes += ["Runs without an error over the second or a wall time (not drawn):", ""]
            notes += [f"- `{r['label']}` ({r['study']}, {r['source']})" for r in unusable] + [""]
        shown = [c for c, _ in ancf_cases(results, scene)]
        cases += shown
        notes += key_lines(shown) + not_shown(results)
        written += table(rows, scene).write(out / scene.split("_")[0], notes=notes, footer=provenance(results, shown))
        panels[scene] = (rows, reference, floor)
    written.append(plots.save(figure(panels), out / "pareto.png", stamp(results)))
    return written
