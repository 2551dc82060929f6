"""Whole-body planning in the product space against brute force on tiny grids (the
brute force: tests/planners/whole_body_oracle.py)."""

from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from crplan.errors import NoPath, ParameterError
from crplan.geometry.body import Body
from crplan.geometry.environments import build_environment
from crplan.geometry.scene import Scene
from crplan.geometry.section import SectionParameters
from crplan.planners.whole_body import (
    ANYTIME_INFLATIONS,
    SearchOptions,
    check_product_size,
    evaluate_path,
    plan_whole_body,
)
from tests.planners.whole_body_oracle import brute_force

TINY = build_environment("cc", SectionParameters(steps_per_move=175))  # 5 x 5 stops
#: TINY's 5 x 5 stops (the same points, edges and indices) with 35 motor steps a move
#: instead of 175 (a motor range of 140 steps a half circle): the property tests check
#: every intermediate step of every move of the product graph, five times fewer here.
COARSE = build_environment("cc", SectionParameters(motor_range=140, steps_per_move=35))
W = [1.0, 1.0, 1.0, 1.0]


def wall_problem(scene=None):
    """Two sections at m = 70 (the bench's wall scene unless ``scene``), from straight up
    to motors (350, 0), (-350, 0): the body, the start and the goal."""
    env = build_environment("cc", SectionParameters(steps_per_move=70))
    body = Body(env, 2, scene or Scene.from_dict({"obstacles": [
        {"type": "box", "min": [40, -60, 150], "max": [60, 60, 320]}]}))
    start = tuple(body.indices_of_steps([[0, 0], [0, 0]]).tolist())
    goal = tuple(body.indices_of_steps([[350, 0], [-350, 0]]).tolist())
    return body, start, goal


def at(env, i, j):
    return int(np.flatnonzero((env.grid_coordinates == [i, j]).all(axis=1))[0])


def check_path(body, result):
    """Each step moves one section along one workspace edge, and every intermediate
    motor step of every move is free (checked by brute force at each step)."""
    env = body.env
    for a, b in zip(result.states[:-1], result.states[1:]):
        moved = [k for k in range(len(a)) if a[k] != b[k]]
        assert len(moved) == 1
        k = moved[0]
        assert env.edge_ids([a[k]], [b[k]])[0] >= 0
        sa, sb = body.stop_steps[a[k]], body.stop_steps[b[k]]
        m = env.section.steps_per_move
        for step in range(m + 1):
            cfg = body.stop_steps[list(a)].copy()
            cfg[k] = sa + (sb - sa) * step / m
            assert body.clearance(cfg) >= 0
    assert result.collision_free and result.clearance_mm >= 0


def spheres(draw_list):
    return Scene.from_dict({"obstacles": [
        {"type": "sphere", "center": [x, y, z], "radius": r} for x, y, z, r in draw_list]})


obstacles = st.lists(st.tuples(st.floats(-200, 200), st.floats(-200, 200),
                               st.floats(60, 280), st.floats(5, 40)), max_size=3)


@settings(max_examples=12, deadline=None)
@given(obstacles, st.integers(0, 24), st.integers(0, 24), st.integers(0, 24),
       st.integers(0, 24), st.lists(st.floats(0, 2), min_size=4, max_size=4))
def test_optimal_is_no_worse_than_brute_force(obs, s1, s2, g1, g2, weights):
    body = Body(COARSE, 2, spheres(obs))
    if body.clearance_of_indices([s1, s2]) < 0 or body.clearance_of_indices([g1, g2]) < 0:
        return
    best = brute_force(body, weights, (s1, s2), goal=(g1, g2))
    if not np.isfinite(best):
        with pytest.raises(NoPath):
            plan_whole_body(body, "optimal", (s1, s2), goal=(g1, g2), weights=weights)
        return
    r = plan_whole_body(body, "optimal", (s1, s2), goal=(g1, g2), weights=weights)
    check_path(body, r)
    assert r.states[0] == (s1, s2) and r.states[-1] == (g1, g2)
    assert r.fitness == pytest.approx(best, rel=1e-9, abs=1e-9)
    paper = plan_whole_body(body, "astar", (s1, s2), goal=(g1, g2), weights=weights)
    check_path(body, paper)
    assert paper.fitness >= r.fitness - 1e-9


@settings(max_examples=10, deadline=None)
@given(obstacles, st.integers(0, 24), st.integers(0, 24),
       st.lists(st.floats(-250, 250), min_size=3, max_size=3),
       st.lists(st.floats(0.01, 2), min_size=4, max_size=4))
def test_optimal_to_a_goal_point_is_no_worse_than_brute_force(obs, s1, s2, point, weights):
    body = Body(COARSE, 2, spheres(obs))
    if body.clearance_of_indices([s1, s2]) < 0:
        return
    best = brute_force(body, weights, (s1, s2), goal_point=point)
    r = plan_whole_body(body, "optimal", (s1, s2), goal_point=point, weights=weights,
                        goal_mode="soft")
    check_path(body, r)
    assert r.fitness == pytest.approx(best, rel=1e-9, abs=1e-9)
    assert r.criteria["accuracy"] == pytest.approx(
        np.linalg.norm(np.array(r.tips[-1]) - point))


