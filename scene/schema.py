"""A small declarative schema for TOML documents (what :mod:`scene` is written in).

Leaves check and convert one value, tables hold named fields, lists of tables
hold items of one table schema.  :func:`resolve` fills in defaults and checks
a document; :func:`apply_override` sets a dotted key (``--set KEY=VALUE``).
Every problem is a :class:`SceneError` whose text is one line naming the key
and what is allowed.  Point expressions (``"L"``, ``"h/2"``) are read by
:func:`evaluate_expression`, which knows numbers, + - * / and given names.
"""
from __future__ import annotations

import ast
import copy
import math
import operator
import tomllib
from dataclasses import dataclass
from typing import Any


class SceneError(ValueError):
    """A scene (or an override) is not valid; ``str(err)`` is ``"key: message"``."""

    def __init__(self, key: str, message: str):
        self.key, self.message = key, message
        super().__init__(f"{key}: {message}" if key else message)


# --------------------------------------------------------------------------
# A small declarative schema: leaves check and convert one value, tables hold
# named fields, lists of tables hold items of one table schema.

# Every node may say who reads it: ``readers`` (solver names) and ``analyses``
# (analysis types), None meaning "as the enclosing node".  They decide what a
# case's identity covers (:func:`restrict`): a key outside a solver's view must
# never change that solver's result.

@dataclass(frozen=True)
class Leaf:
    kind: str                    # 'float', 'int', 'bool', 'str', 'vec3', 'ivec3', 'point', 'coordinate', 'floats'
    default: Any = None          # None: required (unless optional)
    choices: tuple = ()
    low: float | None = None     # inclusive lower bound
    above: float | None = None   # exclusive lower bound
    high: float | None = None    # inclusive upper bound
    optional: bool = False       # may be absent (resolved to None)
    doc: str = ""                # one line of meaning, for `keys` and help texts
    unit: str = ""               # SI unit ("" for a number without one or a non-number)
    readers: frozenset | None = None
    analyses: frozenset | None = None
    omit_default: bool = False   # left out of the identity at its default (see restrict)


@dataclass(frozen=True)
class Table:
    fields: dict
    optional: bool = False       # an optional sub-table resolves to None when absent
    free_keys: Leaf | None = None  # tables with user-chosen keys (material.terms)
    doc: str = ""
    readers: frozenset | None = None
    analyses: frozenset | None = None
    omit_default: bool = False


@dataclass(frozen=True)
class TableList:
    item: Table
    doc: str = ""
    readers: frozenset | None = None
    analyses: frozenset | None = None
    omit_default: bool = False


def float_leaf(default=None, **kw):
    return Leaf("float", default, **kw)


def int_leaf(default=None, **kw):
    return Leaf("int", default, **kw)


# --------------------------------------------------------------------------
# Point expressions: numbers, or strings of + - * / ( ) with the names L, h, w.

_BINOPS = {ast.Add: operator.add, ast.Sub: operator.sub, ast.Mult: operator.mul, ast.Div: operator.truediv}


def evaluate_expression(expr: str, names: dict, key: str) -> float:
    def walk(node):
        if isinstance(node, ast.Expression):
            return walk(node.body)
        if isinstance(node, ast.Constant) and isinstance(node.value, (int, float)):
            return float(node.value)
        if isinstance(node, ast.Name) and node.id in names:
            return names[node.id]
        if isinstance(node, ast.BinOp) and type(node.op) in _BINOPS:
            return _BINOPS[type(node.op)](walk(node.left), walk(node.right))
        if isinstance(node, ast.UnaryOp) and isinstance(node.op, (ast.USub, ast.UAdd)):
            value = walk(node.operand)
            return -value if isinstance(node.op, ast.USub) else value
        raise SceneError(key, f"cannot read {expr!r}: use numbers, + - * / and L, h, w")
    try:
        return walk(ast.parse(expr, mode="eval"))
    except (SyntaxError, ZeroDivisionError):
        raise SceneError(key, f"cannot read {expr!r}: use numbers, + - * / and L, h, w") from None


# --------------------------------------------------------------------------
# Checking one value.

