"""The one graph-search engine of the planners: best-first search on a workspace's CSR
adjacency with per-edge weights (the objective's ``edge_weight``).

As networkx's ``astar_path(G, source, target, heuristic, weight)`` knows nothing of the
graph's kind, :func:`search` takes a workspace, the weights and a :class:`Heuristic`, and
asks the workspace only what its protocol offers (a search order, a hop bound). Two
modes: ``exact`` (admissible heuristic, points reopened: the optimum; on graphs made
mostly of chains of two-neighbour points it runs on the junctions) and the paper's
classic closed list (``exact=False``). The compiled kernels live in
:mod:`crplan.planners.kernels`; :func:`best_first` is their plain-Python twin, the
reference they are tested against.
"""

from __future__ import annotations

import heapq
import sys
import threading
from collections.abc import Callable
from dataclasses import dataclass
from functools import cached_property
from typing import TYPE_CHECKING, NamedTuple

import numpy as np

from crplan.errors import NoPath, ParameterError
from crplan.geometry.environments import Environment
from crplan.ties import first_minimum

if TYPE_CHECKING:  # pragma: no cover
    from crplan.planners import kernels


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
    end = first_minimum(total)  # ties (to rounding): the lowest point index
    path = [end]
    for par in reversed(parents):
        p = int(par[path[-1]])
        if p >= 0:
            path.append(p)
    path.reverse()
    return path, float(total[end])


# ------------------------------------------------------------------------ heuristics
class Bound(NamedTuple):
    """What every path to the goal costs at least, for the heuristic
    ``max(straight e, length e + move hops(n), least hops(n))``, with ``e`` the distance
    from ``n`` to the target and ``hops(n)`` the workspace's lower bound on the moves to
    the goal. Admissible when a path costs at least ``straight`` per mm of ``e``, and
    every edge costs at least ``length * its length + move`` and at least ``least``."""

    straight: float
    length: float = 0.0
    move: float = 0.0
    least: float = 0.0


@dataclass(frozen=True, eq=False)
class Heuristic:
    """A search's heuristic: a :class:`Bound` toward ``target`` (``None``: the goal's
    point) -- with ``planar`` the distance is ``sqrt((|dx| + |dy|)^2 + dz^2)``, allowed
    where :attr:`Environment.planar_edges` -- or explicit ``values`` at every point."""

    bound: Bound = Bound(0.0)
    target: np.ndarray | None = None
    values: np.ndarray | None = None
    planar: bool = False

    @property
    def uses_hops(self) -> bool:
        return self.values is None and (self.bound.move > 0 or self.bound.least > 0)


class _HopTables(NamedTuple):
    """A workspace's hop bound as the kernels read it, in one point order."""

    mode: int
    coordinates: np.ndarray
    landmarks: np.ndarray
    move_lengths: np.ndarray


_NO_COORDS = np.zeros((0, 2), dtype=np.int32)
_NO_LANDMARKS = np.zeros((0, 0), dtype=np.int32)
_NO_VALUES = np.zeros(0)
_NO_ROWS = np.zeros((0, 1, 1))
_NO_ROWS.flags.writeable = False  # the same array type as the tables: one compiled kernel
_NO_GOAL = np.zeros(0, dtype=np.int64)


def _hop_tables(env: Environment, reorder: Callable[[np.ndarray], np.ndarray]) -> _HopTables:
    """``env``'s hop bound with its per-point arrays put in a point order by ``reorder``
    (which takes an array over points on its last axis)."""
    from crplan.planners import kernels

    bound = env.hop_bound()
    if bound.coordinates is not None:
        rows = _NO_ROWS if bound.move_lengths is None else bound.move_lengths
        coords = np.ascontiguousarray(reorder(bound.coordinates.T).T, dtype=np.int32)
        return _HopTables(kernels.COORDINATE_HOPS, coords, _NO_LANDMARKS, rows)
    landmarks = np.ascontiguousarray(reorder(np.asarray(bound.landmarks)), dtype=np.int32)
    return _HopTables(kernels.LANDMARK_HOPS, _NO_COORDS, landmarks, _NO_ROWS)


