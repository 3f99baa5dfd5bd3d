"""What the cheaper section rule of the warping and cubic sections leaves out, recorded in
results/ancf/section_rules.{md,json}.

    python -m benchmarks.section_rules

The two sections of SPEC 12 are of degree 3 in y and in z, so the St. Venant-Kirchhoff
energy density is of degree 12 there and the exact Gauss rule has 7 points per
direction; their default (``quadrature.cross = 5``) is exact to degree 9, which includes
the tangent at the reference (degree 6) but not the density's highest terms at large
strain (docs/ancf.md "The warping section").  For 4, 5 and 7 points across, on one layer
of each section with sri and fbar-linear, this measures against the 7-point rule:

* the Table-1 tip (scene 2 under self-weight, 48 elements): |d tip| / |tip|;
* the twist of the end face under the large couple of the out-of-plane study (scene 2,
  0.72 N m, 48 elements; scene 3, 8.9e-4 N m, 30 elements): relative difference;
* the stress profile sigma_xx over the height at 0.1 L of the Table-1 solve (21 points):
  largest difference over the largest |sigma_xx| of the profile;

and the wall time of the Table-1 solve (one run each; the element sum grows with the
points, 25 against 49 per section).
"""
from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import time                                                         # noqa: E402

import numpy as np                                                  # noqa: E402

from ancf.run import run_scene                                      # noqa: E402
from benchmarks.bench_ancf import markdown_table, provenance, provenance_line, write  # noqa: E402
from scene import load_scene                                        # noqa: E402
from scene.provenance import REPOSITORY                             # noqa: E402

SCENES = REPOSITORY / "studies" / "scenes"
RULES = (4, 5, 7)
EXACT = 7
ELEMENTS = ("warping-section", "cubic-section")
TREATMENTS = ("sri", "fbar-linear")
PROFILE = ["lines.0.name=s", 'lines.0.start=["0.1*L", "-h/2", 0.0]', 'lines.0.end=["0.1*L", "h/2", 0.0]',
           "lines.0.quantity=stress", "lines.0.points=21"]
CHORD = ["gravity.enabled=false", "probes.0.name=zp", 'probes.0.at=["L", 0, "w/2"]',
         "probes.1.name=zm", 'probes.1.at=["L", 0, "-w/2"]']
SCENE_3 = ["beam.elements=30", "beam.length=0.35", "beam.height=0.005", "beam.width=0.007",
           "material.density=2150.0", "material.mu10=0.955e6"]
TWISTS = {"scene 2": (["beam.elements=48", "end_load.moment=[0.71975, 0, 0]"], 0.04),
          "scene 3": (SCENE_3 + ["end_load.moment=[8.9247e-4, 0, 0]"], 0.007)}


def solve(*overrides):
    result = run_scene(load_scene(SCENES / "cantilever.toml", list(overrides)))
    assert result["converged"], result["message"]
    return result


def table_1(element, treatment, cross) -> dict:
    start = time.perf_counter()
    result = solve(f"beam.element={element}", f"locking.treatment={treatment}", "beam.elements=48",
                   f"quadrature.cross={cross}", *PROFILE)
    sigma_xx = np.array(result["lines"]["s"]["values"])[:, 0, 0]
    return {"tip": np.array(result["tip_displacement"]), "sigma_xx": sigma_xx,
            "wall_s": time.perf_counter() - start}


def twist(element, treatment, cross, geometry) -> float:
    overrides, width = TWISTS[geometry]
    result = solve(f"beam.element={element}", f"locking.treatment={treatment}", f"quadrature.cross={cross}",
                   *CHORD, *overrides)
    chord = np.subtract(result["probes"]["zp"], result["probes"]["zm"])
    return float(-np.arctan2(chord[1], width + chord[2]))


def rows_of(element, treatment) -> list[dict]:
    bending = {n: table_1(element, treatment, n) for n in RULES}
    twists = {(n, g): twist(element, treatment, n, g) for n in RULES for g in TWISTS}
    exact = bending[EXACT]
    rows = []
    for n in RULES:
        rows.append({
            "element": element, "treatment": treatment, "points across": n,
            "Table-1 tip": float(np.linalg.norm(bending[n]["tip"] - exact["tip"]) / np.linalg.norm(exact["tip"])),
            **{f"twist, {g}": abs(twists[n, g] / twists[EXACT, g] - 1.0) for g in TWISTS},
            "sigma_xx at 0.1 L": float(np.abs(bending[n]["sigma_xx"] - exact["sigma_xx"]).max()
                                       / np.abs(exact["sigma_xx"]).max()),
            "Table-1 solve (s)": bending[n]["wall_s"]})
    return rows


def main():
    prov = provenance("python -m benchmarks.section_rules")
    solve("beam.element=warping-section", "beam.elements=4")           # compile the kernels first
    rows = [row for element in ELEMENTS for treatment in TREATMENTS for row in rows_of(element, treatment)]
    columns = ["element", "treatment", "points across", "Table-1 tip", "twist, scene 2", "twist, scene 3",
               "sigma_xx at 0.1 L", "Table-1 solve (s)"]
    fmt = {c: ".2g" for c in columns[3:-1]} | {"Table-1 solve (s)": ".3g"}
    md = "\n".join([
        "# The section rule of the warping and cubic sections: the cheaper rule against the exact one", "",
        f"Relative differences to the {EXACT}-point rule across (the exact one for the St. Venant-Kirchhoff "
        "density); 0 in its own rows. Table-1 tip and sigma_xx(0.1 L, y): scene 2 under self-weight, 48 "
        "elements; twists: the out-of-plane study's large couples. One run per row: the wall times are "
        "indicative.", "", markdown_table(rows, columns, fmt), "", "---", "",
        f"Written by {provenance_line(prov)}.", ""])
    write("section_rules", {"provenance": prov, "rows": rows}, md)


if __name__ == "__main__":
    main()
