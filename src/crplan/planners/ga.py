"""GA-AHP: the paper's improved Genetic Algorithm (§4.3-4.4, SPEC §7), faithfully.

Population 50, 3 generations, chromosomes of at most 13 genes grown by random walks over
neighbours, unique chromosomes evaluated once, roulette-wheel selection with
probability proportional to 1/F, single-point crossover, random mutation of one gene
(the operators of :mod:`crplan.planners.operators`, shared with the waypoint GA).
Crossover and mutation can make chromosomes that jump between non-neighbours; those
are penalised, never returned. Like the paper's, it may stop short of the goal.

Two engines run this one algorithm: the compiled kernel of :mod:`crplan.planners.ga_kernels`
(``compiled=True``, the default) and the plain Python below (``compiled=False``, the
reference the kernel is tested against). They take the same draws from the generator;
F is summed from the objective's edge weights in the kernel and criterion by criterion
in the plain GA, so where two chromosomes tie exactly in one engine, a rounding may part
them in the other, and the engines return different paths of equal F (docs/decisions.md,
"The GA compiled").
"""

from __future__ import annotations

from typing import Any

import numpy as np

from crplan.decision.objective import DEFAULT_INVALID_STEP_PENALTY, MultiFitness
from crplan.errors import ParameterError
from crplan.geometry.environments import Environment
from crplan.geometry.workspace import per_environment
from crplan.planners.base import Planner, SectionSearch, require_probability, require_whole
from crplan.planners.graph_search import dijkstra_path
from crplan.planners.operators import (
    TIE_TOLERANCE,
    Chromosome,
    OneGeneMutation,
    RandomPoint,
    RouletteSelection,
    SinglePointCrossover,
    mate,
)


