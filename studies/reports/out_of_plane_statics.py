"""Report of the ``out_of_plane`` study: torsion and lateral bending of the clamped beam.

Both solvers load the end face X = L with the same dead traction
(``end_load``): a couple M_x or a lateral force F_z.  The tip twist is the
mean rotation about X of two chords of the end face,

    phi = (atan2(-d_y, d_z) of d = r(L, 0, w/2) - r(L, 0, -w/2)
           + atan2(d_z, d_y) of d = r(L, h/2, 0) - r(L, -h/2, 0)) / 2,

(the two differ by the face's warping and its in-plane distortion; both
are in the CSV), and the lateral deflection is the Z displacement of
(L, 0, 0).  In the linear range they are set beside Saint-Venant's
phi = M_x L / (G J_t) (free warping; the clamp's restraint of warping makes
a real beam a little stiffer, by O(w / L)) and Euler-Bernoulli's
u_z = F_z L^3 / (3 E I_y) (Timoshenko's shear term adds 3 E I_y / (kappa G A L^2):
0.14 % for scene 2, 0.02 % for scene 3); at the large loads, and always,
beside the solid on its finer mesh.  The other components show what the
table of the main component would hide: the Poynting lengthening under
twist, and any coupling (twist under a lateral load, Y motion) that a
symmetric section must not have.
"""
from __future__ import annotations

import math

import numpy as np

from studies.reports import models, plots
from studies.reports.beam_theory import moduli, torsion_constant
from studies.reports.reporting import Table, write_report

GEOMETRIES = {"scene 2": ("ancf-2", "solid-2"), "scene 3": ("ancf-3", "solid-3")}
NOTES = ["The end load is a dead traction over X = L (docs/ancf.md \"End loads\"): at a large twist its "
         "couple about the rotated section shrinks (by cos phi for a rigidly rotating section), so the "
         "large-load twist is not 100 times the small one; both solvers carry the same traction. "
         "Theory columns are for the small loads only: Saint-Venant torsion with the rectangle's J_t, "
         "Euler-Bernoulli with E = 9kG/(3k+G) (studies/reports/beam_theory.py)."]
#: the figure's width per panel: at least this, and this much per model on its axis (the tick labels)
PANEL_WIDTH, WIDTH_PER_MODEL = 6.4, 0.3


def chords(case) -> tuple[float, float]:
    """The two chord rotations about X of the end face (module docstring)."""
    p, beam = case.result["probes"], case.scene["beam"]
    h, w = beam["height"], beam["width"]
    dz = np.subtract(p["chord_z_plus"], p["chord_z_minus"]) + [0.0, 0.0, w]
    dy = np.subtract(p["chord_y_plus"], p["chord_y_minus"]) + [0.0, h, 0.0]
    return math.atan2(-dz[1], dz[2]), math.atan2(dy[2], dy[1])


def twist(case) -> float:
    return float(np.mean(chords(case)))


def linear_theory(case) -> dict:
    """Saint-Venant twist and Euler-Bernoulli lateral deflection of the case's load."""
    beam, load = case.scene["beam"], case.scene["end_load"]
    L, h, w = beam["length"], beam["height"], beam["width"]
    G, E = moduli(case.scene["material"])
    return {"twist": load["moment"][0] * L / (G * torsion_constant(h, w)),
            "lateral": load["force"][2] * L**3 / (3.0 * E * h * w**3 / 12.0)}


def measured(case) -> dict:
    tip = case.result["tip_displacement"]
    first, second = chords(case)
    return {"twist": twist(case), "lateral": tip[2], "axial": tip[0], "in-plane": tip[1],
            "chord z": first, "chord y": second}


def model_label(sweep: str, case) -> str:
    if sweep.startswith("ancf"):
        return f"ANCF {case.label('model')}"
    return "solid q2-q1 " + case.label("mesh")


