"""Waypoint GA (beyond the paper): a GA that works at the motors' true resolution.

At one motor step per move a path has hundreds of points, so the paper's chromosome of
at most 13 neighbouring points cannot reach the goal. Here a chromosome is a short list of
via points; the path it stands for joins start, via points and goal by exact cheapest
connections under the objective. Two shortest-path trees (from the start and from the
goal, computed once per plan in C by scipy) price the first and last legs in O(1); legs
between via points use the compiled A* and are cached. Via points start on or near the
cheapest path and move by short random walks, so legs stay local and cheap. Selection,
crossover and mutation are :mod:`crplan.planners.operators`' (roulette 1/F as in the
paper's GA; cut-and-splice, as via points have no fixed first gene; one via point
moved by a random walk).

Because legs are exact, the optimum is in the search space: the GA's worth here is in the
near-optimal alternatives it finds (different via points, different wear), not in beating
the exact planner. The result is always a valid path to the goal.
"""

from __future__ import annotations

import numpy as np

from crplan.decision.objective import MultiFitness
from crplan.errors import ParameterError
from crplan.geometry.environments import Environment
from crplan.planners.base import Planner, SectionSearch, require_probability, require_whole
from crplan.planners.graph_search import search, tree_path
from crplan.planners.operators import (
    Chromosome,
    CutAndSpliceCrossover,
    OneGeneMutation,
    RouletteSelection,
    mate,
)
from crplan.planners.optimal import admissible_heuristic


class WaypointGAPlanner(Planner):
    """GA over via points joined by exact connections.

    Parameters
    ----------
    population, generations : int
    max_via : int
        Most via points in a chromosome.
    mutation_rate : float
    walk : int
        Longest random walk (in edges) a mutation moves a via point.
    slack : float
        Via points whose legs cost more than ``(1 + slack)`` times the optimum are not
        explored (the shortest-path trees stop there).
    max_legs : int
        Budget of exact connections between via points per plan; chromosomes that would
        need more are not evaluated (this bounds the time of a plan).
    """

    name = "ga-waypoints"

    def __init__(self, *, population: int = 24, generations: int = 4, max_via: int = 2,
                 mutation_rate: float = 0.5, walk: int = 30, slack: float = 0.1,
                 max_legs: int = 10) -> None:
        require_whole("population", population, 2)
        require_whole("generations", generations, 0)
        require_whole("max_via", max_via, 1)
        require_whole("walk", walk, 1)
        require_whole("max_legs", max_legs, 0)
        require_probability("mutation_rate", mutation_rate)
        if not slack >= 0:
            raise ParameterError(f"slack {slack!r}: expected a fraction >= 0")
        self.population = population
        self.generations = generations
        self.max_via = max_via
        self.mutation_rate = mutation_rate
        self.walk = walk
        self.slack = slack
        self.max_legs = max_legs

    @property
    def selection(self) -> RouletteSelection:
        """Roulette-wheel selection, probability proportional to 1/F."""
        return RouletteSelection()

    @property
    def crossover(self) -> CutAndSpliceCrossover:
        """Each parent cut at its own place, children of at most ``max_via`` points."""
        return CutAndSpliceCrossover(self.max_via)

    @property
    def mutation(self) -> OneGeneMutation:
        """One via point moved by a random walk, at ``mutation_rate``."""
        return OneGeneMutation(self.mutation_rate)

    def plan_section(
        self, objective: MultiFitness, start: int, goal: int, rng: np.random.Generator
    ) -> SectionSearch:
        if start == goal:
            return SectionSearch([start])
        legs = _Connections(objective, start, goal, self.slack, self.max_legs)
        vias = _ViaPoints(objective.env, legs.best_path, self.walk)
        pop = [vias.on_path(int(rng.integers(1, self.max_via + 1)), rng)
               for _ in range(self.population)]
        cache: dict[Chromosome, float] = {}

        def evaluate(chs: list[Chromosome]) -> np.ndarray:
            for ch in chs:  # in order: the legs' budget goes to the first that need one
                if ch not in cache:
                    cache[ch] = legs.cost(ch)
            return np.array([cache[ch] for ch in chs])

        fit = evaluate(pop)
        selection, crossover, mutation = self.selection, self.crossover, self.mutation
        for _ in range(self.generations):
            parents = [pop[i] for i in selection(fit, rng)]
            elite = pop[int(np.argmin(fit))]
            children = [elite, *mate(parents, crossover, rng)][: self.population]
            pop = []
            for ch in children:
                ch = mutation(ch, vias.wander, rng)
                pop.append(ch if ch else vias.on_path(1, rng))  # no via points: draw one
            fit = evaluate(pop)
        best = min(cache, key=lambda ch: (cache[ch], len(ch)))
        if not np.isfinite(cache[best]):
            best = ()
        return SectionSearch(legs.expand(best), evaluations=len(cache))


