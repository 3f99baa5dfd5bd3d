"""Report of the ``held_out`` study: do the recommendations' picks hold on beams they were not chosen on?

Every pick of the recommendation table is the cheapest robust configuration on
the scene it was chosen on (:mod:`studies.reports.robust`).  Whether it holds
elsewhere is a claim about the model, and this study tests it: each static
pick whose quantity a held-out scene measures is run there with its own
settings, verbatim (:mod:`studies.reports.settings`, what ``--recommended``
applies), and its error is measured as the owning study measures it, against
the held-out scene's own converged solid:

==========================  ======================================  ==============================
quantity of the table        held-out loads                          error
==========================  ======================================  ==============================
static tip                   square MR (self-weight and force), flat  |r - r_ref| / |r_ref| in X-Y
                             (force), tall (self-weight)
tip twist, small / large     flat, couple small / large              |phi - phi_ref| / |phi_ref|
lateral deflection           tall, lateral force small / large       |u_z - u_z,ref| / |u_z,ref|
stresses at 0.1 L, 0.5 L     the three in-plane loads                the stresses study's e_f
dynamic tips over 0-0.5 s    the tall beam falling from rest         max_t max(|dX|, |dY|) / the
                                                                     solid tip's largest excursion
==========================  ======================================  ==============================

The tip, twist and lateral references are Richardson extrapolations of the
three graded q2-q1 levels, per component
(:func:`studies.reports.solid_convergence.richardson`), with 1.25 times the
distance of the finest level as their uncertainty (the solid reference's
GCI); where the changes do not shrink, the finest level with the last change.
The stresses are compared with the finest solid, as in the stresses study:
where the study has a level finer than the graded three in every direction
(the ``solid-stress`` sweep, [64,8,8] for the square and the tall beam, whose
shear stress at 0.1 L the graded levels do not decide) that one, with the
finest graded level's own error against it as its uncertainty; elsewhere the
finest graded level, with the middle one's error.  A load measures a shear
stress only where its solid's is above the stresses study's floor
(:func:`measures`).  The falling beam's
reference is its finest level; its uncertainty is the sum of the last mesh
change and of the step change (the middle level at half the step), as the
dynamic references' budgets (results/reference/budget.md).  A pick *held* on the
held-out scenes if its error is within its tolerance on every load that
measures its quantity; picks of quantities no held-out scene measures
(frequencies, dynamics, the resultants' balance) are listed as such.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from studies.reports import all_round, out_of_plane_statics, robust, stress_refinement, stresses
from studies.reports.quantities import STRESS_ROWS, every_quantity, motion_scale
from studies.reports.refinement import planar_distance
from studies.reports.series import from_case
from studies.reports.reporting import Table, number, provenance
from studies.reports.settings import settings
from studies.reports.solid_convergence import richardson

GEOMETRIES = ("square", "flat", "tall")
IN_PLANE = (("square", "self-weight and force"), ("flat", "force"), ("tall", "self-weight"))
SAFETY = 1.25          # the reference's uncertainty: SAFETY x |extrapolated - finest| (as the solid reference)
GEOMETRY_NAMES = {"square": "square MR 0.6 m x 30 x 30 mm", "flat": "flat NH 0.4 m x 8 x 40 mm",
                  "tall": "tall NH 1.2 m x 50 x 25 mm", "falling": "tall NH 1.2 m x 50 x 25 mm, falling"}
FALLING = ("falling", "released from rest")          # the dynamic held-out load
SPAN = 0.5                                           # s: its duration, the span of the dynamic tips it checks
TIP = "tip_displacement"


def checks(quantity: str) -> tuple[str, list[tuple[str, str]]]:
    """``(kind, [(geometry, load)])``: how and where the held-out scenes measure ``quantity``
    (kind "" and no loads: not measured here)."""
    size = "small" if "small load" in quantity else "large"
    if quantity.startswith("static tip"):
        return "tip", list(IN_PLANE)
    if quantity.startswith("tip twist"):
        return "twist", [("flat", f"twist, {size}")]
    if quantity.startswith("lateral tip deflection"):
        return "lateral", [("tall", f"lateral, {size}")]
    if any(quantity == name for name, _, _, _ in STRESS_ROWS):
        return "stress", list(IN_PLANE)
    if quantity.endswith(f"tip over 0-{SPAN:g} s (NH)"):
        return "dynamic", [FALLING]
    return "", []


def _scalar(case, kind: str) -> np.ndarray:
    """The measured value of a case: the tip in X-Y, the twist or the lateral deflection."""
    tip = case.result["tip_displacement"]
    if kind == "tip":
        return np.array(tip[:2], float)
    return np.array([out_of_plane_statics.twist(case) if kind == "twist" else tip[2]], float)


@dataclass(frozen=True)
class Reference:
    """The converged solid of one held-out load: its three graded levels, coarse to fine, and
    where declared a level finer in every direction for its stresses."""

    geometry: str
    load: str
    levels: tuple          # CaseResult, coarse to fine
    stress_level: object = None     # CaseResult of the solid-stress sweep, or None

    def value(self, kind: str) -> tuple[np.ndarray, float, float | None]:
        """(extrapolated value, its uncertainty relative to |value|, observed order or None)."""
        values = np.array([_scalar(c, kind) for c in self.levels])
        out, orders, change = [], [], []
        for component in values.T:
            extrapolated, order = richardson(list(component))
            if extrapolated is None:
                extrapolated, order = component[-1], None
                change.append(abs(component[-1] - component[-2]))
            else:
                change.append(SAFETY * abs(extrapolated - component[-1]))
            out.append(extrapolated)
            orders.append(order)
        value = np.array(out)
        known = [o for o in orders if o is not None]
        return value, float(np.linalg.norm(change) / np.linalg.norm(value)), (min(known) if known else None)

    @property
    def finest(self):
        return self.levels[-1]

    @property
    def stress_reference(self):
        """The solid the stresses are compared with: the finest there is."""
        return self.finest if self.stress_level is None else self.stress_level

    @property
    def stress_check(self):
        """The solid whose own error against :attr:`stress_reference` is its uncertainty."""
        return self.levels[-2] if self.stress_level is None else self.finest


@dataclass(frozen=True)
class FallingReference:
    """The falling beam's solid: its finest level the reference, with the mesh and step changes."""

    levels: tuple          # CaseResult, coarse to fine, at one step
    half_step: object      # the middle level at half the step

    @property
    def finest(self):
        return self.levels[-1]

    def scale(self) -> float:
        return motion_scale(from_case(self.finest, ""), TIP, SPAN)

    def uncertainty(self) -> float:
        """(last mesh change + step change) / scale, over 0-SPAN."""
        run = lambda c: from_case(c, "")        # noqa: E731
        mesh = planar_distance(run(self.levels[-1]), run(self.levels[-2]), TIP, SPAN)
        step = planar_distance(run(self.half_step), run(self.levels[-2]), TIP, SPAN)
        return (mesh + step) / self.scale()


