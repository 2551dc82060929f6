"""Search kernels on an environment's CSR adjacency with per-edge weights.

Private workhorses of the planners (as networkx's ``_dijkstra_multisource`` serves its
thin public functions). Weights are the objective's ``edge_weight`` array.
"""

from __future__ import annotations

import heapq
import threading
import weakref
from collections.abc import Callable
from dataclasses import dataclass
from functools import cached_property
from typing import NamedTuple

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


class Bound(NamedTuple):
    """The heuristic ``max(a e, b e + c hops(n), d hops(n))`` with ``e = |p_n - target|``
    and ``hops(n)`` a lower bound on the edges from ``n`` to the goal; in Environment 2
    also the row-aware ``c hops(n) + L_1(n) + L_2(n)`` (see
    :func:`crplan.planners.optimal.heuristic_coefficients`). Admissible when every edge
    costs at least ``b * length + c`` and at least ``d``, and a path costs at least
    ``a`` per mm of its straight-line distance."""

    a: float
    b: float = 0.0
    c: float = 0.0
    d: float = 0.0


#: Below this many points the index order is compact enough; above it a search runs on a
#: copy of the graph in :meth:`Environment.arc_order` (measured at m = 1 in Environment 1:
#: the paper's A* 1.5x faster; Environment 2's index order already is an arc order).
LAYOUT_MIN_POINTS = 20_000
#: Mean neighbours per point above which searches use the indexed heap
#: (:attr:`SearchGraph.indexed_heap`).
INDEXED_HEAP_MIN_DEGREE = 3.0
#: Share of two-neighbour points from which exact searches run on the junctions
#: (:attr:`SearchGraph.chains`).
CHAIN_MIN_SHARE = 0.5


@dataclass(frozen=True, eq=False)
class SearchGraph:
    """An environment's CSR arrays in the point order searches run in.

    ``order[k]`` is the environment index of search point ``k`` (``None``: the same
    order); ``rank`` maps back. Neighbour lists keep the environment's order, so a
    search explores in the same order, and ties break the same way, in either layout.
    """

    indptr: np.ndarray
    nbr: np.ndarray
    eid: np.ndarray
    points: np.ndarray
    order: np.ndarray | None
    rank: np.ndarray | None
    env: Environment

    @classmethod
    def of(cls, env: Environment) -> SearchGraph:
        """32-bit offsets and edge ids (less memory to move: about 10 % faster at m = 1)."""
        indptr, nbr, eid = env.adjacency
        order = env.arc_order() if env.n_points >= LAYOUT_MIN_POINTS else None
        if order is None or np.array_equal(order, np.arange(env.n_points)):
            return cls(indptr.astype(np.int32), nbr, eid.astype(np.int32), env.points, None,
                       None, env)
        rank = np.empty(env.n_points, dtype=np.int64)
        rank[order] = np.arange(env.n_points)
        degree = np.diff(indptr)[order]
        new_indptr = np.zeros(env.n_points + 1, dtype=np.int64)
        np.cumsum(degree, out=new_indptr[1:])
        slots = np.repeat(indptr[order] - new_indptr[:-1], degree) + np.arange(new_indptr[-1])
        return cls(new_indptr.astype(np.int32), rank[nbr[slots]].astype(np.int32),
                   eid[slots].astype(np.int32), np.ascontiguousarray(env.points[order]), order,
                   rank, env)

    @cached_property
    def indexed_heap(self) -> bool:
        """Search with an indexed heap (decrease-key) when points have more than
        :data:`INDEXED_HEAP_MIN_DEGREE` neighbours on average: in Environment 2's grid
        (degree 4) a point's cost improves several times before it is expanded, and a
        lazy heap pops 0.3-0.45 stale entries an expansion (the indexed one: 6-16 %
        faster at m = 1); Environment 1's arcs (degree 2) leave none, and there the
        index's upkeep made it 9 % slower."""
        n = self.indptr.shape[0] - 1
        return n > 0 and int(self.indptr[-1]) / n > INDEXED_HEAP_MIN_DEGREE

    @cached_property
    def chains(self) -> tuple[np.ndarray, ...] | None:
        """The graph's junctions and chains (:func:`kernels.chain_decomposition`) where at
        least :data:`CHAIN_MIN_SHARE` of the points have two neighbours (Environment 1's
        arcs); ``None`` elsewhere. Exact searches then cross a chain in one step."""
        from crplan.planners import kernels

        n = self.indptr.shape[0] - 1
        if n == 0 or np.mean(np.diff(self.indptr) == 2) < CHAIN_MIN_SHARE:
            return None
        return tuple(kernels.chain_decomposition(self.indptr, self.nbr, self.eid))

    def to_search(self, index: int) -> int:
        return int(index) if self.rank is None else int(self.rank[index])

    def per_point(self, values: np.ndarray) -> np.ndarray:
        """An array over environment points, in search order."""
        arr = values if self.order is None else values[self.order]
        return np.ascontiguousarray(arr)

    @cached_property
    def coords(self) -> np.ndarray:
        """Motor coordinates (Environment 2: one point per coordinate pair)."""
        return self.per_point(self.env.motor1_first_coordinates)

    @cached_property
    def landmarks(self) -> np.ndarray:
        lm = self.env.hop_landmarks
        return np.ascontiguousarray(lm if self.order is None else lm[:, self.order])