@settings(max_examples=10, deadline=None)
@given(obstacles, st.integers(0, 24), st.integers(0, 24), st.integers(0, 24),
       st.integers(0, 24), st.lists(st.floats(-250, 250), min_size=3, max_size=3),
       st.lists(st.floats(0.01, 2), min_size=4, max_size=4))
def test_eager_and_lazy_edge_checks_find_the_same_optimum(obs, s1, s2, g1, g2, point,
                                                          weights):
    """lazy=False checks every improving neighbour before queueing it; the default
    checks an entry only when popped. Both are the brute-force optimum, to a goal
    configuration and to a goal point (the soft goal: any free state may end)."""
    body = Body(COARSE, 2, spheres(obs))
    if body.clearance_of_indices([s1, s2]) < 0 or body.clearance_of_indices([g1, g2]) < 0:
        return
    for kw in ({"goal": (g1, g2)}, {"goal_point": point}):
        best = brute_force(body, weights, (s1, s2), **kw)
        mode = "soft" if "goal_point" in kw else "reach"
        if not np.isfinite(best):
            for lazy in (True, False):
                with pytest.raises(NoPath):
                    plan_whole_body(body, "optimal", (s1, s2), weights=weights,
                                    search=SearchOptions(lazy=lazy), goal_mode=mode, **kw)
            continue
        for lazy in (True, False):
            r = plan_whole_body(body, "optimal", (s1, s2), weights=weights,
                                search=SearchOptions(lazy=lazy), goal_mode=mode, **kw)
            check_path(body, r)
            assert r.fitness == pytest.approx(best, rel=1e-9, abs=1e-9)


@settings(max_examples=12, deadline=None)
@given(obstacles, st.integers(0, 24), st.integers(0, 24), st.integers(0, 24),
       st.integers(0, 24), st.sampled_from(["optimal", "astar"]))
def test_a_goal_point_at_a_configurations_tip_is_reached_exactly(obs, s1, s2, g1, g2,
                                                                 planner):
    """Issue 26: toward the tip of a free configuration reachable from the start, both
    planners end exactly there (tip error 0, whatever the weights: staying is not an
    option), and optimal's F is the brute-force optimum over the configurations with
    that tip; the soft goal stays available by name."""
    body = Body(COARSE, 2, spheres(obs))
    if body.clearance_of_indices([s1, s2]) < 0 or body.clearance_of_indices([g1, g2]) < 0:
        return
    point = body.backbone_of_indices([g1, g2])[-1]
    same_tip = [(a, b) for a in range(25) for b in range(25)
                if np.linalg.norm(body.backbone_of_indices([a, b])[-1] - point) < 1e-9]
    best = min(brute_force(body, W, (s1, s2), goal=g) for g in same_tip
               if body.clearance_of_indices(list(g)) >= 0)
    if not np.isfinite(best):
        return  # walled off from the start: the next nearest (tested apart)
    r = plan_whole_body(body, planner, (s1, s2), goal_point=point, weights=W)
    check_path(body, r)
    assert np.linalg.norm(np.array(r.tips[-1]) - point) < 1e-9
    assert r.criteria["accuracy"] < 1e-9 and r.goal in same_tip
    if planner == "optimal":
        assert r.fitness == pytest.approx(best, rel=1e-9, abs=1e-9)
    else:
        assert r.fitness >= best - 1e-9


@pytest.mark.parametrize("steps_per_move", [35, 70, 175])
@pytest.mark.parametrize("planner", ["optimal", "astar"])
def test_a_goal_point_is_reached_at_every_resolution(steps_per_move, planner):
    """The issue's case on a shipped scene: the tip of ((210, 0), (210, 0)) or the
    nearest grid configuration's, from straight up, under weights that made the soft
    goal stay (distance weight at least accuracy's): reached, tip error 0."""
    env = build_environment("cc", SectionParameters(steps_per_move=steps_per_move))
    body = Body(env, 2, Scene.load(Path(__file__).parents[2] / "scenes" / "open.json"))
    steps = body.stop_steps
    goal = int(np.argmin(np.abs(steps[:, 0] - 210) + np.abs(steps[:, 1])))
    point = body.backbone_of_indices([goal, goal])[-1]
    up = (env.straight_up, env.straight_up)
    for weights in ([1, 0.01, 0.1, 1], [1, 1, 1, 0.5]):
        r = plan_whole_body(body, planner, up, goal_point=point, weights=weights)
        check_path(body, r) if steps_per_move >= 70 else None  # (brute force: slow)
        assert np.linalg.norm(np.array(r.tips[-1]) - point) < 1e-9, (weights, r.states[-1])
        assert r.params["goal_mode"] == "reach"
    soft = plan_whole_body(body, "optimal", up, goal_point=point, weights=[1, 1, 1, 0.5],
                           goal_mode="soft")
    assert soft.states == [up]  # the soft goal's optimum here: stay (F = 0.5 x distance)
    with pytest.raises(ParameterError, match="optimal"):
        plan_whole_body(body, "astar", up, goal_point=point, goal_mode="soft")


