import itertools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from crplan.errors import ParameterError
from crplan.geometry.environments import build_environment
from crplan.geometry.global_environment import GlobalEnvironment, rotation_z_to
from crplan.geometry.section import SectionParameters


def test_translate_tip_is_the_sum(env1):
    g = GlobalEnvironment.uniform(env1, 4)
    idx = [50, 47, 30, 30]
    assert np.allclose(g.tip(idx), env1.points[idx].sum(axis=0))
    assert np.allclose(g.tip([82] * 4), [0, 0, 560])


def test_rotate_tip_by_hand(env2):
    g = GlobalEnvironment.uniform(env2, 2, "rotate")
    # lower section bent, upper straight in its own frame: continues the lower rod
    i = 31
    d = env2.points[i] / 140
    assert np.allclose(g.tip([i, env2.straight_up]), env2.points[i] + 140 * d)
    # straight lower section: the upper section's frame is the world frame
    assert np.allclose(g.tip([env2.straight_up, 40]), env2.points[40] + [0, 0, 140])


@given(st.lists(st.floats(-1, 1), min_size=3, max_size=3))
def test_rodrigues_is_a_rotation_taking_z_to_d(v):
    d = np.array(v) + np.array([0, 0, 1.5])
    d = d / np.linalg.norm(d)
    r = rotation_z_to(d)
    assert np.allclose(r @ [0, 0, 1], d)
    assert np.allclose(r @ r.T, np.eye(3), atol=1e-12)
    assert np.linalg.det(r) == pytest.approx(1.0)


def _brute(g, point, k):
    sizes = [e.n_points for e in g.sections]
    idx = np.array(list(itertools.product(*[range(n) for n in sizes])))
    err = np.linalg.norm(g.tips(idx) - point, axis=1)
    return np.sort(err)[:k]


@settings(max_examples=25, deadline=None)
@given(st.floats(-250, 250), st.floats(-250, 250), st.floats(0, 300), st.integers(1, 6))
def test_nearest_two_sections_matches_brute_force(x, y, z, k):
    env = build_environment(1)
    for comp in ("translate", "rotate"):
        g = GlobalEnvironment.uniform(env, 2, comp)
        found = g.nearest([x, y, z], k)
        assert [e for _, _, e in found] == pytest.approx(_brute(g, np.array([x, y, z]), k))
        for idx, tip, err in found:
            assert np.allclose(g.tip(idx), tip)
            assert np.linalg.norm(tip - [x, y, z]) == pytest.approx(err)


@pytest.mark.parametrize("sections", [1, 3, 4])
def test_nearest_more_sections_matches_brute_force(sections):
    env = build_environment(2, SectionParameters(steps_per_move=350))  # 5 points
    g = GlobalEnvironment.uniform(env, sections)
    rng = np.random.default_rng(3)
    for _ in range(5):
        p = rng.uniform([-200, -200, 0], [200, 200, 140 * sections])
        found = g.nearest(p, 4)
        assert [e for _, _, e in found] == pytest.approx(_brute(g, p, 4))


def test_nearest_bad_input(env1):
    g = GlobalEnvironment.uniform(env1, 2)
    with pytest.raises(ParameterError, match="three finite"):
        g.nearest([1, 2], 3)
    with pytest.raises(ParameterError, match="k 0"):
        g.nearest([1, 2, 3], 0)
    with pytest.raises(ParameterError, match="2 indices"):
        g.tip([1, 2, 3])
    with pytest.raises(ParameterError, match="composition"):
        GlobalEnvironment.uniform(env1, 2, "twist")