class GeneticPlanner(Planner):
    """The paper's GA-AHP.

    Parameters
    ----------
    population : int
    generations : int
        Rounds of selection, crossover and mutation after the initial population.
    max_genes : int
        Longest chromosome (points, start included).
    mutation_rate : float
        Probability that a chromosome has one gene replaced by a random index.
    crossover_rate : float
        Probability that a pair of parents is crossed (the paper: always).
    invalid_step_penalty : float
        Added to F per step between non-neighbours.
    repair_to_goal : bool
        Beyond the paper: complete a path that stops short with the cheapest
        connection to the goal.
    compiled : bool
        Run the compiled kernel (numba; its first use in a process loads it from
        numba's cache, or compiles it); ``False`` runs the plain-Python reference.

    Examples
    --------
    >>> from crplan.geometry.environments import build_environment
    >>> env = build_environment(2)
    >>> obj = MultiFitness(env, [1, 1, 1, 1], env.points[40])
    >>> s = GeneticPlanner().plan_section(obj, 30, 40, np.random.default_rng(1))
    >>> env.is_valid_path(s.path)
    True
    """

    name = "ga"

    def __init__(
        self,
        *,
        population: int = 50,
        generations: int = 3,
        max_genes: int = 13,
        mutation_rate: float = 0.1,
        crossover_rate: float = 1.0,
        invalid_step_penalty: float = DEFAULT_INVALID_STEP_PENALTY,
        repair_to_goal: bool = False,
        compiled: bool = True,
    ) -> None:
        require_whole("population", population, 2)
        require_whole("generations", generations, 0)
        require_whole("max_genes", max_genes, 1)
        require_probability("mutation_rate", mutation_rate)
        require_probability("crossover_rate", crossover_rate)
        if not invalid_step_penalty >= 0:
            raise ParameterError(f"invalid_step_penalty {invalid_step_penalty!r}: expected >= 0")
        if not isinstance(compiled, bool):
            raise ParameterError(f"compiled {compiled!r}: expected true or false")
        self.population = population
        self.generations = generations
        self.max_genes = max_genes
        self.mutation_rate = mutation_rate
        self.crossover_rate = crossover_rate
        self.invalid_step_penalty = invalid_step_penalty
        self.repair_to_goal = repair_to_goal
        self.compiled = compiled

    # ------------------------------------------------------------------ sampling, operators
    def _random_walk(
        self, neighbours: _Neighbours, start: int, goal: int, draws: list[float]
    ) -> Chromosome:
        """Neighbour random walk from the start; stops at the goal or the length limit.
        Avoids immediate returns, dead ends and, where it can, points already visited.
        ``draws[n]`` (uniform in [0, 1)) picks the gene after ``n`` genes."""
        genes = [start]
        seen = {start}
        branching = neighbours.branching
        here, prev, n = start, -1, 1
        while here != goal and n < self.max_genes:
            options = neighbours(here)
            good = [o for o in options
                    if o != prev and o not in seen and (o == goal or branching[o])]
            if not good:
                good = [o for o in options if o != prev] or list(options)
            nxt = good[int(draws[n] * len(good))]
            genes.append(nxt)
            seen.add(nxt)
            prev, here, n = here, nxt, n + 1
        return tuple(genes)

    @property
    def selection(self) -> RouletteSelection:
        """Roulette-wheel selection, probability proportional to 1/F."""
        return RouletteSelection()

    @property
    def crossover(self) -> SinglePointCrossover:
        """Single-point crossover at ``crossover_rate``."""
        return SinglePointCrossover(self.crossover_rate)

    @property
    def mutation(self) -> OneGeneMutation:
        """One gene (never the start) to a random point, at ``mutation_rate``."""
        return OneGeneMutation(self.mutation_rate, fixed=1)

    # ------------------------------------------------------------------ search
    def plan_section(
        self, objective: MultiFitness, start: int, goal: int, rng: np.random.Generator
    ) -> SectionSearch:
        if start == goal:
            return SectionSearch([start], evaluations=1)
        search = self._plan_compiled if self.compiled else self._plan_plain
        path, evaluations = search(objective, start, goal, rng)
        if self.repair_to_goal and path[-1] != goal:
            path = path + dijkstra_path(objective.edge_weight, objective.env, path[-1], goal)[1:]
        return SectionSearch(path, evaluations=evaluations)

    def _plan_plain(
        self, objective: MultiFitness, start: int, goal: int, rng: np.random.Generator
    ) -> tuple[list[int], int]:
        """The reference: the best valid chromosome and how many were evaluated."""
        cache: dict[Chromosome, tuple[float, int]] = {}

        def evaluate(pop: list[Chromosome]) -> np.ndarray:
            new = list(dict.fromkeys(c for c in pop if c not in cache))
            if new:
                b = objective.evaluate_batch(new, self.invalid_step_penalty)
                for c, f, inv in zip(new, b.fitness, b.invalid_steps):
                    cache[c] = (float(f), int(inv))
            return np.array([cache[c][0] for c in pop])

        neighbours = _neighbours(objective.env)
        # one row of draws per walk (the same stream as a draw of max_genes per walk)
        draws = rng.random((self.population, self.max_genes)).tolist()
        pop = [self._random_walk(neighbours, start, goal, d) for d in draws]
        fit = evaluate(pop)
        selection, crossover, mutation = self.selection, self.crossover, self.mutation
        random_point = RandomPoint(objective.env.n_points)
        for _ in range(self.generations):
            parents = [pop[i] for i in selection(fit, rng)]
            pop = [mutation(c, random_point, rng) for c in mate(parents, crossover, rng)]
            fit = evaluate(pop)
        best = _best_valid(pop, cache) or _best_valid(list(cache), cache)
        assert best is not None  # the initial random walks are valid
        return list(best), len(cache)

    def _plan_compiled(
        self, objective: MultiFitness, start: int, goal: int, rng: np.random.Generator
    ) -> tuple[list[int], int]:
        """The same search in :func:`crplan.planners.ga_kernels.plan_section`."""
        kernels = _KERNELS or _load_kernels()
        scale = objective.terminal_distance_scale()
        if scale is None:  # some other terminal criterion: its values at every point
            costs = kernels.Costs(_kernel_array(objective.edge_weight, np.float64),
                                  _kernel_array(objective.terminal_all(), np.float64),
                                  float(self.invalid_step_penalty))
        else:  # the paper's criteria: computed in the kernel at the chromosomes' ends
            costs = kernels.Costs(_kernel_array(objective.edge_weight, np.float64),
                                  _NO_TERMINAL, float(self.invalid_step_penalty), scale,
                                  tuple(objective.goal_point.tolist()))
        settings = kernels.Settings(self.population, self.generations, self.max_genes,
                                    float(self.mutation_rate), float(self.crossover_rate))
        # as plain tuples, which numba types faster (see ga_kernels.plan_section)
        genes, evaluations = kernels.plan_section(
            _kernel_graph(objective.env), tuple(costs), tuple(settings), int(start),
            int(goal), kernels.generator_handle(rng))
        assert genes.size  # the initial random walks are valid
        return genes.tolist(), int(evaluations)


