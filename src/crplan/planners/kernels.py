"""Compiled search kernels (numba): one A* on a workspace's CSR arrays, and its twin that
crosses chains of two-neighbour points in one step.

Both take their arrays grouped in three structures: the :class:`Graph` (CSR adjacency
and points, in search order), the :class:`Estimate` (the heuristic, built by
:mod:`crplan.planners.graph_search` from the objective's bound and the workspace's hop
bound) and the :class:`Scratch` (per-thread work arrays and the heap). The heuristic is
one function, :func:`estimate`::

    h(n) = max(straight * e(n), length * e(n) + move * hops(n), least * hops(n)[,
               move * hops(n) + row-aware move lengths])

with ``e(n) = |p_n - target|`` (Euclidean, or with ``planar`` the larger norm
``sqrt((|dx| + |dy|)^2 + dz^2)``) and ``hops(n)`` a lower bound on the moves to the goal
(the workspace's :class:`~crplan.geometry.workspace.HopBound`), or an explicit array.
Ties in priority go first-in, first-out, as the paper's A* needs: a heap entry orders by
(key, push sequence), the sequence and the point packed in one int64.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from llvmlite import ir
from numba import njit, types
from numba.core import cgutils
from numba.extending import intrinsic

_NODE_BITS = 24  # a heap entry packs (push sequence << 24 | node): up to 16,777,215 points
_NODE_MASK = (1 << _NODE_BITS) - 1
MAX_POINTS = _NODE_MASK

#: :attr:`Estimate.hop_mode` values.
NO_HOPS, COORDINATE_HOPS, LANDMARK_HOPS = 0, 1, 2


class Graph(NamedTuple):
    """A workspace's graph in search order: CSR ``indptr``, neighbours ``nbr``, the edge
    id ``eid`` of each neighbour slot (int32 arrays) and the points (N, 3)."""

    indptr: np.ndarray
    nbr: np.ndarray
    eid: np.ndarray
    points: np.ndarray


class Coefficients(NamedTuple):
    """The scalars of a search's heuristic (see :class:`Estimate`)."""

    tx: float
    ty: float
    tz: float
    straight: float
    length: float
    move: float
    least: float
    planar: bool
    hop_mode: int
    row_mid: int
    axis_i: float
    axis_j: float


class Estimate(NamedTuple):
    """The heuristic of one search, as the kernels read it (see :func:`estimate`).

    In ``coefficients``: every edge costs at least ``length * its length + move`` and at
    least ``least``; a path costs at least ``straight`` per mm of the distance ``e`` from
    its start to the target ``(tx, ty, tz)``. ``values`` (length N, else empty)
    replaces all of it by an explicit array. ``hop_mode`` says what ``hop_table`` holds:
    coordinates (N, 2), with the goal's in ``goal_hops``, or landmark hop distances
    (L, N), with the goal's in ``goal_hops``. ``move_lengths`` (2, W, W; empty: none) are
    the row-aware move lengths of coordinate hops, ``row_mid`` their axis row and
    ``axis_i``, ``axis_j`` the goal's entries on the axis.
    """

    coefficients: Coefficients
    values: np.ndarray
    hop_table: np.ndarray
    goal_hops: np.ndarray
    move_lengths: np.ndarray


class Scratch(NamedTuple):
    """Per-thread work arrays of length N, restored by every kernel before it returns
    (so a search costs what it touches): ``g`` (inf), ``parent`` (-1), ``via`` (-1, the
    chain search's), ``closed`` (False), ``touched``, and ``pos`` (-1; empty: the heap is
    not indexed); the heap's ``keys`` and ``tags``."""

    g: np.ndarray
    parent: np.ndarray
    via: np.ndarray
    closed: np.ndarray
    touched: np.ndarray
    pos: np.ndarray
    keys: np.ndarray
    tags: np.ndarray