class _Connections:
    """One plan's exact connections: the cheapest path start -> goal, shortest-path trees
    from the start and from the goal (they stop at ``(1 + slack)`` times the optimum), and
    a cache of legs between via points, at most ``max_legs`` of them."""

    def __init__(self, objective: MultiFitness, start: int, goal: int, slack: float,
                 max_legs: int) -> None:
        import scipy.sparse as sp  # what only this planner needs: imported when it runs
        from scipy.sparse.csgraph import dijkstra

        env = objective.env
        indptr, nbr, eid = env.adjacency
        self._env, self._w = env, objective.edge_weight
        self._heuristic = admissible_heuristic(objective)
        self.best_path, self.f_best, _ = search(self._w, env, start, goal, self._heuristic)
        # via points worth trying lie within (1 + slack) of the optimum from both ends:
        # the trees need not reach further
        limit = self.f_best * (1 + slack) + 1e-9
        graph = sp.csr_matrix((self._w[eid] + 1e-300, nbr, indptr), shape=(env.n_points,) * 2)
        self._from_start = dijkstra(graph, indices=start, return_predecessors=True, limit=limit)
        self._from_goal = dijkstra(graph, indices=goal, return_predecessors=True, limit=limit)
        self._start, self._goal, self._max_legs = start, goal, max_legs
        self._legs: dict[tuple[int, int], tuple[list[int], float]] = {}

    def leg(self, u: int, v: int) -> tuple[list[int], float]:
        """Cheapest path ``u -> v`` and its cost; ``([], inf)`` once the budget is spent."""
        if (u, v) not in self._legs:
            if len(self._legs) >= self._max_legs:
                return [], np.inf
            path, cost, _ = search(self._w, self._env, u, v, self._heuristic)
            self._legs[(u, v)] = (path, cost)
        return self._legs[(u, v)]

    def cost(self, ch: Chromosome) -> float:
        """Cost of start -> via points -> goal (inf beyond the trees or the budget)."""
        if not ch:
            return float(self.f_best)
        total = float(self._from_start[0][ch[0]] + self._from_goal[0][ch[-1]])
        if not np.isfinite(total):
            return np.inf  # beyond the trees' reach: not worth a leg
        for u, v in zip(ch[:-1], ch[1:]):
            total += self.leg(u, v)[1]
        return total

    def expand(self, ch: Chromosome) -> list[int]:
        """The path that ``ch`` stands for (its legs already computed by :meth:`cost`)."""
        if not ch:
            return list(self.best_path)
        path = tree_path(self._from_start[1], self._start, ch[0])
        for u, v in zip(ch[:-1], ch[1:]):
            path += self.leg(u, v)[0][1:]
        path += tree_path(self._from_goal[1], self._goal, ch[-1])[::-1][1:]
        return path


class _ViaPoints:
    """Random via points: on or near the cheapest path, moved by short random walks."""

    def __init__(self, env: Environment, best_path: list[int], walk: int) -> None:
        self._indptr, self._nbr, _ = env.adjacency
        self._best_path, self._walk = best_path, walk

    def wander(self, node: int, rng: np.random.Generator) -> int:
        """End of a random walk of 1 .. ``walk`` edges from ``node`` (a mutation's new gene).

        Draws: ``rng.integers(1, walk + 1)`` (the length), then one ``rng.integers`` per edge.
        """
        for _ in range(int(rng.integers(1, self._walk + 1))):
            opts = self._nbr[self._indptr[node] : self._indptr[node + 1]]
            node = int(opts[rng.integers(len(opts))])
        return node

    def on_path(self, k: int, rng: np.random.Generator) -> Chromosome:
        """``k`` via points: points of the cheapest path (in its order), each wandered.

        Draws: one ``rng.choice`` of ``k`` positions, then :meth:`wander`'s, point by point.
        """
        picks = np.sort(rng.choice(len(self._best_path), size=k, replace=True))
        return tuple(self.wander(self._best_path[int(i)], rng) for i in picks)
