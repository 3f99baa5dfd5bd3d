"""Which volumetric rules work on the quadratic section, recorded in
results/ancf/quadratic_section_rules.{md,json}.

    python -m benchmarks.quadratic_section_rules

For candidate penalty rules -- the project's treatments and the rules they were chosen
against (SPEC 3 as written: sri on the centre line, F-bar in x only; a tensor basis
{1, x} x {1, y, z}; sri with 2 x 2 points across at several axial points) -- on one
layer of the 42-coordinate element (SPEC 11):

* locking: the small-load tip deflection of the clamped beam (L = 1 m, 40 x 40 mm,
  NH G = 2 MPa, k = 1e9 Pa, a unit tip force, the linear problem K0 u = f) over
  Euler-Bernoulli's with E = 9 K G / (3 K + G), at 5, 10, 20, 40 elements;
* stability: the zero eigenvalues (below 1e-13 of the largest) of the unloaded free
  beam's pencil (K0, M) with 1 and 2 elements: 6 are the rigid motions, more is a
  spurious mode.

What the docs conclude from it is docs/ancf.md "The quadratic section".
"""
from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np                       # noqa: E402
import scipy.linalg as la                # noqa: E402
import scipy.sparse.linalg as spla       # noqa: E402

from ancf.element.materials import Penalty                                          # noqa: E402
from ancf.element.quadrature import box_rule                                        # noqa: E402
from ancf.element.treatments import axial_basis                                    # noqa: E402
from ancf.element.volumetric import PenaltyRule, ProjectedPenalty, ReducedPenalty  # noqa: E402
from ancf.model import build_model                                                 # noqa: E402
from ancf.model.inertia import point_force                                         # noqa: E402
from ancf.model.points import displacement                                         # noqa: E402
from benchmarks.bench_ancf import markdown_table, provenance, write                # noqa: E402
from scene import load_scene                                                       # noqa: E402
from scene.provenance import REPOSITORY                                            # noqa: E402

G, K, L, H = 2.0e6, 1.0e9, 1.0, 0.04
ELEMENTS = (5, 10, 20, 40)

# name -> (scene treatment, replacement rule or None): the replacements are the rejected rules
RULES = {
    "full": ("full", None),
    "sri (project: 1 x 2 x 2)": ("sri", None),
    "fbar-constant (project: {1} + {y, z})": ("fbar-constant", None),
    "fbar-linear (project: S~2 + {y, z})": ("fbar-linear", None),
    "fbar-quadratic (project: S~3 + {y, z})": ("fbar-quadratic", None),
    "fbar-cubic (project: S~4 + {y, z})": ("fbar-cubic", None),
    "sri on the centre line (SPEC 3 as written)": ("sri", ("reduced", 5, 1)),
    "sri 2 x 2 x 2": ("sri", ("reduced", 2, 2)),
    "sri 5 x 2 x 2": ("sri", ("reduced", 5, 2)),
    "fbar-constant in x only (SPEC 3 as written)": ("fbar-constant", ("projected", 0, "x")),
    "fbar-linear in x only (SPEC 3 as written)": ("fbar-linear", ("projected", 1, "x")),
    "F-bar {1, x} x {1, y, z}": ("fbar-linear", ("projected", 1, "tensor")),
}


def scene(elements, treatment, clamped=True):
    return load_scene(REPOSITORY / "studies/scenes/cantilever.toml", [
        f"beam.elements={elements}", "beam.element=quadratic-section", f"beam.length={L}", f"beam.height={H}",
        f"beam.width={H}", "gravity.enabled=false", f"locking.treatment={treatment}",
        "material.model=neo-hookean", f"material.mu10={G / 2}", f"material.k={K}",
        f"supports.clamp={'true' if clamped else 'false'}"])


