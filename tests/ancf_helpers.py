"""Shared helpers of the ANCF tests (not a test module)."""
from __future__ import annotations

from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

from dataclasses import replace

from ancf.model.beam import LayeredBeam
from ancf.model.elastic import ElasticEnergy, Quadrature, material_energies
from ancf.solvers.statics import StaticOptions
from ancf.solvers.time_integration import DynamicOptions
from scene import TREATMENTS, load_scene, read_toml, resolve_scene

ROOT = Path(__file__).resolve().parents[1]
SCENES = ROOT / "studies" / "scenes"

# (name, model, mu10, mu01, extra terms): NH, two-parameter MR, a general MR, SVK
MATERIALS = {
    "NH": ("neo-hookean", 1.0e6, 0.0, ()),
    "MR": ("mooney-rivlin", 0.8e6, 0.2e6, ()),
    "MR-general": ("mooney-rivlin", 0.6e6, 0.15e6, ((1, 1, 2.0e4), (2, 0, 5.0e4), (0, 2, 1.0e4))),
    "SVK": ("saint-venant-kirchhoff", 1.0e6, 0.0, ()),
}

# every material x treatment that exists (St. Venant-Kirchhoff has no penalty to treat)
COMBINATIONS = [(m, t) for m in MATERIALS for t in TREATMENTS if m != "SVK" or t == "full"]


def default_scene(element="linear-section", **analysis) -> dict:
    """A small resolved scene: the schema's defaults (scene/definition.py, where every
    default is written) with these ``[analysis]`` keys; what options are built from."""
    raw = {"beam": {"length": 1.0, "height": 0.1, "width": 0.1, "elements": 1, "element": element},
           "material": {"model": "neo-hookean", "mu10": 1.0e6, "k": 1.0e9, "density": 1000.0},
           "analysis": analysis}
    return resolve_scene(raw)


def static_options(**analysis) -> StaticOptions:
    """The scene's statics options with these ``[analysis]`` keys changed."""
    return StaticOptions.from_scene(default_scene(**analysis))


def dynamic_options(output_times=(), min_step=None, **analysis) -> DynamicOptions:
    """The scene's dynamics options with these ``[analysis]`` keys changed, reported at
    ``output_times`` only (the end time if empty); ``min_step`` is no scene key."""
    options = DynamicOptions.from_scene(default_scene(type="dynamic", **analysis))
    options = replace(options, output_times=tuple(output_times))
    return options if min_step is None else replace(options, min_step=min_step)


def elastic(beam: LayeredBeam, material: str, treatment: str, k: float = 1e8) -> ElasticEnergy:
    model, mu10, mu01, terms = MATERIALS[material]
    deviatoric, penalty = material_energies(model, mu10, mu01, k, terms)
    return ElasticEnergy(beam, deviatoric, penalty, treatment,
                         Quadrature.from_scene(default_scene(beam.element.name)))


def rigid_displacement(beam: LayeredBeam, rotation, translation) -> np.ndarray:
    """u = e - e_ref of the rigid motion x -> R x + c (every vector turns, r moves)."""
    X0 = beam.reference_slots().reshape(-1, beam.slots_per_node, 3)
    R = np.asarray(rotation)
    X = X0 @ R.T
    X[:, 0] += translation
    return (X - X0).ravel()


def random_rotation(seed=0, angle=None):
    rot = Rotation.random(random_state=seed)
    if angle is not None:
        rot = Rotation.from_rotvec(angle * rot.as_rotvec() / np.linalg.norm(rot.as_rotvec()))
    return rot.as_matrix()


def homogeneous_displacement(beam: LayeredBeam, F) -> np.ndarray:
    """u of the homogeneous deformation x -> F x (positions F X, slopes F e_i, higher vectors 0)."""
    X0 = beam.reference_slots().reshape(-1, beam.slots_per_node, 3)
    X = X0 @ np.asarray(F).T
    return (X - X0).ravel()


def scene(name: str, *overrides, loads=None):
    """A resolved scene from studies/scenes with overrides; ``loads`` replaces [[loads]]."""
    if loads is None:
        return load_scene(SCENES / f"{name}.toml", overrides)
    raw = read_toml(SCENES / f"{name}.toml")
    raw["loads"] = loads
    return resolve_scene(raw, overrides, name=name)


def free_spectrum(element: str, treatment: str, elements: int, count: int = 9) -> np.ndarray:
    """The lowest eigenvalues of the unloaded free beam's pencil (K0, M) of the cantilever
    scene's beam, relative to the highest (a volumetric mode): rigid and spurious modes are
    round-off (< 1e-16 measured), the first flexible mode of the 1 m beam 3e-9 or more."""
    import scipy.linalg as la                              # noqa: PLC0415
    from ancf.model import build_model                     # noqa: PLC0415
    s = scene("cantilever", f"beam.element={element}", f"locking.treatment={treatment}",
              f"beam.elements={elements}", "supports.clamp=false", "analysis.type=modal")
    model = build_model(s, dynamic=True)
    _, _, K = model.elastic.evaluate(np.zeros(model.beam.n_coordinates))
    values = la.eigh(K.toarray(), model.mass.toarray(), eigvals_only=True)
    return values[:count] / values[-1]


def torsion_constant(a: float, b: float) -> float:
    """Saint-Venant's torsion constant J_t of an a x b rectangle, a >= b (SPEC 9)."""
    from math import pi, tanh                              # noqa: PLC0415
    return a * b**3 / 3 * (1 - 192 / pi**5 * b / a * sum(tanh(n * pi * a / (2 * b)) / n**5 for n in range(1, 99, 2)))


def small_load(element: str, treatment: str, load, L=1.0, h=0.04, w=0.04, elements=48) -> dict:
    """The cantilever scene's beam (L x h x w, gravity off) of ``element`` under the end load
    overrides ``load``, with probes zp, zm at (L, 0, +-w/2) for the twist: the result."""
    from ancf.run import run_scene                         # noqa: PLC0415
    s = scene("cantilever", f"beam.element={element}", f"locking.treatment={treatment}",
              f"beam.elements={elements}", f"beam.length={L}", f"beam.height={h}", f"beam.width={w}",
              "gravity.enabled=false", *load, "probes.0.name=zp", 'probes.0.at=["L", 0, "w/2"]',
              "probes.1.name=zm", 'probes.1.at=["L", 0, "-w/2"]')
    result = run_scene(s)
    assert result["converged"], result["message"]
    return result
