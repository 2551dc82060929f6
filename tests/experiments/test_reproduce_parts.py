"""The pieces of ``crplan reproduce`` added for issues 15 and 17: F by criterion, the
paired lifetime comparison, the Figs. 19-20 shares, the constant-curvature task."""

import numpy as np
import pytest

from crplan.experiments import paper as P


@pytest.mark.parametrize("profile", ["default", "paper"])
def test_breakdown_sums_to_f_per_row(profile):
    from crplan.experiments.breakdown import breakdown_rows, criterion_names

    raw = P.unit_table4(2, 2, (0, 1), profile)
    rows = breakdown_rows(raw, profile)
    assert len(rows) == 30 and criterion_names(rows) == [
        "distance", "motor", "mechanical", "accuracy"]
    for row, r in zip(rows[::2], raw):  # A*'s row: F is the planner's own
        assert row["F"] == pytest.approx(r["astar"], rel=1e-12)
    for r in rows:
        parts = sum(v for k, v in r.items() if k not in (
            "profile", "environment", "sections", "combination", "planner", "F"))
        assert parts == pytest.approx(r["F"], rel=1e-9), r
    if profile == "paper":  # the motor history is a part of its own
        assert all(r["robot constant"] > 0 for r in rows)


def test_fitness_parts_are_weighted_criteria():
    from crplan.decision.ahp import preset_weights
    from crplan.geometry.environments import build_environment
    from crplan.geometry.global_environment import GlobalEnvironment
    from crplan.planners import make_planner
    from crplan.planners.robot_plan import plan_robot

    env = build_environment(1)
    w = preset_weights(7)
    res = plan_robot(GlobalEnvironment.uniform(env, 2), make_planner("astar"), [50, 47],
                     [3, 14], w, seed=0)
    parts = P.fitness_parts(res, w, 2.5, env)
    raw = {k: sum(s.criteria[k] for s in res.sections) for k in res.sections[0].criteria}
    assert parts["motor"] == pytest.approx(w[1] * raw["motor"])
    assert parts["robot constant"] == 2.5 and parts["F"] == pytest.approx(res.fitness + 2.5)


def test_paired_lifetime_comparison_against_scipy():
    from scipy.stats import wilcoxon

    from crplan.experiments.resilience import paired_comparison

    a = {s: {"tasks_to_maintenance": t, "tasks": 100} for s, t in enumerate(
        [50, 61, 70, 58, 90, None])}
    b = {s: {"tasks_to_maintenance": t, "tasks": 100} for s, t in enumerate(
        [40, 60, 52, 58, 71, 80])}
    r = paired_comparison("a", "b", a, b, np.random.default_rng(0))
    d = np.array([10, 1, 18, 0, 19, 20])  # not due within 100 tasks counts as 100
    assert r["mean_difference_tasks"] == pytest.approx(d.mean())
    assert (r["seeds_longer"], r["seeds_shorter"]) == (5, 0)
    assert r["wilcoxon_p"] == pytest.approx(wilcoxon(d).pvalue)
    assert r["sign_test_p"] == pytest.approx(P.sign_test(5, 0))
    assert r["ci95_low"] <= d.mean() <= r["ci95_high"]
    assert r["verdict"] == "no difference shown (p >= 0.05)"  # 5 of 6 with a tie: p 0.06
    same = paired_comparison("a", "b", b, b, np.random.default_rng(0))
    assert same["wilcoxon_p"] == 1.0 and same["mean_difference_tasks"] == 0


def test_outcome_shares_per_seed_and_bootstrap_against_scipy():
    from scipy.stats import bootstrap

    from crplan.experiments.reproduce import _outcome_shares

    rng = np.random.default_rng(3)
    units = []
    for seed in range(8):
        for c in (1, 2):
            a = int(rng.integers(0, 11))
            g = int(rng.integers(0, 11 - a))
            units.append({"environment": 1, "sections": 2, "combination": c, "seed": seed,
                          "astar_better": a, "ga_better": g, "equal": 10 - a - g,
                          "astar_better_reached": a, "ga_better_reached": 0,
                          "equal_reached": 0})
    (row,) = _outcome_shares(units, "default", 10)
    per_seed = [sum(u["astar_better"] for u in units if u["seed"] == s) / 20 for s in range(8)]
    assert row["astar_better_share"] == pytest.approx(np.mean(per_seed))
    ref = bootstrap((per_seed,), np.mean, confidence_level=0.95, n_resamples=20000,
                    method="percentile", random_state=0).confidence_interval
    width = ref.high - ref.low
    assert abs(row["astar_better_ci95_low"] - ref.low) < 0.15 * width
    assert abs(row["astar_better_ci95_high"] - ref.high) < 0.15 * width
    a = sum(u["astar_better"] for u in units)
    g = sum(u["ga_better"] for u in units)
    assert row["sign_test_p"] == pytest.approx(P.sign_test(a, g))


def test_cc_task_at_the_paper_start_and_goal_motor_positions():
    from crplan.geometry.environments import build_environment

    start, goal = P.task_endpoints("cc")
    rigid, cc = build_environment(1), build_environment("cc")
    steps, points = rigid.motor_pairs()
    for ours, theirs in zip(start + goal, P.START + P.GOAL):
        pairs = steps[np.all(points == rigid.points[theirs], axis=1)]
        assert (cc.grid_coordinates[ours] * 70).tolist() == pairs[0].tolist()
    assert P.task_endpoints(2) == (P.START, P.GOAL)
