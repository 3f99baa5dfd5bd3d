"""What the solid refuses in a resolved scene before anything is built (no dolfinx needed).

:func:`check_scene` is cheap and imports nothing heavy, so a study planner
may call it for every case (``reference_fem.scene_checks:check_scene``):
point forces (singular on a 3D continuum), a probe whose series would shadow
one of the solid's own, section resultants on tetrahedra, and a mesh that
cannot fit in memory (:mod:`.memory`), and a quantity only the ANCF beam
reports (its recovered stress: the solid's own stress needs no recovery).

The solid's own time series are :data:`RESERVED_SERIES`; the CSV names the
columns of a vector series ``NAME_x, _y, _z`` (the tip's ``tip_dx, _dy,
_dz``), so a probe may take neither a series' name nor one of its columns.
"""
from __future__ import annotations

from scene import SceneError
from scene.definition import ANCF_QUANTITIES

from . import memory

RESERVED_SERIES = ("t", "tip_displacement", "min_J", "min_J_at")
_VECTORS = ("tip_displacement", "min_J_at")


def csv_columns(name: str, vector: bool, tensor: bool = False) -> list[str]:
    """The CSV columns of one series: ``tip_dx, tip_dy, tip_dz``, ``NAME_x, _y, _z``, ``NAME`` or, for
    a 3 x 3 stress, ``NAME_xx, NAME_xy, ..., NAME_zz`` (row-major: row i = component i)."""
    if tensor:
        return [f"{name}_{a}{b}" for a in "xyz" for b in "xyz"]
    if not vector:
        return [name]
    return [f"tip_d{axis}" if name == "tip_displacement" else f"{name}_{axis}" for axis in "xyz"]


_RESERVED_COLUMNS = {c for name in RESERVED_SERIES for c in csv_columns(name, name in _VECTORS)}


def check_probe_names(probes) -> None:
    """SceneError if a probe's series or CSV columns would shadow one of the solid's own."""
    for n, probe in enumerate(probes):
        q = probe["quantity"]
        columns = csv_columns(probe["name"], q not in ("J", "pressure"), tensor=q in ("stress", "piola"))
        if probe["name"] in RESERVED_SERIES or _RESERVED_COLUMNS.intersection(columns):
            raise SceneError(f"probes.{n}.name", f"{probe['name']!r} is taken by the solid's own time series "
                                                 f"({', '.join(RESERVED_SERIES)}); rename the probe")


def check_sections(scene: dict) -> None:
    """SceneError for section resultants on tetrahedra (:mod:`.sections` cuts hexahedral boxes only)."""
    if scene.get("sections") and scene["reference"]["cell"] != "hexahedron":
        raise SceneError("sections.0.x", "section resultants need reference.cell = \"hexahedron\" "
                                         "(the solid does not cut tetrahedra)")


def check_quantities(scene: dict) -> None:
    """SceneError for a probe or line of a quantity only the ANCF beam reports (ANCF_QUANTITIES)."""
    for kind in ("probes", "lines"):
        for n, item in enumerate(scene[kind]):
            if item["quantity"] in ANCF_QUANTITIES:
                raise SceneError(f"{kind}.{n}.quantity", f"{item['quantity']!r} is the ANCF beam's (docs/ancf.md "
                                                         "\"Stresses\"); the solid reports its own \"stress\"")


def check_scene(scene: dict) -> None:
    """SceneError (exit 2) for a scene the solid cannot run; see the module docstring."""
    if scene["analysis"]["type"] != "modal":
        check_quantities(scene)
    if scene["analysis"]["type"] != "modal" and scene["loads"]:   # modal: no load is read
        raise SceneError("loads", "point forces are not supported by the solid reference (a point force on "
                                  "a 3D continuum is singular); an end force is end_load.force (a uniform "
                                  "traction over the X = L face, which ANCF reads alike), a weight gravity")
    if scene["analysis"]["type"] == "dynamic":
        check_probe_names(scene["probes"])
    if scene["analysis"]["type"] != "modal":
        check_sections(scene)
    memory.check(scene)
