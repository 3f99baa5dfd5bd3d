"""What an ANCF case is, as a reader names it: element, treatment, layers and ties.

Read from the case's resolved scene, never from its labels (a sweep may label
its cases as it likes), so every report names and draws a configuration alike:
``42: sri NoL 1`` is one layer of the 42-coordinate element (SPEC 11) with sri,
``54: ...`` and ``78: ...`` the warping and cubic sections (SPEC 12),
``fbar-constant NoL 3, surface-shear ties`` three layers of the 24-coordinate
element tied across the width as well, ``sri grid 3x3`` a layer grid.
"""
from __future__ import annotations

#: beam.element -> how tables and legends name it (its coordinates per element)
ELEMENT_LABELS = {"linear-section": "24", "quadratic-section": "42", "warping-section": "54",
                  "cubic-section": "78"}
#: the element labels of the sections richer than the linear one (SPEC 11 and 12)
RICHER = ("42", "54", "78")


def element(case) -> str:
    """"24", "42", "54" or "78": the element type of an ANCF case."""
    return ELEMENT_LABELS[case.scene["beam"].get("element", "linear-section")]


#: element label -> what a text calls the richer elements (their prefix in a configuration's name)
ELEMENT_NAMES = {"42": "the 42-coordinate element (SPEC 11)", "54": "the warping section (SPEC 12)",
                 "78": "the cubic section (SPEC 12)"}
#: element label -> its section field, as SPEC 11 and 12 define it
SECTION_FIELDS = {"42": "the complete quadratic section",
                  "54": "the quadratic section plus y^3 z and y z^3, which let the section warp as Saint-Venant "
                        "torsion needs",
                  "78": "the complete cubic section plus y^3 z and y z^3"}


def richer_among(cases) -> list[str]:
    """The labels of the richer elements that ``cases`` (ANCF or not) use, in :data:`RICHER` order."""
    used = {element(c) for c in cases if getattr(c, "solver", "ancf") == "ancf"}
    return [e for e in RICHER if e in used]


def prefix_key(cases) -> str:
    """What the prefixes of the configurations of ``cases`` mean ('' if none has one), for a table's
    notes: ``Models `42: ...` are the 42-coordinate element (SPEC 11), the complete quadratic
    section; `54: ...` the warping section (SPEC 12), ...; the others the 24-coordinate element.``
    Only the elements among ``cases`` are named, so a table names what it shows."""
    named = [f"`{e}: ...` {'are ' if n == 0 else ''}{ELEMENT_NAMES[e]}, {SECTION_FIELDS[e]}"
             for n, e in enumerate(richer_among(cases))]
    return f"Models {'; '.join(named)}; the others the 24-coordinate element." if named else ""


def layout(case) -> str:
    """``NoL 3`` or ``grid 3x3``, with the tie rule where it is not the paper's ``position``."""
    beam = case.scene["beam"]
    text = f"NoL {beam['layers']}" if beam["layers_z"] == 1 else f"grid {beam['layers']}x{beam['layers_z']}"
    if beam["layers"] * beam["layers_z"] > 1 and beam["continuity"] != "position":
        text += f", {beam['continuity']} ties"
    return text


def describe(case) -> str:
    """``[42: ]treatment NoL n[, ties]``: the configuration of an ANCF case (the prefix
    names any element but the 24-coordinate one: ``54: `` the warping section, ``78: `` the
    cubic one)."""
    prefix = f"{element(case)}: " if element(case) != "24" else ""
    return f"{prefix}{case.scene['locking']['treatment']} {layout(case)}"


def style_of(case, marker: bool = False) -> dict:
    """The line keywords of :func:`studies.reports.plots.style` for an ANCF case."""
    from studies.reports import plots   # noqa: PLC0415 (matplotlib only for figures)
    return plots.style(case.scene["locking"]["treatment"], case.scene["beam"]["layers"], marker,
                       element(case))
