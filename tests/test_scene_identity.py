"""Per-solver case identity: every scene key a solver reads is in its identity view.

Each solver runs in process on a scene that records every key read through
``scene[...]`` or ``.get``; a key read but left out of
:func:`scene.definition.identity_view` would let two runs that differ in it
share one cached record.  (Reads by iterating ``.items()`` are not seen: the
solvers read their keys by name, and copying the resolved scene into the
result is not a read that decides it.)
"""
import os

import pytest

from ancf_helpers import SCENES
from reference_helpers import needs_dolfinx
from scene import RESERVED_NAMES, load_scene
from scene.definition import identity_view


def _wrap(value, path, log):
    if isinstance(value, dict):
        return Recording(value, path, log)
    if isinstance(value, list) and value and all(isinstance(v, dict) for v in value):
        return RecordingList(value, path, log)
    return value


class Recording(dict):
    def __init__(self, data, path=(), log=None):
        super().__init__(data)
        self._path, self._log = path, log if log is not None else set()

    def __getitem__(self, key):
        path = self._path + (key,)
        self._log.add(path)
        return _wrap(super().__getitem__(key), path, self._log)

    def get(self, key, default=None):
        return self[key] if key in self else self._log.add(self._path + (key,)) or default


class RecordingList(list):
    def __init__(self, data, path, log):
        super().__init__(data)
        self._path, self._log = path, log

    def __getitem__(self, index):
        if isinstance(index, slice):
            return [self[i] for i in range(len(self))[index]]
        index = index % len(self)
        self._log.add(self._path + (index,))
        return _wrap(super().__getitem__(index), self._path + (index,), self._log)

    def __iter__(self):
        return (self[i] for i in range(len(self)))


def _in_view(view, path) -> bool:
    node = view
    for part in path:
        if isinstance(node, dict) and part in node:
            node = node[part]
        elif isinstance(node, list) and isinstance(part, int) and part < len(node):
            node = node[part]
        else:
            return False
    return True


def assert_reads_are_in_view(scene, solver, run):
    recording = Recording(scene)
    result = run(recording)
    view = identity_view(scene, solver)
    # a key left out at its neutral default (omit_default) may be read: its value switches its effect off
    readable = identity_view(scene, solver, omit_defaults=False)
    missing = sorted(".".join(map(str, path)) for path in recording._log if not _in_view(readable, path))
    assert not missing, f"{solver} reads keys its identity view leaves out: {missing}"
    assert recording._log, "nothing was recorded"
    return result, view


def test_the_view_keeps_only_what_the_solver_reads():
    scene = load_scene(SCENES / "pendulum.toml", ['loads.0.at=["L", 0, 0]', "loads.0.force=[0, -1, 0]"])
    solid, ancf = identity_view(scene, "reference_fem"), identity_view(scene, "ancf")
    assert "reference" in solid and "reference" not in ancf
    assert {"locking", "quadrature"} <= set(ancf) and not {"locking", "quadrature"} & set(solid)
    assert "elements" in ancf["beam"] and "elements" not in solid["beam"]
    assert solid["loads"] == [{}] and ancf["loads"] == scene["loads"]       # the count is read by both
    assert "description" not in solid["scene"] and "description" not in ancf["scene"]
    assert "end_time" in ancf["analysis"] and "load_steps" not in ancf["analysis"]     # dynamic scene
    static = load_scene(SCENES / "cantilever.toml")
    assert "end_time" not in identity_view(static, "ancf")["analysis"]
    assert "times" not in str(identity_view(static, "ancf").get("lines", []))
    assert identity_view(scene, "fake") == scene                             # unknown: everything
    modal = identity_view(load_scene(SCENES / "cantilever.toml", ["analysis.type=modal"]), "ancf")
    assert modal["analysis"] == {"type": "modal", "modes": 6}               # no Newton, no steps
    assert not {"gravity", "loads", "probes", "lines"} & set(modal) and "vtk" not in modal["output"]
    assert "modes" not in identity_view(static, "ancf")["analysis"]


def test_the_view_ignores_what_the_solver_does_not_read():
    base = load_scene(SCENES / "cantilever.toml")
    for override in ("reference.divisions=[4,2,2]", "scene.description=other", "analysis.end_time=3",
                     "analysis.integrator=radau"):
        assert identity_view(load_scene(SCENES / "cantilever.toml", [override]), "ancf") == identity_view(base, "ancf")
    for override in ("beam.elements=7", "locking.treatment=sri", "analysis.newton=penalty", "quadrature.axial=4"):
        changed = load_scene(SCENES / "cantilever.toml", [override])
        assert identity_view(changed, "reference_fem") == identity_view(base, "reference_fem")
        assert identity_view(changed, "ancf") != identity_view(base, "ancf")


