"""A*-AHP: the paper's improved A* (§4.5-4.6, SPEC §7), faithfully.

Classic open and closed lists; a neighbour's priority is F of the reconstructed path
start..n, whose accuracy term (distance from n to the goal) acts as the heuristic. F is
computed incrementally, ``F(start..n) = g(parent) + edge(parent, n) + terminal(n)`` --
the same value as evaluating the reconstructed path, in O(1). That heuristic is
inadmissible in general, and a closed node is never reopened, so the result is not
always optimal: that is the paper's algorithm. Ties are broken first-in, first-out.

The search runs in the compiled engine where it pays
(:func:`~crplan.planners.graph_search.kernels_pay_off`: large workspaces, or once the
kernels are loaded), else in its plain-Python twin, which gives the very same paths and
expansions; ``compiled=False`` always runs the twin (used to check the kernel).
"""

from __future__ import annotations

import numpy as np

from crplan.decision.objective import MultiFitness
from crplan.planners.base import Planner, SectionSearch
from crplan.planners.graph_search import Bound, Heuristic, best_first, kernels_pay_off, search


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

    #: ``compiled=True`` allows the compiled kernel (used where it pays; the twin gives the
    #: very same path and expansions); ``compiled=False`` always runs the twin.
    def __init__(self, *, compiled: bool = True) -> None:
        self.compiled = compiled

    def plan_section(
        self, objective: MultiFitness, start: int, goal: int, rng: np.random.Generator
    ) -> SectionSearch:
        if not (self.compiled and kernels_pay_off(objective.env)):
            path, _, expansions = best_first(objective.edge_weight, objective.env, start,
                                             goal, heuristic=objective.terminal_all(),
                                             reopen=False)
            return SectionSearch(path, evaluations=expansions, expansions=expansions)
        scale = objective.terminal_distance_scale()
        if scale is None:  # some other terminal criterion: its values as an array
            heuristic = Heuristic(values=objective.terminal_all())
        else:  # the paper's criteria: terminal(n) = w_acc |p_n - goal point|, computed
            # in the kernel for the points it touches (the same floating-point value)
            heuristic = Heuristic(Bound(scale), target=objective.goal_point)
        path, _, expansions = search(objective.edge_weight, objective.env, start, goal,
                                     heuristic, exact=False)
        return SectionSearch(path, evaluations=expansions, expansions=expansions)
