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

``--set loads.N.KEY=...`` with N one past the last entry appends an entry
(of loads, joints, probes or lines); a larger N is an error.  ``scene.name``
names the result files and must be a plain file name; probe and line names
must not shadow a field of either solver's result (:data:`RESERVED_NAMES`).

Every key is tagged with the solvers that read it and the analyses in which
they do; :func:`identity_view` is the scene as one solver sees it (the study
runner's case identity) and :func:`describe_keys` the `keys` command's table.

Any problem raises :class:`SceneError`, whose text is one line naming the key
and what is allowed.  The ANCF-specific checks that need ANCF's own rules
(F-bar quadrature, sizes) are :func:`ancf.run.check_scene`'s.
"""
from __future__ import annotations

import copy
import re
import tomllib
from pathlib import Path

from scene.schema import (Leaf, SceneError, Table, TableList, apply_override as _apply, describe,
                          evaluate_expression, is_number, kind_text, parse_override, parse_value, resolve,
                          restrict, schema_keys as _keys)
from scene.schema import float_leaf as _f, int_leaf as _i

TREATMENTS = ("full", "sri", "fbar-constant", "fbar-linear", "fbar-quadratic", "fbar-cubic")
ELEMENTS = ("linear-section", "quadratic-section", "warping-section", "cubic-section")
# the default of quadrature.cross (ancf.element.shape.Element.cross_points, which says why;
# tests/test_ancf_sections.py checks they agree)
ELEMENT_CROSS_POINTS = {"linear-section": 3, "quadratic-section": 5, "warping-section": 5, "cubic-section": 5}
CONTINUITY = ("position", "slope", "slope-ends", "surface", "surface-shear")
MATERIAL_MODELS = ("neo-hookean", "mooney-rivlin", "saint-venant-kirchhoff")
INTEGRATORS = ("generalized-alpha", "radau")
REFERENCE_ELEMENTS = ("q2-q1", "q2-dpc1", "s2-dpc1", "q1-dg0", "q1", "q2")


ANALYSIS_TYPES = ("static", "dynamic", "modal")
PROBE_QUANTITIES = ("position", "displacement", "J", "stress", "piola", "pressure", "stress-recovered")
LINE_QUANTITIES = ("J", "displacement", "stress", "piola", "pressure", "stress-recovered")
#: the quantities only the ANCF beam reports: its stress recovered from equilibrium over the section
#: (docs/ancf.md "Stresses"); the solid's own stress needs no recovery
ANCF_QUANTITIES = ("stress-recovered",)
SIDES = ("", "minus", "plus")
SOLVERS = ("ancf", "reference_fem")

# Who reads a key (:func:`identity_view`).  A tag is a claim that the solver's
# result cannot depend on any key outside its view; tests/test_scene_identity.py
# runs both solvers on a recording scene and checks every key they read is in.
_BOTH, _ANCF, _SOLID, _NOBODY = frozenset(SOLVERS), frozenset({"ancf"}), frozenset({"reference_fem"}), frozenset()
_STATIC, _DYNAMIC, _MODAL = frozenset({"static"}), frozenset({"dynamic"}), frozenset({"modal"})
# Small vibrations about the unloaded reference (SPEC section 9) read no effect: no gravity, no loads,
# no base motion (a joint holds its point at the reference), no Newton, no probes or lines.
_LOADED = _STATIC | _DYNAMIC


SCHEMA = Table({
    "scene": Table({
        "name": Leaf("str", "", doc="names the result files (default: the scene file's name); "
                                    "letters, digits, . _ + - only"),
        "description": Leaf("str", "", doc="free text for the reader of the file", readers=_NOBODY),
    }),
    "beam": Table({
        "length": _f(above=0.0, unit="m", doc="L: the beam's length along X"),
        "height": _f(above=0.0, unit="m", doc="h: the cross-section's height (Y)"),
        "width": _f(above=0.0, unit="m", doc="w: the cross-section's width (Z)"),
        "elements": _i(low=1, doc="ANCF elements along the length in each layer", readers=_ANCF),
        "element": Leaf("str", "linear-section", choices=ELEMENTS, readers=_ANCF, omit_default=True,
                        doc="ANCF element type: linear-section (24 coordinates, SPEC section 1), "
                            "quadratic-section (42, SPEC section 11), warping-section (54) or "
                            "cubic-section (78, SPEC section 12)"),
        "layers": _i(1, low=1, doc="NoL: ANCF layers across the height (Y)", readers=_ANCF),
        "layers_z": _i(1, low=1, doc="ANCF layers across the width (Z): a layer grid", readers=_ANCF),
        "continuity": Leaf("str", "position", choices=CONTINUITY, readers=_ANCF,
                           doc="what neighbouring layers share: position, position and slope, "
                               "slope at the ends only (SPEC section 4), position and the slope across "
                               "the interface (surface) or its shear parts (surface-shear; docs/ancf.md)"),
    }),
    "material": Table({
        "model": Leaf("str", choices=MATERIAL_MODELS, doc="strain energy (SPEC section 2)"),
        "mu10": _f(0.0, unit="Pa", doc="Mooney-Rivlin mu10 (neo-Hookean: G/2)"),
        "mu01": _f(0.0, unit="Pa", doc="Mooney-Rivlin mu01"),
        "k": _f(above=0.0, unit="Pa", doc="volumetric penalty (bulk modulus)"),
        "density": _f(above=0.0, unit="kg/m^3", doc="mass density (inertia and gravity)"),
        "terms": Table({}, free_keys=_f(unit="Pa"),
                       doc="higher Mooney-Rivlin terms: 'ij' = mu_ij, i + j >= 2"),
    }),
    "locking": Table({"treatment": Leaf("str", "full", choices=TREATMENTS,
                                        doc="volumetric-locking treatment of the penalty (SPEC section 3)")},
                     readers=_ANCF),
    "quadrature": Table({
        "axial": _i(5, low=1, high=12, doc="Gauss points along the element"),
        "cross": _i(3, low=1, high=12, doc="Gauss points across height and across width (default: "
                                            "3 for linear-section, 5 for the other sections; "
                                            "docs/ancf.md \"The warping section\")"),
        "penalty": _i(0, low=0, high=12, doc="Gauss points of the sri / F-bar line integral; 0: exact "
                                             "(5, or 3 d + 1 for an F-bar basis of degree d)"),
    }, readers=_ANCF),
    "supports": Table({"clamp": Leaf("bool", False, doc="clamp the X = 0 end (every layer)")}),
    "joints": TableList(Table({
        # one choice today: read by nobody, but it is what the joint is (kept in the view)
        "type": Leaf("str", "spherical", choices=("spherical",), doc="joint model"),
        "at": Leaf("point", unit="m", doc="material point held (spherical: position fixed, free rotation)"),
        "base_motion": Table({
            "amplitude": Leaf("vec3", unit="m", doc="amplitude A of the prescribed displacement"),
            "frequency": _f(above=0.0, unit="Hz", doc="frequency f"),
            "phase": _f(0.0, unit="rad", doc="phase"),
        }, optional=True, analyses=_LOADED,
            doc="prescribed joint position r(t) = at + A sin(2 pi f t + phase)"),
    })),
    "gravity": Table({
        "enabled": Leaf("bool", False, doc="apply the weight (density x acceleration)"),
        "acceleration": Leaf("vec3", [0.0, -9.81, 0.0], unit="m/s^2", doc="gravitational acceleration"),
    }, analyses=_LOADED),
    # the solid reads only whether there are loads (it refuses point forces)
    "loads": TableList(Table({
        "at": Leaf("point", unit="m", doc="material point where a dead point force acts"),
        "force": Leaf("vec3", unit="N", doc="the force (scaled by the load factor in statics)"),
    }, readers=_ANCF), analyses=_LOADED),
    # a dead traction over the X = L face (SPEC section 5): both solvers integrate the same field
    "end_load": Table({
        "force": Leaf("vec3", [0.0, 0.0, 0.0], unit="N",
                      doc="resultant F of a uniform traction F / A over the X = L face"),
        "moment": Leaf("vec3", [0.0, 0.0, 0.0], unit="N m",
                       doc="couple M about the face's centre (L, 0, 0): traction (M_y z / I_y - M_z y / I_z, "
                           "-M_x z / I_p, M_x y / I_p) at the face's material points"),
    }, analyses=_LOADED, omit_default=True,
        doc="dead end traction (fixed directions, scaled by the load factor in statics); "
            "zero: not assembled"),
    "analysis": Table({
        "type": Leaf("str", "static", choices=ANALYSIS_TYPES,
                     doc="static equilibrium, dynamics, or modal: the lowest natural frequencies and "
                         "mode shapes of small vibrations about the unloaded reference (SPEC section 9)"),
        # statics (the solid's own load steps are reference.load_steps)
        "load_steps": _i(10, low=1, doc="initial number of load increments", readers=_ANCF,
                         analyses=_STATIC),
        "max_load_steps": _i(2000, low=1, doc="attempted load increments before giving up",
                             analyses=_STATIC),
        "min_increment": _f(1e-7, above=0.0, high=1.0, doc="smallest load increment before giving up",
                            analyses=_STATIC),
        # read by the ANCF statics and by the solid's Newton in statics and dynamics
        "tolerance": _f(1e-8, above=0.0, doc="relative residual tolerance of Newton's method",
                        analyses=_LOADED),
        "max_iterations": _i(25, low=1, doc="Newton iterations per step before the step is cut",
                             analyses=_LOADED),
        "newton": Leaf("str", "mixed", choices=("mixed", "penalty"), readers=_ANCF, analyses=_STATIC,
                       doc="mixed: the penalty's pressure is carried between iterations; "
                           "penalty: k g at every iterate, with an energy line search"),
        # dynamics
        "end_time": _f(1.0, above=0.0, unit="s", doc="simulated time", analyses=_DYNAMIC),
        "integrator": Leaf("str", "radau", choices=INTEGRATORS, readers=_ANCF, analyses=_DYNAMIC,
                           doc="ANCF time integrator: radau (Radau IIA, error-controlled at analysis.rtol: "
                               "the studies' cheapest within 1 mm on both dynamic scenes, docs/ancf.md "
                               "\"The scenes' defaults\") or generalized-alpha"),
        "time_step": _f(1e-3, above=0.0, unit="s", doc="ANCF initial (or fixed) time step",
                        readers=_ANCF, analyses=_DYNAMIC),
        "adaptive": Leaf("bool", True, doc="ANCF error-controlled time steps", readers=_ANCF,
                         analyses=_DYNAMIC),
        "max_step": _f(0.0, low=0.0, unit="s", readers=_ANCF, analyses=_DYNAMIC, omit_default=True,
                       doc="largest ANCF adaptive time step; 0: no limit (the error control alone); "
                           "fixed steps are analysis.time_step"),
        "radau_newton": Leaf("str", "simplified", choices=("simplified", "full"), readers=_ANCF,
                             analyses=_DYNAMIC, omit_default=True,
                             doc="Radau IIA's stage iteration: simplified (one Jacobian per step, "
                                 "RADAU5's) or full (a tangent per stage and iteration, which converges "
                                 "what a section's rotation within a step does; docs/ancf.md)"),
        "rtol": _f(1e-4, above=0.0, doc="relative local error tolerance of adaptive steps",
                   analyses=_DYNAMIC),
        "atol": _f(1e-6, above=0.0, doc="absolute local error tolerance of adaptive steps (m)",
                   analyses=_DYNAMIC),
        "rho_inf": _f(0.9, low=0.0, high=1.0, doc="ANCF generalized-alpha spectral radius at infinity",
                      readers=_ANCF, analyses=_DYNAMIC),
        "output_step": _f(0.01, above=0.0, unit="s", doc="interval of the reported time series",
                          analyses=_DYNAMIC),
        "checkpoint_every": _f(600.0, low=0.0, unit="s", analyses=_DYNAMIC, omit_default=True,
                               doc="wall time between checkpoints of a dynamic run (written into "
                                   "output.directory, or --checkpoints DIR; also when interrupted); "
                                   "0: only when interrupted (docs/ancf.md \"Long runs\")"),
        # modal
        "modes": _i(6, low=1, doc="how many of the lowest natural frequencies and mode shapes",
                    analyses=_MODAL),
    }),
    "probes": TableList(Table({
        "name": Leaf("str", doc="the probe's field in the result (not a reserved result field)"),
        "at": Leaf("point", unit="m", doc="material point probed"),
        "quantity": Leaf("str", "displacement", choices=PROBE_QUANTITIES,
                         doc="what is reported there (stress: Cauchy sigma, piola: first Piola-Kirchhoff P, "
                             "both 3 x 3 in the global frame; pressure: the run's own p, SPEC section 10; "
                             "stress-recovered: ANCF only, the Cauchy stress recovered from equilibrium over "
                             "the section, docs/ancf.md \"Stresses\")"),
        "side": Leaf("str", "", choices=SIDES, omit_default=True,
                     doc="where the point is on an element boundary along X: the element below (minus) "
                         "or above (plus) it; empty: the solver's choice"),
    }), analyses=_LOADED),
    "lines": TableList(Table({
        "name": Leaf("str", doc="the line's field in the result's lines"),
        "start": Leaf("point", unit="m", doc="first material point of the line"),
        "end": Leaf("point", unit="m", doc="last material point of the line"),
        "points": _i(21, low=2, doc="evenly spaced points on the line"),
        "quantity": Leaf("str", "J", choices=LINE_QUANTITIES, doc="what is reported at each point "
                                                                  "(as for probes)"),
        "side": Leaf("str", "", choices=SIDES, omit_default=True,
                     doc="as probes.N.side, for every point of the line"),
        "times": Leaf("floats", [], unit="s", analyses=_DYNAMIC,
                      doc="when (in [0, analysis.end_time]); empty: the final time"),
    }), analyses=_LOADED),
    # section resultants N, M at reference stations X = x (SPEC section 10)
    "sections": TableList(Table({
        "name": Leaf("str", doc="the section's field in the result's sections"),
        "x": Leaf("coordinate", unit="m", doc="station X = x of the reference cross-section"),
        "side": Leaf("str", "", choices=SIDES, omit_default=True,
                     doc="as probes.N.side, where x is on an element boundary"),
        "times": Leaf("floats", [], unit="s", analyses=_DYNAMIC,
                      doc="when (in [0, analysis.end_time]); empty: the final time"),
    }), analyses=_LOADED, omit_default=True,
        doc="force N and moment M (about the deformed centroid) of the stress over a section"),
    "output": Table({
        "directory": Leaf("str", "", doc="folder of the result files (NAME.json, VTK); empty: none"),
        "vtk": Leaf("bool", False, doc="also write the deformed body as VTK into output.directory",
                    analyses=_LOADED),
    }),
    "reference": Table({
        "element": Leaf("str", "q2-q1", choices=REFERENCE_ELEMENTS, doc="solid element technology"),
        "divisions": Leaf("ivec3", [48, 4, 4], doc="solid mesh divisions along X, Y, Z"),
        "cell": Leaf("str", "hexahedron", choices=("hexahedron", "tetrahedron"), doc="solid cell shape"),
        "grading": _f(1.0, above=0.0, doc="ratio of consecutive element lengths along X from the clamp"),
        "quadrature_degree": _i(4, low=1, high=12, doc="quadrature degree of the solid's forms"),
        "load_steps": _i(10, low=1, doc="the solid's initial load increments", analyses=_STATIC),
        "time_step": _f(1e-3, above=0.0, unit="s", doc="the solid's (initial) time step", analyses=_DYNAMIC),
        "adaptive": Leaf("bool", False, doc="error-controlled steps (analysis.atol/rtol); else fixed",
                         analyses=_DYNAMIC),
        "rho_inf": _f(0.9, low=0.0, high=1.0, doc="the solid's generalized-alpha spectral radius",
                      analyses=_DYNAMIC),
        "pin": Leaf("str", "line", choices=("line", "point"), doc="joint model of the solid"),
    }, readers=_SOLID),
}, readers=_BOTH, analyses=frozenset(ANALYSIS_TYPES))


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
    _check_name(scene["scene"]["name"])
    beam = scene["beam"]
    for group in ("joints", "loads", "probes"):
        for n, item in enumerate(scene[group]):
            item["at"] = _resolve_point(item["at"], beam, f"{group}.{n}.at")
    for n, line in enumerate(scene["lines"]):
        for end in ("start", "end"):
            line[end] = _resolve_point(line[end], beam, f"lines.{n}.{end}")
    for n, section in enumerate(scene["sections"]):
        section["x"] = _resolve_point([section["x"], 0.0, 0.0], beam, f"sections.{n}.x")[0]
    named = [(f"probes.{n}.name", p["name"]) for n, p in enumerate(scene["probes"])]
    named += [(f"lines.{n}.name", ln["name"]) for n, ln in enumerate(scene["lines"])]
    named += [(f"sections.{n}.name", sec["name"]) for n, sec in enumerate(scene["sections"])]
    seen = set()
    for key, name in named:
        if not name:
            raise SceneError(key, "must not be empty")
        if name in RESERVED_NAMES:
            raise SceneError(key, f"{name!r} is a field of the result itself; choose another name")
        if name in seen:
            raise SceneError(key, f"{name!r} is taken: probe and line names must be unique")
        seen.add(name)
    if scene["analysis"]["type"] == "dynamic":
        end = scene["analysis"]["end_time"]
        samples = output_samples(scene)
        if samples > MAX_SAMPLES:
            raise SceneError("analysis.output_step", f"end_time {end:g} s / output_step "
                                                     f"{scene['analysis']['output_step']:g} s is {samples:.3g} "
                                                     f"output states; at most {MAX_SAMPLES:.0e}")
        for group in ("lines", "sections"):
            for n, item in enumerate(scene[group]):
                outside = [t for t in item["times"] if not 0.0 <= t <= end]
                if outside:
                    raise SceneError(f"{group}.{n}.times", f"{outside[0]!r} is outside [0, analysis.end_time] "
                                                           f"= [0, {end:g}] (set {group}.{n}.times too; [] is "
                                                           "the final time)")


# A time series longer than this is a slip of an exponent, not a study (1e7 states of the
# tip alone are 0.5 GB of JSON); each solver also checks its memory for what it keeps.
MAX_SAMPLES = 10_000_000


def output_samples(scene: dict) -> float:
    """The output states of a dynamic run: end_time / output_step + 1 (a float: it may be huge)."""
    analysis = scene["analysis"]
    return analysis["end_time"] / analysis["output_step"] + 1.0


# File names come from scene.name: refuse anything that could leave output.directory
# or that a shell or another system would read differently.
_SAFE_NAME = re.compile(r"[A-Za-z0-9][A-Za-z0-9._+-]{0,127}")

# What either solver puts at the top level of its result or of its time series:
# a probe named so would shadow it (a probe named "tip" once replaced the tip's displacement).
RESERVED_NAMES = frozenset({
    "t", "tip_displacement", "energy", "J_min", "J_max", "min_J", "min_J_at", "J",
    "solver", "version", "scene", "analysis", "dofs", "coordinates", "effects", "treatment", "layers",
    "elements", "converged", "message", "load_factor", "newton_iterations", "load_steps",
    "rejected_steps", "line_search_cuts", "residual_history", "probes", "lines", "timings",
    "wall_time_s", "provenance", "resolved_scene", "integrator", "final_time", "steps",
    "factorizations", "time_series", "element", "cell", "divisions", "quadrature_degree", "material",
    "statistics", "nonfinite", "files", "frequencies_hz", "highest_frequencies_hz", "modes",
    "eigensolver", "grading", "sections", "status", "interrupted_at", "signal", "checkpoints",
    "resumed_from"})


def _check_name(name: str) -> None:
    if name and (not _SAFE_NAME.fullmatch(name) or ".." in name):
        raise SceneError("scene.name", f"{name!r} cannot name a file: use letters, digits and . _ + - "
                                       "(no '/', no '..', at most 128 characters; e.g. --set scene.name=run1)")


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
    if (raw.get("quadrature") or {}).get("cross") is None:       # the element's own default rule
        scene["quadrature"]["cross"] = ELEMENT_CROSS_POINTS[scene["beam"]["element"]]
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


# --------------------------------------------------------------------------
# What each solver reads: the case identity of the studies, the `keys` command.

def identity_view(scene: dict, solver: str, omit_defaults: bool = True) -> dict:
    """The resolved ``scene`` restricted to what ``solver`` reads for its ``analysis.type``.

    Two scenes with equal views give that solver the same result (the keys'
    ``readers`` and ``analyses`` tags; tests/test_scene_identity.py checks the
    claim by recording what each solver reads).  A table with no read field is
    dropped; a list of tables keeps its items with their read fields.  A
    solver the schema does not know (a test double) gets the whole scene.
    Keys marked ``omit_default`` are left out at their default (their effect
    is off); ``omit_defaults=False`` keeps them, i.e. everything the solver
    may read.
    """
    if solver not in SOLVERS:
        return copy.deepcopy(scene)
    view = restrict(SCHEMA, scene, solver, scene["analysis"]["type"], None, None, omit_defaults)
    return view if isinstance(view, dict) else {}


def describe_keys(solver: str | None = None) -> str:
    """Every key with its type, default, unit and meaning, one per line (``solver``: only its keys)."""
    rows = []
    for key, leaf, readers, analyses in describe(SCHEMA):
        if solver is not None and solver not in readers:
            continue
        if key.endswith(".ij"):
            default = "none"
        elif leaf.default is None:
            default = "absent" if leaf.optional else "required"
        else:
            default = _literal(leaf.default)
        notes = [leaf.doc] if leaf.doc else []
        if analyses != frozenset(ANALYSIS_TYPES):
            notes.append(f"({', '.join(a for a in ANALYSIS_TYPES if a in analyses)} only)")
        if solver is None and readers != frozenset(SOLVERS):
            notes.append("[" + (", ".join(r for r in SOLVERS if r in readers) or "read by no solver") + "]")
        rows.append((key, kind_text(leaf), default, leaf.unit or "-", " ".join(notes)))
    widths = [max(len(r[i]) for r in rows) for i in range(4)]
    header = ("key", "type", "default", "unit", "meaning")
    lines = ["  ".join(c.ljust(w) for c, w in zip(header[:4], widths)) + "  " + header[4]]
    lines += ["  ".join(c.ljust(w) for c, w in zip(r[:4], widths)) + "  " + r[4] for r in rows]
    return "\n".join(line.rstrip() for line in lines)


def _literal(value) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return repr(value) if value else '""'
    if isinstance(value, list):
        return "[" + ", ".join(_literal(v) for v in value) + "]"
    return f"{value:g}" if isinstance(value, float) else str(value)


__all__ = ["SceneError", "load_scene", "resolve_scene", "read_toml", "parse_override",
           "parse_value", "schema_keys", "tip_point", "identity_view", "describe_keys", "TREATMENTS",
           "ELEMENTS", "ELEMENT_CROSS_POINTS",
           "CONTINUITY", "MATERIAL_MODELS", "INTEGRATORS", "REFERENCE_ELEMENTS", "ANALYSIS_TYPES",
           "SOLVERS", "RESERVED_NAMES", "PROBE_QUANTITIES", "LINE_QUANTITIES", "ANCF_QUANTITIES", "SIDES"]