def rejected_rule(model, spec):
    """Replace the model's penalty by one of the rejected rules."""
    elastic, beam = model.elastic, model.beam
    l, h, w = beam.element_length, beam.layer_height, beam.layer_width
    if spec[0] == "reduced":
        _, axial, cross = spec
        rule = (PenaltyRule.centre_line(beam.element, l, h * w, axial) if cross == 1 else
                PenaltyRule.section_gauss(beam.element, l, h, w, axial, cross))
        elastic.volumetric = ReducedPenalty(Penalty(K), rule)
        return
    _, degree, kind = spec

    def basis(points):
        S = axial_basis(degree, points[:, 0] / l, l)
        if kind == "x":
            return S
        across = np.stack([np.ones(len(points)), points[:, 1] / h, points[:, 2] / w], -1)
        return (S[:, :, None] * across[:, None, :]).reshape(len(points), -1)
    points, _ = box_rule(5, beam.element.cross_points, l, h, w)
    rule = (PenaltyRule.centre_line(beam.element, l, h * w, 3 * degree + 1) if kind == "x" else
            PenaltyRule.section_gauss(beam.element, l, h, w, 3 * degree + 1, 4))
    elastic.volumetric = ProjectedPenalty(Penalty(K), basis, elastic.volume, points, rule)


def model_of(name, elements, clamped=True, dynamic=False):
    treatment, spec = RULES[name]
    model = build_model(scene(elements, treatment, clamped), dynamic=dynamic)
    if spec is not None:
        rejected_rule(model, spec)
    return model


def tip_ratio(name, elements):
    model = model_of(name, elements)
    ns = model.null_space
    _, _, tangent = model.elastic.evaluate(np.zeros(model.beam.n_coordinates))
    u = spla.spsolve(ns.reduce_matrix(tangent).tocsc(), ns.reduce(point_force(model.beam, [L, 0, 0], [0, -1, 0])))
    tip = displacement(model.beam, model.beam.reference_slots().ravel() + ns.T @ u, [L, 0, 0])
    E = 9 * K * G / (3 * K + G)
    return float(-tip[1] / (L**3 / (3 * E * H**4 / 12)))


def zero_modes(name, elements):
    model = model_of(name, elements, clamped=False, dynamic=True)
    _, _, tangent = model.elastic.evaluate(np.zeros(model.beam.n_coordinates))
    values = la.eigh(tangent.toarray(), model.mass.toarray(), eigvals_only=True)
    return int(np.sum(np.abs(values) < 1e-13 * values[-1]))


def main():
    prov = provenance("python -m benchmarks.quadratic_section_rules")
    rows = []
    for name in RULES:
        row = {"rule": name}
        row.update({f"{n} el.": tip_ratio(name, n) for n in ELEMENTS})
        row.update({"zero modes, 1 el.": zero_modes(name, 1), "zero modes, 2 el.": zero_modes(name, 2)})
        rows.append(row)
        print(row, flush=True)
    columns = ["rule"] + [f"{n} el." for n in ELEMENTS] + ["zero modes, 1 el.", "zero modes, 2 el."]
    md = "\n".join([
        "# Volumetric rules on the quadratic section (42 coordinates, one layer)", "",
        "Tip deflection over Euler-Bernoulli's (small load, clamped, L/h = 25, NH, k = 1e9 Pa) at 5-40 "
        "elements, and zero eigenvalues of the free beam's unloaded pencil (6 are rigid motions). "
        "See docs/ancf.md \"The quadratic section\".", "",
        markdown_table(rows, columns, {f"{n} el.": ".4f" for n in ELEMENTS}), "",
        "---", "",
        f"Written by `{prov['command']}` at commit {(prov['git']['commit'] or '?')[:12]}"
        f"{' (with uncommitted changes)' if prov['git']['dirty'] else ''}, {prov['date']}, "
        f"on {prov['machine']['cpu']} (load average {prov['load_average_at_start'][0]:.1f} at the start).", ""])
    write("quadratic_section_rules", {"provenance": prov, "rows": rows}, md)


if __name__ == "__main__":
    main()