def is_number(v):
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def check_leaf(leaf: Leaf, value, key: str):
    kind = leaf.kind
    if kind == "float":
        if not is_number(value) or not math.isfinite(value):
            raise SceneError(key, f"must be a finite number (got {value!r})")
        value = float(value)
    elif kind == "int":
        if isinstance(value, float) and value.is_integer():
            value = int(value)
        if not isinstance(value, int) or isinstance(value, bool):
            raise SceneError(key, f"must be an integer (got {value!r})")
    elif kind == "bool":
        if not isinstance(value, bool):
            raise SceneError(key, f"must be true or false (got {value!r})")
    elif kind == "str":
        if not isinstance(value, str):
            raise SceneError(key, f"must be a string (got {value!r})")
    elif kind == "coordinate":
        if not (is_number(value) or isinstance(value, str)) or (is_number(value) and not math.isfinite(value)):
            raise SceneError(key, f"must be a number or an expression of L, h, w (got {value!r})")
    elif kind in ("vec3", "ivec3", "point"):
        ok = isinstance(value, list) and len(value) == 3
        allowed = (lambda v: is_number(v) or isinstance(v, str)) if kind == "point" else is_number
        if not ok or not all(allowed(v) for v in value):
            what = "numbers or expressions of L, h, w" if kind == "point" else "numbers"
            raise SceneError(key, f"must be a list of three {what} (got {value!r})")
        if kind == "ivec3":
            if not all(float(v).is_integer() and v >= 1 for v in value):
                raise SceneError(key, f"must be three integers >= 1 (got {value!r})")
            value = [int(v) for v in value]
        elif kind == "vec3":
            if not all(math.isfinite(v) for v in value):
                raise SceneError(key, f"must be finite (got {value!r})")
            value = [float(v) for v in value]
    elif kind == "floats":
        if not isinstance(value, list) or not all(is_number(v) for v in value):
            raise SceneError(key, f"must be a list of numbers (got {value!r})")
        if not all(math.isfinite(v) for v in value):
            raise SceneError(key, f"must be finite numbers (got {value!r})")
        value = [float(v) for v in value]
    if leaf.choices and value not in leaf.choices:
        raise SceneError(key, f"unknown value {value!r}; allowed: {choices_text(leaf.choices)}")
    if kind in ("float", "int"):
        if leaf.low is not None and value < leaf.low:
            raise SceneError(key, f"must be >= {leaf.low:g} (got {value!r})")
        if leaf.above is not None and value <= leaf.above:
            raise SceneError(key, f"must be > {leaf.above:g} (got {value!r})")
        if leaf.high is not None and value > leaf.high:
            raise SceneError(key, f"must be <= {leaf.high:g} (got {value!r})")
    return value


def resolve(schema, raw, key: str):
    """Fill in defaults and check types, recursively; ``raw`` is the file's value."""
    if isinstance(schema, Leaf):
        if raw is None:
            if schema.optional:
                return None
            if schema.default is None:
                raise SceneError(key, "is required")
            return copy.deepcopy(schema.default)
        return check_leaf(schema, raw, key)
    if isinstance(schema, TableList):
        if raw is None:
            return []
        if not isinstance(raw, list) or not all(isinstance(item, dict) for item in raw):
            raise SceneError(key, "must be an array of tables ([[" + key + "]])")
        return [resolve(schema.item, item, f"{key}.{n}") for n, item in enumerate(raw)]
    # a Table
    if raw is None:
        if schema.optional:
            return None
        raw = {}
    if not isinstance(raw, dict):
        raise SceneError(key, "must be a table")
    if schema.free_keys is not None:
        return {name: check_leaf(schema.free_keys, value, f"{key}.{name}") for name, value in raw.items()}
    unknown = sorted(set(raw) - set(schema.fields))
    if unknown:
        where = f"{key}.{unknown[0]}" if key else unknown[0]
        raise SceneError(where, f"unknown key; allowed here: {', '.join(schema.fields)}")
    return {name: resolve(sub, raw.get(name), f"{key}.{name}" if key else name)
            for name, sub in schema.fields.items()}


# --------------------------------------------------------------------------
# Overrides: --set KEY=VALUE with VALUE a TOML literal or a bare word.

def parse_value(text: str):
    """A TOML literal (``3``, ``1e9``, ``[20, 2, 2]``, ``true``, ``"x"``), else the bare word."""
    try:
        return tomllib.loads(f"value = {text}")["value"]
    except tomllib.TOMLDecodeError:
        return text


def parse_override(item: str) -> tuple[str, Any]:
    key, sep, text = item.partition("=")
    if not sep or not key.strip():
        raise SceneError(item, "an override must look like KEY=VALUE")
    return key.strip(), parse_value(text.strip())


def node_at(schema, path: list[str]):
    """The schema node of a dotted key's parts, or a SceneError naming what is allowed."""
    node, seen = schema, []
    for part in path:
        seen.append(part)
        if isinstance(node, TableList):
            if not part.isdigit():
                raise SceneError(".".join(seen), "an index into an array of tables must be a number")
            node = node.item
        elif isinstance(node, Table) and node.free_keys is not None:
            node = node.free_keys
        elif isinstance(node, Table) and part in node.fields:
            node = node.fields[part]
        else:
            allowed = ", ".join(node.fields) if isinstance(node, Table) else "nothing below a value"
            raise SceneError(".".join(seen), f"unknown key; allowed here: {allowed}")
    return node


def apply_override(schema, raw: dict, key: str, value) -> None:
    """Set ``key`` (dotted, array items by index: ``loads.0.force``) in the raw document."""
    path = key.split(".")
    leaf = node_at(schema, path)
    if not isinstance(leaf, Leaf):
        raise SceneError(key, "names a table; set one of its values")
    node = raw
    for n, part in enumerate(path[:-1]):
        if part.isdigit():
            if not isinstance(node, list):
                raise SceneError(".".join(path[:n]), "must be an array of tables ([[" + ".".join(path[:n]) + "]])")
            index = int(part)
            if index == len(node):          # one past the end: a new entry (--set loads.0.at=...)
                node.append({})
            elif index > len(node):
                raise SceneError(".".join(path[:n + 1]), f"there are only {len(node)} entries "
                                                         f"(index {len(node)} appends one)")
            node = node[index]
            if not isinstance(node, dict):
                raise SceneError(".".join(path[:n + 1]), "is not a table")
        else:
            nxt = node.setdefault(part, [] if isinstance(node_at(schema, path[:n + 1]), TableList) else {})
            if not isinstance(nxt, (dict, list)):
                raise SceneError(".".join(path[:n + 1]), "is a value, not a table")
            node = nxt
    node[path[-1]] = value


