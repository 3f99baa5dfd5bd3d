"""The report logic of benchmarks/solver_goals.py on made-up measurements (the
measurements themselves are the benchmark's, recorded in results/ancf/)."""
from benchmarks import solver_goals as goals


def row(run, wall, mm, converged=True, steps=100, rejected=0):
    profile = {"iterations": 10, "element_calls": 10, "factorizations": 10, "total_ms": 1.0,
               "element_ms": 0.5, "linear_ms": 0.3, "rest_ms": 0.2}
    return {"run": run, "converged": converged, "steps": steps, "rejected": rejected, "newton": 200,
            "wall_s": wall, "xy_mm_1s": mm, "z_mm": 0.0, "profile": profile}


def case(name, rows, out_of_plane=False):
    return {"case": name, "dofs": 100, "out_of_plane": out_of_plane, "reference": {"steps": 8000, "wall_s": 99.0},
            "rows": rows}


def test_the_cheapest_setting_must_hold_for_every_model_in_its_plane():
    data = {"rubber (scene)": case("rubber (scene)", [row("scene defaults", 1.0, 0.5), row("GA rtol 1e-5", 2.0, 0.2)]),
            "rubber-ss": case("rubber-ss", [row("scene defaults", 1.0, 12.0), row("GA rtol 1e-5", 3.0, 0.9)])}
    assert goals.cheapest_within(data, "rubber_cantilever") == ("GA rtol 1e-5", 5.0, 0.9)
    # a model that leaves its plane is not judged, its cost still counts
    data["rubber-ss"]["out_of_plane"] = True
    assert goals.cheapest_within(data, "rubber_cantilever") == ("scene defaults", 2.0, 0.5)
    # costs within 10 % are equal: the closer one is taken
    data["rubber (scene)"]["rows"].append(row("Radau rtol 1e-4", 2.1, 0.1))
    data["rubber-ss"]["rows"].append(row("Radau rtol 1e-4", 0.1, 0.3))
    assert goals.cheapest_within(data, "rubber_cantilever") == ("Radau rtol 1e-4", 2.2, 0.1)
    del data["rubber (scene)"]["rows"][-1], data["rubber-ss"]["rows"][-1]
    # a run that stopped does not qualify
    data["rubber (scene)"]["rows"][0]["converged"] = False
    assert goals.cheapest_within(data, "rubber_cantilever")[0] == "GA rtol 1e-5"


def test_no_setting_within_the_accuracy_is_said_so():
    data = {"pendulum (scene)": case("pendulum (scene)", [row("scene defaults", 1.0, 5.0)])}
    assert goals.cheapest_within(data, "pendulum") is None
    report = goals.markdown({"accuracy": {**data, "provenance": None}})
    assert "| pendulum | pendulum (scene) | none of the ladder |" in report
    assert "| pendulum (scene) | scene defaults | 100 | 0 | 200 | 1.0 | 5.00 | 0.00 |" in report


def test_the_radau_goal_needs_fewer_steps_at_the_looser_tolerance():
    radau = [row("Radau rtol 1e-3", 5.0, 0.2, steps=300), row("Radau rtol 1e-4", 6.0, 0.2, steps=280),
             row("Radau rtol 1e-5", 7.0, 0.2, steps=260)]
    data = {"accuracy": {"rubber-ss": case("rubber-ss", [row("scene defaults", 7.0, 12.0),
                                                         row("GA fixed 0.25 ms", 9.0, 0.7)] + radau),
                         "pendulum-3": case("pendulum-3", [row("scene defaults", 4.0, 0.8)])}}
    rows = {key: (measured, met) for key, measured, met in goals.goal_rows(data)}
    assert rows["rubber_radau"][1] is False                    # 300 steps at 1e-3 > 280 at 1e-4
    assert "300, 280, 260" in rows["rubber_radau"][0] and "GA within 1 mm: 9.0 s" in rows["rubber_radau"][0]
    assert rows["pendulum"] == ("scene defaults: 4.0 s at 0.80 mm", False)   # within 1 mm, not < 3 s
    assert rows["rubber_defaults"][1] is False


def machine(factor):
    """A section's machine factor as solver_goals stores it (measured before and after its run)."""
    return {"factor": factor, "start": factor, "end": factor, "figures": []}


def test_a_wall_time_goal_is_scaled_by_how_much_faster_this_machine_runs_the_goals_commit():
    data = {"accuracy": {"pendulum-3": case("pendulum-3", [row("scene defaults", 2.0, 0.8)])}}
    met = {key: met for key, _, met in goals.goal_rows(data)}
    assert met["pendulum"] is True                             # 2.0 s < 3 s on the goals' machine
    data["accuracy"]["machine"] = machine(3.0)
    met = {key: met for key, _, met in goals.goal_rows(data)}
    assert met["pendulum"] is False                            # here 3x as fast: the bound is 1 s
    report = goals.markdown(data)
    assert "| pendulum NoL 3, 16 elements, 1 s within 1 mm | 14-20 s | scene defaults: 2.0 s at 0.80 mm | " \
           "< 3 s | < 1 s | no |" in report