class Chains(NamedTuple):
    """A graph split into junctions and chains (:func:`chain_decomposition`)."""

    junction: np.ndarray
    chain_of: np.ndarray
    chain_pos: np.ndarray
    chain_a: np.ndarray
    chain_b: np.ndarray
    node_ptr: np.ndarray
    nodes: np.ndarray
    edge_ptr: np.ndarray
    edges: np.ndarray


@intrinsic
def prefetch(typingctx, arr, index):  # type: ignore[no-untyped-def]
    """Ask the CPU to bring ``arr[index]`` into its caches (LLVM's ``prefetch``: never
    faults, returns nothing)."""
    sig = types.void(arr, index)

    def codegen(context, builder, signature, args):  # type: ignore[no-untyped-def]
        array_type = signature.args[0]
        array = context.make_array(array_type)(context, builder, args[0])
        ptr = cgutils.get_item_pointer(context, builder, array_type, array, [args[1]],
                                       wraparound=False)
        byte_ptr = builder.bitcast(ptr, ir.IntType(8).as_pointer())
        i32 = ir.IntType(32)
        fn = cgutils.get_or_insert_function(
            builder.module, ir.FunctionType(ir.VoidType(), [byte_ptr.type, i32, i32, i32]),
            "llvm.prefetch.p0")
        # read, keep in all cache levels, data
        builder.call(fn, [byte_ptr, ir.Constant(i32, 0), ir.Constant(i32, 3),
                          ir.Constant(i32, 1)])
        return context.get_dummy_value()

    return sig, codegen


# ------------------------------------------------------------------------- the heap
@njit(cache=True, inline="always")
def _heap_pop(keys, tags, size):  # type: ignore[no-untyped-def]
    """Remove the smallest entry of a lazy heap; returns ``(its point, new size)``, with
    ``keys[size]`` kept at +inf (a missing right child never wins, so the choice of child
    needs no branch)."""
    u = tags[0] & _NODE_MASK
    size -= 1
    key = keys[size]
    tag = tags[size]
    keys[size] = np.inf
    i = 0
    while True:
        left = 2 * i + 1
        if left >= size:
            break
        right = left + 1
        kl = keys[left]
        kr = keys[right]
        rl = (kr < kl) | ((kr == kl) & (tags[right] < tags[left]))
        best = left + np.int64(rl)
        kb = keys[best]
        if key < kb or (key == kb and tag < tags[best]):
            break
        keys[i] = kb
        tags[i] = tags[best]
        i = best
    keys[i] = key
    tags[i] = tag
    return u, size


@njit(cache=True, inline="always")
def _heap_push(keys, tags, size, key, tag):  # type: ignore[no-untyped-def]
    """Add ``(key, tag)`` to a lazy heap; returns the new size (``keys[size]`` +inf)."""
    i = size
    while i > 0:
        p = (i - 1) >> 1
        if keys[p] < key or (keys[p] == key and tags[p] < tag):
            break
        keys[i] = keys[p]
        tags[i] = tags[p]
        i = p
    keys[i] = key
    tags[i] = tag
    keys[size + 1] = np.inf
    return size + 1