_SEARCH_GRAPHS: weakref.WeakKeyDictionary[Environment, SearchGraph] = weakref.WeakKeyDictionary()
_LOCK = threading.Lock()


def search_graph(env: Environment) -> SearchGraph:
    """The environment's :class:`SearchGraph`, built on first use."""
    with _LOCK:
        graph = _SEARCH_GRAPHS.get(env)
        if graph is None:
            graph = _SEARCH_GRAPHS[env] = SearchGraph.of(env)
        return graph


def prepare_search(env: Environment) -> None:
    """Build what the compiled searches of ``env`` use (otherwise built by the first
    search): its :class:`SearchGraph` with its chains, the hop bounds in search order,
    the edge facts the heuristics use, and the compiled kernels themselves (loaded from
    numba's cache)."""
    graph = search_graph(env)
    if env.kind == 2:
        graph.coords  # noqa: B018 -- cached on first use
        env.move_length_prefix  # noqa: B018
    else:
        graph.landmarks  # noqa: B018
    graph.chains  # noqa: B018
    env.planar_edges  # noqa: B018
    env.longest_edge  # noqa: B018
    env.shortest_edge  # noqa: B018
    from crplan.planners import kernels

    if env.n_points <= kernels.MAX_POINTS:
        up = env.straight_up
        bound = Bound(1.0, 1.0, 0.0, env.shortest_edge)  # a valid bound for lengths
        for reopen in (True, False):  # the exact kernel (chains, where any) and the other
            fast_best_first(env.edge_lengths(), env, up, up, bound=bound, reopen=reopen)


