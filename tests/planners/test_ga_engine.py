"""The GA's two engines (issue 18): the compiled kernel against the plain-Python reference.

They take the same draws from the generator, so the strongest check is seed by seed: on
every seed both consume the same draws and evaluate as many chromosomes, and return the
same path or, where two chromosomes' F tie exactly in the reference, one of equal F (the
kernel sums F in another order, so a tie may break the other way). Beside it, the
distributions over seeds (F: two-sample Kolmogorov-Smirnov; reaching the goal: Fisher's
exact test), and planted bugs that each check must catch. Seeds are fixed: the tests are
deterministic.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.stats import fisher_exact, ks_2samp

from crplan.decision.ahp import preset_weights
from crplan.decision.criteria import SectionWear
from crplan.decision.objective import MultiFitness
from crplan.errors import ParameterError
from crplan.planners import make_planner
from crplan.planners.ga import GeneticPlanner
from crplan.planners.operators import RouletteSelection
from tests.conftest import validate_path

#: (environment, start, goal, Table 3 combination, worn): goals 7-11 moves away, so that
#: the GA reaches them on some seeds and stops short on others
TASKS = ((1, 50, 3, 7, False), (1, 10, 120, 3, True), (2, 5, 55, 7, False),
         (2, 18, 50, 12, True))
SEEDS = range(300)
#: per task and test; eight tests: a correct engine is flagged with probability < 1 %
ALPHA = 1e-3


@dataclass(frozen=True)
class Run:
    path: tuple[int, ...]
    evaluations: int
    #: the bit generator's state after the plan (its integers, exactly): equal iff the
    #: same draws were taken
    next_draw: str
    fitness: float
    reached: bool


def objective(env1, env2, task) -> tuple[MultiFitness, int, int]:
    kind, start, goal, combination, worn = task
    env = env1 if kind == 1 else env2
    wear = None
    if worn:
        rng = np.random.default_rng(kind)
        wear = SectionWear.from_counts(rng.integers(0, 900, 2), 400.0,
                                       rng.integers(0, 40, env.n_edges))
    return MultiFitness(env, preset_weights(combination), env.points[goal], wear=wear), \
        start, goal


def run(planner, obj, start, goal, seed) -> Run:
    rng = np.random.default_rng(seed)
    search = planner.plan_section(obj, start, goal, rng)
    validate_path(obj.env, search.path, start)
    return Run(tuple(search.path), search.evaluations, _state(rng),
               float(obj.evaluate(search.path).fitness), search.path[-1] == goal)


def _state(rng: np.random.Generator) -> str:
    """The generator's bit-generator state as text (integers only: no float is
    compared bit for bit)."""
    return repr(sorted(rng.bit_generator.state.items()))


def runs(planner, env1, env2) -> dict[tuple, list[Run]]:
    out = {}
    for task in TASKS:
        obj, start, goal = objective(env1, env2, task)
        out[task] = [run(planner, obj, start, goal, seed) for seed in SEEDS]
    return out


def seed_by_seed_mismatches(a: dict, b: dict) -> list[tuple]:
    """(task, seed) where the engines took other draws, evaluated another number of
    chromosomes, or returned paths of different F."""
    bad = []
    for task in a:
        for seed, (x, y) in enumerate(zip(a[task], b[task])):
            same_f = x.fitness == pytest.approx(y.fitness, rel=1e-12, abs=1e-9)
            if (x.next_draw, x.evaluations) != (y.next_draw, y.evaluations) or not same_f:
                bad.append((task, seed))
    return bad


def distributions_differ(a: dict, b: dict) -> list[tuple]:
    """(task, test, p) for each task where F's distribution (KS) or the share reaching
    the goal (Fisher) differs at :data:`ALPHA`."""
    out = []
    for task in a:
        f_a, f_b = [r.fitness for r in a[task]], [r.fitness for r in b[task]]
        p_ks = ks_2samp(f_a, f_b, method="asymp").pvalue
        hit_a, hit_b = sum(r.reached for r in a[task]), sum(r.reached for r in b[task])
        p_fisher = fisher_exact([[hit_a, len(f_a) - hit_a], [hit_b, len(f_b) - hit_b]]).pvalue
        out += [(task, name, p) for name, p in (("ks", p_ks), ("fisher", p_fisher))
                if p < ALPHA]
    return out


class _RouletteProportionalToF(RouletteSelection):
    """A planted bug: selection proportional to F (worse chromosomes favoured)."""

    def probabilities(self, fitness):
        f = np.where(np.isfinite(fitness), fitness, 0.0)
        return f / f.sum()


class _BuggyRouletteGA(GeneticPlanner):
    @property
    def selection(self):
        return _RouletteProportionalToF()


@pytest.fixture(scope="module")
def plain(env1, env2):
    return runs(GeneticPlanner(compiled=False), env1, env2)


@pytest.fixture(scope="module")
def compiled(env1, env2):
    return runs(GeneticPlanner(), env1, env2)


# ---------------------------------------------------------------- the engines agree
def test_the_engines_take_the_same_draws_and_return_paths_of_the_same_f(plain, compiled):
    assert seed_by_seed_mismatches(plain, compiled) == []
    # ties in F (equal up to rounding: the engines add costs in other orders) are broken
    # alike, the first in population order (TIE_TOLERANCE), so the paths are the same too
    differ = [(t, seed) for t in plain
              for seed, (x, y) in enumerate(zip(plain[t], compiled[t])) if x.path != y.path]
    assert differ == []


def test_the_engines_results_follow_the_same_distribution(plain, compiled):
    assert distributions_differ(plain, compiled) == []
    # the tasks are not degenerate: results vary over seeds, some stop short
    for task in TASKS:
        assert len({r.fitness for r in plain[task]}) > 3
        assert 0 < sum(r.reached for r in plain[task]) < len(SEEDS)


def test_a_roulette_proportional_to_f_is_caught_by_both_checks(env1, env2, compiled):
    buggy = runs(_BuggyRouletteGA(compiled=False), env1, env2)
    assert len(seed_by_seed_mismatches(buggy, compiled)) > len(SEEDS)
    assert distributions_differ(buggy, compiled)


def test_a_mutation_that_never_fires_is_caught_seed_by_seed(env1, env2, plain):
    never = runs(GeneticPlanner(mutation_rate=0.0), env1, env2)
    assert len(seed_by_seed_mismatches(plain, never)) > len(SEEDS)


@settings(max_examples=80, deadline=None)
@given(data=st.data(), which=st.sampled_from([1, 2]), worn=st.booleans())
def test_the_engines_agree_whatever_the_parameters(env1, env2, data, which, worn):
    env = env1 if which == 1 else env2
    seed = data.draw(st.integers(0, 2**31 - 1))
    rng = np.random.default_rng(seed)
    start, goal = (int(x) for x in rng.integers(env.n_points, size=2))
    wear = SectionWear.from_counts(rng.integers(0, 5000, 2), 2000.0,
                                   rng.integers(0, 50, env.n_edges)) if worn else None
    obj = MultiFitness(env, rng.random(4), env.points[goal], wear=wear)
    params = {"population": data.draw(st.integers(2, 60)),
              "generations": data.draw(st.integers(0, 10)),  # > 3: the store grows
              "max_genes": data.draw(st.integers(1, 16)),
              "mutation_rate": data.draw(st.sampled_from([0.0, 0.1, 0.5, 1.0])),
              "crossover_rate": data.draw(st.sampled_from([0.0, 0.7, 1.0])),
              "invalid_step_penalty": data.draw(st.sampled_from([0.0, 1.0, 1e4]))}
    a = run(GeneticPlanner(compiled=False, **params), obj, start, goal, seed)
    b = run(GeneticPlanner(**params), obj, start, goal, seed)
    assert (b.next_draw, b.evaluations) == (a.next_draw, a.evaluations)
    assert b.fitness == pytest.approx(a.fitness, rel=1e-12, abs=1e-9)
    assert len(b.path) <= params["max_genes"]


# ---------------------------------------------------------------- the compiled engine
@pytest.mark.parametrize("bit_generator", [np.random.PCG64, np.random.PCG64DXSM,
                                           np.random.MT19937, np.random.Philox,
                                           np.random.SFC64])
def test_every_bit_generator_gives_the_plain_engines_draws(env1, bit_generator):
    """The kernel reaches the generator through its bit generator's C struct
    (``ga_kernels.generator_handle``): any of NumPy's bit generators works."""
    obj = MultiFitness(env1, preset_weights(7), env1.points[3])
    for seed in range(5):
        a = np.random.Generator(bit_generator(seed))
        b = np.random.Generator(bit_generator(seed))
        x = GeneticPlanner(compiled=False).plan_section(obj, 50, 3, a)
        y = GeneticPlanner().plan_section(obj, 50, 3, b)
        assert (x.path, x.evaluations, _state(a)) == (y.path, y.evaluations, _state(b))


