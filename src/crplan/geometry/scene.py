"""Obstacles around the robot: the scene file of SPEC §10 and exact distances to it.

A scene is ``{"obstacles": [...], "body_radius": 15}`` in mm, in the robot's base frame,
with obstacles

- ``{"type": "sphere", "center": [x, y, z], "radius": r}``,
- ``{"type": "box", "min": [x, y, z], "max": [x, y, z]}`` (axis-aligned),
- ``{"type": "cylinder", "base": [x, y, z], "axis": [x, y, z], "radius": r,
  "height": h}`` (a solid capped cylinder from ``base`` along the unit ``axis`` for
  ``height`` mm; the axis need not be given unit length, it must not be zero).

:meth:`Scene.distance` is the exact Euclidean distance from points to the nearest
obstacle's surface (0 inside one), vectorised with numpy; :func:`scene_distance` is its
compiled twin over the packed arrays of :meth:`Scene.arrays`, for inner loops. Every
obstacle is a closed-form distance, so a query costs O(points x obstacles): scenes here
have a handful of obstacles; a KD-tree or grid would pay only from hundreds of them
(see docs/decisions.md, "Whole-body planning among obstacles").

Examples
--------
>>> s = Scene.from_dict({"obstacles": [{"type": "sphere", "center": [0, 0, 100],
...                                      "radius": 10}]})
>>> s.distance(np.array([[0.0, 0.0, 130.0], [0.0, 0.0, 100.0]])).tolist()
[20.0, 0.0]
"""

from __future__ import annotations

import json
import math
import os
import stat
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numba import njit

from crplan.errors import CrplanError

#: The body radius (mm) of the prototype's disks when a scene does not give one.
DEFAULT_BODY_RADIUS = 15.0

#: Largest scene file read (bytes) and most obstacles accepted.
MAX_SCENE_BYTES = 1_000_000
MAX_OBSTACLES = 10_000

#: Largest magnitude of a scene's coordinate or length (mm), as for ``--goal-point``: far
#: beyond any robot's reach, and small enough that squared distances cannot overflow.
MAX_SCENE_MM = 1_000_000.0

_KEYS = {
    "sphere": ("center", "radius"),
    "box": ("min", "max"),
    "cylinder": ("base", "axis", "radius", "height"),
}


class SceneError(CrplanError, ValueError):
    """A scene file or dictionary is malformed."""


def _in_range(v: Any) -> bool:
    """A number (not a bool) of magnitude at most :data:`MAX_SCENE_MM` (an int too large
    for a float, NaN and infinities are not)."""
    if not isinstance(v, (int, float)) or isinstance(v, bool):
        return False
    try:
        return math.isfinite(float(v)) and abs(float(v)) <= MAX_SCENE_MM
    except OverflowError:
        return False