class _Neighbours:
    """An environment's neighbour lists as plain Python lists, built lazily (cheap at a
    million points) and kept for the environment's lifetime; ``branching[n]``: whether
    ``n`` has more than one neighbour (is no dead end)."""

    def __init__(self, env: Environment) -> None:
        self._indptr, self._nbr, _ = env.adjacency
        self._cache: dict[int, list[int]] = {}
        self.branching: list[bool] = (np.diff(self._indptr) > 1).tolist()

    def __call__(self, node: int) -> list[int]:
        got = self._cache.get(node)
        if got is None:
            got = self._nbr[self._indptr[node] : self._indptr[node + 1]].tolist()
            self._cache[node] = got
        return got


#: The one per environment, kept while it lives.
_neighbours = per_environment(_Neighbours)


#: :mod:`crplan.planners.ga_kernels` once loaded (numba: imported when first used; an
#: import statement on every plan costs more than this lookup).
_KERNELS: Any = None
#: ``Costs.terminal`` where the kernel computes the terminal costs itself.
_NO_TERMINAL = np.zeros(0)


def _load_kernels() -> Any:
    global _KERNELS
    from crplan.planners import ga_kernels

    _KERNELS = ga_kernels
    return ga_kernels


@per_environment
def _kernel_graph(env: Environment) -> tuple:
    """The fields of the environment's :class:`crplan.planners.ga_kernels.Graph` as a
    plain tuple (see ``ga_kernels.plan_section``), built once and kept for the
    environment's lifetime."""
    kernels = _KERNELS or _load_kernels()
    indptr, nbr, eid = env.adjacency
    degree = np.diff(indptr)
    return tuple(kernels.Graph(
        _kernel_array(indptr, np.int64), _kernel_array(nbr, np.int32),
        _kernel_array(eid, np.int64), degree > 1,
        int(degree.max()) if degree.size else 0,
        _kernel_array(env.points, np.float64)))


def _kernel_array(values: np.ndarray, dtype: type) -> np.ndarray:
    """``values`` as the kernel's one array type: contiguous, writable (a read-only
    array, such as a workspace's own, is another numba type: one more compilation).
    An array that is one already is returned as it is, without ``np.require``'s
    checks of its arguments (measured per plan: docs/decisions.md, "The GA compiled")."""
    if (type(values) is np.ndarray and values.dtype == dtype
            and values.flags.c_contiguous and values.flags.writeable):
        return values
    return np.require(values, dtype=dtype, requirements=("C", "W"))


def _best_valid(
    pop: list[Chromosome], cache: dict[Chromosome, tuple[float, int]]
) -> Chromosome | None:
    valid = [c for c in pop if cache[c][1] == 0]
    if not valid:
        return None
    least = min(cache[c][0] for c in valid)
    # the first of those equal to the least up to rounding (TIE_TOLERANCE): the two
    # engines add a path's costs in different orders, so exact ties can differ in the
    # last bits; comparing with a tolerance makes both pick the same chromosome
    return next(c for c in valid if cache[c][0] <= least + TIE_TOLERANCE * abs(least))
