"""Mesh convergence of the tip displacement (SPEC section 7).

A sequence of meshes refines a scene's ``reference.divisions`` by ``ratio``
per level in the chosen directions (``x``: along the beam, ``yz``: the cross
section, ``xyz``: all).  For every level the table lists the tip
displacement, its change from the previous level, DOFs, Newton iterations and
times.  From the last three levels ``f1, f2, f3`` (coarse to fine) each
component gets a Richardson extrapolation when the changes ``d1 = f2 - f1``,
``d2 = f3 - f2`` have the same sign and shrink:

    p = ln(d1/d2) / ln(r),      f_inf = f3 + d2 / (r^p - 1),

and the uncertainty of the reference value ``f_inf`` is Roache's grid
convergence index with the three-grid safety factor 1.25,
``U = 1.25 |f_inf - f3|``.  Without a monotone sequence the reference is
``f3`` and its uncertainty the last change ``|d2|`` (marked so).
"""
from __future__ import annotations

import copy
import math

from mpi4py import MPI

from .output import provenance, strict, write_json

COMPONENTS = ("dx", "dy", "dz")
SAFETY = 1.25


def richardson(values, ratio):
    """``{"value", "uncertainty", "order", "richardson"}`` from a level sequence."""
    if len(values) < 2:
        return {"value": values[-1] if values else None, "uncertainty": None,
                "order": None, "richardson": False}
    if len(values) >= 3:
        f1, f2, f3 = values[-3:]
        d1, d2 = f2 - f1, f3 - f2
        if d1 * d2 > 0 and abs(d2) < abs(d1):
            p = math.log(d1 / d2) / math.log(ratio)
            f_inf = f3 + d2 / (ratio ** p - 1)
            return {"value": f_inf, "uncertainty": SAFETY * abs(f_inf - f3), "order": p,
                    "richardson": True}
        if d2 == 0.0:
            return {"value": f3, "uncertainty": 0.0, "order": None, "richardson": False}
    return {"value": values[-1], "uncertainty": abs(values[-1] - values[-2]), "order": None,
            "richardson": False}


def refined(divisions, factor, refine):
    nx, ny, nz = divisions
    return [nx * factor if "x" in refine else nx,
            ny * factor if "y" in refine else ny,
            nz * factor if "z" in refine else nz]


def converge(scene, *, levels=3, ratio=2, refine="xyz", comm=MPI.COMM_WORLD, output=None,
             runner=None, progress=False) -> dict:
    """Run the sequence; ``output``: write the table as JSON (atomically); ``progress``: a bar per level."""
    from .run import run_scene
    runner = runner or run_scene
    base = scene["reference"]["divisions"]
    table = {"scene": scene["scene"]["name"], "element": scene["reference"]["element"],
             "material": scene["material"]["model"], "ratio": ratio, "refine": refine, "levels": []}
    previous = None
    for level in range(levels):
        case = copy.deepcopy(scene)
        case["reference"]["divisions"] = refined(base, ratio ** level, refine)
        result = runner(case, comm=comm, progress=progress)
        row = {"level": level, "divisions": case["reference"]["divisions"], "dofs": result["dofs"],
               "converged": result["converged"], "message": result["message"],
               "tip_displacement": result["tip_displacement"],
               "newton_iterations": result["newton_iterations"],
               "load_steps": result.get("load_steps"), "wall_time_s": result["wall_time_s"],
               "timings": result["timings"]}
        tip = result["tip_displacement"]
        row["change"] = ([a - b for a, b in zip(tip, previous)] if tip and previous else None)
        previous = tip
        table["levels"].append(row)
        if not result["converged"]:
            break
    good = [row["tip_displacement"] for row in table["levels"] if row["converged"]]
    table["reference"] = {c: richardson([tip[i] for tip in good], ratio) for i, c in enumerate(COMPONENTS)}
    table["provenance"] = provenance(comm)
    table = strict(table)
    if output and comm.rank == 0:
        write_json(output, table)
    return table


def format_table(table) -> str:
    lines = [f"{table['scene']} / {table['element']} / {table['material']}: refinement x{table['ratio']} "
             f"in {table['refine']}",
             "| level | divisions | dofs | tip dx (m) | tip dy (m) | change dx | change dy | Newton | wall (s) |",
             "|---|---|---|---|---|---|---|---|---|"]
    for row in table["levels"]:
        tip, change = row["tip_displacement"], row["change"]
        if not row["converged"]:
            lines.append(f"| {row['level']} | {row['divisions']} | {row['dofs']} | not converged: "
                         f"{row['message']} | | | | {row['newton_iterations']} | {row['wall_time_s']:.1f} |")
            continue
        ch = (f"{change[0]:+.2e} | {change[1]:+.2e}" if change else "- | -")
        lines.append(f"| {row['level']} | {row['divisions']} | {row['dofs']} | {tip[0]:.6f} | {tip[1]:.6f} | "
                     f"{ch} | {row['newton_iterations']} | {row['wall_time_s']:.1f} |")
    for c in ("dx", "dy"):
        ref = table["reference"][c]
        if ref["value"] is None:
            continue
        how = f"Richardson, observed order {ref['order']:.2f}" if ref["richardson"] else "finest level"
        unc = "n/a" if ref["uncertainty"] is None else f"{ref['uncertainty']:.1e}"
        lines.append(f"reference tip {c} = {ref['value']:.6f} m +- {unc} m ({how})")
    return "\n".join(lines)
