"""The error budget of the solid's dynamic references: ``budget.md``.

A dynamic reference (the first of :func:`studies.reports.series.stored_solid_runs`
for its scene and material: of the runs that reached the end, the one with
the most elements along the beam, then across, then the smallest step) is
uncertain in three discretizations, each measured by refining that one alone:

``length``
    the elements along X: two runs with the same section, step and pin;
``section``
    the elements across the height and width: the same length, step and pin;
``step``
    the time step: the same mesh and pin.

Runs pair only within one model: the same pin and the same element.  A
joint's line pin with an odd number of elements across the height is
another pin than with an even number (:func:`level`).

Two more lines are listed but not added.  ``dissipation``: a pair at the
same mesh and step and another ``reference.rho_inf``; the step part already
holds the time integration's error at the reference's own dissipation.
Lower dissipation (0.5 against the scenes' 0.9) is what lets the coarse
rubber meshes and the finer section reach the second (docs/reference_fem.md,
"Dynamics"), and the pair says what it changes at the tip.  ``technology``:
the reference against the first stored run of another element (q2-dpc1
against q2-q1) and the same pin that reached as far, an independent check of the sum: two
technologies converge to the same motion, so their distance bounds what the
budget may have missed.

Every pair of stored runs that differ in exactly one of them is listed with
the largest tip difference over each of :data:`SPANS` (the larger of X and Y,
on the time span both runs cover).  The difference of a pair is the error of its
coarser run to first order; the finer run's error is at most that when the
coarser one is in the asymptotic range.  So the budget takes, for each part,
the pair that contains the reference (the reference against the next coarser
level) or, where the reference's own level has no partner, the pair whose
runs both reach furthest, of those the one on the finest mesh (named in the
table: the part is then *assumed* to carry over to the reference's mesh and
dissipation; where both elements made that refinement, the larger of their
differences), and adds the three parts -- an upper
estimate of the reference's distance from the converged solution, to be
read beside the ANCF-solid distances it judges.  A part with no pair is
reported as not measured, never as zero.
"""
from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path

from scene.files import write_text_atomic
from studies.reports import refinement
from studies.reports.reporting import Table, provenance
from studies.reports.results import CaseResult
from studies.reports.series import Run, difference, stored_solid_runs

#: (scene name, material model) of each dynamic reference with a budget
SCENES = (("rubber_cantilever", "neo-hookean"), ("pendulum", "neo-hookean"))
#: the intervals a budget is given over (s): those of the ANCF-solid tables that quote it
SPANS = refinement.SPANS
PARTS = ("length", "section", "step")
#: what two levels of one model may differ in to form a pair: the parts and the dissipation
VARIES = PARTS + ("dissipation",)
#: lines listed beside the budget but not added to it (module docstring)
LISTED = ("dissipation", "technology")


@dataclass(frozen=True)
class Level:
    """Where a solid run sits in the three discretizations."""
    length: int
    section: tuple
    step: float
    pin: str
    dissipation: float         # reference.rho_inf: 1 is none
    element: str               # reference.element: like the pin, another model, never a pair

    def varies_only(self, other: "Level") -> str | None:
        """The one part in which the two levels differ (None if none or several, or if the
        pin or the element differ)."""
        differ = [part for part in VARIES if getattr(self, part) != getattr(other, part)]
        same_model = (self.pin, self.element) == (other.pin, other.element)
        return differ[0] if len(differ) == 1 and same_model else None

    def finer_in(self, part: str, other: "Level") -> bool:
        """Finer: the smaller step, more elements, or the less dissipative integrator."""
        if part == "step":
            return self.step < other.step
        if part == "dissipation":
            return self.dissipation > other.dissipation
        if part == "length":
            return self.length > other.length
        return self.section[0] * self.section[1] > other.section[0] * other.section[1]

    def describe(self) -> str:
        return (f"{self.element} [{self.length},{self.section[0]},{self.section[1]}] {1e3 * self.step:g} ms, "
                f"rho_inf {self.dissipation:g}")


