"""The compiled code paths against straightforward implementations on the same inputs."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from crplan.decision.ahp import preset_weights
from crplan.decision.criteria import SectionWear
from crplan.decision.objective import MultiFitness
from crplan.geometry.environments import build_environment
from crplan.geometry.section import SectionParameters
from crplan.planners import make_planner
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