def _estimate(tables: _HopTables | None, heuristic: Heuristic, goal: int, target: np.ndarray,
              values: np.ndarray) -> tuple[object, ...]:
    """The kernels' :class:`~crplan.planners.kernels.Estimate` of one search (``goal`` in
    the tables' point order), as a plain tuple (see :attr:`SearchGraph.kernel_arrays`)."""
    from crplan.planners import kernels

    b = heuristic.bound
    mode, table, goal_hops, rows = kernels.NO_HOPS, _NO_LANDMARKS, _NO_GOAL, _NO_ROWS
    row_mid = 0
    axis = (0.0, 0.0)
    if tables is not None and heuristic.uses_hops:
        mode, rows = tables.mode, tables.move_lengths
        if mode == kernels.COORDINATE_HOPS:
            table = tables.coordinates
            goal_hops = table[goal].astype(np.int64)
            if rows.shape[0] > 0:
                row_mid = (rows.shape[1] - 1) // 2
                axis = (float(rows[0, row_mid, goal_hops[0] + row_mid]),
                        float(rows[1, row_mid, goal_hops[1] + row_mid]))
        else:
            table = tables.landmarks
            goal_hops = table[:, goal].astype(np.int64)
    co = kernels.Coefficients(float(target[0]), float(target[1]), float(target[2]),
                              float(b.straight), float(b.length), float(b.move),
                              float(b.least), bool(heuristic.planar), mode, row_mid, axis[0],
                              axis[1])
    # plain tuples: numba types them faster than named ones, on every call
    return (tuple(co), values, table, goal_hops, rows)


def heuristic_values(env: Environment, heuristic: Heuristic, goal: int) -> np.ndarray:
    """``heuristic`` at every point of ``env`` toward ``goal``, as an array (what the
    compiled search computes point by point; the plain-Python search's input)."""
    from crplan.planners import kernels

    if heuristic.values is not None:
        return np.asarray(heuristic.values, dtype=float)
    tables = _hop_tables(env, lambda a: a) if heuristic.uses_hops else None
    target = env.points[goal] if heuristic.target is None else heuristic.target
    est = _estimate(tables, heuristic, goal, target, _NO_VALUES)
    return kernels.estimate_all(est, np.ascontiguousarray(env.points, dtype=float))


# ------------------------------------------------------------------- the search graph
#: Below this many points the index order is compact enough; above it a search runs on a
#: copy of the graph in the workspace's :meth:`Environment.search_order`.
LAYOUT_MIN_POINTS = 20_000
#: Mean neighbours per point above which searches use the indexed heap
#: (:attr:`SearchGraph.indexed_heap`).
INDEXED_HEAP_MIN_DEGREE = 3.0
#: Share of two-neighbour points from which exact searches run on the junctions
#: (:attr:`SearchGraph.chains`).
CHAIN_MIN_SHARE = 0.5