# ------------------------------------------------------------------------ the heuristic
@njit(cache=True, inline="always")
def estimate(v, points, target, coef, planar, hop_mode, hop_table, goal_hops, rows,  # type: ignore[no-untyped-def]
             row_axis):
    """The bound part of the heuristic at point ``v`` (see the module's docstring and
    :class:`Estimate`): ``target`` is ``(tx, ty, tz)``, ``coef`` ``(straight, length,
    move, least)``, ``row_axis`` ``(row_mid, axis_i, axis_j)``; explicit values are the
    caller's. Used by the chain search and :func:`estimate_all`; :func:`astar` writes the
    same terms out (see its docstring)."""
    a, b, c, d = coef
    dx = points[v, 0] - target[0]
    dy = points[v, 1] - target[1]
    dz = points[v, 2] - target[2]
    if planar:
        dxy = abs(dx) + abs(dy)
        e = np.sqrt(dxy * dxy + dz * dz)
    else:
        e = np.sqrt(dx * dx + dy * dy + dz * dz)
    h = a * e
    if hop_mode != NO_HOPS:
        if hop_mode == COORDINATE_HOPS:
            hops = abs(hop_table[v, 0] - goal_hops[0]) + abs(hop_table[v, 1] - goal_hops[1])
        else:  # landmarks: |hops(L, v) - hops(L, goal)| <= hops(v, goal)
            hops = 0
            for q in range(goal_hops.shape[0]):
                dq = abs(hop_table[q, v] - goal_hops[q])
                if dq > hops:
                    hops = dq
        h2 = b * e + c * hops
        if h2 > h:
            h = h2
        h3 = d * hops
        if h3 > h:
            h = h3
        if rows.shape[0] > 0:  # each motor's moves in the rows they must cross
            h4 = (c * hops
                  + _row_lengths(rows, row_axis[0], row_axis[1], b, d, hop_table[v, 0],
                                 hop_table[v, 1], goal_hops[0], goal_hops[1], 0)
                  + _row_lengths(rows, row_axis[0], row_axis[2], b, d, hop_table[v, 1],
                                 hop_table[v, 0], goal_hops[1], goal_hops[0], 1))
            if h4 > h:
                h = h4
    return h


@njit(cache=True, inline="always")
def _row_lengths(rows, mid, axis_length, b, d, mine, other, goal, goal_other, axis):  # type: ignore[no-untyped-def]
    """A bound on the cost of the moves of motor ``axis + 1`` to the goal: by their
    lengths in the row nearest the axis between the point's row and the goal's, unless
    the path leaves that range of rows -- two more moves (``2 least``), and then the
    axis's lengths."""
    lo = min(other, goal_other)
    hi = max(other, goal_other)
    r = 0 if lo <= 0 <= hi else (lo if lo > 0 else hi)
    r += mid
    box = b * abs(rows[axis, r, mine + mid] - rows[axis, r, goal + mid])
    out = b * abs(rows[axis, mid, mine + mid] - axis_length) + 2.0 * d
    return box if box < out else out


@njit(cache=True)
def estimate_all(est, points):  # type: ignore[no-untyped-def]
    """The heuristic at every point (the plain-Python search's array)."""
    co, values, hop_table, goal_hops, rows = est
    if values.shape[0] > 0:
        return values.copy()
    tx, ty, tz, a, b, c, d, planar, hop_mode, row_mid, axis_i, axis_j = co
    out = np.empty(points.shape[0])
    for v in range(points.shape[0]):
        out[v] = estimate(v, points, (tx, ty, tz), (a, b, c, d), planar, hop_mode, hop_table,
                          goal_hops, rows, (row_mid, axis_i, axis_j))
    return out


