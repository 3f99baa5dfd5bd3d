"""The reports of the cantilever, convergence, cost and elements studies name and draw every
richer element (42, 54, 78 coordinates: studies.reports.models.RICHER).

Each study is read from its committed records, with those of the warping (54) and cubic (78) sections
(SPEC 12) among them.  Nothing is written and no solver runs.
"""
from __future__ import annotations

from pathlib import Path

import pytest

from studies.reports import cantilever, convergence, cost, elements, models, plots
from studies.reports.reference import from_file
from studies.reports.reporting import stored_study

RESULTS = Path(__file__).resolve().parent.parent / "results"
NEW = ("54", "78")
@pytest.fixture(scope="module")
def reference():
    found = from_file("neo-hookean")
    if found is None:
        pytest.skip("no converged solid reference in results/reference/")
    return found


@pytest.fixture(autouse=True)
def _close_figures():
    yield
    plots.plt.close("all")


def legend(fig) -> dict:
    """``{label: marker}`` of every curve drawn in the figure's panels."""
    return {line.get_label(): line.get_marker() for ax in fig.axes for line in ax.get_lines()}


def test_the_cantilever_tabulates_and_draws_a_row_per_element():
    results = stored_study("cantilever", RESULTS)
    assert cantilever.SWEEPS == {"ancf": "24", "ancf-42": "42", "ancf-54": "54", "ancf-78": "78"}
    refs = cantilever.references(results)
    table, shown = cantilever.tip_table(results, refs)
    for element in models.RICHER:
        rows = [row for row in table.rows if row[0] == element]
        assert len(rows) == 36 and all(row[-1] == "converged" for row in rows)   # 2 materials x 6 x 3
    note = cantilever.element_key(models.element(case) for case in shown)[0]
    assert "54 the warping section (SPEC 12), 78 the cubic section (SPEC 12)" in note
    assert cantilever.element_key(["24"]) == []
    assert list(cantilever.drawn_sweeps(results).values()) == ["24", *models.RICHER]
    titles = [ax.get_title() for ax in cantilever.error_figure(results, refs).axes if ax.get_title()]
    assert [t for t in titles if t.startswith("NH:")] == [
        f"NH: {e}-coordinate element, 48 el. per layer" for e in ("24", *models.RICHER)]


def test_the_convergence_tables_and_figures_have_every_richer_element(reference):
    results = stored_study("convergence", RESULTS)
    titles = convergence.table_titles()
    for element in models.RICHER:
        assert models.ELEMENT_NAMES[element] in titles[f"elements-{element}"]
        assert models.ELEMENT_NAMES[element] in titles[f"layers-{element}"]
        table, _ = convergence.ancf_table(results, f"layers-{element}", reference, titles[f"layers-{element}"])
        assert len(table.rows) == 18 and {row[-1] for row in table.rows} == {"converged"}
    drawn = legend(convergence.elements_figure(results, reference))
    for element in models.RICHER:
        assert drawn[f"{element}: layers 1"] == plots.RICHER_LOOKS[element][1]
    assert drawn["layers 3"] == plots.MARKERS[3]
    for element in NEW:
        fig = convergence.richer_figure(results, reference, element)
        assert fig.axes[0].get_title() == f"{element}-coordinate element, one layer"
        assert legend(fig)[f"{element}: fbar-cubic"] == plots.RICHER_LOOKS[element][1]


def test_the_cost_markers_are_the_elements_own():
    assert cost.ancf_marker("24", 3) == {"marker": plots.MARKERS[3]}
    assert cost.ancf_marker("42", 3) == {"marker": "*"}                     # the star, as ever
    for element in models.RICHER:
        assert cost.ancf_marker(element, 2)["marker"] == plots.RICHER_LOOKS[element][1]
    # the warping section's diamond is NoL 4's too: its points are edged to tell them apart
    shared = [e for e in models.RICHER if plots.RICHER_LOOKS[e][1] in plots.MARKERS.values()]
    assert all(cost.ancf_marker(e, 1).get("markeredgecolor") == "black" for e in shared)
    rows = [{"kind": "ANCF sri", "element": e, "layers": n} for e, n in (("24", 3), ("78", 1), ("24", 1), ("54", 1))]
    rows.append({"kind": "solid q2-q1"})
    assert [text for _, text in cost.marker_key(rows)] == [
        "ANCF NoL 1", "ANCF NoL 3", "ANCF 54-coordinate element", "ANCF 78-coordinate element"]


def test_the_cost_figure_draws_the_new_elements(reference):
    rows, _ = cost.points(stored_study("cost", RESULTS), reference)
    quadratic = next(r for r in rows if r.get("element") == "42")
    rows += [{**quadratic, "element": e, "label": quadratic["label"].replace("42: ", f"{e}: "), "pareto": False}
             for e in NEW]
    drawn = legend(cost.figure(rows, reference))
    for element in models.RICHER:
        assert drawn[f"ANCF {element}-coordinate element"] == plots.RICHER_LOOKS[element][1]


def test_the_claim_compares_one_layer_of_every_richer_element(reference):
    names = [m.name for m in elements.RICHER_MODELS]
    assert names == [f"{e}: {t} NoL 1" for e in models.RICHER for t in ("sri", "fbar-linear")]
    assert [m.name for m in elements.MODELS[:len(names)]] == names
    static = elements.static_rows(stored_study("elements", RESULTS), reference)
    assert all(set(names) <= set(values) for _, values in static)      # coordinates, wall time, error
    table = elements.claim_table(static)
    assert table.header[1:len(names) + 1] == names and "42, 54, 78 coordinates" in table.title
    key = elements.richer_key()
    assert "`54: ...` one layer of the warping section (SPEC 12)" in key
    assert "`78: ...` one layer of the cubic section (SPEC 12)" in key
