"""Wear-spreading planner (beyond the paper): the exact planner on ``distance`` plus the
:class:`~crplan.decision.criteria.WearSpreading` criterion, equal weights.

Time to maintenance is set by the most-worn segment, so the criterion prices the
hottest segments out: each edge becomes ``1 + strength * r ** exponent`` times as long
(``r`` the segment's wear above the mean, relative to the most-worn). The criterion is
usable by every planner with any weights (``--criteria``); this planner is the preset
that ignores the objective's weights and plans on lengths alone, with ``max_detour``
bounding the extra distance of every single plan: a path longer than
``(1 + max_detour)`` times the shortest is replaced by the least-penalised path within
that bound (strength halved until it fits, the shortest path at last).
"""

from __future__ import annotations

import numpy as np

from crplan.decision.criteria import Distance, WearSpreading
from crplan.decision.objective import MultiFitness
from crplan.errors import ParameterError
from crplan.planners.base import Planner, SectionSearch
from crplan.planners.optimal import OptimalPlanner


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
        WearSpreading(strength, exponent)  # checks them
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
        exact = OptimalPlanner()
        lengths = env.edge_lengths()
        expansions = 0
        budget = np.inf
        if self.max_detour is not None:
            shortest = MultiFitness(env, [1.0], objective.goal_point, wear=objective.wear,
                                    criteria=(Distance(),))
            found = exact.plan_section(shortest, start, goal, rng)
            expansions += found.expansions
            eid = env.edge_ids(found.path[:-1], found.path[1:])
            budget = float(lengths[eid].sum()) * (1 + self.max_detour) + 1e-9
        strength = self.strength
        while True:
            spread = MultiFitness(env, [1.0, 1.0], objective.goal_point, wear=objective.wear,
                                  criteria=(Distance(), WearSpreading(strength, self.exponent)))
            found = exact.plan_section(spread, start, goal, rng)
            expansions += found.expansions
            eid = env.edge_ids(found.path[:-1], found.path[1:])
            if lengths[eid].sum() <= budget or strength == 0:
                return SectionSearch(found.path, expansions=expansions)
            strength = strength / 2 if strength > 1e-3 else 0.0
