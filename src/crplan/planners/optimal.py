"""Exact planners beyond the paper (SPEC §7): certify how far GA and A* are from the best.

``optimal`` is the exact minimum of F over paths that reach the goal: F is a sum of
non-negative edge costs plus a terminal cost, so Dijkstra -- sped up by an admissible
heuristic -- finds it. ``optimal-relaxed`` is the exact minimum over paths of at most
L genes that end anywhere: the GA's own search space, the fair yardstick for it.
"""

from __future__ import annotations

import numpy as np

from crplan.decision.objective import MultiFitness
from crplan.errors import ParameterError
from crplan.planners.base import Planner, SectionSearch
from crplan.planners.graph_search import (
    Bound,
    Heuristic,
    best_first,
    bounded_length_minimum,
    heuristic_values,
    search,
)


def heuristic_coefficients(objective: MultiFitness) -> Bound:
    """An admissible :class:`Bound` on F's cost to the goal, from the criteria's smallest
    edge costs.

    Every edge costs at least ``b * length + c`` (:meth:`MultiFitness.edge_bounds`: ``b``
    from the criteria whose cost grows with the length, ``c`` the criteria's smallest
    edge costs). Hence a path to the goal costs at least

    - ``straight = b + c / longest edge`` per mm of its length, which is at least the
      straight-line distance ``|p - goal|`` -- or, where every edge moves in a plane
      parallel to x0z or y0z (:attr:`Environment.planar_edges`: one motor at a time),
      the larger norm ``sqrt((|dx| + |dy|)^2 + dz^2)``;
    - ``b |p - goal| + c hops`` and ``least hops`` with ``least = b * shortest edge + c``,
      where ``hops`` is the workspace's lower bound on the number of moves
      (:meth:`Environment.hop_bound`: exact Manhattan coordinates in Environment 2,
      landmarks elsewhere);
    - where the workspace offers row-aware move lengths (Environment 2), also
      ``c hops + L_1 + L_2``: a path that stays within the rows between a point and the
      goal makes its motor-1 moves there, at least as long as the shortest such moves in
      the row of that range nearest the axis -- or it leaves the range, two extra moves
      of at least ``least``, and the axis's lengths bound it; ``L_2`` likewise by
      column. That term is admissible but not always consistent: the exact planner
      reopens points.

    The other terms change along an edge by at most that edge's cost (consistent). (Should
    a custom criterion's costs be negative somewhere, ``straight = min_e cost_e /
    length_e`` and ``least = min_e cost_e`` are taken from every edge instead.)
    """
    b, c = objective.edge_bounds()
    env = objective.env
    if c >= 0:
        a = b + c / env.longest_edge if env.longest_edge > 0 else b
        d = b * env.shortest_edge + c
    else:  # a custom criterion with negative costs: the exact bounds, from every edge
        w, lengths = objective.edge_weight, env.edge_lengths()
        b = c = 0.0
        positive = lengths > 0
        a = float(np.min(w[positive] / lengths[positive])) if positive.any() else 0.0
        d = float(w.min()) if w.size else 0.0
    shrink = 1 - 1e-9  # keep rounding from making the bound inadmissible
    return Bound(a * shrink, b * shrink, c * shrink, d * shrink)


def admissible_heuristic(objective: MultiFitness) -> Heuristic:
    """The exact planner's heuristic toward the objective's goal index."""
    return Heuristic(heuristic_coefficients(objective), planar=objective.env.planar_edges)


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

    def __init__(self, *, compiled: bool = True) -> None:
        self.compiled = compiled

    def plan_section(
        self, objective: MultiFitness, start: int, goal: int, rng: np.random.Generator
    ) -> SectionSearch:
        heuristic = admissible_heuristic(objective)
        if self.compiled:
            path, _, expansions = search(objective.edge_weight, objective.env, start, goal,
                                         heuristic, exact=True)
        else:
            values = heuristic_values(objective.env, heuristic, goal)
            path, _, expansions = best_first(objective.edge_weight, objective.env, start,
                                             goal, values)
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
        terminal = objective.terminal_all()
        path, _ = bounded_length_minimum(
            objective.edge_weight, terminal, objective.env, start, self.max_genes
        )
        return SectionSearch(path, expansions=objective.env.n_points)
