"""Report of the ``cantilever`` study: the ANCF tip beside the converged solid (SPEC 6 scene 2).

For each element (24 coordinates; 42 with the quadratic section of SPEC 11; 54,
the warping section, and 78, the cubic section, of SPEC 12: the sweeps ``ancf``,
``ancf-42``, ``ancf-54`` and ``ancf-78``, :data:`SWEEPS`), material (NH, MR),
treatment and layer count NoL the table gives the ANCF tip displacement (X, Y) = r(L, 0, 0) - (L, 0, 0)
at 48 elements per layer, its difference from the solid reference in per cent of that
component, and the error |tip - reference| / |reference| in the (X, Y)
plane, which is what the figures and the other studies use.  The reference
and its uncertainty come from :mod:`studies.reports.reference`; the table says which
source it was.  A difference smaller than the reference's own uncertainty
cannot be told from zero: the table marks it.

Written to ``results/cantilever/``: ``tip.md``/``.csv`` (the main table),
``solid.md``/``.csv`` (the study's own solid runs, each beside the solid
reference's own run on the same mesh: the study reproduces the reference's
levels), ``tip_error.png`` (a row of panels per element) and the 3D picture ``deformed.png``
(:mod:`studies.reports.picture`).
"""
from __future__ import annotations

import numpy as np

from studies.reports import models, picture, plots
from studies.reports.reference import from_file, model_of, stored_twin
from studies.reports.reporting import Table, not_shown, outcome, percent, provenance, stamp


def _within(delta, reference, component) -> str:
    """'yes' when |ANCF - reference| is inside the reference's uncertainty in that component."""
    if delta is None:
        return "-"
    return "yes" if abs(delta) <= reference.uncertainty[component] else "no"


def references(results, sweep="ancf") -> dict:
    """``{material label: Reference}`` for the materials of ``sweep``."""
    found = {}
    for material in results.labels(sweep, "material"):
        ref = from_file(model_of(results, sweep, material))
        if ref is not None:
            found[material] = ref
    return found


#: the element of each ANCF sweep (studies/definitions/cantilever.toml): ``ancf`` the 24-coordinate
#: element, ``ancf-42``, ``ancf-54``, ``ancf-78`` the richer ones (models.RICHER)
SWEEPS = {"ancf": "24", **{f"ancf-{element}": element for element in models.RICHER}}


def element_key(elements) -> list[str]:
    """The note that says what the ``element`` column's richer labels are, for those of
    ``elements`` the table shows (none: no note), in the words of models.ELEMENT_NAMES."""
    shown = set(elements)
    named = [f"{e} {models.ELEMENT_NAMES[e]}" for e in models.RICHER if e in shown]
    if not named:
        return []
    return [f"Element: the coordinates per element; 24 is the standard ANCF beam element, {', '.join(named)}.", ""]


def tip_table(results, refs) -> tuple[Table, list]:
    """A row for every case of the ANCF sweeps; one without a value says why in ``status``."""
    table = Table(["element", "material", "treatment", "NoL", "tip X (m)", "dX (%)", "tip Y (m)", "dY (%)",
                   "error (%)", "inside ref. uncertainty (X, Y)", "DOFs", "Newton it.", "wall (s)", "status"],
                  title="Cantilever under self-weight: ANCF tip (48 elements per layer) against the solid")
    shown = []
    for sweep, element in SWEEPS.items():
        for material in results.labels(sweep, "material"):
            ref = refs.get(material)
            for treatment in results.labels(sweep, "treatment"):
                for layers in results.labels(sweep, "layers"):
                    case, status = outcome(results, sweep, material=material, treatment=treatment, layers=layers)
                    if case is None:
                        if status:
                            table.add([element, material, treatment, layers] + [None] * 9 + [status])
                        continue
                    x, y, _ = case.value("tip_displacement")
                    dx = dy = err = None
                    inside = "-"
                    if ref is not None:
                        dx, dy, err = percent(x, ref.value[0]), percent(y, ref.value[1]), ref.error((x, y))
                        inside = f"{_within(x - ref.value[0], ref, 0)}, {_within(y - ref.value[1], ref, 1)}"
                    table.add([element, material, treatment, layers, x, dx, y, dy, err, inside,
                               case.value("dofs"), case.value("newton_iterations"), case.wall_time_s, status])
                    shown.append(case)
    return table, shown


