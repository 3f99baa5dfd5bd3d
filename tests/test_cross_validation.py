"""Cross-validation: the ANCF beam and the 3D solid on the same scene.

Each test runs both models on one scene of SPEC section 6 and asserts that
they agree within a stated tolerance, or -- for the locking model -- that they
do not.  Every tolerance is the sum of two measured numbers, never a value
chosen to make the test pass:

* ANCF's own modelling error against the converged solid, as the studies
  measured it (results/cantilever/tip.md, results/rubber/short.md), and
* the discretization error of the small solid mesh the test can afford,
  measured against the solid reference's converged or finest runs
  (results/reference/, results/cantilever/solid.md, results/rubber/short.md).

If ANCF or the solid drifts by more than that, the test fails: that is the
point.  Runtime about 1 minute on 2 cores (more when the solid's JIT cache
is cold and its forms are compiled).
"""
from __future__ import annotations

import json
import math
import os

import numpy as np
import pytest

from reference_helpers import ROOT, SCENES, needs_dolfinx

pytestmark = [pytest.mark.solid, pytest.mark.slow, needs_dolfinx]

CANTILEVER = os.path.join(SCENES, "cantilever.toml")
RUBBER = os.path.join(SCENES, "rubber_cantilever.toml")
CONVERGED = os.path.join(ROOT, "results", "reference", "cantilever_converged.json")

# The solid CI mesh of the cantilever: q2-q1 [24, 2, 2] graded 1.1 towards the
# clamp, the middle level of the reference's own sequence.  Its stored run
# (the record of `graded/material=NH/element=q2-q1/mesh=24x2x2`, study `reference`) is
# (-0.82895, -0.94099) m, the converged reference (-0.82912, -0.94118) m
# +- (4.0e-5, 5.5e-5): the CI mesh is off by 1.7e-4 m in X and 1.9e-4 m in Y,
# 2.5e-4 m in the plane.
SOLID_CI = ["reference.element=q2-q1", "reference.divisions=[24,2,2]", "reference.grading=1.1"]
SOLID_CI_ERROR = 2.0e-4            # m, per component (the measured 1.7e-4 and 1.9e-4)

# Cantilever tolerance on |tip_ANCF - tip_solid| in the X-Y plane, m.
# ANCF's modelling error at 48 elements per layer against the converged solid
# (results/cantilever/tip.md, NH): 3 layers sri (-0.8294, -0.9381) is 3.1e-3 m
# off, 3 layers fbar-constant (-0.8316, -0.9402) 2.7e-3 m -- mostly the
# first-order discretization error of the layered beam (docs/ancf.md); plus
# the CI mesh's own 2.5e-4 m; plus a 1.5e-4 m allowance for the two solvers'
# convergence tolerances and the rounding of these numbers.
TOL_CANTILEVER = 3.1e-3 + 2.5e-4 + 1.5e-4


def solid(scene, *overrides):
    from scene import load_scene
    from reference_fem.run import run_scene
    result = run_scene(load_scene(scene, list(overrides)))
    assert result["converged"], result["message"]
    return result


def ancf(scene, *overrides):
    from ancf.run import run_scene
    from scene import load_scene
    result = run_scene(load_scene(scene, list(overrides)))
    assert result["converged"], result["message"]
    return result


def tip_distance(a, b) -> float:
    """|tip_a - tip_b| in the X-Y plane, m."""
    (xa, ya, _), (xb, yb, _) = a["tip_displacement"], b["tip_displacement"]
    return math.hypot(xa - xb, ya - yb)


@pytest.fixture(scope="module")
def solid_cantilever():
    return solid(CANTILEVER, *SOLID_CI)


def test_the_solid_ci_mesh_is_as_close_to_the_converged_reference_as_stated(solid_cantilever):
    with open(CONVERGED) as handle:
        reference = json.load(handle)["materials"]["neo-hookean"]
    x, y, _ = solid_cantilever["tip_displacement"]
    assert abs(x - reference["dx"]["value"]) < SOLID_CI_ERROR
    assert abs(y - reference["dy"]["value"]) < SOLID_CI_ERROR


@pytest.mark.parametrize("treatment", ["sri", "fbar-constant"])
def test_three_layer_cantilever_agrees_with_the_solid(solid_cantilever, treatment):
    beam = ancf(CANTILEVER, "beam.layers=3", "beam.elements=48", f"locking.treatment={treatment}")
    assert tip_distance(beam, solid_cantilever) < TOL_CANTILEVER


def test_one_layer_full_beam_locks_against_the_same_solid(solid_cantilever):
    # Locking is not a small error: the 1-layer `full` beam sags by a few per
    # cent of the solid's tip deflection (results/cantilever/tip.md: 0.084 m of 0.94 m).
    locked = ancf(CANTILEVER, "beam.layers=1", "beam.elements=48", "locking.treatment=full")
    assert tip_distance(locked, solid_cantilever) > 100 * TOL_CANTILEVER
    assert abs(locked["tip_displacement"][1]) < 0.2 * abs(solid_cantilever["tip_displacement"][1])


