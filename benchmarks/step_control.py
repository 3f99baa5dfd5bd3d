"""Where the time steps go, and what the error control buys (docs/ancf.md "Step control").

Two measurements, written to results/ancf/step_control.{json,md} with provenance:

1. **The composition of the error estimate.**  Generalized-alpha on a short
   interval of a scene; at every step the Zienkiewicz-Xie estimate
   d = h^2 (beta - 1/6)(a1 - a0) is split by coordinate kind (the positions r
   and the slopes r_x, r_y, r_z) under two norms: the per-coordinate RMS
   weighted by atol + rtol |q_i + e_ref,i| (the norm of both integrators before
   :mod:`ancf.solvers.error_norm`; it is computed here from d) and the material-point
   norm d^T M d / m of :mod:`ancf.solvers.error_norm` (its share of kind k is
   d^T M d_k / d^T M d, d_k the kind's part of d).  The medians over the steps
   say what each norm lets decide the step.

2. **Accuracy against work.**  For each case: a fixed-step reference run
   (``--reference-step``) and one at twice its step (their distance bounds the
   reference's own error); then fixed steps and the adaptive control at a ladder
   of tolerances; each row gives the largest distance of the tip (X, Y; |Z| for
   a beam that leaves its plane by itself, whose side is set by round-off) from
   the reference over 0-0.2, 0-0.5, 0-0.8 and 0-1 s, the steps, Newton
   iterations and the wall time (one run each: the machine is shared, read
   the ratios).

Usage::

    .venv/bin/python -m benchmarks.step_control [--cases rubber-ss rubber pendulum] [--end-time 1]

Cases accumulate in the JSON (a case replaces the stored one of the same name).
"""
from __future__ import annotations

import argparse
import json
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np

from scene.cli import refusals

with refusals():               # ANCF_KERNELS=bogus: one line and exit status 2
    from ancf.solvers import generalized_alpha as dynamics
    from ancf.solvers.generalized_alpha import DynamicOptions, integrate_generalized_alpha
    from ancf.solvers.error_norm import ErrorNorm
    from ancf.model import DynamicProblem, build_model
    from ancf.run.probes import position
    from ancf.solvers.radau import integrate_radau
from benchmarks.bench_ancf import provenance
from scene import load_scene, tip_point

SCENES = Path(__file__).resolve().parents[1] / "studies" / "scenes"
OUT = Path(__file__).resolve().parents[1] / "results" / "ancf"
KINDS = ("r", "r_x", "r_y", "r_z")
SPANS = (0.2, 0.5, 0.8, 1.0)
# name: (scene file, overrides, reference step (s))
CASES = {
    "rubber-ss": ("rubber_cantilever", ["beam.layers=3", "locking.treatment=sri", "beam.continuity=surface-shear"]),
    "rubber": ("rubber_cantilever", ["beam.layers=3", "locking.treatment=sri"]),
    "rubber-fbar": ("rubber_cantilever", ["beam.layers=3", "locking.treatment=fbar-constant",
                                          "beam.continuity=surface-shear"]),
    "pendulum": ("pendulum", ["beam.layers=3", "beam.elements=16", "locking.treatment=sri",
                              "material.model=neo-hookean", "material.mu10=1e6"]),
}
FIXED = (2e-3, 1e-3, 5e-4)
TOLERANCES = (1e-3, 1e-4, 1e-5, 1e-6, 1e-7)
GOALS = {"rubber-ss": 20.0, "rubber": 20.0, "rubber-fbar": 20.0, "pendulum": 5.0}   # s (docs/ancf.md "Step control")
ACCURACY = 1.0   # mm over 0-1 s: the goals' "tip within 1 mm of a converged-step run"
RADAU = (1e-3, 1e-4, 1e-5)


