"""Study declarations: read and check ``studies/definitions/NAME.toml``.

A study file says which solver runs which scene, with which fixed overrides,
over which sweep axes, and what to tabulate (the format is written down in
docs/studies.md).  This module only turns the file into checked, immutable
values (:class:`Study`, :class:`Sweep`, :class:`Axis`); expanding them into
cases is :mod:`studies.runner.plan`.  Every problem is a :class:`StudyError` whose
text is one line naming the file, the key and what is allowed.
"""
from __future__ import annotations

import math
import re
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

DEFINITIONS = Path(__file__).resolve().parents[1] / "definitions"
SCENES = Path(__file__).resolve().parents[1] / "scenes"

STUDY_KEYS = ("description", "alias", "solver", "scene", "set", "outputs", "report", "sweep")
SWEEP_KEYS = ("name", "like", "description", "solver", "scene", "set", "axes", "exclude", "when",
              "mpi_processes", "mpirun", "timeout_s")
#: what a ``like = "other"`` sweep takes from the earlier sweep it names (its own keys win;
#: ``set`` and ``axes`` are merged key by key, an axis of its own replacing the one of that name)
LIKE_KEYS = ("solver", "scene", "set", "axes", "exclude", "when", "mpi_processes", "mpirun", "timeout_s")
WHEN_KEYS = ("match", "set")
DEFAULT_MPIRUN = ("mpirun", "-n", "{n}")
_IDENTIFIER = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")
_NAME = re.compile(r"^[A-Za-z0-9_][A-Za-z0-9_.-]*$")


class StudyError(ValueError):
    """Bad input to the study runner; ``str(err)`` is one line."""


@dataclass(frozen=True)
class Axis:
    """One sweep axis: labelled values, each a bundle of ``(dotted key, value)`` overrides."""
    name: str
    values: tuple[tuple[str, tuple[tuple[str, Any], ...]], ...]

    @property
    def labels(self) -> tuple[str, ...]:
        return tuple(label for label, _ in self.values)


@dataclass(frozen=True)
class Sweep:
    """One ``[[sweep]]`` block: the cartesian product of its axes, minus exclusions."""
    name: str
    description: str
    solver: str
    scene: Path
    overrides: tuple[tuple[str, Any], ...]          # the study's `set`, then the sweep's
    axes: tuple[Axis, ...]
    exclude: tuple[dict[str, frozenset[str]], ...]  # axis -> labels; a case matching all is dropped
    when: tuple[tuple[dict[str, frozenset[str]], tuple[tuple[str, Any], ...]], ...]
    launch: dict                                    # how to run, not what: not part of the case id


@dataclass(frozen=True)
class Study:
    name: str
    path: Path
    description: str
    sweeps: tuple[Sweep, ...]
    outputs: tuple[str, ...]   # result keys of the generic table (dotted, list items by index)
    report: str | None         # "module:function" called with the finished results


