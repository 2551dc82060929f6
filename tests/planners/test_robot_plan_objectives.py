"""plan_robot builds each section's objective once per plan and keeps those without wear
on crplan's criteria between plans: the plans are those of objectives built afresh."""

import gc
import weakref

import numpy as np
import pytest

from crplan.decision.criteria import paper_criteria
from crplan.geometry.environments import build_environment
from crplan.geometry.global_environment import GlobalEnvironment
from crplan.planners import make_planner
from crplan.planners.robot_plan import _BASES, plan_robot


def _same(a, b):
    # exact, by design: a kept objective is one built by the same code from the same
    # weights' bits (robot_plan keys them so), so it must give the very floats a fresh
    # one gives; repr tells -0.0 from 0.0
    assert repr(a.fitness) == repr(b.fitness)
    for x, y in zip(a.sections, b.sections, strict=True):
        assert (x.path, x.criteria, repr(x.fitness), x.evaluations, x.expansions) == (
            y.path, y.criteria, repr(y.fitness), y.evaluations, y.expansions)


@pytest.mark.parametrize("kind", [1, 2])
@pytest.mark.parametrize("planner", ["ga", "astar", "optimal"])
def test_kept_objectives_plan_as_objectives_built_afresh(kind, planner):
    g = GlobalEnvironment.uniform(build_environment(kind), 2)
    rng = np.random.default_rng(kind)
    n = g.sections[0].n_points
    for weights in ([1, 1, 1, 1], [0.25] * 4, [0.7, 0.1, 0.1, 0.1], [1, 1, 1, 1]):
        start, goal = rng.integers(n, size=2).tolist(), rng.integers(n, size=2).tolist()
        kept = plan_robot(g, make_planner(planner), start, goal, weights, seed=3)
        # criterion objects: never kept, built for this plan
        fresh = plan_robot(g, make_planner(planner), start, goal, weights, seed=3,
                           criteria=paper_criteria())
        _same(kept, fresh)
        by_name = plan_robot(g, make_planner(planner), start, goal, weights, seed=3,
                             criteria=["distance", "motor", "mechanical", "accuracy"])
        _same(by_name, fresh)


def test_goal_point_candidates_aimed_from_one_objective_per_section():
    g = GlobalEnvironment.uniform(build_environment(2), 2)
    point = g.sections[0].points[17] * 1.3
    kept = plan_robot(g, make_planner("ga"), [30, 30], None, [1, 1, 1, 1],
                      goal_point=point, seed=5)
    fresh = plan_robot(g, make_planner("ga"), [30, 30], None, [1, 1, 1, 1],
                       goal_point=point, seed=5, criteria=paper_criteria())
    _same(kept, fresh)
    assert kept.tip_error == fresh.tip_error


def test_a_zero_weight_and_a_negative_zero_weight_are_kept_apart():
    g = GlobalEnvironment.uniform(build_environment(2), 1)
    env = g.sections[0]
    plan_robot(g, make_planner("optimal"), [30], [30], [0.0, 0.0, 0.0, 1.0])
    plan_robot(g, make_planner("optimal"), [30], [30], [-0.0, 0.0, 0.0, 1.0])
    assert len(_BASES[env]) == 2


def test_kept_objectives_do_not_keep_their_environment_alive():
    env = build_environment(2)
    g = GlobalEnvironment.uniform(env, 2)
    plan_robot(g, make_planner("ga"), [30, 30], [3, 14], [1, 1, 1, 1], seed=1)
    assert _BASES[env]  # kept...
    ref = weakref.ref(env)
    del env, g
    gc.collect()
    assert ref() is None  # ...and freed with the environment
