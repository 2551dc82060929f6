"""The GAs' shared operators on hand-checked cases, with scripted draws: each test names
the values the generator hands out and the calls the operator must make, in order."""

import numpy as np
import pytest

from crplan.errors import ParameterError
from crplan.planners import make_planner
from crplan.planners.operators import (
    CutAndSpliceCrossover,
    OneGeneMutation,
    RandomPoint,
    RouletteSelection,
    SinglePointCrossover,
    mate,
)


class ScriptedRng:
    """Hands out the given values in order and records every call."""

    def __init__(self, *values):
        self.values = list(values)
        self.calls = []

    def random(self):
        self.calls.append(("random",))
        return self.values.pop(0)

    def integers(self, *args):
        self.calls.append(("integers", *args))
        return self.values.pop(0)


# ---------------------------------------------------------------- selection
def test_roulette_probability_is_proportional_to_one_over_f():
    p = RouletteSelection().probabilities(np.array([1.0, 3.0, 2.0]))
    # 1/F = 1, 1/3, 1/2: sum 11/6
    assert p.tolist() == pytest.approx([6 / 11, 2 / 11, 3 / 11])


def test_roulette_never_picks_a_non_finite_f_and_floors_zero():
    sel = RouletteSelection()
    assert sel.probabilities(np.array([1.0, np.inf, np.nan, 3.0])).tolist() == pytest.approx(
        [0.75, 0.0, 0.0, 0.25])
    p = sel.probabilities(np.array([0.0, 1.0]))  # 1/1e-12 against 1
    assert p[0] == pytest.approx(1.0) and p[1] == pytest.approx(1e-12)
    assert sel.probabilities(np.array([np.inf, np.inf])).tolist() == [0.5, 0.5]


def test_roulette_draws_as_many_parents_as_chromosomes_with_those_odds():
    rng = np.random.default_rng(0)
    sel = RouletteSelection()
    assert sel(np.array([np.inf, 2.0, np.inf]), rng).tolist() == [1, 1, 1]
    picks = np.concatenate([sel(np.array([1.0, 2.0]), rng) for _ in range(5000)])
    assert picks.size == 10000
    assert np.mean(picks == 0) == pytest.approx(2 / 3, abs=0.02)  # 1 : 1/2


# ---------------------------------------------------------------- crossover
def test_single_point_crossover_swaps_tails_after_the_drawn_gene():
    rng = ScriptedRng(0.5, 2)
    a, b = SinglePointCrossover()((0, 1, 2, 3), (0, 5, 6), rng)
    assert (a, b) == ((0, 1, 6), (0, 5, 2, 3))
    assert rng.calls == [("random",), ("integers", 1, 3)]  # cut within the shorter parent


def test_single_point_crossover_keeps_parents_above_its_rate_or_when_too_short():
    rng = ScriptedRng(0.7)
    assert SinglePointCrossover(0.6)((0, 1, 2), (0, 4, 5), rng) == ((0, 1, 2), (0, 4, 5))
    assert rng.calls == [("random",)]
    rng = ScriptedRng()
    assert SinglePointCrossover()((0,), (0, 4, 5), rng) == ((0,), (0, 4, 5))
    assert rng.calls == []


def test_single_point_crossover_never_moves_the_first_gene():
    rng = np.random.default_rng(1)
    cross = SinglePointCrossover()
    for _ in range(200):
        a, b = cross((0, 1, 2, 3, 4), (9, 8, 7), rng)
        assert (a[0], b[0]) == (0, 9)
        assert sorted(a + b) == sorted((0, 1, 2, 3, 4, 9, 8, 7))


def test_cut_and_splice_cuts_each_parent_at_its_own_place():
    rng = ScriptedRng(1, 0)
    a, b = CutAndSpliceCrossover()((1, 2, 3), (7, 8), rng)
    assert (a, b) == ((1, 7, 8), (2, 3))
    assert rng.calls == [("integers", 4), ("integers", 3)]  # cuts 0 .. len
    rng = ScriptedRng(3, 0)
    assert CutAndSpliceCrossover(max_genes=2)((1, 2, 3), (7, 8), rng) == ((1, 2), ())


