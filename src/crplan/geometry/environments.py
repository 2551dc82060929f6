"""Local environments of one section (paper §3.2, SPEC §2), built as numpy arrays.

Environment 1 ("two-stage") and Environment 2 ("diamond") are graphs whose points are
the section tip's stop positions and whose edges join stops one activation apart. A
point's index is its rank in the ``(y, x, z)`` order of all distinct points, so the
paper's published index coordinates mean the same points here.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from functools import cached_property
from typing import TYPE_CHECKING, Any

import numpy as np

from crplan.errors import IndexOutOfRange, InvalidPath, ParameterError
from crplan.geometry.section import SectionParameters

if TYPE_CHECKING:  # pragma: no cover
    import networkx as nx
    import scipy.sparse as sp

#: Point classes (SPEC §2).
MULTI_PATH = 0
MOTOR1_FIRST = 1
MOTOR2_FIRST = 2
CLASS_NAMES = {MULTI_PATH: "multi_path", MOTOR1_FIRST: "motor1_first", MOTOR2_FIRST: "motor2_first"}

ENVIRONMENT_NAMES = {1: "two-stage", 2: "diamond"}

_ROUND_DECIMALS = 9  # merge points that coincide to 1e-9 mm
_NO_COORDINATE = np.iinfo(np.int32).min


@dataclass(eq=False)
class Environment:
    """A section's local environment as arrays.

    Attributes
    ----------
    kind : int
        1 (two-stage) or 2 (diamond).
    section : SectionParameters
    points : ndarray, shape (N, 3)
        Spatial tip positions in mm, base at the origin, sorted by (y, x, z).
    edges : ndarray, shape (E, 2)
        Undirected edges ``u < v``: Environment 1's in :meth:`arc_order` (each arc's edges
        consecutive), Environment 2's sorted.
    edge_motor : ndarray, shape (E,)
        Which motor (1 or 2) moves along each edge.
    edge_steps : ndarray, shape (E,)
        Motor steps of each edge.
    point_class : ndarray, shape (N,)
        ``MULTI_PATH``, ``MOTOR1_FIRST`` or ``MOTOR2_FIRST``.
    motor1_first_coordinates, motor2_first_coordinates : ndarray, shape (N, 2)
        Motor coordinates ``(i, j)`` (activations of motor 1 and motor 2) of each point
        in each family; ``_NO_COORDINATE`` where the point is not in the family.
    """

    kind: int
    section: SectionParameters
    points: np.ndarray
    edges: np.ndarray
    edge_motor: np.ndarray
    edge_steps: np.ndarray
    point_class: np.ndarray
    motor1_first_coordinates: np.ndarray
    motor2_first_coordinates: np.ndarray
    #: Point index at motor coordinates ``(i + K, j + K)`` per family (motor 1 first,
    #: motor 2 first), shape (2, 2K + 1, 2K + 1); -1 where there is no point.
    motor_grid: np.ndarray | None = None
    _csr: tuple[np.ndarray, np.ndarray, np.ndarray] | None = field(default=None, repr=False)

    # ----------------------------------------------------------------- sizes
    @property
    def n_points(self) -> int:
        return int(self.points.shape[0])

    @property
    def n_edges(self) -> int:
        return int(self.edges.shape[0])

    @property
    def straight_up(self) -> int:
        """Index of the straight-up position (the paper's initial position, ``N // 2``)."""
        return self.n_points // 2

    @property
    def name(self) -> str:
        return ENVIRONMENT_NAMES[self.kind]

    # --------------------------------------------------------- adjacency
    @property
    def adjacency(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """CSR adjacency ``(indptr, neighbours, edge_ids)``, neighbours sorted per row."""
        if self._csr is None:
            n = self.n_points
            u = np.concatenate([self.edges[:, 0], self.edges[:, 1]])
            v = np.concatenate([self.edges[:, 1], self.edges[:, 0]])
            eid = np.concatenate([np.arange(self.n_edges)] * 2)
            order = np.lexsort((v, u))
            u, v, eid = u[order], v[order], eid[order]
            indptr = np.zeros(n + 1, dtype=np.int64)
            np.cumsum(np.bincount(u, minlength=n), out=indptr[1:])
            self._csr = (indptr, v.astype(np.int32), eid.astype(np.int64))
        return self._csr

    @cached_property
    def _directed_keys(self) -> np.ndarray:
        indptr, nbr, _ = self.adjacency
        rows = np.repeat(np.arange(self.n_points, dtype=np.int64), np.diff(indptr))
        return rows * self.n_points + nbr

    @cached_property
    def hop_landmarks(self) -> np.ndarray:
        """Edge counts from a few far-apart landmark points, shape (L, N): the triangle
        inequality turns them into a lower bound on any path's number of edges."""
        from crplan.planners.kernels import hop_landmarks  # compiled; lazy import

        indptr, nbr, _ = self.adjacency
        return hop_landmarks(indptr, nbr)

    def arc_order(self) -> np.ndarray:
        """A permutation of the points that puts each arc's points next to each other.

        Environment 1: the motor-1-first family sorted by motor coordinates ``(i, j)`` (its
        additional arcs, at fixed ``i``, become runs), then the points only in the other
        family by ``(j, i)``. Environment 2's index order (rows of equal ``j``) already is
        one, so it is returned unchanged. Searches use it for memory locality only.
        """
        if self.kind != 1:
            return np.arange(self.n_points)
        c1 = self.motor1_first_coordinates.astype(np.int64)
        c2 = self.motor2_first_coordinates.astype(np.int64)
        k = self.section.activations_to_quarter
        span = 2 * k + 1
        family1 = c1[:, 0] != _NO_COORDINATE
        key = np.where(family1, (c1[:, 0] + k) * span + (c1[:, 1] + k),
                       span * span + (c2[:, 1] + k) * span + (c2[:, 0] + k))
        return np.argsort(key, kind="stable")

    def neighbours(self, index: int) -> np.ndarray:
        """Indices one activation away from ``index``."""
        self.check_index(index)
        indptr, nbr, _ = self.adjacency
        return nbr[indptr[index] : indptr[index + 1]]

    def edge_ids(self, u: np.ndarray | Sequence[int], v: np.ndarray | Sequence[int]
                 ) -> np.ndarray:
        """Edge id of each step ``u[k] -> v[k]``; ``-1`` where they are not neighbours."""
        uu = np.asarray(u, dtype=np.int64)
        vv = np.asarray(v, dtype=np.int64)
        keys = self._directed_keys
        q = uu * self.n_points + vv
        pos = np.searchsorted(keys, q)
        pos_c = np.minimum(pos, keys.size - 1)
        found = keys[pos_c] == q
        _, _, eid = self.adjacency
        return np.where(found, eid[pos_c], -1)

    # --------------------------------------------------------- checking
    def check_index(self, index: Any, what: str = "index") -> int:
        """Return ``index`` as an int, or raise naming it and the accepted range."""
        try:
            i = int(index)
        except (TypeError, ValueError):
            raise IndexOutOfRange(
                f"{what} {index!r}: expected an integer in 0..{self.n_points - 1}"
            ) from None
        if i != index or not 0 <= i < self.n_points:
            raise IndexOutOfRange(
                f"{what} {index!r} is not a point of Environment {self.kind} "
                f"(accepted: 0..{self.n_points - 1})"
            )
        return i

    def first_invalid_step(self, path: Sequence[int]) -> tuple[int, int] | None:
        """The first step of ``path`` that joins non-neighbours, or ``None``.

        Raises :class:`InvalidPath` for an empty path and :class:`IndexOutOfRange` for an
        unknown index.
        """
        if len(path) == 0:
            raise InvalidPath("path is empty: expected at least one point index")
        p = np.asarray([self.check_index(x, "path index") for x in path], dtype=np.int64)
        if p.size == 1:
            return None
        bad = np.flatnonzero(self.edge_ids(p[:-1], p[1:]) < 0)
        if bad.size == 0:
            return None
        k = int(bad[0])
        return int(p[k]), int(p[k + 1])

    def is_valid_path(self, path: Sequence[int]) -> bool:
        """Whether each step of ``path`` joins neighbours."""
        return self.first_invalid_step(path) is None

    # --------------------------------------------------------- description
    def motor_coordinates(self, index: int) -> dict[str, list[int] | None]:
        """Motor coordinates ``(i, j)`` of a point in each family it belongs to."""
        i = self.check_index(index)
        out: dict[str, list[int] | None] = {}
        for name, arr in (
            ("motor1_first", self.motor1_first_coordinates),
            ("motor2_first", self.motor2_first_coordinates),
        ):
            c = arr[i]
            out[name] = None if c[0] == _NO_COORDINATE else [int(c[0]), int(c[1])]
        return out

    def class_counts(self) -> dict[str, int]:
        counts = np.bincount(self.point_class, minlength=3)
        return {CLASS_NAMES[k]: int(counts[k]) for k in CLASS_NAMES}

    def edge_lengths(self) -> np.ndarray:
        """Euclidean length (mm) of each edge (computed once; do not modify)."""
        return self._edge_lengths

    @cached_property
    def planar_edges(self) -> bool:
        """Whether every edge keeps x or y fixed (moves in a plane parallel to x0z or
        y0z, as one motor does): then the length of any path is at least the norm
        ``sqrt((|dx| + |dy|)^2 + dz^2)`` of its end-to-end difference."""
        d = np.abs(self.points[self.edges[:, 1]] - self.points[self.edges[:, 0]])
        return bool(np.all(np.minimum(d[:, 0], d[:, 1]) <= 1e-9))

    @cached_property
    def shortest_edge(self) -> float:
        """Length (mm) of the shortest edge (0 without edges)."""
        return float(self._edge_lengths.min()) if self.n_edges else 0.0

    @cached_property
    def move_length_prefix(self) -> np.ndarray | None:
        """Environment 2's lower bounds on the length of a path's moves, row by row, as
        prefix sums; ``None`` for Environment 1.

        In the diamond a motor-1 move ``k -> k + 1`` changes x by an amount fixed by
        ``k``, but its length grows with the row's distance from the axis ``j = 0``.
        ``T[0, r + K, i + K]`` sums, over the transitions ``k = -K .. i - 1``, the
        shortest such move in any row at least as far from the axis as row ``r`` on its
        side (any row at all for ``r = 0``); ``T[1]`` is the same for motor 2 by column.
        So a path whose motor-1 moves all lie in rows at least as far out as row ``r``
        travels at least ``|T[0, r + K, i_u + K] - T[0, r + K, i_g + K]|`` mm in them
        (transitions missing from a row count 0). Shape (2, 2K + 1, 2K + 1).
        """
        if self.kind != 2:
            return None
        coords = self.motor1_first_coordinates.astype(np.int64)
        big_k = int(np.abs(coords).max()) if self.n_points else 0
        width = 2 * big_k + 1
        out = np.zeros((2, width, width))
        u, v = self.edges[:, 0], self.edges[:, 1]
        for axis in (0, 1):
            moves = coords[u, axis] != coords[v, axis]
            step = np.minimum(coords[u, axis], coords[v, axis])[moves] + big_k
            row = coords[u, 1 - axis][moves] + big_k
            shortest = np.full((width, max(width - 1, 0)), np.inf)
            np.minimum.at(shortest, (row, step), self._edge_lengths[moves])
            # rows at least as far out on the same side: running minima outward
            farther = shortest.copy()
            farther[:big_k] = np.minimum.accumulate(shortest[:big_k], axis=0)
            farther[big_k + 1:] = np.minimum.accumulate(shortest[big_k + 1:][::-1],
                                                        axis=0)[::-1]
            farther[big_k] = shortest.min(axis=0) if width > 1 else farther[big_k]
            np.cumsum(np.where(np.isfinite(farther), farther, 0.0), axis=1,
                      out=out[axis, :, 1:])
        out.flags.writeable = False
        return out

    @cached_property
    def edge_motor_index(self) -> np.ndarray:
        """``edge_motor - 1`` as array indices (0: motor 1, 1: motor 2)."""
        out = self.edge_motor.astype(np.intp) - 1
        out.flags.writeable = False
        return out

    @cached_property
    def motor_min_steps(self) -> np.ndarray:
        """Fewest motor steps of an edge moved by motor 1 and by motor 2 (inf where a
        motor moves no edge), as floats."""
        out = np.full(2, np.inf)
        for k in (1, 2):
            steps = self.edge_steps[self.edge_motor == k]
            if steps.size:
                out[k - 1] = float(steps.min())
        out.flags.writeable = False
        return out

    @cached_property
    def longest_edge(self) -> float:
        """Length (mm) of the longest edge (0 without edges)."""
        return float(self._edge_lengths.max()) if self.n_edges else 0.0

    @cached_property
    def _edge_lengths(self) -> np.ndarray:
        d = self.points[self.edges[:, 1]] - self.points[self.edges[:, 0]]
        out = np.sqrt(np.einsum("ij,ij->i", d, d))
        out.flags.writeable = False
        return out

    # --------------------------------------------------------- export
    def to_scipy(self, weights: np.ndarray | None = None) -> sp.csr_matrix:
        """Symmetric sparse adjacency with ``weights`` per edge (default: edge lengths)."""
        import scipy.sparse as sp

        w = self.edge_lengths() if weights is None else np.asarray(weights, dtype=float)
        if w.shape != (self.n_edges,):
            raise ParameterError(f"weights of shape {w.shape}: expected ({self.n_edges},)")
        u, v = self.edges[:, 0], self.edges[:, 1]
        n = self.n_points
        return sp.csr_matrix(
            (np.concatenate([w, w]), (np.concatenate([u, v]), np.concatenate([v, u]))),
            shape=(n, n),
        )

    def to_networkx(self, weights: np.ndarray | None = None) -> nx.Graph:
        """A networkx graph; nodes carry ``pos`` and ``point_class``, edges ``weight``,
        ``motor`` and ``steps``."""
        import networkx as nx

        w = self.edge_lengths() if weights is None else np.asarray(weights, dtype=float)
        g = nx.Graph()
        g.add_nodes_from(
            (i, {"pos": tuple(map(float, self.points[i])), "point_class": int(self.point_class[i])})
            for i in range(self.n_points)
        )
        g.add_edges_from(
            (int(a), int(b), {"weight": float(wt), "motor": int(mo), "steps": int(st)})
            for (a, b), wt, mo, st in zip(self.edges, w, self.edge_motor, self.edge_steps)
        )
        return g

    def info(self) -> dict[str, Any]:
        counts = self.class_counts()
        return {
            "environment": self.kind,
            "steps_per_move": self.section.steps_per_move,
            "motor_range": self.section.motor_range,
            "radius": self.section.radius,
            "points": self.n_points,
            "edges": self.n_edges,
            "multi_path": counts["multi_path"],
            "single_path": {
                "motor1_first": counts["motor1_first"],
                "motor2_first": counts["motor2_first"],
            },
            "straight_up": self.straight_up,
        }


# ====================================================================== building
def _trig(section: SectionParameters) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``k``, ``sin(k phi)``, ``cos(k phi)`` for ``k = -K..K`` with exact special angles."""
    big_k = section.activations_to_quarter
    k = np.arange(-big_k, big_k + 1)
    ang = k * section.angle_per_move
    s, c = np.sin(ang), np.cos(ang)
    s[big_k] = 0.0
    c[big_k] = 1.0
    s[0], s[-1] = -1.0, 1.0
    c[0] = c[-1] = 0.0
    return k, s, c


def _merge_points(raw: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Distinct points in ``(y, x, z)`` order and the id of each raw point."""
    r = np.round(raw, _ROUND_DECIMALS) + 0.0  # + 0.0 turns -0.0 into 0.0
    order = np.lexsort((r[:, 2], r[:, 0], r[:, 1]))
    rs = r[order]
    new = np.empty(len(rs), dtype=bool)
    new[0] = True
    np.any(rs[1:] != rs[:-1], axis=1, out=new[1:])
    ids_sorted = np.cumsum(new) - 1
    ids = np.empty(len(raw), dtype=np.int64)
    ids[order] = ids_sorted
    # report the unrounded coordinates of each group's first member
    points = raw[order[new]]
    return points, ids


def _merge_edges(
    n: int, u: np.ndarray, v: np.ndarray, motor: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    keep = u != v  # collapsed arcs at +-90 degrees give self-loops
    u, v, motor = u[keep], v[keep], motor[keep]
    a, b = np.minimum(u, v), np.maximum(u, v)
    key = a.astype(np.int64) * n + b
    _, first = np.unique(key, return_index=True)
    edges = np.stack([a[first], b[first]], axis=1).astype(np.int32)
    return edges, motor[first].astype(np.int8)


def _family_coordinates(
    n: int, ids: np.ndarray, i: np.ndarray, j: np.ndarray
) -> np.ndarray:
    """Per point, the family's motor coordinates with the fewest activations."""
    out = np.full((n, 2), _NO_COORDINATE, dtype=np.int32)
    order = np.lexsort((np.abs(i) + np.abs(j), ids))
    ids_o = ids[order]
    first = np.ones(len(order), dtype=bool)
    first[1:] = ids_o[1:] != ids_o[:-1]
    sel = order[first]
    out[ids[sel], 0] = i[sel]
    out[ids[sel], 1] = j[sel]
    return out


def build_environment_1(section: SectionParameters) -> Environment:
    """Environment 1, "two-stage" (SPEC §2): a main arc, then one additional arc.

    Examples
    --------
    >>> env = build_environment_1(SectionParameters())
    >>> env.n_points, env.n_edges, env.straight_up
    (165, 180, 82)
    """
    k, s, c = _trig(section)
    big_k = section.activations_to_quarter
    r = section.radius
    side = k.size
    gi, gj = np.meshgrid(np.arange(side), np.arange(side), indexing="ij")
    ii, jj = gi.ravel(), gj.ravel()
    fam1 = np.stack([r * s[ii], -r * c[ii] * s[jj], r * c[ii] * c[jj]], axis=1)
    fam2 = np.stack([r * c[jj] * s[ii], -r * s[jj], r * c[jj] * c[ii]], axis=1)
    points, ids = _merge_points(np.concatenate([fam1, fam2]))
    n = len(points)
    g = side * side
    id1, id2 = ids[:g].reshape(side, side), ids[g:].reshape(side, side)

    arcs = [
        # motor-1-first: main arc (j = 0) moves motor 1, additional arcs (fixed i) motor 2
        (id1[:-1, big_k], id1[1:, big_k], 1),
        (id1[:, :-1].ravel(), id1[:, 1:].ravel(), 2),
        # motor-2-first: main arc (i = 0) moves motor 2, additional arcs (fixed j) motor 1
        (id2[big_k, :-1], id2[big_k, 1:], 2),
        (id2[:-1, :].ravel(), id2[1:, :].ravel(), 1),
    ]
    us = [a for a, _, _ in arcs]
    vs = [b for _, b, _ in arcs]
    ms = [np.full(len(a), motor) for a, _, motor in arcs]
    edges, motor = _merge_edges(n, np.concatenate(us), np.concatenate(vs), np.concatenate(ms))

    in1 = np.zeros(n, dtype=bool)
    in1[ids[:g]] = True
    in2 = np.zeros(n, dtype=bool)
    in2[ids[g:]] = True
    point_class = np.where(in1 & in2, MULTI_PATH, np.where(in1, MOTOR1_FIRST, MOTOR2_FIRST))
    ki, kj = k[ii], k[jj]
    env = Environment(
        motor_grid=np.stack([id1, id2]).astype(np.int32),
        kind=1,
        section=section,
        points=points,
        edges=edges,
        edge_motor=motor,
        edge_steps=np.full(len(edges), section.steps_per_move, dtype=np.int32),
        point_class=point_class.astype(np.int8),
        motor1_first_coordinates=_family_coordinates(n, ids[:g], ki, kj),
        motor2_first_coordinates=_family_coordinates(n, ids[g:], ki, kj),
    )
    # edges in arc order: the edges of each arc get consecutive ids, so a search along the
    # arcs reads their costs from neighbouring memory
    rank = np.empty(n, dtype=np.int64)
    rank[env.arc_order()] = np.arange(n)
    lo = np.minimum(rank[edges[:, 0]], rank[edges[:, 1]])
    hi = np.maximum(rank[edges[:, 0]], rank[edges[:, 1]])
    perm = np.lexsort((hi, lo))
    return replace(env, edges=np.ascontiguousarray(edges[perm]), edge_motor=motor[perm],
                   edge_steps=env.edge_steps[perm])


def build_environment_2(section: SectionParameters) -> Environment:
    """Environment 2, "diamond" (SPEC §2): motor coordinates with ``|i| + |j| <= K``.

    Examples
    --------
    >>> env = build_environment_2(SectionParameters())
    >>> env.n_points, env.straight_up
    (61, 30)
    """
    k, s, _ = _trig(section)
    big_k = section.activations_to_quarter
    r = section.radius
    side = k.size
    ii, jj = np.meshgrid(np.arange(side), np.arange(side), indexing="ij")
    inside = np.abs(k[ii]) + np.abs(k[jj]) <= big_k
    gi, gj = ii[inside], jj[inside]
    x, y = r * s[gi], r * s[gj]
    z = np.sqrt(np.maximum(r * r - x * x - y * y, 0.0))
    raw = np.stack([x, y, z], axis=1)
    points, ids = _merge_points(raw)
    n = len(points)
    grid = np.full((side, side), -1, dtype=np.int64)
    grid[gi, gj] = ids
    a1, b1 = grid[:-1, :].ravel(), grid[1:, :].ravel()
    ok1 = (a1 >= 0) & (b1 >= 0)
    a2, b2 = grid[:, :-1].ravel(), grid[:, 1:].ravel()
    ok2 = (a2 >= 0) & (b2 >= 0)
    u = np.concatenate([a1[ok1], a2[ok2]])
    v = np.concatenate([b1[ok1], b2[ok2]])
    mo = np.concatenate([np.full(ok1.sum(), 1), np.full(ok2.sum(), 2)])
    edges, motor = _merge_edges(n, u, v, mo)
    coords = _family_coordinates(n, ids, k[gi], k[gj])
    return Environment(
        motor_grid=np.stack([grid, grid]).astype(np.int32),
        kind=2,
        section=section,
        points=points,
        edges=edges,
        edge_motor=motor,
        edge_steps=np.full(len(edges), section.steps_per_move, dtype=np.int32),
        point_class=np.full(n, MULTI_PATH, dtype=np.int8),
        motor1_first_coordinates=coords,
        motor2_first_coordinates=coords.copy(),
    )


#: Workspace builders by kind (the registry): the CLI's choices, the cache, the store and
#: the web app take their kinds from here. Replaced by workspace classes below.
WORKSPACES: dict[int | str, Any] = {1: build_environment_1, 2: build_environment_2}


def workspace_kinds() -> tuple[int | str, ...]:
    """The registered workspace kinds, in registration order (e.g. ``(1, 2)``)."""
    return tuple(WORKSPACES)


def parse_kind(text: object) -> int | str:
    """A workspace kind from user input (``"1"``, ``2``, ``"cc"``), or a
    :class:`ParameterError` that names the registered kinds.

    Examples
    --------
    >>> parse_kind("2")
    2
    """
    for kind in WORKSPACES:
        if str(kind) == str(text).strip():
            return kind
    raise ParameterError(f"environment {text!r}: expected one of "
                         f"{', '.join(f'{k} ({workspace_name(k)})' for k in WORKSPACES)}")


def workspace_name(kind: int | str) -> str:
    """A kind's descriptive name (``two-stage``, ``diamond``)."""
    return ENVIRONMENT_NAMES.get(kind, str(kind))  # type: ignore[call-overload]


def build_environment(
    kind: int | str,
    section: SectionParameters | None = None,
) -> Environment:
    """Build the workspace of ``kind`` (a registered kind) of a section; the one entry
    point.

    Examples
    --------
    >>> build_environment(2).n_points
    61
    """
    section = section or SectionParameters()
    return WORKSPACES[parse_kind(kind)](section)
