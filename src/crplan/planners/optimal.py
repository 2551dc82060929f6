"""Exact planners beyond the paper (SPEC §7): certify how far GA and A* are from the best.

``optimal`` is the exact minimum of F over paths that reach the goal: F is a sum of
non-negative edge costs plus a terminal cost, so Dijkstra -- sped up by an admissible
heuristic -- finds it. ``optimal-relaxed`` is the exact minimum over paths of at most
L genes that end anywhere: the GA's own search space, the fair yardstick for it.
"""

from __future__ import annotations

import numpy as np

from crplan.decision.criteria import Distance
from crplan.decision.objective import MultiFitness
from crplan.errors import ParameterError
from crplan.planners.base import Planner, SectionSearch
from crplan.planners.graph_search import best_first, bounded_length_minimum


def admissible_heuristic(objective: MultiFitness, goal: int) -> np.ndarray:
    """A lower bound on the remaining edge cost from every point to ``goal``.

    The distance criterion's edge cost is the Euclidean length, so any path to the goal
    costs at least ``w_dist * |p - goal|`` of it; other criteria are bounded below by 0.
    Being a metric times a constant, the bound is also consistent.
    """
    env = objective.env
    w = sum(objective.effective_weights[k] for k, c in enumerate(objective.criteria)
            if isinstance(c, Distance))
    if w == 0:
        return np.zeros(env.n_points)
    d = env.points - env.points[goal]
    # a hair below the true bound keeps rounding from making it inadmissible
    return w * np.sqrt(np.einsum("ij,ij->i", d, d)) * (1 - 1e-9)


class OptimalPlanner(Planner):
    """Exact minimum of F over paths that reach the goal (admissible A*).

    Examples
    --------
    >>> from crplan.geometry.environments import build_environment
    >>> env = build_environment(1)
    >>> obj = MultiFitness(env, [1, 0, 0, 0], env.points[3])
    >>> OptimalPlanner().plan_section(obj, 50, 3, np.random.default_rng(0)).path[0]
    50
    """

    name = "optimal"

    def plan_section(
        self, objective: MultiFitness, start: int, goal: int, rng: np.random.Generator
    ) -> SectionSearch:
        h = admissible_heuristic(objective, goal)
        path, _, expansions = best_first(objective.edge_weight, objective.env, start, goal, h)
        return SectionSearch(path, expansions=expansions)


class RelaxedOptimalPlanner(Planner):
    """Exact minimum of F over paths of at most ``max_genes`` points ending anywhere."""

    name = "optimal-relaxed"

    def __init__(self, *, max_genes: int = 13) -> None:
        if not isinstance(max_genes, int) or max_genes < 1:
            raise ParameterError(f"max_genes {max_genes!r}: expected a whole number >= 1")
        self.max_genes = max_genes

    def plan_section(
        self, objective: MultiFitness, start: int, goal: int, rng: np.random.Generator
    ) -> SectionSearch:
        terminal = objective.terminal(np.arange(objective.env.n_points))
        path, _ = bounded_length_minimum(
            objective.edge_weight, terminal, objective.env, start, self.max_genes
        )
        return SectionSearch(path, expansions=objective.env.n_points)
