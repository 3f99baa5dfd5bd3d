"""The converged cantilever reference and the cost tables (results/reference/).

    python -m reference_fem.benchmark cantilever MATERIAL   # neo-hookean | mooney-rivlin
    python -m reference_fem.benchmark combine               # -> cantilever_converged.json
    python -m reference_fem.benchmark dynamics SCENE [--set ...]

*Cantilever (SPEC 6 scene 2).*  The reference comes from meshes refined by
2 in every direction and graded towards the clamp, ``[12, 1, 1]`` (grading
1.21) ``-> [24, 2, 2]`` (1.1) ``-> [48, 4, 4]`` (1.1^0.5, so the levels stay
nested), extrapolated by Richardson (:mod:`.convergence`), with q2-q1 as the
reference and q2-dpc1 on the same meshes as an independent cross-check.  The
grading matters: on uniform meshes q2-q1 and q2-dpc1 converge towards values
0.6 % apart, because the continuous Q1 pressure cannot follow the pressure
singularity at the clamp's edges on elements as long as the clamp region;
the uniform sequences and a refinement along the beam alone are stored too.
The quadrature degree is varied (3, 4, 6) at ``[24, 2, 2]``; s2-dpc1 and
q1-dg0 add to the cost table (DOFs, Newton iterations, JIT and solve times).

Each run is stored under ``results/reference/cases/`` as soon as it finishes
and reused, so the benchmark can be stopped and resumed.
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from scene import load_scene

from .convergence import richardson
from .output import atomic_write, provenance, write_json
from .run import run_scene

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "results" / "reference"
SCENE = ROOT / "studies" / "scenes" / "cantilever.toml"
MATERIALS = {"neo-hookean": [], "mooney-rivlin": ["material.model=mooney-rivlin", "material.mu10=0.8e6",
                                                  "material.mu01=0.2e6"]}


def _row(result):
    keys = ("element", "divisions", "quadrature_degree", "dofs", "converged", "tip_displacement",
            "newton_iterations", "load_steps", "wall_time_s", "timings", "message", "statistics")
    return {k: result.get(k) for k in keys}


def _path(material, element, divisions, quadrature=4, grading=1.0):
    nx, ny, nz = divisions
    graded = f"_g{grading:.4f}" if grading != 1.0 else ""
    return RESULTS / "cases" / material / f"{element}_{nx}x{ny}x{nz}_q{quadrature}{graded}.json"


def case(material, element="q2-q1", divisions=(40, 2, 2), quadrature=4, grading=1.0) -> dict:
    """One cantilever run, stored as soon as it finishes and reused when present,
    so an interrupted benchmark resumes where it stopped."""
    nx, ny, nz = divisions
    path = _path(material, element, divisions, quadrature, grading)
    if path.exists():
        return json.loads(path.read_text())
    scene = load_scene(SCENE, [*MATERIALS[material], f"reference.element={element}",
                               f"reference.divisions=[{nx},{ny},{nz}]", f"reference.quadrature_degree={quadrature}",
                               f"reference.grading={grading}"])
    row = _row(run_scene(scene))
    row["grading"] = grading
    row["provenance"] = provenance()
    path.parent.mkdir(parents=True, exist_ok=True)
    write_json(path, row)
    print(f"{material} {element} {divisions} q{quadrature} g{grading}: {row['tip_displacement']} "
          f"({row['wall_time_s']:.0f} s)", flush=True)
    return row


UNIFORM = [(12, 1, 1), (24, 2, 2), (48, 4, 4)]          # ratio 2 in every direction
# graded towards the clamp; halving every element of a geometric progression
# takes its ratio to the square root, so the levels stay nested
GRADED = [((12, 1, 1), 1.21), ((24, 2, 2), 1.1), ((48, 4, 4), 1.1 ** 0.5)]
X_AT_2X2 = [(20, 2, 2), (40, 2, 2), (80, 2, 2)]           # along the beam only (not separable, see docs)
OTHERS = [("s2-dpc1", (24, 2, 2)), ("s2-dpc1", (48, 4, 4)),
          ("q1-dg0", (48, 4, 4)), ("q1-dg0", (96, 8, 8))]


def _table(rows, ratio=2):
    """A convergence table (as :func:`converge` returns) from stored cases."""
    table = {"ratio": ratio, "levels": []}
    previous = None
    for level, row in enumerate(rows):
        tip = row["tip_displacement"]
        table["levels"].append({**row, "level": level,
                                "change": [a - b for a, b in zip(tip, previous)] if tip and previous else None})
        previous = tip
    return table


def _stored(material, element, divisions, quadrature=4, grading=1.0):
    path = _path(material, element, divisions, quadrature, grading)
    return json.loads(path.read_text()) if path.exists() else None


def cantilever(material: str) -> dict:
    out = {"material": material, "scene": str(SCENE.relative_to(ROOT)), "overrides": MATERIALS[material]}
    out["graded q2-q1"] = _table([case(material, "q2-q1", d, grading=g) for d, g in GRADED])
    out["graded q2-dpc1"] = _table([case(material, "q2-dpc1", d, grading=g) for d, g in GRADED])
    out["q2-q1"] = _table([case(material, "q2-q1", d) for d in UNIFORM])
    out["q2-dpc1"] = _table([case(material, "q2-dpc1", d) for d in UNIFORM])
    out["quadrature"] = [case(material, divisions=(24, 2, 2), quadrature=q) for q in (3, 4, 6)]
    out["technologies"] = [case(material, element, d) for element, d in OTHERS]
    out["x_at_2x2"] = _table([case(material, divisions=d) for d in X_AT_2X2])
    out["provenance"] = provenance()
    write_json(RESULTS / f"cantilever_{material}.json", out)
    return out


def _levels(table, i):
    return [row["tip_displacement"][i] for row in table["levels"] if row["converged"]]


def combine() -> dict:
    """Merge the stored cases into ``cantilever_converged.json`` and ``cantilever.md``.

    The reference is the Richardson value of the graded q2-q1 sequence; its
    uncertainty is the larger of its GCI and the distance to the independent
    graded q2-dpc1 extrapolation (a second technology on the same meshes)."""
    out = {"quantity": "tip displacement r(L,0,0) - (L,0,0) of the cantilever under self-weight (SPEC 6 "
                       "scene 2), m",
           "method": "q2-q1 on meshes refined by 2 in every direction and graded towards the clamp "
                     "([12,1,1] grading 1.21, [24,2,2] 1.1, [48,4,4] 1.1^0.5), Richardson extrapolation; "
                     "uncertainty = max(GCI with safety factor 1.25, |q2-q1 - q2-dpc1 extrapolations|)",
           "materials": {}}
    for material in MATERIALS:
        # a level not (yet) computed is left out; richardson() says what the rest allows
        data = {element: _table([r for d, g in GRADED if (r := _stored(material, element, d, grading=g))])
                for element in ("q2-q1", "q2-dpc1")}
        uniform = {element: _table([r for d in UNIFORM if (r := _stored(material, element, d))])
                   for element in ("q2-q1", "q2-dpc1")}
        entry = {}
        for i, c in enumerate(("dx", "dy")):
            main = richardson(_levels(data["q2-q1"], i), 2)
            check = richardson(_levels(data["q2-dpc1"], i), 2)
            spread = abs(main["value"] - check["value"])
            entry[c] = {"value": main["value"], "uncertainty": max(main["uncertainty"] or 0.0, spread),
                        "q2-q1": main, "q2-dpc1": check, "finest_q2-q1": _levels(data["q2-q1"], i)[-1],
                        "uniform_meshes": {e: richardson(_levels(uniform[e], i), 2) for e in uniform}}
        entry["levels"] = {"graded": data, "uniform": uniform}
        out["materials"][material] = entry
    out["provenance"] = provenance()
    write_json(RESULTS / "cantilever_converged.json", out)
    atomic_write(RESULTS / "cantilever.md", _markdown(out))
    return out


def _markdown(converged) -> str:
    """The converged values and the cost table of every stored case."""
    lines = ["# Solid reference: cantilever under self-weight (SPEC 6 scene 2)", "",
             "Generated by `python -m reference_fem.benchmark combine` from `cases/`; "
             "tip = r(L,0,0) - (L,0,0).", "",
             "| material | tip dx (m) | tip dy (m) | observed order dx, dy | finest graded q2-q1 [48,4,4] dx, dy |",
             "|---|---|---|---|---|"]
    for material, e in converged["materials"].items():
        order = ", ".join(f"{e[c]['q2-q1']['order']:.2f}" if e[c]["q2-q1"]["order"] else "-" for c in ("dx", "dy"))
        lines.append(f"| {material} | {e['dx']['value']:.5f} +- {e['dx']['uncertainty']:.1e} | "
                     f"{e['dy']['value']:.5f} +- {e['dy']['uncertainty']:.1e} | {order} | "
                     f"{e['dx']['finest_q2-q1']:.5f}, {e['dy']['finest_q2-q1']:.5f} |")
    lines += ["", "## Every run (cost: JIT = spaces, forms, expressions incl. compilation or cache load)", "",
              "| material | element | divisions | grading | q | DOFs | load steps (rejected) | Newton | JIT (s) "
              "| solve (s) | wall (s) | tip dx (m) | tip dy (m) |", "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for path in sorted((RESULTS / "cases").glob("*/*.json")):
        r = json.loads(path.read_text())
        if "_g" in path.stem:          # the first graded cases were stored without the field
            r.setdefault("grading", float(path.stem.rsplit("_g", 1)[1]))
        tip = r["tip_displacement"] or [float("nan")] * 2      # nan: not converged
        stats = r.get("statistics") or {}
        lines.append(f"| {path.parent.name} | {r['element']} | {r['divisions']} | {r.get('grading', 1.0):.4g} | "
                     f"{r['quadrature_degree']} | "
                     f"{r['dofs']} | {r['load_steps']} ({stats.get('rejected_steps', '-')}) | "
                     f"{r['newton_iterations']} | {r['timings']['jit_s']:.1f} | {r['timings']['solve_s']:.1f} | "
                     f"{r['wall_time_s']:.1f} | {tip[0]:.5f} | {tip[1]:.5f} |")
    machine = converged["provenance"]["machine"]
    lines += ["", f"Machine: {machine['processor']}, {machine['cpus']} cores, shared with other jobs "
                  "(wall times are indicative; each run used one core). Versions: "
              + ", ".join(f"{k} {v}" for k, v in converged["provenance"]["versions"].items()) + "."]
    return "\n".join(lines) + "\n"


def dynamics(scene_path: str, overrides: list[str]) -> dict:
    scene = load_scene(scene_path, overrides)
    name = scene["scene"]["name"]
    tag = "_".join([name] + [o.split("=")[-1].strip("[]").replace(",", "x") for o in overrides])
    scene["output"]["directory"] = str(RESULTS / "dynamics")
    scene["scene"]["name"] = tag
    result = run_scene(scene)
    return {k: result[k] for k in ("converged", "message", "dofs", "wall_time_s", "statistics")}


def main(argv=None):
    parser = argparse.ArgumentParser(prog="python -m reference_fem.benchmark")
    parser.add_argument("what", choices=("cantilever", "combine", "dynamics"))
    parser.add_argument("arg", nargs="?")
    parser.add_argument("--set", dest="overrides", action="append", default=[])
    args = parser.parse_args(argv)
    RESULTS.mkdir(parents=True, exist_ok=True)
    if args.what == "cantilever":
        out = cantilever(args.arg)
    elif args.what == "combine":
        out = combine()
    else:
        out = dynamics(args.arg, args.overrides)
    json.dump(out if args.what != "cantilever" else {"written": True}, sys.stdout, indent=1, default=str)
    print()


if __name__ == "__main__":
    main()
