"""What each quantity of the recommendation table is, and every stored run's error in it.

A :class:`Quantity` is one thing a user of a soft-beam simulation asks for --
the static tip, a stress, a frequency, the tip over a whip -- with the study
that owns it, its error measure, its scale and one :class:`Point` per stored
run that measures it: the run's error against the converged solid divided by
the scale, its wall time and DOFs.  The measure is always the owning study's
own (its report's function, imported here; one definition, not a copy):

=====================================  ============  ==========================================  ==================================
quantity                               owner         error                                       scale
=====================================  ============  ==========================================  ==================================
static tip (scene 2)                   cost          |r - r_ref| in X-Y (cost.points)            |r_ref|
sigma_nn at 0.5 L, 0.1 L; p; sigma_nt  stresses      max_points |f - f_solid| (stresses.errors;  max |f_solid| over the height
                                                     at 0.5 L the worse side, or the mean of
                                                     both sides' profiles)
section resultants' balance            stresses      max over sections of the force and          m g beyond the station and its
                                                     moment residuals (stresses.equilibrium)     moment (the residuals' own)
first frequency of each mode class     modal         |f - f_solid|                               f_solid
tip twist, lateral deflection          out_of_plane  |v - v_solid| (the finest solid mesh)       |v_solid|
rubber / pendulum tip over 0-T         dynamic_cost  max_t max(|dX|, |dY|) (dynamic_cost.points) max_t max(|X - X0|, |Y - Y0|) of
                                                                                                 the solid over 0-T
J at A in the pendulum                 pendulum      the larger of |min J - min J_solid| and     1 (J itself: 1 % is J off by 0.01)
                                                     |max J - max J_solid| over 0-1 s
seeded whip, max |Z_tip| over 0-1 s    whip          | max|Z| - max|Z|_solid |                   max |Z|_solid (the solid's own
                                                                                                 answer to the seed)
=====================================  ============  ==========================================  ==================================

A solid run is a point too, against the same reference, unless it is the
reference itself (its error is not known from the records; the reference's
own uncertainty is the distance of the nearest solid run).  The wall times are
each record's own, measured on shared machines: orders of magnitude.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from studies.reports import (cost, dynamic_cost, modal, models, out_of_plane_statics, pendulum, stress_refinement,
                             stresses, whip)
from studies.reports.budget import reference_uncertainty
from studies.reports.reference import RESULTS, from_file
from studies.reports.reporting import other_study
from studies.reports.results import cost_time
from studies.reports.series import from_case, stored_solid_runs


@dataclass(frozen=True)
class Point:
    """One stored run of a quantity: its error as a fraction of the quantity's scale."""

    label: str                 # the configuration, as the table names it
    error: float               # |error| / scale
    time: float | None         # the solve's wall time (s), the record's own
    dofs: int | None
    solid: bool
    model: str = ""            # the configuration without its resolution (the refinement check)
    elements: int = 0          # its resolution along the beam (ANCF), to order a model's runs
    case: object = field(default=None, compare=False, repr=False)   # the record, for the provenance


@dataclass(frozen=True)
class Quantity:
    name: str
    owner: str                 # the study whose measure it is (and that would add a run)
    measure: str
    scale: str                 # what 100 % is, with its value
    points: tuple[Point, ...]
    reference: str = ""        # the solid run the errors are taken against
    caveat: str = ""           # what the measure alone cannot tell
    budgeted: bool = False             # the reference has an error budget (results/reference/budget.md)
    uncertainty: float | None = None   # that budget / scale (None: a part of it is not measured)


def ancf_point(case, error: float, dynamic: bool = False) -> Point:
    """The point of an ANCF case: named by element, layers, ties, treatment, elements (and, in
    dynamics, the integrator and how it stepped: ``generalized-alpha rtol 1e-05``)."""
    steps = f", {case.scene['analysis']['integrator']} {dynamic_cost.stepping(case)}" if dynamic else ""
    n, model = case.scene["beam"]["elements"], models.describe(case)
    return Point(f"{model}, {n} el.{steps}", error, case.cost_time_s, case.result.get("dofs"), False,
                 model + steps, n, case)


def solid_point(label: str, error: float, time, dofs, case=None) -> Point:
    return Point(label, error, time, dofs, True, label, 0, case)


# -- statics --------------------------------------------------------------------------------------

