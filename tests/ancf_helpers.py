"""Shared helpers of the ANCF tests (not a test module)."""
from __future__ import annotations

from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

from ancf.beam import LayeredBeam
from ancf.elastic import ElasticEnergy, material_energies
from scene import load_scene, read_toml, resolve_scene

ROOT = Path(__file__).resolve().parents[1]
SCENES = ROOT / "studies" / "scenes"
TREATMENTS = ("full", "sri", "fbar-constant", "fbar-linear", "fbar-quadratic", "fbar-cubic")

# (name, model, mu10, mu01, extra terms): NH, two-parameter MR, a general MR, SVK
MATERIALS = {
    "NH": ("neo-hookean", 1.0e6, 0.0, ()),
    "MR": ("mooney-rivlin", 0.8e6, 0.2e6, ()),
    "MR-general": ("mooney-rivlin", 0.6e6, 0.15e6, ((1, 1, 2.0e4), (2, 0, 5.0e4), (0, 2, 1.0e4))),
    "SVK": ("saint-venant-kirchhoff", 1.0e6, 0.0, ()),
}

# every material x treatment that exists (St. Venant-Kirchhoff has no penalty to treat)
COMBINATIONS = [(m, t) for m in MATERIALS for t in TREATMENTS if m != "SVK" or t == "full"]


def elastic(beam: LayeredBeam, material: str, treatment: str, k: float = 1e8) -> ElasticEnergy:
    model, mu10, mu01, terms = MATERIALS[material]
    deviatoric, penalty = material_energies(model, mu10, mu01, k, terms)
    return ElasticEnergy(beam, deviatoric, penalty, treatment)


def rigid_displacement(beam: LayeredBeam, rotation, translation) -> np.ndarray:
    """u = e - e_ref of the rigid motion x -> R x + c."""
    X0 = beam.reference_slots().reshape(-1, 4, 3)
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
    """u of the homogeneous deformation x -> F x (positions F X, slopes F e_i)."""
    X0 = beam.reference_slots().reshape(-1, 4, 3)
    X = X0 @ np.asarray(F).T
    return (X - X0).ravel()


def scene(name: str, *overrides, loads=None):
    """A resolved scene from studies/scenes with overrides; ``loads`` replaces [[loads]]."""
    if loads is None:
        return load_scene(SCENES / f"{name}.toml", overrides)
    raw = read_toml(SCENES / f"{name}.toml")
    raw["loads"] = loads
    return resolve_scene(raw, overrides, name=name)