def references(results) -> dict[tuple[str, str], Reference]:
    out = {}
    levels = [results.one("solid-falling", mesh=m) for m in ("12x1x1", "24x2x2", "48x4x4")]
    half = results.one("solid-falling", mesh="24x2x2 0.5ms")
    if all(levels) and half is not None:
        out[FALLING] = FallingReference(tuple(levels), half)
    for geometry in GEOMETRIES:
        sweep = f"solid-{geometry}"
        meshes = results.labels(sweep, "mesh")
        for load in results.labels(sweep, "load"):
            levels = [results.one(sweep, load=load, mesh=m) for m in meshes]
            if all(levels):
                stress_level = results.one("solid-stress", load=f"{geometry}, {load}")
                out[(geometry, load)] = Reference(geometry, load, tuple(levels), stress_level)
    return out


def error(case, reference: Reference, kind: str, quantity: str) -> float | None:
    """The case's error on one held-out load, as the owning study measures ``quantity``."""
    if kind == "dynamic":
        d = planar_distance(from_case(case, ""), from_case(reference.finest, ""), TIP, SPAN)
        return None if d is None else d / reference.scale()
    if kind == "stress":                  # a recovered row reads the ANCF run's recovered stress
        names, field, recovered = next((n, f, r) for name, n, f, r in STRESS_ROWS if name == quantity)
        mine, ref = (stress_refinement.with_node_mean(r, stress_refinement.NODE)
                     for r in (case.result, reference.stress_reference.result))
        found = [stresses.errors(mine, ref, st, recovered and case.solver == "ancf")[field] for st in names]
        return None if None in found else max(found)
    value, _, _ = reference.value(kind)
    return float(np.linalg.norm(_scalar(case, kind) - value) / np.linalg.norm(value))


