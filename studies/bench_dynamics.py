"""Radau IIA vs generalized-alpha on the pendulum scene: wall time at plotting accuracy.

For each beam variant (1 layer; ``beam.layers=3``) of ``studies/scenes/pendulum.toml``:

1. a reference run: Radau at ``--reference-rtol``, and a check run at ten
   times that tolerance whose deviation from it is printed (it bounds the
   reference's own error);
2. for each integrator, a ladder of tolerances (atol = rtol) from loose to
   tight; the loosest one whose tip position stays within ``--accuracy``
   (default 1 mm) of the reference at every output time (every 5 ms) is
   "plotting accuracy";
3. that run is repeated ``--repeats`` times: the median wall time is reported,
   with the steps, rejections, Newton iterations and factorizations, and the
   ratio generalized-alpha / Radau.

The machine is shared and noisy: medians of a few runs, and the ratio, mean
more than the absolute seconds.  Usage::

    .venv/bin/python studies/bench_radau.py [--layers 1 3] [--end-time 1] [--repeats 3] [--json out.json]
"""
from __future__ import annotations

import argparse
import json
import statistics
from pathlib import Path

import numpy as np

from ancf.dynamics import DynamicOptions, integrate_generalized_alpha
from ancf.model import DynamicProblem, build_model
from ancf.probes import position
from ancf.radau import integrate_radau
from ancf.scene import load_scene, tip_point

SCENE = Path(__file__).parent / "scenes" / "pendulum.toml"
INTEGRATORS = {"radau": integrate_radau, "generalized-alpha": integrate_generalized_alpha}
LADDER = (1e-3, 3e-4, 1e-4, 3e-5, 1e-5, 3e-6, 1e-6)      # the same for both integrators


class Case:
    def __init__(self, layers: int, end_time: float):
        scene = load_scene(SCENE, [f"beam.layers={layers}", f"analysis.end_time={end_time}"])
        self.model = build_model(scene, dynamic=True)
        self.problem = DynamicProblem(self.model)
        self.tip, self.end_time = tip_point(scene), end_time
        self.q0 = self.model.initial_free_coordinates()
        self.times = tuple(np.arange(0.0, end_time + 1e-9, scene["analysis"]["output_step"]))

    def run(self, name: str, rtol: float):
        options = DynamicOptions(end_time=self.end_time, rtol=rtol, atol=rtol, time_step=1e-4,
                                 output_times=self.times)
        trajectory = INTEGRATORS[name](self.problem, self.q0, np.zeros_like(self.q0), options)
        if not trajectory.converged:
            return trajectory, None
        tips = np.array([position(self.model.beam, self.model.coordinates(q, t), self.tip)
                         for t, q in zip(trajectory.t, trajectory.q)])
        return trajectory, tips


def statistics_of(trajectory) -> dict:
    return {key: getattr(trajectory, key) for key in
            ("steps", "rejected_steps", "newton_iterations", "factorizations", "wall_time_s")}


def benchmark(layers: int, end_time: float, repeats: int, accuracy: float, reference_rtol: float) -> dict:
    case = Case(layers, end_time)
    reference, ref_tips = case.run("radau", reference_rtol)
    if ref_tips is None:
        raise SystemExit(f"the reference run failed: {reference.message}")
    check, check_tips = case.run("radau", 10 * reference_rtol)
    deviation = np.inf if check_tips is None else float(np.abs(check_tips - ref_tips).max())
    out = {"layers": layers, "dofs": case.problem.n, "reference": statistics_of(reference),
           "reference_rtol": reference_rtol, "reference_check_deviation_m": deviation, "integrators": {}}
    print(f"\n== pendulum, {layers} layer(s), n = {case.problem.n}: reference Radau rtol {reference_rtol:g} "
          f"({reference.steps} steps, {reference.wall_time_s:.1f} s); at rtol {10 * reference_rtol:g} "
          f"the tip deviates by {deviation:.2e} m", flush=True)
    for name in INTEGRATORS:
        chosen, rows = None, []
        for rtol in LADDER:
            trajectory, tips = case.run(name, rtol)
            error = np.inf if tips is None else float(np.abs(tips - ref_tips).max())
            rows.append({"rtol": rtol, "tip_error_m": error, **statistics_of(trajectory)})
            print(f"  {name:18s} rtol {rtol:7.0e}: tip error {error:9.3e} m, {trajectory.steps:5d} steps, "
                  f"{trajectory.rejected_steps:4d} rejected, {trajectory.newton_iterations:5d} Newton, "
                  f"{trajectory.wall_time_s:6.1f} s", flush=True)
            if error <= accuracy:
                chosen = rtol
                break
        entry = {"ladder": rows, "rtol": chosen}
        if chosen is not None:
            times = [rows[-1]["wall_time_s"]] + [case.run(name, chosen)[0].wall_time_s for _ in range(repeats - 1)]
            entry["wall_times_s"] = times
            entry["median_wall_time_s"] = statistics.median(times)
        out["integrators"][name] = entry
    radau, alpha = (out["integrators"][k].get("median_wall_time_s") for k in ("radau", "generalized-alpha"))
    if radau and alpha:
        out["ratio_alpha_over_radau"] = alpha / radau
    return out


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--layers", type=int, nargs="+", default=[1, 3])
    parser.add_argument("--end-time", type=float, default=1.0)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--accuracy", type=float, default=1e-3, help="tip tolerance (m)")
    parser.add_argument("--reference-rtol", type=float, default=1e-7)
    parser.add_argument("--json", type=Path, help="write the results here")
    args = parser.parse_args(argv)
    results = [benchmark(n, args.end_time, args.repeats, args.accuracy, args.reference_rtol) for n in args.layers]
    print("\nlayers  integrator          rtol   median wall (s)   runs")
    for r in results:
        for name, entry in r["integrators"].items():
            med = entry.get("median_wall_time_s")
            runs = ", ".join(f"{t:.1f}" for t in entry.get("wall_times_s", []))
            print(f"{r['layers']:6d}  {name:18s}  {entry['rtol'] or float('nan'):6.0e}  "
                  f"{med if med else float('nan'):14.2f}   {runs}")
        if "ratio_alpha_over_radau" in r:
            print(f"        generalized-alpha / radau wall time: {r['ratio_alpha_over_radau']:.2f}")
    if args.json:
        args.json.write_text(json.dumps(results, indent=1))


if __name__ == "__main__":
    main()
