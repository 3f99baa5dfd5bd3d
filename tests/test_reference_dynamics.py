"""Short dynamic runs: the falling rubber cantilever and the pendulum with base motion."""
import os

import numpy as np
import pytest

from reference_helpers import SCENES, needs_dolfinx

pytestmark = [pytest.mark.solid, needs_dolfinx]


def run(scene, *overrides):
    from ancf.scene import load_scene
    from reference_fem.run import run_scene
    return run_scene(load_scene(os.path.join(SCENES, scene), list(overrides)))


def test_rubber_cantilever_starts_falling_freely():
    """In the first milliseconds the tip falls as a free body, -g t^2 / 2 (the
    bending wave from the clamp has not arrived)."""
    result = run("rubber_cantilever.toml", "analysis.end_time=0.01", "analysis.output_step=0.005",
                 "reference.divisions=[20,1,1]", "reference.adaptive=true")
    assert result["converged"], result["message"]
    series = result["time_series"]
    assert series["t"] == pytest.approx([0.0, 0.005, 0.01])
    dy = np.array(series["tip_displacement"])[:, 1]
    assert dy[0] == 0.0
    assert dy[-1] == pytest.approx(-9.81 * 0.01 ** 2 / 2, rel=0.05)
    assert result["statistics"]["steps"] >= 2 and result["newton_iterations"] > 0


def test_pendulum_pin_line_and_point_agree_and_base_moves():
    common = ("analysis.end_time=0.04", "analysis.output_step=0.02", "reference.divisions=[8,2,2]",
              "lines.0.times=[0.02]", "reference.time_step=2e-3")
    line = run("pendulum.toml", *common, "reference.pin=line")
    point = run("pendulum.toml", *common, "reference.pin=point")
    assert line["converged"] and point["converged"]
    tip_line = np.array(line["time_series"]["tip"])
    tip_point = np.array(point["time_series"]["tip"])
    assert tip_line[0] == pytest.approx([1.0, 0.0, 0.0])        # "position" probe: X + u
    # the pendulum's output is the tip's vertical position; X differs by the local
    # compliance around the single pinned node (a point constraint is singular in 3D)
    assert np.allclose(tip_line[:, 1], tip_point[:, 1], atol=1e-5)
    assert np.allclose(tip_line[:, 0], tip_point[:, 0], atol=1e-3)
    assert tip_line[-1][1] < -1e-3                               # it falls
    assert len(line["time_series"]["J_A"]) == 3 and abs(line["time_series"]["J_A"][-1] - 1) < 0.01
    profile = line["lines"]["J_AB"]
    assert profile["times"] == pytest.approx([0.02]) and len(profile["values"][0]) == 21
