"""The reports of the dynamic studies (rubber, whip, pendulum, dynamic_cost) name and draw every
richer element.

Each study is read from its committed records, with those of the warping (54) and cubic (78) sections
(SPEC 12) among them; these reports read each other's studies beside their own, in the same
results folder.  Nothing is written and no solver runs.
"""
from __future__ import annotations

from pathlib import Path


from studies.reports import dynamic_cost, models, pendulum, plots, rubber, whip
from studies.reports.reporting import stored_study
from studies.runner.definition import load_study

ROOT = Path(__file__).resolve().parent.parent
RESULTS = ROOT / "results"
NEW = ("54", "78")


def labels(fig) -> dict:
    """Every line of a figure: its label -> the line."""
    return {line.get_label(): line for ax in fig.axes for line in ax.get_lines()}


def test_rubber_tables_convergence_and_figure_have_every_richer_element():
    study = load_study("rubber")
    declared = {s.name for s in study.sweeps}
    assert set(rubber.ANCF_SWEEPS) <= declared and rubber.ANCF_SWEEPS[1:] == ("ancf-42", "ancf-54", "ancf-78")
    assert {sweeps[0] for sweeps, _ in rubber.CONVERGENCE.values()} <= declared
    results = stored_study("rubber", RESULTS)
    ancf, solids = rubber.runs(results)
    names = {f"ANCF {e}: {t} NoL 1" for e in models.RICHER for t in ("sri", "fbar-linear")}
    assert names <= {run.label for run in ancf}
    assert names <= {row[0] for row in rubber.table(ancf, solids).rows}
    for element in models.RICHER:
        found = rubber.convergence_models(results, f"convergence_{element}")
        assert [(label, len(cases)) for label, cases in found] == [
            (f"ANCF {element}: sri NoL 1", 3), (f"ANCF {element}: fbar-linear NoL 1", 3)]
    assert rubber.CONVERGENCE["convergence_54"][1] == "the warping section (SPEC 12)"
    drawn = labels(rubber.figure(ancf, solids[:1]))
    assert drawn["ANCF 54: sri NoL 1"].get_linewidth() == 2.0
    # each element its own dash pattern (matplotlib reports every custom pattern as "--")
    assert len({tuple(drawn[f"ANCF {e}: sri NoL 1"]._unscaled_dash_pattern[1]) for e in models.RICHER}) == 3


def test_whip_seeds_every_richer_element_beside_its_twin_and_draws_it_in_the_richer_panel():
    found = whip.pairs(stored_study("whip", RESULTS))
    twins = {label: plain and models.element(plain.case) for label, _, plain in found}
    for element in NEW:
        for treatment in ("sri", "fbar-linear"):
            assert twins[f"ANCF {element}: {treatment} NoL 1"] == element   # its twin: rubber's ancf-<element>
    rows = {(row[0], row[1]) for row in whip.table(found).rows}
    assert ("ANCF 78: fbar-linear NoL 1", "none") in rows and ("ANCF 54: sri NoL 1", "1e-6 rad") in rows
    fig = whip.figure(found)
    plain_panel, richer_panel = ({line.get_label(): line for line in ax.get_lines()} for ax in fig.axes[:2])
    for element in models.RICHER:
        line = richer_panel[f"ANCF {element}: sri NoL 1, seeded"]
        assert line.get_marker() == plots.RICHER_LOOKS[element][1]
        assert not any(label.startswith(f"ANCF {element}:") for label in plain_panel)
    assert "solid q2-q1 60x2x2, seeded" in plain_panel and "solid q2-q1 60x2x2, seeded" in richer_panel
    shown = [label for label, _, _ in found]
    assert sorted(label for _, elements in whip.PANELS for label, _, _ in whip.in_panel(found, elements)
                  if not label.startswith("solid")) == sorted(s for s in shown if not s.startswith("solid"))
    for ax in fig.axes[:2]:                      # no two pairs of a panel share a colour
        colours = {line.get_label().rsplit(", ", 1)[0]: line.get_color() for line in ax.get_lines()
                   if line.get_label() != "1 mm"}
        assert len(set(colours.values())) == len(colours)


def test_pendulum_tables_name_and_figures_draw_every_richer_element():
    results = stored_study("pendulum", RESULTS)
    table, shown = pendulum.table(results, ["NH"])
    status = {row[1]: row[-1] for row in table.rows}
    for element in NEW:
        assert status[f"ANCF {element}-sri-1"] == status[f"ANCF {element}-fbar-linear-1"] == "converged"
    key = pendulum.label_key(shown)[0]
    assert "`54-...`: one layer of the warping section (SPEC 12)" in key and "`78-...`: one layer of the cubic" in key
    assert pendulum.label_key([c for c in shown if models.element(c) == "24"]) == []
    fig = pendulum.panels(results, ["NH"], pendulum._line_at, "J", "y (m)")
    drawn = labels(fig)
    assert drawn["ANCF 78-sri-1"].get_marker() == plots.RICHER_LOOKS["78"][1]
    solid = next(line for name, line in drawn.items() if name.startswith("solid"))
    assert solid.get_color() == plots.SOLID["color"] and solid.get_marker() in ("None", None, "")


def test_dynamic_cost_points_and_legend_have_every_richer_element():
    results = stored_study("dynamic_cost", RESULTS)
    for scene, treatments in (("rubber_cantilever", ("sri", "fbar-linear")), ("pendulum", ("sri",))):
        rows, unusable, _ = dynamic_cost.points(results, scene)
        named = {dynamic_cost.legend_name(r): dynamic_cost.point_style(r)["marker"] for r in rows + unusable
                 if r["kind"] != "solid"}
        for element in models.RICHER:
            for treatment in treatments:
                assert named[f"{element}: {treatment}"] == plots.RICHER_LOOKS[element][1]
        assert "ANCF sri, NoL 1" in named and named["ANCF sri, NoL 1"] == plots.MARKERS[1]