def static_tip(root) -> list[Quantity]:
    study, reference = other_study(root, "cost"), from_file("neo-hookean")
    if study is None or reference is None:
        return []
    rows, _ = cost.points(study, reference)
    points = [ancf_point(r["record"], r["error"] / 100.0) if r.get("record") and r["record"].solver == "ancf"
              else solid_point(r["label"] + (" (behind the reference)" if r["in_reference"] else ""),
                               r["error"] / 100.0, r["time"], r["dofs"], r.get("record"))
              for r in rows]
    scale = float(np.hypot(*reference.value[:2]))
    return [Quantity("static tip, Table-1 cantilever (NH)", "cost", "|r - r_ref| in the X-Y plane",
                     f"|r_ref| = {scale:.4g} m", tuple(points),
                     f"the converged solid (results/reference/cantilever_converged.json, uncertainty "
                     f"{reference.relative_uncertainty:.2g} %)")]


#: (name, stations, quantity, recovered): the stress rows; a station list's worse side counts.  The
#: recovered rows read the recovered stress of the ``recovered`` sweep's runs (docs/ancf.md "Stresses"),
#: nearly one-valued at a node, so their worse side is the only one given
STRESS_ROWS = (("bending stress sigma_nn at 0.5 L (NH)", ("0p5L_minus", "0p5L_plus"), "sigma_nn", False),
               ("bending stress sigma_nn at 0.5 L, mean of the node's two sides (NH)", ("0p5L_mean",), "sigma_nn",
                False),
               ("pressure p at 0.5 L, mean of the node's two sides (NH)", ("0p5L_mean",), "p", False),
               ("bending stress sigma_nn at 0.1 L (NH)", ("0p1L",), "sigma_nn", False),
               ("pressure p at 0.5 L (NH)", ("0p5L_minus", "0p5L_plus"), "p", False),
               ("pressure p at 0.1 L (NH)", ("0p1L",), "p", False),
               ("shear stress sigma_nt at 0.1 L (NH)", ("0p1L",), "sigma_nt", False),
               ("bending stress sigma_nn at 0.5 L, recovered (NH)", ("0p5L_minus", "0p5L_plus"), "sigma_nn", True),
               ("pressure p at 0.5 L, recovered (NH)", ("0p5L_minus", "0p5L_plus"), "p", True),
               ("bending stress sigma_nn at 0.1 L, recovered (NH)", ("0p1L",), "sigma_nn", True),
               ("pressure p at 0.1 L, recovered (NH)", ("0p1L",), "p", True),
               ("shear stress sigma_nt at 0.1 L, recovered (NH)", ("0p1L",), "sigma_nt", True))


RECOVERED_CAVEAT = ("The ANCF runs report it as lines of quantity \"stress-recovered\" (docs/ancf.md \"Stresses\"), "
                    "which a scene asks for beside its settings")


def stress_quantities(root) -> list[Quantity]:
    study = other_study(root, "stresses")
    reference = study.one("solid", mesh=stresses.REFERENCE_MESH) if study is not None else None
    if reference is None:
        return []
    ancf, recovered = _ancf(study), study.converged(stress_refinement.RECOVERED_SWEEP)
    solids = [c for c in study.converged("solid") if c.case_id != reference.case_id]
    stations = {st for _, names, _, _ in STRESS_ROWS for st in names}

    def with_mean(result):                  # the node's mean side, 0p5L_mean (stress_refinement)
        return stress_refinement.with_node_mean(result, stress_refinement.NODE)
    solid = with_mean(reference.result)
    per_case = {(c.case_id, kind): {st: stresses.errors(with_mean(c.result), solid, st, kind) for st in stations}
                for cases, kind in ((ancf + solids, False), (recovered, True)) for c in cases}
    found = []
    for name, names, quantity, kind in STRESS_ROWS:
        points = []
        for case in (recovered if kind else ancf) + solids:
            e = [per_case[case.case_id, kind and case.solver == "ancf"][st][quantity] for st in names]
            if None in e:
                continue
            points.append(ancf_point(case, max(e)) if case.solver == "ancf" else
                          solid_point(f"solid {case.label('mesh')}", max(e), case.cost_time_s,
                                      case.result.get("dofs"), case))
        of = f"recovered {quantity}" if kind else quantity
        found.append(Quantity(name, "stresses", f"max over the 21 points of |{of} - {quantity}_solid| "
                              "(the worse side at a node)", f"max |{quantity}_solid| through the height",
                              tuple(points), f"solid {stresses.REFERENCE_MESH}", RECOVERED_CAVEAT if kind else ""))
    return found + [_balance(study)]


def _ancf(study) -> list:
    """Every ANCF run of the stresses study, each case once: its 48-element sweeps, the refinement
    and the ``*-refined`` twins of every sweep, and the runs that confirm a model further (the robust
    rule, studies/reports/robust.py)."""
    sweeps = (*stresses.ANCF_SWEEPS, stress_refinement.SWEEP, *(f"{s}-refined" for s in stresses.ANCF_SWEEPS),
              *stresses.CONFIRMING_SWEEPS)
    return list({c.case_id: c for sweep in sweeps for c in study.converged(sweep)}.values())


