"""The workspace protocol: what a planner may ask of one section's workspace.

A workspace is a graph whose points are the section tip's stop positions (mm, base at
the origin) and whose edges join stops one motor activation apart, each tagged with the
motor that moves and its steps. :class:`Environment` holds those arrays and everything
that follows from them alone (adjacency, edge lookup, lengths, checks); a workspace type
(Environment 1 in :mod:`crplan.geometry.two_stage`, Environment 2 in
:mod:`crplan.geometry.diamond`) subclasses it, builds its arrays, and may offer more:

- :meth:`Environment.search_order`: a point order with good memory locality;
- :meth:`Environment.hop_bound`: lower bounds on the number of moves between points, for
  the exact planner's heuristic (default: landmark hop distances, valid on any graph);
- :meth:`Environment.motor_position_tables`: every point's motor positions in steps;
- point classes (``class_names``, ``point_class``) and a description of a point.

Nothing outside a workspace's own module asks which kind it is; the registry in
:mod:`crplan.geometry.environments` maps kinds to workspace types.
"""

from __future__ import annotations

import functools
import weakref
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from functools import cached_property
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np

from crplan.errors import IndexOutOfRange, InvalidPath, ParameterError
from crplan.geometry.section import SectionParameters

if TYPE_CHECKING:  # pragma: no cover
    import networkx as nx
    import scipy.sparse as sp

#: Marks a motor position that a point does not have (in :meth:`motor_position_tables`).
NO_POSITION = np.iinfo(np.int32).min


def rotation_z_to(direction: np.ndarray) -> np.ndarray:
    """Smallest rotation(s) taking the z axis onto unit ``direction`` (Rodrigues).

    ``direction`` has shape (3,) or (n, 3); returns (3, 3) or (n, 3, 3).

    Examples
    --------
    >>> r = rotation_z_to(np.array([1.0, 0.0, 0.0]))
    >>> np.allclose(r @ [0, 0, 1], [1, 0, 0])
    True
    """
    d = np.asarray(direction, dtype=float)
    single = d.ndim == 1
    d = np.atleast_2d(d)
    d = d / np.linalg.norm(d, axis=1, keepdims=True)
    # axis = z x d = (-dy, dx, 0), cos = dz
    kx, ky, cos = -d[:, 1], d[:, 0], d[:, 2]
    if np.any(cos <= -1 + 1e-12):
        raise ParameterError("a section pointing straight down has no unique smallest rotation")
    f = 1.0 / (1.0 + cos)
    r = np.empty((len(d), 3, 3))
    r[:, 0, 0] = cos + kx * kx * f
    r[:, 0, 1] = kx * ky * f
    r[:, 0, 2] = ky
    r[:, 1, 0] = kx * ky * f
    r[:, 1, 1] = cos + ky * ky * f
    r[:, 1, 2] = -kx
    r[:, 2, 0] = -ky
    r[:, 2, 1] = kx
    r[:, 2, 2] = cos
    return r[0] if single else r


def per_environment(build: Callable[[Environment], Any]) -> Callable[[Environment], Any]:
    """``build(env)`` computed once per environment and kept for as long as the
    environment lives (a memo keyed weakly by the environment): for tables derived from
    a workspace that a planner looks up on every plan."""
    memo: weakref.WeakKeyDictionary[Environment, Any] = weakref.WeakKeyDictionary()

    @functools.wraps(build)
    def get(env: Environment) -> Any:
        got = memo.get(env)
        if got is None:
            got = memo[env] = build(env)
        return got

    return get


@dataclass(frozen=True)
class HopBound:
    """Lower bounds on the number of moves (edges) between two points.

    Exactly one of ``coordinates`` and ``landmarks`` is given:

    - ``coordinates`` (N, 2): integer coordinates whose Manhattan distance between two
      points is at most their number of moves (exact where points are one-to-one with
      motor coordinates and every move changes one coordinate by one);
    - ``landmarks`` (L, N): hop distances from L landmark points; by the triangle
      inequality ``max_L |hops(L, u) - hops(L, v)|`` bounds the moves from u to v.

    ``move_lengths`` (2, W, W), optional with ``coordinates``: row-aware lower bounds on
    the length of each motor's moves, as prefix sums (see
    :attr:`crplan.geometry.diamond.DiamondEnvironment.move_length_prefix`).
    """

    coordinates: np.ndarray | None = None
    landmarks: np.ndarray | None = None
    move_lengths: np.ndarray | None = None

    def __post_init__(self) -> None:
        if (self.coordinates is None) == (self.landmarks is None):
            raise ParameterError("a hop bound needs exactly one of coordinates or landmarks")
        if self.move_lengths is not None and self.coordinates is None:
            raise ParameterError("move lengths need coordinates (rows and columns)")

    def hops(self, goal: int) -> np.ndarray:
        """The bound from every point to ``goal``, shape (N,)."""
        if self.coordinates is not None:
            c = self.coordinates.astype(np.int64)
            return np.abs(c - c[goal]).sum(axis=1)
        lm = np.asarray(self.landmarks, dtype=np.int64)
        return np.abs(lm - lm[:, [goal]]).max(axis=0)


