import numpy as np
import pytest

from crplan.cli.main import main
from crplan.experiments.lifetime import Setting, gini, simulate
from crplan.experiments.simulation import random_goals, twin_robot


def test_gini_by_hand():
    assert gini(np.array([1, 1, 1, 1])) == 0
    assert gini(np.array([0, 0, 0, 4])) == pytest.approx(0.75)
    assert gini(np.array([0, 0])) == 0
    assert gini(np.array([1, 3])) == pytest.approx(0.25)


def test_simulation_is_deterministic_under_a_seed():
    s = Setting("ga", (0.25, 0.25, 0.25, 0.25))
    a = simulate(2, 2, s, 30, seed=4)
    b = simulate(2, 2, s, 30, seed=4)
    c = simulate(2, 2, s, 30, seed=5)
    drop = ("seconds_per_task",)
    assert {k: v for k, v in a.items() if k not in drop} == {
        k: v for k, v in b.items() if k not in drop}
    assert a["traversals"] != c["traversals"]


def test_wear_totals_equal_the_executed_paths(tmp_path):
    db = str(tmp_path / "life.db")
    r = simulate(1, 2, Setting("astar", (0.083, 0.083, 0.75, 0.083)), 25, seed=2, db=db)
    from crplan.wear.store import WearStore

    with WearStore.open(db) as store:
        name = store.robots()[0].name
        moves = store.moves(name)
        assert len(moves) == 25
        assert store.motor_steps(name).tolist() == r["motor_steps"]
        from crplan.geometry.environments import build_environment
        from crplan.robot import Robot

        env = Robot.section_graph(build_environment(1))  # the robot's motor states
        for k in range(2):
            t = np.zeros(env.n_edges, dtype=int)
            for m in moves:
                p = m["paths"][k]
                if len(p) > 1:
                    np.add.at(t, env.edge_ids(p[:-1], p[1:]), 1)
            assert t.tolist() == r["traversals"][k]
            assert store.segment_traversals(name, k, env).tolist() == t.tolist()
        # each next task starts at the previous goal
        for prev, nxt in zip(moves, moves[1:]):
            assert [p[-1] for p in prev["paths"]] == [p[0] for p in nxt["paths"]]


def test_metrics_by_hand_on_a_tiny_run():
    """Three tasks on Environment 2 with the shortest path: compute every metric here."""
    genv = twin_robot(2, 1).environment
    goals = [(31,), (32,), (31,)]
    r = simulate(2, 1, Setting("optimal", (1, 0, 0, 0)), 3, goals=goals, segment_limit=2)
    env = genv.sections[0]
    # straight up 30 -> 31 -> 32 -> 31: edges 30-31 once, 31-32 twice
    e1, e2 = env.edge_ids([30, 31], [31, 32])
    t = np.zeros(env.n_edges, dtype=int)
    t[e1], t[e2] = 1, 2
    assert r["traversals"][0] == t.tolist()
    assert r["max_segment_wear"] == 2
    assert r["mean_segment_wear"] == pytest.approx(3 / env.n_edges)
    assert r["segment_wear_gini"] == pytest.approx(gini(t))
    assert r["tasks_to_maintenance"] == 3  # the segment 31-32 reaches 2 at the third task
    assert r["motor_steps"] == [[4 * 70 - 70, 0]]  # 3 activations of motor 1
    assert r["motor_balance"] is None  # motor 2 never moved
    assert r["mean_extra_distance"] == pytest.approx(0)
    assert r["distinct_path_ratio"] is None  # no start/goal pair repeats


def test_prioritising_mechanical_damage_lowers_max_wear():
    goals = random_goals(twin_robot(2, 2).environment, 300, np.random.default_rng(1))
    dist = simulate(2, 2, Setting("optimal", (1, 0, 0, 0)), 300, goals=goals)
    mech = simulate(2, 2, Setting("optimal", (0.083, 0.083, 0.75, 0.083)), 300, goals=goals)
    assert mech["max_segment_wear"] < dist["max_segment_wear"]
    spread = simulate(2, 2, Setting("wear-spreading", (1, 0, 0, 0)), 300, goals=goals)
    assert spread["max_segment_wear"] < dist["max_segment_wear"]


def test_lifetime_cli(tmp_path, capsys):
    import json

    code = main(["lifetime", "--env", "2", "--tasks", "20", "--planner", "astar", "--preset",
                 "3", "--json", "--no-progress"])
    data = json.loads(capsys.readouterr().out)
    assert code == 0
    assert set(data) == {"tasks", "tasks_run", "tasks_to_maintenance", "max_segment_wear",
                         "mean_segment_wear", "segment_wear_gini", "motor_steps",
                         "motor_balance", "distinct_path_ratio", "mean_extra_distance",
                         "fitness_mean", "seconds_per_task"} | (
        {"maintenance_note"} if data["tasks_to_maintenance"] is None else set())
    out = tmp_path / "cmp"
    code = main(["lifetime", "compare", "--env", "2", "--tasks", "20", "--out", str(out),
                 "--setting", "optimal:1,0,0,0:shortest", "--setting", "wear-spreading",
                 "--no-progress"])
    assert code == 0
    for name in ("lifetime.csv", "lifetime.json", "wear_over_time.png", "wear_maps.png",
                 "motor_usage.png"):
        assert (out / name).stat().st_size > 0
    assert main(["lifetime", "--tasks", "0"]) == 2
    assert main(["lifetime", "compare", "--setting", "dfs"]) == 2
