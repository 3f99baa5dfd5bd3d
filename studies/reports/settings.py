"""A pick of the recommendations as settings a user can run: ``--set KEY=VALUE`` items.

A configuration of the studies is the scene of its case record; what makes it
*that configuration* (and not the study's beam, material or load) are the
keys below: for ANCF the element, the resolution, the layers and their ties,
the locking treatment and the quadrature, and for a dynamic pick its
integrator and step control; for the solid its element, mesh and (dynamic)
step.  :func:`settings` writes them as the items ``--set`` takes (TOML
literals, as :func:`scene.parse_override` reads them), in this order, so
that ``ancf run MY.toml --set ...`` (or ``--recommended KEY``, which reads
them from ``results/recommendations.csv``) runs the same model on another
scene.  :func:`key` names a quantity's row for ``--recommended``.
"""
from __future__ import annotations

import json
import re

ANCF = ("beam.element", "beam.elements", "beam.layers", "beam.layers_z", "beam.continuity", "locking.treatment",
        "quadrature.axial", "quadrature.cross", "quadrature.penalty")
ANCF_DYNAMIC = ("analysis.integrator", "analysis.adaptive", "analysis.time_step", "analysis.max_step",
                "analysis.rtol", "analysis.atol", "analysis.rho_inf", "analysis.radau_newton")
SOLID = ("reference.element", "reference.divisions", "reference.cell", "reference.grading",
         "reference.quadrature_degree")
SOLID_DYNAMIC = ("reference.time_step", "reference.adaptive", "reference.rho_inf", "reference.pin")


def literal(value) -> str:
    """A value as a TOML literal of ``--set`` (a bare word for a plain string)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return value if re.fullmatch(r"[A-Za-z0-9._+-]+", value) else json.dumps(value)
    if isinstance(value, list):
        return "[" + ",".join(literal(v) for v in value) + "]"
    return repr(value)


def settings(scene: dict, solid: bool) -> list[str]:
    """The ``KEY=VALUE`` items of the configuration a case's resolved ``scene`` runs."""
    dynamic = scene["analysis"]["type"] == "dynamic"
    keys = (SOLID + (SOLID_DYNAMIC if dynamic else ())) if solid else (ANCF + (ANCF_DYNAMIC if dynamic else ()))
    items = []
    for dotted in keys:
        table, name = dotted.split(".")
        if name in scene.get(table, {}):
            items.append(f"{dotted}={literal(scene[table][name])}")
    return items


def command_line(items: list[str]) -> str:
    """``--set A=1 --set B=x``, quoted for a shell where it has to be."""
    return " ".join(f"--set '{item}'" if re.search(r"[\[\]\"' ,]", item) else f"--set {item}" for item in items)


def key(quantity: str) -> str:
    """The name of a quantity's row for ``--recommended``: its name in lower case, words joined by -."""
    return "-".join(re.findall(r"[a-z0-9_]+(?:\.[0-9]+)?", quantity.lower()))
