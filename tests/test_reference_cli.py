"""Bad input to ``reference-fem``: one line naming the key, status 2, no traceback, nothing written."""
import os

import pytest

from reference_helpers import SCENES, needs_dolfinx

CANTILEVER = os.path.join(SCENES, "cantilever.toml")

BAD = [
    (["run", "missing.toml"], "scene: no such file"),
    (["run", CANTILEVER, "--set", "reference.element=q3"], "reference.element: unknown value 'q3'"),
    (["run", CANTILEVER, "--set", "reference.divisions=[0,2,2]"], "reference.divisions:"),
    (["run", CANTILEVER, "--set", "reference.grading=0"], "reference.grading:"),
    (["run", CANTILEVER, "--set", "reference.pin=hinge"], "reference.pin:"),
    (["run", CANTILEVER, "--set", "reference.quadrature_degree=0"], "reference.quadrature_degree:"),
    (["run", CANTILEVER, "--set", "material.k=-1"], "material.k:"),
    (["run", CANTILEVER, "--set", "nonsense"], "nonsense: an override must look like KEY=VALUE"),
    (["run", CANTILEVER, "--set", "reference.bogus=1"], "reference.bogus: unknown key"),
    (["converge", CANTILEVER, "--levels", "0"], "--levels: must be >= 1"),
    (["fly", CANTILEVER], "usage:"),
]


@pytest.mark.parametrize("argv,expected", BAD)
def test_bad_input_gives_one_line_and_status_2(argv, expected, capsys, tmp_path):
    from reference_fem.cli import main
    out_dir = tmp_path / "out"
    status = main(argv + ["--set", f'output.directory="{out_dir}"'] if argv[0] == "run" and len(argv) > 2
                  else argv)
    captured = capsys.readouterr()
    assert status == 2
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1 and expected in lines[0] and lines[0].startswith("reference-fem: ")
    assert "Traceback" not in captured.err and captured.out == ""
    assert not out_dir.exists()


def test_malformed_toml(tmp_path, capsys):
    from reference_fem.cli import main
    bad = tmp_path / "bad.toml"
    bad.write_text("[beam\nlength = 1\n")
    assert main(["run", str(bad)]) == 2
    assert "malformed TOML" in capsys.readouterr().err


@pytest.mark.solid
@needs_dolfinx
@pytest.mark.parametrize("extra,overrides,expected", [
    ("[[loads]]\nat = [1.0, 0.0, 0.0]\nforce = [0.0, -1.0, 0.0]\n", [], "loads: point forces are not supported"),
    ("", ["supports.clamp=false"], "supports.clamp: the solid needs a clamp or a joint"),
])
def test_scene_the_solid_cannot_run(extra, overrides, expected, capsys, tmp_path):
    from reference_fem.cli import main
    scene = tmp_path / "scene.toml"
    scene.write_text(open(CANTILEVER).read() + extra)
    argv = ["run", str(scene), "--set", "reference.divisions=[2,1,1]"]
    for item in overrides:
        argv += ["--set", item]
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and expected in err[0]


@pytest.mark.solid
@needs_dolfinx
def test_pin_without_mesh_nodes_is_a_scene_error(capsys):
    from reference_fem.cli import main
    argv = ["run", os.path.join(SCENES, "pendulum.toml"), "--set", "reference.element=q1",
            "--set", "reference.divisions=[4,1,1]", "--set", "analysis.end_time=0.01"]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert "joints.0.at: the mesh has no nodes on the joint line" in err


def test_unwritable_output_directory(tmp_path, capsys):
    from reference_fem.cli import main
    blocker = tmp_path / "file"
    blocker.write_text("not a folder")
    argv = ["run", CANTILEVER, "--set", f'output.directory="{blocker}/sub"']
    assert main(argv) == 2
    assert "output.directory: cannot create" in capsys.readouterr().err


@pytest.mark.solid
@needs_dolfinx
def test_converge_command_prints_a_table_and_writes_json(tmp_path, capsys):
    import json
    from reference_fem.cli import main
    out = tmp_path / "table.json"
    argv = ["converge", CANTILEVER, "--set", "reference.divisions=[2,1,1]", "--levels", "3", "--refine", "x",
            "--output", str(out)]
    assert main(argv) == 0
    text = capsys.readouterr().out
    assert "| level | divisions |" in text and "[8, 1, 1]" in text and "reference tip dy" in text
    table = json.loads(out.read_text())
    assert [row["divisions"] for row in table["levels"]] == [[2, 1, 1], [4, 1, 1], [8, 1, 1]]
    assert table["levels"][1]["change"] is not None and "versions" in table["provenance"]


@pytest.mark.solid
@needs_dolfinx
def test_run_command_json(capsys):
    import json
    from reference_fem.cli import main
    assert main(["run", CANTILEVER, "--set", "reference.divisions=[2,1,1]", "--json"]) == 0
    result = json.loads(capsys.readouterr().out)
    assert result["solver"] == "reference_fem" and result["converged"] and len(result["tip_displacement"]) == 3