# ------------------------------------------------------------------------- searches
@njit(cache=True)
def astar(graph, weight, start, goal, est, reopen, scratch):  # type: ignore[no-untyped-def]
    """A* from ``start`` to ``goal``; returns ``(path, cost, expansions, complete)``.

    ``cost < 0`` when the goal is unreachable. ``reopen=False`` is the classic closed
    list that never reopens a point (the paper's A*). When the heap is full the search
    stops with ``complete = False`` and the caller reruns it with a larger one. With a
    non-empty ``scratch.pos`` the heap is indexed: an improved point's entry moves up
    instead of being pushed again, so no stale entry is ever popped (worth it where
    points improve several times before they are expanded: grids); else stale entries
    are skipped when popped. The entries, and so the order of expansion, are the same.

    Why this long: the heap and :func:`estimate` are written out in this loop, and every
    array and scalar is taken out of the structures before it, because calling numba
    helpers from this loop -- even these, inlined -- made it markedly slower at m = 1
    (the A/B measurements are in docs/decisions.md). The chain search calls the same
    helpers, where few expansions make them cheap.
    """
    indptr, nbr, eid, points = graph
    co, values, hop_table, goal_hops, rows = est
    g, parent, _, closed, touched, pos, keys, tags = scratch
    tx, ty, tz, a, b, c, d, planar, hop_mode, mid, axis_i, axis_j = co
    use_values = values.shape[0] > 0
    use_coords = hop_mode == COORDINATE_HOPS
    use_hops = hop_mode != NO_HOPS
    use_rows = use_coords and rows.shape[0] > 0
    goal_i = goal_hops[0] if use_coords else 0
    goal_j = goal_hops[1] if use_coords else 0
    n_lm = goal_hops.shape[0] if use_hops and not use_coords else 0
    leave = 2.0 * d  # two extra moves, to leave a row range and come back
    indexed = pos.shape[0] > 0
    flat_points = points.reshape(-1)
    n_points = g.shape[0]
    cap = keys.shape[0]
    g[start] = 0.0
    touched[0] = start
    n_touched = 1
    keys[0] = 0.0
    tags[0] = start
    if indexed:
        pos[start] = 0
    size = 1
    seq = 1
    expansions = 0
    cost = -1.0
    complete = cap >= 2  # the root and the sentinel
    if complete:
        keys[1] = np.inf
    while size > 0 and complete:
        # pop the smallest entry; sift the last one down from the root's hole
        u = tags[0] & _NODE_MASK
        if indexed:
            pos[u] = -1
        size -= 1
        key = keys[size]
        tag = tags[size]
        keys[size] = np.inf  # the sentinel past the end: a missing right child never wins
        i = 0
        while True:
            left = 2 * i + 1
            if left >= size:
                break
            right = left + 1
            kl = keys[left]
            kr = keys[right]
            rl = (kr < kl) | ((kr == kl) & (tags[right] < tags[left]))
            best = left + np.int64(rl)
            kb = keys[best]
            if key < kb or (key == kb and tag < tags[best]):
                break
            keys[i] = kb
            tags[i] = tags[best]
            if indexed:
                pos[tags[i] & _NODE_MASK] = i
            i = best
        keys[i] = key
        tags[i] = tag
        if indexed and size > 0:
            pos[tag & _NODE_MASK] = i
        if closed[u]:
            continue
        if size > 0:  # fetch the next point's arrays while this one is expanded
            nxt = tags[0] & _NODE_MASK
            prefetch(indptr, nxt)
            first = indptr[nxt]
            prefetch(nbr, first)
            prefetch(eid, first)
            prefetch(g, nxt)
            prefetch(flat_points, 3 * (nxt - 1 if nxt > 0 else 0))  # its arc neighbours
            prefetch(flat_points, 3 * (nxt + 1 if nxt + 1 < n_points else nxt) + 2)
        if u == goal:
            cost = g[u]
            break
        closed[u] = True
        expansions += 1
        gu = g[u]
        for k in range(indptr[u], indptr[u + 1]):
            v = nbr[k]
            if closed[v] and not reopen:
                continue
            cand = gu + weight[eid[k]]
            gv = g[v]
            if cand < gv:
                if gv == np.inf:
                    touched[n_touched] = v
                    n_touched += 1
                g[v] = cand
                parent[v] = u
                closed[v] = False
                # the heuristic: estimate(), written out
                if use_values:
                    h = values[v]
                else:
                    dx = points[v, 0] - tx
                    dy = points[v, 1] - ty
                    dz = points[v, 2] - tz
                    if planar:
                        dxy = abs(dx) + abs(dy)
                        e = np.sqrt(dxy * dxy + dz * dz)
                    else:
                        e = np.sqrt(dx * dx + dy * dy + dz * dz)
                    h = a * e
                    if use_hops:
                        if use_coords:
                            hops = (abs(hop_table[v, 0] - goal_i)
                                    + abs(hop_table[v, 1] - goal_j))
                        else:  # landmarks: |hops(L, v) - hops(L, goal)| <= hops(v, goal)
                            hops = 0
                            for q in range(n_lm):
                                dq = abs(hop_table[q, v] - goal_hops[q])
                                if dq > hops:
                                    hops = dq
                        h2 = b * e + c * hops
                        if h2 > h:
                            h = h2
                        h3 = d * hops
                        if h3 > h:
                            h = h3
                        if use_rows:  # each motor's moves in the rows they must cross
                            h4 = c * hops
                            vi = hop_table[v, 0]
                            vj = hop_table[v, 1]
                            lo = min(vj, goal_j)
                            hi = max(vj, goal_j)
                            r = 0 if lo <= 0 <= hi else (lo if lo > 0 else hi)
                            r += mid
                            box = b * abs(rows[0, r, vi + mid] - rows[0, r, goal_i + mid])
                            out = b * abs(rows[0, mid, vi + mid] - axis_i) + leave
                            h4 += box if box < out else out
                            lo = min(vi, goal_i)
                            hi = max(vi, goal_i)
                            r = 0 if lo <= 0 <= hi else (lo if lo > 0 else hi)
                            r += mid
                            box = b * abs(rows[1, r, vj + mid] - rows[1, r, goal_j + mid])
                            out = b * abs(rows[1, mid, vj + mid] - axis_j) + leave
                            h4 += box if box < out else out
                            if h4 > h:
                                h = h4
                if size + 1 >= cap:
                    complete = False
                    break
                # push: sift up from the new leaf (or, indexed, from the point's entry)
                kk = cand + h
                tg = (seq << _NODE_BITS) | v
                seq += 1
                i = size
                if indexed and pos[v] >= 0:
                    i = pos[v]
                while i > 0:
                    p = (i - 1) >> 1
                    if keys[p] < kk or (keys[p] == kk and tags[p] < tg):
                        break
                    keys[i] = keys[p]
                    tags[i] = tags[p]
                    if indexed:
                        pos[tags[i] & _NODE_MASK] = i
                    i = p
                keys[i] = kk
                tags[i] = tg
                if indexed:
                    if pos[v] < 0:
                        size += 1
                        keys[size] = np.inf
                    pos[v] = i
                else:
                    size += 1
                    keys[size] = np.inf
    path = tree_path(parent, start, goal, cost >= 0)
    _restore(scratch, n_touched, indexed, False)
    return path, cost, expansions, complete


