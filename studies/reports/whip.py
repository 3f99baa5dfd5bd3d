"""Report of the ``whip`` study: the rubber cantilever's whip out of its plane.

Every run of the rubber cantilever (SPEC 6 scene 3) is symmetric about the
plane Z = 0, so the tip's Z is the motion that breaks the symmetry.  A run
without a seed can leave the plane only from round-off (1e-16 m); this study
gives ANCF and the solid the same seed, gravity tilted by 1e-6 rad about X
(a lateral load of 1e-6 of the weight), and sets each seeded run beside its
unseeded twin (the ``rubber`` study's ANCF run of the same element, treatment
and layers, :func:`studies.reports.rubber.ancf_sweep`; the ``reference``
study's solid [60,2,2]).  The ANCF models are the 24-coordinate element's and
one layer of each richer element: the 42-coordinate element (SPEC 11), the
warping section (SPEC 12, 54 coordinates) and the cubic section (SPEC 12, 78).

A stable motion answers a seed of 1e-6 with a Z of order 1e-6 times the
motion's own scale (the tip moves ~0.3 m: Z ~ 1e-7 m), growing no faster
than the motion does; an unstable one grows exponentially, |Z| ~ exp(s t),
until it is as large as the motion.  The table gives |Z| at a few times, its
largest value, and the growth rate s fitted (least squares on ln |Z|) over
the times where |Z| lies between 1e-10 m and 1e-3 m, i.e. above round-off and
below the nonlinear saturation; ``whip.png`` draws |Z|(t) on a log axis, a
panel per element family (:data:`PANELS`: the 24-coordinate element's models,
then the richer sections', each with the solid), so that no two runs of a
panel share a colour; a richer element's curves carry its marker
(:data:`studies.reports.plots.RICHER_LOOKS`).
"""
from __future__ import annotations

import numpy as np

from studies.reports import models, plots
from studies.reports import rubber as rubber_report
from studies.reports.reference import reference_study
from studies.reports.reporting import Table, not_shown, other_study, provenance, stamp
from studies.reports.series import PLANAR_LIMIT, Run, Z_FLOOR, from_case, key_lines, model_label, out_of_plane

TIMES = (0.2, 0.4, 0.6, 0.8, 1.0, 1.25, 1.5)   # s: |Z| at these times (the scene's second; one run goes on)
WINDOW = (1e-10, 1e-3)                    # m: the range of |Z| the growth rate is fitted on


def growth_rate(run: Run) -> tuple[float | None, int]:
    """``(s, points)`` of the fit ln |Z| = a + s t over the times where |Z| is inside WINDOW; s to
    4 significant digits (the least-squares fit goes through LAPACK, whose round-off differs
    from CPU to CPU in the 15th digit)."""
    t, z = run.times(), np.abs(run.values("tip_displacement", 2))
    inside = (z > WINDOW[0]) & (z < WINDOW[1])
    if inside.sum() < 3:
        return None, int(inside.sum())
    slope = np.polyfit(t[inside], np.log(z[inside]), 1)[0]
    return float(f"{slope:.4g}"), int(inside.sum())     # a fit means a few digits: 4 (CSV_DIGITS' note)


def _z_at(run: Run, time: float) -> float | None:
    t = run.times()
    if time > t[-1] + 1e-9:
        return None
    return float(abs(np.interp(time, t, run.values("tip_displacement", 2))))


def pairs(results) -> list[tuple[str, Run, Run | None]]:
    """``(label, seeded run, its unseeded twin or None)`` for every converged case of the study."""
    rubber, reference = other_study(results, "rubber"), reference_study(results.output_dir.parent)
    found = []
    for case in results.converged("ancf"):
        treatment, layers = model_label(case)
        grid, ties = case.scene["beam"]["layers_z"], case.scene["beam"]["continuity"]
        plain = (rubber and grid == 1 and (ties == "position" or layers == 1)   # the rubber study's ties
                 and case.scene["analysis"]["end_time"] == 1.0)
        sweep = rubber_report.ancf_sweep(models.element(case))   # the rubber study's sweep of this element
        twin = rubber.one(sweep, treatment=treatment, layers=layers) if plain and sweep in rubber.sweeps else None
        label = (f"ANCF {models.describe(case)}"
                 + (f", to {case.scene['analysis']['end_time']:g} s" if case.scene["analysis"]["end_time"] != 1.0
                    else ""))
        found.append((label, from_case(case, "seeded"), from_case(twin, "no seed") if twin else None))
    for case in results.converged("solid"):
        twin = reference.one("rubber", mesh=case.label("mesh")) if reference else None
        found.append((f"solid q2-q1 {case.label('mesh')}", from_case(case, "seeded"),
                      from_case(twin, "no seed") if twin else None))
    return found


