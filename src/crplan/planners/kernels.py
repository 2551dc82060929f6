"""Compiled search kernels (numba) on an environment's CSR arrays.

One A* kernel serves the paper's A* (inadmissible terminal heuristic, no reopening) and
the exact planner (admissible, consistent heuristic). The heuristic is

    h(n) = max(a * e(n), b * e(n) + c * hops(n), d * hops(n))

with ``e(n) = |p_n - target|`` (Euclidean, or with ``planar`` the larger norm
``sqrt((|dx| + |dy|)^2 + dz^2)``) and ``hops(n)`` a lower bound on the number of edges to
the goal (``|i_n - i_goal| + |j_n - j_goal|`` in motor coordinates, exact in Environment
2, or the landmark bound) -- in Environment 2 also the row-aware ``c hops + L_1 + L_2``
of :func:`crplan.planners.optimal.heuristic_coefficients` -- or an explicit array. Ties
in priority go first-in, first-out, as the paper's A* needs.
"""

from __future__ import annotations

import numpy as np
from llvmlite import ir
from numba import njit, types
from numba.core import cgutils
from numba.extending import intrinsic

_NODE_BITS = 24  # a heap entry packs (push sequence << 24 | node): up to 16,777,215 points
_NODE_MASK = (1 << _NODE_BITS) - 1
MAX_POINTS = _NODE_MASK


@intrinsic
def _prefetch(typingctx, arr, index):  # type: ignore[no-untyped-def]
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


@njit(cache=True, inline="always")
def _heap_pop(keys, tags, size):
    """Remove the smallest entry of a lazy heap; returns ``(its point, new size)``, with
    ``keys[size]`` kept at +inf (the same heap as :func:`astar` writes out)."""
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
def _heap_push(keys, tags, size, key, tag):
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


@njit(cache=True)
def astar(indptr, nbr, eid, weight, points, start, goal, target, a, b, c, d, coords, harr,
          reopen, landmarks, planar, rows, g, parent, closed, touched, heap_keys,
          heap_tags, pos):
    """A* from ``start`` to ``goal``; returns ``(path, cost, expansions, complete)``.

    ``cost < 0`` when the goal is unreachable. ``g`` (inf), ``parent`` (-1), ``closed``
    (False) and ``touched`` are workspaces of length N, restored before returning, so a
    call costs O(points touched), not O(N). The heap lives in ``heap_keys`` and
    ``heap_tags``; when they are full the search stops with ``complete = False`` and the
    caller reruns it with larger ones. (Arrays are never reallocated inside the loop:
    numba then keeps their data pointers in registers -- about 3x faster.)

    A heap entry orders by (key, push sequence), the sequence and the point packed in one
    int64, so ties go first in, first out. ``keys[size]`` is kept at +inf, so a missing
    right child never wins and the choice of child needs no branch (0-14 % faster). The
    heap is written out here, not called as :func:`_heap_pop` and :func:`_heap_push`: through
    such helpers (inlined or not) this loop measured 1.33x slower at m = 1.

    With ``pos`` (length N, -1) the heap is indexed: a point's entry is moved up when its
    cost improves instead of pushed again, so no stale entry is ever popped -- worth it
    where points are improved several times before they are expanded (grids); with an
    empty ``pos`` stale entries are skipped when popped. The entries, and so the order
    of expansion, are the same either way: the live entry of a point is its latest push.
    """
    use_harr = harr.shape[0] > 0
    use_hops = c > 0.0 or d > 0.0
    use_coords = use_hops and coords.shape[0] > 0
    n_lm = landmarks.shape[0] if use_hops and not use_coords else 0
    goal_i = coords[goal, 0] if use_coords else 0
    goal_j = coords[goal, 1] if use_coords else 0
    use_rows = use_coords and rows.shape[0] > 0
    mid = (rows.shape[1] - 1) // 2 if use_rows else 0  # K: the axis's row in the tables
    axis_i = rows[0, mid, goal_i + mid] if use_rows else 0.0
    axis_j = rows[1, mid, goal_j + mid] if use_rows else 0.0
    leave = 2.0 * d  # two extra moves, to leave a row range and come back
    lm_goal = np.zeros(max(n_lm, 1), dtype=np.int64)
    for q in range(n_lm):
        lm_goal[q] = landmarks[q, goal]
    tx, ty, tz = target[0], target[1], target[2]
    indexed = pos.shape[0] > 0
    keys = heap_keys
    flat_points = points.reshape(-1)
    n_points = g.shape[0]
    tags = heap_tags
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
        if size > 0:
            # the new top is almost always the next point expanded: start fetching its
            # arrays now, so they arrive while this one is expanded (1.1-1.5x at m = 1)
            nxt = tags[0] & _NODE_MASK
            _prefetch(indptr, nxt)
            first = indptr[nxt]
            _prefetch(nbr, first)
            _prefetch(eid, first)
            _prefetch(g, nxt)
            _prefetch(flat_points, 3 * (nxt - 1 if nxt > 0 else 0))  # its arc neighbours
            _prefetch(flat_points, 3 * (nxt + 1 if nxt + 1 < n_points else nxt) + 2)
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
                # the heuristic: an array, or max(a e, b e + c hops) with e = |p_v - target|
                if use_harr:
                    h = harr[v]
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
                    if use_coords or n_lm > 0:
                        if use_coords:
                            hops = abs(coords[v, 0] - goal_i) + abs(coords[v, 1] - goal_j)
                        else:  # landmarks: |hops(L, v) - hops(L, goal)| <= hops(v, goal)
                            hops = 0
                            for q in range(n_lm):
                                dq = abs(landmarks[q, v] - lm_goal[q])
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
                            vi = coords[v, 0]
                            vj = coords[v, 1]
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
                # push: sift up from the new leaf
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
    length = 0
    if cost >= 0:
        node = goal
        length = 1
        while node != start:
            node = parent[node]
            length += 1
    path = np.empty(length, dtype=np.int64)
    if cost >= 0:
        node = goal
        for k in range(length - 1, -1, -1):
            path[k] = node
            node = parent[node]
    for k in range(n_touched):
        t = touched[k]
        g[t] = np.inf
        parent[t] = -1
        closed[t] = False
        if indexed:
            pos[t] = -1
    return path, cost, expansions, complete