class Case:
    def __init__(self, name: str, end_time: float, spec=None):
        """``spec``: (scene file, overrides) of a case not in CASES."""
        file, overrides = spec or CASES[name]
        self.name = name
        self.scene = load_scene(SCENES / f"{file}.toml", overrides + [f"analysis.end_time={end_time}"])
        self.model = build_model(self.scene, dynamic=True)
        self.problem = DynamicProblem(self.model)
        self.q0 = self.model.initial_free_coordinates()
        self.tip, self.end_time = tip_point(self.scene), end_time
        self.options = DynamicOptions.from_scene(self.scene)
        self.kind = (self.model.null_space.free // 3) % 4

    def run(self, integrator=None, v0=None, **changes):
        """Integrate from rest (or from the free velocities ``v0``) with the scene's options and
        ``changes``; ``integrator`` (default: the scene's own) is "generalized-alpha" or "radau"."""
        integrator = integrator or self.scene["analysis"]["integrator"]
        integrate = integrate_radau if integrator == "radau" else integrate_generalized_alpha
        v0 = np.zeros_like(self.q0) if v0 is None else v0
        trajectory = integrate(self.problem, self.q0, v0, replace(self.options, **changes))
        tips = np.array([position(self.model.beam, self.model.coordinates(q, t), self.tip)
                         for t, q in zip(trajectory.t, trajectory.q)])
        return trajectory, tips


def composition(case: Case, end_time: float) -> dict:
    """Median shares of the squared error estimate by coordinate kind, under both norms."""
    options = replace(case.options, end_time=end_time, output_times=(end_time,), adaptive=True, time_step=1e-3)
    norm = ErrorNorm(case.problem, options.rtol, options.atol)
    shares = {"per-coordinate": [], "material": []}
    step = dynamics._alpha_step

    def spy(problem, solver, q0, v0, a0, t0, h, am, af, gamma, beta, *rest):
        q1, a1, iterations, pressure = step(problem, solver, q0, v0, a0, t0, h, am, af, gamma, beta, *rest)
        d = h * h * (beta - 1.0 / 6.0) * (a1 - a0)
        weighted = (d / (options.atol + options.rtol * np.abs(q1 + case.problem.reference))) ** 2
        Md = case.problem.mass @ d
        total = float(d @ Md)
        shares["per-coordinate"].append([weighted[case.kind == k].sum() / weighted.sum() for k in range(4)])
        shares["material"].append([float(np.where(case.kind == k, d, 0.0) @ Md) / total for k in range(4)])
        return q1, a1, iterations, pressure

    dynamics._alpha_step = spy
    try:
        trajectory = integrate_generalized_alpha(case.problem, case.q0, np.zeros_like(case.q0), options)
    finally:
        dynamics._alpha_step = step
    return {"end_time_s": end_time, "steps": trajectory.steps, "rtol": options.rtol, "atol": options.atol,
            "median_share": {name: dict(zip(KINDS, np.median(np.array(v), axis=0).tolist()))
                             for name, v in shares.items()},
            "body_mass_kg": norm.body_mass}


def distances(tips, reference, times, out_of_plane: bool) -> dict:
    n = min(len(tips), len(reference))
    planar = np.linalg.norm((tips[:n] - reference[:n])[:, :2], axis=1)
    z = np.abs(np.abs(tips[:n, 2]) - np.abs(reference[:n, 2])) if out_of_plane else np.abs(tips[:n, 2] - reference[:n, 2])
    return {"xy_mm": [float(1e3 * planar[times[:n] <= span + 1e-9].max()) for span in SPANS],
            "z_mm": float(1e3 * z.max()), "reached_s": float(times[n - 1])}


def row(label, trajectory, tips, reference, times, out_of_plane):
    return {"run": label, "converged": trajectory.converged, "steps": trajectory.steps,
            "rejected": trajectory.rejected_steps, "newton": trajectory.newton_iterations,
            "wall_s": trajectory.wall_time_s, **distances(tips, reference, times, out_of_plane)}


def accuracy(case: Case, reference_step: float, radau: bool) -> dict:
    ga = "generalized-alpha"
    reference, ref_tips = case.run(ga, adaptive=False, time_step=reference_step)
    times = reference.t
    out_of_plane = bool(np.abs(ref_tips[:, 2]).max() > 1e-3)
    rows = [row(f"fixed {reference_step:g} s (reference)", reference, ref_tips, ref_tips, times, out_of_plane)]
    print(f"\n== {case.name}: reference {reference.steps} steps, {reference.wall_time_s:.1f} s", flush=True)
    runs = [(f"fixed {2 * reference_step:g} s", {"integrator": ga, "adaptive": False, "time_step": 2 * reference_step})]
    runs += [(f"fixed {h:g} s", {"integrator": ga, "adaptive": False, "time_step": h}) for h in FIXED]
    runs += [(f"adaptive rtol {r:g}", {"integrator": ga, "adaptive": True, "time_step": 1e-3, "rtol": r})
             for r in TOLERANCES]
    runs += [(f"Radau rtol {r:g}", {"integrator": "radau", "adaptive": True, "time_step": 1e-3, "rtol": r})
             for r in (RADAU if radau else ())]
    for label, changes in runs:
        trajectory, tips = case.run(**changes)
        rows.append(row(label, trajectory, tips, ref_tips, times, out_of_plane))
        r = rows[-1]
        print(f"  {label:24s} {r['steps']:6d} steps {r['newton']:6d} Newton {r['wall_s']:7.1f} s  "
              f"max |dXY| (mm) {' / '.join(f'{x:.2f}' for x in r['xy_mm'])}  |Z| {r['z_mm']:.2f}", flush=True)
    return {"out_of_plane": out_of_plane, "rows": rows}


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cases", nargs="+", default=list(CASES), choices=list(CASES))
    parser.add_argument("--end-time", type=float, default=1.0)
    parser.add_argument("--composition-time", type=float, default=0.3)
    parser.add_argument("--reference-step", type=float, default=1.25e-4)
    parser.add_argument("--radau", action="store_true", help="add Radau IIA runs to the ladder")
    args = parser.parse_args(argv)
    prov = provenance("python -m benchmarks.step_control " + " ".join(sys.argv[1:] if argv is None else argv))
    store = OUT / "step_control.json"
    results = json.loads(store.read_text())["results"] if store.exists() else []
    for name in args.cases:
        case = Case(name, args.end_time)
        result = {"case": name, "scene": CASES[name][0], "overrides": CASES[name][1], "dofs": case.problem.n,
                  "end_time_s": args.end_time, "reference_step_s": args.reference_step,
                  "composition": composition(case, args.composition_time),
                  **accuracy(case, args.reference_step, args.radau), "provenance": prov}
        results = [r for r in results if r["case"] != name] + [result]
        write(results)


def write(results):
    lines = ["# Step control: where the steps go, and accuracy against work\n",
             "Written by `python -m benchmarks.step_control` (benchmarks/step_control.py says what is measured; "
             "docs/ancf.md \"Step control\" what was chosen from it).\n",
             "## The error estimate by coordinate kind\n",
             "Median share of the squared generalized-alpha error estimate over the steps of the first "
             "interval, under the per-coordinate norm (atol + rtol |q_i + e_ref,i|, the norm before "
             "ancf/solvers/error_norm.py) and under the material-point norm d^T M d / m (ancf/solvers/error_norm.py).\n",
             "| case | interval (s) | steps | norm | r | r_x | r_y | r_z |", "|---|---|---|---|---|---|---|---|"]
    for r in results:
        c = r["composition"]
        for norm, share in c["median_share"].items():
            lines.append(f"| {r['case']} | 0-{c['end_time_s']:g} | {c['steps']} | {norm} | "
                         + " | ".join(f"{share[k]:.3f}" for k in KINDS) + " |")
    lines += ["", "## The step-control goals\n",
              f"The cheapest run of each case's ladder whose tip stays within {ACCURACY:g} mm of the reference over "
              "the whole second (X-Y; wall time of that one run, see the load average below each case).\n",
              "| case | goal (s) | cheapest run within 1 mm | steps | Newton | wall (s) | met |", "|---|---|---|---|---|---|---|"]
    for r in results:
        within = [x for x in r["rows"][1:] if x["converged"] and x["xy_mm"][-1] <= ACCURACY]
        best = min(within, key=lambda x: x["wall_s"], default=None)
        goal = GOALS.get(r["case"])
        if best is None:
            lines.append(f"| {r['case']} | {goal:g} | none of the ladder | | | | no |")
        else:
            lines.append(f"| {r['case']} | {goal:g} | {best['run']} ({best['xy_mm'][-1]:.2f} mm) | {best['steps']} | "
                         f"{best['newton']} | {best['wall_s']:.1f} | {'yes' if best['wall_s'] < goal else 'no'} |")
    lines += ["", "## Accuracy against work\n",
              "Largest distance of the tip from the fixed-step reference over each span (X-Y plane; the "
              "last column: |Z| for a beam that leaves its plane by itself, compared as |Z| because "
              "round-off picks its side; else Z).  Adaptive rows: generalized-alpha with the scene's "
              "rho_inf and the material-point norm; wall times from one run each on a shared machine.\n"]
    for r in results:
        lines += [f"### {r['case']}: `{r['scene']}` with {', '.join(r['overrides'])}, {r['dofs']} DOFs, "
                  f"0-{r['end_time_s']:g} s\n",
                  "| run | steps | rejected | Newton | wall (s) | 0-0.2 s (mm) | 0-0.5 s | 0-0.8 s | 0-1 s | "
                  + ("abs Z (mm)" if r["out_of_plane"] else "Z (mm)") + " |",
                  "|---|---|---|---|---|---|---|---|---|---|"]
        for x in r["rows"]:
            spans = " | ".join(f"{v:.2f}" for v in x["xy_mm"])
            status = "" if x["converged"] else f" (stopped at {x['reached_s']:g} s)"
            lines.append(f"| {x['run']}{status} | {x['steps']} | {x['rejected']} | {x['newton']} | "
                         f"{x['wall_s']:.1f} | {spans} | {x['z_mm']:.2f} |")
        prov = r["provenance"]
        lines += ["", f"`{prov['command']}`, {prov['date']}, commit {prov['git']['commit'][:12]}"
                      f"{' (dirty)' if prov['git'].get('dirty') else ''}, load average at start "
                      f"{prov['load_average_at_start'][0]:.1f}.", ""]
    OUT.mkdir(parents=True, exist_ok=True)
    (OUT / "step_control.json").write_text(json.dumps({"results": results}, indent=1))
    (OUT / "step_control.md").write_text("\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
