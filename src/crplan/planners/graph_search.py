"""Search kernels on an environment's CSR adjacency with per-edge weights.

Private workhorses of the planners (as networkx's ``_dijkstra_multisource`` serves its
thin public functions). Weights are the objective's ``edge_weight`` array.
"""

from __future__ import annotations

import heapq
import threading
from collections.abc import Callable

import numpy as np

from crplan.errors import NoPath, ParameterError
from crplan.geometry.environments import Environment


def tree_path(parent: dict[int, int] | np.ndarray, root: int, node: int) -> list[int]:
    """Path ``root -> node`` from the parent pointers of a search tree rooted at ``root``."""
    path = [node]
    while path[-1] != root:
        path.append(int(parent[path[-1]]))
    path.reverse()
    return path


def best_first(
    edge_weight: np.ndarray,
    env: Environment,
    start: int,
    goal: int,
    heuristic: Callable[[int], float] | np.ndarray | None = None,
    reopen: bool = True,
) -> tuple[list[int], float, int]:
    """A* / Dijkstra from ``start`` to ``goal``; returns ``(path, g(goal), expansions)``.

    With ``heuristic=None`` this is Dijkstra. With an admissible, consistent heuristic it
    is exact. Ties in priority are broken first-in, first-out. ``reopen=False`` gives
    the classic closed list that never reopens a node.
    """
    indptr, nbr, eid = env.adjacency
    if heuristic is None:
        h: Callable[[int], float] = lambda n: 0.0  # noqa: E731
    elif isinstance(heuristic, np.ndarray):
        harr = heuristic
        h = lambda n: float(harr[n])  # noqa: E731
    else:
        h = heuristic
    g: dict[int, float] = {start: 0.0}
    parent: dict[int, int] = {}
    closed: set[int] = set()
    counter = 0
    heap: list[tuple[float, int, int]] = [(h(start), counter, start)]
    expansions = 0
    while heap:
        _, _, n = heapq.heappop(heap)
        if n in closed:
            continue
        if n == goal:
            return tree_path(parent, start, goal), g[n], expansions
        closed.add(n)
        expansions += 1
        gn = g[n]
        lo, hi = indptr[n], indptr[n + 1]
        for m, e in zip(nbr[lo:hi].tolist(), eid[lo:hi].tolist()):
            if m in closed and not reopen:
                continue
            cand = gn + edge_weight[e]
            if cand < g.get(m, np.inf):
                g[m] = cand
                parent[m] = n
                closed.discard(m)
                counter += 1
                heapq.heappush(heap, (cand + h(m), counter, m))
    raise NoPath(f"goal {goal} is not reachable from start {start} in Environment {env.kind}")


def dijkstra_path(
    edge_weight: np.ndarray, env: Environment, start: int, goal: int
) -> list[int]:
    """Cheapest path by ``edge_weight`` (Dijkstra)."""
    return best_first(edge_weight, env, start, goal)[0]


def bounded_length_minimum(
    edge_weight: np.ndarray,
    terminal: np.ndarray,
    env: Environment,
    start: int,
    max_genes: int,
) -> tuple[list[int], float]:
    """Exact minimum of ``g(path) + terminal(end)`` over paths from ``start`` with at most
    ``max_genes`` points, ending anywhere (Bellman-Ford layers, vectorised over edges).

    Walks may revisit points; with non-negative weights that never helps, so the minimum
    is over simple paths too.
    """
    n = env.n_points
    u = np.concatenate([env.edges[:, 0], env.edges[:, 1]]).astype(np.int64)
    v = np.concatenate([env.edges[:, 1], env.edges[:, 0]]).astype(np.int64)
    w = np.concatenate([edge_weight, edge_weight])
    dist = np.full(n, np.inf)
    dist[start] = 0.0
    # layer k: parent of each point improved with k steps, -1 where not improved
    parents: list[np.ndarray] = []
    for _ in range(max_genes - 1):
        cand = dist[u] + w
        new = dist.copy()
        np.minimum.at(new, v, cand)
        improved = new < dist
        if not improved.any():
            break
        par = np.full(n, -1, dtype=np.int32)
        hit = improved[v] & (cand == new[v])
        par[v[hit]] = u[hit]
        parents.append(par)
        dist = new
    total = dist + terminal
    end = int(np.argmin(total))
    path = [end]
    for par in reversed(parents):
        p = int(par[path[-1]])
        if p >= 0:
            path.append(p)
    path.reverse()
    return path, float(total[end])


def fast_best_first(
    edge_weight: np.ndarray,
    env: Environment,
    start: int,
    goal: int,
    *,
    target: np.ndarray | None = None,
    a: float = 0.0,
    b: float = 0.0,
    c: float = 0.0,
    heuristic: np.ndarray | None = None,
    reopen: bool = True,
) -> tuple[list[int], float, int]:
    """The compiled twin of :func:`best_first` (same semantics, same tie-breaking).

    The heuristic is ``heuristic[n]`` when given, else
    ``max(a |p_n - target|, b |p_n - target| + c hops(n))`` (see :mod:`kernels`).
    """
    from crplan.planners import kernels

    if env.n_points > kernels.MAX_POINTS:
        raise ParameterError(f"environment of {env.n_points} points: the compiled search "
                             f"handles at most {kernels.MAX_POINTS}; use compiled=False")
    indptr, nbr, eid = env.adjacency
    tgt = env.points[goal] if target is None else np.asarray(target, dtype=float)
    no_coords = np.zeros((0, 2), dtype=np.int32)
    no_landmarks = np.zeros((0, 0), dtype=np.int32)
    coords, landmarks = no_coords, no_landmarks
    if c > 0:
        if env.kind == 2:  # one point per motor coordinate: Manhattan hops are exact
            coords = env.motor1_first_coordinates
        else:
            landmarks = env.hop_landmarks
    harr = np.zeros(0) if heuristic is None else np.ascontiguousarray(heuristic, dtype=float)
    g, parent, closed = _workspace(env.n_points)
    path, cost, expansions = kernels.astar(
        indptr, nbr, eid, np.ascontiguousarray(edge_weight, dtype=float), env.points,
        int(start), int(goal), tgt, float(a), float(b), float(c), coords, harr, reopen,
        landmarks, g, parent, closed)
    if cost < 0:
        raise NoPath(f"goal {goal} is not reachable from start {start} in Environment {env.kind}")
    return path.tolist(), float(cost), int(expansions)


_WORKSPACES = threading.local()


def _workspace(n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per-thread search arrays of length ``n``, reused across calls (the kernel restores
    them), so a search costs what it touches, not what the environment holds."""
    cache = getattr(_WORKSPACES, "arrays", None)
    if cache is None:
        cache = _WORKSPACES.arrays = {}
    if n not in cache:
        if len(cache) >= 4:
            cache.clear()
        cache[n] = (np.full(n, np.inf), np.full(n, -1, dtype=np.int64),
                    np.zeros(n, dtype=np.bool_))
    return cache[n]
