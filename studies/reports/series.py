"""Time series of the dynamic studies: reading them, comparing them, finding the solid's.

Both solvers report a dynamic run the same way: ``time_series`` holds ``t``,
``tip_displacement`` ([x, y, z] per output time) and one entry per probe,
``lines[name]`` holds ``s``, ``times`` and ``values`` (one list per time).
A :class:`Run` wraps a study case (an ANCF run, or a solid run of the study
``reference``), so the reports treat them alike.

Differences between two runs are taken on the times of the first run inside
the time span both cover, the second run linearly interpolated (both write
at the scene's ``output_step``, so usually no interpolation happens):
``max |a - b|`` and ``RMS(a - b)``.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from studies.reports import models

from studies.reports.reporting import Table
from studies.reports.reference import RESULTS, reference_study, reported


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


def difference(a: Run, b: Run, key: str, component: int | None = None, until: float | None = None,
               magnitude: bool = False) -> dict | None:
    """``{"max", "rms", "t_max", "span"}`` of a - b over their common time span (up to ``until``);
    of |a| - |b| with ``magnitude``."""
    ta, tb = a.times(), b.times()
    va, vb = a.values(key, component), b.values(key, component)
    if magnitude:
        va, vb = np.abs(va), np.abs(vb)
    inside = (ta >= tb[0] - 1e-12) & (ta <= tb[-1] + 1e-12)
    if until is not None:
        inside &= ta <= until + 1e-12
    if inside.sum() < 2:
        return None
    delta = va[inside] - np.interp(ta[inside], tb, vb)
    worst = int(np.argmax(np.abs(delta)))
    return {"max": float(np.abs(delta).max()), "rms": float(np.sqrt(np.mean(delta**2))),
            "t_max": float(ta[inside][worst]), "span": (float(ta[inside][0]), float(ta[inside][-1]))}


PLANAR_LIMIT = 1e-3   # m: a run whose tip leaves the plane Z = 0 by more is flagged in its table row


def out_of_plane(run: Run) -> tuple[float, float]:
    """``(max |Z| of the tip over the run (m), the time of it)``: every scene of the study is
    symmetric about Z = 0, so any Z is the motion breaking that symmetry."""
    z = np.abs(run.values("tip_displacement", 2))
    worst = int(np.argmax(z))
    return float(z[worst]), float(run.times()[worst])


def plane_columns(run: Run) -> list:
    """The three out-of-plane cells of a table row: max |Z| (mm), its time, the flag."""
    z, t = out_of_plane(run)
    return [1e3 * z, t, f"yes: leaves the plane by more than {1e3 * PLANAR_LIMIT:g} mm" if z > PLANAR_LIMIT else "no"]


PLANE_HEADER = ["max |Z_tip| (mm)", "t of max |Z_tip| (s)", "out of the plane"]


def _describe(result: dict) -> str:
    divisions = "x".join(map(str, result.get("divisions") or [])) or "?"
    step = (result.get("statistics") or {}).get("max_step")
    return f"solid {result.get('element', '?')} {divisions}" + (f", dt {step:.0e} s" if step else "")


def stored_solid_runs(scene: str, model: str, root: Path = RESULTS) -> list[Run]:
    """The solid's dynamic runs of scene ``scene`` (``pendulum``, ``rubber_cantilever``) and
    material ``model``: the records of the study ``reference`` under ``root``.

    The runs that reached the end first, then the most elements along the
    beam, then the finest section and, on one mesh, the smallest time step
    (ties in the study's declaration order: the pendulum's line pin before its
    point pin, the scenes' own rho_inf before the damped runs').  The first is
    the reference: a finer section on a shorter mesh does not outrank it.
    A run that stopped early (not converged) still holds the time series of
    every step that converged; it is kept, and its label says where it
    stopped, so a comparison covers only that span."""
    study = reference_study(Path(root))
    runs = []
    for entry in (study.converged() + study.failures()) if study else ():
        if entry.scene["scene"]["name"] != scene or entry.scene["material"]["model"] != model:
            continue
        result = reported(entry)
        series = result.get("time_series") or {}
        if len(series.get("t", ())) < 2:
            continue
        label = f"{_describe(result)} ({entry.name})"
        if not result.get("converged"):     # a run that stopped keeps the steps that converged
            label += f", stopped at t = {series['t'][-1]:.2f} s"
        runs.append(Run(label, result, f"`results/reference/cases/{entry.case_id}.json`", entry))
    return sorted(runs, key=lambda r: (not r.result.get("converged"), -_along(r), -_cells(r), _step(r)))


def _along(run: Run) -> int:
    """The elements along the beam: what the references' convergence rests on (docs/reference_fem.md)."""
    return int((run.result.get("divisions") or [0])[0])