def _ancf(scene):
    from ancf.run import run_scene
    result = run_scene(scene)
    assert result["converged"], result["message"]
    return result


def _reserved(result, scene):
    """Every top-level field and time-series field is reserved (a probe may not shadow it)."""
    fields = set(result) | set(result.get("time_series") or {})
    probes = {p["name"] for p in scene["probes"]}
    assert fields - probes <= RESERVED_NAMES, sorted(fields - probes - RESERVED_NAMES)


@pytest.mark.parametrize("scene, overrides", [
    ("cantilever.toml", ["beam.elements=3", "beam.layers=2", 'loads.0.at=["L", 0, 0]',
                         "loads.0.force=[0, -0.1, 0]", "probes.0.name=mid", 'probes.0.at=["L/2", 0, 0]',
                         "lines.0.name=axis", "lines.0.start=[0, 0, 0]", 'lines.0.end=["L", 0, 0]',
                         "lines.0.points=3"]),
    ("pendulum.toml", ["analysis.end_time=0.01", "analysis.output_step=0.005", "lines.0.times=[0.005]"]),
    ("pendulum.toml", ["analysis.end_time=0.01", "analysis.output_step=0.005", "analysis.integrator=radau",
                       "lines.0.times=[]"]),
    # modal: the loads, the probe, gravity and the joint's base motion are in the scene but not read
    ("cantilever.toml", ["analysis.type=modal", "analysis.modes=4", "beam.elements=3", "beam.layers=2",
                         'loads.0.at=["L", 0, 0]', "loads.0.force=[0, -0.1, 0]", "probes.0.name=mid",
                         'probes.0.at=["L/2", 0, 0]', 'joints.0.at=["L", 0, 0]',
                         "joints.0.base_motion.amplitude=[0, 0.01, 0]", "joints.0.base_motion.frequency=1"]),
])
def test_ancf_reads_only_keys_in_its_view(scene, overrides):
    scene = load_scene(SCENES / scene, overrides)
    result, _ = assert_reads_are_in_view(scene, "ancf", _ancf)
    _reserved(result, scene)


def _solid(scene):
    from reference_fem.run import run_scene
    result = run_scene(scene)
    assert result["converged"], result["message"]
    return result


@pytest.mark.solid
@needs_dolfinx
@pytest.mark.parametrize("scene, overrides", [
    ("cantilever.toml", ["reference.divisions=[2,1,1]", "probes.0.name=mid", 'probes.0.at=["L/2", 0, 0]',
                         "lines.0.name=axis", "lines.0.start=[0, 0, 0]", 'lines.0.end=["L", 0, 0]',
                         "lines.0.points=3"]),
    ("pendulum.toml", ["reference.divisions=[2,1,1]", "analysis.end_time=0.004", "analysis.output_step=0.002",
                       "reference.time_step=2e-3", "lines.0.times=[0.002]"]),
])
def test_the_solid_reads_only_keys_in_its_view(scene, overrides):
    scene = load_scene(os.path.join(SCENES, scene), overrides)
    result, _ = assert_reads_are_in_view(scene, "reference_fem", _solid)
    _reserved(result, scene)


@pytest.mark.solid
@needs_dolfinx
def test_the_solid_reads_only_keys_in_its_view_in_a_modal_run():
    pytest.importorskip("reference_fem.modal", reason="the solid's modal analysis (reference_fem.modal) "
                                                      "is not installed")
    scene = load_scene(SCENES / "cantilever.toml", ["analysis.type=modal", "analysis.modes=2",
                                                    "reference.divisions=[4,1,1]"])
    result, _ = assert_reads_are_in_view(scene, "reference_fem", _solid)
    _reserved(result, scene)


def test_keys_at_their_neutral_default_are_left_out_of_the_identity():
    """``omit_default`` keys (end_load, sections, side) join the view only when they act."""
    from studies.runner.plan import case_id
    base = load_scene(os.path.join(SCENES, "cantilever.toml"))
    for solver in ("ancf", "reference_fem"):
        view = identity_view(base, solver)
        assert "end_load" not in view and "sections" not in view
        loaded = load_scene(os.path.join(SCENES, "cantilever.toml"), ["end_load.moment=[0.1, 0, 0]"])
        assert identity_view(loaded, solver)["end_load"]["moment"] == [0.1, 0.0, 0.0]
        assert case_id(loaded, solver) != case_id(base, solver)
        cut = load_scene(os.path.join(SCENES, "cantilever.toml"), ["sections.0.name=s", "sections.0.x=L/2"])
        assert identity_view(cut, solver)["sections"] == [{"name": "s", "x": 0.5}]
        sided = load_scene(os.path.join(SCENES, "cantilever.toml"),
                           ["probes.0.name=p", "probes.0.at=[0.5, 0, 0]", "probes.0.side=plus"])
        assert identity_view(sided, solver)["probes"][0]["side"] == "plus"