@njit(cache=True, inline="always")
def tree_path(parent, start, goal, found):  # type: ignore[no-untyped-def]
    """The path ``start -> goal`` from parent pointers (empty when not ``found``): the one
    path reconstruction of the searches (this module's, and the whole-body search's over
    its store's slots). A chain of parents longer than ``parent`` (a loop: a bug) gives
    ``[-1]``, never a hang: :func:`checked_path` raises for it."""
    length = 0
    if found:
        node = goal
        length = 1
        while node != start:
            node = parent[node]
            length += 1
            if length > parent.shape[0]:
                return np.full(1, -1, dtype=np.int64)
    path = np.empty(length, dtype=np.int64)
    node = goal
    for k in range(length - 1, -1, -1):
        path[k] = node
        node = parent[node]
    return path


def checked_path(path: np.ndarray, what: str) -> np.ndarray:
    """``path`` from :func:`tree_path`, or a ``RuntimeError`` where its parents looped."""
    if path.size and path[0] < 0:
        raise RuntimeError(f"{what}: the search tree's parents loop without reaching the "
                           f"start (a bug: report it)")
    return path


@njit(cache=True, inline="always")
def _restore(scratch, n_touched, indexed, chained):  # type: ignore[no-untyped-def]
    """Put the work arrays back as they were for the points a search touched (``pos``
    where the heap was indexed, ``via`` after a chain search)."""
    g, parent, via, closed, touched, pos, _, _ = scratch
    for k in range(n_touched):
        t = touched[k]
        g[t] = np.inf
        parent[t] = -1
        closed[t] = False
        if chained:
            via[t] = -1
        if indexed:
            pos[t] = -1


