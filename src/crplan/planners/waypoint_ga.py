"""Waypoint GA (beyond the paper): a GA that works at the motors' true resolution.

At one motor step per move a path has hundreds of points, so the paper's chromosome of
at most 13 neighbouring points cannot reach the goal. Here a chromosome is a short list of
via points; the path it stands for joins start, via points and goal by exact cheapest
connections under the objective. Two shortest-path trees (from the start and from the
goal, computed once per plan in C by scipy) price the first and last legs in O(1); legs
between via points use the compiled A* and are cached. Via points start on or near the
cheapest path and move by short random walks, so legs stay local and cheap.

Because legs are exact, the optimum is in the search space: the GA's worth here is in the
near-optimal alternatives it finds (different via points, different wear), not in beating
the exact planner. The result is always a valid path to the goal.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import dijkstra

from crplan.decision.objective import MultiFitness
from crplan.errors import ParameterError
from crplan.planners.base import Planner, SectionSearch, require_probability, require_whole
from crplan.planners.graph_search import fast_best_first, tree_path
from crplan.planners.optimal import heuristic_coefficients

Chromosome = tuple[int, ...]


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

    def plan_section(
        self, objective: MultiFitness, start: int, goal: int, rng: np.random.Generator
    ) -> SectionSearch:
        env = objective.env
        if start == goal:
            return SectionSearch([start])
        indptr, nbr, eid = env.adjacency
        w = objective.edge_weight
        bound = heuristic_coefficients(objective)
        best_path, f_best, _ = fast_best_first(w, env, start, goal, bound=bound,
                                              planar=env.planar_edges)
        # via points worth trying lie within (1 + slack) of the optimum from both ends:
        # the trees need not reach further
        limit = f_best * (1 + self.slack) + 1e-9
        graph = sp.csr_matrix((w[eid] + 1e-300, nbr, indptr), shape=(env.n_points,) * 2)
        ds, ps = dijkstra(graph, indices=start, return_predecessors=True, limit=limit)
        dg, pg = dijkstra(graph, indices=goal, return_predecessors=True, limit=limit)
        legs: dict[tuple[int, int], tuple[list[int], float]] = {}

        def leg(u: int, v: int) -> tuple[list[int], float]:
            if (u, v) not in legs:
                if len(legs) >= self.max_legs:
                    return [], np.inf
                path, cost, _ = fast_best_first(w, env, u, v, bound=bound,
                                                planar=env.planar_edges)
                legs[(u, v)] = (path, cost)
            return legs[(u, v)]

        def cost(ch: Chromosome) -> float:
            if not ch:
                return float(f_best)
            total = float(ds[ch[0]] + dg[ch[-1]])
            if not np.isfinite(total):
                return np.inf  # beyond the trees' reach: not worth a leg
            for u, v in zip(ch[:-1], ch[1:]):
                total += leg(u, v)[1]
            return total

        def expand(ch: Chromosome) -> list[int]:
            if not ch:
                return best_path
            path = tree_path(ps, start, ch[0])
            for u, v in zip(ch[:-1], ch[1:]):
                path += leg(u, v)[0][1:]
            path += tree_path(pg, goal, ch[-1])[::-1][1:]
            return path

        def wander(node: int) -> int:
            for _ in range(int(rng.integers(1, self.walk + 1))):
                opts = nbr[indptr[node] : indptr[node + 1]]
                node = int(opts[rng.integers(len(opts))])
            return node

        def on_path(k: int) -> Chromosome:
            picks = np.sort(rng.choice(len(best_path), size=k, replace=True))
            return tuple(wander(best_path[int(i)]) for i in picks)

        pop = [on_path(int(rng.integers(1, self.max_via + 1))) for _ in range(self.population)]
        cache: dict[Chromosome, float] = {}

        def evaluate(chs: list[Chromosome]) -> np.ndarray:
            for ch in chs:
                if ch not in cache:
                    cache[ch] = cost(ch)
            return np.array([cache[ch] for ch in chs])

        fit = evaluate(pop)
        for _ in range(self.generations):
            inv = np.where(np.isfinite(fit), 1.0 / np.maximum(fit, 1e-12), 0.0)
            if inv.sum() == 0:
                inv = np.ones_like(inv)
            parents = [pop[i] for i in rng.choice(len(pop), size=len(pop), p=inv / inv.sum())]
            children: list[Chromosome] = [pop[int(np.argmin(fit))]]  # elitism
            for k in range(0, len(parents) - 1, 2):
                x, y = parents[k], parents[k + 1]
                cut_x, cut_y = int(rng.integers(len(x) + 1)), int(rng.integers(len(y) + 1))
                children += [(x[:cut_x] + y[cut_y:])[: self.max_via],
                             (y[:cut_y] + x[cut_x:])[: self.max_via]]
            mutated = []
            for ch in children[: self.population]:
                if ch and rng.random() < self.mutation_rate:
                    i = int(rng.integers(len(ch)))
                    ch = ch[:i] + (wander(ch[i]),) + ch[i + 1 :]
                mutated.append(ch if ch else on_path(1))
            pop = mutated
            fit = evaluate(pop)
        best = min(cache, key=lambda ch: (cache[ch], len(ch)))
        if not np.isfinite(cache[best]):
            best = ()
        return SectionSearch(expand(best), evaluations=len(cache))