@njit(cache=True)
def bfs_hops(indptr, nbr, source):
    """Edge count from ``source`` to every point (breadth-first)."""
    n = indptr.shape[0] - 1
    dist = np.full(n, -1, dtype=np.int32)
    queue = np.empty(n, dtype=np.int64)
    head, tail = 0, 1
    queue[0] = source
    dist[source] = 0
    while head < tail:
        u = queue[head]
        head += 1
        for k in range(indptr[u], indptr[u + 1]):
            v = nbr[k]
            if dist[v] < 0:
                dist[v] = dist[u] + 1
                queue[tail] = v
                tail += 1
    return dist


def hop_landmarks(indptr: np.ndarray, nbr: np.ndarray, count: int = 8) -> np.ndarray:
    """Hop distances from ``count`` landmarks chosen farthest-first, shape (count, N)."""
    rows = [bfs_hops(indptr, nbr, 0)]
    rows = [bfs_hops(indptr, nbr, int(np.argmax(rows[0])))]
    nearest = rows[0].astype(np.int64)
    while len(rows) < count:
        nxt = int(np.argmax(nearest))
        rows.append(bfs_hops(indptr, nbr, nxt))
        nearest = np.minimum(nearest, rows[-1])
    return np.stack(rows)


@njit(cache=True)
def _walk_chains(u, indptr, nbr, eid, junction, chain_of, chain_pos, chain_a, chain_b,
                 node_ptr, nodes, edge_ptr, edges, n_chains, n_nodes, n_edges):
    """Walk every chain that leaves junction ``u`` and is not walked yet."""
    for k in range(indptr[u], indptr[u + 1]):
        v = nbr[k]
        if junction[v] or chain_of[v] >= 0:
            continue  # a direct edge, or a chain already walked from its other end
        chain_a[n_chains] = u
        edges[n_edges] = eid[k]
        n_edges += 1
        came = eid[k]
        cur = v
        pos = 0
        while not junction[cur]:
            chain_of[cur] = n_chains
            chain_pos[cur] = pos
            pos += 1
            nodes[n_nodes] = cur
            n_nodes += 1
            nxt = indptr[cur]
            if eid[nxt] == came:
                nxt += 1
            came = eid[nxt]
            edges[n_edges] = came
            n_edges += 1
            cur = nbr[nxt]
        chain_b[n_chains] = cur
        n_chains += 1
        node_ptr[n_chains] = n_nodes
        edge_ptr[n_chains] = n_edges
    return n_chains, n_nodes, n_edges


