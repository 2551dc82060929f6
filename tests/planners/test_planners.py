import networkx as nx
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.sparse.csgraph import dijkstra

from crplan.decision.ahp import preset_weights
from crplan.decision.criteria import SectionWear
from crplan.decision.objective import MultiFitness
from crplan.errors import ParameterError
from crplan.geometry.global_environment import GlobalEnvironment
from crplan.planners import make_planner
from crplan.planners.pareto import pareto_paths
from crplan.planners.robot_plan import plan_robot
from tests.conftest import validate_path

PLANNER_NAMES = ["ga", "astar", "optimal", "optimal-relaxed", "pareto"]


def random_instance(env, data, with_wear):
    seed = data.draw(st.integers(0, 2**31 - 1))
    rng = np.random.default_rng(seed)
    start, goal = (int(x) for x in rng.integers(env.n_points, size=2))
    if data.draw(st.booleans()):
        w = preset_weights(data.draw(st.integers(1, 15)))
    else:
        w = rng.random(4)
    wear = None
    if with_wear:
        wear = SectionWear.from_counts(rng.integers(0, 5000, 2), 2000.0,
                                       rng.integers(0, 50, env.n_edges))
    return MultiFitness(env, w, env.points[goal], wear=wear), start, goal, seed


@settings(max_examples=300, deadline=None)
@given(data=st.data(), which=st.sampled_from([1, 2]), with_wear=st.booleans())
def test_no_planner_beats_the_exact_optimum(env1, env2, data, which, with_wear):
    env = env1 if which == 1 else env2
    obj, start, goal, seed = random_instance(env, data, with_wear)
    found = {}
    for name in PLANNER_NAMES:
        path = make_planner(name).plan_section(obj, start, goal,
                                               np.random.default_rng(seed)).path
        validate_path(env, path, start, goal if name in ("astar", "optimal", "pareto") else None)
        found[name] = (path, obj.evaluate(path).fitness)
    opt = found["optimal"][1]
    tol = 1e-9 * max(1.0, abs(opt))
    assert opt <= found["astar"][1] + tol
    assert found["pareto"][1] == pytest.approx(opt, rel=1e-9, abs=1e-9)
    ga_path, ga_f = found["ga"]
    if ga_path[-1] == goal:
        assert opt <= ga_f + tol
    assert found["optimal-relaxed"][1] <= ga_f + tol


@settings(max_examples=60, deadline=None)
@given(data=st.data(), which=st.sampled_from([1, 2]), with_wear=st.booleans())
def test_optimal_matches_independent_dijkstra(env1, env2, data, which, with_wear):
    env = env1 if which == 1 else env2
    obj, start, goal, _ = random_instance(env, data, with_wear)
    path = make_planner("optimal").plan_section(obj, start, goal, np.random.default_rng(0)).path
    d = dijkstra(env.to_scipy(obj.edge_weight + 1e-300), indices=start)[goal]
    g = env.to_networkx(obj.edge_weight)
    d_nx = nx.dijkstra_path_length(g, start, goal)
    eid = env.edge_ids(path[:-1], path[1:]) if len(path) > 1 else np.array([], dtype=int)
    cost = obj.edge_weight[eid].sum()
    assert cost == pytest.approx(d, abs=1e-9)
    assert cost == pytest.approx(d_nx, abs=1e-9)


def test_optimal_relaxed_is_exact_on_tiny_budget(env2):
    """Brute force every path of at most 4 genes from the start."""
    rng = np.random.default_rng(5)
    for _ in range(10):
        start, goal = (int(x) for x in rng.integers(env2.n_points, size=2))
        obj = MultiFitness(env2, rng.random(4), env2.points[goal])
        walks = [[start]]
        frontier = [[start]]
        for _ in range(3):
            frontier = [p + [int(n)] for p in frontier for n in env2.neighbours(p[-1])]
            walks += frontier
        best = min(obj.evaluate_batch(walks).fitness)
        path = make_planner("optimal-relaxed", max_genes=4).plan_section(
            obj, start, goal, rng).path
        assert len(path) <= 4
        assert obj.evaluate(path).fitness == pytest.approx(best)


