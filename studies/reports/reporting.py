"""What every report of the verification studies shares: tables, provenance, other studies.

A report writes Markdown for people and CSV for programs from the same rows::

    table = Table(["material", "tip X (m)"], title="Cantilever tip")
    table.add(["NH", -0.8346])
    written = table.write(results.output_dir / "tip", notes=[...], footer=provenance(results, cases))

Each Markdown file ends with its provenance, taken from the records of the
cases it shows and never from the clock or the working tree: the command
that regenerates it, the commits the cases were solved at, the latest date
among them, their solvers' versions, the machines and the summed wall time
(each case's own record in ``cases/`` holds the full provenance).  So a run
with nothing to recompute rewrites every table byte for byte.  Two things
are stamped loudly: a table written from uncommitted code (``--allow-dirty``,
or results outside the repository) and cases solved from it.

A report may also read another study's stored records (:func:`other_study`):
the ``cost`` study gathers every configuration the other studies computed,
and the dynamic studies find their solid reference in a study of its own.
Reading a record never runs anything; a study that has not run yet simply
has no converged cases.
"""
from __future__ import annotations

import csv
import io
import math
from pathlib import Path

from scene import provenance as prov
from studies.runner.definition import DEFINITIONS, StudyError, load_study
from studies.runner.plan import expand
from studies.reports.results import StudyResults
from scene.files import write_text_atomic
from studies.runner.store import Store


def number(value, digits: int = 5) -> str:
    """A table cell: a float to ``digits`` significant digits, a missing value as a dash."""
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "-"
    if isinstance(value, float):
        return f"{value:.{digits}g}"
    return " ".join(str(value).replace("|", "\\|").split())   # one Markdown cell: no '|', no newline


# A CSV number carries 9 significant digits: more than any quantity of these studies means (the
# solid references are uncertain from 1e-5 relative up), fewer than the round-off by which another
# CPU's reductions, LAPACK or libm move a number derived from the records (1e-15 relative: a fitted
# growth rate of the whip differed in its 15th digit), so that a regeneration on any CPU writes the
# same bytes (tests/test_studies_reports.py perturbs every stored number by a few ulps).
CSV_DIGITS = 9


def csv_number(value):
    """``value`` rounded to :data:`CSV_DIGITS` significant digits if it is a float, else as it is."""
    if isinstance(value, float) and math.isfinite(value):
        return float(f"{value:.{CSV_DIGITS}g}")
    return value


def percent(value, reference) -> float | None:
    """``100 (value - reference) / |reference|``, None when either is missing."""
    if value is None or reference is None or reference == 0.0:
        return None
    return 100.0 * (value - reference) / abs(reference)


class Table:
    """Rows of cells written as ``NAME.md`` (with a title, notes and footer) and ``NAME.csv``."""

    def __init__(self, header: list[str], title: str = ""):
        self.header, self.title, self.rows = list(header), title, []

    def add(self, row: list) -> None:
        self.rows.append(list(row))

    def markdown(self) -> list[str]:
        lines = ["| " + " | ".join(number(h) for h in self.header) + " |", "|" + "---|" * len(self.header)]
        return lines + ["| " + " | ".join(number(c) for c in row) + " |" for row in self.rows]

    def csv(self) -> str:
        """The rows as CSV, each number to :data:`CSV_DIGITS` significant digits."""
        text = io.StringIO()
        writer = csv.writer(text, lineterminator="\n")
        writer.writerow(self.header)
        writer.writerows([["" if c is None else csv_number(c) for c in row] for row in self.rows])
        return text.getvalue()

    def write(self, stem: Path, notes=(), footer=()) -> list[Path]:
        stem = Path(stem)
        stem.parent.mkdir(parents=True, exist_ok=True)
        md = ([f"# {self.title}", ""] if self.title else []) + self.markdown() + [""]
        md += [*notes, *([""] if notes else []), *footer]
        write_text_atomic(stem.with_suffix(".md"), "\n".join(md) + "\n")
        write_text_atomic(stem.with_suffix(".csv"), self.csv())
        return [stem.with_suffix(".md"), stem.with_suffix(".csv")]


