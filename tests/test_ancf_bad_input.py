"""Bad input to ``ancf run``: one line naming the key, exit status 2, nothing written."""
import subprocess
import sys

import pytest

from ancf_helpers import ROOT, SCENES

CANTILEVER, PENDULUM = str(SCENES / "cantilever.toml"), str(SCENES / "pendulum.toml")

# (scene, overrides, what the one line must say)
ROWS = [
    ("malformed", [], "malformed TOML"),
    ("missing", [], "no such file"),
    ("unknown-key", [], "beam.lenght: unknown key; allowed here: length"),
    (CANTILEVER, ["beam.colour=red"], "beam.colour: unknown key"),
    (CANTILEVER, ["beam.elements=many"], "beam.elements: must be an integer"),
    (CANTILEVER, ["beam.elements=2.5"], "beam.elements: must be an integer"),
    (CANTILEVER, ["beam.length=-1"], "beam.length: must be > 0"),
    (CANTILEVER, ["beam.height=0"], "beam.height: must be > 0"),
    (CANTILEVER, ["beam.layers=0"], "beam.layers: must be >= 1"),
    (CANTILEVER, ["locking.treatment=fbar-quartic"], "locking.treatment: unknown value 'fbar-quartic'; "
                                                     "allowed: full, sri, fbar-constant"),
    (CANTILEVER, ["beam.continuity=glue"], "beam.continuity: unknown value 'glue'; allowed: position"),
    (CANTILEVER, ["material.model=rubber"], "material.model: unknown value 'rubber'; allowed: neo-hookean"),
    (CANTILEVER, ["material.k=0"], "material.k: must be > 0"),
    (CANTILEVER, ["material.k=-1e9"], "material.k: must be > 0"),
    (CANTILEVER, ["material.model=mooney-rivlin", "material.mu10=-1e6", "material.mu01=0.5e6"],
     "material.mu01: mu10 + mu01 must be > 0"),
    (CANTILEVER, ["material.mu10=0"], "material.mu10: must be > 0 for neo-hookean"),
    (CANTILEVER, ["material.density=0"], "material.density: must be > 0"),
    (CANTILEVER, ["gravity.acceleration=[0, -9.81]"], "gravity.acceleration: must be a list of three numbers"),
    (CANTILEVER, ["locking.treatment=sri", "material.model=saint-venant-kirchhoff"],
     "locking.treatment: saint-venant-kirchhoff has no volumetric penalty"),
    (CANTILEVER, ["quadrature.axial=2", "locking.treatment=fbar-cubic"],
     "quadrature.axial: fbar-cubic needs at least 4 axial points"),
    (CANTILEVER, ["supports.clamp=false"], "supports.clamp: a free body has no static equilibrium"),
    (PENDULUM, ["probes.0.at=[2.0, 0, 0]"], "probes.0.at: point (2.0, 0.0, 0.0) is outside the beam"),
    (PENDULUM, ["probes.1.at=['L/2', 'h', 0]"], "probes.1.at: point (0.5, 0.02, 0.0) is outside the beam"),
    (PENDULUM, ["probes.0.at=['L*', 0, 0]"], "probes.0.at: cannot read 'L*'"),
    (PENDULUM, ["analysis.end_time=0"], "analysis.end_time: must be > 0"),
    (PENDULUM, ["analysis.end_time=-1"], "analysis.end_time: must be > 0"),
    (PENDULUM, ["analysis.integrator=euler"], "analysis.integrator: unknown value 'euler'; allowed"),
    (PENDULUM, ["analysis.max_step=-1e-3"], "analysis.max_step: must be >= 0"),
    (CANTILEVER, ["analysis.newton=quasi"], "analysis.newton: unknown value 'quasi'; allowed: mixed, penalty"),
    (PENDULUM, ["loads.0.force=[1, 0, 0]"], "loads.0.at: is required"),           # appended, incomplete
    (PENDULUM, ["loads.1.force=[1, 0, 0]"], "loads.1: there are only 0 entries (index 0 appends one)"),
    (PENDULUM, ["probes.3.name=x"], "probes.3: there are only 2 entries"),
    (PENDULUM, ["probes.0.name=energy"], "probes.0.name: 'energy' is a field of the result itself"),
    (PENDULUM, ["probes.1.name=t"], "probes.1.name: 't' is a field of the result itself"),
    (PENDULUM, ["lines.0.name=tip_displacement"], "lines.0.name: 'tip_displacement' is a field of the result"),
    (PENDULUM, ["probes.1.name=tip"], "probes.1.name: 'tip' is taken"),
    (CANTILEVER, ["scene.name=a/b"], "scene.name: 'a/b' cannot name a file"),
    (CANTILEVER, ["scene.name=../x"], "scene.name: '../x' cannot name a file"),
    (CANTILEVER, ["scene.name=.hidden"], "scene.name: '.hidden' cannot name a file"),
    (CANTILEVER, ["scene.name='a b'"], "scene.name: 'a b' cannot name a file"),
    (PENDULUM, ["lines.0.times=[0.5, nan]"], "lines.0.times: must be finite numbers"),
    (PENDULUM, ["lines.0.times=[inf]"], "lines.0.times: must be finite numbers"),
    (PENDULUM, ["lines.0.times=[0.5, 2.0]"], "lines.0.times: 2.0 is outside [0, analysis.end_time] = [0, 1]"),
    (PENDULUM, ["lines.0.times=[-0.1]"], "lines.0.times: -0.1 is outside [0, analysis.end_time]"),
    (CANTILEVER, ["beam.elements=100000000"], "beam.elements: 100000000 elements x 1 layer(s) x 45 points "
                                              "needs an estimated"),
    (CANTILEVER, ["--bogus"], "unrecognized arguments: --bogus"),
    (PENDULUM, ["supports.clamp=true"], "joints.0 and supports.clamp: the constraints contradict each other"),
    (CANTILEVER, ["beam.layers"], "beam.layers: an override must look like KEY=VALUE"),
    (CANTILEVER, ["output.directory=/proc/ancf-results"], "output.directory: /proc/ancf-results is not writable"),
]


def bad_scene(kind, tmp_path):
    path = tmp_path / f"{kind}.toml"
    if kind == "malformed":
        path.write_text("[beam\nlength = 1\n")
    elif kind == "unknown-key":
        path.write_text((SCENES / "cantilever.toml").read_text().replace("length = 1.0", "lenght = 1.0"))
    return str(path)


@pytest.mark.parametrize("scene,overrides,message", ROWS, ids=[" ".join(r[1]) or r[0][-20:] for r in ROWS])
def test_bad_input_gives_one_line_and_exit_status_2(scene, overrides, message, tmp_path):
    if not scene.endswith(".toml"):
        scene = bad_scene(scene, tmp_path)
    out = tmp_path / "out"
    args = [sys.executable, "-m", "ancf", "run", scene, "--json"]
    for item in overrides:
        args += [item] if item.startswith("--") else ["--set", item]
    if not any(o.startswith("output.directory") for o in overrides):
        args += ["--set", f"output.directory='{out}'"]
    done = subprocess.run(args, capture_output=True, text=True, cwd=ROOT, timeout=120)
    assert done.returncode == 2, done.stderr
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in done.stderr
    assert lines[0].startswith("ancf: error: ") and message in lines[0], lines[0]
    assert done.stdout == ""
    assert not out.exists()                                       # nothing written
