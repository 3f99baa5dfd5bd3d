"""Result files of the solid: the output folder, strict JSON, the time-series CSV's writer, provenance.

Every file goes through :mod:`scene.files` (written whole or not at all, the
user's umask).  JSON is strict: a NaN or an infinity is not JSON, so it is
written as ``null`` and the result's ``nonfinite`` field names the top-level
fields that held one (:func:`strict`).  The fields for viewing are
:mod:`.fields`.
"""
from __future__ import annotations

import os
import sys
from pathlib import Path

from scene import SceneError
from scene import provenance as _provenance
from scene.files import finite, write_json_atomic

NONFINITE_WHY = "NaN or infinity is not JSON: written as null"


def on_rank0(comm, function, *args):
    """``function(*args)`` on rank 0, its value on every rank; its SceneError raised on every rank.

    A check made by rank 0 alone must not leave the other ranks waiting in the
    next collective call when it refuses the run."""
    outcome = None
    if comm.rank == 0:
        try:
            outcome = ("value", function(*args))
        except SceneError as err:
            outcome = ("error", (err.key, err.message))
    kind, value = comm.bcast(outcome, root=0)
    if kind == "error":
        raise SceneError(*value)
    return value


def check_output_directory(directory: str) -> Path | None:
    """The scene's output folder, created and checked before any work is done."""
    if not directory:
        return None
    path = Path(directory)
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise SceneError("output.directory", f"cannot create {path}: {err.strerror}") from None
    if not os.access(path, os.W_OK | os.X_OK):
        raise SceneError("output.directory", f"{path} is not writable")
    return path


def strict(result: dict) -> dict:
    """``result`` as strict JSON values; fields that held a NaN or infinity are listed in ``nonfinite``."""
    out, fields = {}, []
    for key, value in result.items():
        replaced: list = []
        out[key] = finite(value, replaced)
        if replaced:
            fields.append(key)
    if fields:
        out["nonfinite"] = {"fields": fields, "why": NONFINITE_WHY}
    return out


def write_json(path, data: dict) -> None:
    write_json_atomic(path, strict(data), sort_keys=False)


def provenance(comm) -> dict:
    """Command, date, git state, machine (with the MPI ranks) and library versions (incl. dolfinx, PETSc).

    The git state is asked on rank 0 only (one subprocess per run, not per rank)."""
    git = comm.bcast(_provenance.git_state() if comm.rank == 0 else None)
    return {"command": " ".join([Path(sys.argv[0]).name, *sys.argv[1:]]), "date": _provenance.now(),
            "git": git, "machine": {**_provenance.machine(), "mpi_ranks": comm.size},
            "versions": _provenance.library_versions()}
