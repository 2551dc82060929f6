"""The compiled code paths against straightforward implementations on the same inputs."""

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from crplan.decision.ahp import preset_weights
from crplan.decision.criteria import SectionWear
from crplan.decision.objective import MultiFitness
from crplan.geometry.environments import build_environment
from crplan.geometry.section import SectionParameters

# loaded, so that even small workspaces search compiled (graph_search.kernels_pay_off):
# the twins compared here are really the compiled and the plain-Python ones
from crplan.planners import (
    kernels,  # noqa: F401
    make_planner,
)
from tests.conftest import validate_path

ENVS = {(k, m): build_environment(k, SectionParameters(steps_per_move=m))
        for k in (1, 2) for m in (70, 35, 14)}


@settings(max_examples=80, deadline=None)
@given(key=st.sampled_from(sorted(ENVS)), seed=st.integers(0, 2**31 - 1),
       with_wear=st.booleans())
def test_compiled_planners_match_plain_python(key, seed, with_wear):
    env = ENVS[key]
    rng = np.random.default_rng(seed)
    s, g = (int(x) for x in rng.integers(env.n_points, size=2))
    wear = (SectionWear.from_counts(rng.integers(0, 900, 2), 400.0,
                                    rng.integers(0, 40, env.n_edges)) if with_wear else None)
    obj = MultiFitness(env, preset_weights(int(rng.integers(1, 16))), env.points[g], wear=wear)
    for name in ("astar", "optimal"):
        fast = make_planner(name).plan_section(obj, s, g, rng).path
        slow = make_planner(name, compiled=False).plan_section(obj, s, g, rng).path
        validate_path(env, fast, s, g)
        assert obj.evaluate(fast).fitness == pytest.approx(obj.evaluate(slow).fitness,
                                                           rel=1e-12, abs=1e-9)
        if name == "astar":  # same priorities, same FIFO ties: the very same path
            assert fast == slow


def test_optimal_heuristic_is_admissible_in_environment_2():
    """The hop bound is exact in the diamond: with unit costs, A* cost equals BFS hops."""
    from scipy.sparse.csgraph import shortest_path

    env = ENVS[(2, 35)]
    obj = MultiFitness(env, [0, 1, 1, 0], env.points[0])
    hops = shortest_path(env.to_scipy(np.ones(env.n_edges)), unweighted=True, indices=0)
    for g in range(0, env.n_points, 37):
        path = make_planner("optimal").plan_section(obj, 0, g, np.random.default_rng()).path
        assert len(path) - 1 == hops[g]


def test_waypoint_ga_reaches_the_goal_and_never_beats_the_optimum():
    for key in ((1, 14), (2, 14)):
        env = ENVS[key]
        rng = np.random.default_rng(3)
        for _ in range(5):
            s, g = (int(x) for x in rng.integers(env.n_points, size=2))
            obj = MultiFitness(env, preset_weights(15), env.points[g])
            r = make_planner("ga-waypoints").plan_section(obj, s, g, np.random.default_rng(1))
            validate_path(env, r.path, s, g)
            opt = make_planner("optimal").plan_section(obj, s, g, rng).path
            assert obj.evaluate(opt).fitness <= obj.evaluate(r.path).fitness + 1e-9
            again = make_planner("ga-waypoints").plan_section(obj, s, g,
                                                              np.random.default_rng(1))
            assert again.path == r.path


@pytest.fixture()
def arc_layout(monkeypatch):
    """Searches run on the arc-order copy of the graph even in small environments, from
    fresh workspaces whose heaps start tiny (so the grow-and-rerun path runs too)."""
    from crplan.planners import graph_search

    monkeypatch.setattr(graph_search, "LAYOUT_MIN_POINTS", 0)
    monkeypatch.setattr(graph_search, "HEAP_START", 1)  # below the root and sentinel
    monkeypatch.setattr(graph_search, "_WORKSPACES", __import__("threading").local())
    return graph_search


def test_search_order_makes_arcs_contiguous():
    env = build_environment(1, SectionParameters(steps_per_move=14))
    order = env.search_order()
    assert sorted(order.tolist()) == list(range(env.n_points))
    rank = np.empty(env.n_points, dtype=np.int64)
    rank[order] = np.arange(env.n_points)
    gap = np.abs(rank[env.edges[:, 0]] - rank[env.edges[:, 1]])
    assert np.mean(gap == 1) > 0.9  # all but the main arcs' edges join consecutive points
    index_gap = np.abs(env.edges[:, 0] - env.edges[:, 1])
    assert np.mean(index_gap == 1) < 0.6  # the (y, x, z) index order does not