def ancf_runs(results, geometry: str, load: str) -> dict[tuple, object]:
    """The held-out ANCF runs of one load, keyed by their settings (the pick they run)."""
    cases = (results.converged("ancf-falling") if (geometry, load) == FALLING else
             results.converged("ancf", load=f"{geometry}, {load}"))
    return {tuple(settings(c.scene, False)): c for c in cases}


@dataclass(frozen=True)
class Verdict:
    """A pick on the held-out scenes: per load its error (None: not run there) and the reference's
    own uncertainty there; whether it held."""

    quantity: str
    tolerance: float
    pick: robust.Pick
    errors: tuple          # ((geometry, load, error or None, the reference's uncertainty or None), ...)

    @property
    def measured(self) -> bool:
        return bool(self.errors)

    @property
    def complete(self) -> bool:
        return self.measured and all(e is not None for _, _, e, _ in self.errors)

    def decided(self) -> list[tuple]:
        """The loads whose reference is known to within the tolerance: only they can decide."""
        return [x for x in self.errors if x[2] is not None and x[3] is not None and x[3] <= self.tolerance]

    @property
    def held(self) -> bool | None:
        """True: within the tolerance on every load that decides; False: outside it on one;
        None: not run everywhere, or no load decides."""
        if not self.complete or not self.decided():
            return None
        return max(e for _, _, e, _ in self.decided()) <= self.tolerance

    def text(self) -> str:
        """The recommendation table's cell."""
        if not self.measured:
            return "not measured on the held-out scenes"
        if not self.complete:
            return "not run on every held-out load (held_out.toml would add it)"
        undecided = len(self.errors) - len(self.decided())
        rest = (f"; {undecided} load{'s' if undecided > 1 else ''} undecided (its solid uncertain by more)"
                if undecided else "")
        if not self.decided():
            return f"undecided: the held-out solids are uncertain by more than {100 * self.tolerance:g} %"
        g, load, worst, _ = max(self.decided(), key=lambda x: x[2])
        n = len(self.decided())
        return (f"{'held' if self.held else 'not held'}: worst {number(100 * worst, 2)} % ({g}, {load}) "
                f"on {n} load{'s' if n > 1 else ''}{rest}")


def uncertainty(reference, kind: str, quantity: str) -> float | None:
    """The reference's own uncertainty for ``quantity`` (a fraction of its scale): the extrapolation's
    for the tip, twist and lateral deflection, the budget of the falling beam, and for a stress the
    next solid's own error against the reference (:attr:`Reference.stress_check`)."""
    if kind == "dynamic":
        return reference.uncertainty()
    if kind == "stress":
        return error(reference.stress_check, reference, "stress", quantity)
    return reference.value(kind)[1]


def measures(reference, kind: str, quantity: str) -> bool:
    """Whether a load's solid measures ``quantity`` at all: a shear stress below the stresses
    study's floor (``stresses.SHEAR_FLOOR`` of the bending stress: a slender beam's at 0.1 L)
    is not compared there, so that load neither holds a pick nor leaves it unrun."""
    return kind != "stress" or error(reference.stress_reference, reference, kind, quantity) is not None


def _entries(pick: robust.Pick, quantity: str, refs, runs, label: bool = False) -> list[tuple]:
    """(geometry, load, error or None, the reference's uncertainty or None) of one pick on every
    held-out load that measures ``quantity`` (the load named with the quantity if ``label``)."""
    kind, loads = checks(quantity)
    wanted, out = tuple(settings(pick.point.case.scene, False)), []
    for key in loads:
        if key in refs and not measures(refs[key], kind, quantity):
            continue
        case = runs.get(key, {}).get(wanted)
        known = key in refs and case is not None
        out.append((key[0], f"{key[1]}: {quantity}" if label else key[1],
                    error(case, refs[key], kind, quantity) if known else None,
                    uncertainty(refs[key], kind, quantity) if key in refs else None))
    return out