# --------------------------------------------------------------------------- chains
@njit(cache=True)
def _walk_chains(u, graph, chains, counts):  # type: ignore[no-untyped-def]
    """Walk every chain that leaves junction ``u`` and is not walked yet; ``counts``
    holds (chains, chain points, chain edges) so far and is updated."""
    indptr, nbr, eid, _ = graph
    junction, chain_of, chain_pos = chains.junction, chains.chain_of, chains.chain_pos
    n_chains, n_nodes, n_edges = counts[0], counts[1], counts[2]
    for k in range(indptr[u], indptr[u + 1]):
        v = nbr[k]
        if junction[v] or chain_of[v] >= 0:
            continue  # a direct edge, or a chain already walked from its other end
        chains.chain_a[n_chains] = u
        chains.edges[n_edges] = eid[k]
        n_edges += 1
        came = eid[k]
        cur = v
        position = 0
        while not junction[cur]:
            chain_of[cur] = n_chains
            chain_pos[cur] = position
            position += 1
            chains.nodes[n_nodes] = cur
            n_nodes += 1
            nxt = indptr[cur]
            if eid[nxt] == came:
                nxt += 1
            came = eid[nxt]
            chains.edges[n_edges] = came
            n_edges += 1
            cur = nbr[nxt]
        chains.chain_b[n_chains] = cur
        n_chains += 1
        chains.node_ptr[n_chains] = n_nodes
        chains.edge_ptr[n_chains] = n_edges
    counts[0] = n_chains
    counts[1] = n_nodes
    counts[2] = n_edges


@njit(cache=True)
def chain_decomposition(graph):  # type: ignore[no-untyped-def]
    """Split a graph into junctions (degree other than 2) and the chains of degree-2
    points between them.

    Returns a :class:`Chains`: chain ``c`` runs from junction ``chain_a[c]`` through the
    points ``nodes[node_ptr[c]:node_ptr[c + 1]]`` (in order) to junction ``chain_b[c]``
    along the edges ``edges[edge_ptr[c]:edge_ptr[c + 1]]`` (one more than its points); a
    point's ``chain_of`` is its chain (-1: a junction) and ``chain_pos`` its place in it.
    A cycle of degree-2 points only gets one of them made a junction.
    """
    indptr = graph.indptr
    n = indptr.shape[0] - 1
    junction = np.zeros(n, dtype=np.bool_)
    for u in range(n):
        junction[u] = indptr[u + 1] - indptr[u] != 2
    n_slots = indptr[n]
    work = Chains(junction, np.full(n, -1, dtype=np.int32), np.full(n, -1, dtype=np.int32),
                  np.empty(n_slots + 1, dtype=np.int32), np.empty(n_slots + 1, dtype=np.int32),
                  np.zeros(n_slots + 2, dtype=np.int64), np.empty(n, dtype=np.int32),
                  np.zeros(n_slots + 2, dtype=np.int64), np.empty(n_slots + 1, dtype=np.int32))
    counts = np.zeros(3, dtype=np.int64)
    for u in range(n):
        if junction[u]:
            _walk_chains(u, graph, work, counts)
    for u in range(n):  # a cycle without junctions: make one of its points one
        if not junction[u] and work.chain_of[u] < 0:
            junction[u] = True
            _walk_chains(u, graph, work, counts)
    n_chains, n_nodes, n_edges = counts[0], counts[1], counts[2]
    return Chains(junction, work.chain_of, work.chain_pos, work.chain_a[:n_chains].copy(),
                  work.chain_b[:n_chains].copy(), work.node_ptr[:n_chains + 1].copy(),
                  work.nodes[:n_nodes].copy(), work.edge_ptr[:n_chains + 1].copy(),
                  work.edges[:n_edges].copy())


@njit(cache=True, inline="always")
def _chain_sum(weight, edges, first, last):  # type: ignore[no-untyped-def]
    """Sum of ``weight`` over ``edges[first:last]``, in order."""
    total = 0.0
    for q in range(first, last):
        total += weight[edges[q]]
    return total


