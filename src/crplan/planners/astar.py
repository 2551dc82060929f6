"""A*-AHP: the paper's improved A* (§4.5-4.6, SPEC §7), faithfully.

Classic open and closed lists; a neighbour's priority is F of the reconstructed path
start..n, whose accuracy term (distance from n to the goal) acts as the heuristic. F is
computed incrementally, ``F(start..n) = g(parent) + edge(parent, n) + terminal(n)`` --
the same value as evaluating the reconstructed path, in O(1). That heuristic is
inadmissible in general, and a closed node is never reopened, so the result is not
always optimal: that is the paper's algorithm. Ties are broken first-in, first-out.

The search runs in a compiled kernel; ``compiled=False`` runs the plain-Python twin
(same semantics, used to check the kernel).
"""

from __future__ import annotations

import numpy as np

from crplan.decision.objective import MultiFitness
from crplan.planners.base import Planner, SectionSearch
from crplan.planners.graph_search import Bound, best_first, fast_best_first


class PaperAStarPlanner(Planner):
    """The paper's A*-AHP.

    Examples
    --------
    >>> from crplan.geometry.environments import build_environment
    >>> env = build_environment(2)
    >>> obj = MultiFitness(env, [1, 1, 1, 1], env.points[40])
    >>> PaperAStarPlanner().plan_section(obj, 30, 40, np.random.default_rng(0)).path[-1]
    40
    """

    name = "astar"

    def __init__(self, *, compiled: bool = True) -> None:
        self.compiled = compiled

    def plan_section(
        self, objective: MultiFitness, start: int, goal: int, rng: np.random.Generator
    ) -> SectionSearch:
        if not self.compiled:
            path, _, expansions = best_first(objective.edge_weight, objective.env, start,
                                             goal, heuristic=objective.terminal_all(),
                                             reopen=False)
            return SectionSearch(path, evaluations=expansions, expansions=expansions)
        scale = objective.terminal_distance_scale()
        if scale is None:  # some other terminal criterion: its values as an array
            path, _, expansions = fast_best_first(objective.edge_weight, objective.env, start,
                                                  goal, heuristic=objective.terminal_all(),
                                                  reopen=False)
        else:  # the paper's criteria: terminal(n) = w_acc |p_n - goal point|, computed
            # in the kernel for the points it touches (the same floating-point value)
            path, _, expansions = fast_best_first(objective.edge_weight, objective.env, start,
                                                  goal, target=objective.goal_point,
                                                  bound=Bound(scale), reopen=False)
        return SectionSearch(path, evaluations=expansions, expansions=expansions)
