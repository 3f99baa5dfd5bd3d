"""Scene files: the TOML schema shared by ``ancf``, ``reference_fem`` and ``studies``.

A scene says everything about one run: the beam's geometry, the material,
the discretization, the locking treatment, the supports, the effects that act
(gravity, point forces, base motion: a term that is not in the scene is never
assembled), the analysis and its outputs, and for the solid reference the
``[reference]`` table.  This module only reads, checks and completes scenes;
it holds no physics, so the solid reference may import it without reusing
anything it verifies.

``load_scene(path, overrides)`` returns the *resolved* scene: a plain nested
dict (JSON-serialisable, hashable by the study runner) with every default
filled in, every ``--set KEY=VALUE`` override applied, and every point
expression such as ``at = ["L", "h/2", 0]`` evaluated to floats with
``L, h, w`` the beam's length, height and width.

Any problem raises :class:`SceneError`, whose text is one line naming the key
and what is allowed.
"""
from __future__ import annotations

import ast
import copy
import math
import operator
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

TREATMENTS = ("full", "sri", "fbar-constant", "fbar-linear", "fbar-quadratic", "fbar-cubic")
CONTINUITY = ("position", "slope", "slope-ends")
MATERIAL_MODELS = ("neo-hookean", "mooney-rivlin", "saint-venant-kirchhoff")
INTEGRATORS = ("generalized-alpha", "radau")
REFERENCE_ELEMENTS = ("q2-q1", "q2-dpc1", "s2-dpc1", "q1-dg0", "q1", "q2")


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


def _f(default=None, **kw):
    return Leaf("float", default, **kw)


def _i(default=None, **kw):
    return Leaf("int", default, **kw)


SCHEMA = Table({
    "scene": Table({
        "name": Leaf("str", ""),
        "description": Leaf("str", ""),
    }),
    "beam": Table({
        "length": _f(above=0.0, doc="L, m"),
        "height": _f(above=0.0, doc="h (Y), m"),
        "width": _f(above=0.0, doc="w (Z), m"),
        "elements": _i(low=1, doc="elements along the length in each layer"),
        "layers": _i(1, low=1, doc="NoL: layers across the height (Y)"),
        "layers_z": _i(1, low=1, doc="layers across the width (Z): a layer grid"),
        "continuity": Leaf("str", "position", choices=CONTINUITY),
    }),
    "material": Table({
        "model": Leaf("str", choices=MATERIAL_MODELS),
        "mu10": _f(0.0, doc="Pa"),
        "mu01": _f(0.0, doc="Pa"),
        "k": _f(above=0.0, doc="volumetric penalty, Pa"),
        "density": _f(above=0.0, doc="kg/m^3"),
        "terms": Table({}, free_keys=_f(), doc="higher Mooney-Rivlin terms: 'ij' = mu_ij, i + j >= 2"),
    }),
    "locking": Table({"treatment": Leaf("str", "full", choices=TREATMENTS)}),
    "quadrature": Table({
        "axial": _i(5, low=1, high=12, doc="Gauss points along the element"),
        "cross": _i(3, low=1, high=12, doc="Gauss points across height and across width"),
        "penalty": _i(0, low=0, high=12, doc="Gauss points of the sri / F-bar line integral; 0: exact (5, or 3 d + 1 for an F-bar basis of degree d)"),
    }),
    "supports": Table({"clamp": Leaf("bool", False, doc="clamp the X = 0 end of every layer")}),
    "joints": TableList(Table({
        "type": Leaf("str", "spherical", choices=("spherical",)),
        "at": Leaf("point"),
        "base_motion": Table({
            "amplitude": Leaf("vec3", doc="m"),
            "frequency": _f(above=0.0, doc="Hz"),
            "phase": _f(0.0, doc="rad"),
        }, optional=True, doc="prescribed joint position r(t) = at + amplitude sin(2 pi frequency t + phase)"),
    })),
    "gravity": Table({
        "enabled": Leaf("bool", False),
        "acceleration": Leaf("vec3", [0.0, -9.81, 0.0], doc="m/s^2"),
    }),
    "loads": TableList(Table({"at": Leaf("point"), "force": Leaf("vec3", doc="N")})),
    "analysis": Table({
        "type": Leaf("str", "static", choices=("static", "dynamic")),
        # statics
        "load_steps": _i(10, low=1, doc="initial number of load increments"),
        "max_load_steps": _i(2000, low=1),
        "min_increment": _f(1e-7, above=0.0, high=1.0),
        "tolerance": _f(1e-8, above=0.0, doc="relative residual tolerance"),
        "max_iterations": _i(25, low=1),
        # dynamics
        "end_time": _f(1.0, above=0.0, doc="s"),
        "integrator": Leaf("str", "generalized-alpha", choices=INTEGRATORS),
        "time_step": _f(1e-3, above=0.0, doc="initial (or fixed) step, s"),
        "adaptive": Leaf("bool", True),
        "rtol": _f(1e-4, above=0.0),
        "atol": _f(1e-6, above=0.0),
        "rho_inf": _f(0.9, low=0.0, high=1.0),
        "output_step": _f(0.01, above=0.0, doc="s"),
    }),
    "probes": TableList(Table({
        "name": Leaf("str"),
        "at": Leaf("point"),
        "quantity": Leaf("str", "displacement", choices=("position", "displacement", "J")),
    })),
    "lines": TableList(Table({
        "name": Leaf("str"),
        "start": Leaf("point"),
        "end": Leaf("point"),
        "points": _i(21, low=2),
        "quantity": Leaf("str", "J", choices=("J", "displacement")),
        "times": Leaf("floats", [], doc="s; dynamics only, empty: the final time"),
    })),
    "output": Table({
        "directory": Leaf("str", "", doc="where time series and fields go; empty: nowhere"),
        "vtk": Leaf("bool", False),
    }),
    "reference": Table({
        "element": Leaf("str", "q2-q1", choices=REFERENCE_ELEMENTS),
        "divisions": Leaf("ivec3", [48, 4, 4]),
        "cell": Leaf("str", "hexahedron", choices=("hexahedron", "tetrahedron")),
        "grading": _f(1.0, above=0.0, doc="ratio of consecutive element lengths along X from the clamp"),
        "quadrature_degree": _i(4, low=1, high=12),
        "load_steps": _i(10, low=1),
        "time_step": _f(1e-3, above=0.0, doc="s"),
        "adaptive": Leaf("bool", False, doc="error-controlled steps (analysis.atol/rtol); else fixed"),
        "rho_inf": _f(0.9, low=0.0, high=1.0),
        "pin": Leaf("str", "line", choices=("line", "point"), doc="joint model of the solid"),
    }),
})


