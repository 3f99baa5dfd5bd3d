"""Report of the ``modal`` study: natural frequencies of the clamped beam against beam theory.

For each geometry (scene 2, 1 m x 40 x 40 mm; scene 3, 0.35 m x 5 x 7 mm)
and each model -- ANCF with layers across the height, a layer grid, slope
ties, two treatments, the richer sections (42, 54 and 78 coordinates, SPEC
11 and 12: models.prefix_key), and the solid -- the first frequency of
every class of mode (in-plane and out-of-plane bending, torsion, axial; the class from
:mod:`scene.modes`, the same rule in both solvers), its ratio to the analytic
value (:mod:`studies.reports.beam_theory`), the lowest ``cross-section``
mode (a deformation of the section, physical in the solid only far above
these frequencies) and, for ANCF, the highest frequency of the model (what
bounds an explicit step).  ``modal.md``/``.csv``; ``ratios.png`` draws the
ratios class by class (each richer element with its own marker, :func:`marker`).
"""
from __future__ import annotations

from studies.reports import models, plots
from studies.reports.beam_theory import frequencies as analytic
from studies.reports.reporting import Table, write_report

CLASSES = ("in-plane bending", "out-of-plane bending", "torsion", "axial")
NOTES = ["Beam theory: Euler-Bernoulli bending with E = 9kG/(3k+G), G = 2(mu10 + mu01); Saint-Venant "
         "torsion (free warping) with the rectangle's J_t; the axial rod (studies/reports/beam_theory.py). "
         "A class with no mode among the lowest `analysis.modes` is empty. One layer of the 24-coordinate "
         "element is 4G/3 stiff in bending, not E (docs/ancf.md: the small-strain ratio), so its bending "
         "frequencies are 2/3 of Euler-Bernoulli's; layers across the height restore the in-plane ones only."]
#: what a richer element does to these frequencies, where the documentation shows it (said when in the table)
ELEMENT_NOTES = {"42": "bends as beam theory in both planes (docs/ancf.md \"The quadratic section\")"}
#: marker -> its size, so that the markers of the figure look alike in size (a star is thin, a diamond wide)
MARKER_SIZES = {"*": 9, "D": 6, "p": 8}


def notes(found) -> list[str]:
    """:data:`NOTES`, what the prefixes of the models shown mean (models.prefix_key) and what
    :data:`ELEMENT_NOTES` says of the richer elements among them."""
    cases = [r["case"] for r in found]
    said = [f"{models.ELEMENT_NAMES[e][0].upper()}{models.ELEMENT_NAMES[e][1:]} {ELEMENT_NOTES[e]}."
            for e in models.richer_among(cases) if e in ELEMENT_NOTES]
    return [" ".join(filter(None, [NOTES[0], models.prefix_key(cases), *said]))]


def first_of_each_class(result: dict) -> dict[str, float]:
    """The lowest frequency (Hz) of every class among the reported modes."""
    found = {}
    for mode in result["modes"]:
        found.setdefault(mode["class"], mode["frequency_hz"])
    return found


def rows(results, sweeps=("ancf", "solid")) -> list[dict]:
    """A row per converged case of ``sweeps`` (the report's table: the scene's resolution; the
    recommendations add ``ancf-refined``, the same models at twice the elements)."""
    out = []
    for sweep in sweeps:
        for case in results.converged(sweep):
            theory = analytic(case.scene)
            first = first_of_each_class(case.result)
            highest = case.result.get("highest_frequencies_hz") or [None]
            label = (f"ANCF {case.label('model')}" if sweep != "solid" else
                     "solid q2-q1 " + "x".join(map(str, case.scene["reference"]["divisions"])))
            out.append({"geometry": case.label("geometry"), "model": label, "case": case, "theory": theory,
                        "first": first, "cross-section": first.get("cross-section"),
                        "highest": max(highest) if highest[0] is not None else None,
                        "count": len(case.result["modes"])})
    return out


def table(found) -> Table:
    header = ["geometry", "model"]
    for name in CLASSES:
        header += [f"{name} (Hz)", f"{name} / theory"]
    header += ["lowest cross-section mode (Hz)", "highest frequency (Hz)", "DOFs", "wall (s)"]
    t = Table(header, title="Clamped beam: the first frequency of each class of mode against beam theory")
    for geometry in dict.fromkeys(r["geometry"] for r in found):
        theory = next(r["theory"] for r in found if r["geometry"] == geometry)
        t.add([geometry, "beam theory"] + [x for name in CLASSES for x in (theory[name], 1.0)]
              + [None, None, None, None])
        for r in (r for r in found if r["geometry"] == geometry):
            cells = []
            for name in CLASSES:
                f = r["first"].get(name)
                cells += [f, f / r["theory"][name] if f else None]
            t.add([geometry, r["model"], *cells, r["cross-section"], r["highest"], r["case"].result.get("dofs"),
                   r["case"].wall_time_s])
    return t


def marker(case) -> dict:
    """The point keywords of a row's case: open black squares for the solid, the element's own
    marker for a richer ANCF element (plots.RICHER_LOOKS, sized by MARKER_SIZES), dots for the 24-coordinate one."""
    if case.solver != "ancf":
        return {"marker": "s", "markersize": 7, "fillstyle": "none"}
    look = plots.RICHER_LOOKS.get(models.element(case))
    shape = look[1] if look else "o"
    return {"marker": shape, "markersize": MARKER_SIZES.get(shape, 7)}


def offsets(count: int, span: float = 0.8) -> list[float]:
    """x offsets of ``count`` rows around each class's tick, evenly within ``span``, so that the
    rows of one class never reach the next one's however many models the study has."""
    step = span / max(count, 1)
    return [step * (n - (count - 1) / 2) for n in range(count)]


def figure(found):
    geometries = list(dict.fromkeys(r["geometry"] for r in found))
    fig, axes = plots.figure(1, len(geometries), width=6.2, height=4.8)
    for ax, geometry in zip(axes, geometries):
        mine = [r for r in found if r["geometry"] == geometry]
        for n, (r, dx) in enumerate(zip(mine, offsets(len(mine)))):
            shown = [i for i, name in enumerate(CLASSES) if r["first"].get(name)]
            solid = r["case"].solver != "ancf"
            ax.plot([i + dx for i in shown], [r["first"][CLASSES[i]] / r["theory"][CLASSES[i]] for i in shown],
                    linestyle="none", color="black" if solid else f"C{n}", label=r["model"], **marker(r["case"]))
        ax.axhline(1.0, color="gray", linewidth=0.8)
        ax.set_xticks(range(len(CLASSES)), [name.replace(" bending", "\nbending") for name in CLASSES])
        plots.decorate(ax, "mode class (its first mode)", "frequency / beam theory", f"Clamped beam, {geometry}",
                       legend=False)
    plots.figure_legend(fig, axes)
    return fig


def report(results):
    found = rows(results)
    return write_report(results, found, {"modal": table}, figure, notes(found))