def reference_notes(refs) -> list[str]:
    if not refs:
        return ["No solid reference: `results/reference/cantilever_converged.json` is missing or unreadable "
                "(`python -m studies reference` writes it from the solid's records)."]
    lines = ["Solid reference (dX, dY, error: ANCF minus reference, per cent of the reference):", ""]
    for material, ref in refs.items():
        lines.append(f"- {material}: X = {ref.value[0]:.5f} +- {ref.uncertainty[0]:.1e} m, "
                     f"Y = {ref.value[1]:.5f} +- {ref.uncertainty[1]:.1e} m "
                     f"(+- {100 * ref.uncertainty[0] / abs(ref.value[0]):.2f} %, "
                     f"{100 * ref.uncertainty[1] / abs(ref.value[1]):.2f} %); source: {ref.source}")
    return lines


def solid_table(results, refs) -> tuple[Table, list]:
    table = Table(["material", "element", "mesh", "tip X (m)", "tip Y (m)", "DOFs", "Newton it.", "wall (s)",
                   "|d| to the reference's own run on this mesh (m)", "|d| to the converged reference (m)"],
                  title="Cantilever: the solid runs of this study (graded towards the clamp)")
    cases = results.converged("reference")
    for case in cases:
        x, y, _ = case.value("tip_displacement")
        twin = stored_twin(case.scene)
        ref = refs.get(case.label("material"))
        ref_mesh = case.scene["reference"]
        table.add([case.label("material"), ref_mesh["element"],
                   "x".join(map(str, ref_mesh["divisions"])) + f" g{ref_mesh['grading']:.3g}", x, y,
                   case.value("dofs"), case.value("newton_iterations"), case.wall_time_s,
                   None if twin is None or twin["tip"] is None else float(np.hypot(x - twin["tip"][0], y - twin["tip"][1])),
                   None if ref is None else ref.distance((x, y))])
    return table, cases


def drawn_sweeps(results) -> dict:
    """The sweeps of :data:`SWEEPS` with a converged case, each with its element: a row of
    ``tip_error.png`` each (an element with no record yet has no empty row)."""
    return {sweep: element for sweep, element in SWEEPS.items() if results.converged(sweep)}


def error_figure(results, refs):
    """Bars of the error per treatment, one bar per NoL, one panel per material and element
    (a row per element of :func:`drawn_sweeps`; log scale, the same for all panels)."""
    materials = [m for m in results.labels("ancf", "material") if m in refs]
    sweeps = drawn_sweeps(results)
    fig, axes = plots.figure(max(len(sweeps), 1), max(len(materials), 1), width=6.0, sharey=True)
    cols = max(len(materials), 1)
    for row, (sweep, element) in enumerate(sweeps.items()):
        treatments = results.labels(sweep, "treatment")
        layers = results.labels(sweep, "layers")
        width = 0.8 / len(layers)
        for ax, material in zip(axes[row * cols:(row + 1) * cols], materials):
            ref = refs[material]
            for n, nol in enumerate(layers):
                heights = []
                for treatment in treatments:
                    case = results.one(sweep, material=material, treatment=treatment, layers=nol)
                    heights.append(ref.error(case.value("tip_displacement")) if case else np.nan)
                ax.bar(np.arange(len(treatments)) + (n - (len(layers) - 1) / 2) * width, heights, width,
                       label=f"NoL {nol}", color=plots.COLOURS["solid"],
                       alpha=0.3 + 0.7 * n / max(len(layers) - 1, 1))
            ax.axhline(ref.relative_uncertainty, color="tab:red", linestyle="--",
                       label="reference uncertainty")
            ax.set_yscale("log")
            ax.set_xticks(range(len(treatments)), treatments, rotation=30, ha="right")
            plots.decorate(ax, "treatment", "tip error |r - r_ref| / |r_ref| (%)",
                           f"{material}: {element}-coordinate element, 48 el. per layer", fontsize=9)
    return fig


def report(results):
    out = results.output_dir
    refs = references(results)
    written = []
    table, shown = tip_table(results, refs)
    notes = element_key(models.element(case) for case in shown) + reference_notes(refs) + [""]
    written += table.write(out / "tip", notes=notes + not_shown(results, *SWEEPS),
                           footer=provenance(results, shown))
    table, solid = solid_table(results, refs)
    written += table.write(out / "solid", notes=not_shown(results, "reference"),
                           footer=provenance(results, solid))
    if refs:
        written.append(plots.save(error_figure(results, refs), out / "tip_error.png", stamp(results)))
    written += picture.cantilever_picture(results, out / "deformed.png", source=stamp(results))
    return written