def test_lazy_checks_agree_with_eager_on_a_finer_grid_among_obstacles():
    env = build_environment("cc", SectionParameters(steps_per_move=50))  # 15 x 15 stops
    body = Body(env, 2, spheres([(80, 0, 250, 40), (-60, 60, 180, 30), (0, -90, 120, 25)]))
    start, goal = (at(env, -6, -6), at(env, 0, 0)), (at(env, 6, 6), at(env, 5, -5))
    assert body.clearance_of_indices(list(start)) >= 0
    assert body.clearance_of_indices(list(goal)) >= 0
    lazy = plan_whole_body(body, "optimal", start, goal=goal)
    eager = plan_whole_body(body, "optimal", start, goal=goal,
                            search=SearchOptions(lazy=False))
    check_path(body, lazy)
    assert lazy.fitness == pytest.approx(eager.fitness, rel=1e-12)


def test_three_sections_of_three_by_three_against_brute_force():
    env = build_environment("cc", SectionParameters(steps_per_move=350))  # 3 x 3 stops
    body = Body(env, 3, spheres([(60, 0, 300, 30)]))
    start, goal = (4, 4, 4), (at(env, 1, 0), at(env, -1, 0), at(env, 0, 1))
    best = brute_force(body, W, start, goal=goal)
    r = plan_whole_body(body, "optimal", start, goal=goal)
    check_path(body, r)
    assert r.fitness == pytest.approx(best)


def test_four_sections_of_three_by_three_against_brute_force():
    """The paper's 4-section robot (coarse): 6,561 configurations, over the sparse store
    and the dense one, against Dijkstra on the whole product graph."""
    # 3 x 3 stops (those of steps_per_move 350), 10 motor steps a move for the oracle
    env = build_environment("cc", SectionParameters(motor_range=20, steps_per_move=10))
    body = Body(env, 4, spheres([(60, 0, 420, 40), (-80, 40, 250, 30)]))
    start = (4, 4, 4, 4)
    for goal in ((at(env, 1, 0), at(env, -1, 0), at(env, 0, 1), at(env, 1, 1)),
                 (at(env, -1, -1), at(env, 1, 0), at(env, 0, -1), at(env, -1, 0))):
        best = brute_force(body, W, start, goal=goal)
        plans = [plan_whole_body(body, "optimal", start, goal=goal,
                                 search=SearchOptions(store=store))
                 for store in ("sparse", "dense")]
        for r in plans:
            check_path(body, r)
            assert r.fitness == pytest.approx(best)
        assert plans[0].states == plans[1].states


@settings(max_examples=10, deadline=None)
@given(obstacles, st.integers(0, 24), st.integers(0, 24), st.integers(0, 24),
       st.integers(0, 24), st.sampled_from(["optimal", "astar"]), st.booleans())
def test_the_sparse_and_the_dense_store_give_the_same_plans(obs, s1, s2, g1, g2, planner,
                                                            lazy):
    """The same search over either layout: the same states, F and expansions; the sparse
    table starts at 64 slots here, so that it grows (and its slots are renamed) many
    times within one search."""
    from crplan.planners import whole_body

    body = Body(COARSE, 2, spheres(obs))
    if body.clearance_of_indices([s1, s2]) < 0 or body.clearance_of_indices([g1, g2]) < 0:
        return
    plans = []
    for store, first in (("dense", None), ("sparse", 64)):
        old = whole_body.SPARSE_FIRST_SLOTS
        if first is not None:
            whole_body.SPARSE_FIRST_SLOTS = first
            whole_body._Workspace._spare.clear()
        try:
            plans.append(plan_whole_body(body, planner, (s1, s2), goal=(g1, g2),
                                         search=SearchOptions(lazy=lazy, store=store)))
        except NoPath as exc:
            plans.append(str(exc))
        finally:
            whole_body.SPARSE_FIRST_SLOTS = old
            whole_body._Workspace._spare.clear()
    dense, sparse = plans
    if isinstance(dense, str):
        assert dense == sparse
        return
    assert (sparse.states, sparse.fitness, sparse.expansions) == (
        dense.states, dense.fitness, dense.expansions)


def test_rigid_rods_plan_around_too():
    env = build_environment(2)
    body = Body(env, 2, spheres([(40, 0, 250, 20)]))
    start = (env.straight_up, env.straight_up)
    r = plan_whole_body(body, "optimal", start, goal_point=(120, 40, 180))
    assert len(r.states) > 1 and r.collision_free  # reached: the nearest free tip
    for a, b in zip(r.states[:-1], r.states[1:]):  # one section along one edge a move
        moved = [k for k in range(2) if a[k] != b[k]]  # (the arc's step check of
        assert len(moved) == 1  # check_path reads motor steps between Environment 2's
        assert env.edge_ids([a[moved[0]]], [b[moved[0]]])[0] >= 0  # stops: none here)


