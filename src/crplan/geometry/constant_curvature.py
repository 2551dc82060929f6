"""The constant-curvature workspace (``--env cc``, SPEC §10): each section bends as a
circular arc, as the prototype's backbone does, instead of turning as a rigid rod.

A section is an arc of length ``L`` (the section's ``radius`` parameter, 140 mm: 7 gaps of
20 mm). Motor positions ``s1, s2`` (steps from straight up, ``|s| <= M / 2``) give
``theta_x = s1 pi / M`` and ``theta_y = s2 pi / M`` -- one motor alone bends the section
exactly as far as the rigid-rod model turns it (350 steps = 90 degrees) -- and the section
bends by ``theta = hypot(theta_x, theta_y)`` in the plane at ``phi = atan2(theta_y,
theta_x)`` from the x axis; motor 1 positive bends toward +x, motor 2 positive toward -y
(Environment 1's convention). The tip depends only on the motor positions, not on the
order of the moves, so the workspace is the full grid of motor positions in steps of
``m``; an edge turns one motor by ``m`` steps. (The coupling of an upper section's
tendons through the lower one is not modelled: sections are independent, as in the
rigid-rod environments.)
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from crplan.errors import ParameterError
from crplan.geometry.section import SectionParameters
from crplan.geometry.workspace import Environment, HopBound, merge_edges, merge_points


def bend(steps: np.ndarray, section: SectionParameters) -> tuple[np.ndarray, np.ndarray]:
    """``(theta, phi)`` of motor positions ``steps`` (..., 2), in radians."""
    s = np.asarray(steps, dtype=float)
    theta_x = s[..., 0] * np.pi / section.motor_range
    theta_y = s[..., 1] * np.pi / section.motor_range
    return np.hypot(theta_x, theta_y), np.arctan2(theta_y, theta_x)


def arc_point(theta: np.ndarray, phi: np.ndarray, length: float | np.ndarray) -> np.ndarray:
    """The point at arc length ``length`` of an arc bent by ``theta`` over its whole
    length ``L`` -- pass ``theta * u / L`` and ``u`` for a backbone point -- in the
    section's base frame, shape (..., 3): ``(length / theta) ((1 - cos theta) cos phi,
    -(1 - cos theta) sin phi, sin theta)``, ``(0, 0, length)`` at ``theta = 0``.

    Examples
    --------
    >>> arc_point(np.array(np.pi / 2), np.array(0.0), 140.0).round(3).tolist()
    [89.127, 0.0, 89.127]
    """
    theta = np.asarray(theta, dtype=float)
    phi = np.asarray(phi, dtype=float)
    straight = theta == 0
    safe = np.where(straight, 1.0, theta)
    scale = np.asarray(length, dtype=float) / safe
    # 1 - cos theta as 2 sin^2(theta / 2): no cancellation at tiny bends
    radial = np.where(straight, 0.0, scale * 2.0 * np.sin(theta / 2.0) ** 2)
    axial = np.where(straight, length, scale * np.sin(theta))
    # + 0.0: no -0.0 in the coordinates
    return np.stack([radial * np.cos(phi), -radial * np.sin(phi) + 0.0,
                     axial * np.ones_like(phi)], axis=-1)


def tip_frame(theta: np.ndarray, phi: np.ndarray) -> np.ndarray:
    """The tip frame's rotation, shape (..., 3, 3): the base frame turned by ``theta``
    about the unit axis ``(sin phi, cos phi, 0)`` (Rodrigues), which takes the z axis
    onto the arc's tangent at the tip."""
    theta = np.asarray(theta, dtype=float)
    phi = np.asarray(phi, dtype=float)
    kx, ky = np.sin(phi), np.cos(phi)
    c, s = np.cos(theta), np.sin(theta)
    v = 1.0 - c
    zero = np.zeros_like(theta)
    rows = [[c + kx * kx * v, kx * ky * v, ky * s],
            [kx * ky * v, c + ky * ky * v, -kx * s],
            [-ky * s, kx * s, c + zero]]
    return np.stack([np.stack(r, axis=-1) for r in rows], axis=-2)


def tips(steps: np.ndarray, section: SectionParameters) -> np.ndarray:
    """The tip of a section at motor positions ``steps`` (..., 2), in its base frame."""
    theta, phi = bend(steps, section)
    return arc_point(theta, phi, section.radius)