def not_shown(results: StudyResults, *sweeps: str) -> list[str]:
    """Markdown lines for the cases of ``sweeps`` (all if none) that have no value (failed, not run)."""
    lines = []
    for sweep in sweeps or (None,):
        lines += [f"- `{f.name}`: {f.status}: {f.reason}" for f in results.failures(sweep)]
        lines += [f"- `{name}`: not run yet" for name in results.missing(sweep)]
    return ["Cases without a value (not in the table):", "", *lines] if lines else []


def outcome(results: StudyResults, sweep: str, **where):
    """``(CaseResult or None, status)`` of the one case of ``sweep`` with these labels.

    ``status`` is ``"converged"``, ``"<status>: <reason>"`` for a case that ran
    without a value, ``"not run yet"``, or ``""`` if the study has no such case
    (excluded)."""
    case = results.one(sweep, **where)
    if case is not None:
        return case, "converged"
    failed = results.failures(sweep, **where)
    if failed:
        return None, f"{failed[0].status}: {failed[0].reason}"
    return None, "not run yet" if results.missing(sweep, **where) else ""


def solved(cases) -> dict:
    """Where the ``cases`` shown were solved, from their records alone (never the clock or HEAD).

    ``commits`` (12 digits, sorted), ``dirty`` (the commits of those solved
    from a tree with uncommitted changes, and how many), ``latest`` (the
    latest ``provenance.finished`` date, YYYY-MM-DD), ``versions`` and
    ``machines`` (sorted one-line descriptions) and the summed ``wall_time_s``."""
    commits, dirty, dates, versions, machines, dirty_cases = set(), set(), [], set(), set(), 0
    for case in cases:
        p = case.provenance or {}
        git = p.get("git") or {}
        commit = (git.get("commit") or "unknown")[:12]
        commits.add(commit)
        if git.get("dirty"):
            dirty.add(commit)
            dirty_cases += 1
        if p.get("finished"):
            dates.append(str(p["finished"])[:10])
        v = p.get("versions") or {}
        imported = v.get("imported", ())
        shown = ("python", "numpy", "scipy", *(k for k in ("dolfinx", "petsc")
                                               if k in imported or (k == "petsc" and "dolfinx" in imported)))
        versions.add(", ".join(f"{k} {v[k]}" for k in shown if k in v))
        m = p.get("machine") or {}
        system = f", {m['system']}" if m.get("system") else ""   # tells apart VMs of one CPU name
        machines.add(f"{m.get('cpu', '?')}, {m.get('cores', '?')} cores ({m.get('hostname', '?')}{system})")
    return {"commits": sorted(commits), "dirty": sorted(dirty), "dirty_cases": dirty_cases,
            "latest": max(dates, default=None), "versions": sorted(versions), "machines": sorted(machines),
            "wall_time_s": sum(c.wall_time_s or 0.0 for c in cases)}


def uncommitted_cases(found: dict) -> str:
    """The loud line for cases solved from a tree with uncommitted changes ('' if none)."""
    if not found["dirty_cases"]:
        return ""
    return (f"**{found['dirty_cases']} OF THE CASES SHOWN WERE SOLVED FROM UNCOMMITTED CHANGES** (at commit(s) "
            f"{', '.join(found['dirty'])} + local edits): no commit regenerates them; `--force` from a clean "
            "tree does.")


def _shown(results: StudyResults, cases) -> list:
    return [c for c in (results.converged() if cases is None else cases) if c is not None]


