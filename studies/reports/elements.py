"""Report of the ``elements`` study: the source paper's claim, tested.

The paper compares its three-layer beam with its authors' higher-order element of
42 nodal parameters and says the layers "ensure the quality" of that element at a
lower cost.  Here the models of that claim stand side by side -- one layer of the
42-coordinate element (SPEC 11) and, richer still, of the warping section (SPEC 12,
54 coordinates) and of the cubic section (SPEC 12, 78 coordinates), each with sri and
fbar-linear (:data:`RICHER_MODELS`); NoL 3 and 5 of the 24-coordinate element with
the paper's position ties and with surface-shear ties, the 3 x 3 layer grid -- and
for every quantity the other studies measure, each model's error against the
converged solid, computed by the measure of the study that owns the quantity (its
own function, imported, never copied):

======================================  ===========  =============================================
quantity                                study        error
======================================  ===========  =============================================
static tip (scene 2, 48 el.)            elements     |r - r_ref| / |r_ref| (%), cantilever's
bending stress, pressure at 0.5 L, 0.1 L stresses     e_f of stresses.errors (%; worse side at 0.5 L)
first frequency of each class            modal        f / f_solid - 1 (%), scenes 2 and 3
tip twist, lateral deflection            out_of_plane value / solid - 1 (%), scene 2, small loads
rubber tip, 0-0.5 s and 0-1 s            rubber       max(|dX|, |dY|) from the solid (mm), 30 el.
pendulum tip, 0-0.5 s and 0-1 s          pendulum     the same, 16 el. (the ``elements`` sweep)
seeded whip's largest |Z|                whip         max |Z_tip| over the second (mm)
range of J at A (pendulum)               pendulum     min and max of J_A over the second, 4 el.
======================================  ===========  =============================================

with the coordinates (free DOFs) and the wall time of the static Table-1 solve of
this study's own sweep, which runs every compared model on one machine in one go.
A model a study does not run is a dash (and the table says where it is missing);
nothing is rerun.  ``claim.md``/``.csv`` (quantities as rows, models as columns).
"""
from __future__ import annotations

from dataclasses import dataclass

from studies.reports import models, modal, out_of_plane_statics, stresses
from studies.reports.reference import from_file
from studies.reports.refinement import planar_distance
from studies.reports.reporting import Table, other_study, provenance
from studies.reports.series import from_case, out_of_plane, stored_solid_runs


@dataclass(frozen=True)
class Model:
    """A compared configuration, by what it is (its resolved scene), whatever a study labels it."""

    name: str
    element: str = "linear-section"
    treatment: str = "sri"
    layers: int = 1
    layers_z: int = 1
    continuity: str = "position"

    def matches(self, case) -> bool:
        beam = case.scene["beam"]
        return (case.solver == "ancf" and beam.get("element", "linear-section") == self.element
                and case.scene["locking"]["treatment"] == self.treatment and beam["layers"] == self.layers
                and beam["layers_z"] == self.layers_z
                and (beam["layers"] * beam["layers_z"] == 1 or beam["continuity"] == self.continuity))


#: element label ("42", "54", "78") -> its ``beam.element`` (the inverse of models.ELEMENT_LABELS)
SECTIONS = {label: element for element, label in models.ELEMENT_LABELS.items()}
#: the treatments each richer element is compared with, one layer of it
RICHER_TREATMENTS = ("sri", "fbar-linear")
#: one layer of each richer element with each of RICHER_TREATMENTS, named as models.describe names it
RICHER_MODELS = tuple(Model(f"{label}: {treatment} NoL 1", SECTIONS[label], treatment)
                      for label in models.RICHER for treatment in RICHER_TREATMENTS)
MODELS = RICHER_MODELS + (
    Model("sri NoL 3", layers=3),
    Model("fbar-constant NoL 3", treatment="fbar-constant", layers=3),
    Model("sri NoL 5", layers=5),
    Model("sri NoL 3, surface-shear ties", layers=3, continuity="surface-shear"),
    Model("sri NoL 5, surface-shear ties", layers=5, continuity="surface-shear"),
    Model("sri grid 3x3", layers=3, layers_z=3),
    Model("sri NoL 1 (24 coordinates)"),
)


