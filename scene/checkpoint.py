"""Checkpoints of a long run: everything needed to continue it, in one file, written whole.

A checkpoint is ``DIRECTORY/NAME.SOLVER.checkpoint.npz`` (NAME = ``scene.name``,
SOLVER ``ancf`` or ``reference``): a NumPy archive (no pickles) whose arrays are
the solver's state -- positions, velocities, accelerations or stage values,
pressures, the time series so far -- and whose member ``header.json`` holds the
scalars and what the checkpoint belongs to:

* ``format``: :data:`FORMAT`;
* ``solver``, ``scene``: the solver and a hash of the resolved scene without
  the keys that cannot change a trajectory (``output.*``,
  ``analysis.checkpoint_every``: :func:`scene_hash`);
* ``code``: a hash of the solver package's code (:func:`scene.code.tree_hash`:
  its syntax, not its docstrings);
* ``ranks`` for the solid (its state is per MPI rank: a run resumes with the
  same number of processes);
* ``time``, ``wall_time_s`` (the run's wall time so far), ``written``.

:func:`read` refuses, in one line (:class:`CheckpointError`, exit 2), a
missing or unreadable file and a checkpoint of another scene, solver, code or
rank count.  :class:`Checkpoints` decides when to write: every
``analysis.checkpoint_every`` seconds of wall time (0: never) and when the run
is interrupted; the file is written to a temporary one and renamed over the
last (:func:`scene.files.write_bytes_atomic`), so a write killed half-way
leaves the previous checkpoint whole.
"""
from __future__ import annotations

import copy
import hashlib
import io
import json
import time
import zipfile
from pathlib import Path

import numpy as np

from scene import interruption
from scene.definition import SceneError
from scene.files import write_bytes_atomic

FORMAT = 1
HEADER = "header.json"
# keys of the resolved scene that cannot change what a run computes
NOT_IDENTITY = (("output", None), ("analysis", "checkpoint_every"))


class CheckpointError(SceneError):
    """A checkpoint that cannot continue this run (one line, exit status 2)."""

    def __init__(self, message: str):
        super().__init__("--resume", message)


def checkpoint_path(directory, scene: dict, solver: str) -> Path:
    return Path(directory) / f"{scene['scene']['name']}.{solver}.checkpoint.npz"


def scene_hash(scene: dict) -> str:
    """sha256[:16] of the resolved scene without :data:`NOT_IDENTITY`."""
    view = copy.deepcopy(scene)
    for table, key in NOT_IDENTITY:
        if key is None:
            view.pop(table, None)
        else:
            view.get(table, {}).pop(key, None)
    return hashlib.sha256(json.dumps(view, sort_keys=True).encode()).hexdigest()[:16]


def _split(state: dict, prefix: str = "") -> tuple[dict, dict]:
    """(arrays by "a/b" path, everything else as JSON values by the same paths)."""
    arrays, values = {}, {}
    for key, value in state.items():
        path = f"{prefix}{key}"
        if isinstance(value, np.ndarray):
            arrays[path] = value
        elif isinstance(value, dict):
            a, v = _split(value, f"{path}/")
            arrays.update(a)
            values.update(v)
            values.setdefault(f"{path}/", {})          # keeps an empty table
        else:
            values[path] = value.item() if isinstance(value, np.generic) else value
    return arrays, values


def _join(arrays: dict, values: dict) -> dict:
    state: dict = {}
    for path, value in [*values.items(), *arrays.items()]:
        *tables, key = path.split("/")
        node = state
        for table in tables:
            node = node.setdefault(table, {})
        if key:
            node[key] = value
    return state


def encode(state: dict, header: dict) -> bytes:
    """The archive of ``state`` (nested dicts of arrays and JSON values) with ``header``."""
    arrays, values = _split(state)
    buffer = io.BytesIO()
    np.savez(buffer, **{f"a{n}": array for n, array in enumerate(arrays.values())})
    names = {f"a{n}": path for n, path in enumerate(arrays)}
    text = json.dumps({**header, "arrays": names, "values": values}, allow_nan=True)
    with zipfile.ZipFile(buffer, "a") as archive:
        archive.writestr(HEADER, text)
    return buffer.getvalue()


def decode(data: bytes) -> tuple[dict, dict]:
    """(state, header) of an archive written by :func:`encode`."""
    buffer = io.BytesIO(data)
    with zipfile.ZipFile(buffer) as archive:
        header = json.loads(archive.read(HEADER))
    buffer.seek(0)
    with np.load(buffer, allow_pickle=False) as archive:
        arrays = {header["arrays"][member]: archive[member] for member in header["arrays"]}
    values = header.pop("values")
    header.pop("arrays")
    return _join(arrays, values), header


def read(path, identity: dict) -> tuple[dict, dict]:
    """(state, header) of the checkpoint at ``path``; CheckpointError unless its header
    matches ``identity`` (solver, scene, code, ranks) in every key."""
    path = Path(path)
    try:
        state, header = decode(path.read_bytes())
    except FileNotFoundError:
        raise CheckpointError(f"no checkpoint {path.name} in {path.parent}") from None
    except (OSError, ValueError, KeyError, zipfile.BadZipFile) as err:
        raise CheckpointError(f"{path} is not a readable checkpoint ({type(err).__name__})") from None
    if header.get("format") != FORMAT:
        raise CheckpointError(f"{path.name} has checkpoint format {header.get('format')!r}, this code reads {FORMAT}")
    what = {"solver": "solver", "scene": "scene", "code": "code version", "ranks": "number of MPI processes"}
    for key, value in identity.items():
        if header.get(key) != value:
            raise CheckpointError(f"{path.name} is of another {what.get(key, key)} "
                                  f"({key} {header.get(key)!r}, this run {value!r}): start the run afresh")
    return state, header


