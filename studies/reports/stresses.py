"""Report of the ``stresses`` study: what the treatments and the layers do to the stresses.

The static cantilever (SPEC 6 scene 2).  Along the height (z = 0) at the
stations of the study both solvers report the Cauchy stress sigma (global
frame), the displacement (which gives the deformed section's frame,
:func:`section_frame`) and their own pressure p (SPEC 10; for ANCF the treatment's p = k (J* - 1), for the solid
the pressure field of its mixed form).  Against the solid's finest q2-q1
mesh (REFERENCE_MESH), at the same 21 material points, each profile's error is

    e_f = max_points |f - f_solid| / max_points |f_solid|,

for f = sigma_nn (bending: the normal stress on the deformed section, n its
normal), sigma_nt (the shear stress on it, where it is not negligible:
SHEAR_FLOOR) and p, per station and side
(``profiles.csv``), and its worst over the stations away from the clamp,
and at the clamp station apart (the solid's stress is singular at the
clamped edges, so there it is a mesh-dependent number, not a reference):
``profiles.md``.  ``solid.md``: the solid's own meshes against its finest at
the same points.  ``equilibrium.md``: the section resultants of every run
against statics of its own deformed beam (SPEC 10),

    |N - m g| / (m g),   |M - (c - r_c) x m g| / |(c - r_c) x m g|,

c the deformed centre of mass of the part beyond the station, r_c the
section's deformed centroid.  ``profiles_*.png`` draw sigma_nn, sigma_nt, p
against the height (:func:`profile_cases`).  The ANCF models: the
24-coordinate element with NoL 1-5 and every treatment, each richer element
-- the 42-coordinate element (SPEC 11), the warping section and the cubic
section (SPEC 12; 54 and 78 coordinates) -- with NoL 1-3 and every
treatment, the 24-coordinate NoL 3 and 5 with surface-shear ties and the
3 x 3 layer grid (:data:`ANCF_SWEEPS`).  The rubber cantilever: the fibre
stress (sigma_xx of the straight beam, :func:`rubber_series`) at the top and
bottom surface at x = 0.1 L over time (``rubber.md``, ``rubber.png``), for
the models of its sweep, the richer elements among them.  Every table of
ANCF models says what their prefixes mean (:func:`key`).  ``refinement.md``: the
closest models refined along the beam, 48 to 384 elements, and what each error
sequence says (converging to the target, to a model error, or not converging;
:mod:`studies.reports.stress_refinement`), at the node station 0.5 L for each side
and for the mean of the two sides' profiles.
"""
from __future__ import annotations

import numpy as np

from studies.reports import models, plots
from studies.reports.reporting import Table, not_shown, provenance, stamp

REFERENCE_MESH = "q2-q1 64x10x10"
CLAMP = "clamp_0p02L"
MIDDLE = "0p5L"          # a node of the 48-element mesh: the worse of its two sides
QUANTITIES = ("sigma_nn", "sigma_nt", "p")
SPANS = (0.3, 1.0)      # s: the rubber's differences up to these times (the whip starts after 0.6 s)
# The shear stress is compared where its peak is at least this fraction of the section's peak bending
# stress: from 0.5 L on it is 1-3 % of it, and there the solid's own meshes differ by 10-60 % in it
# (solid.md: the C0 solid's pointwise shear near a free surface is not converged at that level).
SHEAR_FLOOR = 0.05
#: what profiles.md says of its errors and of its stations
PROFILES_NOTE = ("e_f = max over the 21 points of |f - f_solid| / max |f_solid| (module docstring); the shear "
                 f"stress only where its peak is at least {SHEAR_FLOOR:g} of the peak bending stress (x <= 0.25 L "
                 "here; beyond, the solid's own meshes disagree on it). Stations "
                 "0.25, 0.5, 0.75 L are nodes of the 48-element ANCF mesh: minus and plus are the elements "
                 "below and above. ANCF p is the treatment's own k (J* - 1) (docs/ancf.md, \"Stresses and "
                 "section resultants\"), the solid's p its mixed pressure field.")