def find(study, model: Model, **scene):
    """The one converged case of ``study`` of this model whose scene has these values
    (``beam.elements`` = 48 as ``beam__elements=48``), or None."""
    if study is None:
        return None
    found = []
    for case in study.converged():
        if not model.matches(case):
            continue
        if all(_get(case.scene, key) == value for key, value in scene.items()):
            found.append(case)
    return found[0] if len(found) == 1 else None if not found else min(found, key=lambda c: c.case_id)


def _get(scene, key):
    node = scene
    for part in key.split("__"):
        node = node.get(part) if isinstance(node, dict) else None
    return node


def static_rows(results, reference) -> list:
    rows = [("coordinates (free, Table-1 cantilever)", {}), ("static solve, wall (s)", {}),
            ("static tip error (%)", {})]
    for model in MODELS:
        case = find(results, model, beam__elements=48)
        if case is None:
            continue
        rows[0][1][model.name] = case.value("dofs")
        rows[1][1][model.name] = case.wall_time_s
        rows[2][1][model.name] = reference.error(case.value("tip_displacement")) if reference else None
    return rows


def stress_rows(results) -> list:
    study = other_study(results, "stresses")
    solid = study.one("solid", mesh=stresses.REFERENCE_MESH) if study is not None else None
    measures = {"bending stress at 0.5 L, e_sigma_nn (%)": (("0p5L_minus", "0p5L_plus"), "sigma_nn"),
                "pressure at 0.5 L, e_p (%)": (("0p5L_minus", "0p5L_plus"), "p"),
                "bending stress at 0.1 L, e_sigma_nn (%)": (("0p1L",), "sigma_nn"),
                "pressure at 0.1 L, e_p (%)": (("0p1L",), "p")}
    rows = []
    for name, (stations, quantity) in measures.items():
        values = {}
        for model in MODELS:
            case = find(study, model, beam__elements=48, scene__name="cantilever")
            if case is not None and solid is not None:
                errors = [stresses.errors(case.result, solid.result, st)[quantity] for st in stations]
                values[model.name] = 100.0 * max(errors)
        rows.append((name, values))
    return rows


def modal_rows(results) -> list:
    study = other_study(results, "modal")
    found = modal.rows(study) if study is not None else []
    rows = []
    for geometry in ("scene 2", "scene 3"):
        solid = next((r for r in found if r["geometry"] == geometry and r["model"].startswith("solid")), None)
        for kind in ("in-plane bending", "out-of-plane bending", "torsion"):
            values = {}
            for model in MODELS:
                r = next((r for r in found if r["geometry"] == geometry and not r["model"].startswith("solid")
                          and model.matches(r["case"])), None)
                f, f_solid = (r or {}).get("first", {}).get(kind), (solid or {}).get("first", {}).get(kind)
                if f and f_solid:
                    values[model.name] = 100.0 * (f / f_solid - 1.0)
            rows.append((f"first {kind} frequency, {geometry}, vs solid (%)", values))
    return rows


def out_of_plane_rows(results) -> list:
    study = other_study(results, "out_of_plane")
    found = out_of_plane_statics.rows(study) if study is not None else []
    rows = []
    for load, kind, name in (("twist, small", "twist", "tip twist"), ("lateral, small", "lateral",
                                                                        "lateral deflection")):
        values = {}
        for model in MODELS:
            r = next((r for r in found if r["geometry"] == "scene 2" and r["load"] == load
                      and r["case"].solver == "ancf" and model.matches(r["case"])), None)
            if r is not None and r["solid"]:
                values[model.name] = 100.0 * (r["values"][kind] / r["solid"][kind] - 1.0)
        rows.append((f"{name}, scene 2, small load, vs solid (%)", values))
    return rows


