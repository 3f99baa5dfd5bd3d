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

import copy
import tomllib
from pathlib import Path

from scene.schema import (Leaf, SceneError, Table, TableList, apply_override as _apply, evaluate_expression,
                     is_number, parse_override, parse_value, resolve, schema_keys as _keys)
from scene.schema import float_leaf as _f, int_leaf as _i

TREATMENTS = ("full", "sri", "fbar-constant", "fbar-linear", "fbar-quadratic", "fbar-cubic")
CONTINUITY = ("position", "slope", "slope-ends")
MATERIAL_MODELS = ("neo-hookean", "mooney-rivlin", "saint-venant-kirchhoff")
INTEGRATORS = ("generalized-alpha", "radau")
REFERENCE_ELEMENTS = ("q2-q1", "q2-dpc1", "s2-dpc1", "q1-dg0", "q1", "q2")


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
        "newton": Leaf("str", "mixed", choices=("mixed", "penalty"),
                       doc="mixed: the penalty's pressure is carried between iterations; "
                           "penalty: k g at every iterate, with an energy line search"),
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


def apply_override(raw: dict, key: str, value) -> None:
    """Set ``key`` (dotted, array items by index: ``loads.0.force``) in the raw scene."""
    _apply(SCHEMA, raw, key, value)


def schema_keys(node=SCHEMA, prefix="") -> list[str]:
    """Every settable dotted key of the scene (array items as ``loads.N.force``)."""
    return _keys(node, prefix)


# --------------------------------------------------------------------------
# Cross-field checks and point expressions.

def _resolve_point(value, beam, key):
    names = {"L": beam["length"], "h": beam["height"], "w": beam["width"]}
    point = [float(v) if is_number(v) else evaluate_expression(v, names, key) for v in value]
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
    scene = resolve(SCHEMA, raw, "")
    if not scene["scene"]["name"]:
        scene["scene"]["name"] = name
    _check_consistency(scene)
    return scene


def load_scene(path: str | Path, overrides=()) -> dict:
    """Read, override, check and complete a scene file (see the module docstring)."""
    return resolve_scene(read_toml(path), overrides, name=Path(path).stem)


def tip_point(scene: dict) -> tuple[float, float, float]:
    """The material point (L, 0, 0) whose displacement every run reports (SPEC section 4)."""
    return (scene["beam"]["length"], 0.0, 0.0)


__all__ = ["SceneError", "load_scene", "resolve_scene", "read_toml", "parse_override",
           "parse_value", "schema_keys", "tip_point", "TREATMENTS", "CONTINUITY",
           "MATERIAL_MODELS", "INTEGRATORS", "REFERENCE_ELEMENTS"]
