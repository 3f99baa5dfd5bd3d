"""The reports of the modal, out_of_plane and stresses studies name and draw every richer element.

Each study is read from its committed records, with those of the warping (54) and cubic (78) sections
(SPEC 12) among them.  Nothing is written and no solver runs.
"""
from __future__ import annotations

from pathlib import Path


from scene import load_scene
from studies.reports import modal, models, out_of_plane_statics, plots, stresses
from studies.reports.reporting import stored_study

ROOT = Path(__file__).resolve().parent.parent
RESULTS = ROOT / "results"
NEW = ("54", "78")


def named(text: str) -> bool:
    """Whether ``text`` names both new elements as the studies call them."""
    return all(f"`{e}: ...` {models.ELEMENT_NAMES[e]}" in text for e in NEW) and \
        "the warping section (SPEC 12)" in text and "the cubic section (SPEC 12)" in text


class _Case:
    def __init__(self, *overrides):
        self.solver, self.scene = "ancf", load_scene(ROOT / "studies" / "scenes" / "cantilever.toml", list(overrides))


def test_the_prefix_key_names_only_the_elements_shown():
    plain, quadratic = _Case(), _Case("beam.element=quadratic-section")
    warping = _Case("beam.element=warping-section", "locking.treatment=sri")
    assert models.prefix_key([plain]) == ""
    assert models.prefix_key([warping, plain, quadratic]).startswith(
        "Models `42: ...` are the 42-coordinate element (SPEC 11), the complete quadratic section; "
        "`54: ...` the warping section (SPEC 12)")
    assert "78" not in models.prefix_key([quadratic, warping])
    assert models.describe(warping) == "54: sri NoL 1"


def test_modal_lists_draws_and_names_the_new_elements():
    found = modal.rows(stored_study("modal", RESULTS))
    models_shown = {r["model"] for r in found}
    assert {f"ANCF {e}: {t} NoL 1" for e in NEW for t in ("sri", "fbar-linear")} <= models_shown
    assert named(modal.notes(found)[0])
    fig = modal.figure(found)
    drawn = {line.get_label(): line.get_marker() for ax in fig.axes for line in ax.get_lines()}
    for element in ("42", *NEW):
        assert drawn[f"ANCF {element}: sri NoL 1"] == plots.RICHER_LOOKS[element][1]
    assert drawn["ANCF sri NoL 1"] == "o" and drawn["solid q2-q1 24x4x4"] == "s"
    assert len(set(modal.offsets(len(found)))) == len(found) and max(map(abs, modal.offsets(18))) < 0.5


def test_out_of_plane_tables_have_rows_of_the_new_elements():
    found = out_of_plane_statics.rows(stored_study("out_of_plane", RESULTS))
    for kind in ("twist", "lateral"):
        rows = out_of_plane_statics.table(found, kind).rows
        for element in NEW:
            assert any(row[0] == "scene 2" and row[2] == f"ANCF {element}: sri NoL 1" for row in rows)
    assert any(named(n) for n in out_of_plane_statics.notes(found))
    assert out_of_plane_statics.panel_width(found) > out_of_plane_statics.PANEL_WIDTH   # 25 models a panel


def test_stresses_tables_figures_and_rubber_rows_have_the_new_elements():
    results = stored_study("stresses", RESULTS)
    assert [s for s in stresses.ANCF_SWEEPS if s.startswith("ancf-") and s[5:].isdigit()] == \
        ["ancf-42", "ancf-54", "ancf-78"]
    drawn = [models.describe(c) for c in stresses.profile_cases(results)]
    for element in ("42", *NEW):
        assert [d for d in drawn if d.startswith(f"{element}: ")] == [f"{element}: sri NoL 1",
                                                                      f"{element}: fbar-linear NoL 1"]
    reference = results.one("solid", mesh=stresses.REFERENCE_MESH)
    summary, _ = stresses.profile_tables(results, reference)
    assert {f"{e}: fbar-cubic NoL 3" for e in NEW} <= {row[0] for row in summary.rows}
    fig = stresses.profile_figure(results, reference, "0p1L", "x = 0.1 L")
    # the dash pattern as drawn (matplotlib reports every custom pattern as "--" otherwise)
    dashes = {line.get_label(): line._unscaled_dash_pattern for line in fig.axes[0].get_lines()}
    assert len({dashes[f"ANCF {e}: sri NoL 1"] for e in ("42", *NEW)}) == 3
    rubber = {row[0] for row in stresses.rubber_table(results).rows}
    assert {f"ANCF {e}: {t} NoL 1" for e in NEW for t in ("sri", "fbar-linear")} <= rubber
    assert named(stresses.key(results.converged("rubber-ancf"))[0])
