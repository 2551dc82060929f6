"""The graph a robot is planned and executed on: one node per *motor state*.

A robot's state is its motor positions (what the encoders measure). A workspace whose
points are one-to-one with motor positions (Environment 2, the constant-curvature
model) is already that graph. Environment 1 is not: the paper's two-stage model puts
the tip by the motor positions *and* the order the motors moved, and merges points that
coincide in space, so its 16 equator multi-path points (at the default resolution) are
held by two different motor positions, one per family. A path that arrives at such a
point along one family and leaves along the other would need two motors to jump at once.

:func:`motor_state_environment` splits every point into its distinct motor states:

- node ``p`` (for every point ``p`` of the workspace, so the paper's indices keep their
  meaning) is the point held by its first motor-position table that has it (Environment
  1: motor 1 first);
- nodes ``N, N + 1, ...`` are the other motor states of points held by several (ordered
  by point, then table);
- each edge of the workspace joins the two motor states its motor turn connects, so the
  edges (and their order, motors and steps) are the workspace's: wear kept per edge
  means the same segment.

Every edge of the result is one motor turning ``steps_per_move`` steps, and every node
has one row of motor positions (:meth:`MotorStateEnvironment.motor_position_tables`):
a path's motor positions are read off, never guessed.

Examples
--------
>>> from crplan.geometry.environments import build_environment
>>> env = motor_state_environment(build_environment(1))
>>> env.n_points, env.n_edges, env.kind, int(env.point_of[env.n_points - 1]) < 165
(181, 180, 1, True)
>>> env2 = build_environment(2)
>>> motor_state_environment(env2) is env2  # one-to-one already
True
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from crplan.errors import ParameterError
from crplan.geometry.workspace import NO_POSITION, Environment, per_environment


@dataclass(eq=False, kw_only=True)
class MotorStateEnvironment(Environment):
    """A workspace's motor states as a workspace (see the module docstring).

    Attributes (beyond :class:`~crplan.geometry.workspace.Environment`'s)
    ----------
    point_of : ndarray, shape (N',)
        The workspace point each node holds the tip at.
    positions : ndarray, shape (N', motors)
        Each node's motor positions in steps from straight up.
    """

    point_of: np.ndarray
    positions: np.ndarray
    _up: int = 0

    @property
    def straight_up(self) -> int:
        return self._up

    def motor_position_tables(self) -> tuple[np.ndarray, ...]:
        return (self.positions,)

    def motor_coordinates(self, index: int) -> dict[str, list[int] | None]:
        i = self.check_index(index)
        m = self.section.steps_per_move
        return {"motors": [int(x) // m for x in self.positions[i]]}



def nodes_at(env: Environment, positions: np.ndarray | list[int]) -> np.ndarray:
    """Every point of ``env`` held by these motor positions (steps), lowest first: one
    in a motor-state graph of a workspace whose points are one-to-one with them, two in
    Environment 1's where both families have the motor coordinates (the paper's model
    puts the tip by the order the motors moved too), none between grid points.

    >>> from crplan.geometry.environments import build_environment
    >>> env = motor_state_environment(build_environment(1))
    >>> nodes_at(env, [0, 0]).tolist(), len(nodes_at(env, [70, 70])), nodes_at(env, [1, 0])
    ([82], 2, array([], dtype=int64))
    """
    want = np.asarray(positions, dtype=np.int64)
    hits = [np.flatnonzero((t == want).all(axis=1)) for t in env.motor_position_tables()]
    return np.unique(np.concatenate(hits)) if hits else np.zeros(0, dtype=np.int64)


def nearest_node(env: Environment, positions: np.ndarray | list[int],
                 prefer: int | None = None) -> int:
    """The point whose motor positions are nearest (fewest steps, L1) to ``positions``;
    ties: ``prefer`` (e.g. the pose it was at) if among them, else the lowest index."""
    want = np.asarray(positions, dtype=np.int64)
    table = env.motor_position_tables()[0].astype(np.int64)
    cost = np.abs(table - want).sum(axis=1)
    cost[(table == NO_POSITION).any(axis=1)] = np.iinfo(np.int64).max
    best = np.flatnonzero(cost == cost.min())
    if prefer is not None and prefer in best:
        return int(prefer)
    return int(best[0])


def _split(env: Environment) -> MotorStateEnvironment | Environment:
    tables = [np.asarray(t, dtype=np.int64) for t in env.motor_position_tables()]
    n = env.n_points
    present = [(t != NO_POSITION).all(axis=1) for t in tables]
    if len(tables) == 1 and present[0].all():
        return env  # one-to-one already
    primary = np.full((n, tables[0].shape[1]), NO_POSITION, dtype=np.int64)
    has = np.zeros(n, dtype=bool)
    for t, ok in zip(tables, present):
        take = ok & ~has
        primary[take] = t[take]
        has |= take
    if not has.all():
        raise ParameterError(f"{env.name}: {int((~has).sum())} points have no motor "
                                f"positions; they cannot be a robot's state")
    # node of (point, table): the primary where the table agrees with it, else an extra
    node_of = np.full((len(tables), n), -1, dtype=np.int64)
    extra_point: list[np.ndarray] = []
    extra_pos: list[np.ndarray] = []
    count = n
    for k, (t, ok) in enumerate(zip(tables, present)):
        same = ok & (t == primary).all(axis=1)
        node_of[k, same] = np.flatnonzero(same)
        for j in range(k):  # the same extra state as an earlier table's
            dup = ok & ~same & (node_of[k] < 0) & present[j] & (t == tables[j]).all(axis=1) \
                & (node_of[j] >= n)
            node_of[k, dup] = node_of[j, dup]
        new = np.flatnonzero(ok & (node_of[k] < 0))
        node_of[k, new] = count + np.arange(len(new))
        count += len(new)
        extra_point.append(new)
        extra_pos.append(t[new])
    point_of = np.concatenate([np.arange(n)] + extra_point)
    positions = np.concatenate([primary] + extra_pos)
    # each edge joins the motor states its motor turn connects (one table's)
    u, v = env.edges[:, 0].astype(np.int64), env.edges[:, 1].astype(np.int64)
    motor = env.edge_motor.astype(np.int64) - 1
    steps = env.edge_steps.astype(np.int64)
    nu = np.full(len(u), -1, dtype=np.int64)
    nv = np.full(len(u), -1, dtype=np.int64)
    for k, (t, ok) in enumerate(zip(tables, present)):
        e = np.flatnonzero(nu < 0)  # the edges no earlier table joined
        a, b = u[e], v[e]
        d = t[b] - t[a]  # per motor (columns), only where both points are in this table
        turned = np.abs(d[np.arange(len(e)), motor[e]]) == steps[e]
        still = (d != 0).sum(axis=1) == 1
        fit = ok[a] & ok[b] & turned & still
        e, a, b = e[fit], a[fit], b[fit]
        nu[e], nv[e] = node_of[k, a], node_of[k, b]
    if (nu < 0).any():
        e = int(np.flatnonzero(nu < 0)[0])
        raise ParameterError(f"{env.name}: edge {u[e]}->{v[e]} turns no motor by "
                                f"{steps[e]} steps in any motor-position table")
    out = MotorStateEnvironment(
        section=env.section, points=np.ascontiguousarray(env.points[point_of]),
        edges=np.stack([nu, nv], axis=1).astype(env.edges.dtype),
        edge_motor=env.edge_motor, edge_steps=env.edge_steps,
        point_class=env.point_class[point_of], point_of=point_of,
        positions=positions.astype(np.int64), _up=env.straight_up)
    # the workspace's names: a robot of Environment 1 is a robot of Environment 1
    for attr in ("kind", "name", "class_names", "class_labels", "motors", "format_version",
                 "composition"):
        setattr(out, attr, getattr(env, attr))
    return out


_split_once = per_environment(_split)
#: Graphs kept by what determines them (a workspace is rebuilt, or read from the cache,
#: as a new object for every robot a process opens; at m = 1 a graph takes about 0.5 s)
_BY_KEY: dict[tuple[object, ...], Environment] = {}
_KEPT = 4


def motor_state_environment(env: Environment) -> Environment:
    """The workspace's motor-state graph (module docstring); the workspace itself where
    its points are one-to-one with motor positions. Built once per workspace type,
    section parameters and size in a process."""
    key = (type(env), env.section, env.format_version, env.n_points, env.n_edges)
    got = _BY_KEY.get(key)
    if got is None:
        got = _split_once(env)
        if got is env:
            return env
        while len(_BY_KEY) >= _KEPT:
            _BY_KEY.pop(next(iter(_BY_KEY)))
        _BY_KEY[key] = got
    return got
