"""Environment 2, "diamond" (paper §3.2, SPEC §2): motor coordinates with ``|i| + |j| <= K``.

One point per motor-coordinate pair, ``x = R sin(i phi)``, ``y = R sin(j phi)``,
``z = sqrt(R^2 - x^2 - y^2)``; a move changes ``i`` (motor 1) or ``j`` (motor 2) by one.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from typing import ClassVar

import numpy as np

from crplan.geometry.section import SectionParameters
from crplan.geometry.workspace import (
    Environment,
    HopBound,
    merge_edges,
    merge_points,
    section_trig,
)


@dataclass(eq=False, kw_only=True)
class DiamondEnvironment(Environment):
    """Environment 2 as arrays.

    Attributes (beyond :class:`~crplan.geometry.workspace.Environment`'s)
    ----------
    grid_coordinates : ndarray, shape (N, 2)
        Each point's motor coordinates ``(i, j)`` (one point per pair).

    Examples
    --------
    >>> env = DiamondEnvironment.build(SectionParameters())
    >>> env.n_points, env.straight_up
    (61, 30)
    """

    kind: ClassVar[int | str] = 2
    name: ClassVar[str] = "diamond"
    class_names: ClassVar[tuple[str, ...]] = ("multi_path",)
    class_labels: ClassVar[tuple[str, ...]] = ("multi-path",)

    grid_coordinates: np.ndarray

    @classmethod
    def build(cls, section: SectionParameters) -> DiamondEnvironment:
        """Build Environment 2 of a section (edges sorted)."""
        k, s, _ = section_trig(section)
        big_k = section.activations_to_quarter
        r = section.radius
        side = k.size
        ii, jj = np.meshgrid(np.arange(side), np.arange(side), indexing="ij")
        inside = np.abs(k[ii]) + np.abs(k[jj]) <= big_k
        gi, gj = ii[inside], jj[inside]
        x, y = r * s[gi], r * s[gj]
        z = np.sqrt(np.maximum(r * r - x * x - y * y, 0.0))
        points, ids = merge_points(np.stack([x, y, z], axis=1))
        n = len(points)
        grid = np.full((side, side), -1, dtype=np.int64)
        grid[gi, gj] = ids
        a1, b1 = grid[:-1, :].ravel(), grid[1:, :].ravel()
        ok1 = (a1 >= 0) & (b1 >= 0)
        a2, b2 = grid[:, :-1].ravel(), grid[:, 1:].ravel()
        ok2 = (a2 >= 0) & (b2 >= 0)
        edges, motor = merge_edges(
            n, np.concatenate([a1[ok1], a2[ok2]]), np.concatenate([b1[ok1], b2[ok2]]),
            np.concatenate([np.full(ok1.sum(), 1), np.full(ok2.sum(), 2)]))
        coords = np.zeros((n, 2), dtype=np.int32)
        coords[ids, 0] = k[gi]
        coords[ids, 1] = k[gj]
        return cls(section=section, points=points, edges=edges, edge_motor=motor,
                   edge_steps=np.full(len(edges), section.steps_per_move, dtype=np.int32),
                   point_class=np.zeros(n, dtype=np.int8), grid_coordinates=coords)

    def hop_bound(self) -> HopBound:
        """Manhattan distance in motor coordinates (exact here: one point per pair, one
        coordinate changed by one per move) and the row-aware move lengths."""
        return HopBound(coordinates=self.grid_coordinates,
                        move_lengths=self.move_length_prefix)

    @cached_property
    def move_length_prefix(self) -> np.ndarray:
        """Lower bounds on the length of a path's moves, row by row, as prefix sums.

        In the diamond a motor-1 move ``k -> k + 1`` changes x by an amount fixed by
        ``k``, but its length grows with the row's distance from the axis ``j = 0``.
        ``T[0, r + K, i + K]`` sums, over the transitions ``k = -K .. i - 1``, the
        shortest such move in any row at least as far from the axis as row ``r`` on its
        side (any row at all for ``r = 0``); ``T[1]`` is the same for motor 2 by column.
        So a path whose motor-1 moves all lie in rows at least as far out as row ``r``
        travels at least ``|T[0, r + K, i_u + K] - T[0, r + K, i_g + K]|`` mm in them
        (transitions missing from a row count 0). Shape (2, 2K + 1, 2K + 1).
        """
        coords = self.grid_coordinates.astype(np.int64)
        big_k = int(np.abs(coords).max()) if self.n_points else 0
        width = 2 * big_k + 1
        out = np.zeros((2, width, width))
        u, v = self.edges[:, 0], self.edges[:, 1]
        lengths = self.edge_lengths()
        for axis in (0, 1):
            moves = coords[u, axis] != coords[v, axis]
            step = np.minimum(coords[u, axis], coords[v, axis])[moves] + big_k
            row = coords[u, 1 - axis][moves] + big_k
            shortest = np.full((width, max(width - 1, 0)), np.inf)
            np.minimum.at(shortest, (row, step), lengths[moves])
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

    def motor_position_tables(self) -> tuple[np.ndarray, ...]:
        return (self.grid_coordinates * self.section.steps_per_move,)

    def motor_pairs(self) -> tuple[np.ndarray, np.ndarray]:
        """Every point's motor positions with its tip. Here motor 2 positive moves toward
        +y; the pairs follow the protocol's convention (toward -y), so its sign flips."""
        steps = self.grid_coordinates.astype(np.int64) * self.section.steps_per_move
        return steps * np.array([1, -1]), self.points

    def motor_coordinates(self, index: int) -> dict[str, list[int] | None]:
        """The point's motor coordinates ``(i, j)`` (the same whichever motor moves
        first)."""
        c = [int(x) for x in self.grid_coordinates[self.check_index(index)]]
        return {"motor1_first": c, "motor2_first": list(c)}

    def _info_classes(self) -> dict[str, object]:
        return {"multi_path": self.n_points,
                "single_path": {"motor1_first": 0, "motor2_first": 0}}
