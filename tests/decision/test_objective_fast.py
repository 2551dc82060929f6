"""``MultiFitness.evaluate`` (one path, its own fast code) gives the very values of
``evaluate_batch([path])``: every criterion, F and the invalid steps equal bit for bit,
and the same errors."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from crplan.decision.criteria import CustomCriterion, SectionWear, WearSpreading, paper_criteria
from crplan.decision.objective import MultiFitness
from crplan.errors import ParameterError
from crplan.geometry.environments import build_environment

_ENVS = {kind: build_environment(kind) for kind in (1, 2)}

#: Beyond the paper's four: a criterion with an edge and a terminal cost, and one whose
#: edge costs are mostly zero.
_EXTRA = (
    CustomCriterion("both", edge=lambda env, wear: env.edge_lengths() * 0.1 + 1 / 3,
                    terminal=lambda env, g, n: env.points[n, 2] / 7),
    WearSpreading(),
)


@st.composite
def _cases(draw):
    env = _ENVS[draw(st.sampled_from((1, 2)))]
    n = env.n_points
    steps = draw(st.lists(st.tuples(st.booleans(), st.integers(0, 10**6)),
                          min_size=0, max_size=40))
    path = [draw(st.integers(0, n - 1))]
    for jump, r in steps:  # a neighbour, or (a jump) any point: an invalid step mostly
        nbr = env.neighbours(path[-1])
        path.append(r % n if jump or not nbr.size else int(nbr[r % nbr.size]))
    extra = draw(st.booleans())
    criteria = paper_criteria() + (_EXTRA if extra else ())
    weights = draw(st.lists(st.floats(0, 10, allow_nan=False), min_size=len(criteria),
                            max_size=len(criteria)))
    wear = None
    if draw(st.booleans()):
        rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
        wear = SectionWear.from_counts(rng.integers(0, 500, env.motors), 137.0,
                                       rng.integers(0, 50, env.n_edges))
    goal = env.points[draw(st.integers(0, n - 1))] + draw(st.floats(-3, 3))
    penalty = draw(st.sampled_from((10_000.0, 0.1, 3)))
    return env, path, criteria, weights, wear, goal, penalty


@settings(max_examples=300, deadline=None)
@given(_cases())
def test_one_path_evaluates_to_the_batchs_very_floats(case):
    env, path, criteria, weights, wear, goal, penalty = case
    f = MultiFitness(env, weights, goal, wear=wear, criteria=criteria,
                     invalid_step_penalty=penalty)
    one = f.evaluate(path)
    batch = f.evaluate_batch([path])
    # == on floats: bit for bit (no NaN here); their reprs too, so -0.0 != 0.0 counts
    assert list(one.criteria) == f.criterion_names
    assert [repr(v) for v in one.criteria.values()] == [repr(float(v))
                                                        for v in batch.criteria[0]]
    assert repr(one.fitness) == repr(float(batch.fitness[0]))
    assert one.invalid_steps == int(batch.invalid_steps[0])
    assert one.last == path[-1]
    assert isinstance(one.fitness, float) and isinstance(one.invalid_steps, int)


def test_the_cases_include_invalid_steps_and_long_paths():
    # the property above is only worth something if its paths have invalid steps
    env = _ENVS[2]
    f = MultiFitness(env, [1, 1, 1, 1], env.points[0])
    far = int(np.argmax(np.linalg.norm(env.points - env.points[0], axis=1)))
    assert f.evaluate([0, far, 0]).invalid_steps == 2
    assert f.evaluate([0, far, 0]).fitness == f.evaluate_batch([[0, far, 0]]).fitness[0]


@pytest.mark.parametrize("kind", [1, 2])
@pytest.mark.parametrize("path", [[], [0, -1], [3, 10**6, -2], [-5]])
def test_bad_paths_raise_the_batchs_error(kind, path):
    env = _ENVS[kind]
    f = MultiFitness(env, [1, 1, 1, 1], env.points[0])
    with pytest.raises(ParameterError) as batch:
        f.evaluate_batch([path])
    with pytest.raises(ParameterError) as one:
        f.evaluate(path)
    assert str(one.value) == str(batch.value)


def test_paths_as_arrays_and_tuples_evaluate_alike():
    env = _ENVS[1]
    f = MultiFitness(env, [0.3, 0.2, 0.1, 0.4], env.points[7])
    path = [env.straight_up, *map(int, env.neighbours(env.straight_up)[:1])]
    want = f.evaluate(path)
    assert f.evaluate(np.array(path)) == want
    assert f.evaluate(tuple(path)) == want


@pytest.mark.parametrize("kind", [1, 2])
def test_kept_terminal_arrays_are_those_computed_afresh(kind):
    env = _ENVS[kind]
    base = MultiFitness(env, [0.3, 0.2, 0.1, 0.4], env.points[0])
    base.keep_terminals(3)
    for goal in (5, 9, 5, 11, 12, 5, 9):  # hits, and drops beyond three goals
        got = base.with_goal(env.points[goal]).terminal_all()
        want = MultiFitness(env, [0.3, 0.2, 0.1, 0.4], env.points[goal]).terminal_all()
        # exact, by design: the kept array is a copy of the one computed for that goal
        assert got.tobytes() == want.tobytes()
        got[:] = -1.0  # each caller's own copy: the kept array is untouched
    # 9 is kept (the last three: 12, 5, 9), its array as computed
    assert base.with_goal(env.points[9]).terminal_all().tobytes() == MultiFitness(
        env, [0.3, 0.2, 0.1, 0.4], env.points[9]).terminal_all().tobytes()