def test_ga_is_deterministic_under_a_seed_and_differs_between_seeds(env1):
    g = GlobalEnvironment.uniform(env1, 2)
    w = preset_weights(15)
    ga = make_planner("ga")
    a = plan_robot(g, ga, [50, 47], [3, 14], w, seed=11)
    b = plan_robot(g, ga, [50, 47], [3, 14], w, seed=11)
    assert [s.path for s in a.sections] == [s.path for s in b.sections]
    assert a.fitness == b.fitness
    results = {tuple(tuple(s.path) for s in plan_robot(g, ga, [50, 47], [3, 14], w,
                                                       seed=k).sections) for k in range(8)}
    assert len(results) > 1


def test_start_equals_goal(env1):
    g = GlobalEnvironment.uniform(env1, 2)
    for name in PLANNER_NAMES:
        r = plan_robot(g, make_planner(name), [50, 47], [50, 47], preset_weights(1), seed=1)
        assert [s.path for s in r.sections] == [[50], [47]]
        assert r.fitness == 0 and r.reached


def test_worn_segment_is_avoided_when_mechanical_damage_is_prioritised(env2):
    """Hand-built: 30 -> 32 straight along motor 1 (two edges), or around. Wear the
    straight segments hard and prioritise mechanical damage: the path must go round."""
    obj_plain = MultiFitness(env2, preset_weights(3), env2.points[32])
    plain = make_planner("optimal").plan_section(obj_plain, 30, 32, np.random.default_rng(0))
    assert plain.path == [30, 31, 32]
    seg = np.zeros(env2.n_edges)
    seg[env2.edge_ids([30, 31], [31, 32])] = 500
    wear = SectionWear.from_counts(np.zeros(2), 0.0, seg)
    for name in ("optimal", "astar"):
        obj = MultiFitness(env2, preset_weights(3), env2.points[32], wear=wear)
        path = make_planner(name).plan_section(obj, 30, 32, np.random.default_rng(0)).path
        validate_path(env2, path, 30, 32)
        assert 31 not in path or (30, 31) not in zip(path, path[1:])
        assert obj.evaluate(path).fitness < obj.evaluate([30, 31, 32]).fitness


def test_ga_never_returns_invalid_and_may_stop_short(env1):
    g = GlobalEnvironment.uniform(env1, 2)
    short = 0
    for seed in range(20):
        r = plan_robot(g, make_planner("ga"), [50, 47], [3, 14], preset_weights(1), seed=seed)
        assert r.valid
        short += not r.reached
    assert short > 0  # as in the paper's Fig. A1


def test_ga_repair_reaches_the_goal(env1):
    g = GlobalEnvironment.uniform(env1, 2)
    for seed in range(5):
        r = plan_robot(g, make_planner("ga", repair_to_goal=True), [50, 47], [3, 14],
                       preset_weights(1), seed=seed)
        assert r.reached and r.valid


def test_goal_point_planning(env1):
    g = GlobalEnvironment.uniform(env1, 2)
    r = plan_robot(g, make_planner("optimal"), [50, 47], None, preset_weights(7),
                   goal_point=[100, 50, 150])
    idx = tuple(s.goal for s in r.sections)
    assert idx in [i for i, _, _ in g.nearest([100, 50, 150], 5)]
    assert r.tip_error == pytest.approx(np.linalg.norm(g.tip(idx) - [100, 50, 150]))


def test_pareto_front_is_non_dominated(env1):
    seg = np.random.default_rng(2).integers(0, 30, env1.n_edges)
    wear = SectionWear.from_counts(np.array([100, 900]), 500.0, seg)
    obj = MultiFitness(env1, [1, 1, 1, 1], env1.points[3], wear=wear)
    front = pareto_paths(obj, 50, 3)
    vecs = np.array([v for _, v in front])
    assert len(front) >= 2
    for i, a in enumerate(vecs):
        for j, b in enumerate(vecs):
            if i != j:
                assert not (np.all(b <= a) and np.any(b < a))
    for p, v in front:
        validate_path(env1, p, 50, 3)
        assert obj.evaluate(p).criteria["distance"] == pytest.approx(v[0])


def test_bad_planner_parameters():
    with pytest.raises(ParameterError, match="population 1"):
        make_planner("ga", population=1)
    with pytest.raises(ParameterError, match="mutation_rate 2"):
        make_planner("ga", mutation_rate=2)
    with pytest.raises(ParameterError, match="planner 'dfs'"):
        make_planner("dfs")
    with pytest.raises(ParameterError, match="no parameter .speed."):
        make_planner("astar", speed=3)
