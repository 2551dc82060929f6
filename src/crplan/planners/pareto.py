"""Pareto planner (beyond the paper): the non-dominated paths over the additive criteria.

Multi-objective label setting (Martins' algorithm): labels are popped in lexicographic
order of their cost vectors; a label dominated by one already at its point is dropped.
The paths to the goal that survive are the Pareto front over (distance, motor,
mechanical); the planner's chosen path is the front's minimum of F, which equals the
exact optimum because F is a positive weighted sum of those criteria.
"""

from __future__ import annotations

import heapq

import numpy as np

from crplan.decision.objective import MultiFitness
from crplan.errors import NoPath, ParameterError
from crplan.planners.base import Planner, SectionSearch
from crplan.ties import first_minimum


def pareto_paths(
    objective: MultiFitness, start: int, goal: int, max_labels: int = 200_000
) -> list[tuple[list[int], np.ndarray]]:
    """All non-dominated ``(path, edge-criteria vector)`` from ``start`` to ``goal``.

    Equal cost vectors are kept once (the first found).
    """
    env = objective.env
    indptr, nbr, eid = env.adjacency
    costs = objective.edge_criteria.T  # (E, n_edge_criteria)
    dim = costs.shape[1]
    labels: list[tuple[np.ndarray, int, int]] = []  # (vector, node, parent label)
    at_node: dict[int, list[np.ndarray]] = {}
    heap: list[tuple[tuple[float, ...], int, int]] = []
    start_vec = np.zeros(dim)
    labels.append((start_vec, start, -1))
    heapq.heappush(heap, (tuple(start_vec), 0, 0))
    done: list[int] = []
    while heap:
        _, _, li = heapq.heappop(heap)
        vec, node, _ = labels[li]
        kept = at_node.setdefault(node, [])
        if any(np.all(k <= vec + 1e-12) for k in kept):
            continue
        kept.append(vec)
        if node == goal:
            done.append(li)
            continue
        goal_front = at_node.get(goal, [])
        for m, e in zip(nbr[indptr[node] : indptr[node + 1]].tolist(),
                        eid[indptr[node] : indptr[node + 1]].tolist()):
            nv = vec + costs[e]
            if any(np.all(k <= nv + 1e-12) for k in at_node.get(m, [])):
                continue
            if any(np.all(k <= nv + 1e-12) for k in goal_front):
                continue
            labels.append((nv, m, li))
            if len(labels) > max_labels:
                raise ParameterError(
                    f"Pareto search exceeded {max_labels} labels: the front is too large at "
                    f"this resolution; use the optimal planner or fewer points per arc"
                )
            heapq.heappush(heap, (tuple(nv), len(labels) - 1, len(labels) - 1))
    if not done:
        raise NoPath(f"goal {goal} is not reachable from start {start} in Environment {env.kind}")
    out = []
    for li in done:
        path = []
        k = li
        while k >= 0:
            path.append(labels[k][1])
            k = labels[k][2]
        out.append((path[::-1], labels[li][0]))
    return out


class ParetoPlanner(Planner):
    """The Pareto front of paths to the goal; returns its minimum-F path."""

    name = "pareto"

    def plan_section(
        self, objective: MultiFitness, start: int, goal: int, rng: np.random.Generator
    ) -> SectionSearch:
        if start == goal:
            return SectionSearch([start])
        front = pareto_paths(objective, start, goal)
        paths = [p for p, _ in front]
        f = objective.evaluate_batch(paths).fitness
        best = first_minimum(f)  # ties (to rounding): the first of the front's order
        return SectionSearch(paths[best], evaluations=len(paths), alternatives=paths)
