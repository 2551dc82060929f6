"""Compiled search kernels (numba) on an environment's CSR arrays.

One A* kernel serves the paper's A* (inadmissible terminal heuristic, no reopening) and
the exact planner (admissible, consistent heuristic). The heuristic is

    h(n) = max(a * |p_n - target|, b * |p_n - target| + c * hops(n))

with ``hops(n) = |i_n - i_goal| + |j_n - j_goal|`` in motor coordinates (a lower bound
on the number of edges in Environment 2, whose points are one-to-one with motor
coordinates), or an explicit array. Ties in priority go first-in, first-out, as the
paper's A* needs.
"""

from __future__ import annotations

import numpy as np
from numba import njit

_NODE_BITS = 24  # a heap entry packs (push sequence << 24 | node): up to 16,777,215 points
_NODE_MASK = (1 << _NODE_BITS) - 1
MAX_POINTS = _NODE_MASK


@njit(cache=True)
def _push(keys, packed, size, key, seq, val):
    """Sift up; entries order by (key, push sequence): first in, first out on ties."""
    tag = (seq << _NODE_BITS) | val
    i = size
    while i > 0:
        p = (i - 1) >> 1
        if keys[p] < key or (keys[p] == key and packed[p] < tag):
            break
        keys[i] = keys[p]
        packed[i] = packed[p]
        i = p
    keys[i] = key
    packed[i] = tag
    return size + 1


@njit(cache=True)
def _pop(keys, packed, size):
    val = packed[0] & _NODE_MASK
    size -= 1
    key = keys[size]
    tag = packed[size]
    i = 0
    while True:
        left = 2 * i + 1
        if left >= size:
            break
        best = left
        right = left + 1
        if right < size and (keys[right] < keys[left] or
                             (keys[right] == keys[left] and packed[right] < packed[left])):
            best = right
        if key < keys[best] or (key == keys[best] and tag < packed[best]):
            break
        keys[i] = keys[best]
        packed[i] = packed[best]
        i = best
    if size > 0:
        keys[i] = key
        packed[i] = tag
    return val, size


@njit(cache=True)
def _h(n, points, target, a, b, c, coords, goal_i, goal_j, harr, landmarks, goal):
    if harr.shape[0] > 0:
        return harr[n]
    dx = points[n, 0] - target[0]
    dy = points[n, 1] - target[1]
    dz = points[n, 2] - target[2]
    e = np.sqrt(dx * dx + dy * dy + dz * dz)
    h = a * e
    if c > 0.0:
        if coords.shape[0] > 0:
            hops = abs(coords[n, 0] - goal_i) + abs(coords[n, 1] - goal_j)
        else:  # landmarks: |hops(L, n) - hops(L, goal)| <= hops(n, goal)
            hops = 0
            for k in range(landmarks.shape[0]):
                d = abs(landmarks[k, n] - landmarks[k, goal])
                if d > hops:
                    hops = d
        h2 = b * e + c * hops
        if h2 > h:
            h = h2
    return h


@njit(cache=True)
def astar(indptr, nbr, eid, weight, points, start, goal, target, a, b, c, coords, harr,
          reopen, landmarks, g, parent, closed):
    """A* from ``start`` to ``goal``; returns (path, cost, expansions), cost < 0 when
    unreachable. ``g`` (inf), ``parent`` (-1) and ``closed`` (False) are workspaces of
    length N, restored before returning, so a call costs O(points touched), not O(N)."""
    cap = 1024
    keys = np.empty(cap)
    packed = np.empty(cap, dtype=np.int64)
    touched = np.empty(cap, dtype=np.int64)
    n_touched = 0
    goal_i = coords[goal, 0] if coords.shape[0] > 0 else 0
    goal_j = coords[goal, 1] if coords.shape[0] > 0 else 0
    g[start] = 0.0
    touched[0] = start
    n_touched = 1
    size = _push(keys, packed, 0, _h(start, points, target, a, b, c, coords, goal_i,
                                     goal_j, harr, landmarks, goal), 0, start)
    seq = 1
    expansions = 0
    cost = -1.0
    while size > 0:
        u, size = _pop(keys, packed, size)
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
            if closed[v] and not reopen:
                continue
            cand = gu + weight[eid[k]]
            if cand < g[v]:
                if g[v] == np.inf:
                    if n_touched >= touched.shape[0]:
                        touched = np.concatenate((touched, np.empty(touched.shape[0],
                                                                    dtype=np.int64)))
                    touched[n_touched] = v
                    n_touched += 1
                g[v] = cand
                parent[v] = u
                closed[v] = False
                if size >= keys.shape[0]:
                    keys = np.concatenate((keys, np.empty(keys.shape[0])))
                    packed = np.concatenate((packed, np.empty(packed.shape[0],
                                                              dtype=np.int64)))
                size = _push(keys, packed, size,
                             cand + _h(v, points, target, a, b, c, coords, goal_i, goal_j,
                                       harr, landmarks, goal), seq, v)
                seq += 1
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
    return path, cost, expansions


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
def heuristic_bounds(weight, lengths, b):
    """``(min_e weight_e / length_e, min_e weight_e - b length_e)`` in one pass."""
    a = np.inf
    c = np.inf
    for e in range(weight.shape[0]):
        if lengths[e] > 0.0:
            r = weight[e] / lengths[e]
            if r < a:
                a = r
        d = weight[e] - b * lengths[e]
        if d < c:
            c = d
    return a, c