# --------------------------------------------------------------------------
# Point expressions: numbers, or strings of + - * / ( ) with the names L, h, w.

_BINOPS = {ast.Add: operator.add, ast.Sub: operator.sub, ast.Mult: operator.mul, ast.Div: operator.truediv}


def _evaluate(expr: str, names: dict, key: str) -> float:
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

def _is_number(v):
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def _check_leaf(leaf: Leaf, value, key: str):
    kind = leaf.kind
    if kind == "float":
        if not _is_number(value) or not math.isfinite(value):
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
        allowed = (lambda v: _is_number(v) or isinstance(v, str)) if kind == "point" else _is_number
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
        if not isinstance(value, list) or not all(_is_number(v) for v in value):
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


def _resolve(schema, raw, key: str):
    """Fill in defaults and check types, recursively; ``raw`` is the file's value."""
    if isinstance(schema, Leaf):
        if raw is None:
            if schema.optional:
                return None
            if schema.default is None:
                raise SceneError(key, "is required")
            return copy.deepcopy(schema.default)
        return _check_leaf(schema, raw, key)
    if isinstance(schema, TableList):
        if raw is None:
            return []
        if not isinstance(raw, list) or not all(isinstance(item, dict) for item in raw):
            raise SceneError(key, "must be an array of tables ([[" + key + "]])")
        return [_resolve(schema.item, item, f"{key}.{n}") for n, item in enumerate(raw)]
    # a Table
    if raw is None:
        if schema.optional:
            return None
        raw = {}
    if not isinstance(raw, dict):
        raise SceneError(key, "must be a table")
    if schema.free_keys is not None:
        return {name: _check_leaf(schema.free_keys, value, f"{key}.{name}") for name, value in raw.items()}
    unknown = sorted(set(raw) - set(schema.fields))
    if unknown:
        where = f"{key}.{unknown[0]}" if key else unknown[0]
        raise SceneError(where, f"unknown key; allowed here: {', '.join(schema.fields)}")
    return {name: _resolve(sub, raw.get(name), f"{key}.{name}" if key else name)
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


def _schema_at(path: list[str]):
    node, seen = SCHEMA, []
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


def apply_override(raw: dict, key: str, value) -> None:
    """Set ``key`` (dotted, array items by index: ``loads.0.force``) in the raw scene."""
    path = key.split(".")
    leaf = _schema_at(path)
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
            nxt = node.setdefault(part, [] if isinstance(_schema_at(path[:n + 1]), TableList) else {})
            if not isinstance(nxt, (dict, list)):
                raise SceneError(".".join(path[:n + 1]), "is a value, not a table")
            node = nxt
    node[path[-1]] = value


# --------------------------------------------------------------------------
# Cross-field checks and point expressions.

def _resolve_point(value, beam, key):
    names = {"L": beam["length"], "h": beam["height"], "w": beam["width"]}
    point = [float(v) if _is_number(v) else _evaluate(v, names, key) for v in value]
    L, h, w = names["L"], names["h"], names["w"]
    slack = 1e-12 * max(L, h, w)
    if not (-slack <= point[0] <= L + slack and abs(point[1]) <= h / 2 + slack
            and abs(point[2]) <= w / 2 + slack):
        raise SceneError(key, f"point {tuple(point)} is outside the beam "
                              f"[0, {L:g}] x [{-h / 2:g}, {h / 2:g}] x [{-w / 2:g}, {w / 2:g}]")
    return point


def _check_material(m: dict) -> None:
    model = m["model"]
    if model == "neo-hookean":
        if m["mu10"] <= 0.0:
            raise SceneError("material.mu10", f"must be > 0 for neo-hookean (got {m['mu10']!r})")
        if m["mu01"] != 0.0 or m["terms"]:
            raise SceneError("material.mu01", "neo-hookean has mu10 only; use model = mooney-rivlin")
    elif model == "mooney-rivlin":
        if m["mu10"] + m["mu01"] <= 0.0:
            raise SceneError("material.mu01", "mu10 + mu01 must be > 0 "
                                              f"(got {m['mu10']!r} + {m['mu01']!r})")
        for name in m["terms"]:
            if not (len(name) == 2 and name.isdigit() and int(name[0]) + int(name[1]) >= 2):
                raise SceneError(f"material.terms.{name}", "keys are 'ij' with digits i + j >= 2 "
                                                            "(mu10 and mu01 have their own keys)")
    else:  # St. Venant-Kirchhoff: G = 2 (mu10 + mu01), bulk modulus k
        if m["mu10"] + m["mu01"] <= 0.0:
            raise SceneError("material.mu10", "mu10 + mu01 must be > 0 (shear modulus 2(mu10 + mu01))")
        if m["terms"]:
            raise SceneError("material.terms", "saint-venant-kirchhoff has no higher terms")


def _check_consistency(scene: dict) -> None:
    _check_material(scene["material"])
    if scene["material"]["model"] == "saint-venant-kirchhoff" and scene["locking"]["treatment"] != "full":
        raise SceneError("locking.treatment", "saint-venant-kirchhoff has no volumetric penalty to "
                                              "treat; allowed: full")
    treatment, axial = scene["locking"]["treatment"], scene["quadrature"]["axial"]
    degree = TREATMENTS.index(treatment) - 2            # F-bar basis degree (constant = 0)
    if degree >= 0 and axial < degree + 1:
        raise SceneError("quadrature.axial", f"{treatment} needs at least {degree + 1} axial points")
    beam = scene["beam"]
    for group in ("joints", "loads", "probes"):
        for n, item in enumerate(scene[group]):
            item["at"] = _resolve_point(item["at"], beam, f"{group}.{n}.at")
    for n, line in enumerate(scene["lines"]):
        for end in ("start", "end"):
            line[end] = _resolve_point(line[end], beam, f"lines.{n}.{end}")
    names = [p["name"] for p in scene["probes"]] + [ln["name"] for ln in scene["lines"]]
    if len(set(names)) != len(names):
        raise SceneError("probes", "probe and line names must be unique")


# --------------------------------------------------------------------------

def read_toml(path: str | Path) -> dict:
    path = Path(path)
    try:
        text = path.read_text()
    except FileNotFoundError:
        raise SceneError("scene", f"no such file: {path}") from None
    except (IsADirectoryError, PermissionError, UnicodeDecodeError) as err:
        raise SceneError("scene", f"cannot read {path}: {err.__class__.__name__}") from None
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        raise SceneError("scene", f"malformed TOML in {path}: {err}") from None


def resolve_scene(raw: dict, overrides=(), name: str = "") -> dict:
    """Apply overrides (``"key=value"`` strings or ``(key, value)`` pairs) and resolve."""
    raw = copy.deepcopy(raw)
    for item in overrides:
        key, value = parse_override(item) if isinstance(item, str) else item
        apply_override(raw, key, value)
    scene = _resolve(SCHEMA, raw, "")
    if not scene["scene"]["name"]:
        scene["scene"]["name"] = name
    _check_consistency(scene)
    return scene


def load_scene(path: str | Path, overrides=()) -> dict:
    """Read, override, check and complete a scene file (see the module docstring)."""
    return resolve_scene(read_toml(path), overrides, name=Path(path).stem)


def schema_keys(node=SCHEMA, prefix="") -> list[str]:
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


def tip_point(scene: dict) -> tuple[float, float, float]:
    """The material point (L, 0, 0) whose displacement every run reports (SPEC section 4)."""
    return (scene["beam"]["length"], 0.0, 0.0)


__all__ = ["SceneError", "load_scene", "resolve_scene", "read_toml", "parse_override",
           "parse_value", "schema_keys", "tip_point", "TREATMENTS", "CONTINUITY",
           "MATERIAL_MODELS", "INTEGRATORS", "REFERENCE_ELEMENTS"]
