"""Every number the README and docs quote comes from a committed result.

``docs/claims.toml`` lists each quoted number: the document, the text around
it (as it reads there, line breaks aside), the number as quoted, and where it
comes from -- a row and column of a results table (CSV or Markdown), a JSON
path (in a file, or in a study's case record chosen by its "name"), or a line
of a log or of a test that asserts the number -- with the expression and the
format that turn the source into the quoted text.  A regeneration that changes a number makes
its claim fail here until the text follows; a claim whose text was edited
away fails too, so the table cannot go stale silently.  Pure file reading:
no solver runs.
"""
from __future__ import annotations

import csv
import json
import math
import re
import sys
import tomllib
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
CLAIMS = tomllib.loads((ROOT / "docs" / "claims.toml").read_text())["claim"]


def _words(text: str) -> str:
    """Whitespace collapsed: a quoted text may wrap across lines of the Markdown source."""
    return " ".join(text.split())


def _markdown_tables(text: str) -> list[list[dict]]:
    """Every pipe table of a Markdown file, each as a list of {header: cell}."""
    tables, rows, header = [], [], None
    for line in text.splitlines() + [""]:
        if line.startswith("|"):
            cells = [c.strip().replace("\\|", "|") for c in re.split(r"(?<!\\)\|", line.strip())[1:-1]]
            if header is None:
                header = cells
            elif not set("".join(cells)) <= set("-: "):
                rows.append(dict(zip(header, cells)))
        elif header is not None:
            tables.append(rows)
            rows, header = [], None
    return tables


def _rows(spec: dict) -> list[dict]:
    path = ROOT / spec["file"]
    if path.suffix == ".csv":
        with path.open(newline="") as f:
            return list(csv.DictReader(f))
    return _markdown_tables(path.read_text())[spec.get("table", 0)]


def _matches(row: dict, selector: dict) -> bool:
    for key, wanted in selector.items():
        allowed = wanted if isinstance(wanted, list) else [wanted]
        if row.get(key, "").strip() not in [str(a) for a in allowed]:
            return False
    return True


def _number(cell: str, item: int | None) -> float:
    if item is not None:                      # "3.8, 3.3": a pair in one cell
        cell = cell.split(",")[item]
    return float(cell)


def _record(study: str, name: str) -> dict:
    """The one case record of `study` whose "name" is `name` (case ids change with the scene, names do not)."""
    records = [json.loads(f.read_text()) for f in sorted((ROOT / "results" / study / "cases").glob("*.json"))]
    found = [r for r in records if r.get("name") == name]
    assert len(found) == 1, f"results/{study}/cases/: {len(found)} records named {name!r}, not one"
    return found[0]


def value(spec: dict) -> float | list:
    """The number a source selector names (a JSON list stays a list, for `argmin` and indexing)."""
    if "record" in spec or "path" in spec:    # JSON: a case record by its name, or a file
        data = (_record(spec["study"], spec["record"]) if "record" in spec
                else json.loads((ROOT / spec["file"]).read_text()))
        for key in spec["path"].split("."):
            data = data[int(key)] if isinstance(data, list) else data[key]
        return data if isinstance(data, list) else float(data)
    path = ROOT / spec["file"]
    if "pattern" in spec:                     # a log or a test: the first line holding `line`, a regex group
        line = next((l for l in path.read_text().splitlines() if spec["line"] in l), None)
        assert line is not None, f"{spec['file']} has no line with {spec['line']!r}"
        found = re.search(spec["pattern"], line)
        assert found, f"{spec['file']}: {line.strip()!r} does not match {spec['pattern']!r}"
        return float(found.group(1))
    rows = [r for r in _rows(spec) if _matches(r, spec.get("row", {}))]
    numbers = [_number(r[spec["column"]], spec.get("item")) for r in rows]
    reduce = spec.get("reduce", "one")
    if reduce == "one":
        assert len(numbers) == 1, f"{spec}: {len(numbers)} rows match, not one"
        return numbers[0]
    assert numbers, f"{spec}: no row matches"
    return {"min": min, "max": max}[reduce](numbers)


def _argmin(numbers: list) -> int:
    """The index of the smallest number (the first, on a tie): `t[argmin(J)]` is when J is smallest."""
    return min(range(len(numbers)), key=numbers.__getitem__)


def quoted(claim: dict) -> str:
    names = {name: value(spec) for name, spec in claim["source"].items()}
    number = eval(claim.get("value", next(iter(names))),  # noqa: S307 (our own table, not input)
                  {"__builtins__": {}, "abs": abs, "min": min, "max": max, "round": round, "math": math,
                   "argmin": _argmin}, names)
    numbers = number if isinstance(number, tuple) else (number,)
    return claim.get("format", "{:g}").format(*numbers)


@pytest.mark.parametrize("claim", CLAIMS, ids=[f"{c['doc']}: {c['quoted']}" for c in CLAIMS])
def test_claim_is_in_its_document_and_follows_from_its_source(claim):
    document = _words((ROOT / claim["doc"]).read_text())
    assert _words(claim["text"]) in document, f"{claim['doc']} no longer says {claim['text']!r}"
    assert claim["quoted"] in claim["text"]
    assert quoted(claim) == claim["quoted"], (
        f"{claim['doc']} quotes {claim['quoted']!r} ({claim['text']!r}) but its source gives {quoted(claim)!r}")


def test_markdown_tables_are_read_by_header():
    tables = _markdown_tables("x\n\n| a | b \\| c |\n|---|---|\n| 1 | 2 |\n\ny\n")
    assert tables == [[{"a": "1", "b | c": "2"}]]


def test_a_record_is_found_by_its_name_and_its_lists_indexed(tmp_path, monkeypatch):
    cases = tmp_path / "results" / "s" / "cases"
    cases.mkdir(parents=True)
    (cases / "0123.json").write_text(json.dumps({"name": "a/b=1", "result": {"J": [1.0, 0.5, 0.7], "t": [0, 0.1, 0.2]}}))
    (cases / "4567.json").write_text(json.dumps({"name": "a/b=2", "result": {"J": [1.0, 0.9, 0.2], "t": [0, 0.1, 0.2]}}))
    monkeypatch.setattr(sys.modules[__name__], "ROOT", tmp_path)
    claim = {"value": "(min(J), t[argmin(J)])", "format": "{:.1f} at {:.1f} s",
             "source": {"J": {"study": "s", "record": "a/b=1", "path": "result.J"},
                        "t": {"study": "s", "record": "a/b=1", "path": "result.t"}}}
    assert quoted(claim) == "0.5 at 0.1 s"
    with pytest.raises(AssertionError, match="0 records"):
        value({"study": "s", "record": "a/b=3", "path": "result.J"})


def test_a_changed_source_number_fails_its_claim(tmp_path, monkeypatch):
    """The check can fail: a regenerated table with another number no longer gives the quoted text."""
    (tmp_path / "t.csv").write_text("model,err\nA,0.25\nB,0.31\n")
    monkeypatch.setattr(sys.modules[__name__], "ROOT", tmp_path)
    claim = {"quoted": "0.25", "format": "{:.2f}", "source": {"e": {"file": "t.csv", "row": {"model": "A"},
                                                                    "column": "err"}}}
    assert quoted(claim) == "0.25"
    (tmp_path / "t.csv").write_text("model,err\nA,0.27\nB,0.31\n")
    assert quoted(claim) != "0.25"