def level(run: Run) -> Level:
    """The level of a stored solid run (its case's scene: divisions, time step, pin, rho_inf, element).

    The line pin of a joint (the line Y = 0 of the end face) is a line of element vertices when the
    elements across the height are even in number, and runs through the middle of a row
    of element faces when they are odd: another constraint, so another pin (on the
    pendulum the odd sections stand apart from both even neighbours: docs/reference_fem.md,
    "Dynamics references")."""
    reference = run.case.scene["reference"]
    divisions = reference["divisions"]
    pin = reference.get("pin", "")
    if pin == "line" and run.case.scene.get("joints") and int(divisions[1]) % 2:   # a pinned joint, not a clamp
        pin = "line through element middles"
    return Level(int(divisions[0]), tuple(divisions[1:]), float(reference["time_step"]), pin,
                 float(reference["rho_inf"]), reference["element"])


@dataclass(frozen=True)
class Pair:
    part: str
    finer: Run
    coarser: Run
    finer_level: Level
    coarser_level: Level

    def distance(self, until: float) -> float | None:
        """max over X, Y of max |finer - coarser| up to ``until`` (m); None without a common span."""
        d = [difference(self.finer, self.coarser, "tip_displacement", i, until=until) for i in (0, 1)]
        return None if None in d else max(d[0]["max"], d[1]["max"])

    def common_end(self) -> float:
        return float(min(self.finer.times()[-1], self.coarser.times()[-1]))


def pairs(runs: list[tuple[Run, Level]]) -> list[Pair]:
    """Every pair of runs differing in exactly one part, finer first, by part then finest first."""
    found = []
    for i, (a, la) in enumerate(runs):
        for b, lb in runs[i + 1:]:
            part = la.varies_only(lb)
            if part:
                found.append(Pair(part, a, b, la, lb) if la.finer_in(part, lb) else Pair(part, b, a, lb, la))
    return sorted(found, key=lambda p: (VARIES.index(p.part), -p.finer_level.length,
                                        -p.finer_level.section[0], p.finer_level.step))


def budget_pair(part: str, reference: Level, candidates: list[Pair]) -> Pair | None:
    """The pair of ``part`` that measures the reference's error (module docstring): the
    reference against its nearest coarser level, else of the pairs that reach furthest
    the one on the finest mesh (``candidates`` come finest first); where the same refinement
    was also made with another element, the larger of the two."""
    of_part = [p for p in candidates if p.part == part]
    with_reference = [p for p in of_part if p.finer_level == reference]
    if with_reference:
        return min(with_reference, key=_gap)
    first = max(of_part, key=Pair.common_end, default=None)     # the first of the furthest-reaching
    if first is None:
        return None
    # the same refinement with another element measures the same part: the larger is the estimate
    same = [p for p in of_part if p.common_end() >= first.common_end() - 1e-9
            and _without_element(p.finer_level) == _without_element(first.finer_level)
            and _without_element(p.coarser_level) == _without_element(first.coarser_level)]
    return max(same, key=lambda p: p.distance(SPANS[-1]))


def _without_element(level: Level) -> Level:
    return replace(level, element="")


def technology_pair(runs: list[tuple[Run, Level]]) -> Pair | None:
    """The reference (the first of ``runs``) against the first run of another element and the
    same pin that reaches as far (module docstring), or None."""
    (reference, level), end = runs[0], runs[0][0].times()[-1]
    other = next(((r, lv) for r, lv in runs[1:] if lv.element != level.element and lv.pin == level.pin
                  and r.times()[-1] >= end - 1e-9), None)
    return None if other is None else Pair("technology", reference, other[0], level, other[1])


def _gap(pair: Pair) -> float:
    """How far apart the pair's levels are in its part (the nearest coarser level first)."""
    f, c = pair.finer_level, pair.coarser_level
    if pair.part == "step":
        return c.step / f.step
    if pair.part == "length":
        return f.length / c.length
    return (f.section[0] * f.section[1]) / (c.section[0] * c.section[1])


def scene_budget(scene: str, model: str, root: Path) -> dict | None:
    """``{"reference", "parts": {part: (pair or None, {span: m})}, "total": {span: m or None}}``;
    ``parts`` holds the listed parts too, ``total`` adds :data:`PARTS` alone."""
    runs = [(run, level(run)) for run in stored_solid_runs(scene, model, root)]
    if not runs:
        return None
    reference_run, reference = runs[0]
    every = pairs(runs)
    parts, total = {}, {span: 0.0 for span in SPANS}
    for part in PARTS + LISTED:
        pair = technology_pair(runs) if part == "technology" else budget_pair(part, reference, every)
        values = {span: pair.distance(span) if pair else None for span in SPANS}
        parts[part] = (pair, values)
        for span in SPANS if part in PARTS else ():
            total[span] = None if values[span] is None or total[span] is None else total[span] + values[span]
    return {"reference": reference_run, "level": reference, "pairs": every, "parts": parts, "total": total}


