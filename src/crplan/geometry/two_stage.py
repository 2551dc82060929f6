"""Environment 1, "two-stage" (paper §3.2, SPEC §2): a main arc, then one additional arc.

Two families of points: motor 1 first, ``(R sin a, -R cos a sin b, R cos a cos b)``, and
motor 2 first, ``(R cos b sin a, -R sin b, R cos b cos a)``, with ``a = i phi``,
``b = j phi`` and ``i, j`` in ``-K..K``. Points that coincide are merged (the multi-path
points), self-loops dropped.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import ClassVar

import numpy as np

from crplan.geometry.section import SectionParameters
from crplan.geometry.workspace import (
    NO_POSITION,
    Environment,
    merge_edges,
    merge_points,
    section_trig,
)

#: Point classes (SPEC §2), the values of ``point_class``.
MULTI_PATH = 0
MOTOR1_FIRST = 1
MOTOR2_FIRST = 2


@dataclass(eq=False, kw_only=True)
class TwoStageEnvironment(Environment):
    """Environment 1 as arrays.

    Attributes (beyond :class:`~crplan.geometry.workspace.Environment`'s)
    ----------
    motor1_first_coordinates, motor2_first_coordinates : ndarray, shape (N, 2)
        Motor coordinates ``(i, j)`` (activations of motor 1 and motor 2) of each point
        in each family; :data:`NO_POSITION` where the point is not in the family.

    Examples
    --------
    >>> env = TwoStageEnvironment.build(SectionParameters())
    >>> env.n_points, env.n_edges, env.straight_up
    (165, 180, 82)
    """

    kind: ClassVar[int | str] = 1
    name: ClassVar[str] = "two-stage"
    class_names: ClassVar[tuple[str, ...]] = ("multi_path", "motor1_first", "motor2_first")
    class_labels: ClassVar[tuple[str, ...]] = (
        "multi-path", "single-path, motor 1 first", "single-path, motor 2 first")

    motor1_first_coordinates: np.ndarray
    motor2_first_coordinates: np.ndarray

    @classmethod
    def build(cls, section: SectionParameters) -> TwoStageEnvironment:
        """Build Environment 1 of a section (edges in :meth:`search_order`)."""
        big_k = section.activations_to_quarter
        side = 2 * big_k + 1
        ki, kj, fam1, fam2 = _families(section)
        points, ids = merge_points(np.concatenate([fam1, fam2]))
        n = len(points)
        g = side * side
        id1, id2 = ids[:g].reshape(side, side), ids[g:].reshape(side, side)
        arcs = [
            # motor 1 first: main arc (j = 0) moves motor 1, additional arcs (fixed i) motor 2
            (id1[:-1, big_k], id1[1:, big_k], 1),
            (id1[:, :-1].ravel(), id1[:, 1:].ravel(), 2),
            # motor 2 first: main arc (i = 0) moves motor 2, additional arcs (fixed j) motor 1
            (id2[big_k, :-1], id2[big_k, 1:], 2),
            (id2[:-1, :].ravel(), id2[1:, :].ravel(), 1),
        ]
        edges, motor = merge_edges(
            n, np.concatenate([a for a, _, _ in arcs]), np.concatenate([b for _, b, _ in arcs]),
            np.concatenate([np.full(len(a), mo) for a, _, mo in arcs]))
        in1 = np.zeros(n, dtype=bool)
        in1[ids[:g]] = True
        in2 = np.zeros(n, dtype=bool)
        in2[ids[g:]] = True
        point_class = np.where(in1 & in2, MULTI_PATH, np.where(in1, MOTOR1_FIRST, MOTOR2_FIRST))
        env = cls(
            section=section, points=points, edges=edges, edge_motor=motor,
            edge_steps=np.full(len(edges), section.steps_per_move, dtype=np.int32),
            point_class=point_class.astype(np.int8),
            motor1_first_coordinates=_family_coordinates(n, ids[:g], ki, kj),
            motor2_first_coordinates=_family_coordinates(n, ids[g:], ki, kj),
        )
        # edges in arc order: the edges of each arc get consecutive ids, so a search along
        # the arcs reads their costs from neighbouring memory
        rank = np.empty(n, dtype=np.int64)
        rank[env.search_order()] = np.arange(n)
        lo = np.minimum(rank[edges[:, 0]], rank[edges[:, 1]])
        hi = np.maximum(rank[edges[:, 0]], rank[edges[:, 1]])
        perm = np.lexsort((hi, lo))
        return replace(env, edges=np.ascontiguousarray(edges[perm]), edge_motor=motor[perm],
                       edge_steps=env.edge_steps[perm])

    def search_order(self) -> np.ndarray:
        """The arcs' points next to each other: the motor-1-first family sorted by motor
        coordinates ``(i, j)`` (its additional arcs, at fixed ``i``, become runs), then
        the points only in the other family by ``(j, i)``."""
        c1 = self.motor1_first_coordinates.astype(np.int64)
        c2 = self.motor2_first_coordinates.astype(np.int64)
        k = self.section.activations_to_quarter
        span = 2 * k + 1
        family1 = c1[:, 0] != NO_POSITION
        key = np.where(family1, (c1[:, 0] + k) * span + (c1[:, 1] + k),
                       span * span + (c2[:, 1] + k) * span + (c2[:, 0] + k))
        return np.argsort(key, kind="stable")

    def motor_position_tables(self) -> tuple[np.ndarray, ...]:
        m = self.section.steps_per_move
        return tuple(np.where(c == NO_POSITION, NO_POSITION, c * m) for c in (
            self.motor1_first_coordinates, self.motor2_first_coordinates))

    def motor_pairs(self) -> tuple[np.ndarray, np.ndarray]:
        """Both families' motor-position pairs (``(2K + 1)^2`` each, before points that
        coincide are merged) with their tips; motor 2 positive moves toward -y."""
        ki, kj, fam1, fam2 = _families(self.section)
        steps = np.stack([ki, kj], axis=1) * self.section.steps_per_move
        return np.concatenate([steps, steps]), np.concatenate([fam1, fam2])

    def motor_coordinates(self, index: int) -> dict[str, list[int] | None]:
        """Motor coordinates ``(i, j)`` of a point in each family it belongs to."""
        i = self.check_index(index)
        out: dict[str, list[int] | None] = {}
        for name, arr in (("motor1_first", self.motor1_first_coordinates),
                          ("motor2_first", self.motor2_first_coordinates)):
            c = arr[i]
            out[name] = None if c[0] == NO_POSITION else [int(c[0]), int(c[1])]
        return out

    def _info_classes(self) -> dict[str, object]:
        counts = self.class_counts()
        return {"multi_path": counts["multi_path"],
                "single_path": {"motor1_first": counts["motor1_first"],
                                "motor2_first": counts["motor2_first"]}}


def _families(section: SectionParameters
              ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Motor coordinates ``i, j`` of the grid ``(2K + 1)^2`` (i major) and each family's
    tips there: motor 1 first ``(R sin a, -R cos a sin b, R cos a cos b)``, motor 2 first
    ``(R cos b sin a, -R sin b, R cos b cos a)``."""
    k, s, c = section_trig(section)
    r = section.radius
    gi, gj = np.meshgrid(np.arange(k.size), np.arange(k.size), indexing="ij")
    ii, jj = gi.ravel(), gj.ravel()
    fam1 = np.stack([r * s[ii], -r * c[ii] * s[jj], r * c[ii] * c[jj]], axis=1)
    fam2 = np.stack([r * c[jj] * s[ii], -r * s[jj], r * c[jj] * c[ii]], axis=1)
    return k[ii], k[jj], fam1, fam2


def _family_coordinates(n: int, ids: np.ndarray, i: np.ndarray, j: np.ndarray) -> np.ndarray:
    """Per point, the family's motor coordinates with the fewest activations."""
    out = np.full((n, 2), NO_POSITION, dtype=np.int32)
    order = np.lexsort((np.abs(i) + np.abs(j), ids))
    ids_o = ids[order]
    first = np.ones(len(order), dtype=bool)
    first[1:] = ids_o[1:] != ids_o[:-1]
    sel = order[first]
    out[ids[sel], 0] = i[sel]
    out[ids[sel], 1] = j[sel]
    return out