@settings(max_examples=40, deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture])  # it only configures
@given(seed=st.integers(0, 2**31 - 1), with_wear=st.booleans(), custom=st.booleans())
def test_searches_in_search_order_match_plain_python(arc_layout, seed, with_wear, custom):
    """Same paths in the arc-order layout, with the accuracy term computed in the kernel
    or (a custom terminal criterion besides it) passed as an array."""
    from crplan.decision.criteria import CustomCriterion, paper_criteria

    env = build_environment(1, SectionParameters(steps_per_move=14))
    graph = arc_layout.search_graph(env)
    assert graph.order is not None
    rng = np.random.default_rng(seed)
    s, g = (int(x) for x in rng.integers(env.n_points, size=2))
    wear = (SectionWear.from_counts(rng.integers(0, 900, 2), 400.0,
                                    rng.integers(0, 40, env.n_edges)) if with_wear else None)
    criteria = list(paper_criteria())
    weights = list(preset_weights(int(rng.integers(1, 16))))
    if custom:
        criteria.append(CustomCriterion("height", terminal=lambda e, gp, n: e.points[n, 2]))
        weights.append(0.01)
    obj = MultiFitness(env, weights, env.points[g], wear=wear, criteria=criteria)
    assert (obj.terminal_distance_scale() is None) == custom
    for name in ("astar", "optimal"):
        fast = make_planner(name).plan_section(obj, s, g, rng)
        slow = make_planner(name, compiled=False).plan_section(obj, s, g, rng)
        validate_path(env, fast.path, s, g)
        assert obj.evaluate(fast.path).fitness == pytest.approx(
            obj.evaluate(slow.path).fitness, rel=1e-12, abs=1e-9)
        if name == "astar":
            assert fast.path == slow.path and fast.expansions == slow.expansions


@pytest.mark.parametrize("kind", [1, 2])
def test_indexed_and_lazy_heaps_expand_the_same_points(monkeypatch, kind):
    """Decrease-key (the grid's heap) and lazy deletion (the arcs') hold the same live
    entries: the same paths and the same expansion counts, from a heap that must grow."""
    from crplan.planners import graph_search

    monkeypatch.setattr(graph_search, "HEAP_START", 1)
    rng = np.random.default_rng(kind)
    n_edges = ENVS[(kind, 14)].n_edges
    pairs = [tuple(int(x) for x in rng.integers(ENVS[(kind, 14)].n_points, size=2))
             for _ in range(15)]
    counts = [(rng.integers(0, 900, 2), rng.integers(0, 40, n_edges)) for _ in pairs]
    results = []
    for degree in (0.0, 100.0):  # every graph indexed; none
        monkeypatch.setattr(graph_search, "INDEXED_HEAP_MIN_DEGREE", degree)
        monkeypatch.setattr(graph_search, "_WORKSPACES", __import__("threading").local())
        env = build_environment(kind, SectionParameters(steps_per_move=14))  # a new graph
        assert graph_search.search_graph(env).indexed_heap == (degree == 0.0)
        runs = []
        for k, (s, g) in enumerate(pairs):
            wear = SectionWear.from_counts(counts[k][0], 400.0, counts[k][1]) if k % 2 else None
            obj = MultiFitness(env, preset_weights(k + 1), env.points[g], wear=wear)
            for name in ("astar", "optimal"):
                r = make_planner(name).plan_section(obj, s, g, rng)
                runs.append((r.path, r.expansions))
        results.append(runs)
    assert results[0] == results[1]


def _astar_twins(obj, s, g):
    """The paper's A* compiled (the accuracy term computed in the kernel) and in plain
    Python (the accuracy term read from ``MultiFitness.terminal``)."""
    rng = np.random.default_rng(0)
    fast = make_planner("astar").plan_section(obj, s, g, rng)
    slow = make_planner("astar", compiled=False).plan_section(obj, s, g, rng)
    return (fast.path, fast.expansions), (slow.path, slow.expansions)


