"""Results come from committed code, and a run with nothing to do changes nothing.

The footers and figures say where their cases were solved, from the records
alone: never the clock, never HEAD.  A dirty tree is refused when it would
write the repository's results, and stamped loudly when allowed.  The cases
run the fake solver (studies/runner/fake_solver.py); the git state is a
temporary repository or a monkeypatched :func:`scene.provenance.git_state`.
"""
from __future__ import annotations

import re
import subprocess
from pathlib import Path

import pytest

from scene import provenance
from studies.reports import plots
from studies.reports.reporting import Table, provenance as footer, stamp
from studies.runner.definition import StudyError
from test_study_runner import fake_study, markers, run, write_study   # noqa: F401 (fixture)

CLEAN = {"commit": "a" * 40, "dirty": False, "modified": []}
LATER = {"commit": "b" * 40, "dirty": False, "modified": []}
DIRTY = {"commit": "c" * 40, "dirty": True, "modified": ["ancf/elastic.py", "studies/reports/cost.py"]}
LOUD = "**WRITTEN FROM UNCOMMITTED CHANGES**"


def table_and_figure(results):
    """A report as the studies write them: a table with its footer and a figure with its stamp."""
    cases = results.converged()
    table = Table(["case", "tip Y (m)"], title="Fake tips")
    for case in cases:
        table.add([case.label("case"), case.value("tip_displacement.1")])
    written = table.write(results.output_dir / "tips", footer=footer(results, cases))
    fig, (ax,) = plots.figure()
    ax.plot(range(len(cases)), [c.value("tip_displacement.1") for c in cases], marker="o")
    written.append(plots.save(fig, results.output_dir / "tips.png", stamp(results)))
    return written


def files(folder: Path) -> dict:
    return {p.relative_to(folder).as_posix(): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()}


def png_text(path: Path) -> dict:
    from PIL import Image
    return dict(Image.open(path).text)


@pytest.fixture
def study(tmp_path, markers):
    defs = tmp_path / "defs"
    write_study(defs, "d", fake_study({"a": "", "b": "sleep=0.01"},
                                      head='report = "test_study_provenance:table_and_figure"'))
    return defs, tmp_path / "results"


def test_a_rerun_with_nothing_to_do_rewrites_every_file_byte_for_byte(study, monkeypatch):
    defs, results = study
    monkeypatch.setattr(provenance, "git_state", lambda *a: dict(CLEAN))
    first, _ = run(defs, "d", results)
    assert len(first.ran) == 2
    before = files(results / "d")
    assert {"table.md", "table_s.csv", "tips.md", "tips.csv", "tips.png"} <= set(before)
    # Later, at another commit, on another day: nothing to recompute, so nothing may change.
    monkeypatch.setattr(provenance, "git_state", lambda *a: dict(LATER))
    monkeypatch.setattr(provenance, "now", lambda: "2099-09-09T09:09:09+00:00")
    second, _ = run(defs, "d", results)
    assert second.ran == [] and len(second.cached) == 2
    assert files(results / "d") == before
    dates = {r["provenance"]["finished"][:10] for r in first.ran}
    for name in ("table.md", "tips.md"):
        text = before[name].decode()
        assert "Cases shown: 2, solved at commit(s) aaaaaaaaaaaa" in text
        assert "bbbbbbbb" not in text and "2099" not in text and LOUD not in text
        assert set(re.findall(r"\d{4}-\d\d-\d\d", text)) == {max(dates)}   # the records' date, no other
    source = png_text(results / "d" / "tips.png")
    assert source["Source"] == f"python -m studies d; 2 cases solved at commit(s) aaaaaaaaaaaa, the latest on {max(dates)}"
    assert set(source) == {"Source", "Software"}


def test_the_same_figure_saved_twice_is_the_same_bytes(tmp_path):
    def draw(path):
        fig, (ax,) = plots.figure()
        ax.plot([0, 1, 2], [0.0, 1.0, 4.0], label="x")
        plots.decorate(ax, "t (s)", "y (m)", "a figure")
        return plots.save(fig, path, "python -m studies x; 1 cases solved at commit(s) abc, the latest on 2026-01-01")
    assert draw(tmp_path / "one.png").read_bytes() == draw(tmp_path / "two.png").read_bytes()


def test_a_table_of_no_cases_says_nothing_that_depends_on_time_or_commit(tmp_path, monkeypatch):
    from test_study_runner import load_study
    from studies.reports.results import StudyResults
    write_study(tmp_path, "e", fake_study({"a": ""}))
    results = StudyResults(load_study("e", tmp_path), [], {}, tmp_path / "e", git=dict(CLEAN))
    lines = footer(results, [])
    assert lines == ["---", "", "Regenerate: `python -m studies e` (reuses the stored case records in "
                     "`results/e/cases/`; `--force` recomputes)."]
    assert stamp(results) == "python -m studies e"


@pytest.fixture
def repository_results(tmp_path, monkeypatch):
    """``results/`` of a stand-in repository whose working tree has uncommitted changes (DIRTY)."""
    monkeypatch.setattr(provenance, "REPOSITORY", tmp_path / "repo")
    monkeypatch.setattr(provenance, "git_state", lambda *a: dict(DIRTY))
    return tmp_path / "repo" / "results"