def table(found) -> Table:
    header = ["run", "seed", *(f"|Z| at {t:g} s (m)" for t in TIMES), "max |Z| (m)", "t of max (s)",
              "growth rate s (1/s)", "points fitted", "out of the plane"]
    t = Table(header, title="Rubber cantilever: the tip's Z with and without the out-of-plane seed")
    for label, seeded, plain in found:
        for run, seed in ((seeded, "1e-6 rad"), (plain, "none")):
            if run is None:
                continue
            z, when = out_of_plane(run)
            rate, points = growth_rate(run)
            t.add([label, seed, *(_z_at(run, time) for time in TIMES), z, when, rate, points,
                   "yes" if z > PLANAR_LIMIT else "no"])
    return t


def element_of(run: Run) -> str | None:
    """"24", "42", "54" or "78": the element of an ANCF run; None for a solid run."""
    return models.element(run.case) if run.case.solver == "ancf" else None


#: the panels of whip.png: (their titles, the elements of their ANCF runs); the solid is in each
PANELS = (("The 24-coordinate element", ("24",)),
          ("The richer sections (SPEC 11, 12)", models.RICHER))


def in_panel(found, elements) -> list:
    """The pairs of :func:`pairs` that a panel of ``elements`` draws: theirs and the solid's."""
    return [pair for pair in found if element_of(pair[1]) in (*elements, None)]


def draw(ax, found) -> None:
    """|Z|(t) of every pair on a log axis: a colour per pair, seeded solid, unseeded dotted,
    a richer element's marker on its curves."""
    for n, (label, seeded, plain) in enumerate(found):
        look = {"color": f"C{n}"}
        marker = plots.RICHER_LOOKS.get(element_of(seeded), (None, None))[1]
        if marker:
            look.update(marker=marker, markevery=20, markersize=5)   # every 20th output: not the values
        for run, dash, seed in ((seeded, "-", "seeded"), (plain, ":", "no seed")):
            if run is not None:
                ax.plot(run.times(), np.maximum(np.abs(run.values("tip_displacement", 2)), Z_FLOOR),
                        linestyle=dash, label=f"{label}, {seed}", **look)
    ax.axhline(PLANAR_LIMIT, color="gray", linewidth=0.8, linestyle="--", label="1 mm")
    ax.set_yscale("log")


TITLE = "Rubber cantilever: leaving the plane Z = 0, with and without a 1e-6 rad seed"


def figure(found):
    """whip.png: a panel per entry of :data:`PANELS`, its legend beside it."""
    fig, axes = plots.figure(len(PANELS), 1, width=9.0, height=5.0)
    for ax, (title, elements) in zip(axes, PANELS):
        draw(ax, in_panel(found, elements))
        plots.decorate(ax, "t (s)", "|tip Z| (m)", title)
    return fig


def report(results):
    out = results.output_dir
    found = pairs(results)
    notes = ["Seed: gravity tilted by 1e-6 rad about X, g = 9.81 (0, -cos 1e-6, -sin 1e-6) m/s^2. "
             f"Growth rate: least squares of ln |Z| against t where {WINDOW[0]:g} m < |Z| < {WINDOW[1]:g} m "
             "(empty: |Z| never in that range, i.e. no growth above round-off or never below 1 mm).", ""]
    notes += key_lines([run.case for _, run, _ in found]) + not_shown(results)
    written = table(found).write(out / "whip", notes=notes,
                                 footer=provenance(results, [run.case for _, run, _ in found]))
    written.append(plots.save(figure(found), out / "whip.png", stamp(results), title=TITLE))
    return written
