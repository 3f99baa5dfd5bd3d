"""The solid out of the X-Y plane: torsion and lateral bending under an end load.

Scene 2's beam (1 m x 40 x 40 mm, NH), gravity off, a small end load from
studies/definitions/out_of_plane.toml on a coarse graded mesh.  The study's
finer meshes are in results/out_of_plane/; these bounds are measured on the
mesh the test runs:

* twist under the couple M_x = 0.01 G J_t / L: 0.99714 of Saint-Venant on
  q2-q1 [12,4,4] graded 1.06, 0.99754 on [24,4,4] -- a little stiffer than
  free warping, as a clamp that holds the section's warping must be (an
  O(w / L) end effect);
* lateral deflection under F_z = 0.01 L 3 E I_y / L^3: 0.99491 of
  Euler-Bernoulli on [12,4,4] (Timoshenko's shear would add 0.14 %).
"""
import math
import os

import pytest

from reference_helpers import SCENES, needs_dolfinx
from scene import load_scene
from studies.reports.beam_theory import moduli, torsion_constant

pytestmark = [pytest.mark.solid, needs_dolfinx]

CHORDS = ['probes.0.name=zp', 'probes.0.at=["L", 0, "w/2"]', 'probes.1.name=zm', 'probes.1.at=["L", 0, "-w/2"]',
          'probes.2.name=yp', 'probes.2.at=["L", "h/2", 0]', 'probes.3.name=ym', 'probes.3.at=["L", "-h/2", 0]']
MESH = ["gravity.enabled=false", "reference.divisions=[12,4,4]", "reference.grading=1.06"]


def run(*overrides):
    from reference_fem.run import run_scene
    scene = load_scene(os.path.join(SCENES, "cantilever.toml"), [*MESH, *overrides])
    result = run_scene(scene)
    assert result["converged"], result["message"]
    return scene, result


def test_solid_twist_is_saint_venant_s_stiffened_by_the_clamp():
    L, h, w = 1.0, 0.04, 0.04
    G, _ = moduli({"mu10": 1e6, "mu01": 0.0, "k": 1e9})
    couple = 0.01 * G * torsion_constant(h, w) / L
    _, result = run(f"end_load.moment=[{couple!r}, 0, 0]", *CHORDS)
    p = result["probes"]
    twist_z = math.atan2(-(p["zp"][1] - p["zm"][1]), w + p["zp"][2] - p["zm"][2])
    twist_y = math.atan2(p["yp"][2] - p["ym"][2], h + p["yp"][1] - p["ym"][1])
    assert twist_z == pytest.approx(twist_y, rel=1e-9)          # a square section turns as a whole
    assert 0.9960 < twist_z / 0.01 < 1.0                          # measured 0.99714
    tip = result["tip_displacement"]
    assert abs(tip[1]) < 1e-12 and abs(tip[2]) < 1e-12            # no bending from a pure couple


def test_solid_lateral_deflection_is_euler_bernoulli_s():
    L, h, w = 1.0, 0.04, 0.04
    G, E = moduli({"mu10": 1e6, "mu01": 0.0, "k": 1e9})
    force = 0.01 * L * 3.0 * E * (h * w**3 / 12.0) / L**3
    _, result = run(f"end_load.force=[0, 0, {force!r}]")
    tip = result["tip_displacement"]
    assert tip[2] / (0.01 * L) == pytest.approx(0.99491, abs=2e-3)   # measured 0.99491
    assert abs(tip[1]) < 1e-12                                      # nothing in the X-Y plane