def test_a_dirty_tree_is_refused_before_anything_is_written_into_the_repository(study, repository_results,
                                                                                monkeypatch, tmp_path):
    defs, _ = study
    results = repository_results
    with pytest.raises(StudyError, match=r"uncommitted changes \(ancf/elastic.py and 1 more\).*--allow-dirty"):
        run(defs, "d", results)
    assert not results.exists()
    outcome, text = run(defs, "d", results, dry_run=True)             # a dry run writes nothing: allowed
    assert "2 to run" in text and not results.exists()
    # --verify is never refused either: it writes nothing.
    monkeypatch.setattr(provenance, "git_state", lambda *a: dict(CLEAN))
    run(defs, "d", results)
    monkeypatch.setattr(provenance, "git_state", lambda *a: dict(DIRTY))
    before = files(results)
    outcome, _ = run(defs, "d", results, verify=0)
    assert len(outcome.drift) == 2 and outcome.exit_status == 0 and files(results) == before
    # Results outside the repository are a private copy: not refused (but stamped, below).
    elsewhere = tmp_path / "private"
    outcome, _ = run(defs, "d", elsewhere)
    assert outcome.exit_status == 0 and LOUD in (elsewhere / "d" / "tips.md").read_text()


def test_allow_dirty_stamps_every_table_and_figure_and_records_say_dirty(study, repository_results,
                                                                        monkeypatch):
    defs, _ = study
    results = repository_results
    outcome, text = run(defs, "d", results, allow_dirty=True)
    assert outcome.exit_status == 0 and all(r["provenance"]["git"]["dirty"] for r in outcome.ran)
    line = f"{LOUD} (commit cccccccccccc + local edits: ancf/elastic.py, studies/reports/cost.py): do not commit"
    assert f"warning: {line}" in text
    for name in ("table.md", "tips.md"):
        content = (results / "d" / name).read_text()
        assert line in content, name
        assert "**2 OF THE CASES SHOWN WERE SOLVED FROM UNCOMMITTED CHANGES** (at commit(s) cccccccccccc" in content
    assert line in png_text(results / "d" / "tips.png")["Source"]
    # Committed code later: the tables no longer say they were written dirty, but still flag the cases.
    monkeypatch.setattr(provenance, "git_state", lambda *a: dict(CLEAN))
    run(defs, "d", results)
    content = (results / "d" / "tips.md").read_text()
    assert LOUD not in content and "OF THE CASES SHOWN WERE SOLVED FROM UNCOMMITTED CHANGES" in content


def git(folder: Path, *args) -> str:
    return subprocess.run(["git", "-C", str(folder), *args], capture_output=True, text=True, check=True).stdout


def test_the_dirty_check_counts_code_and_new_sources_but_not_results(tmp_path):
    repo = tmp_path / "r"
    for name, text in {"ancf/run.py": "A = 1\n", "results/s/table.md": "old\n", "docs/x.md": "doc\n",
                       ".gitignore": "__pycache__/\n"}.items():
        (repo / name).parent.mkdir(parents=True, exist_ok=True)
        (repo / name).write_text(text)
    git(repo, "init", "-q")
    git(repo, "add", ".")
    git(repo, "-c", "user.name=t", "-c", "user.email=t@t", "commit", "-q", "-m", "c")
    state = provenance.git_state(repo)
    assert state["commit"] == git(repo, "rev-parse", "HEAD").strip() and state["dirty"] is False
    (repo / "results" / "s" / "table.md").write_text("new\n")             # an output
    (repo / "results" / "s" / "cases").mkdir()
    (repo / "results" / "s" / "cases" / "1.json").write_text("{}")
    (repo / "notes.txt").write_text("an untracked note outside the code")
    (repo / "ancf" / "__pycache__").mkdir()
    (repo / "ancf" / "__pycache__" / "run.pyc").write_bytes(b"ignored")
    assert provenance.git_state(repo) == {"commit": state["commit"], "dirty": False, "modified": []}
    (repo / "studies" / "scenes").mkdir(parents=True)
    (repo / "studies" / "scenes" / "new.toml").write_text("")              # untracked, read by the runs
    assert provenance.git_state(repo)["modified"] == ["studies/scenes/new.toml"]
    (repo / "docs" / "x.md").write_text("edited")                          # every tracked change counts
    git(repo, "mv", "ancf/run.py", "ancf/solve.py")
    state = provenance.git_state(repo)
    assert state["dirty"] and sorted(state["modified"]) == ["ancf/solve.py", "docs/x.md", "studies/scenes/new.toml"]
    assert provenance.git_state(tmp_path / "nowhere") == {"commit": None, "dirty": None, "modified": []}


def test_the_command_line_refuses_in_one_line_with_exit_status_2_unless_allowed(study, repository_results,
                                                                                capsys):
    from studies.cli import main
    defs, _ = study
    args = ["d", "--definitions", str(defs), "--results", str(repository_results), "--jobs", "2"]
    assert main(args) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("ancf-study: uncommitted changes (ancf/elastic.py and 1 more)")
    assert "--allow-dirty" in err and not repository_results.exists()
    assert main([*args, "--dry-run"]) == 0 and not repository_results.exists()
    assert main([*args, "--allow-dirty"]) == 0
    assert LOUD in (repository_results / "d" / "tips.md").read_text()
