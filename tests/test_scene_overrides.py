"""``--set`` on arrays of tables and the checks of names and times."""
import pytest

from ancf_helpers import SCENES
from scene import SceneError, load_scene

CANTILEVER, PENDULUM = SCENES / "cantilever.toml", SCENES / "pendulum.toml"


def test_an_index_one_past_the_end_appends_a_load():
    scene = load_scene(CANTILEVER, ['loads.0.at=["L", 0, 0]', "loads.0.force=[0, -1, 0]",
                                    'loads.1.at=["L/2", 0, 0]', "loads.1.force=[1, 0, 0]"])
    assert scene["loads"] == [{"at": [1.0, 0.0, 0.0], "force": [0.0, -1.0, 0.0]},
                              {"at": [0.5, 0.0, 0.0], "force": [1.0, 0.0, 0.0]}]


@pytest.mark.parametrize("group, overrides, check", [
    ("joints", ["joints.1.at=['L', 0, 0]"], lambda item: item["at"] == [1.0, 0.0, 0.0]
     and item["type"] == "spherical" and item["base_motion"] is None),
    ("probes", ["probes.2.name=end", "probes.2.at=['L', 0, 0]"], lambda item: item["quantity"] == "displacement"),
    ("lines", ["lines.1.name=top", "lines.1.start=[0, 'h/2', 0]", "lines.1.end=['L', 'h/2', 0]"],
     lambda item: item["points"] == 21 and item["end"] == [1.0, 0.01, 0.0]),
])
def test_joints_probes_and_lines_append_too(group, overrides, check):
    before = load_scene(PENDULUM)[group]
    after = load_scene(PENDULUM, overrides)[group]
    assert after[:-1] == before and len(after) == len(before) + 1 and check(after[-1])


def test_an_appended_base_motion_is_a_table_of_the_new_joint():
    scene = load_scene(CANTILEVER, ["analysis.type=dynamic", "joints.0.at=[0, 0, 0]",
                                    "joints.0.base_motion.amplitude=[0, 0.01, 0]",
                                    "joints.0.base_motion.frequency=2"])
    assert scene["joints"][0]["base_motion"] == {"amplitude": [0.0, 0.01, 0.0], "frequency": 2.0, "phase": 0.0}


@pytest.mark.parametrize("overrides, message", [
    (["loads.1.force=[0, -1, 0]"], "loads.1: there are only 0 entries (index 0 appends one)"),
    (['loads.0.at=["L", 0, 0]', "loads.2.force=[0, -1, 0]"], "loads.2: there are only 1 entries"),
    (["loads.0.force=[0, -1, 0]"], "loads.0.at: is required"),
    (["loads.x.force=[0, -1, 0]"], "loads.x: an index into an array of tables must be a number"),
])
def test_gaps_and_incomplete_entries_are_one_line_errors(overrides, message):
    with pytest.raises(SceneError) as err:
        load_scene(CANTILEVER, overrides)
    assert message in str(err.value) and "\n" not in str(err.value)


@pytest.mark.parametrize("name", ["a/b", "../x", "..", "x/../../y", ".hidden", "a b", "tab\tname", "é", "x" * 129,
                                  "-rf", "a:b", "a\\b"])
def test_unsafe_scene_names_are_refused_at_resolve_time(name):
    with pytest.raises(SceneError, match="scene.name: .* cannot name a file"):
        load_scene(CANTILEVER, [("scene.name", name)])


@pytest.mark.parametrize("name", ["cantilever", "run_1", "case-2.b", "A+B", "x" * 128])
def test_safe_scene_names_are_kept(name):
    assert load_scene(CANTILEVER, [("scene.name", name)])["scene"]["name"] == name


@pytest.mark.parametrize("times, message", [
    ([float("nan")], "lines.0.times: must be finite numbers"),
    ([0.1, float("inf")], "lines.0.times: must be finite numbers"),
    ([1.5], "lines.0.times: 1.5 is outside [0, analysis.end_time] = [0, 1]"),
    ([-1e-3], "lines.0.times: -0.001 is outside"),
])
def test_line_times_are_finite_and_inside_the_run(times, message):
    with pytest.raises(SceneError) as err:
        load_scene(PENDULUM, [("lines.0.times", times)])
    assert message in str(err.value)


def test_line_times_at_both_ends_are_accepted():
    assert load_scene(PENDULUM, ["lines.0.times=[0, 0.5, 1]"])["lines"][0]["times"] == [0.0, 0.5, 1.0]


@pytest.mark.parametrize("key, name", [("probes.0.name", "tip_displacement"), ("probes.0.name", "energy"),
                                       ("probes.1.name", "J_min"), ("probes.1.name", "min_J"),
                                       ("lines.0.name", "t"), ("probes.0.name", "time_series")])
def test_probe_and_line_names_cannot_shadow_result_fields(key, name):
    with pytest.raises(SceneError, match=f"{key}: '{name}' is a field of the result itself"):
        load_scene(PENDULUM, [(key, name)])


@pytest.mark.parametrize("raw, message", [({"loads": {}}, "loads: must be an array of tables"),
                                          ({"loads": 3}, "loads: is a value, not a table")])
def test_appending_to_something_that_is_not_an_array_is_a_one_line_error(raw, message):
    from scene import read_toml, resolve_scene
    with pytest.raises(SceneError, match=message):
        resolve_scene({**read_toml(CANTILEVER), **raw}, ["loads.0.at=[0, 0, 0]"])
