"""The literate examples of docs/examples/ run as scripts and say what they claim."""
import os
import re
import runpy
import subprocess
import sys


from ancf_helpers import ROOT

EXAMPLES = ROOT / "docs" / "examples"


def test_the_cantilever_example_matches_the_solid_reference_within_half_a_percent(capsys):
    namespace = runpy.run_path(str(EXAMPLES / "cantilever.py"), run_name="__main__")
    printed = capsys.readouterr().out
    # 0.25 % on the committed code: NoL 3, 48 elements, sri against the extrapolated q2-q1 solid
    assert namespace["result"].converged and namespace["relative_error"] < 0.005
    quoted = re.search(r"relative tip error \|r - r_solid\| / \|r_solid\| = ([0-9.]+)%", printed)
    assert quoted and abs(float(quoted.group(1)) - 100 * namespace["relative_error"]) <= 0.005
    for name, ancf, solid in zip(("dx", "dy"), namespace["tip"][:2], namespace["reference"]):
        assert f"{name}: ANCF {ancf:.5f} m, solid {solid:.5f}" in printed
        assert abs(ancf - solid) < 0.005 * abs(solid)


def test_the_examples_are_jupytext_percent_scripts():
    for path in EXAMPLES.glob("*.py"):
        text = path.read_text()
        assert "format_name: percent" in text, path.name
        cells = re.split(r"^# %%", text, flags=re.M)[1:]
        assert sum(c.startswith(" [markdown]") for c in cells) >= 3, path.name
        assert all(line.startswith("#") or not line.strip()
                   for c in cells if c.startswith(" [markdown]") for line in c.splitlines()[1:]), path.name


def test_a_bad_kernel_backend_stops_the_example_in_one_line_with_exit_status_2():
    done = subprocess.run([sys.executable, str(EXAMPLES / "cantilever.py")], capture_output=True, text=True,
                          timeout=120, env={**os.environ, "ANCF_KERNELS": "bogus"})
    assert done.returncode == 2 and done.stdout == ""
    assert done.stderr.splitlines() == ["cantilever: ANCF_KERNELS='bogus': allowed compiled, numpy"]