@dataclass(frozen=True, eq=False)
class SearchGraph:
    """A workspace's CSR arrays in the point order searches run in.

    ``order[k]`` is the environment index of search point ``k`` (``None``: the same
    order); ``rank`` maps back. Neighbour lists keep the environment's order, so a
    search explores in the same order, and ties break the same way, in either layout.
    """

    arrays: kernels.Graph
    order: np.ndarray | None
    rank: np.ndarray | None
    env: Environment

    @classmethod
    def of(cls, env: Environment) -> SearchGraph:
        """32-bit offsets and edge ids (less memory to move)."""
        from crplan.planners import kernels

        indptr, nbr, eid = env.adjacency
        order = env.search_order() if env.n_points >= LAYOUT_MIN_POINTS else None
        if order is None or np.array_equal(order, np.arange(env.n_points)):
            return cls(kernels.Graph(indptr.astype(np.int32), nbr, eid.astype(np.int32),
                                     env.points), None, None, env)
        rank = np.empty(env.n_points, dtype=np.int64)
        rank[order] = np.arange(env.n_points)
        degree = np.diff(indptr)[order]
        new_indptr = np.zeros(env.n_points + 1, dtype=np.int64)
        np.cumsum(degree, out=new_indptr[1:])
        slots = np.repeat(indptr[order] - new_indptr[:-1], degree) + np.arange(new_indptr[-1])
        return cls(kernels.Graph(new_indptr.astype(np.int32), rank[nbr[slots]].astype(np.int32),
                                 eid[slots].astype(np.int32),
                                 np.ascontiguousarray(env.points[order])), order, rank, env)

    @property
    def n_points(self) -> int:
        return int(self.arrays.indptr.shape[0] - 1)

    @cached_property
    def indexed_heap(self) -> bool:
        """Search with an indexed heap (decrease-key) when points have more than
        :data:`INDEXED_HEAP_MIN_DEGREE` neighbours on average: in a grid (degree 4) a
        point's cost improves several times before it is expanded, and a lazy heap pops
        stale entries; on arcs (degree 2) there are none, and the index's upkeep costs
        more than it saves (measured: docs/decisions.md)."""
        n = self.n_points
        return n > 0 and int(self.arrays.indptr[-1]) / n > INDEXED_HEAP_MIN_DEGREE

    @cached_property
    def chains(self) -> kernels.Chains | None:
        """The graph's junctions and chains (:func:`kernels.chain_decomposition`) where at
        least :data:`CHAIN_MIN_SHARE` of the points have two neighbours (Environment 1's
        arcs); ``None`` elsewhere. Exact searches then cross a chain in one step."""
        from crplan.planners import kernels

        n = self.n_points
        if n == 0 or np.mean(np.diff(self.arrays.indptr) == 2) < CHAIN_MIN_SHARE:
            return None
        return kernels.chain_decomposition(self.arrays)

    @cached_property
    def kernel_arrays(self) -> tuple[tuple[np.ndarray, ...], tuple[np.ndarray, ...] | None]:
        """:attr:`arrays` and :attr:`chains` as plain tuples, as the kernels are called
        (numba types a plain tuple faster than a named one: docs/decisions.md)."""
        return tuple(self.arrays), None if self.chains is None else tuple(self.chains)

    @cached_property
    def hop_tables(self) -> _HopTables:
        """The workspace's hop bound in search order."""
        return _hop_tables(self.env, self.per_point)

    def to_search(self, index: int) -> int:
        return int(index) if self.rank is None else int(self.rank[index])

    def per_point(self, values: np.ndarray) -> np.ndarray:
        """An array over environment points (on its last axis), in search order."""
        arr = values if self.order is None else values[..., self.order]
        return np.ascontiguousarray(arr)


_LOCK = threading.Lock()


def search_graph(env: Environment) -> SearchGraph:
    """The environment's :class:`SearchGraph`, built on first use and kept on the
    environment itself (so it goes when the environment goes)."""
    with _LOCK:
        graph = env.__dict__.get("_search_graph")
        if graph is None:
            graph = env.__dict__["_search_graph"] = SearchGraph.of(env)
        return graph


def prepare_search(env: Environment) -> None:
    """Build what the compiled searches of ``env`` use (otherwise built by the first
    search): its :class:`SearchGraph` with its chains and hop bound in search order, the
    edge facts the heuristics use, and the compiled kernels themselves (loaded from
    numba's cache)."""
    from crplan.planners import kernels

    graph = search_graph(env)
    graph.hop_tables  # noqa: B018 -- cached on first use
    graph.chains  # noqa: B018
    env.planar_edges  # noqa: B018
    env.longest_edge  # noqa: B018
    if env.n_points <= kernels.MAX_POINTS:
        up = env.straight_up
        bound = Heuristic(Bound(1.0, 1.0, 0.0, env.shortest_edge))  # valid for lengths
        for exact in (True, False):  # the exact kernel (chains, where any) and the other
            search(env.edge_lengths(), env, up, up, bound, exact=exact)


# ------------------------------------------------------------------------- searching
#: Below this many points the plain-Python search is as fast as importing the compiled
#: kernels is slow: :func:`kernels_pay_off` (measured: docs/decisions.md).
PLAIN_MAX_POINTS = 1_000


def kernels_pay_off(env: Environment) -> bool:
    """Whether a search of ``env`` should run compiled: always on large workspaces; on
    small ones only once the kernels are loaded (compiling or loading them costs more
    than many small plain-Python searches). Both give the same paths (tests)."""
    return env.n_points > PLAIN_MAX_POINTS or "crplan.planners.kernels" in sys.modules