def test_kernel_accuracy_term_is_bitwise_the_terminal_array():
    """The compiled A* computes ``w_acc |p - goal point|`` itself for each point it
    evaluates; its plain twin reads :meth:`MultiFitness.terminal`. Only the very same
    floating-point values give the same priorities, hence the same FIFO ties, the same
    path and the same expansions, on searches whose ties hang on the last bit: with the
    accuracy term alone and the goal point on the grid, Environment 1 (symmetric under
    x -> -x, y -> -y, x <-> y) is full of exact ties, and a terminal array one ulp off at
    a random half of the points changes some results (checked below, so that the cases
    keep their teeth). Goal points off the grid and all four criteria then check the
    kernel's target and scale."""
    from crplan.decision.criteria import CustomCriterion, paper_criteria

    tie_cases = nudged_differ = 0
    for m in (70, 35, 14, 10):
        env = build_environment(1, SectionParameters(steps_per_move=m))
        rng = np.random.default_rng(m)
        for _ in range(100):
            s, g = (int(x) for x in rng.choice(env.n_points, size=2, replace=False))
            obj = MultiFitness(env, [0, 0, 0, 1], env.points[g])
            assert obj.terminal_distance_scale() == 1.0  # the kernel computes the term
            fast, slow = _astar_twins(obj, s, g)
            assert fast == slow, (m, s, g)
            tie_cases += 1
            # the plain search on a terminal array one ulp up at half of the points
            nudged = obj.terminal(None).copy()
            half = rng.random(env.n_points) < 0.5
            nudged[half] = np.nextafter(nudged[half], np.inf)
            off = CustomCriterion("accuracy", terminal=lambda e, p, n, t=nudged: t[n])
            obj_off = MultiFitness(env, [0, 0, 0, 1], env.points[g],
                                   criteria=[*paper_criteria()[:3], off])
            r = make_planner("astar", compiled=False).plan_section(obj_off, s, g, rng)
            nudged_differ += (r.path, r.expansions) != slow
    assert nudged_differ >= 5, (nudged_differ, tie_cases)
    for key in sorted(ENVS):
        env = ENVS[key]
        rng = np.random.default_rng(key[0] * 100 + key[1])
        for _ in range(15):
            s, g = (int(x) for x in rng.choice(env.n_points, size=2, replace=False))
            goal_point = env.points[g] + rng.normal(0, 5, 3)
            obj = MultiFitness(env, rng.uniform(0.01, 1, 4), goal_point)
            assert obj.terminal_distance_scale() is not None
            fast, slow = _astar_twins(obj, s, g)
            assert fast == slow, (key, s, g)


@settings(max_examples=60, deadline=None)
@given(key=st.sampled_from(sorted(ENVS)), seed=st.integers(0, 2**31 - 1),
       with_wear=st.booleans())
def test_heuristic_bounds_hold_for_every_edge_and_path(key, seed, with_wear):
    """``edge_weight >= b length + c`` on every edge, and the heuristic never exceeds the
    true cost to the goal (checked against a full Dijkstra from the goal)."""
    from scipy.sparse.csgraph import dijkstra

    from crplan.planners.graph_search import heuristic_values
    from crplan.planners.optimal import admissible_heuristic

    env = ENVS[key]
    rng = np.random.default_rng(seed)
    wear = (SectionWear.from_counts(rng.integers(0, 900, 2), 400.0,
                                    rng.integers(0, 40, env.n_edges)) if with_wear else None)
    g = int(rng.integers(env.n_points))
    obj = MultiFitness(env, rng.uniform(0, 1, 4), env.points[g], wear=wear)
    b, c = obj.edge_bounds()
    assert np.all(obj.edge_weight >= b * env.edge_lengths() + c - 1e-9)
    assert env.planar_edges
    true = dijkstra(env.to_scipy(obj.edge_weight + 1e-300), indices=g)
    h = heuristic_values(env, admissible_heuristic(obj), g)
    assert np.all(h <= true + 1e-9)


