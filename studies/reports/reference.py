"""The converged solid reference of the cantilever tip, and the solid's stored runs behind it.

The solid reference is owned by ``reference_fem`` (docs/reference_fem.md):

* ``results/reference/cantilever_converged.json`` holds the converged tip
  of record per material (``python -m reference_fem.benchmark combine``):
  q2-q1 on meshes refined by 2 in every direction and graded towards the
  clamp, Richardson extrapolation; the uncertainty is the larger of the grid
  convergence index and the distance to the q2-dpc1 extrapolation.
* ``results/reference/cases/<material>/*.json`` holds every solid run made
  for it (``python -m reference_fem.benchmark cantilever MATERIAL``): the
  graded and uniform sequences of q2-q1 and q2-dpc1 up to [48, 4, 4], the
  serendipity s2-dpc1, the mean-dilatation q1-dg0, refinement along X only
  and other quadrature degrees, each with its DOFs and wall time.

The studies read both and never rerun the big solid meshes.  A missing file
means "no reference": the tables then say so instead of inventing one.  A
file that is there but cannot be read is bad input: :class:`StudyError`
with one line naming the file, which the runner prints as such.
"""
from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path

from studies.runner.definition import StudyError
from scene.provenance import REPOSITORY
from studies.reports.reporting import relative

RESULTS = REPOSITORY / "results" / "reference"
CONVERGED = RESULTS / "cantilever_converged.json"
CASES = RESULTS / "cases"
MODELS = {"NH": "neo-hookean", "MR": "mooney-rivlin"}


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
    date = (data.get("provenance") or {}).get("date", "?")
    return Reference(value, uncertainty, f"`{relative(path)}` ({date}): {data.get('method', '')}")


def model_of(results, sweep: str, material: str) -> str:
    """The ``material.model`` behind a material label of a sweep (``NH`` -> ``neo-hookean``)."""
    for case in results.converged(sweep, material=material) + results.failures(sweep, material=material):
        return case.scene["material"]["model"]
    return MODELS.get(material, material)


def _sequence(divisions: list, grading: float, quadrature: int) -> str:
    """Which refinement sequence of the reference benchmark a stored run belongs to."""
    if quadrature != 4:
        return f"quadrature degree {quadrature}"
    if grading != 1.0:
        return "graded"
    if divisions in ([12, 1, 1], [24, 2, 2], [48, 4, 4]):
        return "uniform"
    if divisions[1:] == [2, 2]:
        return "along X, 2x2 section"
    return "other"


def stored_runs(model: str, folder: Path = CASES) -> list[dict]:
    """Every stored solid run of material ``model``, one dict each, coarse to fine.

    Keys: ``element``, ``divisions``, ``grading``, ``quadrature``, ``mesh``
    (label, e.g. ``24x2x2 g1.1``), ``sequence`` (``graded``, ``uniform``,
    ``along X, 2x2 section``, ``quadrature degree N``), ``converged``,
    ``tip`` ((X, Y) or None), ``dofs``, ``newton_iterations``, ``wall_time_s``,
    ``date``, ``path``.  The grading is read from the record or, for the first
    graded runs that were stored without it, from the file name (``_g1.1000``).
    """
    rows = []
    for path in sorted(Path(folder, model).glob("*.json")):
        run = read_json(path)
        try:
            divisions = [int(n) for n in run["divisions"]]
            element = str(run["element"])
        except (KeyError, TypeError, ValueError) as err:
            raise StudyError(f"{relative(path)}: not a stored solid run (no element/divisions: "
                             f"{err.__class__.__name__}: {err})") from None
        grading = run.get("grading")
        if grading is None:
            grading = float(path.stem.rsplit("_g", 1)[1]) if "_g" in path.stem else 1.0
        quadrature = int(run.get("quadrature_degree") or 4)
        tip = run.get("tip_displacement")
        mesh = "x".join(map(str, divisions)) + (f" g{grading:.3g}" if grading != 1.0 else "")
        rows.append({"element": element, "divisions": divisions, "grading": float(grading),
                     "quadrature": quadrature, "mesh": mesh, "sequence": _sequence(divisions, grading, quadrature),
                     "converged": bool(run.get("converged")) and tip is not None,
                     "tip": tuple(tip[:2]) if run.get("converged") and tip else None,
                     "dofs": run.get("dofs"), "newton_iterations": run.get("newton_iterations"),
                     "wall_time_s": run.get("wall_time_s"), "message": run.get("message", ""),
                     "date": (run.get("provenance") or {}).get("date", "?"), "path": relative(path)})
    return sorted(rows, key=lambda r: (r["element"], r["sequence"], math.prod(r["divisions"])))


def stored_twin(scene: dict) -> dict | None:
    """The stored solid run of the same material, element, mesh, grading and quadrature."""
    ref = scene["reference"]
    for row in stored_runs(scene["material"]["model"]):
        if (row["element"] == ref["element"] and row["divisions"] == list(ref["divisions"])
                and abs(row["grading"] - ref["grading"]) < 1e-3 and row["quadrature"] == ref["quadrature_degree"]):
            return row
    return None
