"""The solid reference: its study's records, the converged cantilever tip of record, its cost.

The solid runs are the records of the study ``reference``
(studies/definitions/reference.toml, results/reference/cases/): the graded,
uniform, along-X, quadrature and technology sweeps of the cantilever, and the
pendulum's and the rubber cantilever's dynamic runs.  Other studies read them
through :func:`stored_runs` / :func:`stored_twin` (the cantilever) and
:func:`studies.reports.series.stored_solid_runs` (the dynamic runs); nothing
here reruns them.

The study's report (:func:`report`) writes

* ``results/reference/cantilever_converged.json``, the converged tip of
  record per material: q2-q1 on meshes refined by 2 in every direction and
  graded towards the clamp, Richardson extrapolation; the uncertainty is the
  larger of the grid convergence index and the distance to the q2-dpc1
  extrapolation on the same meshes (a second technology);
* ``results/reference/cantilever.md``, those values and the cost of every
  solid run (DOFs, load or time steps, Newton iterations, JIT and solve
  times), the solid's row of "what accuracy costs in time".

A missing file or study means "no reference": the tables then say so instead
of inventing one.  A file that is there but cannot be read is bad input:
:class:`StudyError` with one line naming the file.
"""
from __future__ import annotations

import functools
import json
import math
from dataclasses import dataclass
from pathlib import Path

from scene.files import write_json_atomic, write_text_atomic
from scene.provenance import REPOSITORY, uncommitted
from studies.runner.definition import StudyError
from studies.reports.reporting import Table, provenance, relative, solved, stored_study, uncommitted_cases

RESULTS = REPOSITORY / "results"
CONVERGED = RESULTS / "reference" / "cantilever_converged.json"
MODELS = {"NH": "neo-hookean", "MR": "mooney-rivlin"}
STATIC_SWEEPS = ("graded", "uniform", "along_x", "quadrature", "technology")
# Levels of the graded sequence, coarse to fine, refined by 2 in every direction.
GRADED_LEVELS = ("12x1x1", "24x2x2", "48x4x4")


@dataclass(frozen=True)
class Reference:
    """The solid's tip displacement (X, Y) of one material, m, with its uncertainty."""
    value: tuple[float, float]
    uncertainty: tuple[float, float]
    source: str                       # one line: where the numbers come from

    @property
    def norm(self) -> float:
        return math.hypot(*self.value)

    def distance(self, tip) -> float | None:
        """|tip - reference| in the (X, Y) plane, m."""
        if tip is None:
            return None
        return math.hypot(tip[0] - self.value[0], tip[1] - self.value[1])

    def error(self, tip) -> float | None:
        """|tip - reference| / |reference| in the (X, Y) plane, per cent."""
        distance = self.distance(tip)
        return None if distance is None else 100.0 * distance / self.norm

    @property
    def relative_uncertainty(self) -> float:
        return 100.0 * math.hypot(*self.uncertainty) / self.norm


def read_json(path: Path) -> dict:
    """A JSON object from ``path``; StudyError (one line) if it is unreadable or not an object."""
    try:
        data = json.loads(Path(path).read_text())
    except (OSError, UnicodeDecodeError, ValueError) as err:
        raise StudyError(f"{relative(path)}: unreadable ({err.__class__.__name__}: {err})") from None
    if not isinstance(data, dict):
        raise StudyError(f"{relative(path)}: not a JSON object")
    return data


def from_file(model: str, path: Path = CONVERGED) -> Reference | None:
    """The reference of record for material ``model`` (``neo-hookean``, ...); None if the file or
    the material is absent, StudyError if the file is malformed."""
    if not Path(path).exists():
        return None
    data = read_json(path)
    if model not in (data.get("materials") or {}):
        return None
    try:
        entry = data["materials"][model]
        value = (float(entry["dx"]["value"]), float(entry["dy"]["value"]))
        uncertainty = (float(entry["dx"]["uncertainty"]), float(entry["dy"]["uncertainty"]))
    except (KeyError, TypeError, ValueError) as err:
        raise StudyError(f"{relative(path)}: materials.{model} has no numeric dx/dy value and "
                         f"uncertainty ({err.__class__.__name__}: {err})") from None
    stamp = data.get("provenance") or {}
    date = stamp.get("solved_until") or stamp.get("date", "?")     # "date": the file's format before commit dafa72c
    return Reference(value, uncertainty, f"`{relative(path)}` ({date}): {data.get('method', '')}")


def model_of(results, sweep: str, material: str) -> str:
    """The ``material.model`` behind a material label of a sweep (``NH`` -> ``neo-hookean``)."""
    for case in results.converged(sweep, material=material) + results.failures(sweep, material=material):
        return case.scene["material"]["model"]
    return MODELS.get(material, material)


# --------------------------------------------------------------------------
# The study's records, as the other reports read them.

@functools.lru_cache(maxsize=4)
def reference_study(root: Path = RESULTS):
    """The stored records of the study ``reference`` under ``root`` (a StudyResults), or None."""
    return stored_study("reference", Path(root))


