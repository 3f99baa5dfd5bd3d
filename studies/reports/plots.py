"""Plotting helpers shared by the reports: one look for every figure.

Figures are PNG files written by matplotlib's Agg backend (no display
needed).  Each treatment keeps its colour in every figure and each layer
count its line style, so a reader learns the legend once::

    fig, axes = figure(1, 2)
    axes[0].plot(t, y, **style("fbar-constant", layers=3), label=label("fbar-constant", 3))
    decorate(axes[0], "t (s)", "tip Y (m)", "Pendulum", legend=False)
    figure_legend(fig, axes)
    save(fig, results.output_dir / "tip_y.png")

**Legends never cover data**: a legend is drawn outside
the axes, either to the right of its panel (:func:`decorate`,
:func:`legend_beside`) or once below all panels when the panels draw the
same curves (:func:`figure_legend`).  The figures use matplotlib's
constrained layout, which makes room for both.
"""
from __future__ import annotations

import os
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402  (after choosing the backend)

COLOURS = {"full": "tab:red", "sri": "tab:blue", "fbar-constant": "tab:green",
           "fbar-linear": "tab:orange", "fbar-quadratic": "tab:purple", "fbar-cubic": "tab:brown",
           "solid": "black"}
DASHES = {1: ":", 2: "--", 3: "-", 4: "-.", 5: (0, (5, 1, 1, 1))}
MARKERS = {1: "v", 2: "s", 3: "o", 4: "D", 5: "^"}
QUADRATIC_DASH = (0, (8, 2, 2, 2))          # the 42-coordinate element, whatever its layers
#: element label -> (line style, marker) of the richer sections, whatever their layers
RICHER_LOOKS = {"42": (QUADRATIC_DASH, "*"), "54": ((0, (1, 1.5)), "D"), "78": ((0, (5, 2)), "p")}
SOLID = {"color": "black", "linestyle": "-", "linewidth": 2.2, "alpha": 0.45}
# The solid's other stored runs beside its reference: grey, told apart by their dashes.
SOLID_OTHERS = ({"color": "gray", "linestyle": "--", "linewidth": 1.0},
                {"color": "gray", "linestyle": "-.", "linewidth": 1.0},
                {"color": "gray", "linestyle": (0, (1, 1.5)), "linewidth": 1.2},
                {"color": "gray", "linestyle": (0, (6, 2, 1, 2, 1, 2)), "linewidth": 1.0})
LEGEND_FONTSIZE = 7


def figure(rows: int = 1, cols: int = 1, width: float = 6.4, height: float = 4.2, **kw):
    """``(fig, flat list of axes)`` with a grid on every axis, in constrained layout.

    Constrained layout (not ``tight_layout``) because it makes room for the
    legends outside the axes, beside a panel or below the figure."""
    kw.setdefault("layout", "constrained")
    fig, axes = plt.subplots(rows, cols, figsize=(width * cols, height * rows), squeeze=False, **kw)
    flat = list(axes.ravel())
    for ax in flat:
        ax.grid(True, which="both", alpha=0.3)
    return fig, flat


def style(treatment: str, layers: int | str | None = None, marker: bool = False, element: str = "24") -> dict:
    """Line keywords: colour by treatment, dashes (and markers) by layer count; the
    richer elements (``element`` "42", "54", "78", :mod:`studies.reports.models`) have a look of
    their own at any layer count: a thick dash-dot line and a star for the 42-coordinate element,
    a thick dotted line and a diamond for the warping section (54), a thick dashed line and a
    pentagon for the cubic one (78)."""
    kw = {"color": COLOURS.get(treatment, "tab:gray")}
    if element in RICHER_LOOKS:
        dash, star = RICHER_LOOKS[element]
        kw.update(linestyle=dash, linewidth=2.0)
        if marker:
            kw["marker"] = star
        return kw
    if layers is not None:
        kw["linestyle"] = DASHES.get(int(layers), "-")
        if marker:
            kw["marker"] = MARKERS.get(int(layers), "o")
    return kw


def solid_style(n: int) -> dict:
    """Line keywords of the solid's ``n``-th stored run (0: the reference)."""
    return SOLID if n == 0 else SOLID_OTHERS[(n - 1) % len(SOLID_OTHERS)]


def decorate(ax, xlabel: str, ylabel: str, title: str, legend: bool = True,
             fontsize: int = LEGEND_FONTSIZE) -> None:
    """Axis labels (with units), title and, with ``legend``, the panel's legend beside it."""
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    if legend:
        legend_beside(ax, fontsize=fontsize)


def legend_beside(ax, fontsize: int = LEGEND_FONTSIZE, **kw):
    """The panel's legend to the right of its axes, top-aligned: outside every curve."""
    if not ax.get_legend_handles_labels()[1]:
        return None
    return ax.legend(loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0,
                     fontsize=fontsize, **kw)


def figure_legend(fig, axes, ncol: int = 2, fontsize: int = LEGEND_FONTSIZE):
    """One legend below all panels, for panels that draw the same curves.

    Entries are collected over ``axes`` in order, one per label (a label
    keeps the look of its first curve: the studies give one run one look in
    every panel), so a curve drawn in only one panel is listed too."""
    entries: dict = {}
    for ax in axes:
        for handle, text in zip(*ax.get_legend_handles_labels()):
            entries.setdefault(text, handle)
    if not entries:
        return None
    return fig.legend(list(entries.values()), list(entries), loc="outside lower center",
                      ncol=min(ncol, len(entries)), fontsize=fontsize)


def label(treatment: str, layers=None) -> str:
    return treatment if layers is None else f"{treatment}, NoL {layers}"


# The PNG text chunks of every figure besides its Source: fixed, so that the same figure is the same
# bytes (matplotlib would write its own version as "Software"; the Agg PNG has no date of its own).
METADATA = {"Software": "matplotlib (studies/reports/plots.py)"}


def save(fig, path: Path, source: str = "", title: str | None = None) -> Path:
    """Write ``path`` (PNG) atomically and close the figure.

    ``source`` (the regenerating command and where the cases shown were
    solved, from their records: :func:`studies.reports.reporting.stamp`) goes
    into the PNG's text metadata, so the file carries its own provenance.
    Nothing else varies: the same figure from the same records is the same
    bytes, and a rerun with nothing to recompute leaves git clean."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    if title:
        fig.suptitle(title)
    tmp = path.with_name(f".{path.name}.tmp.png")
    fig.savefig(tmp, dpi=110, metadata={**METADATA, "Source": source})
    plt.close(fig)
    os.replace(tmp, path)
    return path


def pareto_front(points):
    """Indices of the points ``(cost, error)`` that no other point beats in both."""
    order = sorted(range(len(points)), key=lambda i: (points[i][0], points[i][1]))
    front, best = [], float("inf")
    for i in order:
        if points[i][1] < best:
            front.append(i)
            best = points[i][1]
    return front