def schema_keys(node, prefix="") -> list[str]:
    """Every settable dotted key (array items as ``loads.N.force``), for help texts."""
    keys = []
    if isinstance(node, Leaf):
        return [prefix]
    if isinstance(node, TableList):
        return schema_keys(node.item, prefix + ".N")
    if node.free_keys is not None:
        return [prefix + ".ij"]
    for name, sub in node.fields.items():
        keys += schema_keys(sub, f"{prefix}.{name}" if prefix else name)
    return keys


# --------------------------------------------------------------------------
# Describing and restricting: what the `keys` command prints, what a case's
# identity covers.

def choices_text(choices) -> str:
    """The allowed values for a reader: ``a, b`` (an empty string shown as ``""``)."""
    return ", ".join(c if c != "" else '""' for c in choices)


def kind_text(leaf: Leaf) -> str:
    """The type of a leaf as a reader of ``keys`` wants it (``int >= 1``, ``one of: a, b``)."""
    names = {"float": "number", "int": "integer", "bool": "true/false", "str": "string",
             "vec3": "[x, y, z]", "ivec3": "[nx, ny, nz] integers", "point": "[X, Y, Z] (numbers or L, h, w)",
             "coordinate": "number or expression of L, h, w",
             "floats": "[numbers]"}
    text = names[leaf.kind]
    if leaf.choices:
        return "one of: " + choices_text(leaf.choices)
    low = f"[{leaf.low:g}" if leaf.low is not None else (f"({leaf.above:g}" if leaf.above is not None else "")
    if low and leaf.high is not None:
        return f"{text} in {low}, {leaf.high:g}]"
    if low:
        return f"{text} {'>=' if low[0] == '[' else '>'} {low[1:]}"
    return f"{text} <= {leaf.high:g}" if leaf.high is not None else text


def describe(node, prefix="", readers=None, analyses=None):
    """``(key, leaf, readers, analyses)`` for every settable key, readers and analyses inherited."""
    readers = node.readers if node.readers is not None else readers
    analyses = node.analyses if node.analyses is not None else analyses
    if isinstance(node, Leaf):
        return [(prefix, node, readers, analyses)]
    if isinstance(node, TableList):
        return describe(node.item, prefix + ".N", readers, analyses)
    if node.free_keys is not None:
        leaf = node.free_keys
        if not leaf.doc and node.doc:
            leaf = Leaf(**{**leaf.__dict__, "doc": node.doc})
        return describe(leaf, prefix + ".ij", readers, analyses)
    rows = []
    for name, sub in node.fields.items():
        rows += describe(sub, f"{prefix}.{name}" if prefix else name, readers, analyses)
    return rows


def restrict(node, value, solver: str, analysis: str, readers, analyses, omit_defaults: bool = True):
    """The part of a resolved ``value`` that ``solver`` reads in an ``analysis``, or ``_NOTHING``.

    A table keeps its read fields and is dropped when none is left; a list of
    tables keeps every item with its read fields (the count of loads or probes
    is itself read); a leaf, a free-key table and an absent optional table
    (None) are kept whole.  A node marked ``omit_default`` is dropped while it
    has its default value (a zero end load, no sections, a probe's default
    side): that value switches its effect off, and the mark lets a new key join
    the schema without changing the identity of any earlier case.
    """
    readers = node.readers if node.readers is not None else readers
    analyses = node.analyses if node.analyses is not None else analyses
    if solver not in readers or analysis not in analyses:
        return _NOTHING
    if omit_defaults and node.omit_default and value == default_value(node):
        return _NOTHING
    if isinstance(node, Leaf) or value is None or (isinstance(node, Table) and node.free_keys is not None):
        return copy.deepcopy(value)
    if isinstance(node, TableList):
        items = [restrict(node.item, item, solver, analysis, readers, analyses, omit_defaults) for item in value]
        return [{} if item is _NOTHING else item for item in items]
    kept = {}
    for name, sub in node.fields.items():
        part = restrict(sub, value.get(name), solver, analysis, readers, analyses, omit_defaults)
        if part is not _NOTHING:
            kept[name] = part
    return kept if kept else _NOTHING


_NOTHING = object()


def default_value(node):
    """What ``node`` resolves to when the document does not mention it."""
    if isinstance(node, Leaf):
        return None if node.optional and node.default is None else copy.deepcopy(node.default)
    if isinstance(node, TableList):
        return []
    if node.optional:
        return None
    if node.free_keys is not None:
        return {}
    return {name: default_value(sub) for name, sub in node.fields.items()}