def test_the_kernel_takes_the_generator_itself_as_well(env2):
    """The fallback for a bit generator whose struct does not look as expected."""
    from crplan.planners import ga_kernels
    from crplan.planners.ga import _kernel_graph

    obj = MultiFitness(env2, preset_weights(7), env2.points[55])
    costs = ga_kernels.Costs(obj.edge_weight, obj.terminal_all(), 1e4)
    settings = ga_kernels.Settings(50, 3, 13, 0.1, 1.0)
    a, b = np.random.default_rng(3), np.random.default_rng(3)
    handle = ga_kernels.generator_handle(a)
    assert isinstance(handle, int)
    x = ga_kernels.plan_section(_kernel_graph(env2), costs, settings, 5, 55, handle)
    y = ga_kernels.plan_section(_kernel_graph(env2), costs, settings, 5, 55, b)
    assert (x[0].tolist(), x[1], a.random()) == (y[0].tolist(), y[1], b.random())


def test_a_fixed_seed_gives_a_fixed_result_and_seeds_differ(env1):
    obj = MultiFitness(env1, preset_weights(7), env1.points[3])
    ga = GeneticPlanner()
    first = [ga.plan_section(obj, 50, 3, np.random.default_rng(s)).path for s in range(10)]
    again = [ga.plan_section(obj, 50, 3, np.random.default_rng(s)).path for s in range(10)]
    assert first == again
    assert len({tuple(p) for p in first}) > 1