def dynamic_rows(results, study_name: str, scene: str, key: str, elements: int, rtol: float, title: str) -> list:
    """The tip's distance from the solid reference over 0-0.5 and 0-1 s of the runs at the
    study's own tolerance ``rtol`` (its sweeps' ``analysis.rtol``)."""
    study = other_study(results, study_name)
    solids = stored_solid_runs(scene, "neo-hookean")
    rows = [(f"{title} tip, 0-{t:g} s, vs solid (mm)", {}) for t in (0.5, 1.0)]
    for model in MODELS:
        case = find(study, model, beam__elements=elements, material__model="neo-hookean",
                    analysis__adaptive=True, analysis__end_time=1.0, analysis__rtol=rtol)
        if case is None or not solids:
            continue
        run = from_case(case, model.name)
        for (_, values), until in zip(rows, (0.5, 1.0)):
            d = planar_distance(run, solids[0], key, until)
            values[model.name] = None if d is None else 1e3 * d
    return rows


def whip_rows(results) -> list:
    study = other_study(results, "whip")
    values = {}
    for model in MODELS:
        case = find(study, model, analysis__end_time=1.0, material__model="neo-hookean")
        if case is not None:
            values[model.name] = 1e3 * out_of_plane(from_case(case, model.name))[0]
    solid = study.converged("solid") if study is not None else []
    note = (f" (solid: {1e3 * out_of_plane(from_case(solid[0], 'solid'))[0]:.2g})" if solid else "")
    return [(f"seeded whip, max |Z_tip| over 1 s (mm){note}", values)]


def jacobian_rows(results) -> list:
    study = other_study(results, "pendulum")
    low, high = {}, {}
    for model in MODELS:
        case = find(study, model, beam__elements=4, material__model="neo-hookean", analysis__end_time=1.0,
                    analysis__rtol=1e-6)
        if case is not None:
            j = from_case(case, model.name).values("J_A")
            low[model.name], high[model.name] = float(j.min()), float(j.max())
    return [("pendulum J at A, min (4 el.)", low), ("pendulum J at A, max (4 el.)", high)]


def claim_table(rows) -> Table:
    t = Table(["quantity", *(m.name for m in MODELS)],
              title="The paper's claim: layers of the 24-coordinate element against one layer of the richer "
                    f"elements ({', '.join(models.RICHER)} coordinates), quantity by quantity "
                    "(error against the converged solid)")
    for name, values in rows:
        t.add([name, *(values.get(m.name) for m in MODELS)])
    return t


def richer_key() -> str:
    """What the prefixed columns are: one layer of each richer element, named as
    models.ELEMENT_NAMES names it (every one, run or not: the table has a column for each)."""
    named = "; ".join(f"`{label}: ...` one layer of {models.ELEMENT_NAMES[label]}" for label in models.RICHER)
    return f"Columns {named}; the others the 24-coordinate element."


def report(results):
    reference = from_file("neo-hookean")
    rows = static_rows(results, reference)
    rows += stress_rows(results) + modal_rows(results) + out_of_plane_rows(results)
    rows += dynamic_rows(results, "rubber", "rubber_cantilever", "tip_displacement", 30, 1e-5, "rubber")
    rows += dynamic_rows(results, "pendulum", "pendulum", "tip", 16, 1e-6, "pendulum (16 el.)")
    rows += whip_rows(results) + jacobian_rows(results)
    missing = [f"- {name}: not run for {', '.join(m.name for m in MODELS if m.name not in values)}"
               for name, values in rows if len(values) < len(MODELS)]
    notes = ["Errors: each study's own measure (module docstring of studies/reports/elements.py); a dash is a "
             "model the study does not run (listed below). The static wall times are this study's own sweep, "
             "run one case at a time.", "", richer_key(), "",
             "Not run (the study that would have to add the case):", "", *missing]
    shown = [c for m in MODELS for c in [find(results, m, beam__elements=48)] if c is not None]
    return claim_table(rows).write(results.output_dir / "claim", notes=notes, footer=provenance(results, shown))
