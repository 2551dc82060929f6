"""A lifetime simulation under other criteria than the paper's four: every criterion of
the registry is usable by every planner, in planning and in the task's completion."""

import numpy as np

from crplan.experiments.lifetime import Setting, simulate


def test_wear_spreading_as_a_criterion_changes_the_optimal_planners_life():
    plain = simulate(2, 1, Setting("optimal", (1.0,), criteria=("distance",)), 150,
                     seed=3, segment_limit=None)
    spread = simulate(2, 1, Setting("optimal", (1.0, 1.0),
                                    criteria=("distance", "wear_spreading")), 150, seed=3,
                      segment_limit=None)
    assert plain["tasks"] == spread["tasks"] == 150
    # the same goals; pricing the most-worn segments out spreads the wear
    assert spread["max_segment_wear"] <= plain["max_segment_wear"]
    assert spread["mean_extra_distance"] >= plain["mean_extra_distance"]
    assert not np.array_equal(np.array(spread["traversals"][0]),
                              np.array(plain["traversals"][0]))


def test_the_shortest_setting_is_the_marked_baseline():
    from crplan.experiments.lifetime import default_compare_settings

    marked = [s for s in default_compare_settings() if s.baseline]
    assert [s.label for s in marked] == ["shortest (distance only)"]