def test_compiled_paths_are_valid_may_stop_short_and_can_be_repaired(env1):
    obj = MultiFitness(env1, preset_weights(1), env1.points[3])
    short = 0
    for seed in range(20):
        path = GeneticPlanner().plan_section(obj, 50, 3, np.random.default_rng(seed)).path
        validate_path(env1, path, 50)
        assert len(path) <= 13
        short += path[-1] != 3
        repaired = GeneticPlanner(repair_to_goal=True).plan_section(
            obj, 50, 3, np.random.default_rng(seed)).path
        validate_path(env1, repaired, 50, 3)
    assert short > 0  # as the paper's GA, and the plain engine on these seeds


def test_start_equals_goal_and_a_one_gene_chromosome(env2):
    obj = MultiFitness(env2, [1, 1, 1, 1], env2.points[40])
    assert GeneticPlanner().plan_section(obj, 40, 40, np.random.default_rng(0)).path == [40]
    one = GeneticPlanner(max_genes=1).plan_section(obj, 30, 40, np.random.default_rng(0))
    assert one.path == [30]


def test_the_engine_is_a_recorded_parameter():
    assert GeneticPlanner().get_params()["compiled"] is True
    assert make_planner("ga", compiled=False).get_params()["compiled"] is False


@pytest.mark.parametrize("bad", ["yes", 1, None])
def test_compiled_must_be_true_or_false(bad):
    with pytest.raises(ParameterError, match="compiled"):
        GeneticPlanner(compiled=bad)


# ---------------------------------------------------------------- the reference
def test_the_plain_engine_still_gives_the_golden_ga_results(monkeypatch):
    """``test_golden`` runs the default (compiled) engine; the reference must give the
    recorded results too."""
    import json

    from tests.planners import golden

    monkeypatch.setattr(golden, "_planners",
                        lambda m: [("ga", {"compiled": False})] if m >= 7 else [])
    now = golden.run_cases()
    recorded = [r for r in json.loads(golden.GOLDEN.read_text()) if r["planner"] == "ga"]
    assert len(now) == len(recorded) > 0
    for old, new in zip(recorded, now):
        assert (new["start"], new["goal"], new["path"], new["evaluations"]) == \
            (old["start"], old["goal"], old["path"], old["evaluations"])
        assert new["fitness"] == pytest.approx(old["fitness"], rel=1e-12, abs=1e-9)
