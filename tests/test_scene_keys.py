"""``ancf keys``: every key with its type, default, unit and meaning, generated from the schema."""
import subprocess
import sys

from ancf_helpers import ROOT
from scene import describe_keys, schema_keys
from scene.definition import SCHEMA
from scene.schema import describe


def test_every_leaf_has_a_meaning_and_every_point_a_unit():
    for key, leaf, readers, analyses in describe(SCHEMA):
        assert leaf.doc, f"{key} has no doc"
        if leaf.kind == "point" or key.startswith("beam.") and leaf.kind == "float":
            assert leaf.unit == "m", key
        assert readers is not None and analyses, key


def test_describe_keys_lists_every_key_once_with_type_default_and_unit():
    lines = describe_keys().splitlines()
    assert lines[0].split() == ["key", "type", "default", "unit", "meaning"]
    assert [line.split()[0] for line in lines[1:]] == schema_keys()
    row = next(line for line in lines if line.startswith("material.density "))
    assert "number > 0" in row and "required" in row and "kg/m^3" in row and "mass density" in row
    row = next(line for line in lines if line.startswith("analysis.end_time "))
    assert " 1 " in row and " s " in row and "(dynamic only)" in row
    row = next(line for line in lines if line.startswith("analysis.modes "))
    assert " 6 " in row and "(modal only)" in row
    row = next(line for line in lines if line.startswith("gravity.enabled "))
    assert "(static, dynamic only)" in row                     # small vibrations: no effect acts
    row = next(line for line in lines if line.startswith("locking.treatment "))
    assert "one of: full, sri" in row and "'full'" in row and "[ancf]" in row


def test_a_solver_lists_only_the_keys_it_reads():
    ancf = [line.split()[0] for line in describe_keys("ancf").splitlines()[1:]]
    solid = [line.split()[0] for line in describe_keys("reference_fem").splitlines()[1:]]
    assert "beam.elements" in ancf and "beam.elements" not in solid
    assert "reference.divisions" in solid and not any(k.startswith("reference.") for k in ancf)
    assert "scene.description" not in ancf + solid


def test_ancf_keys_and_run_help():
    keys = subprocess.run([sys.executable, "-m", "ancf", "keys"], capture_output=True, text=True, cwd=ROOT,
                          timeout=60)
    assert keys.returncode == 0 and keys.stdout.strip() == describe_keys("ancf")
    help_text = subprocess.run([sys.executable, "-m", "ancf", "run", "--help"], capture_output=True, text=True,
                               cwd=ROOT, timeout=60).stdout
    flat = " ".join(help_text.split())
    assert "--set 'loads.0.at=[\"L\",0,0]'" in flat and "appends" in flat and "--progress" in flat
    assert "exit status: 0 converged" in flat
