"""Wear-spreading planner (beyond the paper): lengthens the time to maintenance by keeping
the most-worn tendon segments from wearing further, at a bounded cost in distance.

Time to maintenance is set by the most-worn segment, so the planner prices the hottest
segments out: exact planning (Dijkstra) on the edge cost

    length_e * (1 + strength * r_e ** exponent),
    r_e = clip((T_e - mean T) / (max T - mean T), 0, 1),

which leaves segments at or below the mean wear at their plain length and makes the
currently most-worn ones up to ``1 + strength`` times as long. A steep exponent touches
only the top of the wear distribution, so early in life, when wear is even, paths are the
shortest ones. ``max_detour`` bounds the extra distance of every single plan: a path
longer than ``(1 + max_detour)`` times the shortest is replaced by the least-penalised
path within that bound (penalty halved until it fits, the shortest path at last).
"""

from __future__ import annotations

import numpy as np

from crplan.decision.objective import MultiFitness
from crplan.errors import ParameterError
from crplan.planners.base import Planner, SectionSearch
from crplan.planners.graph_search import best_first


class WearSpreadingPlanner(Planner):
    """Exact planning on wear-penalised lengths.

    Parameters
    ----------
    strength : float
        Cost multiplier added on the most-worn segment (``r = 1``).
    exponent : float
        Steepness: only segments near the top of the wear distribution are penalised.
    max_detour : float or None
        Bound on each plan's extra distance, as a fraction of the shortest (None: none).

    Examples
    --------
    >>> from crplan.geometry.environments import build_environment
    >>> env = build_environment(2)
    >>> obj = MultiFitness(env, [1, 0, 0, 0], env.points[32])
    >>> WearSpreadingPlanner().plan_section(obj, 30, 32, np.random.default_rng(0)).path
    [30, 31, 32]
    """

    name = "wear-spreading"

    def __init__(self, *, strength: float = 2.0, exponent: float = 8.0,
                 max_detour: float | None = None) -> None:
        if not strength >= 0:
            raise ParameterError(f"strength {strength!r}: expected a number >= 0")
        if not exponent > 0:
            raise ParameterError(f"exponent {exponent!r}: expected a number > 0")
        if max_detour is not None and not max_detour >= 0:
            raise ParameterError(f"max_detour {max_detour!r}: expected a fraction >= 0 or None")
        self.strength = strength
        self.exponent = exponent
        self.max_detour = max_detour

    def plan_section(
        self, objective: MultiFitness, start: int, goal: int, rng: np.random.Generator
    ) -> SectionSearch:
        env = objective.env
        if start == goal:
            return SectionSearch([start])
        lengths = env.edge_lengths()
        wear = objective.wear
        t = (np.zeros(env.n_edges) if wear is None or wear.segment_traversals is None
             else np.asarray(wear.segment_traversals, dtype=float))
        spread = t.max() - t.mean()
        r = np.clip((t - t.mean()) / spread, 0.0, 1.0) if spread > 0 else np.zeros_like(t)
        penalty = r ** self.exponent
        strength = self.strength
        expansions = 0
        budget = np.inf
        if self.max_detour is not None:
            _, d_star, n = best_first(lengths, env, start, goal)
            expansions += n
            budget = d_star * (1 + self.max_detour) + 1e-9
        while True:
            path, _, n = best_first(lengths * (1 + strength * penalty), env, start, goal)
            expansions += n
            eid = env.edge_ids(path[:-1], path[1:])
            if lengths[eid].sum() <= budget or strength == 0:
                return SectionSearch(path, expansions=expansions)
            strength = strength / 2 if strength > 1e-3 else 0.0
