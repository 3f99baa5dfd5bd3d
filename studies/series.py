"""Time series of the dynamic studies: reading them, comparing them, finding the solid's.

Both solvers report a dynamic run the same way: ``time_series`` holds ``t``,
``tip_displacement`` ([x, y, z] per output time) and one entry per probe,
``lines[name]`` holds ``s``, ``times`` and ``values`` (one list per time).
A :class:`Run` wraps either a study case or a stored solid result file, so
the reports treat them alike.

Differences between two runs are taken on the times of the first run inside
the time span both cover, the second run linearly interpolated (both write
at the scene's ``output_step``, so usually no interpolation happens):
``max |a - b|`` and ``RMS(a - b)``.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from studies.provenance import REPOSITORY
from studies.reporting import relative
from studies.reference import read_json

DYNAMICS = REPOSITORY / "results" / "reference" / "dynamics"


@dataclass(frozen=True)
class Run:
    """One dynamic run: a label, its result dict, and where it came from."""
    label: str
    result: dict
    source: str
    case: object = None      # the CaseResult, if it is a case of a study

    def times(self) -> np.ndarray:
        return np.asarray(self.result["time_series"]["t"], float)

    def values(self, key: str, component: int | None = None) -> np.ndarray:
        data = np.asarray(self.result["time_series"][key], float)
        return data if component is None else data[:, component]

    def line(self, name: str, time: float):
        """``(s, values)`` of line ``name`` at ``time``, or None if it was not written then."""
        line = (self.result.get("lines") or {}).get(name)
        if not line:
            return None
        for t, values in zip(line["times"], line["values"]):
            if abs(t - time) < 1e-9:
                return np.asarray(line["s"], float), np.asarray(values, float)
        return None


def from_case(case, label: str) -> Run:
    return Run(label, case.result, f"case {case.case_id} ({case.name})", case)


def difference(a: Run, b: Run, key: str, component: int | None = None, until: float | None = None) -> dict | None:
    """``{"max", "rms", "t_max", "span"}`` of a - b over their common time span (up to ``until``)."""
    ta, tb = a.times(), b.times()
    va, vb = a.values(key, component), b.values(key, component)
    inside = (ta >= tb[0] - 1e-12) & (ta <= tb[-1] + 1e-12)
    if until is not None:
        inside &= ta <= until + 1e-12
    if inside.sum() < 2:
        return None
    delta = va[inside] - np.interp(ta[inside], tb, vb)
    worst = int(np.argmax(np.abs(delta)))
    return {"max": float(np.abs(delta).max()), "rms": float(np.sqrt(np.mean(delta**2))),
            "t_max": float(ta[inside][worst]), "span": (float(ta[inside][0]), float(ta[inside][-1]))}


def _describe(result: dict) -> str:
    divisions = "x".join(map(str, result.get("divisions") or [])) or "?"
    step = (result.get("statistics") or {}).get("max_step")
    return f"solid {result.get('element', '?')} {divisions}" + (f", dt {step:.0e} s" if step else "")


def stored_solid_runs(scene: str, model: str, folder: Path = DYNAMICS) -> list[Run]:
    """Solid results ``{scene}_*.reference.json`` of material ``model`` in ``folder``.

    These are the solid reference's own dynamic runs (``python -m
    reference_fem.benchmark dynamics``), finest mesh first.  A run that
    stopped early (``converged: false``) still holds the time series of
    every step that converged; it is kept, and its label says where it
    stopped, so a comparison covers only that span."""
    runs = []
    for path in sorted(Path(folder).glob(f"{scene}_*.reference.json")):
        result = read_json(path)
        series = result.get("time_series") or {}
        if result.get("material", model) != model or len(series.get("t", ())) < 2:
            continue
        label = f"{_describe(result)} ({path.name.split('.')[0]})"
        if not result.get("converged"):     # a run that stopped keeps the steps that converged
            label += f", stopped at t = {series['t'][-1]:.2f} s"
        runs.append(Run(label, result, f"`{relative(path)}`"))
    return sorted(runs, key=lambda r: -np.prod(r.result.get("divisions") or [0]))


def model_label(case) -> tuple[str, int]:
    """``(treatment, NoL)`` of an ANCF case, read from its resolved scene."""
    return case.scene["locking"]["treatment"], case.scene["beam"]["layers"]


def plot_runs(ax, ancf: list[Run], solids: list[Run], key: str, component: int | None = None):
    """ANCF runs coloured by treatment and dashed by NoL; the solid runs in black/grey."""
    from studies import plots   # noqa: PLC0415 (matplotlib only for figures)
    for run in ancf:
        treatment, layers = model_label(run.case)
        ax.plot(run.times(), run.values(key, component), linewidth=1.3, label=run.label,
                **plots.style(treatment, layers))
    for n, run in enumerate(solids):
        kw = plots.SOLID if n == 0 else {"color": "gray", "linestyle": "--", "linewidth": 1.0}
        ax.plot(run.times(), run.values(key, component), label=run.label, **kw)