def test_each_goal_is_scaled_by_the_factor_measured_with_its_own_section():
    statics = {"table1_3layer": {"wall_time_s": 0.2, "setup_s": 0.02, "newton_iterations": 35, "dofs": 1440,
                                 "profile": row("", 0, 0)["profile"]},
               "table1_all": {"wall_time_s": 5.0, "cases": []}, "machine": machine(2.0)}
    data = {"statics": statics, "accuracy": {"pendulum-3": case("pendulum-3", [row("scene defaults", 1.2, 0.8)])}}
    met = {key: met for key, _, met in goals.goal_rows(data)}
    # statics at factor 2: 0.2 s < 0.15 s no, 5 s < 3 s no; the pendulum's section has no factor: 1.2 s < 3 s
    assert (met["table1_3layer"], met["table1_all"], met["pendulum"]) == (False, False, True)
    report = goals.markdown(data)
    assert "| 3-layer static Table-1 cantilever | 1.0-1.4 s | 0.20 s (35 Newton, set-up 0.02 s) | < 0.3 s | " \
           "< 0.15 s | no |" in report
    assert "| < 3 s | not scaled | yes |" in report
    assert "| accuracy | not measured with it: its goals are not scaled | | |" in report
    data["accuracy"]["machine"] = {"factor": 2.5, "start": 2.2, "end": 2.8, "figures": []}
    assert not {key: met for key, _, met in goals.goal_rows(data)}["pendulum"]      # 1.2 s > 3 / 2.5 s
    assert "| accuracy | 2.20 | 2.80 | 2.50 |" in goals.markdown(data)


def test_the_machine_factor_is_the_median_ratio_of_the_goals_figures_to_their_remeasurement():
    from benchmarks import baseline_commit
    figures = {"table1_3layer": 0.4, "table1_all": 29.0 / 2.5, "ga_iteration": 3.0}   # ratios 3, 2.5, 3
    assert abs(baseline_commit.machine_factor({"figures": figures}) - 3.0) < 1e-12


def test_a_planar_model_that_leaves_its_plane_by_more_than_the_accuracy_does_not_qualify():
    loose, tight = row("Radau rtol 1e-3", 1.0, 0.2), row("Radau rtol 1e-4", 1.05, 0.3)
    loose["z_mm"], tight["z_mm"] = 1.3, 0.3              # the reference's Z is zero: Z is an error
    data = {"rubber-ss": case("rubber-ss", [loose, tight])}
    assert goals.cheapest_within(data, "rubber_cantilever") == ("Radau rtol 1e-4", 1.05, 0.3)
    # where the reference itself leaves the plane its Z is not judged, the in-plane distance is
    assert goals.error_mm(case("pendulum-3", [], out_of_plane=True), loose) == 0.2


def test_the_factor_of_a_run_pools_the_ratios_measured_before_and_after_it():
    from benchmarks import baseline_commit
    before = {"figures": {"table1_3layer": 0.4, "table1_all": 14.5, "ga_iteration": 3.0}}   # ratios 3, 2, 3
    after = {"figures": {"table1_3layer": 0.6, "table1_all": 29.0, "ga_iteration": 4.5}}    # ratios 2, 1, 2
    assert abs(baseline_commit.pooled_factor([before, after]) - 2.0) < 1e-12     # median of 3, 3, 2, 2, 2, 1


def test_the_radau_goal_is_judged_for_each_stage_iteration():
    simplified = [row("Radau rtol 1e-3", 2.0, 0.2, steps=300), row("Radau rtol 1e-4", 2.1, 0.2, steps=280),
                  row("Radau rtol 1e-5", 2.2, 0.2, steps=260)]
    full = [row("Radau full rtol 1e-3", 3.0, 1.2, steps=90, rejected=8),
            row("Radau full rtol 1e-4", 3.5, 1.1, steps=100, rejected=9),
            row("Radau full rtol 1e-5", 4.0, 0.6, steps=120, rejected=5)]
    rows = [row("scene defaults", 2.0, 0.3), row("GA fixed 0.25 ms", 9.0, 0.7)] + simplified + full
    data = {"accuracy": {"rubber-ss": case("rubber-ss", rows)}}
    measured, met = {key: (m, ok) for key, m, ok in goals.goal_rows(data)}["rubber_radau"]
    # the simplified rungs take more steps at the looser tolerance; the full ones fewer, their
    # cheapest within 1 mm (rtol 1e-5) cost less than generalized-alpha and reject 4 %
    assert met is True
    assert "simplified, steps from the loosest rtol on: 300, 280, 260" in measured
    assert "Radau full rtol 1e-5: 4.0 s at 0.60 mm, 4 % rejected; full, steps from the loosest rtol on: 90, 100, 120" \
        in measured
    full[2]["wall_s"] = 9.5                                      # dearer than generalized-alpha: not met
    assert not {key: ok for key, _, ok in goals.goal_rows(data)}["rubber_radau"]