@njit(cache=True)
def _start_seeds(chains, weight, start, goal):  # type: ignore[no-untyped-def]
    """The chain search's first relaxations: the start itself, or the two ends of its
    chain (and the goal, if it lies on the same chain). Rows: point, cost, parent, via."""
    junction, chain_of, chain_pos, chain_a, chain_b, node_ptr, nodes, edge_ptr, edges = chains
    seeds = np.empty((3, 4), dtype=np.float64)
    if junction[start] or start == goal:
        seeds[0, 0] = start
        seeds[0, 1] = 0.0
        seeds[0, 2] = -1
        seeds[0, 3] = -1
        return seeds[:1]
    ch = chain_of[start]
    p = chain_pos[start]
    e0 = edge_ptr[ch]
    e1 = edge_ptr[ch + 1]
    # backward: the edges before the start, reversed
    seeds[0, 0] = chain_a[ch]
    seeds[0, 1] = _chain_sum(weight, edges, e0, e0 + p + 1)
    seeds[0, 2] = start
    seeds[0, 3] = 2 * ch + 1
    seeds[1, 0] = chain_b[ch]
    seeds[1, 1] = _chain_sum(weight, edges, e0 + p + 1, e1)
    seeds[1, 2] = start
    seeds[1, 3] = 2 * ch
    if chain_of[goal] != ch:
        return seeds[:2]
    goal_pos = chain_pos[goal]
    seeds[2, 0] = goal
    if goal_pos > p:
        seeds[2, 1] = _chain_sum(weight, edges, e0 + p + 1, e0 + goal_pos + 1)
        seeds[2, 3] = 2 * ch
    else:
        seeds[2, 1] = _chain_sum(weight, edges, e0 + goal_pos + 1, e0 + p + 1)
        seeds[2, 3] = 2 * ch + 1
    seeds[2, 2] = start
    return seeds