@pytest.mark.parametrize("m", [35, 14, 7])
def test_kernel_heuristic_is_the_plain_array_in_environment_2(m):
    """The kernel's own heuristic (row-aware lengths included) and the plain-Python array
    of :func:`admissible_heuristic` give the very same search: same path, same count."""
    from crplan.planners.graph_search import Heuristic, heuristic_values, search
    from crplan.planners.optimal import admissible_heuristic, heuristic_coefficients

    env = build_environment(2, SectionParameters(steps_per_move=m))
    assert env.hop_bound().move_lengths is not None
    rng = np.random.default_rng(m)
    gains = 0
    for k in range(12):
        s, g = (int(x) for x in rng.integers(env.n_points, size=2))
        wear = (SectionWear.from_counts(rng.integers(0, 900, 2), 400.0,
                                        rng.integers(0, 40, env.n_edges)) if k % 3 else None)
        obj = MultiFitness(env, preset_weights(int(rng.integers(1, 16))), env.points[g],
                           wear=wear)
        bound = heuristic_coefficients(obj)
        inline = search(obj.edge_weight, env, s, g, admissible_heuristic(obj))
        h = heuristic_values(env, admissible_heuristic(obj), g)
        assert search(obj.edge_weight, env, s, g, Heuristic(values=h)) == inline
        # the row-aware term lifts h above the other terms somewhere
        d = env.points - env.points[g]
        dxy = np.abs(d[:, 0]) + np.abs(d[:, 1])
        e = np.sqrt(dxy * dxy + d[:, 2] * d[:, 2])
        hops = np.abs(env.grid_coordinates - env.grid_coordinates[g]).sum(1)
        rest = np.maximum(np.maximum(bound.straight * e, bound.length * e + bound.move * hops),
                          bound.least * hops)
        gains += bool(np.any(h > rest))
    assert gains >= 6


def test_planar_heuristic_is_refused_where_edges_move_x_and_y_together():
    from dataclasses import replace

    from crplan.errors import ParameterError
    from crplan.planners.graph_search import Bound, Heuristic, search

    env = ENVS[(2, 70)]
    tilted = replace(env, points=env.points @ np.array(
        [[0.8, 0.6, 0], [-0.6, 0.8, 0], [0, 0, 1.0]]))
    assert env.planar_edges and not tilted.planar_edges
    with pytest.raises(ParameterError, match="planar"):
        search(tilted.edge_lengths(), tilted, 0, 5, Heuristic(Bound(1.0), planar=True))


def test_heuristic_stays_admissible_with_a_negative_custom_cost():
    """A custom criterion may lower some edges' cost (the total stays >= 0): the bounds
    then come from the edges themselves, and optimal still equals Dijkstra."""
    from scipy.sparse.csgraph import dijkstra

    from crplan.decision.criteria import CustomCriterion, paper_criteria

    env = ENVS[(2, 35)]
    rng = np.random.default_rng(11)
    # on a third of the edges, the motor cost and half the length come back: the cost is
    # half the length there, and the other criteria's floors sum to less than 0
    bonus = np.where(rng.random(env.n_edges) < 1 / 3,
                     -env.edge_steps - 0.5 * env.edge_lengths(), 0.0)
    criteria = [*paper_criteria(), CustomCriterion("bonus", edge=lambda e, w: bonus)]
    for _ in range(10):
        s, g = (int(x) for x in rng.integers(env.n_points, size=2))
        obj = MultiFitness(env, [1, 1, 0, 0, 1], env.points[g], criteria=criteria)
        assert obj.edge_bounds()[1] < 0
        path = make_planner("optimal").plan_section(obj, s, g, rng).path
        validate_path(env, path, s, g)
        true = dijkstra(env.to_scipy(obj.edge_weight + 1e-300), indices=s)[g]
        assert obj.evaluate(path).fitness == pytest.approx(true, rel=1e-9)


def test_compiled_search_names_a_bad_index():
    from crplan.errors import IndexOutOfRange
    from crplan.planners.graph_search import search

    env = ENVS[(2, 70)]
    with pytest.raises(IndexOutOfRange, match="goal 61"):
        search(env.edge_lengths(), env, 0, 61)
    with pytest.raises(IndexOutOfRange, match="start -1"):
        search(env.edge_lengths(), env, -1, 3)


def _csr(n, edge_list):
    """CSR arrays (indptr, nbr, eid) of an undirected graph, slots sorted by neighbour."""
    u = np.array([e[0] for e in edge_list] + [e[1] for e in edge_list])
    v = np.array([e[1] for e in edge_list] + [e[0] for e in edge_list])
    ids = np.concatenate([np.arange(len(edge_list))] * 2)
    order = np.lexsort((v, u))
    indptr = np.zeros(n + 1, dtype=np.int32)
    np.cumsum(np.bincount(u, minlength=n), out=indptr[1:])
    return indptr, v[order].astype(np.int32), ids[order].astype(np.int32)


