"""Choices among computed numbers equal to rounding follow a documented rule
(crplan.ties), not the last bit (issue 28)."""

import numpy as np
import pytest

from crplan.geometry.environments import build_environment
from crplan.geometry.global_environment import GlobalEnvironment
from crplan.ties import first_minimum, is_below, order


@pytest.mark.parametrize("noise", [0.0, 1e-15, -1e-15, 3e-13])
def test_first_minimum_ignores_rounding_noise(noise):
    assert first_minimum([5.0 * (1 + noise), 5.0, 7.0]) == 0
    assert first_minimum([5.0, 5.0 * (1 + abs(noise)), 7.0]) == 0
    assert first_minimum([5.0, 4.9, 7.0]) == 1  # a real difference still decides


def test_a_later_candidate_must_be_really_better():
    assert not is_below(1.0 - 1e-14, 1.0) and is_below(0.999, 1.0)


def test_ties_are_ordered_by_the_next_key_and_real_differences_by_value():
    values = [1.0 + 1e-14, 1.0, 1.0 + 1e-6, 0.5]
    assert order(values, np.array([0, 1, 2, 3])).tolist() == [3, 0, 1, 2]
    assert order(values, np.array([3, 2, 1, 0])).tolist() == [3, 1, 0, 2]


def test_nearest_breaks_equal_distances_by_index_coordinates():
    # Environment 2 is symmetric in x: a point on the y-z plane is as far from the points
    # at +x as from their mirror images at -x; the distances are computed separately and
    # may differ in the last bit, the order must not
    g = GlobalEnvironment.uniform(build_environment(2), 1)
    env = g.sections[0]
    target = np.array([0.0, env.points[:, 1].max() / 3, 100.0])
    got = g.nearest(target, k=6)
    errors = [e for _, _, e in got]
    for (a, _, ea), (b, _, eb) in zip(got, got[1:]):
        if abs(ea - eb) <= 1e-9 * max(ea, eb):
            assert a < b  # ties in index order
    assert all(b >= a - 1e-9 * a for a, b in zip(errors, errors[1:]))