@dataclass(eq=False, kw_only=True)
class ConstantCurvatureEnvironment(Environment):
    """The constant-curvature workspace of one section as arrays.

    Attributes (beyond :class:`~crplan.geometry.workspace.Environment`'s)
    ----------
    grid_coordinates : ndarray, shape (N, 2)
        Each point's motor coordinates ``(i, j)`` in activations (steps ``i m, j m``).

    Examples
    --------
    >>> env = ConstantCurvatureEnvironment.build(SectionParameters())
    >>> env.n_points, env.n_edges, env.points[env.straight_up].tolist()
    (121, 220, [0.0, 0.0, 140.0])
    """

    kind: ClassVar[int | str] = "cc"
    #: SPEC §10: section k's base frame is section k-1's tip frame (position and rotation)
    composition: ClassVar[str | None] = "rotate"
    name: ClassVar[str] = "constant-curvature"

    grid_coordinates: np.ndarray

    @classmethod
    def build(cls, section: SectionParameters) -> ConstantCurvatureEnvironment:
        """Every motor-position pair on the grid of ``steps_per_move``."""
        k = section.activations_to_quarter
        side = 2 * k + 1
        i, j = (a.ravel() for a in np.meshgrid(np.arange(-k, k + 1), np.arange(-k, k + 1),
                                               indexing="ij"))
        coords = np.stack([i, j], axis=1)
        points, ids = merge_points(tips(coords * section.steps_per_move, section))
        n = len(points)
        grid = np.empty((side, side), dtype=np.int64)
        grid[i + k, j + k] = ids
        edges, motor = merge_edges(
            n, np.concatenate([grid[:-1, :].ravel(), grid[:, :-1].ravel()]),
            np.concatenate([grid[1:, :].ravel(), grid[:, 1:].ravel()]),
            np.concatenate([np.full(side * (side - 1), 1), np.full(side * (side - 1), 2)]))
        grid_coordinates = np.zeros((n, 2), dtype=np.int32)
        grid_coordinates[ids] = coords
        return cls(section=section, points=points, edges=edges, edge_motor=motor,
                   edge_steps=np.full(len(edges), section.steps_per_move, dtype=np.int32),
                   point_class=np.zeros(n, dtype=np.int8), grid_coordinates=grid_coordinates)

    @property
    def straight_up(self) -> int:
        """The point with both motors at 0 steps."""
        return int(np.flatnonzero((self.grid_coordinates == 0).all(axis=1))[0])

    def hop_bound(self) -> HopBound:
        """Manhattan distance in motor coordinates: exact (one point per pair, each move
        changes one coordinate by one)."""
        return HopBound(coordinates=self.grid_coordinates)

    def motor_position_tables(self) -> tuple[np.ndarray, ...]:
        return (self.grid_coordinates * self.section.steps_per_move,)

    def motor_coordinates(self, index: int) -> dict[str, list[int] | None]:
        return {"motors": [int(x) for x in self.grid_coordinates[self.check_index(index)]]}

    def motor_pairs(self) -> tuple[np.ndarray, np.ndarray]:
        steps = self.grid_coordinates * self.section.steps_per_move
        return steps, self.points

    def tip_rotations(self, indices: np.ndarray) -> np.ndarray:
        """The arc's tip frame (:func:`tip_frame`): the next section's base frame."""
        theta, phi = bend(self.grid_coordinates[np.asarray(indices, dtype=np.int64)]
                          * self.section.steps_per_move, self.section)
        return tip_frame(theta, phi)


def largest_distinct(steps: np.ndarray, d: np.ndarray, n: int = 5) -> list[int]:
    """The indices of the ``n`` pairs of largest distance ``d``, one per motor position
    (Environment 1's two families share some positions: each is listed once), largest
    first (ties in the pairs' order).

    Examples
    --------
    >>> largest_distinct(np.array([[1, 1], [2, 2], [1, 1]]), np.array([5.0, 3.0, 5.0]), 2)
    [0, 1]
    """
    chosen: list[int] = []
    seen: set[tuple[int, int]] = set()
    for k in np.argsort(-d, kind="stable"):
        key = (int(steps[k, 0]), int(steps[k, 1]))
        if key not in seen:
            seen.add(key)
            chosen.append(int(k))
        if len(chosen) == n:
            break
    return chosen


def compare_models(rigid: Environment) -> dict[str, Any]:
    """Distances (mm) between a rigid-rod workspace's tips and the constant-curvature tips
    at the same motor positions (:meth:`Environment.motor_pairs`: every motor-position
    pair of its model, in the convention motor 1 toward +x, motor 2 toward -y); the five
    largest, one per motor position (:func:`largest_distinct`).

    Examples
    --------
    >>> from crplan.geometry.two_stage import TwoStageEnvironment
    >>> r = compare_models(TwoStageEnvironment.build(SectionParameters()))
    >>> r["pairs"], round(r["mean_mm"], 1), round(r["max_mm"], 1)
    (242, 79.2, 111.0)
    """
    if isinstance(rigid, ConstantCurvatureEnvironment):
        raise ParameterError(f"environment {rigid.kind!r} is the constant-curvature model "
                             f"itself (every distance 0): expected a rigid-rod workspace, "
                             f"e.g. --env 1 or --env 2")
    steps, rod = rigid.motor_pairs()
    arc = tips(steps, rigid.section)
    d = np.linalg.norm(rod - arc, axis=1)
    worst = largest_distinct(steps, d)
    return {
        "environment": rigid.kind,
        "steps_per_move": rigid.section.steps_per_move,
        "pairs": int(d.size),
        "mean_mm": float(d.mean()),
        "max_mm": float(d.max()),
        "median_mm": float(np.median(d)),
        "largest": [{"motor_steps": [int(x) for x in steps[k]],
                     "rigid_tip_mm": [float(x) for x in rod[k]],
                     "cc_tip_mm": [float(x) for x in arc[k]],
                     "distance_mm": float(d[k])} for k in worst],
    }