def value_label(value) -> str:
    """The label of an axis value that has none: short, and distinct for distinct values."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        short = format(value, "g")
        return short if math.isfinite(value) and float(short) == value else repr(value)
    if isinstance(value, (list, tuple)):
        return "x".join(value_label(v) for v in value)
    return str(value)


def flatten(table: dict, prefix: str = "") -> list[tuple[str, Any]]:
    """``{"beam": {"layers": 3}}`` and ``{"beam.layers": 3}`` both give ``[("beam.layers", 3)]``."""
    items = []
    for key, value in table.items():
        dotted = f"{prefix}.{key}" if prefix else key
        items += flatten(value, dotted) if isinstance(value, dict) else [(dotted, value)]
    return items


# --------------------------------------------------------------------------
# Checking pieces of a file; `where` names the place in one-line messages.

def _check_keys(table: dict, allowed: tuple, where: str) -> None:
    unknown = sorted(set(table) - set(allowed))
    if unknown:
        raise StudyError(f"{where}: unknown key {unknown[0]!r}; allowed: {', '.join(allowed)}")


_KINDS = {str: "a string", int: "an integer", (int, float): "a number", list: "an array",
          dict: "a table"}


def _typed(table: dict, key: str, kind, where: str, default=None):
    value = table.get(key, default)
    if value is not None and (not isinstance(value, kind) or isinstance(value, bool)):
        raise StudyError(f"{where}: {key} must be {_KINDS[kind]} (got {value!r})")
    return value


def _overrides(table, where: str) -> tuple[tuple[str, Any], ...]:
    if table is None:
        return ()
    if not isinstance(table, dict):
        raise StudyError(f"{where}: must be a table of dotted scene keys, e.g. {{\"beam.layers\" = 3}}")
    return tuple(flatten(table))


def _axis(name: str, spec, where: str) -> Axis:
    if not _IDENTIFIER.match(name) or name == "sweep":
        raise StudyError(f"{where}: axis name {name!r} must be an identifier other than 'sweep'")
    where = f"{where}.{name}"
    if isinstance(spec, list) and spec and all(isinstance(v, dict) for v in spec):
        values = []
        for n, bundle in enumerate(spec):
            label = bundle.get("label")
            if not isinstance(label, str) or not label:
                raise StudyError(f"{where}[{n}]: a bundled value needs a label = \"...\"")
            keys = tuple(flatten({k: v for k, v in bundle.items() if k != "label"}))
            if not keys:
                raise StudyError(f"{where}[{n}]: label {label!r} sets no scene key")
            values.append((label, keys))
    elif isinstance(spec, dict) and spec:
        columns = {k: v for k, v in flatten(spec) if k != "label"}
        lengths = {len(v) for v in columns.values() if isinstance(v, list)}
        if not columns or len(lengths) != 1 or not all(isinstance(v, list) for v in columns.values()):
            raise StudyError(f"{where}: every key needs a list of values, all of one length "
                             f"(e.g. {name} = {{\"beam.layers\" = [1, 2, 3]}})")
        size = lengths.pop()
        labels = spec.get("label") or [value_label(v) for v in next(iter(columns.values()))]
        if not (isinstance(labels, list) and len(labels) == size and all(isinstance(x, str) for x in labels)):
            raise StudyError(f"{where}: label must be a list of {size} strings")
        values = [(labels[i], tuple((k, v[i]) for k, v in columns.items())) for i in range(size)]
    else:
        raise StudyError(f"{where}: an axis is a table of value lists ({{\"beam.layers\" = [1, 2]}}) "
                         "or a list of labelled bundles ([{label = \"NH\", \"material.mu10\" = 1e6}])")
    labels = [label for label, _ in values]
    for label in labels:
        if labels.count(label) > 1 or "/" in label or "=" in label:
            raise StudyError(f"{where}: label {label!r} must be unique and hold no '/' or '='")
    return Axis(name, tuple(values))


def _matcher(table, axes: tuple[Axis, ...], where: str) -> dict[str, frozenset[str]]:
    """``{axis = label or [labels]}``, checked against the axes (a typo must not match nothing)."""
    if not isinstance(table, dict) or not table:
        raise StudyError(f"{where}: must be a table {{axis = label or [labels]}}")
    by_name = {axis.name: axis for axis in axes}
    matcher = {}
    for name, wanted in table.items():
        if name not in by_name:
            raise StudyError(f"{where}: unknown axis {name!r}; allowed: {', '.join(by_name) or 'none'}")
        wanted = {value_label(v) for v in (wanted if isinstance(wanted, list) else [wanted])}
        unknown = sorted(wanted - set(by_name[name].labels))
        if unknown:
            raise StudyError(f"{where}: axis {name!r} has no label {unknown[0]!r}; "
                             f"allowed: {', '.join(by_name[name].labels)}")
        matcher[name] = frozenset(wanted)
    return matcher


def _launch(table: dict, where: str) -> dict:
    processes = _typed(table, "mpi_processes", int, where)
    if processes is not None and processes < 1:
        raise StudyError(f"{where}: mpi_processes must be >= 1 (got {processes})")
    mpirun = _typed(table, "mpirun", list, where, list(DEFAULT_MPIRUN))
    if not all(isinstance(a, str) for a in mpirun) or "{n}" not in mpirun:
        raise StudyError(f"{where}: mpirun must be a list of strings holding \"{{n}}\" "
                         f"(got {mpirun!r})")
    timeout = _typed(table, "timeout_s", (int, float), where)
    if timeout is not None and not timeout > 0:
        raise StudyError(f"{where}: timeout_s must be > 0 (got {timeout!r})")
    return {"mpi_processes": processes, "mpirun": list(mpirun), "timeout_s": timeout}


def _scene_path(name, where: str) -> Path:
    if not isinstance(name, str) or not name:
        raise StudyError(f"{where}: scene must name a file in studies/scenes/ (e.g. \"cantilever.toml\")")
    return SCENES / name   # an absolute name stays absolute


def _like(table: dict, earlier: dict, where: str) -> dict:
    """A sweep table with what its ``like`` names filled in: the refinement of a sweep (the same
    models at twice the elements, say) without writing its axes twice."""
    if "like" not in table:
        return table
    name = table["like"]
    if name not in earlier:
        known = ", ".join(earlier) or "none"
        raise StudyError(f"{where}: sweep {table.get('name')!r}: like must name an earlier sweep (got {name!r}; "
                         f"earlier: {known})")
    base = earlier[name]
    merged = {key: base[key] for key in LIKE_KEYS if key in base}
    for key, value in table.items():
        if key == "set" and isinstance(value, dict) and isinstance(merged.get(key), dict):
            merged[key] = {**dict(flatten(merged[key])), **dict(flatten(value))}   # dotted or nested alike
        elif key == "axes" and isinstance(value, dict) and isinstance(merged.get(key), dict):
            merged[key] = {**merged[key], **value}
        elif key != "like":
            merged[key] = value
    return merged


def _sweep(table, study: dict, n: int, where: str) -> Sweep:
    if not isinstance(table, dict):
        raise StudyError(f"{where}: sweep must be an array of tables ([[sweep]])")
    name = table.get("name")
    if not isinstance(name, str) or not _NAME.match(name):
        raise StudyError(f"{where}: sweep {n} needs a name of letters, digits, '_', '-', '.'")
    where = f"{where}: sweep {name!r}"
    _check_keys(table, SWEEP_KEYS, where)
    solver = _typed(table, "solver", str, where, study.get("solver"))
    if solver is None:
        raise StudyError(f"{where}: no solver (set solver = \"ancf\" or \"reference_fem\")")
    axes_table = _typed(table, "axes", dict, where, {})
    axes = tuple(_axis(k, v, f"{where}: axes") for k, v in axes_table.items())
    owner = {}
    for axis in axes:
        for key in {k for _, keys in axis.values for k, _ in keys}:
            if key in owner:
                raise StudyError(f"{where}: axes {owner[key]!r} and {axis.name!r} both set {key!r}")
            owner[key] = axis.name
    exclude = tuple(_matcher(m, axes, f"{where}: exclude")
                    for m in _typed(table, "exclude", list, where, []))
    when = []
    for item in _typed(table, "when", list, where, []):
        if not isinstance(item, dict):
            raise StudyError(f"{where}: when must be a list of {{match = {{...}}, set = {{...}}}}")
        _check_keys(item, WHEN_KEYS, f"{where}: when")
        when.append((_matcher(item.get("match"), axes, f"{where}: when.match"),
                     _overrides(item.get("set"), f"{where}: when.set")))
    return Sweep(
        name=name,
        description=_typed(table, "description", str, where, ""),
        solver=solver,
        scene=_scene_path(table.get("scene", study.get("scene")), where),
        overrides=_overrides(study.get("set"), f"{where}: set") + _overrides(table.get("set"), f"{where}: set"),
        axes=axes, exclude=exclude, when=tuple(when), launch=_launch(table, where))


# --------------------------------------------------------------------------

def read_definition(name: str, definitions: Path = DEFINITIONS) -> tuple[Path, dict]:
    """The file of study ``name`` and its TOML table."""
    path = Path(definitions) / f"{name}.toml"
    if not _NAME.match(name) or not path.is_file():
        known = ", ".join(list_names(definitions)) or "none"
        raise StudyError(f"unknown study {name!r}; allowed: {known}")
    try:
        return path, tomllib.loads(path.read_text())
    except tomllib.TOMLDecodeError as err:
        raise StudyError(f"{path}: malformed TOML: {err}") from None
    except (OSError, UnicodeDecodeError) as err:
        raise StudyError(f"{path}: cannot read: {err.__class__.__name__}") from None


def resolve_alias(name: str, definitions: Path = DEFINITIONS, _seen=()) -> list[str]:
    """The studies a name stands for: itself, or what its ``alias`` names (recursively)."""
    path, table = read_definition(name, definitions)
    if "alias" not in table:
        return [name]
    _check_keys(table, ("alias", "description"), str(path))
    targets = table["alias"] if isinstance(table["alias"], list) else [table["alias"]]
    if not targets or not all(isinstance(t, str) for t in targets):
        raise StudyError(f"{path}: alias must be a study name or a list of them")
    if name in _seen:
        raise StudyError(f"{path}: alias loop through {name!r}")
    return [n for target in targets for n in resolve_alias(target, definitions, (*_seen, name))]


def load_study(name: str, definitions: Path = DEFINITIONS) -> Study:
    """Read and check one (non-alias) study file."""
    path, table = read_definition(name, definitions)
    where = str(path)
    if "alias" in table:
        raise StudyError(f"{where}: is an alias; run it by name to run {table['alias']!r}")
    _check_keys(table, STUDY_KEYS, where)
    sweeps = _typed(table, "sweep", list, where, [])
    if not sweeps and "report" not in table:
        raise StudyError(f"{where}: no [[sweep]] block; a study needs at least one, or a report that reads "
                         "other studies' records")
    earlier, tables = {}, []
    for sweep in sweeps:
        if isinstance(sweep, dict):
            sweep = _like(sweep, earlier, where)
            if isinstance(sweep.get("name"), str):
                earlier[sweep["name"]] = sweep
        tables.append(sweep)
    sweeps = tuple(_sweep(s, table, n, where) for n, s in enumerate(tables))
    names = [s.name for s in sweeps]
    if len(set(names)) != len(names):
        raise StudyError(f"{where}: sweep names must be unique (got {', '.join(names)})")
    outputs = _typed(table, "outputs", list, where, [])
    if not all(isinstance(o, str) and o for o in outputs):
        raise StudyError(f"{where}: outputs must be a list of result keys (e.g. \"tip_displacement.1\")")
    report = _typed(table, "report", str, where)
    if report is not None and not re.match(r"^[\w.]+:\w+$", report):
        raise StudyError(f"{where}: report must look like \"module:function\" (got {report!r})")
    return Study(name, path, _typed(table, "description", str, where, ""), sweeps, tuple(outputs), report)


def list_names(definitions: Path = DEFINITIONS) -> list[str]:
    return sorted(p.stem for p in Path(definitions).glob("*.toml")) if Path(definitions).is_dir() else []


def describe(name: str, definitions: Path = DEFINITIONS) -> str:
    """One line for ``--list``: the description, or what an alias points at."""
    try:
        _, table = read_definition(name, definitions)
        if "alias" in table:
            return f"alias of {', '.join(resolve_alias(name, definitions))}"
    except StudyError as err:
        return f"(broken: {err})"
    return str(table.get("description", "")).strip().splitlines()[0] if table.get("description") else ""