# ---------------------------------------------------------------- mutation
def test_mutation_replaces_one_gene_after_the_fixed_ones():
    rng = ScriptedRng(0.05, 2, 42)
    mutate = OneGeneMutation(0.1, fixed=1)
    assert mutate((4, 5, 6), RandomPoint(50), rng) == (4, 5, 42)
    assert rng.calls == [("random",), ("integers", 1, 3), ("integers", 50)]


def test_mutation_hands_the_old_gene_to_the_sampler():
    rng = ScriptedRng(0.0, 0)
    assert OneGeneMutation(0.5)((4, 5), lambda gene, r: gene * 10, rng) == (40, 5)
    assert rng.calls == [("random",), ("integers", 0, 2)]


def test_mutation_keeps_the_chromosome_above_its_rate_or_with_nothing_to_change():
    rng = ScriptedRng(0.1)
    assert OneGeneMutation(0.1)((4, 5), RandomPoint(9), rng) == (4, 5)  # 0.1 >= 0.1
    assert rng.calls == [("random",)]
    rng = ScriptedRng()
    assert OneGeneMutation(1.0, fixed=1)((4,), RandomPoint(9), rng) == (4,)
    assert OneGeneMutation(1.0)((), RandomPoint(9), rng) == ()
    assert rng.calls == []


def test_mutation_at_rate_one_always_changes_a_gene_and_never_the_start():
    rng = np.random.default_rng(2)
    mutate = OneGeneMutation(1.0, fixed=1)
    for _ in range(200):
        c = mutate((0, 1, 2), lambda gene, r: gene + 100, rng)
        assert c[0] == 0 and sum(x >= 100 for x in c) == 1


def test_operators_reject_bad_configuration():
    with pytest.raises(ParameterError, match="crossover rate 1.5"):
        SinglePointCrossover(1.5)
    with pytest.raises(ParameterError, match="mutation rate -0.1"):
        OneGeneMutation(-0.1)
    with pytest.raises(ParameterError, match="fixed genes -1"):
        OneGeneMutation(0.1, fixed=-1)


# ---------------------------------------------------------------- mating
def test_mate_crosses_consecutive_pairs_and_passes_an_odd_parent_out():
    seen = []

    def swap(a, b, rng):
        seen.append((a, b))
        return b, a

    parents = [(1,), (2,), (3,), (4,), (5,)]
    assert mate(parents, swap, None) == [(2,), (1,), (4,), (3,), (5,)]
    assert seen == [((1,), (2,)), ((3,), (4,))]
    assert mate(parents[:4], swap, None) == [(2,), (1,), (4,), (3,)]


# ---------------------------------------------------------------- the planners
def test_both_gas_are_made_of_the_shared_operators():
    ga = make_planner("ga", mutation_rate=0.3, crossover_rate=0.8)
    assert ga.selection == RouletteSelection()
    assert ga.crossover == SinglePointCrossover(0.8)
    assert ga.mutation == OneGeneMutation(0.3, fixed=1)  # the start never mutates
    wp = make_planner("ga-waypoints", mutation_rate=0.4, max_via=3)
    assert wp.selection == RouletteSelection()
    assert wp.crossover == CutAndSpliceCrossover(3)
    assert wp.mutation == OneGeneMutation(0.4)
    # operators are derived, not configuration: the recorded parameters do not list them
    assert not {"selection", "crossover", "mutation"} & set(ga.get_params())


def test_integers_from_zero_draws_as_integers_of_n():
    """The waypoint GA drew ``integers(n)`` before its mutation became
    ``OneGeneMutation(fixed=0)``, which draws ``integers(0, n)``: the same stream."""
    a, b = np.random.default_rng(7), np.random.default_rng(7)
    for n in (1, 2, 3, 30, 10**6):
        assert [int(a.integers(n)) for _ in range(20)] == [int(b.integers(0, n))
                                                           for _ in range(20)]
