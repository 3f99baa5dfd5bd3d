"""Result files: written whole or not at all, strict JSON, the user's permissions.

One writer for every result file of the project (both solvers' outputs, the
study records, the reports' tables).  The text goes to a temporary file in
the target's folder, is fsynced, and replaces the target with ``os.replace``
(atomic on POSIX); then the folder is fsynced, so the rename itself survives
a crash.  A process killed at any moment leaves the old file or the new one,
never a torn one; what it can leave is a hidden ``.NAME.*.tmp`` file.

The file gets the mode an ordinary ``open()`` would give it (0666 less the
umask), not the 0600 of a temporary file.  JSON is strict: a NaN or an
infinity is never written as a number (:func:`finite`).
"""
from __future__ import annotations

import csv
import io
import json
import math
import os
import tempfile
from pathlib import Path


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def write_text_atomic(path, text: str) -> Path:
    """Replace ``path`` by ``text`` so that a reader sees the old file or the new one, whole."""
    return write_bytes_atomic(path, text.encode("utf-8"))


def write_bytes_atomic(path, data: bytes) -> Path:
    """Replace ``path`` by ``data`` so that a reader sees the old file or the new one, whole."""
    path = Path(path)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as handle:
            handle.write(data)
            handle.flush()
            os.fchmod(handle.fileno(), 0o666 & ~_umask())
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
    return path


def finite(value, nonfinite: list | None = None):
    """``value`` as plain JSON types, every NaN or infinity replaced by ``None``.

    numpy arrays and scalars become lists and numbers; each replaced value is
    appended to ``nonfinite`` (if given), so a caller can say why a field is null.
    """
    if hasattr(value, "tolist") and not isinstance(value, (str, bytes)):
        value = value.tolist()
    if isinstance(value, dict):
        return {str(k): finite(v, nonfinite) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [finite(v, nonfinite) for v in value]
    if isinstance(value, float) and not math.isfinite(value):
        if nonfinite is not None:
            nonfinite.append(value)
        return None
    if value is None or isinstance(value, (bool, int, float, str)):
        return value
    raise TypeError(f"a {type(value).__name__} is not JSON")


def json_text(value, indent: int | None = 1, sort_keys: bool = True) -> str:
    """Strict JSON text (raises ValueError on NaN or infinity: call :func:`finite` first)."""
    return json.dumps(value, indent=indent, sort_keys=sort_keys, allow_nan=False)


def write_json_atomic(path, value, sort_keys: bool = True) -> Path:
    # Serialise first: a value that cannot be written must not touch the file.
    return write_text_atomic(path, json_text(value, sort_keys=sort_keys) + "\n")


def csv_text(header, rows) -> str:
    text = io.StringIO()
    writer = csv.writer(text, lineterminator="\n")
    writer.writerow(header)
    writer.writerows(rows)
    return text.getvalue()


def write_csv_atomic(path, header, rows) -> Path:
    return write_text_atomic(path, csv_text(header, rows))