# The rubber cantilever over its first TIME_RUBBER seconds (the fall before the
# whip): ANCF 3 layers fbar-constant with the scene's 30 elements at the studies'
# rtol 1e-5 against the solid q2-q1 [15, 1, 1] with 2 ms steps.  Tolerance on
# max_t |tip_ANCF(t) - tip_solid(t)| per component (X, Y), m, the sum of
# * ANCF's own difference from the stored solid reference (q2-q1 [240, 2, 2],
#   1 ms; results/rubber/short.md) over this span: 0.36 mm in X, 1.46 mm in Y;
# * the CI mesh's difference from that stored run over this span: 0.53 mm in
#   X, 0.38 mm in Y (results/rubber/short.md)
#   (the stored run bounds the difference by the triangle inequality);
# * 0.1 mm allowance for the solvers' own tolerances (the adaptive steps'
#   time error over this span is below 0.2 mm at rtol 1e-5,
#   results/ancf/step_control.md; Newton tolerances), which a change of either
#   code may use differently.
TIME_RUBBER = 0.2
TOL_RUBBER = np.array([0.36e-3 + 0.53e-3, 1.46e-3 + 0.38e-3]) + 0.1e-3


def test_rubber_cantilever_first_fall_agrees_with_the_solid():
    common = [f"analysis.end_time={TIME_RUBBER}"]
    beam = ancf(RUBBER, *common, "beam.layers=3", "locking.treatment=fbar-constant", "analysis.rtol=1e-5",
                "analysis.integrator=generalized-alpha")     # the rubber study's (the scene's is Radau)
    body = solid(RUBBER, *common, "reference.element=q2-q1", "reference.divisions=[15,1,1]",
                 "reference.time_step=2e-3")
    t_beam, t_body = (np.asarray(r["time_series"]["t"]) for r in (beam, body))
    tip_beam, tip_body = (np.asarray(r["time_series"]["tip_displacement"])[:, :2] for r in (beam, body))
    on_beam_times = np.stack([np.interp(t_beam, t_body, tip_body[:, i]) for i in range(2)], axis=1)
    assert t_body[-1] == pytest.approx(TIME_RUBBER) and t_beam[-1] == pytest.approx(TIME_RUBBER)
    assert np.all(np.abs(tip_beam - on_beam_times).max(axis=0) < TOL_RUBBER)
    assert abs(tip_body[-1, 1]) > 100 * TOL_RUBBER.max()        # it has really fallen by then (0.23 m)


# Stresses through the height: ANCF sri NoL 3 against the solid CI
# mesh at x = 0.5 L (a node of the 48-element beam: its minus side) and
# x = 0.1 L, with the lines of the `stresses` study (one declaration).
# Tolerance on the profile error e_f (max over the line of |f - f_solid| /
# max |f_solid|, studies/reports/stresses.py), the sum of
# * ANCF's error against the solid q2-q1 [48,4,4] graded (results/stresses/
#   profiles_by_station.csv): sigma_nn 0.0864 and p 0.1428 at 0.5 L,
#   sigma_nn 0.3111 and p 0.7090 at 0.1 L;
# * the CI mesh's own error against [48,4,4] at those points
#   (results/stresses/solid.csv and the study's per-station numbers): sigma_nn
#   0.0068 and p 0.0014 at 0.5 L, sigma_nn 0.0075 and p 0.0180 at 0.1 L;
# * 0.005 for the two maxima the errors are normalized by and the solvers'
#   tolerances.
# The bending stress at mid-span is then within 10 %, but the pressure is 14 %
# off there and 70 % at 0.1 L, where the tip is 0.25 % off: the warning of
# the source paper, measured.  The lower bounds keep it a finding.
STRESS_TOLERANCE = {("0p5L_minus", "sigma_nn"): 0.0864 + 0.0068 + 0.005,
                    ("0p5L_minus", "p"): 0.1428 + 0.0014 + 0.005,
                    ("0p1L", "sigma_nn"): 0.3111 + 0.0075 + 0.005,
                    ("0p1L", "p"): 0.7090 + 0.0180 + 0.005}


def stress_lines(sweep):
    from studies.runner.definition import load_study
    study = load_study("stresses")
    overrides = next(s.overrides for s in study.sweeps if s.name == sweep)
    return [f"{key}={json.dumps(value)}" for key, value in overrides]


def test_three_layer_stresses_agree_with_the_solid_as_measured():
    from studies.reports.stresses import errors
    body = solid(CANTILEVER, *stress_lines("solid"), *SOLID_CI)
    beam = ancf(CANTILEVER, *stress_lines("ancf"), "beam.layers=3", "locking.treatment=sri")
    for (station, quantity), bound in STRESS_TOLERANCE.items():
        e = errors(beam, body, station)[quantity]
        assert e < bound, f"{quantity} at {station}: {e:.4f} >= {bound:.4f}"
    assert errors(beam, body, "0p1L")["p"] > 0.5              # the pressure near the clamp is wrong
    assert tip_distance(beam, body) < TOL_CANTILEVER          # while the tip is right
