"""Plotting helpers shared by the reports: one look for every figure.

Figures are PNG files written by matplotlib's Agg backend (no display
needed).  Each treatment keeps its colour in every figure and each layer
count its line style, so a reader learns the legend once::

    fig, axes = figure(1, 2)
    axes[0].plot(t, y, **style("fbar-constant", layers=3), label=label("fbar-constant", 3))
    save(fig, results.output_dir / "tip_y.png")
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
SOLID = {"color": "black", "linestyle": "-", "linewidth": 2.2, "alpha": 0.45}


def figure(rows: int = 1, cols: int = 1, width: float = 6.4, height: float = 4.2, **kw):
    """``(fig, flat list of axes)`` with a grid on every axis."""
    fig, axes = plt.subplots(rows, cols, figsize=(width * cols, height * rows), squeeze=False, **kw)
    flat = list(axes.ravel())
    for ax in flat:
        ax.grid(True, which="both", alpha=0.3)
    return fig, flat


def style(treatment: str, layers: int | str | None = None, marker: bool = False) -> dict:
    """Line keywords: colour by treatment, dashes (and markers) by layer count."""
    kw = {"color": COLOURS.get(treatment, "tab:gray")}
    if layers is not None:
        kw["linestyle"] = DASHES.get(int(layers), "-")
        if marker:
            kw["marker"] = MARKERS.get(int(layers), "o")
    return kw


def decorate(ax, xlabel: str, ylabel: str, title: str, legend: bool = True, fontsize: int = 7) -> None:
    """Axis labels (with units), title and legend of one panel."""
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    if legend:
        ax.legend(fontsize=fontsize)


def label(treatment: str, layers=None) -> str:
    return treatment if layers is None else f"{treatment}, NoL {layers}"


def save(fig, path: Path, source: str = "", title: str | None = None) -> Path:
    """Write ``path`` (PNG) atomically and close the figure.

    ``source`` (the regenerating command, commit and date, see
    :func:`studies.reports.reporting.stamp`) goes into the PNG's text metadata, so the
    file carries its own provenance."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    tmp = path.with_name(f".{path.name}.tmp.png")
    fig.savefig(tmp, dpi=110, metadata={"Source": source, "Software": f"matplotlib {matplotlib.__version__}"})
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
