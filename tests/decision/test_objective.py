import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from crplan.decision.criteria import CustomCriterion, SectionWear
from crplan.decision.objective import MultiFitness, auto_reference
from crplan.errors import ParameterError
from crplan.geometry.environments import build_environment


def test_criteria_by_hand_env2(env2):
    # 30 -> 31 -> 32: two steps of motor 1 from straight up in the diamond
    path = [30, 31, 32]
    p = env2.points
    assert np.allclose(p[31], [140 * math.sin(math.pi / 10), 0,
                               140 * math.cos(math.pi / 10)])
    f = MultiFitness(env2, [1, 1, 1, 1], p[40])
    e = f.evaluate(path)
    dist = np.linalg.norm(p[31] - p[30]) + np.linalg.norm(p[32] - p[31])
    assert e.criteria["distance"] == pytest.approx(dist)
    assert e.criteria["motor"] == 140
    assert e.criteria["mechanical"] == 2
    assert e.criteria["accuracy"] == pytest.approx(np.linalg.norm(p[32] - p[40]))
    assert e.fitness == pytest.approx(dist + 140 + 2 + np.linalg.norm(p[32] - p[40]))
    w = [0.75, 0.083, 0.083, 0.083]
    e2 = MultiFitness(env2, w, p[40]).evaluate(path)
    assert e2.fitness == pytest.approx(np.dot(w, list(e.criteria.values())))


def test_wear_factors_by_hand(env2):
    # motor 1 of this section has made 300 steps, motor 2 none; robot mean 100 steps
    seg = np.zeros(env2.n_edges)
    e = env2.edge_ids([30], [31])[0]
    seg[e] = 9  # mean over edges = 9 / 100 = 0.09
    wear = SectionWear.from_counts(np.array([300, 0]), 100.0, seg)
    f = MultiFitness(env2, [0, 1, 1, 0], env2.points[31], wear=wear)
    ev = f.evaluate([30, 31])
    assert env2.edge_motor[e] == 1
    assert ev.criteria["motor"] == pytest.approx(70 * 301 / 101)
    assert ev.criteria["mechanical"] == pytest.approx(10 / 1.09)


def test_no_history_gives_total_steps(env1):
    f = MultiFitness(env1, [0, 1, 0, 0], env1.points[3])
    assert f.evaluate([50, 72, 79, 80]).criteria["motor"] == 210


def test_invalid_steps_are_penalised(env1):
    f = MultiFitness(env1, [1, 1, 1, 1], env1.points[3], invalid_step_penalty=1000)
    e = f.evaluate([50, 3, 72])
    assert e.invalid_steps == 2
    assert not e.valid
    assert e.fitness >= 2000


def test_custom_criterion(env2):
    height = CustomCriterion("height", terminal=lambda env, g, n: env.points[n, 2])
    hops = CustomCriterion("hops", edge=lambda env, wear: np.ones(env.n_edges))
    f = MultiFitness(env2, [1, 2], env2.points[40], criteria=(height, hops))
    e = f.evaluate([30, 31])
    assert e.criteria == pytest.approx({"height": env2.points[31, 2], "hops": 1})
    assert e.fitness == pytest.approx(env2.points[31, 2] + 2)
    with pytest.raises(ParameterError):
        CustomCriterion("nothing")


def test_normalisation(env1):
    ref = auto_reference(env1)
    f = MultiFitness(env1, [1, 1, 1, 1], env1.points[3], reference=ref)
    e = f.evaluate([50, 72, 79])
    expected = sum(v / ref[k] for k, v in e.criteria.items())
    assert e.fitness == pytest.approx(expected)


@pytest.mark.parametrize("weights", [[1, 1, 1], [1, 1, 1, -1], [1, 1, 1, float("nan")]])
def test_bad_weights(env1, weights):
    with pytest.raises(ParameterError, match="weights"):
        MultiFitness(env1, weights, env1.points[3])