#: the cantilever's sweeps of the richer elements, one per element (``ancf-42``, ``ancf-54``, ``ancf-78``)
RICHER_SWEEPS = tuple(f"ancf-{element}" for element in models.RICHER)
#: the cantilever's ANCF sweeps: the 24-coordinate element with position ties, the richer elements,
#: surface-shear ties and a 3 x 3 grid (studies/definitions/stresses.toml)
ANCF_SWEEPS = ("ancf", *RICHER_SWEEPS, "ancf-ties", "ancf-grid")
#: runs that only confirm a model under refinement for the robust rule (the recommendations read them)
CONFIRMING_SWEEPS = ("full-refined",)
#: the sweep whose runs report the recovered stress beside their own (studies/definitions/stresses.toml)
RECOVERED_SWEEP = "recovered"
#: the profile figures' curves, a readable few of the sweeps: (sweeps, layers, treatments)
PROFILE_CURVES = ((("ancf",), ("1", "3", "5"), ("sri", "fbar-constant")),
                  (RICHER_SWEEPS, ("1",), ("sri", "fbar-linear")))


def stations(result) -> list[str]:
    """The stations of a result's stress lines, in declaration order (``0p1L``, ``0p25L_minus``, ...)."""
    return [name[len("stress_"):] for name in result["lines"] if name.startswith("stress_")]


def section_frame(result, station) -> tuple[np.ndarray, np.ndarray]:
    """(n, t): the deformed section's normal and its fibre direction in the X-Y plane.

    t is the chord from the bottom to the top point of the deformed section line
    (the run's own displacements), n = t turned by -90 degrees about Z.  The beam
    turns by up to 60 degrees here, so global sigma_xx and sigma_xy would mix the
    bending and the shear stress; n . sigma n and t . sigma n are the section's."""
    line = result["lines"][f"displacement_{station}"]
    u = np.asarray(line["values"], float)
    s = np.asarray(line["s"], float)
    chord = (u[-1] - u[0]) + [0.0, s[-1], 0.0]
    t = chord / np.linalg.norm(chord)
    return np.array([t[1], -t[0], 0.0]), t


def profile(result, station, recovered: bool = False) -> dict[str, np.ndarray]:
    """sigma_nn, sigma_nt (section frame) and p at the line's points, and the height y of each point:
    of the run's own stress, or of its recovered stress (``recovered_{station}``, ANCF only; its
    pressure is tr sigma_R / 3, docs/ancf.md "Stresses")."""
    line = result["lines"][f"{'recovered' if recovered else 'stress'}_{station}"]
    stress = np.asarray(line["values"], float)                                      # (points, 3, 3)
    s = np.asarray(line["s"], float)
    n, t = section_frame(result, station)
    p = (np.trace(stress, axis1=-2, axis2=-1) / 3.0 if recovered
         else np.asarray(result["lines"][f"pressure_{station}"]["values"], float))
    return {"y": s - s[-1] / 2, "sigma_nn": stress @ n @ n, "sigma_nt": stress @ n @ t, "p": p}


def errors(result, reference, station, recovered: bool = False) -> dict[str, float | None]:
    """e_f of each quantity at a station (of the run's recovered stress if ``recovered``) against the
    reference's own; None for a shear stress too small to compare (SHEAR_FLOOR)."""
    mine, ref = profile(result, station, recovered), profile(reference, station)
    scale = {q: float(np.max(np.abs(ref[q]))) for q in QUANTITIES}
    return {q: (None if q == "sigma_nt" and scale[q] < SHEAR_FLOOR * scale["sigma_nn"]
                else float(np.max(np.abs(mine[q] - ref[q])) / scale[q])) for q in QUANTITIES}


