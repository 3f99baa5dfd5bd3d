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

@dataclass(frozen=True)
class Leaf:
    kind: str                    # 'float', 'int', 'bool', 'str', 'vec3', 'ivec3', 'point', 'floats'
    default: Any = None          # None: required (unless optional)
    choices: tuple = ()
    low: float | None = None     # inclusive lower bound
    above: float | None = None   # exclusive lower bound
    high: float | None = None    # inclusive upper bound
    optional: bool = False       # may be absent (resolved to None)
    doc: str = ""


@dataclass(frozen=True)
class Table:
    fields: dict
    optional: bool = False       # an optional sub-table resolves to None when absent
    free_keys: Leaf | None = None  # tables with user-chosen keys (material.terms)
    doc: str = ""


@dataclass(frozen=True)
class TableList:
    item: Table
    doc: str = ""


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
        value = [float(v) for v in value]
    if leaf.choices and value not in leaf.choices:
        raise SceneError(key, f"unknown value {value!r}; allowed: {', '.join(leaf.choices)}")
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
            index = int(part)
            if index >= len(node):
                raise SceneError(".".join(path[:n + 1]), f"there are only {len(node)} entries")
            node = node[index]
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