def stamp(results: StudyResults, cases=None) -> str:
    """One line of provenance for a figure's metadata, from the records of the cases it shows
    (default: every converged case of the study): command, their commits, the latest date."""
    shown = _shown(results, cases)
    found = solved(shown)
    text = f"python -m studies {results.name}"
    if shown:
        text += (f"; {len(shown)} cases solved at commit(s) {', '.join(found['commits'])}, the latest on "
                 f"{found['latest'] or 'an unknown date'}")
    loud = [line for line in (prov.uncommitted(results.git), uncommitted_cases(found)) if line]
    return "; ".join([text, *loud])


def provenance(results: StudyResults, cases=()) -> list[str]:
    """Footer lines: the regenerating command and what the shown cases ran on, from their records.

    Nothing here depends on when or at which commit the table is written, so
    a rerun with nothing to recompute rewrites the same bytes; a table
    written from uncommitted code, or showing cases solved from it, says so
    loudly."""
    lines = ["---", ""]
    loud = prov.uncommitted(results.git)
    if loud:
        lines += [loud, ""]
    if results.sweeps:
        lines.append(f"Regenerate: `python -m studies {results.name}` (reuses the stored case records in "
                     f"`results/{results.name}/cases/`; `--force` recomputes).")
    else:   # a report-only study
        lines.append(f"Regenerate: `python -m studies {results.name}` (reads the stored case records of the "
                     "studies it names; it has no cases of its own).")
    shown = _shown(results, cases)
    if shown:
        found = solved(shown)
        lines += [f"Cases shown: {len(shown)}, solved at commit(s) {', '.join(found['commits'])}, the latest on "
                  f"{found['latest'] or 'an unknown date'}; total solve wall time {found['wall_time_s']:.0f} s "
                  "(each case's record holds its own date, command, versions and machine).",
                  "Versions: " + "; ".join(found["versions"]) + ".",
                  "Machine(s): " + "; ".join(found["machines"]) + " -- shared with other jobs, so wall "
                  "times are indicative."]
        if found["dirty_cases"]:
            lines.append(uncommitted_cases(found))
    return lines


def write_report(results: StudyResults, found: list[dict], tables: dict, figure, notes=(),
                 figure_name: str = "ratios.png") -> list[Path]:
    """A report of rows that each hold their ``case`` (``found``): every table of ``tables``
    (``{NAME: function of found -> Table}``) as ``NAME.md``/``.csv`` with ``notes``, the cases
    not shown and the footer of the rows' cases, and ``figure(found)`` as ``figure_name`` stamped
    with them; returns the paths written."""
    from studies.reports import plots   # noqa: PLC0415 (matplotlib only for the reports that draw)
    cases = [r["case"] for r in found]
    notes = [*notes, *([""] if notes else []), *not_shown(results)]
    footer = provenance(results, cases)
    written = []
    for name, make in tables.items():
        written += make(found).write(results.output_dir / name, notes=notes, footer=footer)
    written.append(plots.save(figure(found), results.output_dir / figure_name, stamp(results, cases)))
    return written


def other_study(results: StudyResults, name: str, definitions: Path = DEFINITIONS) -> StudyResults | None:
    """The stored results of study ``name`` beside this one (None if it is not declared)."""
    return stored_study(name, results.output_dir.parent, definitions)


def stored_study(name: str, root: Path, definitions: Path = DEFINITIONS) -> StudyResults | None:
    """The stored results of study ``name`` under ``root`` (None if it is not declared).

    Only valid records whose case id is in that study's current plan count,
    exactly as for the study itself: a record of another scene is stale.  (A
    record whose solver code has changed since is still read: another study
    reads the evidence as stored, and ``--verify`` is how to check it.)
    """
    try:
        study = load_study(name, definitions)
    except StudyError:
        return None
    records, _ = Store(root, name).records()
    return StudyResults(study, expand(study), records, Path(root) / name)


def relative(path: Path) -> str:
    """A path as the reader of ``results/README.md`` sees it: relative to the repository."""
    try:
        return str(Path(path).resolve().relative_to(prov.REPOSITORY))
    except ValueError:
        return str(path)
