"""Report of the ``cost`` study: what accuracy costs in time (cantilever, NH).

Every NH cantilever configuration that the studies have stored -- this
study's own sweep (many layers, few elements), the 48-element cases of
``cantilever`` and every case of ``convergence`` -- and every stored run of
the solid reference (the records of the study ``reference``: q2-q1,
q2-dpc1, s2-dpc1, q1-dg0 on uniform, graded and along-X meshes up to
[80,2,2] and [48,4,4]) is one point: its tip error against the converged
solid reference (|r - r_ref| / |r_ref| in the X-Y plane), its DOFs and its
wall time (the solve as measured in the case's own process, without the
solid's one-off form compilation: :func:`studies.reports.results.cost_time`).
A case id is a hash of the solver and the scene keys it reads, so a
configuration stored by two studies is counted once; a solid case of a study that repeats a stored run
is left to the stored run.  Nothing is rerun: the other studies' records
are read (:func:`studies.reports.reporting.other_study`), so ``cost`` runs after
them (``main`` orders it so).

``cost.md``/``.csv`` lists them sorted by wall time; ``pareto.png`` plots
error against wall time (log-log; an ANCF point's colour is its treatment, its
marker its layer count or, for the richer elements 42, 54 and 78, its element:
:func:`ancf_marker`) and marks the Pareto front: the
configurations that no other one beats in both time and error.  Errors below
the reference's own uncertainty cannot be ranked against each other (dashed
line), and the solid runs on the meshes the reference was extrapolated from
are marked ("behind the reference"), since their error against it is small by
construction.
"""
from __future__ import annotations

from matplotlib.lines import Line2D

from studies.reports import models, plots
from studies.runner.definition import StudyError
from studies.reports.reference import from_file, stored_runs, stored_twin
from studies.reports.reporting import Table, not_shown, other_study, provenance, stamp
from studies.reports.results import cost_time

SOURCES = ("cantilever", "convergence")
SOLID_MARKERS = {"q2-q1": "o", "q2-dpc1": "s", "s2-dpc1": "D", "q1-dg0": "^", "q1": "v"}


def configurations(results) -> list:
    """Converged NH cantilever cases of this study and of SOURCES, each case id once; a solid
    case that repeats a stored run of the solid reference is left to that run."""
    found = {}
    for study in [results] + [other_study(results, name) for name in SOURCES]:
        for case in (study.converged() if study is not None else []):
            if (case.scene["scene"]["name"] == "cantilever"
                    and case.scene["material"]["model"] == "neo-hookean"
                    and not (case.solver == "reference_fem" and stored_twin(case.scene))):
                found.setdefault(case.case_id, (case, study.name))
    return list(found.values())


def _point(case, study: str, reference) -> dict:
    """One configuration: what it is, its error, DOFs and time, and how to draw it."""
    tip = case.value("tip_displacement")
    row = {"study": study, "case": case.case_id, "error": reference.error(tip), "time": case.cost_time_s,
           "dofs": case.value("dofs"), "record": case}
    if case.solver == "ancf":
        beam, treatment = case.scene["beam"], case.scene["locking"]["treatment"]
        return {**row, "label": f"ANCF {models.describe(case)}, {beam['elements']} el.",
                "kind": f"ANCF {treatment}", "layers": beam["layers"], "element": models.element(case),
                "in_reference": False}
    ref = case.scene["reference"]
    mesh = "x".join(map(str, ref["divisions"])) + (f" g{ref['grading']:.3g}" if ref["grading"] != 1.0 else "")
    return {**row, "label": f"solid {ref['element']} {mesh}", "kind": f"solid {ref['element']}",
            "in_reference": False}


def _stored_point(row: dict, reference) -> dict:
    """One stored run of the solid reference (results/reference/cases/)."""
    return {"study": "reference", "case": row["case_id"],
            "error": reference.error(row["tip"]), "time": cost_time(row), "dofs": row["dofs"],
            "label": f"solid {row['element']} {row['mesh']}" + (f" q{row['quadrature']}" if row["quadrature"] != 4 else ""),
            "kind": f"solid {row['element']}",
            "in_reference": row["sequence"] == "graded" and row["element"] in ("q2-q1", "q2-dpc1")}


def points(results, reference) -> tuple[list[dict], list[dict]]:
    """``(rows that can be drawn, sorted by time, rows without a wall time or an error)``."""
    rows = [_point(case, study, reference) for case, study in configurations(results)]
    rows += [_stored_point(row, reference) for row in stored_runs("neo-hookean") if row["converged"]]
    unusable = [r for r in rows if r["time"] is None or r["error"] is None]
    rows = [r for r in rows if r["time"] is not None and r["error"] is not None]
    rows.sort(key=lambda r: r["time"])
    front = set(plots.pareto_front([(r["time"], r["error"]) for r in rows]))
    for n, row in enumerate(rows):
        row["pareto"] = n in front
    return rows, unusable


def table(rows) -> Table:
    t = Table(["configuration", "error (%)", "DOFs", "wall (s)", "Pareto front", "study", "case"],
              title="Cantilever (NH): tip error against wall time, every stored configuration, sorted by time")
    for r in rows:
        note = " (behind the reference)" if r["in_reference"] else ""
        t.add([r["label"] + note, r["error"], r["dofs"], r["time"], "yes" if r["pareto"] else "",
               r["study"], r["case"]])
    return t