def worst(values) -> float | None:
    values = [v for v in values if v is not None]
    return max(values) if values else None


def ancf_label(case) -> str:
    return models.describe(case)


def ancf_cases(results) -> list:
    return [case for sweep in ANCF_SWEEPS for case in results.converged(sweep)]


def profile_tables(results, reference):
    """(summary Table, per-station Table) of the ANCF profile errors against the solid."""
    summary = Table(["model", *(f"max e_{q} away from the clamp" for q in QUANTITIES), "worst station",
                     *(f"e_{q} at x = 0.5 L" for q in ("sigma_nn", "p")),
                     *(f"e_{q} at x = 0.02 L" for q in QUANTITIES), "wall (s)"],
                    title="Cantilever stresses: ANCF profiles through the height against the solid "
                          f"({REFERENCE_MESH})")
    detail = Table(["model", "station", *(f"e_{q}" for q in QUANTITIES)],
                   title="Profile errors per station and side")
    for case in ancf_cases(results):
        per = {st: errors(case.result, reference.result, st) for st in stations(case.result)}
        away = {st: e for st, e in per.items() if st != CLAMP}
        station = max(away, key=lambda st: worst(away[st].values()))
        middle = [per[st] for st in (MIDDLE + "_minus", MIDDLE + "_plus")]
        summary.add([ancf_label(case), *(worst(e[q] for e in away.values()) for q in QUANTITIES), station,
                     *(worst(e[q] for e in middle) for q in ("sigma_nn", "p")),
                     *(per[CLAMP][q] for q in QUANTITIES), case.wall_time_s])
        for st, e in per.items():
            detail.add([ancf_label(case), st, *(e[q] for q in QUANTITIES)])
    return summary, detail


def solid_table(results, reference) -> Table:
    t = Table(["mesh", "DOFs", *(f"max e_{q} away from the clamp" for q in QUANTITIES),
               *(f"e_{q} at x = 0.02 L" for q in QUANTITIES), "wall (s)"],
              title=f"The solid's own convergence at the same points (against {REFERENCE_MESH})")
    for case in results.converged("solid"):
        per = {st: errors(case.result, reference.result, st) for st in stations(case.result)}
        away = [e for st, e in per.items() if st != CLAMP]
        t.add([case.label("mesh"), case.result.get("dofs"), *(worst(e[q] for e in away) for q in QUANTITIES),
               *(per[CLAMP][q] for q in QUANTITIES), case.wall_time_s])
    return t


def equilibrium(section: dict, gravity) -> tuple[float, float]:
    """Relative residuals of the section's force and moment against statics of the part beyond."""
    weight = section["mass_beyond"] * np.asarray(gravity, float)
    arm = np.subtract(section["centre_of_mass_beyond"], section["centroid"])
    moment = np.cross(arm, weight)
    return (float(np.linalg.norm(np.subtract(section["force"], weight)) / np.linalg.norm(weight)),
            float(np.linalg.norm(np.subtract(section["moment"], moment)) / np.linalg.norm(moment)))


def equilibrium_table(results) -> Table:
    t = Table(["model", "section", "x (m)", "|N - m g| / m g", "|M - (c - r_c) x m g| / |M|", "M_z (N m)"],
              title="Section resultants against statics of the deformed beam (SPEC 10)")
    for sweep in ("solid", *ANCF_SWEEPS):
        for case in results.converged(sweep):
            gravity = case.scene["gravity"]["acceleration"]
            label = f"solid {case.label('mesh')}" if sweep == "solid" else f"ANCF {ancf_label(case)}"
            for name, section in case.result.get("sections", {}).items():
                force, moment = equilibrium(section, gravity)
                t.add([label, name, section["x"], force, moment, section["moment"][2]])
    return t


def profile_cases(results) -> list:
    """The ANCF cases the profile figures draw (:data:`PROFILE_CURVES`), in that order."""
    return [c for sweeps, layers, treatments in PROFILE_CURVES for sweep in sweeps
            for c in results.converged(sweep) if c.label("layers") in layers and c.label("treatment") in treatments]


