"""The solid's own mesh convergence on the cantilever: one sequence per element technology.

Nothing here runs the solid.  The sequences are the stored runs of the solid
reference's benchmark (``results/reference/cases/``, :func:`studies.reports.reference.
stored_runs`), grouped by element technology and refinement sequence:

* ``graded``: refined by 2 in every direction and graded towards the clamp
  ([12,1,1] g1.21, [24,2,2] g1.1, [48,4,4] g1.049) -- the sequence the
  reference is extrapolated from (q2-q1) and cross-checked with (q2-dpc1);
* ``uniform``: the same without grading, which misses the clamp's edge
  singularity (q2-q1 and q2-dpc1 converge to values 0.6 % apart);
* ``along X, 2x2 section``: q2-q1 refined along the beam only;
* single runs of s2-dpc1, q1-dg0 and other quadrature degrees.

For each level the table gives the change from the previous one and, from
three levels, the Richardson value and the observed order, the way the
reference itself is obtained (docs/reference_fem.md).  A run that did not
converge is listed with its message.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from studies.reports import plots
from studies.reports.reference import stored_runs
from studies.reports.reporting import Table


@dataclass
class Sequence:
    name: str            # e.g. "q2-q1, graded"
    element: str
    rows: list           # stored runs (studies.reports.reference.stored_runs), coarse to fine


def sequences(model: str = "neo-hookean") -> list[Sequence]:
    grouped = {}
    for row in stored_runs(model):
        grouped.setdefault((row["element"], row["sequence"]), []).append(row)
    return [Sequence(f"{element}, {sequence}", element, sorted(rows, key=lambda r: math.prod(r["divisions"])))
            for (element, sequence), rows in grouped.items()]


def richardson(values, ratio=2.0):
    """(extrapolated value, observed order) from the last three levels, or (None, None) when
    the changes do not shrink monotonically at an order of at least 1."""
    if len(values) < 3:
        return None, None
    d1, d2 = values[-2] - values[-3], values[-1] - values[-2]
    if d1 * d2 <= 0 or abs(d2) >= abs(d1):
        return None, None
    p = math.log(d1 / d2) / math.log(ratio)
    if p < 1.0:   # changes that barely shrink: not in the asymptotic range, an extrapolation would be a guess
        return None, None
    return values[-1] + d2 / (ratio**p - 1), p


def _extrapolated(values):
    value, order = richardson(values)
    return f"{value:.5f} ({order:.1f})" if value is not None else "-"


def solid_table(reference, model: str = "neo-hookean") -> Table:
    t = Table(["sequence", "mesh", "DOFs", "tip X (m)", "tip Y (m)", "change X (m)", "change Y (m)",
               "error vs reference (%)", "Richardson X (order)", "Richardson Y (order)", "Newton it.",
               "wall (s)", "stored run"],
              title=f"Cantilever ({model}): the solid tip against the mesh, per element technology "
                    "(stored runs of the solid reference)")
    for seq in sequences(model):
        good = [r for r in seq.rows if r["converged"]]
        xs, ys = [r["tip"][0] for r in good], [r["tip"][1] for r in good]
        for row in seq.rows:
            if not row["converged"]:
                t.add([seq.name, row["mesh"], row["dofs"]] + [None] * 9
                      + [f"{row['path']} (not converged: {row['message']})"])
                continue
            n = good.index(row)
            t.add([seq.name, row["mesh"], row["dofs"], xs[n], ys[n],
                   xs[n] - xs[n - 1] if n else None, ys[n] - ys[n - 1] if n else None,
                   reference.error(row["tip"]) if reference else None,
                   _extrapolated(xs[:n + 1]), _extrapolated(ys[:n + 1]),
                   row["newton_iterations"], row["wall_time_s"], row["path"]])
    return t


def solid_figure(reference, model: str = "neo-hookean"):
    """Tip X and Y against DOFs, one line per sequence, the reference as a band."""
    fig, axes = plots.figure(1, 2, width=6.8, height=5.0)
    markers = dict(zip(("q2-q1", "q2-dpc1", "s2-dpc1", "q1-dg0", "q1"), "osD^v"))
    for ax, i, name in ((axes[0], 0, "X"), (axes[1], 1, "Y")):
        for seq in sequences(model):
            good = [r for r in seq.rows if r["converged"]]
            if not good:
                continue
            dash = {"graded": "-", "uniform": "--"}.get(seq.name.split(", ", 1)[1], ":")
            ax.plot([r["dofs"] for r in good], [r["tip"][i] for r in good], linestyle=dash,
                    marker=markers.get(seq.element, "x"), label=seq.name)
        if reference:
            v, u = reference.value[i], max(reference.uncertainty[i], 1e-5)
            ax.axhspan(v - u, v + u, color="gray", alpha=0.3, label="converged reference +- uncertainty")
            ax.axhline(v, color="gray", linewidth=0.8)
        ax.set_xscale("log")
        plots.decorate(ax, "DOFs", f"tip displacement {name} (m)", f"Solid ({model}): tip {name} against the mesh",
                       legend=False)
    plots.figure_legend(fig, axes, ncol=3)   # X and Y panels draw the same sequences
    return fig
