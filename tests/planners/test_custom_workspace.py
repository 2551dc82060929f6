"""A workspace type written outside crplan (tests/workspaces/square_grid.py) plugs in
through the registry and every planner, the robot, the store and the CLI plan on it."""

import numpy as np
import pytest
from scipy.sparse.csgraph import dijkstra

from crplan.decision.objective import MultiFitness
from crplan.geometry import environments
from crplan.geometry.global_environment import GlobalEnvironment
from crplan.geometry.section import SectionParameters
from crplan.planners import PLANNERS, make_planner
from crplan.planners.robot_plan import plan_robot
from tests.conftest import validate_path
from tests.workspaces.square_grid import SquareGrid


@pytest.fixture
def grid_registered(monkeypatch):
    monkeypatch.setitem(environments.WORKSPACES, SquareGrid.kind, SquareGrid)
    return environments.build_environment("grid", SectionParameters(steps_per_move=70))


def test_registry_builds_and_names_it(grid_registered):
    env = grid_registered
    assert environments.parse_kind("grid") == "grid"
    assert "grid" in environments.workspace_kinds()
    assert env.n_points == 121 and env.n_edges == 2 * 11 * 10
    assert env.info()["classes"] == {"centre": 81, "rim": 40}
    assert np.allclose(env.points[env.straight_up], [0, 0, 140])


@pytest.mark.parametrize("name", sorted(PLANNERS))
def test_every_planner_plans_on_it(grid_registered, name):
    env = grid_registered
    rng = np.random.default_rng(5)
    start, goal = 0, env.n_points - 1
    obj = MultiFitness(env, [1, 1, 1, 1], env.points[goal])
    found = make_planner(name).plan_section(obj, start, goal, rng)
    validate_path(env, found.path, start)
    f = obj.evaluate(found.path).fitness
    best = dijkstra(env.to_scipy(obj.edge_weight), indices=start)[goal]
    relaxed = make_planner("optimal-relaxed").plan_section(obj, start, goal, rng).path
    # the accuracy term is 0 at the goal: no path there beats the exact optimum, and no
    # path of at most 13 points beats the relaxed one (the GA's search space)
    assert f >= (best if found.path[-1] == goal else obj.evaluate(relaxed).fitness) - 1e-9
    if name in ("optimal", "pareto", "wear-spreading", "ga-waypoints"):
        assert found.path[-1] == goal
    if name == "optimal":
        assert f == pytest.approx(best, rel=1e-12)


def test_compiled_and_plain_searches_agree_on_it(grid_registered):
    env = grid_registered
    rng = np.random.default_rng(2)
    for _ in range(20):
        s, g = (int(x) for x in rng.integers(env.n_points, size=2))
        obj = MultiFitness(env, rng.random(4), env.points[g])
        for name in ("astar", "optimal"):
            fast = make_planner(name).plan_section(obj, s, g, rng).path
            slow = make_planner(name, compiled=False).plan_section(obj, s, g, rng).path
            assert obj.evaluate(fast).fitness == pytest.approx(obj.evaluate(slow).fitness,
                                                               rel=1e-12, abs=1e-9)


def test_a_robot_of_two_grid_sections_plans_executes_and_records(grid_registered, tmp_path):
    from crplan.robot import Robot
    from crplan.wear.store import WearStore

    env = grid_registered
    with WearStore.create(tmp_path / "f.db") as store:
        store.add_robot("g", env, sections=2)
        robot = Robot(store, "g")
        result = robot.plan(make_planner("optimal"), [0, env.n_points - 1], [1, 1, 1, 1])
        robot.execute(result)
        assert robot.pose == (0, env.n_points - 1)
        assert store.motor_steps("g").sum() == 4 * 5 * 70  # 10 moves of 70 steps each side
    g = GlobalEnvironment.uniform(env, 2)
    r = plan_robot(g, make_planner("astar"), [env.straight_up] * 2, [0, 1], [1, 1, 1, 1])
    assert r.reached
