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
    best_first,
    bounded_length_minimum,
    fast_best_first,
)


def heuristic_coefficients(objective: MultiFitness) -> Bound:
    """Coefficients of an admissible, consistent heuristic to the goal (one pass over the
    edge costs, on the objective's first call).

    Every edge costs at least ``b * length + c`` (:meth:`MultiFitness.edge_bounds`: ``b``
    the distance criterion's weight, ``c`` the other criteria's smallest edge costs).
    Hence a path to the goal costs at least

    - ``a = b + c / longest edge`` per mm of its length, which is at least the
      straight-line distance ``|p - goal|`` -- or, where every edge moves in a plane
      parallel to x0z or y0z (:attr:`Environment.planar_edges`: one motor at a time),
      the larger norm ``sqrt((|dx| + |dy|)^2 + dz^2)``;
    - ``b |p - goal| + c hops`` and ``d hops`` with ``d = b * shortest edge + c``, where
      ``hops`` bounds its number of edges from below: in Environment 2, whose points are
      one-to-one with motor coordinates, the Manhattan distance in motor coordinates
      (exact); elsewhere the landmark bound ``max_L |hops(L, n) - hops(L, goal)|``.

    Each term changes along an edge by at most that edge's cost (consistent), so their
    maximum is consistent too. In Environment 2 every edge is nearly as long as the
    shortest, so ``d hops`` is within a few per cent of the true cost. (Should a custom
    criterion's costs be negative somewhere, ``a = min_e cost_e / length_e`` and
    ``d = min_e cost_e`` are taken from every edge instead.)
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


def admissible_heuristic(objective: MultiFitness, goal: int) -> np.ndarray:
    """The same heuristic as an array over all points (for the plain-Python search)."""
    env = objective.env
    a, b, c, d_coef = heuristic_coefficients(objective)
    d = env.points - env.points[goal]
    if env.planar_edges:
        dxy = np.abs(d[:, 0]) + np.abs(d[:, 1])
        e = np.sqrt(dxy * dxy + d[:, 2] * d[:, 2])
    else:
        e = np.sqrt(np.einsum("ij,ij->i", d, d))
    h = a * e
    if c > 0 or d_coef > 0:
        if env.kind == 2:
            coords = env.motor1_first_coordinates.astype(np.int64)
            hops = np.abs(coords - coords[goal]).sum(axis=1)
        else:
            lm = env.hop_landmarks.astype(np.int64)
            hops = np.abs(lm - lm[:, [goal]]).max(axis=0)
        h = np.maximum(np.maximum(h, b * e + c * hops), d_coef * hops)
    return h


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
        if self.compiled:
            path, _, expansions = fast_best_first(
                objective.edge_weight, objective.env, start, goal,
                bound=heuristic_coefficients(objective), planar=objective.env.planar_edges)
        else:
            h = admissible_heuristic(objective, goal)
            path, _, expansions = best_first(objective.edge_weight, objective.env, start,
                                             goal, h)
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