def profile_figure(results, reference, station, title):
    """sigma_nn, sigma_nt and p against the height at ``station``: :func:`profile_cases`, each
    element in its own look (models.style_of), beside every mesh of the solid."""
    fig, axes = plots.figure(1, 3, width=4.2, height=4.6)
    shown = profile_cases(results)
    names = {"sigma_nn": "sigma_nn (Pa)", "sigma_nt": "sigma_nt (Pa)", "p": "p (Pa)"}
    for ax, q in zip(axes, QUANTITIES):
        for case in shown:
            prof = profile(case.result, station)
            ax.plot(prof[q], prof["y"], label=f"ANCF {ancf_label(case)}", **models.style_of(case))
        for n, case in enumerate(results.converged("solid")):
            prof = profile(case.result, station)
            ax.plot(prof[q], prof["y"], label=f"solid {case.label('mesh')}", **plots.solid_style(
                0 if case is reference else n + 1))
        ax.ticklabel_format(axis="x", style="sci", scilimits=(-3, 3))   # Pa: 1e5, not 750000 per tick
        plots.decorate(ax, names[q], "y (m)", f"{q} at {title}", legend=False)
    plots.figure_legend(fig, axes, ncol=4)
    return fig


#: the recovered stress figure's runs: the models of the ``recovered`` sweep at this resolution
RECOVERED_FIGURE_ELEMENTS = 96
RECOVERED_FIGURE_MODELS = ("42: fbar-constant NoL 1", "78: fbar-constant NoL 1", "fbar-constant NoL 5")


def recovered_figure(results, reference, station, title):
    """sigma_nn, sigma_nt and p against the height at ``station``: the solid's reference, and of the
    :data:`RECOVERED_FIGURE_MODELS` at :data:`RECOVERED_FIGURE_ELEMENTS` elements the element's own
    stress (thin) and the recovered one (the model's look)."""
    fig, axes = plots.figure(1, 3, width=4.2, height=4.6)
    shown = [c for c in results.converged(RECOVERED_SWEEP) if c.label("model") in RECOVERED_FIGURE_MODELS
             and c.scene["beam"]["elements"] == RECOVERED_FIGURE_ELEMENTS]
    ref = profile(reference.result, station)
    for ax, q in zip(axes, QUANTITIES):
        ax.plot(ref[q], ref["y"], label=f"solid {reference.label('mesh')}", **plots.solid_style(0))
        for case in shown:
            style = models.style_of(case)
            own, recovered = profile(case.result, station), profile(case.result, station, recovered=True)
            ax.plot(own[q], own["y"], color=style["color"], linewidth=0.8, linestyle=":",
                    label=f"ANCF {ancf_label(case)}, {RECOVERED_FIGURE_ELEMENTS} el., own")
            ax.plot(recovered[q], recovered["y"], label=f"ANCF {ancf_label(case)}, recovered", **style)
        ax.ticklabel_format(axis="x", style="sci", scilimits=(-3, 3))
        plots.decorate(ax, f"{q} (Pa)", "y (m)", f"{q} at {title}", legend=False)
    plots.figure_legend(fig, axes, ncol=3)
    return fig


def rubber_series(case, probe):
    """t and the fibre stress sigma_xx + sigma_yy at a surface probe.

    At the free top or bottom surface the stress on the surface vanishes, so in
    the X-Y plane only the stress along the surface fibre is left and the
    in-plane trace is that fibre stress, whatever the beam's rotation (it is
    sigma_xx while the beam is straight)."""
    series = case.result["time_series"]
    stress = np.asarray(series[probe], float)
    return np.asarray(series["t"], float), stress[:, 0, 0] + stress[:, 1, 1]