def rows(results) -> list[dict]:
    out = []
    for geometry, (ancf, solid) in GEOMETRIES.items():
        meshes = results.labels(solid, "mesh")
        for load in results.labels(ancf, "load"):
            reference = results.one(solid, load=load, mesh=meshes[-1])
            solid_values = measured(reference) if reference else None
            for sweep in (solid, ancf):
                for case in results.converged(sweep, load=load):
                    values = measured(case)
                    out.append({"geometry": geometry, "load": load, "model": model_label(sweep, case),
                                "case": case, "values": values, "theory": linear_theory(case),
                                "solid": solid_values})
    return out


def _ratio(a, b):
    return a / b if a is not None and b else None


def table(found, kind: str) -> Table:
    """``kind``: "twist" (the couple's rows) or "lateral" (the lateral force's)."""
    main = "tip twist (rad)" if kind == "twist" else "tip u_z (m)"
    theory = "Saint-Venant" if kind == "twist" else "Euler-Bernoulli"
    coupled = "tip u_z (m)" if kind == "twist" else "tip twist (rad)"     # zero for a symmetric section
    header = ["geometry", "load", "model", main, f"/ {theory} (small loads)", "/ solid (finest mesh)",
              "tip u_x (m)", "tip u_y (m)", coupled, "chord z (rad)", "chord y (rad)", "Newton iterations",
              "wall (s)"]
    t = Table(header, title=("Torsion: tip twist under an end couple M_x" if kind == "twist" else
                             "Lateral bending: tip deflection under an end force F_z"))
    for r in (r for r in found if r["load"].startswith(kind)):
        v, small = r["values"], r["load"].endswith("small")
        t.add([r["geometry"], r["load"], r["model"], v[kind],
               _ratio(v[kind], r["theory"][kind]) if small else None,
               _ratio(v[kind], r["solid"][kind]) if r["solid"] else None,
               v["axial"], v["in-plane"], v["lateral" if kind == "twist" else "twist"], v["chord z"], v["chord y"],
               r["case"].result.get("newton_iterations"), r["case"].wall_time_s])
    return t


def notes(found) -> list[str]:
    """:data:`NOTES`, then what the prefixes of the ANCF models shown mean (models.prefix_key)."""
    key = models.prefix_key([r["case"] for r in found])
    return [*NOTES, *([key] if key else [])]


def panel_width(found) -> float:
    """A panel's width, enough for one tick label per model of the geometry with the most."""
    most = max((len({r["model"] for r in found if r["geometry"] == g}) for g in GEOMETRIES), default=0)
    return max(PANEL_WIDTH, WIDTH_PER_MODEL * most)


def figure(found):
    loads = list(dict.fromkeys(r["load"] for r in found))
    geometries = list(GEOMETRIES)
    fig, axes = plots.figure(1, len(geometries), width=panel_width(found), height=5.4)
    for ax, geometry in zip(axes, geometries):
        mine = [r for r in found if r["geometry"] == geometry and r["solid"]]
        names = list(dict.fromkeys(r["model"] for r in mine))
        for n, load in enumerate(loads):
            kind = "twist" if load.startswith("twist") else "lateral"
            points = [(names.index(r["model"]), r["values"][kind] / r["solid"][kind])
                      for r in mine if r["load"] == load]
            if points:
                x, y = zip(*points)
                ax.plot(np.array(x) + 0.12 * (n - 1.5), y, linestyle="none", marker="os^v"[n], color=f"C{n}",
                        label=load)
        ax.axhline(1.0, color="gray", linewidth=0.8)
        ax.set_xticks(range(len(names)), [m.replace("ANCF ", "").replace("solid q2-q1 ", "solid ")
                                          for m in names], rotation=70, ha="right", fontsize=7)
        plots.decorate(ax, "", "tip value / solid (finest mesh)", f"End couple and lateral force, {geometry}",
                       legend=False)
    plots.figure_legend(fig, axes, ncol=4)
    return fig


def report(results):
    tables = {"torsion": lambda found: table(found, "twist"), "lateral": lambda found: table(found, "lateral")}
    found = rows(results)
    return write_report(results, found, tables, figure, notes(found))