def _mm(value, pair: Pair | None = None, span: float = 0.0) -> str:
    """A distance in mm; a pair whose runs stop before ``span`` says where its span ends."""
    if value is None:
        return "not measured"
    end = pair.common_end() if pair else span
    return f"{1e3 * value:.2f}" + (f" (to {end:.3g} s)" if end < span - 1e-9 else "")


def tables(root: Path) -> list[Table]:
    """The budget of each dynamic reference, and every pair it was chosen from."""
    span_header = [f"over 0-{t:g} s (mm)" for t in SPANS]
    summary = Table(["scene", "reference", "part", "measured by", *span_header],
                    title="Error budget of the dynamic references: max |tip difference| (larger of X, Y)")
    every = Table(["scene", "part", "finer run", "coarser run", *span_header, "common span ends (s)"],
                  title="Every pair of solid runs that differ in one discretization")
    for scene, model in SCENES:
        budget = scene_budget(scene, model, root)
        if budget is None:
            continue
        reference = budget["level"].describe()

        def add(part, name):
            pair, values = budget["parts"][part]
            how = "no pair of runs" if pair is None else (
                f"{pair.finer_level.describe()} vs {pair.coarser_level.describe()}"
                + ("" if pair.finer_level == budget["level"] else " (assumed to carry over)"))
            summary.add([scene, reference, name, how, *(_mm(values[s], pair, s) for s in SPANS)])
        for part in PARTS:
            add(part, part)
        summary.add([scene, reference, "sum (upper estimate)", "", *(_mm(budget["total"][s]) for s in SPANS)])
        for part in LISTED:
            add(part, f"{part} (not added)")
        for pair in budget["pairs"]:
            every.add([scene, pair.part, pair.finer.label, pair.coarser.label,
                       *(_mm(pair.distance(s), pair, s) for s in SPANS), pair.common_end()])
    return [summary, every]


def uncertainty(scene: str, model: str, root: Path) -> dict:
    """``{span: m or None}``: the budget's sum for one reference over each of :data:`SPANS`
    (None where a part is not measured, or without a reference): what an ANCF-solid
    distance of that scene is read beside."""
    budget = scene_budget(scene, model, root)
    return {span: None if budget is None else budget["total"][span] for span in SPANS}


def reference_uncertainty(scene: str, model: str, root: Path, span: float = 1.0) -> float | None:
    """:func:`uncertainty` over 0-``span`` s alone (m)."""
    return uncertainty(scene, model, root).get(span)


def report(results) -> list[Path]:
    """``budget.md`` and ``budget.csv`` in the study ``reference``'s results."""
    root = results.output_dir.parent
    summary, every = tables(root)
    cases = {run.case.case_id: run.case for scene, model in SCENES          # the footer's: solved runs
             for run in stored_solid_runs(scene, model, root) if isinstance(run.case, CaseResult)}
    lines = [f"# {summary.title}", "", *summary.markdown(), "",
             "Each part is the largest tip difference of two runs that differ in that discretization alone "
             "(module docstring of studies/reports/budget.py): the pair containing the reference where one "
             "exists, else of the pairs whose runs reach furthest the one on the finest mesh (made with both "
             "elements: the larger), assumed to carry over. The sum is an upper estimate of the reference's own error, to read beside the ANCF-solid "
             "distances. The dissipation pair (the same mesh and step at another reference.rho_inf) is listed, "
             "not added: the step part holds the time integration's error at the reference's dissipation; so is "
             "the technology cross-check, the reference against the first run of the other element that reaches "
             "as far.",
             "", f"## {every.title}", "", *every.markdown(), "", *provenance(results, list(cases.values()))]
    folder = results.output_dir
    folder.mkdir(parents=True, exist_ok=True)
    return [write_text_atomic(folder / "budget.md", "\n".join(lines) + "\n"),
            write_text_atomic(folder / "budget.csv", summary.csv())]