@njit(cache=True)
def chain_decomposition(indptr, nbr, eid):
    """Split a graph into junctions (degree other than 2) and the chains of degree-2
    points between them.

    Returns ``(junction, chain_of, chain_pos, chain_a, chain_b, node_ptr, nodes,
    edge_ptr, edges)``: chain ``c`` runs from junction ``chain_a[c]`` through the points
    ``nodes[node_ptr[c]:node_ptr[c + 1]]`` (in order) to junction ``chain_b[c]`` along
    the edges ``edges[edge_ptr[c]:edge_ptr[c + 1]]`` (one more than its points); a
    point's ``chain_of`` is its chain (-1: a junction) and ``chain_pos`` its place in it.
    A cycle of degree-2 points only gets one of them made a junction.
    """
    n = indptr.shape[0] - 1
    junction = np.zeros(n, dtype=np.bool_)
    for u in range(n):
        junction[u] = indptr[u + 1] - indptr[u] != 2
    chain_of = np.full(n, -1, dtype=np.int32)
    chain_pos = np.full(n, -1, dtype=np.int32)
    n_slots = indptr[n]
    chain_a = np.empty(n_slots + 1, dtype=np.int32)
    chain_b = np.empty(n_slots + 1, dtype=np.int32)
    node_ptr = np.zeros(n_slots + 2, dtype=np.int64)
    edge_ptr = np.zeros(n_slots + 2, dtype=np.int64)
    nodes = np.empty(n, dtype=np.int32)
    edges = np.empty(n_slots + 1, dtype=np.int32)
    counts = (0, 0, 0)
    for u in range(n):
        if junction[u]:
            counts = _walk_chains(u, indptr, nbr, eid, junction, chain_of, chain_pos,
                                  chain_a, chain_b, node_ptr, nodes, edge_ptr, edges, *counts)
    for u in range(n):  # a cycle without junctions: make one of its points one
        if not junction[u] and chain_of[u] < 0:
            junction[u] = True
            counts = _walk_chains(u, indptr, nbr, eid, junction, chain_of, chain_pos,
                                  chain_a, chain_b, node_ptr, nodes, edge_ptr, edges, *counts)
    n_chains, n_nodes, n_edges = counts
    return (junction, chain_of, chain_pos, chain_a[:n_chains].copy(),
            chain_b[:n_chains].copy(), node_ptr[:n_chains + 1].copy(), nodes[:n_nodes].copy(),
            edge_ptr[:n_chains + 1].copy(), edges[:n_edges].copy())


@njit(cache=True, inline="always")
def _bound_at(v, points, tx, ty, tz, a, b, c, d, planar, landmarks, lm_goal, n_lm):
    """``max(a e, b e + c hops, d hops)`` at point ``v`` with landmark hops."""
    dx = points[v, 0] - tx
    dy = points[v, 1] - ty
    dz = points[v, 2] - tz
    if planar:
        dxy = abs(dx) + abs(dy)
        e = np.sqrt(dxy * dxy + dz * dz)
    else:
        e = np.sqrt(dx * dx + dy * dy + dz * dz)
    h = a * e
    if n_lm > 0:
        hops = 0
        for q in range(n_lm):
            dq = abs(landmarks[q, v] - lm_goal[q])
            if dq > hops:
                hops = dq
        h2 = b * e + c * hops
        if h2 > h:
            h = h2
        h3 = d * hops
        if h3 > h:
            h = h3
    return h


@njit(cache=True, inline="always")
def _chain_sum(weight, edges, first, last):
    """Sum of ``weight`` over ``edges[first:last]``, in order."""
    total = 0.0
    for q in range(first, last):
        total += weight[edges[q]]
    return total