def _cells(run: Run) -> int:
    return int(np.prod(run.result.get("divisions") or [0]))


def _step(run: Run) -> float:
    """The run's (largest) time step, to 6 digits: the step ending on an output time is a few ulps off."""
    return float(f"{(run.result.get('statistics') or {}).get('max_step') or np.inf:.6g}")


SOLID_TABLE_NOTE = (
    "The stored solid runs (the study reference, results/reference/cases/): the runs that reached the end first, then the finest "
    "mesh, on one mesh the smaller step; the first is the reference. Between two meshes at one step: the "
    "coarser mesh's error; between two steps on one mesh: the time integration's; line pin against point pin: "
    "the joint model's (docs/reference_fem.md). min det F: over every quadrature point and output time (runs "
    "made before it was recorded show '-').")


def solid_table(solids: list[Run], spans, title: str):
    """The solid's own mesh and time-step convergence: every stored run against the first.

    A row per run: its cost (DOFs, steps, rejections, Newton iterations, wall
    time), how far it got, the smallest ``det F`` at any quadrature point over
    the run (the runs that record it), and the largest tip difference from the
    first run (the reference) up to each of ``spans`` and over the whole span
    both cover.  Differences between two meshes at one step size are the
    mesh's share of the error, between two step sizes on one mesh the time
    integration's."""
    header = ["run", "DOFs", "dt (s)", "steps (rejected)", "Newton it.", "wall (s)", "end reached (s)",
              "min det F at quadrature points"]
    header += [f"max |dX|, |dY| from the first over 0-{t:g} s (mm)" for t in spans]
    table = Table(header + ["max |dX|, |dY| over the common span (mm)"] + PLANE_HEADER, title=title)
    ref = solids[0] if solids else None
    for run in solids:
        stats = run.result.get("statistics") or {}
        min_j = run.result["time_series"].get("min_J")
        row = [run.label, run.result.get("dofs"), _step(run),
               f"{stats.get('steps')} ({stats.get('rejected_steps')})", stats.get("newton_iterations"),
               run.result.get("wall_time_s"), float(run.times()[-1]), min(min_j) if min_j else None]
        for until in (*spans, None):
            if run is ref:
                row.append("reference")
                continue
            d = [difference(run, ref, "tip_displacement", i, until=until) for i in (0, 1)]
            row.append(None if None in d else f"{1e3 * d[0]['max']:.1f}, {1e3 * d[1]['max']:.1f}")
        table.add(row + plane_columns(run))
    return table


def key_lines(cases) -> list[str]:
    """Notes lines saying what the prefixes ``42: ``, ``54: ``, ``78: `` of the ANCF configurations
    among ``cases`` mean (:func:`studies.reports.models.prefix_key`, then a blank line); none if no
    case is of a richer element, so a table names only what it shows."""
    key = models.prefix_key([c for c in cases if c is not None])
    return [key, ""] if key else []


def model_label(case) -> tuple[str, int]:
    """``(treatment, NoL)`` of an ANCF case, read from its resolved scene."""
    return case.scene["locking"]["treatment"], case.scene["beam"]["layers"]


def plot_runs(ax, ancf: list[Run], solids: list[Run], key: str, component: int | None = None):
    """ANCF runs coloured by treatment and dashed by NoL, each richer element (42, 54, 78) a look of
    its own at any NoL (:func:`studies.reports.models.style_of`); the solid runs in black/grey, each
    its own dashes."""
    from studies.reports import plots   # noqa: PLC0415 (matplotlib only for figures)
    for run in ancf:
        ax.plot(run.times(), run.values(key, component), **{"linewidth": 1.3, **models.style_of(run.case)},
                label=run.label)
    for n, run in enumerate(solids):
        ax.plot(run.times(), run.values(key, component), label=run.label, **plots.solid_style(n))


Z_FLOOR = 1e-18   # m: |Z| below this is drawn at it (exact zeros on a log axis)


def plot_out_of_plane(ax, ancf: list[Run], solids: list[Run]):
    """|Z| of the tip against time on a log axis, styled like :func:`plot_runs`: round-off
    (1e-15 m) and its growth are visible, and the 1 mm flag of the tables is drawn."""
    from studies.reports import plots   # noqa: PLC0415 (matplotlib only for figures)
    for run in ancf:
        ax.plot(run.times(), np.maximum(np.abs(run.values("tip_displacement", 2)), Z_FLOOR),
                **{"linewidth": 1.3, **models.style_of(run.case)}, label=run.label)
    for n, run in enumerate(solids):
        ax.plot(run.times(), np.maximum(np.abs(run.values("tip_displacement", 2)), Z_FLOOR), label=run.label,
                **plots.solid_style(n))
    ax.axhline(PLANAR_LIMIT, color="gray", linewidth=0.8, linestyle=":")
    ax.set_yscale("log")