def fast_best_first(
    edge_weight: np.ndarray,
    env: Environment,
    start: int,
    goal: int,
    *,
    target: np.ndarray | None = None,
    bound: Bound | None = None,
    heuristic: np.ndarray | None = None,
    reopen: bool = True,
    planar: bool = False,
) -> tuple[list[int], float, int]:
    """The compiled twin of :func:`best_first` (same semantics, same tie-breaking).

    The heuristic is ``heuristic[n]`` when given, else the :class:`Bound` (none: 0), with
    ``e`` the Euclidean distance or, with ``planar`` (allowed where
    :attr:`Environment.planar_edges`), the larger ``sqrt((|dx| + |dy|)^2 + dz^2)``.
    An exact search (``reopen``, toward the goal's own point, with a :class:`Bound`) on a
    graph with :attr:`SearchGraph.chains` runs on its junctions
    (:func:`kernels.chain_astar`): the same optimum; ``expansions`` then counts junctions.
    """
    from crplan.planners import kernels

    if env.n_points > kernels.MAX_POINTS:
        raise ParameterError(f"environment of {env.n_points} points: the compiled search "
                             f"handles at most {kernels.MAX_POINTS}; use compiled=False")
    if planar and not env.planar_edges:
        raise ParameterError("planar heuristic: this environment has edges that move x and y "
                             "together; expected planar=False")
    start, goal = env.check_index(start, "start"), env.check_index(goal, "goal")
    graph = search_graph(env)
    tgt = env.points[goal] if target is None else np.asarray(target, dtype=float)
    a, b, c, d = bound or Bound(0.0, 0.0, 0.0, 0.0)
    coords, landmarks, rows = _NO_COORDS, _NO_LANDMARKS, _NO_ROWS
    if (c > 0 or d > 0) and heuristic is None:
        if env.kind == 2:  # one point per motor coordinate: Manhattan hops are exact
            coords = graph.coords
            if env.move_length_prefix is not None:
                rows = env.move_length_prefix
        else:
            landmarks = graph.landmarks
    harr = _NO_HEURISTIC if heuristic is None else graph.per_point(
        np.asarray(heuristic, dtype=float))
    weight = np.ascontiguousarray(edge_weight, dtype=float)
    s, t = graph.to_search(start), graph.to_search(goal)
    space = _workspace(env.n_points)
    chains = graph.chains if (reopen and heuristic is None and target is None
                              and coords is _NO_COORDS) else None

    def run() -> tuple[np.ndarray, float, int, bool]:
        if chains is not None:  # exact search on the junctions
            (junction, chain_of, chain_pos, chain_a, chain_b, node_ptr, nodes, edge_ptr,
             edge_ids) = chains
            return kernels.chain_astar(
                graph.indptr, graph.nbr, graph.eid, weight, graph.points, s, t, float(a),
                float(b), float(c), float(d), landmarks, planar, junction, chain_of,
                chain_pos, chain_a, chain_b, node_ptr, nodes, edge_ptr, edge_ids, space.g,
                space.parent, space.via, space.closed, space.touched, space.heap_keys,
                space.heap_tags)
        return kernels.astar(
            graph.indptr, graph.nbr, graph.eid, weight, graph.points, s, t, tgt, float(a),
            float(b), float(c), float(d), coords, harr, reopen, landmarks, planar, rows,
            space.g, space.parent, space.closed, space.touched, space.heap_keys,
            space.heap_tags, space.pos if graph.indexed_heap else _NO_POS)

    while True:
        path, cost, expansions, complete = run()
        if complete:
            break
        space.grow_heap()
    if cost < 0:
        raise NoPath(f"goal {goal} is not reachable from start {start} in Environment {env.kind}")
    if graph.order is not None:
        path = graph.order[path]
    return path.tolist(), float(cost), int(expansions)


_NO_COORDS = np.zeros((0, 2), dtype=np.int32)
_NO_LANDMARKS = np.zeros((0, 0), dtype=np.int32)
_NO_HEURISTIC = np.zeros(0)
_NO_ROWS = np.zeros((0, 1, 1))
_NO_ROWS.flags.writeable = False  # the same array type as the tables: one compiled kernel
_NO_POS = np.zeros(0, dtype=np.int32)
_WORKSPACES = threading.local()
#: Heap entries a new workspace holds; a search that needs more reruns with 4x as many.
HEAP_START = 4096


class _Workspace:
    """Per-thread search arrays of length N, reused across calls (the kernel restores
    them), so a search costs what it touches, not what the environment holds."""

    def __init__(self, n: int) -> None:
        self.g = np.full(n, np.inf)
        self.parent = np.full(n, -1, dtype=np.int32)
        self.closed = np.zeros(n, dtype=np.bool_)
        self.touched = np.empty(n, dtype=np.int32)
        self.heap_keys = np.empty(HEAP_START)
        self.heap_tags = np.empty(HEAP_START, dtype=np.int64)
        self._pos: np.ndarray | None = None
        self._via: np.ndarray | None = None

    @property
    def via(self) -> np.ndarray:
        """How each point was reached (the chain search's workspace); made on first use."""
        if self._via is None:
            self._via = self._minus_ones()
        return self._via

    @property
    def pos(self) -> np.ndarray:
        """Heap slot of each point (-1: none), for the indexed heap; made on first use."""
        if self._pos is None:
            self._pos = self._minus_ones()
        return self._pos

    def _minus_ones(self) -> np.ndarray:
        return np.full(self.g.size, -1, dtype=np.int32)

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
