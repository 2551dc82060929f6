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
    """Coefficients of an admissible heuristic to the goal (from the criteria's smallest
    edge costs).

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

    In Environment 2 also ``c hops + L_1 + L_2``
    (:attr:`Environment.move_length_prefix`): a motor's moves grow longer away from the
    axis, and a path that stays within the rows between a point and the goal makes its
    motor-1 moves there, so ``L_1 = b *`` their shortest lengths in the row of that range
    nearest the axis -- or it leaves the range, two extra moves of at least ``d``, and
    ``L_1 = b *`` the axis's lengths ``+ 2 d``; ``L_2`` likewise by column. (Measured at
    m = 1 over 60 random pairs: 1.7x fewer expansions at the median with equal weights,
    1.2x over all 15 presets with and without wear, up to 40-60x. It is admissible but
    not always consistent: the exact planner reopens points.)

    The other terms change along an edge by at most that edge's cost (consistent). (Should
    a custom criterion's costs be negative somewhere, ``a = min_e cost_e / length_e`` and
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
        if env.move_length_prefix is not None:
            h = np.maximum(h, _row_aware(env.move_length_prefix, coords, goal, b, c, d_coef,
                                         hops))
    return h


def _row_aware(rows: np.ndarray, coords: np.ndarray, goal: int, b: float, c: float,
               d: float, hops: np.ndarray) -> np.ndarray:
    """``c hops + L_1 + L_2`` (Environment 2), as the kernel computes it: ``L_1`` bounds
    the cost of the motor-1 moves by their lengths in the row nearest the axis between
    the point's row and the goal's -- unless the path leaves that range of rows, which
    takes two more moves (``2 d``) and allows the axis's lengths."""
    mid = (rows.shape[1] - 1) // 2
    out = c * hops
    for axis in (0, 1):
        mine, other = coords[:, axis] + mid, coords[:, 1 - axis]
        lo = np.minimum(other, coords[goal, 1 - axis])
        hi = np.maximum(other, coords[goal, 1 - axis])
        row = np.where((lo <= 0) & (hi >= 0), 0, np.where(lo > 0, lo, hi)) + mid
        g = coords[goal, axis] + mid
        box = b * np.abs(rows[axis, row, mine] - rows[axis, row, g])
        leave = b * np.abs(rows[axis, mid, mine] - rows[axis, mid, g]) + 2.0 * d
        out = out + np.minimum(box, leave)
    return out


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
