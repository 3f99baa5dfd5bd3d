"""What holds Radau IIA's step, and what its large steps do out of the plane.

Four measurements, written to results/ancf/radau_plane.{json,md} with provenance:

``growth``
    The one-layer pendulum and rubber scenes (planar: they start in the X-Y plane, and
    nothing loads them out of it), started with a small out-of-plane velocity, SEED =
    1e-12 m/s (1/s for the gradients) on every coordinate that moves material out of
    the plane (the Z parts of r, r_x, r_y and the X, Y parts of r_z; 24-coordinate
    elements): round-off alone seeds such a motion at about 1e-19 m, too close to
    round-off to measure its growth, which the seed makes reproducible.  Its size is the
    RMS over the mass of the out-of-plane displacement, sqrt(u_z^T M u_z / m), and its
    growth rate the least-squares slope of log(size) over 0.05-0.25 s.  Fixed steps of
    both integrators (:data:`GROWTH`), and Radau IIA error-controlled at rtol 1e-4 with
    and without a step limit (the pendulum scene's 5 ms; 2 ms on the rubber).  Where
    the steps resolve the motion every integrator gives the same rate; where a rate
    stands out, the step amplifies the seed.  At the first steps that amplify, Radau runs
    once more from a seed of 1e-6 m/s, and with its Newton iteration converged a million
    times tighter (to a correction below 1e-6 of the tolerance) from either seed: is a
    large rate the method's, or what the simplified Newton iteration leaves of a motion
    far below its convergence test?  (From 1e-12 m/s the converged iteration does not
    resolve the seed either; from 1e-6 m/s it does.)
``contraction``
    Radau IIA at fixed steps on both scenes from the 1e-6 m/s seed: the simplified Newton
    iteration's corrections split into their in-plane and out-of-plane parts (each in the
    error norm), and the median ratio of successive corrections of each part (its
    contraction per iteration) over the steps after the first three.  The convergence
    test sees their sum, which the in-plane part dominates.
``coupled``
    Both stage iterations of Radau IIA (``analysis.radau_newton``: simplified, and full
    with a tangent per stage, :mod:`ancf.solvers.radau_coupled`) where the simplified
    one amplifies: the growth runs at fixed steps of 20 and 30 ms (pendulum) and 5 ms
    (rubber) and error-controlled at rtol 1e-4 without a limit, and at the fixed steps
    the contraction of each part of the correction, as above.
``limits``
    Radau IIA with error-controlled steps and no ``max_step`` over the whole second
    at rtol 1e-3, 1e-4, 1e-5, for the 3-layer rubber with surface-shear ties and the
    one-layer pendulum: the steps, and how often each of
    :data:`ancf.solvers.radau.STEP_LIMITS` set the step proposed after an accepted
    step (``Trajectory.step_limits``), and the median factor h_new / h that the error
    estimate alone proposed (how much larger the steps could be if Newton did not limit
    them).  The rubber once more with the Newton-rate cap removed (``NEWTON_RATE`` = inf):
    does the error estimate then take larger steps?

Usage::

    .venv/bin/python -m benchmarks.radau_plane [--sections growth contraction limits]

One run each (the machine is shared): read the counts and rates, not the seconds.
"""
from __future__ import annotations

import os

for _variable in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS"):   # one BLAS thread, as the studies run
    os.environ.setdefault(_variable, "1")

import argparse
import json
import sys
from pathlib import Path
from unittest import mock

import numpy as np

from scene.cli import refusals

with refusals():               # ANCF_KERNELS=bogus: one line and exit status 2
    from ancf.solvers import radau
    from ancf.solvers.error_norm import ErrorNorm
from benchmarks.bench_ancf import provenance, provenance_line
from benchmarks.step_control import Case

OUT = Path(__file__).resolve().parents[1] / "results" / "ancf"
PENDULUM = ("pendulum", [])                 # the one-layer scene
STEPS = (1e-3, 2e-3, 5e-3, 1e-2, 2e-2, 3e-2)   # s
SEED = 1e-12                                # m/s (1/s for gradients): the out-of-plane start
LARGE_SEED = 1e-6                           # one the converged Newton iteration resolves
CONVERGED = "Radau IIA, Newton to FNEWT x 1e-6"
WINDOW = (0.05, 0.25)                       # s: where the growth rate is fitted
TOLERANCES = (1e-3, 1e-4, 1e-5)
INTEGRATORS = {"Radau IIA": "radau", "generalized-alpha": "generalized-alpha"}