@settings(max_examples=60, deadline=None)
@given(st.data())
def test_batch_and_single_agree(env1, data):
    rng = np.random.default_rng(data.draw(st.integers(0, 10_000)))
    seg = rng.integers(0, 20, env1.n_edges)
    wear = SectionWear.from_counts(rng.integers(0, 500, 2), 200.0, seg)
    f = MultiFitness(env1, rng.random(4), env1.points[rng.integers(165)], wear=wear)
    paths = []
    for _ in range(data.draw(st.integers(1, 8))):
        n = data.draw(st.integers(1, 10))
        path = [int(rng.integers(165))]
        for _ in range(n - 1):
            # mostly neighbours, sometimes a jump
            if rng.random() < 0.8:
                nb = env1.neighbours(path[-1])
                path.append(int(nb[rng.integers(len(nb))]))
            else:
                path.append(int(rng.integers(165)))
        paths.append(path)
    batch = f.evaluate_batch(paths)
    for k, p in enumerate(paths):
        e = f.evaluate(p)
        assert batch.fitness[k] == pytest.approx(e.fitness)
        assert batch.invalid_steps[k] == e.invalid_steps
        assert batch.criteria[k] == pytest.approx(list(e.criteria.values()))
        # the edge/terminal split planners use gives the same F on valid paths
        if e.valid:
            eid = env1.edge_ids(p[:-1], p[1:])
            assert f.edge_weight[eid].sum() + f.terminal(p[-1])[0] == pytest.approx(e.fitness)


@pytest.mark.parametrize("kind", [1, 2])
def test_criteria_floors_equal_the_smallest_edge_costs(kind):
    """The paper's criteria give their smallest edge cost from small arrays; it must be
    the very minimum of their costs, with wear from counts and wear given directly."""
    from crplan.decision.criteria import MechanicalDamage, MotorDamage, SectionWear
    from crplan.geometry.section import SectionParameters

    env = build_environment(kind, SectionParameters(steps_per_move=35))
    rng = np.random.default_rng(kind)
    wears = [SectionWear.none(env),
             SectionWear.from_counts(rng.integers(0, 900, 2), 400.0,
                                     rng.integers(0, 40, env.n_edges)),
             SectionWear(rng.uniform(0.5, 2, 2), rng.uniform(0.5, 2, env.n_edges))]
    for wear in wears:
        for criterion in (MotorDamage(), MechanicalDamage()):
            assert criterion.edge_cost_floor(env, wear) == criterion.edge_costs(env, wear).min()
        obj = MultiFitness(env, [1, 2, 3, 4], env.points[0], wear=wear)
        b, c = obj.edge_bounds()
        assert b == 1 and c == 2 * MotorDamage().edge_costs(env, wear).min() + 3 * np.min(
            wear.segment_factor)


def test_with_goal_equals_a_fresh_objective(env1):
    from crplan.decision.criteria import SectionWear

    rng = np.random.default_rng(4)
    wear = SectionWear.from_counts(rng.integers(0, 900, 2), 400.0,
                                   rng.integers(0, 40, env1.n_edges))
    base = MultiFitness(env1, [0.2, 0.3, 0.1, 0.4], env1.points[0], wear=wear)
    base.terminal_all()  # cached for the old goal: must not leak into the new one
    paths = [[int(x) for x in rng.integers(env1.n_points, size=5)] for _ in range(20)]
    for g in (3, 77, 160):
        moved = base.with_goal(env1.points[g])
        fresh = MultiFitness(env1, [0.2, 0.3, 0.1, 0.4], env1.points[g], wear=wear)
        assert np.array_equal(moved.terminal_all(), fresh.terminal_all())
        assert np.array_equal(moved.evaluate_batch(paths).fitness,
                              fresh.evaluate_batch(paths).fitness)
        assert moved.edge_bounds() == fresh.edge_bounds()
    assert np.array_equal(base.goal_point, env1.points[0])
    with pytest.raises(ParameterError, match="goal point"):
        base.with_goal([1.0, 2.0])
