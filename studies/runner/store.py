"""The result store: ``results/<study>/cases/<case id>.json``, one record per case.

Records are written atomically (:func:`scene.files.write_json_atomic`: a
temporary file, fsync, rename, fsync of the folder), so a process killed at
any moment leaves the old record or the new one, never a torn file; what it
can leave is a hidden ``.*.tmp`` file, which the next run deletes.  Only one
process (the sweep's master) writes.

A record is checked against its schema when it is read (:func:`problem`):
its status from the known set, its code fingerprint, and for a converged
case a result whose numbers are finite and whose tip displacement is three
numbers.  An invalid record is reported in one line and its case is redone;
it is never trusted, and never a traceback.
"""
from __future__ import annotations

import json
import math
import os
from pathlib import Path

from scene.files import write_json_atomic
from studies.runner.definition import StudyError

RECORD_FORMAT = 2
STATUSES = ("converged", "not-converged", "failed", "crashed", "timeout")
RETRIED = ("crashed", "timeout")   # outcomes of the machine, not of the inputs


def check_writable(folder: Path) -> None:
    """Fail (one line) if ``folder`` could not be created or written, without creating it."""
    folder = Path(folder)
    probe = folder
    while not probe.exists():
        if probe.parent == probe:
            break
        probe = probe.parent
    if not probe.is_dir():
        raise StudyError(f"cannot write results to {folder}: {probe} is not a folder")
    if not os.access(probe, os.W_OK | os.X_OK) or (folder.exists() and not os.access(folder, os.R_OK)):
        raise StudyError(f"cannot write results to {folder}: {probe} is not writable")


def _is_number(value) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def _nonfinite(value, path="result"):
    """The dotted path of the first NaN or infinity in ``value`` (json.loads accepts them), or None."""
    if isinstance(value, float) and not math.isfinite(value):
        return path
    items = value.items() if isinstance(value, dict) else enumerate(value) if isinstance(value, list) else ()
    for key, item in items:
        found = _nonfinite(item, f"{path}.{key}")
        if found:
            return found
    return None


def problem(record, case_id: str) -> str:
    """Why ``record`` is not a usable record of ``case_id`` ('' if it is)."""
    if not isinstance(record, dict):
        return f"not a JSON object but a {type(record).__name__}"
    if record.get("case_id") != case_id:
        return f"its case_id is {record.get('case_id')!r}, not the file's name"
    if record.get("format") != RECORD_FORMAT:
        return f"record format {record.get('format')!r}, this runner writes {RECORD_FORMAT}"
    status = record.get("status")
    if status not in STATUSES:
        return f"status {status!r} is not one of {', '.join(STATUSES)}"
    for key, kind in (("reason", str), ("name", str), ("solver", str), ("scene", dict), ("provenance", dict)):
        if not isinstance(record.get(key), kind):
            return f"{key} is not a {kind.__name__}"
    code = record.get("code")
    if not (isinstance(code, dict) and isinstance(code.get("files"), dict) and code["files"]):
        return "it has no fingerprint of the code that produced it"
    result = record.get("result")
    if status != "converged":
        return "" if result is None or isinstance(result, dict) else "result is neither null nor an object"
    if not isinstance(result, dict) or result.get("converged") is not True:
        return "status converged without a result that says converged: true"
    bad = _nonfinite(result)
    if bad:
        return f"{bad} is not a finite number"
    tip = result.get("tip_displacement")
    if not (isinstance(tip, list) and len(tip) == 3 and all(_is_number(x) for x in tip)):
        return "result.tip_displacement is not three numbers"
    wall = record["provenance"].get("wall_time_s")
    if wall is not None and not (_is_number(wall) and wall >= 0):
        return "provenance.wall_time_s is not a non-negative number"
    return ""


class Store:
    """The records of one study; ``records()`` reads, ``write()`` adds or replaces one."""

    def __init__(self, root: Path, study: str):
        self.study_dir = Path(root) / study
        self.cases_dir = self.study_dir / "cases"
        # an unfinished long case's checkpoint (not committed: .gitignore), until it finishes
        self.checkpoints_dir = self.study_dir / "checkpoints"
        self.invalid: list[str] = []     # case ids of the files the last records() refused

    def path(self, case_id: str) -> Path:
        return self.cases_dir / f"{case_id}.json"

    def check(self) -> None:
        check_writable(self.cases_dir)

    def prepare(self) -> None:
        """Create the folder and delete temporaries left by a killed run."""
        try:
            self.cases_dir.mkdir(parents=True, exist_ok=True)
        except OSError as err:
            raise StudyError(f"cannot write results to {self.cases_dir}: {err.strerror}") from None
        for tmp in self.cases_dir.glob(".*.tmp"):
            tmp.unlink(missing_ok=True)

    def records(self) -> tuple[dict[str, dict], list[str]]:
        """``(valid records by case id, warnings)``; an invalid record is a warning, and is redone."""
        records, warnings = {}, []
        self.invalid = []
        if not self.cases_dir.is_dir():
            return records, warnings
        for path in sorted(self.cases_dir.glob("*.json")):
            try:
                record = json.loads(path.read_text())
            except (OSError, UnicodeDecodeError, json.JSONDecodeError) as err:
                warnings.append(f"{path}: unreadable ({err.__class__.__name__}); the case will be redone")
                self.invalid.append(path.stem)
                continue
            why = problem(record, path.stem)
            if why:
                warnings.append(f"{path}: invalid record ({why}); the case will be redone")
                self.invalid.append(path.stem)
                continue
            records[path.stem] = record
        return records, warnings

    def write(self, record: dict) -> None:
        write_json_atomic(self.path(record["case_id"]), record)

    def remove(self, case_id: str) -> None:
        self.path(case_id).unlink(missing_ok=True)
        self.drop_checkpoint(case_id)

    def checkpoint_folder(self, case_id: str) -> Path:
        """Where the case's solver keeps its checkpoint while it is unfinished."""
        return self.checkpoints_dir / case_id

    def checkpoint(self, case_id: str) -> Path | None:
        """The case's checkpoint file, if an interrupted or timed-out run left one."""
        return next(iter(sorted(self.checkpoint_folder(case_id).glob("*.checkpoint.npz"))), None)

    def drop_checkpoint(self, case_id: str) -> None:
        """Remove the case's checkpoint folder (the case finished, or left the study)."""
        folder = self.checkpoint_folder(case_id)
        if folder.is_dir():
            for path in folder.iterdir():
                path.unlink(missing_ok=True)
            folder.rmdir()