FLOOR = 1e-3   # per cent: errors below are drawn here (log axis)


def ancf_marker(element: str, layers: int) -> dict:
    """The marker keywords of an ANCF point: a richer element's own marker (plots.RICHER_LOOKS: the
    star of the 42-coordinate element, the diamond of the warping section, the pentagon of the cubic
    one) whatever its layers, else the marker of its layer count (plots.MARKERS).  A richer marker
    that is also a layer count's (the warping section's diamond is NoL 4's) is edged in black, so
    that the points, drawn without lines here, still tell the two apart."""
    if element not in plots.RICHER_LOOKS:
        return {"marker": plots.MARKERS.get(layers, "o")}
    marker = plots.RICHER_LOOKS[element][1]
    edge = {"markeredgecolor": "black", "markeredgewidth": 0.9} if marker in plots.MARKERS.values() else {}
    return {"marker": marker, **edge}


def marker_key(rows) -> list[tuple[dict, str]]:
    """``[(marker keywords, legend text)]`` of what the ANCF markers mean, for the elements and layer
    counts among ``rows``: one entry per NoL of the 24-coordinate element, one per richer element."""
    ancf = [r for r in rows if r["kind"].startswith("ANCF")]
    key = [(ancf_marker("24", n), f"ANCF NoL {n}") for n in sorted({r["layers"] for r in ancf
                                                                      if r["element"] == "24"})]
    shown = {r["element"] for r in ancf}
    return key + [(ancf_marker(e, 1), f"ANCF {e}-coordinate element") for e in models.RICHER if e in shown]


def figure(rows, reference):
    """Error against wall time, the Pareto front numbered; the legend and the numbers' key beside the axes."""
    fig, (ax,) = plots.figure(1, 1, width=12.0, height=6.8)
    seen = set()
    for r in rows:
        if r["kind"].startswith("ANCF"):
            kw = {"color": plots.COLOURS.get(r["kind"][5:]), **ancf_marker(r["element"], r["layers"])}
        else:
            kw = {"color": "black", "marker": SOLID_MARKERS.get(r["kind"][6:], "x"), "fillstyle": "none"}
        ax.plot(r["time"], max(r["error"], FLOOR), linestyle="none", markersize=6, alpha=0.8,
                label=None if r["kind"] in seen else r["kind"], **kw)
        seen.add(r["kind"])
    front = [r for r in rows if r["pareto"]]
    ax.step([r["time"] for r in front], [max(r["error"], FLOOR) for r in front], where="post",
            color="tab:red", linewidth=1.5, label="Pareto front")
    for n, r in enumerate(front, 1):
        # Numbers, not names (names overlapped), below-left of the point: no configuration is both
        # faster and more accurate than a point of the front, so that corner holds no data.
        ax.annotate(str(n), (r["time"], max(r["error"], FLOOR)), fontsize=7, xytext=(-3, -3),
                    textcoords="offset points", ha="right", va="top", color="tab:red")
    ax.axhline(max(reference.relative_uncertainty, FLOOR), color="gray", linestyle="--",
               label="reference uncertainty")
    for marker, text in marker_key(rows):
        ax.plot([], [], linestyle="none", color="gray", label=text, **marker)
    ax.set_xscale("log")
    ax.set_yscale("log")
    plots.decorate(ax, "wall time of the solve (s)", "tip error |r - r_ref| / |r_ref| (%)",
                   "Cantilever under self-weight (NH): accuracy against time", legend=False)
    handles, labels = ax.get_legend_handles_labels()
    blank = Line2D([], [], linestyle="none")   # a key line without a symbol
    key = [f"{n}: {r['label']} ({r['error']:.2g} %, {r['time']:.2g} s)" if r["time"] < 100 else
           f"{n}: {r['label']} ({r['error']:.2g} %, {r['time']:.0f} s)" for n, r in enumerate(front, 1)]
    plots.legend_beside(ax, handles=handles + [blank] + [blank] * len(key),
                        labels=labels + ["Pareto front, by number:"] + key)
    return fig


def report(results):
    out = results.output_dir
    reference = from_file("neo-hookean")
    if reference is None:
        raise StudyError("no converged solid reference (results/reference/cantilever_converged.json "
                           "is missing or unreadable); nothing to measure the error against")
    rows, unusable = points(results, reference)
    notes = [f"Reference: X = {reference.value[0]:.5f}, Y = {reference.value[1]:.5f} m, uncertainty "
             f"{reference.relative_uncertainty:.3f} % of |r_ref|; source: {reference.source}.",
             "Rows of study `reference` are the solid reference's own runs (one core each); the others "
             "are case records of the studies named.",
             "Wall times were measured on a shared 2-core machine with other jobs running: compare "
             "orders of magnitude, not per cent. A solid run's time leaves out the compilation of its "
             "forms (once per machine, like the ANCF kernels').", ""] + not_shown(results)
    if unusable:   # never dropped silently
        notes += ["Converged configurations without a wall time or an error (not in the table):", ""]
        notes += [f"- `{r['label']}` (study {r['study']}, case {r['case']})" for r in unusable] + [""]
    cases = [case for case, _ in configurations(results)]
    written = table(rows).write(out / "cost", notes=notes, footer=provenance(results, cases))
    written.append(plots.save(figure(rows, reference), out / "pareto.png", stamp(results)))
    return written