@njit(cache=True)
def chain_astar(indptr, nbr, eid, weight, points, start, goal, a, b, c, d, landmarks,
                planar, junction, chain_of, chain_pos, chain_a, chain_b, node_ptr, nodes,
                edge_ptr, edges, g, parent, via, closed, touched, heap_keys, heap_tags):
    """The exact A* of :func:`astar` (admissible, consistent bound, reopening) on the
    junctions only: a chain of degree-2 points is crossed in one step, its cost summed
    along it -- where nearly every point has two neighbours (Environment 1's arcs) the
    search then expands a few hundred junctions instead of tens of thousands of points.
    Start and goal may lie inside chains. Same return value as :func:`astar` (expansions
    count junctions); ``via`` (-1) is a workspace like ``parent``: how a point was reached
    (``2 * chain + direction``, -1 for a direct edge).
    """
    n_lm = landmarks.shape[0] if (c > 0.0 or d > 0.0) else 0
    lm_goal = np.zeros(max(n_lm, 1), dtype=np.int64)
    for q in range(n_lm):
        lm_goal[q] = landmarks[q, goal]
    tx, ty, tz = points[goal, 0], points[goal, 1], points[goal, 2]
    keys = heap_keys
    tags = heap_tags
    cap = keys.shape[0]
    size = 0
    seq = 0
    if cap > 0:
        keys[0] = np.inf  # the sentinel (see _heap_pop)
    n_touched = 0
    goal_chain = chain_of[goal]
    goal_pos = chain_pos[goal]
    complete = True
    # the start's relaxations: the start itself, or the two ends of its chain (and the
    # goal, if it lies on the same chain)
    g[start] = 0.0
    touched[n_touched] = start
    n_touched += 1
    seeds = np.empty((3, 4), dtype=np.float64)  # rows: point, cost, parent, via
    n_seeds = 0
    if junction[start] or start == goal:
        seeds[0, 0] = start
        seeds[0, 1] = 0.0
        seeds[0, 2] = -1
        seeds[0, 3] = -1
        n_seeds = 1
    else:
        ch = chain_of[start]
        p = chain_pos[start]
        e0 = edge_ptr[ch]
        e1 = edge_ptr[ch + 1]
        seeds[0, 0] = chain_a[ch]  # backward: the edges before the start, reversed
        seeds[0, 1] = _chain_sum(weight, edges, e0, e0 + p + 1)
        seeds[0, 2] = start
        seeds[0, 3] = 2 * ch + 1
        seeds[1, 0] = chain_b[ch]
        seeds[1, 1] = _chain_sum(weight, edges, e0 + p + 1, e1)
        seeds[1, 2] = start
        seeds[1, 3] = 2 * ch
        n_seeds = 2
        if goal_chain == ch:
            seeds[2, 0] = goal
            if goal_pos > p:
                seeds[2, 1] = _chain_sum(weight, edges, e0 + p + 1, e0 + goal_pos + 1)
                seeds[2, 3] = 2 * ch
            else:
                seeds[2, 1] = _chain_sum(weight, edges, e0 + goal_pos + 1, e0 + p + 1)
                seeds[2, 3] = 2 * ch + 1
            seeds[2, 2] = start
            n_seeds = 3
    for q in range(n_seeds):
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
        kk = cand + _bound_at(x, points, tx, ty, tz, a, b, c, d, planar, landmarks, lm_goal,
                              n_lm)
        size = _heap_push(keys, tags, size, kk, (seq << _NODE_BITS) | x)
        seq += 1
    expansions = 0
    cost = -1.0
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
            far = v
            far_cost = gu + weight[eid[k]]
            far_via = -1
            goal_cost = np.inf
            goal_via = -1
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
                        goal_cost = gu + _chain_sum(weight, edges, e0, e0 + goal_pos + 1)
                    else:
                        goal_cost = gu + _chain_sum(weight, edges, e0 + goal_pos + 1, e1)
                    goal_via = far_via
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
                via[x] = far_via if o == 0 else goal_via
                closed[x] = False
                if size + 1 >= cap:
                    complete = False
                    break
                kk = cand + _bound_at(x, points, tx, ty, tz, a, b, c, d, planar, landmarks,
                                      lm_goal, n_lm)
                size = _heap_push(keys, tags, size, kk, (seq << _NODE_BITS) | x)
                seq += 1
            if not complete:
                break
    # the path: each step back to a parent walks the chain it came along
    length = 0
    path = np.empty(0, dtype=np.int64)
    w = 0
    for sweep in range(2):
        if cost < 0:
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
    for k in range(n_touched):
        t = touched[k]
        g[t] = np.inf
        parent[t] = -1
        via[t] = -1
        closed[t] = False
    return path, cost, expansions, complete