def verdicts(results, found=None) -> dict[tuple[str, float], Verdict]:
    """Every ANCF pick of the recommendation table (its quantities ``found``, read from the
    records if not given) on the held-out scenes, by (quantity, tolerance), and every all-round
    row that holds its tolerance (studies/reports/all_round.py), by ("all-round: CLASS", tolerance):
    its runs on every held-out load of the quantities they were picked for."""
    refs, out = references(results), {}
    runs = {key: ancf_runs(results, *key) for key in refs}
    found = every_quantity(results) if found is None else found
    for q in found:
        for tolerance in robust.TOLERANCES:
            pick = robust.cheapest_robust(q.points, tolerance)
            if pick is not None and pick.point.case is not None:
                out[(q.name, tolerance)] = Verdict(q.name, tolerance, pick,
                                                   tuple(_entries(pick, q.name, refs, runs)))
    for row in all_round.every_class(found):
        if row.holds:
            entries = [e for name, pick in row.picks for e in _entries(pick, name, refs, runs, label=True)]
            out[(row.title, row.tolerance)] = Verdict(row.title, row.tolerance, row.demanding, tuple(entries))
    return out


def reference_table(refs) -> Table:
    t = Table(["scene", "load", "quantity", "levels (coarse to fine)", "converged", "uncertainty (%)",
               "observed order"], title="Held-out scenes: their converged solids (q2-q1, three graded levels); "
                                        "for a stress, the reference is the finest solid (the solid-stress "
                                        "sweep's [64,8,8] where declared) and the uncertainty column the next "
                                        "one's own error against it (the finest graded level's, else the "
                                        "middle level's); none: the load does not measure it")
    for (geometry, load), ref in refs.items():
        if isinstance(ref, FallingReference):
            t.add([GEOMETRY_NAMES[geometry], load, f"tip over 0-{SPAN:g} s: its largest excursion (m)",
                   "; ".join(number(motion_scale(from_case(c, ""), TIP, SPAN), 6) for c in ref.levels),
                   number(ref.scale(), 6), 100 * ref.uncertainty(), None])
            continue
        if (geometry, load) in IN_PLANE:        # the stresses: the next solid's own error against the reference
            solid = ("the finest level" if ref.stress_level is None
                     else f"q2-q1 {'x'.join(map(str, ref.stress_level.scene['reference']['divisions']))}")
            for name, _, _, recovered in STRESS_ROWS:
                if recovered:                   # the same solid quantity as its own row's
                    continue
                e = uncertainty(ref, "stress", name)
                t.add([GEOMETRY_NAMES[geometry], load, name, "", solid, None if e is None else 100 * e, None])
        kinds = ["tip"] if (geometry, load) in IN_PLANE else ["twist" if "twist" in load else "lateral"]
        for kind in kinds:
            value, spread, order = ref.value(kind)
            levels = "; ".join(", ".join(number(float(v), 6) for v in _scalar(c, kind)) for c in ref.levels)
            t.add([GEOMETRY_NAMES[geometry], load, kind, levels, ", ".join(number(float(v), 6) for v in value),
                   100 * spread, order])
    return t


def picks_table(found: dict) -> Table:
    t = Table(["quantity", "tolerance", "pick (its own scene)", "its model's error there (%)",
               "held-out load", "error there (%)", "the solid's own uncertainty there (%)", "held"],
              title="The recommendations' picks on the held-out scenes")
    for (name, tolerance), v in found.items():
        for geometry, load, e, u in (v.errors or [("-", "-", None, None)]):
            held = ("-" if e is None else "undecided" if u is None or u > tolerance else
                    "yes" if e <= tolerance else "no")
            t.add([name, f"{100 * tolerance:g} %", v.pick.point.label, 100 * v.pick.error,
                   f"{geometry}, {load}" if v.errors else "not measured here", None if e is None else 100 * e,
                   None if u is None else 100 * u, held])
    return t


def report(results):
    refs, found = references(results), verdicts(results)
    measured = [v for v in found.values() if v.measured]
    held = [v for v in measured if v.held]
    notes = [f"{len(held)} of the {len(measured)} picks measured here held their tolerance on every held-out load "
             "that measures their quantity; the recommendation table carries the verdict beside each pick. "
             "A pick runs with its settings verbatim (elements included, as `--recommended` applies them), "
             "so on a longer or shorter beam its element length differs from its own scene's."]
    cases = [c for r in refs.values() for c in r.levels] + [c for s in results.sweeps if s.startswith("ancf")
                                                           for c in results.converged(s)]
    stem = results.output_dir / "held_out"
    written = picks_table(found).write(stem, notes=notes, footer=provenance(results, cases))
    written += reference_table(refs).write(results.output_dir / "references", footer=provenance(results, cases))
    return written
