"""Hop distances on a workspace's graph (compiled: a breadth-first search over a million
points is a Python loop too slow to run uncompiled). Imported only when a workspace's
landmark bound is first needed."""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def bfs_hops(indptr, nbr, source):  # type: ignore[no-untyped-def]
    """Edge count from ``source`` to every point (breadth-first; -1: unreachable)."""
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