def rubber_table(results) -> Table:
    header = ["model", "surface", "max |sigma_f| (Pa)"]
    header += [f"max |d sigma_f| over 0-{t:g} s / max |solid|" for t in SPANS]
    t = Table(header, title="Rubber cantilever: the fibre stress sigma_f at x = 0.1 L, top and bottom surface, "
                            "against the solid")
    solid = next(iter(results.converged("rubber-solid")), None)
    for case in [*results.converged("rubber-solid"), *results.converged("rubber-ancf")]:
        label = f"ANCF {case.label('model')}" if case.sweep == "rubber-ancf" else f"solid {case.label('mesh')}"
        for probe in ("stress_top", "stress_bottom"):
            time, sigma = rubber_series(case, probe)
            row = [label, probe.split("_")[1], float(np.max(np.abs(sigma)))]
            for until in SPANS:
                if solid is None or case is solid:
                    row.append(None)
                    continue
                ts, ss = rubber_series(solid, probe)
                keep = time <= min(until, ts[-1]) + 1e-12
                row.append(float(np.max(np.abs(sigma[keep] - np.interp(time[keep], ts, ss))) /
                           np.max(np.abs(ss[ts <= until + 1e-12]))))
            t.add(row)
    return t


def rubber_figure(results):
    fig, axes = plots.figure(1, 2, width=6.0, height=4.4)
    for ax, probe in zip(axes, ("stress_top", "stress_bottom")):
        for case in results.converged("rubber-solid"):
            ax.plot(*rubber_series(case, probe), label=f"solid {case.label('mesh')}", **plots.solid_style(0))
        for case in results.converged("rubber-ancf"):
            ax.plot(*rubber_series(case, probe), label=f"ANCF {models.describe(case)}", **models.style_of(case))
        plots.decorate(ax, "t (s)", "sigma_f = sigma_xx + sigma_yy (Pa)",
                       f"fibre stress at x = 0.1 L, {probe.split('_')[1]} surface",
                       legend=False)
    plots.figure_legend(fig, axes, ncol=4)
    return fig


def key(cases) -> list[str]:
    """The notes line that says what the prefixes of the ANCF models among ``cases`` mean, if any."""
    text = models.prefix_key(cases)
    return [text] if text else []


def report(results):
    out = results.output_dir
    reference = results.one("solid", mesh=REFERENCE_MESH)
    written, shown = [], [*ancf_cases(results), *results.converged("solid")]
    footer = provenance(results, shown)
    missing = not_shown(results)
    if reference is not None:
        summary, detail = profile_tables(results, reference)
        notes = [PROFILES_NOTE, *(["", *key(shown)] if key(shown) else []), "", *missing]
        written += summary.write(out / "profiles", notes=notes, footer=footer)
        written += detail.write(out / "profiles_by_station", notes=key(shown), footer=footer)
        written += solid_table(results, reference).write(out / "solid", footer=footer)
        for station, title in (("0p1L", "x = 0.1 L"), ("0p5L_minus", "x = 0.5 L (minus side)"),
                               (CLAMP, "x = 0.02 L (clamp region)")):
            written.append(plots.save(profile_figure(results, reference, station, title),
                                      out / f"profiles_{station}.png", stamp(results)))
        if results.converged(RECOVERED_SWEEP):
            for station, title in (("0p1L", "x = 0.1 L"), ("0p5L_minus", "x = 0.5 L (minus side)")):
                written.append(plots.save(recovered_figure(results, reference, station, title),
                                          out / f"recovered_{station}.png", stamp(results)))
    written += equilibrium_table(results).write(out / "equilibrium", notes=key(shown), footer=footer)
    rubber = [*results.converged("rubber-ancf"), *results.converged("rubber-solid")]
    if rubber:
        written += rubber_table(results).write(out / "rubber", notes=key(rubber), footer=provenance(results, rubber))
        written.append(plots.save(rubber_figure(results), out / "rubber.png", stamp(results)))
    return written