def _sequence(sweep: str, scene: dict) -> str:
    """The refinement sequence of a cantilever run, named as in the solid convergence tables."""
    ref = scene["reference"]
    return {"graded": "graded", "uniform": "uniform", "along_x": "along X, 2x2 section",
            "technology": "uniform"}.get(sweep, f"quadrature degree {ref['quadrature_degree']}"
                                          if ref["quadrature_degree"] != 4 else "uniform")


def reported(entry) -> dict:
    """What a solid run reported: a converged case's result, a stopped run's diagnostics (a dynamic
    run that stopped keeps the time series of the steps that converged), else {}."""
    return getattr(entry, "result", None) or getattr(entry, "diagnostics", None) or {}


def _row(entry, sweep: str) -> dict:
    ref, result = entry.scene["reference"], reported(entry)
    converged = hasattr(entry, "result")
    tip = result.get("tip_displacement") if converged else None
    mesh = "x".join(map(str, ref["divisions"])) + (f" g{ref['grading']:.3g}" if ref["grading"] != 1.0 else "")
    return {"element": ref["element"], "divisions": list(ref["divisions"]), "grading": float(ref["grading"]),
            "quadrature": ref["quadrature_degree"], "mesh": mesh, "sequence": _sequence(sweep, entry.scene),
            "converged": converged and tip is not None, "tip": tuple(tip[:2]) if tip else None,
            "dofs": result.get("dofs"), "newton_iterations": result.get("newton_iterations"),
            "load_steps": result.get("load_steps"), "statistics": result.get("statistics") or {},
            "timings": result.get("timings") or {},
            "wall_time_s": result.get("wall_time_s"), "message": result.get("message", getattr(entry, "reason", "")),
            "date": (entry.provenance or {}).get("finished", "?"), "case_id": entry.case_id,
            "path": f"results/reference/cases/{entry.case_id}.json"}


def stored_runs(model: str, root: Path = RESULTS) -> list[dict]:
    """Every stored cantilever run of the solid of material ``model``, one dict each, coarse to fine.

    Keys: ``element``, ``divisions``, ``grading``, ``quadrature``, ``mesh``
    (label, e.g. ``24x2x2 g1.1``), ``sequence`` (``graded``, ``uniform``,
    ``along X, 2x2 section``, ``quadrature degree N``), ``converged``,
    ``tip`` ((X, Y) or None), ``dofs``, ``newton_iterations``, ``wall_time_s``,
    ``date``, ``case_id``, ``path`` (its record).  A case stored by two sweeps
    (the uniform [24,2,2] q2-q1 is also the quadrature sweep's degree 4) is one run."""
    study = reference_study(Path(root))
    if study is None:
        return []
    rows = {}
    for sweep in STATIC_SWEEPS:
        for entry in study.converged(sweep) + study.failures(sweep):
            if entry.scene["material"]["model"] == model:
                rows.setdefault(entry.case_id, _row(entry, sweep))
    return sorted(rows.values(), key=lambda r: (r["element"], r["sequence"], math.prod(r["divisions"])))


def stored_twin(scene: dict, root: Path = RESULTS) -> dict | None:
    """The stored solid run of the same material, element, mesh, grading and quadrature."""
    ref = scene["reference"]
    for row in stored_runs(scene["material"]["model"], root):
        if (row["element"] == ref["element"] and row["divisions"] == list(ref["divisions"])
                and abs(row["grading"] - ref["grading"]) < 1e-3 and row["quadrature"] == ref["quadrature_degree"]):
            return row
    return None


# --------------------------------------------------------------------------
# The report of the study `reference`: the converged tip of record and the cost of every run.

METHOD = ("q2-q1 on meshes refined by 2 in every direction and graded towards the clamp ([12,1,1] grading "
          "1.21, [24,2,2] 1.1, [48,4,4] 1.1^0.5), Richardson extrapolation; uncertainty = max(GCI with "
          "safety factor 1.25, |q2-q1 - q2-dpc1 extrapolations|)")


def _levels(results, sweep: str, material: str, element: str) -> list:
    """The converged tips of one sequence, coarse to fine (a level not computed is left out)."""
    found = [results.one(sweep, material=material, element=element, mesh=mesh) for mesh in GRADED_LEVELS]
    return [case for case in found if case is not None]


