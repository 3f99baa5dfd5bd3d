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
    (["fly", CANTILEVER], "invalid choice: 'fly'"),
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
    assert len(lines) == 1 and expected in lines[0] and lines[0].startswith("reference-fem: error: ")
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
    ("[[loads]]\nat = [1.0, 0.0, 0.0]\nforce = [0.0, -1.0, 0.0]\n", [], "loads: point forces are not supported by the solid reference (a point force on a 3D "
     "continuum is singular); an end force is end_load.force"),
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
            "--set", "reference.divisions=[4,1,1]", "--set", "analysis.end_time=0.01",
            "--set", "lines.0.times=[]"]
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


def test_help_explains_set_with_an_example(capsys):
    """Fixed in commit 28a11d6: ``run --help`` listed ``--set KEY=VALUE`` without a word on it."""
    from reference_fem.cli import main
    for command in ("run", "converge"):
        with pytest.raises(SystemExit) as done:
            main([command, "--help"])
        assert done.value.code == 0
        text = " ".join(capsys.readouterr().out.split())
        assert "dotted key" in text and "TOML literal" in text and "--progress" in text, command
        assert f"example: reference-fem {command}" in text and "--set 'reference.divisions=" in text
        assert "exit status: 0 converged" in text


def test_a_mesh_that_cannot_fit_is_refused_before_meshing(capsys, tmp_path):
    """Fixed in commit 28a11d6: [100000, 1000, 1000] was meshed for 28 s and aborted in C++ (exit 134)."""
    import time
    from reference_fem.cli import main
    out_dir = tmp_path / "out"
    start = time.perf_counter()
    status = main(["run", CANTILEVER, "--set", "reference.divisions=[100000,1000,1000]",
                   "--set", f'output.directory="{out_dir}"'])
    elapsed = time.perf_counter() - start
    err = capsys.readouterr().err.strip().splitlines()
    assert status == 2 and len(err) == 1
    assert err[0].startswith("reference-fem: error: reference.divisions: ") and "GiB" in err[0]
    assert elapsed < 1.0 and not out_dir.exists()


def test_the_memory_estimate_counts_the_unknowns_exactly():
    """The structured box's counts are exact: the run's own DOF count for [4, 1, 1] is 263."""
    from reference_fem.memory import counts, estimate_bytes
    q2q1 = {"element": "q2-q1", "cell": "hexahedron", "divisions": [4, 1, 1], "quadrature_degree": 4}
    assert counts(q2q1)["dofs"] == 3 * 9 * 3 * 3 + 5 * 2 * 2 and counts(q2q1)["quadrature_points"] == 4 * 27
    assert counts({**q2q1, "element": "q1-dg0"})["dofs"] == 3 * 5 * 2 * 2 + 4
    small, large = (estimate_bytes({**q2q1, "divisions": d}) for d in ([24, 2, 2], [100000, 1000, 1000]))
    assert small < 2 ** 27 and large > 2 ** 50


@pytest.mark.solid
@needs_dolfinx
@pytest.mark.parametrize("flags,drawn", [([], True), (["--json"], False), (["--json", "--progress"], True)])
def test_progress_goes_to_stderr_only_when_wanted(flags, drawn, capsys, monkeypatch):
    """Fixed in commit 28a11d6: a bar on stderr (here without the bar's usual delay), never in the JSON stream."""
    import json
    from scene import progress
    from reference_fem import run
    monkeypatch.setattr(run, "bar", lambda *a, **k: progress.bar(*a, **{**k, "delay": 0.0}))
    from reference_fem.cli import main
    assert main(["run", CANTILEVER, "--set", "reference.divisions=[2,1,1]", *flags]) == 0
    captured = capsys.readouterr()
    assert ("load factor" in captured.err) == drawn, captured.err
    if "--json" in flags:
        assert json.loads(captured.out)["converged"]


@pytest.mark.solid
@needs_dolfinx
def test_the_in_process_api_is_silent(capfd, monkeypatch):
    """``run_scene`` as the study worker calls it draws nothing, however long the run."""
    from scene import load_scene, progress
    from reference_fem import run
    monkeypatch.setattr(run, "bar", lambda *a, **k: progress.bar(*a, **{**k, "delay": 0.0}))
    result = run.run_scene(load_scene(CANTILEVER, ["reference.divisions=[2,1,1]"]))
    assert result["converged"]
    captured = capfd.readouterr()
    assert captured.err == "" and captured.out == ""


def test_keys_lists_what_the_solid_reads_with_type_default_and_unit(capsys):
    from reference_fem.cli import main
    assert main(["keys"]) == 0
    rows = {line.split()[0]: line for line in capsys.readouterr().out.splitlines()[1:]}
    assert "reference.divisions" in rows and "beam.elements" not in rows and "locking.treatment" not in rows
    assert "s" in rows["reference.time_step"].split() and "0.001" in rows["reference.time_step"]