def out_of_plane_mask(model) -> np.ndarray:
    """The free coordinates of ``model`` that move material out of the X-Y plane
    (24-coordinate nodes: r, r_x, r_y, r_z, three components each)."""
    if model.beam.element.coordinates != 24:
        raise ValueError("the out-of-plane mask is written for the 24-coordinate element")
    free = model.null_space.free
    kind, component = (free // 3) % 4, free % 3
    return ((kind < 3) & (component == 2)) | ((kind == 3) & (component < 2))


def growth_rate(times, sizes, window=WINDOW) -> float:
    """The least-squares slope of log(size) over ``window`` (1/s); NaN without a positive size."""
    t, s = np.asarray(times), np.asarray(sizes)
    inside = (t >= window[0]) & (t <= window[1]) & (s > 0)
    if inside.sum() < 2:
        return float("nan")
    return float(np.polyfit(t[inside], np.log(s[inside]), 1)[0])


class ConvergedNewton(radau.Stages):
    """Radau's stages with the Newton iteration run to FNEWT * 1e-6 (up to 40 iterations; a
    correction below 1e-6 of the tolerance, round-off's level, also ends it): is the growth
    the method's, or an unconverged iteration's?"""

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self.fnewt, self.nit = 1e-6 * self.fnewt, 40


def growth_runs(steps, newton_steps, limit):
    """(label, integrator, fixed step or None for error-controlled, its max_step, Newton converged
    tighter, seed) of one case: both integrators at each fixed step; at ``newton_steps`` Radau
    once more with a seed of LARGE_SEED, and with its Newton iteration converged tighter from
    either seed; Radau error-controlled at rtol 1e-4 without and with the step ``limit``."""
    runs = [(label, integrator, step, np.inf, False, SEED) for label, integrator in INTEGRATORS.items()
            for step in steps]
    for step in newton_steps:
        runs += [("Radau IIA", "radau", step, np.inf, False, LARGE_SEED)]
        runs += [(CONVERGED, "radau", step, np.inf, True, seed) for seed in (SEED, LARGE_SEED)]
    return runs + [("Radau IIA rtol 1e-4", "radau", None, np.inf, False, SEED),
                   (f"Radau IIA rtol 1e-4, h <= {1e3 * limit:g} ms", "radau", None, limit, False, SEED)]


# the planar one-layer scenes: (scene, overrides), and their runs (the rubber's steps are shorter)
GROWTH = {"pendulum (scene)": (PENDULUM, growth_runs(STEPS, (2e-2, 3e-2), 5e-3)),
          "rubber (scene)": (("rubber_cantilever", []), growth_runs((1e-3, 2e-3, 3e-3, 5e-3), (5e-3,), 2e-3))}


def seeded_run(case: Case, mask, norm, integrator: str, step, seed: float = SEED, **changes) -> dict:
    """A run of ``case`` from the out-of-plane velocity ``seed`` at fixed ``step`` (None:
    error-controlled at rtol 1e-4): its steps and the growth rate of its out-of-plane size."""
    stepping = ({"adaptive": False, "time_step": step} if step else
                {"adaptive": True, "time_step": 1e-3, "rtol": 1e-4})
    trajectory, _ = case.run(integrator, v0=seed * mask, **stepping, **changes)
    sizes = [norm.size(np.where(mask, q, 0.0)) for q in trajectory.q]
    return {"step_ms": 1e3 * step if step else None, "largest_step_ms": 1e3 * max(trajectory.step_sizes),
            "steps": trajectory.steps, "rejected": trajectory.rejected_steps, "converged": trajectory.converged,
            "newton": trajectory.newton_iterations, "rate_per_s": growth_rate(trajectory.t, sizes),
            "size_end_m": sizes[-1]}


def growth() -> list[dict]:
    rows = []
    for name, (spec, runs) in GROWTH.items():
        case = Case(name, WINDOW[1] + 0.05, spec)
        mask, norm = out_of_plane_mask(case.model), ErrorNorm(case.problem, 1.0, 0.0)
        for label, integrator, step, max_step, converged_newton, seed in runs:
            with mock.patch.object(radau, "Stages", ConvergedNewton if converged_newton else radau.Stages):
                run = seeded_run(case, mask, norm, integrator, step, seed, max_step=max_step)
            rows.append({"case": name, "integrator": label, "seed": seed, **run})
            print(f"  {name}, {label}, seed {seed:g}, {_step(run)}: {run['rate_per_s']:.1f} 1/s", flush=True)
    return rows


CONTRACTION = {"pendulum (scene)": (PENDULUM, (5e-3, 1e-2, 2e-2, 3e-2)),
               "rubber (scene)": (("rubber_cantilever", []), (2e-3, 3e-3, 5e-3))}


class _SplitCorrections(radau.Stages):
    """Radau's stages that keep, per Newton iteration of each step, the in-plane and the
    out-of-plane part of the correction dW in the error norm (``mask``: out of the plane)."""
    mask, steps = None, None

    def newton(self, *args, **kwargs):
        self.steps.append([])
        return super().newton(*args, **kwargs)

    def norm(self, x, sc):
        if x.ndim == 3 and self.steps:           # a correction dW (3, 2, n), not an error estimate
            self.steps[-1].append((self.error_norm.of_state(np.where(self.mask, 0.0, x), sc),
                                   self.error_norm.of_state(np.where(self.mask, x, 0.0), sc)))
        return super().norm(x, sc)


def split_contraction(case: Case, mask, step: float, iteration: str = "simplified") -> dict:
    """Radau IIA at fixed ``step`` from the LARGE_SEED seed with the stage ``iteration``: the
    Newton iterations per step and the median contraction of each part of the correction."""
    stages = radau.CoupledStages if iteration == "full" else radau.Stages
    spy = type("Spy", (_SplitCorrections, stages), {"mask": mask, "steps": []})
    with mock.patch.object(radau, "CoupledStages" if iteration == "full" else "Stages", spy):
        trajectory, _ = case.run("radau", v0=LARGE_SEED * mask, max_step=np.inf, adaptive=False,
                                 time_step=step, radau_newton=iteration)
    pairs = [(a, b) for corrections in spy.steps[3:] for a, b in zip(corrections, corrections[1:])
             if a[0] > 0 and a[1] > 0]
    return {"converged": trajectory.converged,
            "iterations_per_step": float(np.mean([len(c) for c in spy.steps])),
            "in_plane": float(np.median([b[0] / a[0] for a, b in pairs])),
            "out_of_plane": float(np.median([b[1] / a[1] for a, b in pairs]))}


def contraction() -> list[dict]:
    rows = []
    for name, (spec, steps) in CONTRACTION.items():
        case = Case(name, 0.2, spec)
        mask = out_of_plane_mask(case.model)
        for step in steps:
            rows.append({"case": name, "step_ms": 1e3 * step, **split_contraction(case, mask, step)})
            print(f"  {name} {1e3 * step:g} ms: in-plane {rows[-1]['in_plane']:.3f}, "
                  f"out-of-plane {rows[-1]['out_of_plane']:.3f}", flush=True)
    return rows


# where the simplified iteration amplified (growth, contraction), for both stage iterations
COUPLED = {"pendulum (scene)": (PENDULUM, (2e-2, 3e-2)), "rubber (scene)": (("rubber_cantilever", []), (5e-3,))}


def coupled() -> list[dict]:
    rows = []
    for name, (spec, steps) in COUPLED.items():
        case, short = Case(name, WINDOW[1] + 0.05, spec), Case(name, 0.2, spec)
        mask, norm = out_of_plane_mask(case.model), ErrorNorm(case.problem, 1.0, 0.0)
        for iteration in ("simplified", "full"):
            for step in steps + (None,):
                row = {"case": name, "iteration": iteration,
                       **seeded_run(case, mask, norm, "radau", step, max_step=np.inf, radau_newton=iteration)}
                if step:
                    split = split_contraction(short, mask, step, iteration)
                    row.update(in_plane=split["in_plane"], out_of_plane=split["out_of_plane"])
                rows.append(row)
                print(f"  {name}, {iteration}, {_step(row)}: {row['rate_per_s']:.1f} 1/s", flush=True)
    return rows


def limits() -> list[dict]:
    rows = []
    runs = [("rubber-ss", None, rtol, None) for rtol in TOLERANCES]
    runs += [("pendulum (scene)", PENDULUM, rtol, None) for rtol in TOLERANCES]
    runs += [("rubber-ss", None, rtol, float("inf")) for rtol in TOLERANCES]
    cases = {}
    accepted = radau._StepSize.accepted
    for name, spec, rtol, newton_rate in runs:
        case = cases.setdefault(name, Case(name, 1.0, spec))
        room = []                        # h_new / h that the error estimate alone proposes

        def spy(self, h, err, newt, theta):
            room.append(1.0 / self.quotient(err, newt))
            return accepted(self, h, err, newt, theta)
        with mock.patch.object(radau, "NEWTON_RATE", newton_rate or radau.NEWTON_RATE), \
                mock.patch.object(radau._StepSize, "accepted", spy):
            trajectory, _ = case.run("radau", adaptive=True, time_step=1e-3, rtol=rtol, max_step=np.inf)
        rows.append({"case": name, "rtol": rtol, "newton_rate_cap": newton_rate is None,
                     "converged": trajectory.converged, "steps": trajectory.steps,
                     "rejected": trajectory.rejected_steps, "newton": trajectory.newton_iterations,
                     "limits": trajectory.step_limits, "error_room": float(np.median(room))})
        print(f"  {name} rtol {rtol:g}{'' if newton_rate is None else ' no cap'}: {trajectory.steps} steps",
              flush=True)
    return rows


SECTIONS = {"growth": growth, "contraction": contraction, "limits": limits, "coupled": coupled}


def _step(row: dict) -> str:
    return "error-controlled" if row["step_ms"] is None else f"{row['step_ms']:g}"


def markdown(data: dict) -> str:
    lines = ["# Radau IIA: what holds its step, and its large steps out of the plane\n",
             "Written by `python -m benchmarks.radau_plane` (its docstring says what is measured; "
             "docs/ancf.md \"Radau IIA\" what follows from it).\n"]
    if "growth" in data:
        lines += ["## Out-of-plane growth on the planar one-layer scenes\n",
                  f"Growth rate of the RMS out-of-plane displacement over {WINDOW[0]:g}-{WINDOW[1]:g} s "
                  "(least squares on its logarithm), from an out-of-plane velocity of `seed` m/s.\n",
                  "| case | integrator | seed (m/s) | step (ms) | largest step (ms) | steps | Newton | converged | "
                  "growth rate (1/s) | RMS out of plane at the end (m) |",
                  "|---|---|---|---|---|---|---|---|---|---|"]
        lines += [f"| {r['case']} | {r['integrator']} | {r['seed']:g} | {_step(r)} | {r['largest_step_ms']:.3g} | "
                  f"{r['steps']} | {r['newton']} | {'yes' if r['converged'] else 'no'} | {r['rate_per_s']:.1f} | "
                  f"{r['size_end_m']:.2e} |"
                  for r in data["growth"]["rows"]]
    if "limits" in data:
        lines += ["", "## What set the step (error-controlled Radau IIA, no max_step, 0-1 s)\n",
                  "Columns after Newton: how many proposed steps each limit set; last, the median "
                  "factor h_new / h the error estimate alone proposed after an accepted step.\n",
                  "| case | rtol | Newton-rate cap | steps | rejected | Newton | "
                  + " | ".join(radau.STEP_LIMITS) + " | error alone (x h) |",
                  "|---" * (7 + len(radau.STEP_LIMITS)) + "|"]
        for r in data["limits"]["rows"]:
            lines.append(f"| {r['case']} | {r['rtol']:g} | {'yes' if r['newton_rate_cap'] else 'no'} | "
                         f"{r['steps']} | {r['rejected']} | {r['newton']} | "
                         + " | ".join(str(r["limits"].get(k, 0)) for k in radau.STEP_LIMITS)
                         + f" | {r['error_room']:.2f} |")
    if "contraction" in data:
        lines += ["", "## The simplified Newton iteration in and out of the plane (fixed steps, seed 1e-6 m/s)\n",
                  "Median ratio of successive Newton corrections, each part in the error norm; the convergence "
                  "test sees their sum.\n",
                  "| case | step (ms) | Newton per step | in-plane contraction | out-of-plane contraction |",
                  "|---|---|---|---|---|"]
        lines += [f"| {r['case']} | {r['step_ms']:g} | {r['iterations_per_step']:.2f} | {r['in_plane']:.3f} | "
                  f"{r['out_of_plane']:.3f} |" for r in data["contraction"]["rows"]]
    if "coupled" in data:
        lines += ["", "## Both stage iterations where the simplified one amplifies (seed 1e-12 m/s)\n",
                  "Growth rate as in the first table, over the same window; at fixed steps also each part's "
                  "median contraction per Newton iteration (from the 1e-6 m/s seed, as in the contraction "
                  "table). Error-controlled: rtol 1e-4, no max_step.\n",
                  "| case | iteration | step (ms) | largest step (ms) | steps | rejected | Newton | "
                  "growth rate (1/s) | in-plane contraction | out-of-plane contraction |",
                  "|---|---|---|---|---|---|---|---|---|---|"]
        lines += [f"| {r['case']} | {r['iteration']} | {_step(r)} | {r['largest_step_ms']:.3g} | {r['steps']} | "
                  f"{r['rejected']} | {r['newton']} | {r['rate_per_s']:.1f} | "
                  + (f"{r['in_plane']:.3g} | {r['out_of_plane']:.3g} |" if "in_plane" in r else " | |")
                  for r in data["coupled"]["rows"]]
    lines += ["", "## Provenance\n"]
    for name in SECTIONS:
        if name in data:
            lines.append(f"* {name}: {provenance_line(data[name]['provenance'])}")
    return "\n".join(lines) + "\n"


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sections", nargs="*", default=list(SECTIONS), choices=list(SECTIONS))
    args = parser.parse_args(argv)
    store = OUT / "radau_plane.json"
    data = json.loads(store.read_text()) if store.exists() else {}
    command = "python -m benchmarks.radau_plane " + " ".join(sys.argv[1:] if argv is None else argv)
    for name in args.sections:
        data[name] = {"provenance": provenance(command), "rows": SECTIONS[name]()}
        store.write_text(json.dumps(data, indent=1) + "\n")
    (OUT / "radau_plane.md").write_text(markdown(data))


if __name__ == "__main__":
    main()
