"""The result store: ``results/<study>/cases/<case id>.json``, one record per case.

Records are written atomically: the text goes to a temporary file in the
same folder, is fsynced, and replaces the record with ``os.replace`` (atomic
on POSIX), and the folder is fsynced so the rename itself survives a crash.
A process killed at any moment therefore leaves either the old record or the
new one, never a torn file; what it can leave is a hidden ``.*.tmp`` file,
which the next run deletes.  Only one process (the sweep's master) writes.
"""
from __future__ import annotations

import json
import os
import tempfile
from pathlib import Path

from studies.runner.definition import StudyError

RECORD_FORMAT = 1


def write_text_atomic(path: Path, text: str) -> None:
    """Replace ``path`` by ``text`` so that a reader sees the old file or the new one, whole."""
    path = Path(path)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as handle:
            handle.write(text)
            handle.flush()
            os.fsync(handle.fileno())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    dir_fd = os.open(path.parent, os.O_RDONLY)
    try:
        os.fsync(dir_fd)
    finally:
        os.close(dir_fd)


def write_json_atomic(path: Path, value) -> None:
    # Serialise first: a value that cannot be written must not touch the file.
    write_text_atomic(path, json.dumps(value, indent=1, sort_keys=True, allow_nan=False) + "\n")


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


class Store:
    """The records of one study; ``records()`` reads, ``write()`` adds or replaces one."""

    def __init__(self, root: Path, study: str):
        self.study_dir = Path(root) / study
        self.cases_dir = self.study_dir / "cases"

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
        """``(records by case id, warnings)``; an unreadable record is a warning, and is redone."""
        records, warnings = {}, []
        if not self.cases_dir.is_dir():
            return records, warnings
        for path in sorted(self.cases_dir.glob("*.json")):
            try:
                record = json.loads(path.read_text())
            except (OSError, UnicodeDecodeError, json.JSONDecodeError) as err:
                warnings.append(f"{path}: unreadable ({err.__class__.__name__}); the case will be redone")
                continue
            if not isinstance(record, dict) or record.get("case_id") != path.stem:
                warnings.append(f"{path}: not a record of case {path.stem}; ignored")
                continue
            records[path.stem] = record
        return records, warnings

    def write(self, record: dict) -> None:
        write_json_atomic(self.path(record["case_id"]), record)

    def remove(self, case_id: str) -> None:
        self.path(case_id).unlink(missing_ok=True)