def _balance(study) -> Quantity:
    """The section resultants against statics of the run's own deformed beam (no solid needed)."""
    points = []
    for sweep, cases in (("solid", study.converged("solid")), ("ancf", _ancf(study))):
        for case in cases:
            gravity = case.scene["gravity"]["acceleration"]
            residuals = [max(stresses.equilibrium(s, gravity)) for name, s in case.result.get("sections", {}).items()
                         if name != f"section_{stresses.CLAMP}"]   # away from the clamp, as the study reads it
            if not residuals:
                continue
            points.append(solid_point(f"solid {case.label('mesh')}", max(residuals), case.cost_time_s,
                                      case.result.get("dofs"), case) if sweep == "solid"
                          else ancf_point(case, max(residuals)))
    return Quantity("section resultants' balance (NH)", "stresses",
                    "the larger of |N - m g| and |M - (c - r_c) x m g| at the worst section from 0.1 L on",
                    "m g beyond the section, |(c - r_c) x m g|", tuple(points), "statics of the run's own beam")


# -- the clamped beam's frequencies and its out-of-plane statics ----------------------------------

def modal_quantities(root) -> list[Quantity]:
    study = other_study(root, "modal")
    found = modal.rows(study, ("ancf", "ancf-refined", "solid")) if study is not None else []
    out = []
    for geometry in dict.fromkeys(r["geometry"] for r in found):
        mine = [r for r in found if r["geometry"] == geometry]
        solids = sorted((r for r in mine if r["model"].startswith("solid")), key=lambda r: r["case"].result["dofs"])
        if not solids:
            continue
        reference = solids[-1]
        for kind in modal.CLASSES:
            f_ref = reference["first"].get(kind)
            if not f_ref:
                continue
            points = []
            for r in mine:
                f = r["first"].get(kind)
                if f is None or r is reference:
                    continue
                e = abs(f / f_ref - 1.0)
                points.append(solid_point(r["model"], e, r["case"].cost_time_s, r["case"].result["dofs"], r["case"])
                              if r["model"].startswith("solid") else ancf_point(r["case"], e))
            out.append(Quantity(f"first {kind} frequency, {geometry}", "modal", "|f - f_solid|",
                                f"f_solid = {f_ref:.4g} Hz", tuple(points), reference["model"]))
    return out


def out_of_plane_quantities(root) -> list[Quantity]:
    study = other_study(root, "out_of_plane")
    if study is None:
        return []
    out = []
    for geometry, (ancf, solid) in out_of_plane_statics.GEOMETRIES.items():
        meshes = study.labels(solid, "mesh")
        for load in study.labels(ancf, "load"):
            reference = study.one(solid, load=load, mesh=meshes[-1])
            if reference is None:
                continue
            kind = "twist" if load.startswith("twist") else "lateral"
            v_ref = out_of_plane_statics.measured(reference)[kind]
            points = []
            for sweep in (ancf, f"{ancf}-refined", solid):
                for case in study.converged(sweep, load=load):
                    if case.case_id == reference.case_id:
                        continue
                    e = abs(out_of_plane_statics.measured(case)[kind] / v_ref - 1.0)
                    points.append(ancf_point(case, e) if sweep != solid else
                                  solid_point(f"solid q2-q1 {case.label('mesh')}", e, case.cost_time_s,
                                              case.result.get("dofs"), case))
            name = "tip twist" if kind == "twist" else "lateral tip deflection"
            unit = "rad" if kind == "twist" else "m"
            out.append(Quantity(f"{name}, {geometry}, {load.split(', ')[1]} load", "out_of_plane",
                                f"|{kind} - {kind}_solid|", f"|{kind}_solid| = {abs(v_ref):.4g} {unit}",
                                tuple(points), f"solid q2-q1 {meshes[-1]}"))
    return out


# -- dynamics --------------------------------------------------------------------------------------

DYNAMIC_SPANS = (0.5, 1.0)   # s
DYNAMIC_TITLES = {"rubber_cantilever": "rubber cantilever tip", "pendulum": "pendulum tip"}


def motion_scale(run, key: str, end: float) -> float:
    """max over 0-``end`` of max(|X - X0|, |Y - Y0|) of a run's tip: the size of the motion."""
    t, r = run.times(), run.values(key)
    inside = t <= end + 1e-12
    return float(np.abs(r[inside, :2] - r[0, :2]).max())