def search(
    edge_weight: np.ndarray,
    env: Environment,
    start: int,
    goal: int,
    heuristic: Heuristic | None = None,
    *,
    exact: bool = True,
) -> tuple[list[int], float, int]:
    """The compiled twin of :func:`best_first` (``reopen = exact``; same semantics, same
    tie-breaking); returns ``(path, cost, expansions)``.

    An exact search on a graph with :attr:`SearchGraph.chains` runs on its junctions
    (:func:`kernels.chain_astar`): the same optimum; ``expansions`` then counts junctions.
    """
    from crplan.planners import kernels

    heuristic = heuristic or Heuristic()
    if env.n_points > kernels.MAX_POINTS:
        raise ParameterError(f"environment of {env.n_points} points: the compiled search "
                             f"handles at most {kernels.MAX_POINTS}; use compiled=False")
    if heuristic.planar and not env.planar_edges:
        raise ParameterError("planar heuristic: this environment has edges that move x and y "
                             "together; expected planar=False")
    start, goal = env.check_index(start, "start"), env.check_index(goal, "goal")
    graph = search_graph(env)
    s, t = graph.to_search(start), graph.to_search(goal)
    values = _NO_VALUES if heuristic.values is None else graph.per_point(
        np.asarray(heuristic.values, dtype=float))
    target = env.points[goal] if heuristic.target is None else heuristic.target
    est = _estimate(graph.hop_tables if heuristic.uses_hops else None, heuristic, t, target,
                    values)
    weight = np.ascontiguousarray(edge_weight, dtype=float)
    space = _workspace(env.n_points)
    arrays, chains = graph.kernel_arrays
    if not exact:
        chains = None
    while True:
        scratch = space.scratch(indexed=graph.indexed_heap and chains is None)
        if chains is not None:
            path, cost, expansions, complete = kernels.chain_astar(
                arrays, chains, weight, s, t, est, scratch)
        else:
            path, cost, expansions, complete = kernels.astar(
                arrays, weight, s, t, est, exact, scratch)
        if complete:
            break
        space.grow_heap()
    if cost < 0:
        raise NoPath(f"goal {goal} is not reachable from start {start} in Environment {env.kind}")
    path = kernels.checked_path(path, f"search from {start} to {goal}")
    if graph.order is not None:
        path = graph.order[path]
    return path.tolist(), float(cost), int(expansions)


_WORKSPACES = threading.local()
#: Heap entries a new workspace holds; a search that needs more reruns with 4x as many.
HEAP_START = 4096


class _Workspace:
    """Per-thread search arrays of length N, reused across calls (the kernels restore
    them), so a search costs what it touches, not what the environment holds."""

    def __init__(self, n: int) -> None:
        self.g = np.full(n, np.inf)
        self.parent = np.full(n, -1, dtype=np.int32)
        self.via = np.full(n, -1, dtype=np.int32)
        self.closed = np.zeros(n, dtype=np.bool_)
        self.touched = np.empty(n, dtype=np.int32)
        self.pos = np.full(n, -1, dtype=np.int32)
        self._no_pos = self.pos[:0]
        self.heap_keys = np.empty(HEAP_START)
        self.heap_tags = np.empty(HEAP_START, dtype=np.int64)

    def scratch(self, indexed: bool) -> tuple[np.ndarray, ...]:
        """The :class:`kernels.Scratch` fields, as a plain tuple (see
        :attr:`SearchGraph.kernel_arrays`)."""
        return (self.g, self.parent, self.via, self.closed, self.touched,
                self.pos if indexed else self._no_pos, self.heap_keys, self.heap_tags)

    def grow_heap(self) -> None:
        size = max(4 * self.heap_keys.size, 16)
        self.heap_keys = np.empty(size)
        self.heap_tags = np.empty(size, dtype=np.int64)


def _workspace(n: int) -> _Workspace:
    cache = getattr(_WORKSPACES, "spaces", None)
    if cache is None:
        cache = _WORKSPACES.spaces = {}
    if n not in cache:
        if len(cache) >= 4:
            cache.clear()
        cache[n] = _Workspace(n)
    return cache[n]
