"""A workspace type of our own making, written as one module: the proof that the
workspace protocol is enough (registered by the tests that use it).

A flat square grid of ``(2K + 1)^2`` stop points at height R above the base, ``m``
motor steps apart per move: motor 1 moves along x, motor 2 along y. Nothing in crplan
knows it; it only subclasses :class:`~crplan.geometry.workspace.Environment` and builds
its arrays (index order by (y, x, z), as every workspace).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from crplan.geometry.section import SectionParameters
from crplan.geometry.workspace import Environment, merge_edges, merge_points


@dataclass(eq=False, kw_only=True)
class SquareGrid(Environment):
    kind: ClassVar[int | str] = "grid"
    name: ClassVar[str] = "square grid"
    class_names: ClassVar[tuple[str, ...]] = ("centre", "rim")
    class_labels: ClassVar[tuple[str, ...]] = ("centre", "rim")

    steps: np.ndarray  # (N, 2) motor positions in steps

    #: Grid spacing in mm.
    SPACING: ClassVar[float] = 10.0

    @classmethod
    def build(cls, section: SectionParameters) -> SquareGrid:
        k = section.activations_to_quarter
        i, j = (a.ravel() for a in np.meshgrid(np.arange(-k, k + 1), np.arange(-k, k + 1),
                                               indexing="ij"))
        raw = np.stack([i * cls.SPACING, j * cls.SPACING, np.full(i.size, section.radius)],
                       axis=1)
        points, ids = merge_points(raw)
        side = 2 * k + 1
        grid = np.empty((side, side), dtype=np.int64)
        grid[i + k, j + k] = ids
        u = np.concatenate([grid[:-1, :].ravel(), grid[:, :-1].ravel()])
        v = np.concatenate([grid[1:, :].ravel(), grid[:, 1:].ravel()])
        motor = np.concatenate([np.full(side * (side - 1), 1), np.full(side * (side - 1), 2)])
        edges, edge_motor = merge_edges(len(points), u, v, motor)
        steps = np.zeros((len(points), 2), dtype=np.int32)
        steps[ids, 0] = i * section.steps_per_move
        steps[ids, 1] = j * section.steps_per_move
        rim = (np.abs(i) == k) | (np.abs(j) == k)
        point_class = np.zeros(len(points), dtype=np.int8)
        point_class[ids[rim]] = 1
        return cls(section=section, points=points, edges=edges, edge_motor=edge_motor,
                   edge_steps=np.full(len(edges), section.steps_per_move, dtype=np.int32),
                   point_class=point_class, steps=steps)

    @property
    def straight_up(self) -> int:
        return int(np.flatnonzero((self.steps == 0).all(axis=1))[0])

    def motor_position_tables(self) -> tuple[np.ndarray, ...]:
        return (self.steps,)