def dynamic_tip(study, scene: str, key: str, end: float) -> Quantity | None:
    """The tip of a dynamic scene over 0-``end``: every point of the ``dynamic_cost`` study,
    with the reference's own error budget over the span (results/reference/budget.md)."""
    rows, _, reference = dynamic_cost.points(study, scene, end)
    if reference is None:
        return None
    scale = motion_scale(reference, key, end)
    budget = reference_uncertainty(scene, "neo-hookean", RESULTS, end)
    points = [solid_point(r["label"], 1e-3 * r["error"] / scale, r["time"], r["dofs"], r["record"].case)
              if r["kind"] == "solid" else ancf_point(r["record"], 1e-3 * r["error"] / scale, dynamic=True)
              for r in rows]
    return Quantity(f"{DYNAMIC_TITLES[scene]} over 0-{end:g} s (NH)", "dynamic_cost",
                    "max over t of max(|dX|, |dY|) of the tip",
                    f"the solid tip's largest excursion, {1e3 * scale:.0f} mm", tuple(points), reference.label,
                    budgeted=True, uncertainty=None if budget is None else budget / scale)


def dynamic_quantities(root) -> list[Quantity]:
    study = other_study(root, "dynamic_cost")
    found = [dynamic_tip(study, scene, key, end) for scene, (_, key) in dynamic_cost.SCENES.items()
             for end in DYNAMIC_SPANS] if study is not None else []
    return [q for q in found if q is not None]


J_END = 1.0   # s: the J range is taken over the whole second


def j_range_error(run, reference) -> float | None:
    """The larger of the differences of the minimum and of the maximum of J at A over 0-1 s."""
    if run.times()[-1] < J_END - 1e-9 or "J_A" not in run.result["time_series"]:
        return None
    (low, high), (low_ref, high_ref) = pendulum.J_range(run, "J_A"), pendulum.J_range(reference, "J_A")
    return max(abs(low - low_ref), abs(high - high_ref))


def jacobian_quantity(root) -> list[Quantity]:
    study = other_study(root, "dynamic_cost")
    solids = stored_solid_runs("pendulum", "neo-hookean")
    if study is None or not solids:
        return []
    reference, points = solids[0], []
    for case, _ in dynamic_cost.ancf_cases(study, "pendulum"):
        e = j_range_error(from_case(case, ""), reference)
        if e is not None:
            points.append(ancf_point(case, e, dynamic=True))
    for run in solids[1:]:
        e = j_range_error(run, reference) if run.result.get("converged") else None
        if e is not None:
            points.append(solid_point(run.label, e, cost_time(run.result), run.result.get("dofs"), run.case))
    low, high = pendulum.J_range(reference, "J_A")
    return [Quantity("J at A in the pendulum, its range over 0-1 s (NH)", "pendulum",
                     "max(|min J - min J_solid|, |max J - max J_solid|)",
                     f"1 (the solid's J at A: {low:.4f} to {high:.4f})", tuple(points), reference.label,
                     "J alone does not tell a locked model from a right one: `full` integration keeps J at 1 by "
                     "locking; read this row with the pendulum tip's")]


def whip_quantity(root) -> list[Quantity]:
    study = other_study(root, "whip")
    found = whip.pairs(study) if study is not None else []
    solids = [seeded for label, seeded, _ in found if label.startswith("solid")]
    if not solids:
        return []

    def largest_z(run) -> float:
        t = run.times()
        return float(np.abs(run.values("tip_displacement", 2)[t <= 1.0 + 1e-9]).max())

    z_ref = largest_z(solids[0])
    seeded = [s for label, s, _ in found if not label.startswith("solid")]
    seeded += [from_case(case, "seeded") for case in study.converged("refined")]   # the closest models refined
    points = [ancf_point(s.case, abs(largest_z(s) - z_ref) / z_ref, dynamic=True)
              for s in seeded if s.times()[-1] >= 1.0 - 1e-9]
    return [Quantity("seeded whip's out-of-plane response, max |Z_tip| over 0-1 s (NH)", "whip",
                     "| max|Z| - max|Z|_solid |", f"max |Z|_solid = {z_ref:.3g} m (the seed: 1e-6 rad)",
                     tuple(points), f"solid {solids[0].case.label('mesh')}")]


PRODUCERS = (static_tip, stress_quantities, modal_quantities, out_of_plane_quantities, dynamic_quantities,
             jacobian_quantity, whip_quantity)


def every_quantity(root) -> list[Quantity]:
    """Every quantity of the table, in the order of :data:`PRODUCERS`, from the stored records."""
    return [q for make in PRODUCERS for q in make(root)]