def _shown(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 80 else text[:77] + "..."


def _vector(value: Any, what: str) -> np.ndarray:
    if (not isinstance(value, (list, tuple)) or len(value) != 3
            or not all(_in_range(v) for v in value)):
        raise SceneError(f"{what} {_shown(value)}: expected three finite numbers [x, y, z] "
                         f"in mm, each within +-{MAX_SCENE_MM:g}")
    return np.asarray(value, dtype=float)


def _number(value: Any, what: str, positive: bool = False) -> float:
    if not _in_range(value) or value < 0 or (positive and value == 0):
        bound = "> 0" if positive else ">= 0"
        raise SceneError(f"{what} {_shown(value)}: expected a finite number {bound} (mm), "
                         f"at most {MAX_SCENE_MM:g}")
    return float(value)


@dataclass(frozen=True)
class Scene:
    """Obstacles as packed arrays (mm, robot base frame) and the body radius.

    Attributes
    ----------
    spheres : ndarray (ns, 4)
        ``x, y, z, radius``.
    boxes : ndarray (nb, 6)
        ``min x, y, z, max x, y, z``.
    cylinders : ndarray (nc, 8)
        ``base x, y, z, unit axis x, y, z, radius, height``.
    body_radius : float
        The robot body's radius around its backbone (mm).
    """

    spheres: np.ndarray = field(default_factory=lambda: np.zeros((0, 4)))
    boxes: np.ndarray = field(default_factory=lambda: np.zeros((0, 6)))
    cylinders: np.ndarray = field(default_factory=lambda: np.zeros((0, 8)))
    body_radius: float = DEFAULT_BODY_RADIUS

    # ------------------------------------------------------------ reading
    @classmethod
    def load(cls, path: str | Path) -> Scene:
        """Read and check a scene file (JSON, SPEC §10)."""
        p = Path(path)
        try:
            raw = _read_regular(p, MAX_SCENE_BYTES + 1)
            if raw is None:
                raise SceneError(f"scene file {str(p)!r} is not a regular file (a folder, a "
                                 f"device or a FIFO): expected a JSON file")
            if len(raw) > MAX_SCENE_BYTES:
                raise SceneError(f"scene file {str(p)!r} has more than {MAX_SCENE_BYTES} "
                                 f"bytes: expected at most {MAX_SCENE_BYTES}")
            text = raw.decode("utf-8")
        except (OSError, UnicodeDecodeError) as exc:
            raise SceneError(f"scene file {str(p)!r} cannot be read: "
                             f"{type(exc).__name__}") from None
        try:
            data = json.loads(text)
        except (json.JSONDecodeError, RecursionError) as exc:
            msg = getattr(exc, "msg", type(exc).__name__)
            raise SceneError(f"scene file {str(p)!r} is not JSON: {msg}") from None
        return cls.from_dict(data)

    @classmethod
    def from_dict(cls, data: Any) -> Scene:
        """A scene from its JSON value, every key and number checked."""
        if not isinstance(data, dict):
            raise SceneError(f"scene {type(data).__name__}: expected an object "
                             f'{{"obstacles": [...], "body_radius": 15}}')
        unknown = sorted(set(data) - {"obstacles", "body_radius"})
        if unknown:
            raise SceneError(f"scene key {unknown[0]!r}: expected obstacles, body_radius")
        body_radius = _number(data.get("body_radius", DEFAULT_BODY_RADIUS), "body_radius")
        obstacles = data.get("obstacles", [])
        if not isinstance(obstacles, list):
            raise SceneError(f"obstacles {type(obstacles).__name__}: expected a list")
        if len(obstacles) > MAX_OBSTACLES:
            raise SceneError(f"{len(obstacles)} obstacles: expected at most {MAX_OBSTACLES}")
        rows: dict[str, list[np.ndarray]] = {k: [] for k in _KEYS}
        for k, ob in enumerate(obstacles):
            kind, row = _obstacle(ob, f"obstacle {k}")
            rows[kind].append(row)
        packed = {kind: np.array(r, dtype=float).reshape(len(r), w) for (kind, r), w in
                  zip(rows.items(), (4, 6, 8))}
        return cls(packed["sphere"], packed["box"], packed["cylinder"], body_radius)

    def as_dict(self) -> dict[str, Any]:
        """The scene as its JSON value (axes unit length)."""
        obstacles: list[dict[str, Any]] = []
        for s in self.spheres.tolist():
            obstacles.append({"type": "sphere", "center": s[:3], "radius": s[3]})
        for b in self.boxes.tolist():
            obstacles.append({"type": "box", "min": b[:3], "max": b[3:]})
        for c in self.cylinders.tolist():
            obstacles.append({"type": "cylinder", "base": c[:3], "axis": c[3:6],
                              "radius": c[6], "height": c[7]})
        return {"obstacles": obstacles, "body_radius": self.body_radius}

    @property
    def n_obstacles(self) -> int:
        return len(self.spheres) + len(self.boxes) + len(self.cylinders)

    @property
    def arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(spheres, boxes, cylinders)`` as contiguous float arrays, for
        :func:`scene_distance`."""
        return (np.ascontiguousarray(self.spheres, dtype=np.float64),
                np.ascontiguousarray(self.boxes, dtype=np.float64),
                np.ascontiguousarray(self.cylinders, dtype=np.float64))

    # ------------------------------------------------------------ distances
    def distance(self, points: np.ndarray) -> np.ndarray:
        """Exact Euclidean distance (mm) from each point (n, 3) to the nearest obstacle
        surface, 0 inside an obstacle, ``inf`` in an empty scene; shape (n,).

        Examples
        --------
        >>> s = Scene.from_dict({"obstacles": [{"type": "box", "min": [0, 0, 0],
        ...                                      "max": [1, 1, 1]}]})
        >>> s.distance(np.array([[4.0, 5.0, 0.5]])).tolist()
        [5.0]
        """
        p = np.asarray(points, dtype=float).reshape(-1, 3)
        best = np.full(len(p), np.inf)
        for s in self.spheres:
            best = np.minimum(best, np.maximum(np.linalg.norm(p - s[:3], axis=1) - s[3], 0.0))
        for b in self.boxes:
            d = np.maximum(np.maximum(b[:3] - p, p - b[3:]), 0.0)
            best = np.minimum(best, np.linalg.norm(d, axis=1))
        for c in self.cylinders:
            rel = p - c[:3]
            t = rel @ c[3:6]
            radial = np.linalg.norm(rel - t[:, None] * c[3:6], axis=1)
            dr = np.maximum(radial - c[6], 0.0)
            dt = np.maximum(np.maximum(-t, t - c[7]), 0.0)
            best = np.minimum(best, np.hypot(dr, dt))
        return best


def _read_regular(path: Path, limit: int) -> bytes | None:
    """At most ``limit`` bytes of ``path``, or ``None`` if it is not a regular file:
    opened without blocking (a FIFO would wait for a writer) and checked on the open
    descriptor, so what is read is what was checked."""
    fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0))
    try:
        if not stat.S_ISREG(os.fstat(fd).st_mode):
            return None
        chunks, size = [], 0
        while size < limit and (chunk := os.read(fd, min(1 << 20, limit - size))):
            chunks.append(chunk)
            size += len(chunk)
        return b"".join(chunks)
    finally:
        os.close(fd)


def _obstacle(ob: Any, what: str) -> tuple[str, np.ndarray]:
    """One obstacle's kind and packed row, or a :class:`SceneError` naming the value."""
    if not isinstance(ob, dict):
        raise SceneError(f"{what} {ob!r}: expected an object with a 'type'")
    kind = ob.get("type")
    if not isinstance(kind, str) or kind not in _KEYS:
        raise SceneError(f"{what} type {_shown(kind)}: expected one of {', '.join(_KEYS)}")
    keys = _KEYS[kind]
    unknown = sorted(set(ob) - set(keys) - {"type"})
    if unknown:
        raise SceneError(f"{what} ({kind}) key {unknown[0]!r}: expected {', '.join(keys)}")
    missing = [k for k in keys if k not in ob]
    if missing:
        raise SceneError(f"{what} ({kind}) lacks {missing[0]!r}: expected {', '.join(keys)}")
    if kind == "sphere":
        return kind, np.concatenate([_vector(ob["center"], f"{what} center"),
                                     [_number(ob["radius"], f"{what} radius")]])
    if kind == "box":
        lo, hi = _vector(ob["min"], f"{what} min"), _vector(ob["max"], f"{what} max")
        bad = np.flatnonzero(lo > hi)
        if bad.size:
            coordinate = "xyz"[int(bad[0])]
            raise SceneError(f"{what} min {ob['min']!r} > max {ob['max']!r} on {coordinate}: "
                             f"expected min <= max")
        return kind, np.concatenate([lo, hi])
    axis = _vector(ob["axis"], f"{what} axis")
    norm = float(np.linalg.norm(axis))
    if not norm > 1e-9:
        raise SceneError(f"{what} axis {ob['axis']!r}: expected a non-zero direction")
    return kind, np.concatenate([_vector(ob["base"], f"{what} base"), axis / norm,
                                 [_number(ob["radius"], f"{what} radius"),
                                  _number(ob["height"], f"{what} height")]])


# ---------------------------------------------------------------- compiled twin
def _scene_distance_py(points: np.ndarray, spheres: np.ndarray, boxes: np.ndarray,
                       cylinders: np.ndarray) -> np.ndarray:
    """The distance of each point (n, 3) to the nearest obstacle (the same formulas as
    :meth:`Scene.distance`, written as loops for numba)."""
    n = points.shape[0]
    out = np.empty(n)
    for i in range(n):
        out[i] = _point_distance(points[i, 0], points[i, 1], points[i, 2],
                                 spheres, boxes, cylinders)
    return out


def _point_distance_py(x: float, y: float, z: float, spheres: np.ndarray, boxes: np.ndarray,
                       cylinders: np.ndarray) -> float:
    """Distance (mm) of one point to the nearest obstacle surface (0 inside)."""
    best = np.inf
    for k in range(spheres.shape[0]):
        dx, dy, dz = x - spheres[k, 0], y - spheres[k, 1], z - spheres[k, 2]
        d = math.sqrt(dx * dx + dy * dy + dz * dz) - spheres[k, 3]
        best = min(best, max(d, 0.0))
    for k in range(boxes.shape[0]):
        dx = max(boxes[k, 0] - x, x - boxes[k, 3], 0.0)
        dy = max(boxes[k, 1] - y, y - boxes[k, 4], 0.0)
        dz = max(boxes[k, 2] - z, z - boxes[k, 5], 0.0)
        best = min(best, math.sqrt(dx * dx + dy * dy + dz * dz))
    for k in range(cylinders.shape[0]):
        rx, ry, rz = x - cylinders[k, 0], y - cylinders[k, 1], z - cylinders[k, 2]
        t = rx * cylinders[k, 3] + ry * cylinders[k, 4] + rz * cylinders[k, 5]
        qx, qy, qz = rx - t * cylinders[k, 3], ry - t * cylinders[k, 4], rz - t * cylinders[k, 5]
        dr = max(math.sqrt(qx * qx + qy * qy + qz * qz) - cylinders[k, 6], 0.0)
        dt = max(-t, t - cylinders[k, 7], 0.0)
        best = min(best, math.sqrt(dr * dr + dt * dt))
    return best


#: Compiled: the distance of one point ``(x, y, z, spheres, boxes, cylinders)``, for
#: kernels that call it per backbone point.
point_distance = njit(cache=True, nogil=True)(_point_distance_py)
_point_distance = point_distance
#: :data:`point_distance` inlined into its caller (numba IR inlining): for kernels that
#: call it in their innermost loop, where a call's reference counting of the obstacle
#: arrays cost more than the distance itself.
point_distance_inlined = njit(cache=True, nogil=True, inline="always")(_point_distance_py)
#: Compiled: :meth:`Scene.distance` over :attr:`Scene.arrays`, ``(points, spheres, boxes,
#: cylinders) -> (n,)``.
scene_distance = njit(cache=True, nogil=True)(_scene_distance_py)