def test_chain_decomposition_covers_every_point_once():
    """Junctions and chains, on a graph with a junction-free cycle (0-1-2-3-4-0), a
    dead end (7-8-9), a loop back to one junction (5-10-11-5) and a direct edge (5-6)."""
    from crplan.planners.kernels import Graph, chain_decomposition

    edges = [(0, 1), (1, 2), (2, 3), (3, 4), (4, 0), (5, 6), (6, 7), (7, 8), (8, 9),
             (5, 10), (10, 11), (11, 5), (6, 12), (12, 5)]
    indptr, nbr, eid = _csr(13, edges)
    (junction, chain_of, chain_pos, chain_a, chain_b, node_ptr, nodes, edge_ptr,
     chain_edges) = chain_decomposition(Graph(indptr, nbr, eid, np.zeros((13, 3))))
    degree = np.diff(indptr)
    assert np.all(junction[degree != 2])
    assert junction[[0, 1, 2, 3, 4]].sum() == 1  # the cycle got one junction
    inner = np.flatnonzero(~junction)
    assert sorted(nodes.tolist()) == inner.tolist()  # every other point in one chain
    for c in range(len(chain_a)):
        walk = [chain_a[c], *nodes[node_ptr[c]:node_ptr[c + 1]], chain_b[c]]
        ids = chain_edges[edge_ptr[c]:edge_ptr[c + 1]]
        assert len(ids) == len(walk) - 1
        for (p, q), e in zip(zip(walk, walk[1:]), ids):
            assert sorted(edges[e]) == sorted((p, q))
        for k, x in enumerate(walk[1:-1]):
            assert chain_of[x] == c and chain_pos[x] == k


@settings(max_examples=60, deadline=None)
@given(m=st.sampled_from([70, 35, 14]), seed=st.integers(0, 2**31 - 1),
       with_wear=st.booleans(), place=st.sampled_from(["random", "same chain", "junction"]))
def test_chain_search_matches_the_point_by_point_search(m, seed, with_wear, place):
    """In Environment 1 the exact search runs on junctions and chains: the same optimum
    as the point-by-point kernel and the plain-Python search, start and goal anywhere
    (inside one chain, at junctions, equal)."""
    from crplan.planners.graph_search import search, search_graph
    from crplan.planners.optimal import admissible_heuristic

    env = ENVS[(1, m)]
    graph = search_graph(env)
    assert graph.chains is not None and graph.order is None
    junction, chain_of = graph.chains.junction, graph.chains.chain_of
    rng = np.random.default_rng(seed)
    s, g = (int(x) for x in rng.integers(env.n_points, size=2))
    if place == "same chain":
        c = chain_of[s] if chain_of[s] >= 0 else 0
        s, g = (int(x) for x in rng.choice(np.flatnonzero(chain_of == c), size=2))
    elif place == "junction":
        s, g = (int(x) for x in rng.choice(np.flatnonzero(junction), size=2))
    wear = (SectionWear.from_counts(rng.integers(0, 900, 2), 400.0,
                                    rng.integers(0, 40, env.n_edges)) if with_wear else None)
    obj = MultiFitness(env, preset_weights(int(rng.integers(1, 16))), env.points[g], wear=wear)
    chain_path, chain_cost, _ = search(obj.edge_weight, env, s, g, admissible_heuristic(obj))
    # the point-by-point kernel: the same search without the chains
    graph.__dict__["chains"] = None
    try:
        node_path, node_cost, _ = search(obj.edge_weight, env, s, g,
                                         admissible_heuristic(obj))
    finally:
        del graph.__dict__["chains"]
    slow = make_planner("optimal", compiled=False).plan_section(obj, s, g, rng).path
    validate_path(env, chain_path, s, g)
    f = obj.evaluate(chain_path).fitness
    assert f == pytest.approx(obj.evaluate(node_path).fitness, rel=1e-12, abs=1e-9)
    assert f == pytest.approx(obj.evaluate(slow).fitness, rel=1e-12, abs=1e-9)
    assert chain_cost == pytest.approx(node_cost, rel=1e-12, abs=1e-9)
