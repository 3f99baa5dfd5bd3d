"""The stresses study's gap analysis: does refining the closest ANCF models along the beam close
their stress errors, or do they converge to an error of their own?

``refinement.md``/``.csv``.  The models are those of the ``refinement`` sweep
(studies/definitions/stresses.toml).  A model's runs are every ANCF case of the study whose
resolved scene is the model's but for ``beam.elements`` (:func:`same_model`): its 48-element
case in ``ancf``, ``ancf-42``, ``ancf-54`` or ``ancf-78`` and the sweep's 96, 192 and 384.  Each
run's profile error against the solid's reference mesh (stresses.REFERENCE_MESH) is the one of
``profiles.md`` (:func:`studies.reports.stresses.errors`),

    e_f = max_points |f - f_solid| / max_points |f_solid|,

of sigma_nn, sigma_nt and p at x = 0.1 L, inside an element at every resolution, and of sigma_nn
and p at x = 0.5 L, a node at every resolution (the shear stress there is below
stresses.SHEAR_FLOOR and not compared).  At the node the error is given on each side (minus,
plus: the elements below and above) and for the node mean, the profile of the mean of the two
sides' lines (:func:`with_node_mean`): the mean of the two sides' sigma_nn and p profiles, since
both sides share the section frame (the position is continuous at a node), and so the error of
the mean profile, not the mean of the two errors.  The clamp station (0.02 L) is left out: the
solid's stress is singular at the clamped edges, so there it is no reference (stresses.py).

A sequence e(n_1), ..., e(n_k) of the runs that have a value, coarse to fine, reads
(:func:`classify`):

* a refinement step *rises* if it raises the error by more than FLAT = 1e-3 of the scale
  (0.1 %: less than the solid reference resolves: its own finest levels differ by more in every
  quantity, ``solid.md``); a smaller change is none;
* one value: "not enough points"; none: "-";
* a step rises: "not converging" (the error grows or oscillates).  This reads the error
  against the solid, not the model's own convergence: a model whose profile converges to one
  farther from the solid than a coarse run happened to be reads so as well.  The last column,
  the change of the profile between the two finest runs (:func:`finest_change`), tells the
  two apart;
* no step rises, the finest value within the target T (:data:`TARGETS`: 5 % for every
  quantity at 0.1 L, 2 % for sigma_nn and p at 0.5 L): "within T from N el.", N the coarsest
  resolution from which every value is within T;
* no step rises, the finest value above T: "converging to E" (:func:`extrapolate`).

The limit E: the three finest values e_1, e_2, e_3, at n, r n and r^2 n (one refinement ratio
r; the sweep halves the elements, r = 2), fitted exactly by e(n) = E + C n^-q.  With
d_1 = e_2 - e_1 and d_2 = e_3 - e_2, r^q = d_1 / d_2, so q = ln(d_1 / d_2) / ln r and
E = e_3 + d_2 / (r^q - 1) = e_3 + d_2^2 / (d_1 - d_2) (Richardson's, as
reference_fem.convergence.richardson) where both steps fall and the second falls less (q > 0);
E = e_3 where the last step is within FLAT (the error has settled; no order); none where the
fall does not slow (q <= 0: "converging, no limit: the fall does not slow") or where there
are fewer than three values at one ratio (a record missing: "converging, not enough points").
E and q are rounded to FIT_DIGITS = 2 significant digits, all that three points and an assumed
form give, and a limit of at most FLAT is 0: the error goes to zero as far as the sequence is
read (a fit below 0, or a few 1e-16 where the runs approach the solid, say no more).  Both are
far coarser than the round-off by which another CPU moves the errors (1e-15 relative), so a
regeneration on any CPU writes the same bytes (CSV_DIGITS, studies/reports/reporting.py).  A
"converging to E" below T says so: more elements would reach the target.

Missing records (failed or not run yet) are dashes, and the sequence is read from the runs
that have a value; the table renders with any of them missing.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from studies.reports import stresses
from studies.reports.reporting import Table, not_shown, number, provenance
from studies.runner.plan import expand

SWEEP = "refinement"
#: the sweep of the recovered stress (ancf/model/recovery.py) beside the element's, and its table's title
RECOVERED_SWEEP = stresses.RECOVERED_SWEEP
RECOVERED_TITLE = "The recovered stress beside the element's own under refinement along the beam"
INSIDE, NODE = "0p1L", "0p5L"
#: (station, quantity, target T as a fraction of the scale): the rows of each model, the project's targets
TARGETS = (*((INSIDE, q, 0.05) for q in stresses.QUANTITIES), (NODE, "sigma_nn", 0.02), (NODE, "p", 0.02))
#: station -> the sides of its lines the table reads (None: one line, inside an element)
SIDES = {INSIDE: (None,), NODE: ("minus", "plus", "mean")}
STATION_NAMES = {INSIDE: "0.1 L", NODE: "0.5 L"}
FLAT = 1e-3          # a change of the error up to this fraction of the scale is no change (module docstring)
FIT_DIGITS = 2       # significant digits of the fitted limit and order (module docstring)
NOTES = [
    "e = max over the 21 points of |f - f_solid| / max |f_solid| in % of that scale, as in profiles.md; the "
    "48-element runs are the models' cases of the sweeps ancf, ancf-42, ancf-54, ancf-78 (the same scene but "
    "for the elements), the finer ones the refinement sweep's. x = 0.1 L lies inside an element and x = 0.5 L "
    "is a node at every resolution: minus and plus are the elements below and above it, mean the profile of the "
    "mean of the two sides (the node mean: the error of the mean profile, not the mean of the two errors). The "
    "shear stress at 0.5 L is below the shear floor and not compared, and the clamp (0.02 L) is left out: the "
    "solid is no reference there (profiles.md).",
    "",
    "Reading of each sequence: \"within T from N el.\": the error does not rise under refinement and is within "
    "the target T (5 % at 0.1 L, 2 % for sigma_nn and p at 0.5 L) from N elements on. \"converging to E\": it "
    "does not rise but stays above T; E is the limit of e(n) = E + C n^-q through the three finest values "
    "(order q), rounded to 2 digits, and \"(below T)\" says more elements would reach the target; \"not enough "
    "points\" with fewer than three values at one ratio, \"no limit\" where the fall does not slow. \"not "
    "converging\": the error rises (grows or oscillates) by more than 0.1 % of the scale at some refinement. A "
    "rise of 0.1 % or less counts as no change (the solid's own finest levels differ by more, solid.md). The "
    "last column is the largest change of the profile between the two finest runs, in % of the same scale: small "
    "where the model has settled, so a \"not converging\" row with a small change converges to a profile "
    "farther from the solid (module docstring of studies/reports/stress_refinement.py).",
]


RECOVERED_NOTES = [
    "The models of the recovered sweep, each run reporting both its own stress and the stress recovered from "
    "equilibrium over the section (docs/ancf.md \"Stresses\"): own rows as in refinement.md, recovered rows the "
    "recovered stress's sigma_nn, sigma_nt and p = tr / 3 against the same solid. e as in refinement.md; x = 0.1 L "
    "inside an element, 0.5 L a node at every resolution (minus, plus: the elements below and above; mean: the "
    "mean of the two sides' profiles). The readings as in refinement.md (its notes).",
]


@dataclass(frozen=True)
class Reading:
    """How a sequence of errors reads under refinement: ``text`` for the table, and the fitted
    ``limit`` E and ``order`` q (fractions of the scale, rounded to :data:`FIT_DIGITS`; None
    where there is no fit)."""
    text: str
    limit: float | None = None
    order: float | None = None


def significant(value: float, digits: int = FIT_DIGITS) -> float:
    """``value`` rounded to ``digits`` significant digits: what a fit means, and the same bytes on
    any CPU (module docstring)."""
    return float(f"{value:.{digits}g}")


def in_percent(fraction: float) -> str:
    """A fitted fraction of the scale as the text of a reading says it: ``0.012`` is ``1.2``."""
    return number(100.0 * fraction, FIT_DIGITS)


def rises(errors) -> bool:
    """Whether any refinement step raises the error by more than :data:`FLAT`: it grows or oscillates."""
    return any(finer > coarser + FLAT for coarser, finer in zip(errors, errors[1:]))


def extrapolate(levels) -> Reading:
    """The "converging to E" reading of ``levels`` = [(elements, error)], coarse to fine, whose
    errors do not rise: the limit of e(n) = E + C n^-q through the three finest (module docstring),
    or why there is none."""
    if len(levels) < 3:
        return Reading("converging, not enough points")
    (n1, e1), (n2, e2), (n3, e3) = levels[-3:]
    if n2 * n2 != n1 * n3:                      # not one refinement ratio: a run missing in between
        return Reading("converging, not enough points")
    d1, d2 = e2 - e1, e3 - e2
    if abs(d2) <= FLAT:                         # settled: the limit is the finest value
        limit, order = e3, None
    elif d1 < 0.0 and d2 < 0.0 and abs(d2) < abs(d1):
        limit, order = e3 + d2 * d2 / (d1 - d2), significant(float(np.log(d1 / d2) / np.log(n2 / n1)))
    else:
        return Reading("converging, no limit: the fall does not slow")
    limit = significant(limit) if limit > FLAT else 0.0
    return Reading(f"converging to {in_percent(limit)} %", limit, order)


def classify(levels, tolerance: float) -> Reading:
    """How ``levels`` = [(elements, error or None)], coarse to fine, read against the target
    ``tolerance`` (a fraction of the scale): within it, converging to a limit, not converging,
    or too few values (module docstring)."""
    values = [(n, e) for n, e in levels if e is not None]
    if len(values) < 2:
        return Reading("not enough points" if values else "-")
    errors = [e for _, e in values]
    if rises(errors):
        return Reading("not converging")
    fit = extrapolate(values)
    if errors[-1] <= tolerance:
        since = next(n for i, (n, _) in enumerate(values) if all(e <= tolerance for e in errors[i:]))
        return Reading(f"within {100 * tolerance:g} % from {since} el.", fit.limit, fit.order)
    if fit.limit is not None and fit.limit < tolerance:
        return Reading(f"{fit.text} (below {100 * tolerance:g} %)", fit.limit, fit.order)
    return fit


def same_model(a: dict, b: dict) -> bool:
    """Whether two resolved scenes are one model: equal but for ``beam.elements``, the resolution
    along the beam (so the 48-element case of a model is found by its scene, not its labels)."""
    def model(scene):
        return {**scene, "beam": {k: v for k, v in scene["beam"].items() if k != "elements"}}
    return model(a) == model(b)


def model_runs(results, sweep: str = SWEEP) -> list[tuple[str, dict]]:
    """``(label, {elements: converged case or None})`` of each model of ``sweep`` (the
    ``refinement`` sweep, or the ``recovered`` one), over every resolution the study plans for it
    (the sweep's and, for the refinement, its case in the ANCF sweeps: the same scene), coarse to
    fine; None for a run without a value (failed or not run yet)."""
    planned = [c for c in expand(results.study) if c.sweep in (*stresses.ANCF_SWEEPS, sweep)]
    converged = {c.case_id: c for c in results.converged()}
    found = []
    for label in results.labels(sweep, "model"):
        scene = next(c.scene for c in planned if c.sweep == sweep and c.labels["model"] == label)
        runs = {}
        for case in planned:
            if same_model(case.scene, scene):
                elements = case.scene["beam"]["elements"]
                runs[elements] = runs.get(elements) or converged.get(case.case_id)
        found.append((label, dict(sorted(runs.items()))))
    return found


def line_key(station: str, side: str | None) -> str:
    """The name of a station's line on one side (``0p5L_minus``), or its only one (``0p1L``)."""
    return station if side is None else f"{station}_{side}"


def with_node_mean(result: dict, station: str) -> dict:
    """``result`` with the lines of the node's mean side, ``{kind}_{station}_mean``: the mean of
    the minus and plus lines' values (stress tensor, pressure, displacement, the recovered stress
    if the run has it) at their common
    points.  The displacement is continuous at a node, so both sides have one section frame
    and the mean side's sigma_nn and p are the means of the sides' (stresses.profile is linear
    in the stress for a given frame)."""
    lines = dict(result["lines"])
    for kind in ("stress", "pressure", "displacement", "recovered"):
        if f"{kind}_{station}_minus" not in lines:          # a run without recovered lines
            continue
        minus, plus = lines[f"{kind}_{station}_minus"], lines[f"{kind}_{station}_plus"]
        mean = (np.asarray(minus["values"], float) + np.asarray(plus["values"], float)) / 2.0
        lines[f"{kind}_{station}_mean"] = {"s": minus["s"], "values": mean}
    return {**result, "lines": lines}


def run_errors(result: dict, reference: dict, recovered: bool = False) -> dict[str, dict]:
    """``{line key: {quantity: e_f}}`` of one run's own (or ``recovered``) stress at the table's
    stations and sides (:func:`studies.reports.stresses.errors`, the node mean included)."""
    mine, ref = with_node_mean(result, NODE), with_node_mean(reference, NODE)
    return {line_key(st, side): stresses.errors(mine, ref, line_key(st, side), recovered)
            for st, sides in SIDES.items() for side in sides}


def finest_change(runs: dict, reference: dict, key: str, quantity: str, recovered: bool = False) -> float | None:
    """max_points |f_finest - f_previous| / max_points |f_solid| at a line: how much the profile
    still moves between the model's two finest runs with a value, on the scale of its error
    (None if it has fewer).  Rounded to 1e-9 of the scale: a change that small is a difference of
    two nearly equal profiles, whose last digits are round-off."""
    present = [case for case in runs.values() if case is not None]
    if len(present) < 2:
        return None
    previous, finest = (stresses.profile(with_node_mean(c.result, NODE), key, recovered)[quantity]
                        for c in present[-2:])
    scale = np.max(np.abs(stresses.profile(with_node_mean(reference, NODE), key)[quantity]))
    return round(float(np.max(np.abs(finest - previous)) / scale), 9)


def percent_or_none(value: float | None) -> float | None:
    return None if value is None else 100.0 * value


def refinement_table(found, reference: dict, recovered: bool = False) -> Table:
    """The table of every model's errors under refinement and their readings (``found``:
    :func:`model_runs`; ``reference``: the solid's result); with ``recovered``, two rows for each,
    the element's own stress and the recovered one (column "stress")."""
    levels = sorted({n for _, runs in found for n in runs})
    kinds = (False, True) if recovered else (False,)
    table = Table(["model", "station", "side", "quantity", *(["stress"] if recovered else []),
                   *(f"e at {n} el. (%)" for n in levels), "target T (%)", "reading", "limit E (%)", "order q",
                   "profile change between the two finest runs (%)"],
                  title=(RECOVERED_TITLE if recovered else "Cantilever stresses under refinement along the beam: the "
                         "closest ANCF models") + f" against the solid ({stresses.REFERENCE_MESH})")
    for label, runs in found:
        errors = {(n, kind): run_errors(case.result, reference, kind) if case is not None else None
                  for n, case in runs.items() for kind in kinds}
        for station, quantity, tolerance in TARGETS:
            for side in SIDES[station]:
                key = line_key(station, side)
                for kind in kinds:
                    sequence = [(n, errors[n, kind][key][quantity] if errors.get((n, kind)) else None) for n in levels]
                    reading = classify(sequence, tolerance)
                    table.add([label, STATION_NAMES[station], side or "inside", quantity,
                               *([("recovered" if kind else "own")] if recovered else []),
                               *(percent_or_none(e) for _, e in sequence), 100.0 * tolerance, reading.text,
                               percent_or_none(reading.limit), reading.order,
                               percent_or_none(finest_change(runs, reference, key, quantity, kind))])
    return table


def write(results, reference) -> list[Path]:
    """``refinement.md``/``.csv`` and ``recovered.md``/``.csv`` in the study's output folder (each only
    if the study has its sweep); ``reference``: the solid's converged case."""
    written = []
    for sweep, name, notes, recovered in ((SWEEP, "refinement", NOTES, False),
                                          (RECOVERED_SWEEP, "recovered", RECOVERED_NOTES, True)):
        if sweep not in results.sweeps:
            continue
        found = model_runs(results, sweep)
        shown = [reference, *(case for _, runs in found for case in runs.values() if case is not None)]
        notes = [*notes, *(["", *stresses.key(shown)] if stresses.key(shown) else []),
                 *(["", *not_shown(results, sweep)] if not_shown(results, sweep) else [])]
        written += refinement_table(found, reference.result, recovered).write(
            results.output_dir / name, notes=notes, footer=provenance(results, shown))
    return written


def report(results) -> list[Path]:
    """The stresses study's report (its ``report`` entry): :func:`studies.reports.stresses.report`
    and, when the solid's converged case is stored, ``refinement.md`` (:func:`write`).  This
    module builds on that one, so the study enters here rather than there."""
    written = stresses.report(results)
    reference = results.one("solid", mesh=stresses.REFERENCE_MESH)
    return written + (write(results, reference) if reference is not None else [])