def converged_tip(results) -> dict:
    """The content of cantilever_converged.json, from the graded and uniform sequences."""
    from reference_fem.convergence import richardson   # noqa: PLC0415 (the solver's own estimator)
    out = {"quantity": "tip displacement r(L,0,0) - (L,0,0) of the cantilever under self-weight "
                       "(SPEC 6 scene 2), m", "method": METHOD, "materials": {}}
    for material in results.labels("graded", "material"):
        model = model_of(results, "graded", material)
        graded = {e: _levels(results, "graded", material, e) for e in ("q2-q1", "q2-dpc1")}
        uniform = {e: _levels(results, "uniform", material, e) for e in ("q2-q1", "q2-dpc1")}
        if not graded["q2-q1"]:
            continue
        entry = {}
        for i, component in enumerate(("dx", "dy")):
            tips = {e: [c.result["tip_displacement"][i] for c in cases] for e, cases in graded.items()}
            main, check = richardson(tips["q2-q1"], 2), richardson(tips["q2-dpc1"], 2)
            spread = abs(main["value"] - check["value"]) if check["value"] is not None else 0.0
            entry[component] = {
                "value": main["value"], "uncertainty": max(main["uncertainty"] or 0.0, spread),
                "q2-q1": main, "q2-dpc1": check, "finest_q2-q1": tips["q2-q1"][-1],
                "uniform_meshes": {e: richardson([c.result["tip_displacement"][i] for c in cases], 2)
                                   for e, cases in uniform.items()}}
        entry["levels"] = {name: {e: [{"mesh": c.labels["mesh"], "case": c.case_id, "dofs": c.result["dofs"],
                                       "tip_displacement": c.result["tip_displacement"]} for c in cases]
                                  for e, cases in sequences.items()}
                           for name, sequences in (("graded", graded), ("uniform", uniform))}
        out["materials"][model] = entry
    return out


def _cost_table(results) -> Table:
    """Every cantilever run of the solid: what it cost and what it gave."""
    table = Table(["material", "element", "divisions", "grading", "q", "DOFs", "load steps (rejected)",
                   "Newton", "JIT (s)", "solve (s)", "wall (s)", "tip dx (m)", "tip dy (m)", "case"],
                  title="Every cantilever run (JIT = spaces, forms, expressions incl. compilation or cache load)")
    for model in MODELS.values():
        for row in stored_runs(model, results.output_dir.parent):
            stats, timings = row["statistics"], row["timings"]
            tip = row["tip"] or (None, None)
            table.add([model, row["element"], row["divisions"], row["grading"], row["quadrature"], row["dofs"],
                       f"{row['load_steps']} ({stats.get('rejected_steps', '-')})", row["newton_iterations"],
                       timings.get("jit_s"), timings.get("solve_s"), row["wall_time_s"], tip[0], tip[1],
                       row["case_id"]])
    return table


def _dynamic_table(results) -> Table:
    table = Table(["run", "DOFs", "steps (rejected)", "Newton", "wall (s)", "end reached (s)", "status", "case"],
                  title="Every dynamic run")
    for sweep in ("pendulum", "rubber"):
        for entry in results.converged(sweep) + results.failures(sweep):
            result = reported(entry)
            stats = result.get("statistics") or {}
            table.add([entry.name, result.get("dofs"), f"{stats.get('steps')} ({stats.get('rejected_steps')})",
                       stats.get("newton_iterations"), result.get("wall_time_s"), stats.get("end_time_reached"),
                       "converged" if hasattr(entry, "result") else f"{entry.status}: {entry.reason}",
                       entry.case_id])
    return table


def report(results) -> list[Path]:
    """``cantilever_converged.json`` and ``cantilever.md`` (values, and the cost of every run)."""
    reference_study.cache_clear()          # this study's records may be new
    converged = converged_tip(results)
    footer = provenance(results, results.converged())
    found = solved(results.converged())       # from the records: a rewrite with nothing new is identical
    converged["provenance"] = {"solved_until": found["latest"], "commits": found["commits"],
                               "written_by": "python -m studies reference",
                               "cases": sorted(c.case_id for c in results.converged())}
    for key, line in (("written", uncommitted(results.git)), ("solved", uncommitted_cases(found))):
        if line:
            converged["provenance"][f"uncommitted_{key}"] = line
    folder = results.output_dir
    folder.mkdir(parents=True, exist_ok=True)
    written = [write_json_atomic(folder / "cantilever_converged.json", converged, sort_keys=False)]
    lines = ["# Solid reference: cantilever under self-weight (SPEC 6 scene 2)", "",
             f"Method: {METHOD}. Tip = r(L,0,0) - (L,0,0).", "",
             "| material | tip dx (m) | tip dy (m) | observed order dx, dy | finest graded q2-q1 [48,4,4] dx, dy |",
             "|---|---|---|---|---|"]
    for model, e in converged["materials"].items():
        order = ", ".join(f"{e[c]['q2-q1']['order']:.2f}" if e[c]["q2-q1"]["order"] else "-" for c in ("dx", "dy"))
        lines.append(f"| {model} | {e['dx']['value']:.5f} +- {e['dx']['uncertainty']:.1e} | "
                     f"{e['dy']['value']:.5f} +- {e['dy']['uncertainty']:.1e} | {order} | "
                     f"{e['dx']['finest_q2-q1']:.5f}, {e['dy']['finest_q2-q1']:.5f} |")
    for table in (_cost_table(results), _dynamic_table(results)):
        lines += ["", f"## {table.title}", "", *table.markdown()]
    lines += ["", *footer]
    written.append(write_text_atomic(folder / "cantilever.md", "\n".join(lines) + "\n"))
    return written