@njit(cache=True)
def chain_astar(graph, chains, weight, start, goal, est, scratch):  # type: ignore[no-untyped-def]
    """The exact A* of :func:`astar` (admissible, consistent heuristic, reopening) on the
    junctions only: a chain of degree-2 points is crossed in one step, its cost summed
    along it -- where nearly every point has two neighbours (Environment 1's arcs) the
    search then expands a few hundred junctions instead of tens of thousands of points.
    Start and goal may lie inside chains. Same return value as :func:`astar` (expansions
    count junctions); ``scratch.via`` records how a point was reached (``2 * chain +
    direction``, -1 for a direct edge). The heap is the lazy one.

    Why this long: a chain's relaxation (its far end, and the goal when it lies on it)
    stays in the loop, for the reason :func:`astar` gives: a helper there would be handed
    the chain arrays on every neighbour; the seeding before the loop shares the loop's
    heap and work arrays.
    """
    junction, chain_of, chain_pos, chain_a, chain_b, node_ptr, nodes, edge_ptr, edges = chains
    indptr, nbr, eid, points = graph
    co, values, hop_table, goal_hops, rows = est
    use_values = values.shape[0] > 0
    tx, ty, tz, a, b, c, d, planar, hop_mode, row_mid, axis_i, axis_j = co
    target, coef, row_axis = (tx, ty, tz), (a, b, c, d), (row_mid, axis_i, axis_j)
    g, parent, via, closed, touched, _, keys, tags = scratch
    cap = keys.shape[0]
    size = 0
    seq = 0
    if cap > 0:
        keys[0] = np.inf  # the sentinel (see _heap_pop)
    g[start] = 0.0
    touched[0] = start
    n_touched = 1
    complete = True
    seeds = _start_seeds(chains, weight, start, goal)
    for q in range(seeds.shape[0]):
        x = np.int64(seeds[q, 0])
        cand = seeds[q, 1]
        if x != start:
            if cand >= g[x]:
                continue
            if g[x] == np.inf:
                touched[n_touched] = x
                n_touched += 1
            g[x] = cand
            parent[x] = np.int64(seeds[q, 2])
            via[x] = np.int64(seeds[q, 3])
        if size + 1 >= cap:
            complete = False
            break
        h = values[x] if use_values else estimate(x, points, target, coef, planar, hop_mode,
                                                  hop_table, goal_hops, rows, row_axis)
        size = _heap_push(keys, tags, size, cand + h, (seq << _NODE_BITS) | x)
        seq += 1
    expansions = 0
    cost = -1.0
    goal_chain = chain_of[goal]
    goal_pos = chain_pos[goal]
    while size > 0 and complete:
        u, size = _heap_pop(keys, tags, size)
        if closed[u]:
            continue
        if u == goal:
            cost = g[u]
            break
        closed[u] = True
        expansions += 1
        gu = g[u]
        for k in range(indptr[u], indptr[u + 1]):
            v = nbr[k]
            n_out = 1
            far, far_cost, far_via = v, gu + weight[eid[k]], -1
            goal_cost = np.inf
            if not junction[v]:
                ch = chain_of[v]
                e0 = edge_ptr[ch]
                e1 = edge_ptr[ch + 1]
                forward = eid[k] == edges[e0]
                far = chain_b[ch] if forward else chain_a[ch]
                far_cost = gu + _chain_sum(weight, edges, e0, e1)
                far_via = 2 * ch + (0 if forward else 1)
                if goal_chain == ch:
                    if forward:
                        goal_cost = gu + _chain_sum(weight, edges, e0,
                                                    e0 + goal_pos + 1)
                    else:
                        goal_cost = gu + _chain_sum(weight, edges, e0 + goal_pos + 1,
                                                    e1)
                    n_out = 2
            for o in range(n_out):
                x = far if o == 0 else goal
                cand = far_cost if o == 0 else goal_cost
                if x == u or cand >= g[x]:
                    continue
                if g[x] == np.inf:
                    touched[n_touched] = x
                    n_touched += 1
                g[x] = cand
                parent[x] = u
                via[x] = far_via
                closed[x] = False
                if size + 1 >= cap:
                    complete = False
                    break
                h = values[x] if use_values else estimate(
                    x, points, target, coef, planar, hop_mode, hop_table, goal_hops, rows,
                    row_axis)
                size = _heap_push(keys, tags, size, cand + h, (seq << _NODE_BITS) | x)
                seq += 1
            if not complete:
                break
    path = _chain_path(chains, parent, via, start, goal, cost >= 0)
    _restore(scratch, n_touched, False, True)
    return path, cost, expansions, complete


@njit(cache=True)
def _chain_path(chains, parent, via, start, goal, found):  # type: ignore[no-untyped-def]
    """The chain search's path: each step back to a parent walks the chain it came along
    (two sweeps: count, then fill)."""
    junction, chain_of, chain_pos, chain_a, chain_b, node_ptr, nodes, edge_ptr, edges = chains
    length = 0
    path = np.empty(0, dtype=np.int64)
    w = 0
    for sweep in range(2):
        if not found:
            break
        if sweep == 1:
            path = np.empty(length, dtype=np.int64)
            w = length - 1
            path[w] = goal
        node = goal
        length_here = 1
        while node != start:
            up = parent[node]
            how = via[node]
            if how >= 0:
                ch = how >> 1
                forward = (how & 1) == 0
                count = node_ptr[ch + 1] - node_ptr[ch]
                # positions on the chain: its ends are -1 (chain_a) and count (chain_b)
                if chain_of[node] == ch:
                    hi = chain_pos[node]
                else:
                    hi = count if forward else -1
                if chain_of[up] == ch:
                    lo = chain_pos[up]
                else:
                    lo = -1 if forward else count
                step = -1 if forward else 1
                q = hi + step
                while q != lo:
                    if sweep == 1:
                        w -= 1
                        path[w] = nodes[node_ptr[ch] + q]
                    length_here += 1
                    q += step
            if sweep == 1:
                w -= 1
                path[w] = up
            length_here += 1
            node = up
        length = length_here
    return path