class Checkpoints:
    """When and where a run writes its checkpoint (module docstring).

    ``every_s`` seconds of wall time between writes (0: only when interrupted);
    ``identity`` goes into every header; ``elapsed_before_s`` is the wall time of the
    runs this one resumes.  ``writes``, ``write_s`` (the wall time of gathering the state,
    encoding and writing it, summed) and ``bytes`` (of the last) say what it cost."""

    def __init__(self, path, every_s: float, identity: dict, elapsed_before_s: float = 0.0):
        self.path, self.every_s, self.identity = Path(path), float(every_s), dict(identity)
        self.started = self.last = time.monotonic()
        self.elapsed_before_s = float(elapsed_before_s)
        self.writes, self.write_s, self.bytes, self.removed = 0, 0.0, 0, False

    def due(self) -> bool:
        return self.every_s > 0 and time.monotonic() - self.last >= self.every_s

    def write(self, state: dict, t: float) -> Path:
        clock = time.monotonic()
        header = {"format": FORMAT, **self.identity, "time": float(t),
                  "wall_time_s": self.elapsed_before_s + clock - self.started,
                  "written": time.strftime("%Y-%m-%dT%H:%M:%S%z")}
        data = encode(state, header)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        write_bytes_atomic(self.path, data)
        self.last = time.monotonic()
        self.writes += 1
        self.bytes = len(data)
        return self.path

    def summary(self) -> dict:
        return {"file": str(self.path), "writes": self.writes, "write_s": self.write_s, "bytes": self.bytes,
                "removed": self.removed}


class LongRun:
    """What a solver's loop asks after each accepted step: stop here? write a checkpoint?

    ``checkpoints``: a :class:`Checkpoints` or None (no file is written);
    ``resume``: the state of the checkpoint this run continues from, or None;
    ``agree(flags)``: the flags as every process sees them (the solid's MPI ranks
    stop and write together; identity for one process).  The integrators take it
    as ``long_run`` and call :meth:`after_step` with a function that builds their
    state (only called when a checkpoint is written; it may return None on the
    MPI ranks that do not write)."""

    def __init__(self, checkpoints: Checkpoints | None = None, resume: dict | None = None,
                 resumed_from: dict | None = None, agree=None):
        self.checkpoints, self.resume, self.resumed_from = checkpoints, resume, resumed_from
        self.agree = agree or (lambda flags: flags)
        self.stopped_by: int | None = None

    def after_step(self, t: float, state) -> bool:
        """True when the run must stop now (a signal, :mod:`scene.interruption`); the
        checkpoint is written first when one is due or the run stops."""
        signum = interruption.requested() or 0
        due = self.checkpoints is not None and self.checkpoints.due()
        signum, due = self.agree((signum, due))
        if self.checkpoints is not None and (signum or due):
            clock = time.monotonic()
            built = state()
            if built is not None:
                self.checkpoints.write(built, t)
            # every process counts the next interval from here, written or not (the ranks that only
            # send their part would otherwise find a checkpoint due at every step)
            self.checkpoints.last = time.monotonic()
            self.checkpoints.write_s += self.checkpoints.last - clock        # the state's gathering too
        if signum:
            self.stopped_by = int(signum)
        return bool(signum)

    def finished(self) -> None:
        """The run ended (converged or not) without a stop: nothing is left to resume, so
        its checkpoint goes (``checkpoints.removed`` in the result)."""
        if self.checkpoints is not None and self.stopped_by is None and self.checkpoints.path.exists():
            self.checkpoints.path.unlink()
            self.checkpoints.removed = True

    def elapsed_before_s(self) -> float:
        return self.checkpoints.elapsed_before_s if self.checkpoints is not None else \
            float((self.resumed_from or {}).get("wall_time_s", 0.0))

    def summary(self) -> dict:
        """What a result says of this: the checkpoints written, where it resumed from."""
        out = {}
        if self.checkpoints is not None:
            out["checkpoints"] = self.checkpoints.summary()
        if self.resumed_from is not None:
            out["resumed_from"] = self.resumed_from
        return out


def long_run(scene: dict, solver: str, package, checkpoint_dir=None, resume: bool = False,
             ranks: int | None = None, agree=None) -> LongRun:
    """A run's :class:`LongRun`: where its checkpoint goes and, with ``resume``, the state it
    continues from (CheckpointError unless the checkpoint is of this scene and code).

    Only a dynamic run checkpoints, into ``checkpoint_dir`` or else ``output.directory``
    (none without either); ``solver`` names the file (``ancf``, ``reference``) and the
    identity, with ``package`` the folder whose code it hashes and ``ranks`` the number of
    MPI processes (the solid's state is per rank)."""
    folder = checkpoint_dir if checkpoint_dir is not None else scene["output"]["directory"]
    if scene["analysis"]["type"] != "dynamic" or not folder:
        if resume:
            raise SceneError("--resume", "only a dynamic run with a checkpoint folder can resume")
        return LongRun(agree=agree)
    from scene.code import tree_hash                  # noqa: PLC0415
    identity = {"solver": solver, "scene": scene_hash(scene), "code": tree_hash(package)}
    if ranks is not None:
        identity["ranks"] = ranks
    path = checkpoint_path(folder, scene, solver)
    state = header = None
    if resume:
        state, header = read(path, identity)
    checkpoints = Checkpoints(path, scene["analysis"]["checkpoint_every"], identity,
                              elapsed_before_s=header["wall_time_s"] if header else 0.0)
    resumed_from = None if header is None else {key: header[key] for key in ("time", "written", "wall_time_s")}
    if resumed_from is not None:
        resumed_from["file"] = str(path)
    return LongRun(checkpoints, state, resumed_from, agree)