def test_the_planner_goes_around_where_the_free_optimum_collides():
    env = build_environment("cc", SectionParameters(steps_per_move=70))
    start, goal = (at(env, 0, 0), at(env, 0, 0)), (at(env, 5, 0), at(env, -5, 0))
    free_body = Body(env, 2, Scene.from_dict({"obstacles": []}))
    free = plan_whole_body(free_body, "optimal", start, goal=goal)
    # an obstacle on the unobstructed optimum's body, away from the start and the goal
    middle = free.states[len(free.states) // 2]
    centre = free_body.backbone_of_indices(list(middle))[-1]
    scene = spheres([tuple(centre) + (10.0,)])
    body = Body(env, 2, scene)
    assert body.clearance_of_indices(list(start)) >= 0
    assert body.clearance_of_indices(list(goal)) >= 0
    unobstructed = [body.clearance_of_indices(list(s)) for s in free.states]
    assert min(unobstructed) < 0  # the obstacle-free optimum collides
    around = plan_whole_body(body, "optimal", start, goal=goal)
    check_path(body, around)
    assert around.fitness > free.fitness
    assert around.states[-1] == goal


def test_bad_requests_are_refused():
    body = Body(TINY, 2, spheres([(0, 0, 280, 30)]))
    with pytest.raises(ParameterError, match="collides"):
        plan_whole_body(body, "optimal", (12, 12), goal=(0, 0))
    with pytest.raises(ParameterError, match="expected one of optimal, astar"):
        plan_whole_body(body, "ga", (0, 0), goal=(1, 0))
    with pytest.raises(ParameterError, match="exactly one"):
        plan_whole_body(body, "optimal", (0, 0))
    with pytest.raises(ParameterError, match="2\\*\\*62"):
        check_product_size(141 * 141, 5)  # no state would fit the search's integers
    with pytest.raises(ParameterError, match="store 'hash'"):
        plan_whole_body(body, "optimal", (0, 0), goal=(1, 0), search=SearchOptions(store="hash"))
    assert check_product_size(121, 4) == 121 ** 4  # the paper's 4 sections at m = 70
    big = Body(build_environment("cc", SectionParameters(steps_per_move=70)), 4, spheres([]))
    with pytest.raises(ParameterError, match="store 'dense' for 214358881 states"):
        plan_whole_body(big, "optimal", (60,) * 4, goal=(61, 60, 60, 60),
                        search=SearchOptions(store="dense"))


def test_walled_in_goal_has_no_path():
    # a wall in the y-z plane from z = 70 mm: the section cannot pass from bending
    # toward -x to bending toward +x (every stop with motor 1 at 0 touches the wall)
    scene = Scene.from_dict({"obstacles": [
        {"type": "box", "min": [-5, -400, 70], "max": [5, 400, 400]}]})
    body = Body(TINY, 1, scene)
    left, right = at(TINY, -2, 0), at(TINY, 2, 0)
    assert body.clearance_of_indices([left]) >= 0 and body.clearance_of_indices([right]) >= 0
    with pytest.raises(NoPath):
        plan_whole_body(body, "optimal", (left,), goal=(right,))


def test_evaluate_path_scores_a_given_path_as_the_planner_does():
    body = Body(TINY, 2, spheres([(100, 0, 200, 20)]))
    r = plan_whole_body(body, "optimal", (12, 12), goal_point=(150, 0, 150))
    again = evaluate_path(body, r.states, goal_point=(150, 0, 150))
    assert again.fitness == pytest.approx(r.fitness) and again.criteria == r.criteria
    assert again.clearance_mm == pytest.approx(r.clearance_mm)
    with pytest.raises(ParameterError, match="not one move"):
        evaluate_path(body, [(12, 12), (14, 12)])


def test_a_search_that_hits_its_expansion_cap_gives_up_saying_so():
    body = Body(TINY, 2, spheres([]))
    with pytest.raises(NoPath, match="gave up"):
        plan_whole_body(body, "optimal", (0, 0), goal=(24, 24), max_expansions=1)
    with pytest.raises(NoPath, match="gave up"):
        plan_whole_body(body, "optimal", (0, 0), goal_point=(150, 0, 150), max_expansions=1,
                        weights=[0.01, 0.01, 0.01, 10])
    with pytest.raises(ParameterError, match="max_expansions"):
        plan_whole_body(body, "optimal", (0, 0), goal=(1, 0), max_expansions=0)


def test_a_move_that_collides_between_free_ends_is_planned_around_exactly():
    """The lazy search's rare case: both ends of a move are free, a motor step in
    between is not. The state entered over it is requeued from its other checked
    neighbours, and the optimum is brute force's."""
    c, one, two = at(TINY, 0, 0), at(TINY, 1, 0), at(TINY, 2, 0)
    probe = Body(TINY, 2, spheres([]))
    mid = probe.backbone([[0, 0], [87.5, 0]])[-1]  # the upper tip half way through the move
    body = Body(TINY, 2, spheres([(*mid, 5.0)]))
    assert body.clearance_of_indices([c, c]) >= 0 and body.clearance_of_indices([c, one]) >= 0
    assert body.move_clearance([c, c], 1, one) < 0
    for goal in ((c, one), (c, two)):
        best = brute_force(body, W, (c, c), goal=goal)
        r = plan_whole_body(body, "optimal", (c, c), goal=goal)
        check_path(body, r)
        assert r.fitness == pytest.approx(best, rel=1e-9)
        assert r.states[1] != (c, one)


def test_a_state_entered_over_a_colliding_move_is_requeued_from_its_checked_neighbours():
    """Found by a random search: here the cheapest entry of a state crosses a small
    sphere between two free stops, and the state's next best cost comes from a neighbour
    already expanded (whose entry was not queued, being costlier): unless the state is
    requeued from its checked neighbours the plan costs 2386.4 instead of 2354.8."""
    body = Body(TINY, 2, spheres([(127.01680808585618, -34.18276108309039,
                                   93.8224836625854, 6.499734499557285)]))
    assert body.clearance_of_indices([9, 10]) >= 0
    assert body.move_clearance([14, 10], 0, 9) < 0
    best = brute_force(body, W, (14, 10), goal=(4, 4))
    r = plan_whole_body(body, "optimal", (14, 10), goal=(4, 4))
    check_path(body, r)
    assert r.fitness == pytest.approx(best, rel=1e-9)


def test_a_loop_of_parents_raises_instead_of_running_forever():
    from crplan.planners.whole_body import _Problem, _Workspace

    problem = _Problem.make(Body(TINY, 2, spheres([])), ("distance", "motor", "mechanical",
                                                          "accuracy"), None, None)
    work = _Workspace(TINY.n_points ** 2, False)
    work.parent[:] = 0
    work.parent[5], work.parent[6] = 6, 5  # 5 <- 6 <- 5: never reaches the start, 0
    with pytest.raises(RuntimeError, match="loop"):
        problem.path(work, 0, 5)
    work.parent[5] = 0
    assert problem.path(work, 0, 5) == [problem.decode(0), problem.decode(5)]
    sparse = _Workspace(64, True)  # slots name states through the keys
    sparse.keys[[3, 9]] = [0 + 1, 5 + 1]
    sparse.parent[9] = 3
    assert problem.path(sparse, 3, 9) == [problem.decode(0), problem.decode(5)]


def test_many_moves_that_collide_between_free_ends_against_brute_force():
    """Small spheres placed on the body half way through random moves, so that those
    moves collide while their ends are free (where the lazy search may requeue): the
    optimum against brute force on twelve such scenes (fixed seed; COARSE's moves)."""
    rng = np.random.default_rng(7)
    probe = Body(COARSE, 2, spheres([]))
    checked = 0
    while checked < 12:
        a = [int(rng.integers(25)), int(rng.integers(25))]
        k = int(rng.integers(2))
        nb = COARSE.neighbours(a[k])
        b = int(nb[rng.integers(len(nb))])
        cfg = probe.stop_steps[a].copy()
        cfg[k] = (probe.stop_steps[a[k]] + probe.stop_steps[b]) / 2
        pts = probe.backbone(cfg)
        body = Body(COARSE, 2, spheres([(*pts[rng.integers(len(pts) // 2, len(pts))],
                                         float(rng.uniform(2, 8)))]))
        moved = list(a)
        moved[k] = b
        if (body.clearance_of_indices(a) < 0 or body.clearance_of_indices(moved) < 0
                or body.move_clearance(a, k, b) >= 0):
            continue
        goal = (int(rng.integers(25)), int(rng.integers(25)))
        if body.clearance_of_indices(list(goal)) < 0:
            continue
        best = brute_force(body, W, tuple(a), goal=goal)
        if not np.isfinite(best):
            with pytest.raises(NoPath):
                plan_whole_body(body, "optimal", tuple(a), goal=goal)
        else:
            r = plan_whole_body(body, "optimal", tuple(a), goal=goal)
            check_path(body, r)
            assert r.fitness == pytest.approx(best, rel=1e-9)
        checked += 1


def test_a_full_queue_reruns_with_a_larger_one_and_finds_the_same_plan(monkeypatch):
    from crplan.planners import whole_body

    body, start, goal = wall_problem()
    plain = plan_whole_body(body, "optimal", start, goal=goal)
    monkeypatch.setattr(whole_body, "HEAP_ROWS", 1)  # full at once: reruns, 4x each time
    small = plan_whole_body(body, "optimal", start, goal=goal)
    assert small.states == plain.states and small.fitness == plain.fitness
    assert small.expansions == plain.expansions


def test_a_reused_workspace_starts_each_search_afresh():
    """The search's per-state arrays are kept for the next search of the same size: a
    plan after another one (other scene, other goal) is the plan a fresh process makes."""
    from crplan.planners.whole_body import _Workspace

    a = Body(TINY, 2, spheres([(120.0, 0.0, 180.0, 30.0)]))
    b = Body(TINY, 2, spheres([]))
    first = plan_whole_body(a, "optimal", (0, 0), goal=(24, 12))
    other = plan_whole_body(b, "optimal", (24, 24), goal=(3, 0))
    again = plan_whole_body(a, "optimal", (0, 0), goal=(24, 12))
    assert other.fitness == pytest.approx(brute_force(b, W, (24, 24), goal=(3, 0)), rel=1e-9)
    assert again.states == first.states and again.expansions == first.expansions
    taken = _Workspace.take(TINY.n_points ** 2, False)  # the spare, if any
    fresh = _Workspace.take(TINY.n_points ** 2, False)  # none left: a new one, zeroed flags
    assert fresh is not taken and not fresh.flags.any()
    taken.give_back()


def _huge_kib(address: int) -> int:
    """AnonHugePages (KiB) of this process's mapping that holds ``address``."""
    found = None
    for line in Path("/proc/self/smaps").read_text().splitlines():
        head = line.split()[0]
        if "-" in head and not head.endswith(":"):
            lo, hi = (int(x, 16) for x in head.split("-"))
            found = lo <= address < hi
        elif found and head == "AnonHugePages:":
            return int(line.split()[1])
    raise AssertionError(f"no mapping holds {address:#x}")


THP = Path("/sys/kernel/mm/transparent_hugepage/enabled")


@pytest.mark.skipif(not THP.exists() or "[never]" in THP.read_text(),
                    reason="no transparent huge pages here")
def test_the_workspace_records_are_on_small_pages():
    """A search's records are scattered: on small pages only those near them are faulted
    in (numpy asks for huge pages on every large array; the workspace asks it back)."""
    from crplan.planners.whole_body import STATE_RECORD, _Workspace

    plain = np.empty(8 << 20, dtype=STATE_RECORD)
    plain["g"][:: 1 << 14] = 1.0  # as numpy gives it, one record every 256 KiB touched
    if _huge_kib(plain.ctypes.data + plain.nbytes // 2) == 0:
        pytest.skip("the system granted no huge page to a plain array: nothing to compare")
    work = _Workspace(8 << 20, False)  # 128 MiB of records
    work.record["g"][:: 1 << 14] = 1.0
    assert _huge_kib(work.record.ctypes.data + work.record.nbytes // 2) == 0


@settings(max_examples=8, deadline=None)
@given(obstacles, st.integers(0, 24), st.integers(0, 24), st.integers(0, 24),
       st.integers(0, 24))
def test_an_anytime_run_ends_at_the_optimum_and_each_search_keeps_its_bound(obs, s1, s2,
                                                                             g1, g2):
    """Given time, the anytime search ends with the proven optimum (the plain search's
    F, brute force's F; its path may be another of equal cost: the searches reuse each
    other, ARA*, and break ties in another order), and every weighted search on the way
    found a path of cost at most its inflation times the optimum."""
    body = Body(COARSE, 2, spheres(obs))
    if body.clearance_of_indices([s1, s2]) < 0 or body.clearance_of_indices([g1, g2]) < 0:
        return
    best = brute_force(body, W, (s1, s2), goal=(g1, g2))
    if not np.isfinite(best):
        return
    plain = plan_whole_body(body, "optimal", (s1, s2), goal=(g1, g2))
    anytime = plan_whole_body(body, "optimal", (s1, s2), goal=(g1, g2),
                              search=SearchOptions(time_limit=3600))
    check_path(body, anytime)
    assert anytime.params["bound"] == 1.0 and plain.params["bound"] == 1.0
    assert anytime.fitness == pytest.approx(plain.fitness, rel=1e-12, abs=1e-12)
    assert anytime.fitness == pytest.approx(best, rel=1e-9, abs=1e-9)
    runs = anytime.params["anytime"]
    assert [r["inflation"] for r in runs] == list(ANYTIME_INFLATIONS) and runs[-1][
        "inflation"] == 1.0
    for r in runs:
        assert best - 1e-9 <= r["cost"] <= r["inflation"] * best + 1e-9


def test_a_time_limit_returns_the_best_path_so_far_with_its_bound(monkeypatch):
    """The clock runs out after the first (inflated) search: its path is the plan, its
    inflation the bound; where it runs out before any path, the plan gives up saying so."""
    from crplan.planners import whole_body

    body, start, goal = wall_problem()
    optimum = plan_whole_body(body, "optimal", start, goal=goal)
    now = {"t": 0.0}
    once = whole_body._Problem._run

    def search_then_time_is_up(self, *args):
        out = once(self, *args)
        now["t"] = 100.0  # later than any deadline below
        return out

    monkeypatch.setattr(whole_body, "_clock", lambda: now["t"])
    monkeypatch.setattr(whole_body, "ANYTIME_CHECK_EXPANSIONS", 1)
    monkeypatch.setattr(whole_body._Problem, "_run", search_then_time_is_up)
    first = plan_whole_body(body, "optimal", start, goal=goal,
                            search=SearchOptions(time_limit=5))
    check_path(body, first)
    first_bound = ANYTIME_INFLATIONS[0]
    assert first.params["bound"] == first_bound and len(first.params["anytime"]) == 1
    assert optimum.fitness <= first.fitness <= first_bound * optimum.fitness
    now["t"] = 100.0
    monkeypatch.setattr(whole_body, "_clock", lambda: (now.__setitem__("t", now["t"] + 10),
                                                       now["t"])[1])
    with pytest.raises(NoPath, match="within the time limit of 5 s"):
        plan_whole_body(body, "optimal", start, goal=goal, search=SearchOptions(time_limit=5))
    with pytest.raises(ParameterError, match="time limit"):
        plan_whole_body(body, "astar", start, goal=goal, search=SearchOptions(time_limit=5))


def test_wear_spreading_among_obstacles_prices_the_worn_segments_out():
    """The wear-spreading preset over the whole body: optimal on distance plus the
    wear-spreading criterion, equal weights (the same plan as asking for them), and with
    the plain optimum's segments worn it goes around them, its wear penalty lower."""
    from crplan.decision.criteria import SectionWear

    body, start, goal = wall_problem(spheres([(120.0, 0.0, 180.0, 30.0)]))
    env = body.env
    plain = plan_whole_body(body, "optimal", start, goal=goal, criteria=("distance",),
                            weights=[1.0])
    traversals = [np.zeros(env.n_edges) for _ in range(2)]
    for a, b in zip(plain.states[:-1], plain.states[1:]):
        k = next(j for j in range(2) if a[j] != b[j])
        traversals[k][env.edge_ids([a[k]], [b[k]])[0]] += 1000
    wear = [SectionWear(np.ones(env.motors), (t + 1) / (t.mean() + 1), t) for t in traversals]
    spread = plan_whole_body(body, "wear-spreading", start, goal=goal, wear=wear)
    same = plan_whole_body(body, "optimal", start, goal=goal, wear=wear,
                           criteria=("distance", "wear_spreading"), weights=[1.0, 1.0])
    check_path(body, spread)
    assert spread.planner == "wear-spreading" and spread.params["bound"] == 1.0
    assert spread.states == same.states and spread.fitness == same.fitness
    worn = evaluate_path(body, plain.states, wear=wear, criteria=("distance", "wear_spreading"),
                         weights=[1.0, 1.0])
    assert spread.states != plain.states
    assert spread.criteria["wear_spreading"] < worn.criteria["wear_spreading"]
    assert spread.fitness < worn.fitness


def test_an_anytime_search_that_gives_up_later_keeps_the_path_it_found():
    """A later (less inflated) search that runs out of expansions ends the schedule; the
    plan is the path found before, with that search's bound, and the run says why."""
    body, start, goal = wall_problem()
    full = plan_whole_body(body, "optimal", start, goal=goal,
                           search=SearchOptions(time_limit=3600))
    first = full.params["anytime"][0]["expansions"]
    assert any(r["expansions"] > first + 1 for r in full.params["anytime"][1:])
    capped = plan_whole_body(body, "optimal", start, goal=goal, max_expansions=first + 1,
                             search=SearchOptions(time_limit=3600))
    check_path(body, capped)
    runs = capped.params["anytime"]
    assert capped.params["bound"] == runs[-2]["inflation"] and "gave up" in runs[-1]["stopped"]
    assert capped.fitness == pytest.approx(min(r["cost"] for r in runs[:-1]))


def test_the_anytime_searches_reuse_each_other():
    """ARA*: each search after the first goes on from the last one's states (its queue and
    the cheaper ways into expanded states it kept), so it expands no more states than a
    fresh search at its inflation, and fewer in all; the last ends at the optimum."""
    import math

    from crplan.planners.whole_body import _Problem

    body, start, goal = wall_problem()
    plain = plan_whole_body(body, "optimal", start, goal=goal)
    anytime = plan_whole_body(body, "optimal", start, goal=goal,
                              search=SearchOptions(time_limit=3600))
    runs = anytime.params["anytime"]
    problem = _Problem.make(body, ("distance", "motor", "mechanical", "accuracy"), None, None)
    s, g = problem.check_free(start, "start"), problem.check_free(goal, "goal")
    fresh = [problem._search_once(s, g, None, True, 10**8, True, r["inflation"],
                                  math.inf)[1] for r in runs]
    assert [r["inflation"] for r in runs] == list(ANYTIME_INFLATIONS)
    assert runs[0]["expansions"] == fresh[0]
    assert all(r["expansions"] <= f for r, f in zip(runs[1:], fresh[1:]))
    assert sum(r["expansions"] for r in runs[1:]) < sum(fresh[1:])
    assert anytime.fitness == pytest.approx(plain.fitness, rel=1e-12)
    assert anytime.params["bound"] == 1.0


def test_a_reusing_anytime_search_grows_its_queue_and_store_as_it_goes(monkeypatch):
    """The kept entries (at the queue's far end) survive the queue's and the sparse
    store's growth: with a one-row queue and a 64-slot table, which grow many times within
    each search, the schedule makes the same searches as with room from the start."""
    from crplan.planners import whole_body

    body, start, goal = wall_problem()
    roomy = plan_whole_body(body, "optimal", start, goal=goal,
                            search=SearchOptions(time_limit=3600, store="sparse"))
    monkeypatch.setattr(whole_body, "HEAP_ROWS", 1)
    monkeypatch.setattr(whole_body, "SPARSE_FIRST_SLOTS", 64)
    whole_body._Workspace._spare.clear()
    tight = plan_whole_body(body, "optimal", start, goal=goal,
                            search=SearchOptions(time_limit=3600, store="sparse"))
    strip = [{k: v for k, v in r.items() if k != "seconds"} for r in roomy.params["anytime"]]
    assert [{k: v for k, v in r.items() if k != "seconds"}
            for r in tight.params["anytime"]] == strip
    assert tight.states == roomy.states and tight.fitness == roomy.fitness


@pytest.mark.parametrize("point", [(400.0, 0.0, 100.0), (300.0, 300.0, 0.0),
                                   (-300.0, 100.0, -100.0)])
def test_an_anytime_plan_toward_a_goal_point_ends_at_the_optimum(point):
    """Toward a goal point the heuristic is not 0 at the goal configuration: the reusing
    searches queue the goal again with it (queued at its bare cost, it popped too early
    and the schedule stopped at its first path, saying bound 1.0)."""
    body, start, _ = wall_problem()
    plain = plan_whole_body(body, "optimal", start, goal_point=point)
    anytime = plan_whole_body(body, "optimal", start, goal_point=point,
                              search=SearchOptions(time_limit=3600))
    check_path(body, anytime)
    assert anytime.goal == plain.goal and anytime.params["bound"] == 1.0
    assert anytime.fitness == pytest.approx(plain.fitness, rel=1e-12)
    for run in anytime.params["anytime"]:
        assert plain.fitness - 1e-9 <= run["cost"] <= run["inflation"] * plain.fitness + 1e-9


def test_an_eager_anytime_plan_runs_eager_searches(monkeypatch):
    """``SearchOptions(lazy=False, time_limit=...)``: each search of the schedule checks
    every improving neighbour at once (fresh searches), and ends at the optimum."""
    from crplan.planners import whole_body

    body, start, goal = wall_problem()
    seen = []
    once = whole_body._Problem._search_once

    def spy(self, *args):
        seen.append(args[5])  # its lazy argument
        return once(self, *args)

    monkeypatch.setattr(whole_body._Problem, "_search_once", spy)
    eager = plan_whole_body(body, "optimal", start, goal=goal,
                            search=SearchOptions(lazy=False, time_limit=3600))
    assert seen == [False] * len(ANYTIME_INFLATIONS)
    monkeypatch.setattr(whole_body._Problem, "_search_once", once)
    plain = plan_whole_body(body, "optimal", start, goal=goal)
    assert eager.fitness == pytest.approx(plain.fitness, rel=1e-12)


def test_an_anytime_plan_that_starts_at_its_goal():
    """The start is its own goal: every search of the schedule ends at once (the start,
    queued again, has no move to re-check), the proven optimum the empty path."""
    body, start, _ = wall_problem()
    r = plan_whole_body(body, "optimal", start, goal=start,
                        search=SearchOptions(time_limit=3600))
    assert r.states == [start] and r.params["bound"] == 1.0
    assert [x["inflation"] for x in r.params["anytime"]] == list(ANYTIME_INFLATIONS)
    tip = body.backbone_of_indices(list(start))[-1].tolist()
    p = plan_whole_body(body, "optimal", start, goal_point=tip,
                        search=SearchOptions(time_limit=3600))
    assert p.states == [start] and p.params["bound"] == 1.0


def test_each_reusing_search_logs_the_cost_of_its_own_path():
    """A reusing search can pop the goal before the descendants of a state it made cheaper
    are expanded again, so the goal's stored cost can exceed its path's: each search's
    logged cost is its path's (the oracle: evaluate_path's F toward the goal
    configuration), 40 random tasks among random spheres."""
    import math

    from crplan.planners.whole_body import _Problem

    env = build_environment("cc", SectionParameters(steps_per_move=70))
    rng = np.random.default_rng(1)
    checked = 0
    while checked < 40:
        body = Body(env, 2, Scene.from_dict({"obstacles": [
            {"type": "sphere", "center": [float(rng.uniform(-200, 200)),
                                          float(rng.uniform(-200, 200)),
                                          float(rng.uniform(60, 280))],
             "radius": float(rng.uniform(10, 50))} for _ in range(3)]}))
        start, goal = (tuple(int(x) for x in rng.integers(0, env.n_points, 2))
                       for _ in range(2))
        if min(body.clearance_of_indices(list(c)) for c in (start, goal)) < 0:
            continue
        problem = _Problem.make(body, ("distance", "motor", "mechanical", "accuracy"),
                                None, None)
        try:
            runs = list(problem._reusing(np.array(start), np.array(goal), None, 10**7,
                                         math.inf))
        except NoPath:
            continue
        checked += 1
        for inflation, states, _, cost in runs:
            if isinstance(states, list):
                oracle = evaluate_path(body, states).fitness
                assert cost == pytest.approx(oracle, rel=1e-9), (start, goal, inflation)