@dataclass(eq=False, kw_only=True)
class Environment:
    """A section's workspace as arrays (the base of every workspace type).

    Attributes
    ----------
    section : SectionParameters
    points : ndarray, shape (N, 3)
        Spatial tip positions in mm, base at the origin, sorted by (y, x, z).
    edges : ndarray, shape (E, 2)
        Undirected edges ``u < v``.
    edge_motor : ndarray, shape (E,)
        Which motor (1 .. ``motors``) moves along each edge.
    edge_steps : ndarray, shape (E,)
        Motor steps of each edge.
    point_class : ndarray, shape (N,)
        Each point's class, an index into ``class_names``.
    """

    #: The registry key (``1``, ``2``, ...) and a descriptive name.
    kind: ClassVar[int | str]
    name: ClassVar[str]
    #: Motors per section.
    motors: ClassVar[int] = 2
    #: Bump when ``build`` changes what it makes: cache files of other versions are
    #: rebuilt.
    format_version: ClassVar[int] = 1
    #: How the model composes its sections, if it decides (``"rotate"``: each section's
    #: base is the previous one's tip frame, :meth:`tip_rotations`); ``None``: the user
    #: chooses (the paper's rigid rods: translation by default, or rotation).
    composition: ClassVar[str | None] = None
    #: Names and human labels of the point classes, indexed by ``point_class``.
    class_names: ClassVar[tuple[str, ...]] = ("point",)
    class_labels: ClassVar[tuple[str, ...]] = ("point",)

    section: SectionParameters
    points: np.ndarray
    edges: np.ndarray
    edge_motor: np.ndarray
    edge_steps: np.ndarray
    point_class: np.ndarray
    _csr: tuple[np.ndarray, np.ndarray, np.ndarray] | None = field(default=None, repr=False,
                                                                     init=False)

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

    @classmethod
    def array_fields(cls) -> tuple[str, ...]:
        """The names of the arrays that make up a workspace of this type (what the cache
        stores and :meth:`from_arrays` takes)."""
        from dataclasses import fields

        return tuple(f.name for f in fields(cls) if f.name != "section"
                     and not f.name.startswith("_"))

    @classmethod
    def from_arrays(cls, section: SectionParameters, arrays: dict[str, np.ndarray]
                    ) -> Environment:
        """A workspace from its :meth:`array_fields` (e.g. read back from the cache)."""
        return cls(section=section, **{name: arrays[name] for name in cls.array_fields()})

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

    # --------------------------------------------------------- what a workspace offers
    def search_order(self) -> np.ndarray | None:
        """A permutation of the points with good memory locality for searches (``None``:
        the index order is one). Searches use it for speed only."""
        return None

    @cached_property
    def hop_landmarks(self) -> np.ndarray:
        """Edge counts from a few far-apart landmark points, shape (L, N)."""
        from crplan.geometry.hops import hop_landmarks  # compiled: imported when needed

        indptr, nbr, _ = self.adjacency
        return hop_landmarks(indptr, nbr)

    def hop_bound(self) -> HopBound:
        """Lower bounds on the moves between points (default: landmarks, any graph)."""
        return HopBound(landmarks=self.hop_landmarks)

    def motor_position_tables(self) -> tuple[np.ndarray, ...]:
        """Motor positions in steps from straight up of every point, one table (N,
        ``motors``) per way of reaching the points (:data:`NO_POSITION` where a point is
        not reached that way). Required: the wear store checks every recorded path
        against the motor range with it."""
        raise NotImplementedError(f"workspace {type(self).__name__} must provide "
                                  f"motor_position_tables()")

    def tip_rotations(self, indices: np.ndarray) -> np.ndarray:
        """The tip frame's rotation at each of ``indices``, shape (n, 3, 3): what the
        next section's base is turned by in the rotating composition. Default: a rigid
        rod's, the smallest rotation taking z onto the direction to the tip."""
        return rotation_z_to(self.points[np.asarray(indices, dtype=np.int64)])

    def motor_pairs(self) -> tuple[np.ndarray, np.ndarray]:
        """Every motor-position pair of the workspace's model with its tip: ``(steps (P,
        2), tips (P, 3))``, motor 1 positive toward +x and motor 2 positive toward -y
        (the convention models are compared in). Default: the points of
        :meth:`motor_position_tables`."""
        steps, tips = [], []
        for table in self.motor_position_tables():
            present = (table != NO_POSITION).all(axis=1)
            steps.append(table[present])
            tips.append(self.points[present])
        if not steps:
            return np.zeros((0, 2), dtype=np.int64), np.zeros((0, 3))
        return np.concatenate(steps), np.concatenate(tips)

    def motor_coordinates(self, index: int) -> dict[str, list[int] | None]:
        """A point's motor coordinates (activations), by the way it is reached."""
        self.check_index(index)
        return {}

    def within_motor_range(self, path: Sequence[int]) -> bool:
        """Whether no point of ``path`` puts a motor beyond ``+-motor_range / 2`` steps."""
        half = self.section.motor_range // 2
        p = np.asarray(path, dtype=np.int64)
        for table in self.motor_position_tables():
            c = table[p]
            present = c != NO_POSITION
            if np.any(np.abs(c[present]) > half):
                return False
        return True

    def _info_classes(self) -> dict[str, Any]:
        """The point-class part of :meth:`info` (a workspace type may group them)."""
        return {"classes": self.class_counts()}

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
    def class_counts(self) -> dict[str, int]:
        counts = np.bincount(self.point_class, minlength=len(self.class_names))
        return {name: int(counts[k]) for k, name in enumerate(self.class_names)}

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
    def longest_edge(self) -> float:
        """Length (mm) of the longest edge (0 without edges)."""
        return float(self._edge_lengths.max()) if self.n_edges else 0.0

    @cached_property
    def edge_motor_index(self) -> np.ndarray:
        """``edge_motor - 1`` as array indices (0: motor 1, 1: motor 2, ...)."""
        out = self.edge_motor.astype(np.intp) - 1
        out.flags.writeable = False
        return out

    @cached_property
    def motor_min_steps(self) -> np.ndarray:
        """Fewest motor steps of an edge moved by each motor (inf where a motor moves no
        edge), as floats, shape (``motors``,)."""
        out = np.full(self.motors, np.inf)
        for k in range(1, self.motors + 1):
            steps = self.edge_steps[self.edge_motor == k]
            if steps.size:
                out[k - 1] = float(steps.min())
        out.flags.writeable = False
        return out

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
        """Sizes and parameters, as plain data (``crplan env info``)."""
        return {
            "environment": self.kind,
            "steps_per_move": self.section.steps_per_move,
            "motor_range": self.section.motor_range,
            "radius": self.section.radius,
            "points": self.n_points,
            "edges": self.n_edges,
            **self._info_classes(),
            "straight_up": self.straight_up,
        }


def merge_points(raw: np.ndarray, decimals: int = 9) -> tuple[np.ndarray, np.ndarray]:
    """Distinct points in ``(y, x, z)`` order (the index order of every workspace) and
    the id of each raw point; points that coincide to ``10**-decimals`` mm merge."""
    r = np.round(raw, decimals) + 0.0  # + 0.0 turns -0.0 into 0.0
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


def merge_edges(n: int, u: np.ndarray, v: np.ndarray, motor: np.ndarray
                ) -> tuple[np.ndarray, np.ndarray]:
    """Undirected edges ``u < v`` without self-loops or duplicates, with their motors."""
    keep = u != v  # collapsed arcs at +-90 degrees give self-loops
    u, v, motor = u[keep], v[keep], motor[keep]
    a, b = np.minimum(u, v), np.maximum(u, v)
    key = a.astype(np.int64) * n + b
    _, first = np.unique(key, return_index=True)
    edges = np.stack([a[first], b[first]], axis=1).astype(np.int32)
    return edges, motor[first].astype(np.int8)


def section_trig(section: SectionParameters) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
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
