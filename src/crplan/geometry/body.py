"""The robot's body among obstacles: backbones of S sections and their clearance.

A robot of ``S`` sections of one workspace type stands in a :class:`~crplan.geometry.
scene.Scene`. Section k's base is section k-1's tip frame (position and rotation,
SPEC §10). Each section's backbone is

- on the constant-curvature workspace (``--env cc``), the circular arc of SPEC §10
  (:func:`crplan.geometry.constant_curvature.arc_point`), at any motor positions (floats
  too: continuous planners such as OMPL's sample between the grid's stops);
- on the rigid-rod workspaces (Environments 1 and 2), the straight segment from the
  section's base to its tip, turned by the workspace's ``tip_rotations`` (the rotating
  composition); only the workspace's stops are configurations.

The backbone is sampled at ``n`` points at most ``spacing`` (2 mm) apart along every
section (arc length ``u = L k / n``, ``k = 1..n``, plus the robot's base). A
configuration's **clearance** is the smallest distance from a sample to an obstacle
minus the body radius (negative: a collision); it is *free* when its clearance is >= 0.
Between two samples the body is within ``spacing / 2`` of one (chord <= arc), so the
true clearance is at least the sampled one minus ``spacing / 2`` (tested).

A **move** turns one motor of one section by ``m`` steps; it is free when every
intermediate motor step is. On the arc model that can be proved without visiting them:
the whole robot is one curve whose body-frame curvature is ``(theta_y, theta_x, 0) / L``
on each section, linear in the motor steps, so one motor step of section ``j`` changes
it by ``delta / L`` (``delta = pi / motor_range`` rad) on that section only. Two curves
from the same base frame whose curvatures differ by ``dw(s)`` have frames at most
``int_0^s |dw|`` apart (the rotation metric is bi-invariant) and points at most
``int_0^s int_0^s' |dw|`` apart, which for a sample at arc length ``s`` beyond section
``j`` (starting at ``a = j L``) is ``delta (s - a - L/2)``: every sample moves at most
``step_bound(j) = delta (S L - j L - L/2)`` mm per motor step (0.94 mm for section 1 of
two). Hence a move from clearance ``c_a`` to ``c_b`` is free if ``c_a + c_b >= m
step_bound(j)``; where it is not proved so, :meth:`Body.move_clearance` checks every
intermediate step. On the rigid-rod workspaces the intermediate steps of a move are the
rod turned from one stop's direction to the next's (spherical interpolation at each
step: the protocol offers the stops only) and are always checked.

Examples
--------
>>> from crplan.geometry.environments import build_environment
>>> from crplan.geometry.scene import Scene
>>> scene = Scene.from_dict({"obstacles": [{"type": "sphere", "center": [0, 0, 330],
...                                         "radius": 10}]})
>>> body = Body(build_environment("cc"), 2, scene)
>>> round(body.clearance([[0, 0], [0, 0]]), 6)  # the tip at z = 280: 50 - 10 - 15
25.0
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

import numpy as np
from numba import njit

from crplan.errors import ParameterError
from crplan.geometry.constant_curvature import ConstantCurvatureEnvironment
from crplan.geometry.motor_positions import path_motor_steps, stop_steps, stops_of_steps
from crplan.geometry.scene import Scene, point_distance, point_distance_inlined
from crplan.geometry.workspace import Environment

#: Largest distance (mm) between consecutive backbone samples.
SAMPLE_SPACING_MM = 2.0

#: Section models.
ARC, ROD = 0, 1


@dataclass(eq=False)
class Body:
    """A robot of ``n_sections`` sections of workspace ``env`` in ``scene``.

    Attributes computed at construction (every stop of the workspace, in the section's
    own base frame): ``samples`` (N, n, 3), ``tips`` (N, 3), ``rotations`` (N, 3, 3) and
    ``stop_steps`` (N, 2) (each stop's motor positions in steps, from the first table
    that has it).
    """

    env: Environment
    n_sections: int
    scene: Scene
    spacing: float = SAMPLE_SPACING_MM
    samples: np.ndarray = field(init=False, repr=False)
    tips: np.ndarray = field(init=False, repr=False)
    rotations: np.ndarray = field(init=False, repr=False)
    stop_steps: np.ndarray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        if not isinstance(self.n_sections, int) or not 1 <= self.n_sections <= 16:
            raise ParameterError(f"sections {self.n_sections!r}: expected 1..16")
        if not (isinstance(self.spacing, (int, float)) and 0.05 <= self.spacing <= 2.0):
            raise ParameterError(f"backbone spacing {self.spacing!r} mm: expected 0.05..2")
        self.model = ARC if isinstance(self.env, ConstantCurvatureEnvironment) else ROD
        self.length = float(self.env.section.radius)
        self.n_samples = int(math.ceil(self.length / self.spacing - 1e-9))
        n = self.env.n_points
        self.stop_steps = stop_steps(self.env)
        self.samples = np.empty((n, self.n_samples, 3))
        self.tips = np.empty((n, 3))
        self.rotations = np.empty((n, 3, 3))
        if self.model == ARC:
            for i in range(n):
                s1, s2 = self.stop_steps[i]
                arc_pose(s1, s2, self.length, self.env.section.motor_range,
                         self.samples[i], self.tips[i], self.rotations[i])
        else:
            frac = np.arange(1, self.n_samples + 1) / self.n_samples
            self.samples[:] = frac[None, :, None] * self.env.points[:, None, :]
            self.tips[:] = self.env.points
            self.rotations[:] = self.env.tip_rotations(np.arange(n))
        self.kernel_scene = (*self.scene.arrays, float(self.scene.body_radius))
        #: Each stop's :func:`chunk_radii` (the planner's quick clearance bound).
        self.chunk_radii = chunk_radii(self.samples)
        #: Each stop's clearance as the lowest section (the planner's per-section cache).
        self.lowest_clearance = stop_clearances(self.poses, self.kernel_scene)

    # ------------------------------------------------------------ configurations
    @property
    def poses(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(samples, tips, rotations)`` of every stop, for the compiled functions."""
        return self.samples, self.tips, self.rotations

    def indices_of_steps(self, steps: Any) -> np.ndarray:
        """The stops (one index per section) at motor positions ``steps`` (S, 2), which
        must be on the workspace's grid (:func:`stops_of_steps`)."""
        return stops_of_steps(self.env, self._check_steps(steps))

    def _check_steps(self, steps: Any) -> np.ndarray:
        s = np.asarray(steps, dtype=float)
        half = self.env.section.motor_range / 2
        if s.shape != (self.n_sections, 2) or not np.all(np.isfinite(s)):
            raise ParameterError(f"motor steps {np.ravel(steps).tolist()}: expected "
                                 f"{self.n_sections} pairs [s1, s2] of finite numbers")
        if np.any(np.abs(s) > half + 1e-9):
            raise ParameterError(f"motor steps {s.tolist()}: expected |s| <= {half:g}")
        return s

    def local_poses(self, steps: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Each section's ``(samples (S, n, 3), tip (S, 3), rotation (S, 3, 3))`` in its
        own base frame at motor positions ``steps`` (S, 2) -- floats on the arc model,
        stops only on the rigid-rod ones."""
        s = self._check_steps(steps)
        if self.model == ROD:
            idx = self.indices_of_steps(s)
            return self.samples[idx], self.tips[idx], self.rotations[idx]
        out = (np.empty((self.n_sections, self.n_samples, 3)),
               np.empty((self.n_sections, 3)), np.empty((self.n_sections, 3, 3)))
        for k in range(self.n_sections):
            arc_pose(s[k, 0], s[k, 1], self.length, self.env.section.motor_range,
                     out[0][k], out[1][k], out[2][k])
        return out

    # ------------------------------------------------------------ queries
    def backbone(self, steps: Any) -> np.ndarray:
        """The backbone samples in the world (robot base) frame at motor positions
        ``steps`` (S, 2): the base, then ``n`` per section, shape (1 + S n, 3)."""
        return chain_points(self.local_poses(steps))

    def backbone_of_indices(self, indices: Any) -> np.ndarray:
        """:meth:`backbone` at stops given as one workspace index per section."""
        idx = self._check_indices(indices)
        return chain_points((self.samples[idx], self.tips[idx], self.rotations[idx]))

    def clearance(self, steps: Any) -> float:
        """Smallest distance (mm) from the backbone to an obstacle minus the body radius
        at motor positions ``steps`` (S, 2), floats allowed on the arc model (negative:
        a collision). The entry point for planners outside crplan (e.g. OMPL)."""
        poses = self.local_poses(steps)
        return float(chain_clearance(np.arange(self.n_sections), poses, self.kernel_scene))

    def clearance_of_indices(self, indices: Any) -> float:
        """:meth:`clearance` at stops given as one workspace index per section."""
        idx = self._check_indices(indices)
        return float(chain_clearance(idx, self.poses, self.kernel_scene))

    def step_bound(self, section: int) -> float:
        """Most any backbone sample moves (mm) when one motor of ``section`` (0-based)
        turns by one step, on the arc model (module docstring); ``inf`` on rods."""
        if self.model == ROD:
            return math.inf
        delta = math.pi / self.env.section.motor_range
        return delta * self.length * (self.n_sections - section - 0.5)

    @cached_property
    def end_tip_travel(self) -> np.ndarray:
        """``(S, E)``: for each section and each edge of the workspace, a lower bound on
        how far (mm) the robot's end tip moves when that section makes that move, whatever
        the other sections' stops: the top section's own tip chord (its moves carry
        nothing above); the section below it, the least chord over every stop of the top
        section of a point carried by the move's rigid motion, ``min_q |dp + dR q|`` over
        the top section's tips ``q`` (the end tip moves as ``p + R q`` in the frame below:
        the move changes ``p`` by ``dp``, ``R`` by ``dR``); 0 for lower sections. Computed
        once per body."""
        e = self.env.edges
        out = np.zeros((self.n_sections, len(e)))
        out[-1] = np.linalg.norm(self.tips[e[:, 1]] - self.tips[e[:, 0]], axis=1)
        if self.n_sections >= 2:
            out[-2] = _least_carried_chord(self.tips, self.rotations, e.astype(np.int64))
        return out

    def move_clearance(self, indices: Any, section: int, target: int) -> float:
        """The smallest clearance (mm) over a move of ``section`` (0-based) from the
        configuration ``indices`` to its workspace neighbour ``target``, every
        intermediate motor step included (both ends too)."""
        idx = self._check_indices(indices)
        if not 0 <= section < self.n_sections:
            raise ParameterError(f"section {section!r}: expected 0..{self.n_sections - 1}")
        target = self.env.check_index(target, "target index")
        if self.env.edge_ids([idx[section]], [target])[0] < 0:
            raise ParameterError(f"section {section + 1}: {int(idx[section])} -> {target} is "
                                 f"not a move of Environment {self.env.kind}")
        return float(move_clearance(idx, section, target, self.kernel_params, self.poses,
                                    self.kernel_scene))

    @property
    def kernel_params(self) -> tuple[int, float, int, int, np.ndarray]:
        """``(model, length, motor_range, steps_per_move, stop_steps)`` for the compiled
        move check."""
        sec = self.env.section
        return (self.model, self.length, int(sec.motor_range), int(sec.steps_per_move),
                np.ascontiguousarray(self.stop_steps))

    def _check_indices(self, indices: Any) -> np.ndarray:
        if len(indices) != self.n_sections:
            raise ParameterError(f"configuration {list(indices)}: expected "
                                 f"{self.n_sections} indices, one per section")
        return np.array([self.env.check_index(v, f"section {k + 1} index")
                         for k, v in enumerate(indices)], dtype=np.int64)


# ------------------------------------------------------------------ compiled parts
@njit(cache=True, nogil=True)
def arc_pose(s1: float, s2: float, length: float, motor_range: int, samples: np.ndarray,
             tip: np.ndarray, rotation: np.ndarray) -> None:
    """Fill a constant-curvature section's ``samples`` (n, 3) at arc lengths ``L k / n``
    (k = 1..n), its ``tip`` (3) and tip frame ``rotation`` (3, 3) at motor positions
    ``s1, s2`` (SPEC §10; the same formulas as :func:`~crplan.geometry.
    constant_curvature.arc_point` and :func:`~crplan.geometry.constant_curvature.
    tip_frame`)."""
    tx = s1 * math.pi / motor_range
    ty = s2 * math.pi / motor_range
    theta = math.hypot(tx, ty)
    phi = math.atan2(ty, tx)
    cp, sp = math.cos(phi), math.sin(phi)
    n = samples.shape[0]
    for k in range(n):
        u = length * (k + 1) / n
        a = theta * u / length
        if a < 1e-4:  # series (L / theta = u / a overflows for subnormal theta)
            radial = u * a * (0.5 - a * a / 24.0)
            axial = u * (1.0 - a * a / 6.0)
        else:
            radial = length / theta * (1.0 - math.cos(a))
            axial = length / theta * math.sin(a)
        samples[k, 0] = radial * cp
        samples[k, 1] = -radial * sp + 0.0
        samples[k, 2] = axial
    tip[:] = samples[n - 1]
    kx, ky = sp, cp
    c, s = math.cos(theta), math.sin(theta)
    v = 1.0 - c
    rotation[0, 0], rotation[0, 1], rotation[0, 2] = c + kx * kx * v, kx * ky * v, ky * s
    rotation[1, 0], rotation[1, 1], rotation[1, 2] = kx * ky * v, c + ky * ky * v, -kx * s
    rotation[2, 0], rotation[2, 1], rotation[2, 2] = -ky * s, kx * s, c


@njit(cache=True, nogil=True)
def _least_carried_chord(tips: np.ndarray, rotations: np.ndarray, edges: np.ndarray
                         ) -> np.ndarray:
    """For each edge ``(a, b)``: ``min_q |(tips[b] - tips[a]) + (R_b - R_a) q|`` over every
    stop's tip ``q`` (:attr:`Body.end_tip_travel`)."""
    out = np.empty(edges.shape[0])
    dr = np.empty((3, 3))
    for e in range(edges.shape[0]):
        a, b = edges[e, 0], edges[e, 1]
        dp0 = tips[b, 0] - tips[a, 0]
        dp1 = tips[b, 1] - tips[a, 1]
        dp2 = tips[b, 2] - tips[a, 2]
        for i in range(3):
            for j in range(3):
                dr[i, j] = rotations[b, i, j] - rotations[a, i, j]
        best = np.inf
        for q in range(tips.shape[0]):
            x, y, z = tips[q, 0], tips[q, 1], tips[q, 2]
            d0 = dp0 + dr[0, 0] * x + dr[0, 1] * y + dr[0, 2] * z
            d1 = dp1 + dr[1, 0] * x + dr[1, 1] * y + dr[1, 2] * z
            d2 = dp2 + dr[2, 0] * x + dr[2, 1] * y + dr[2, 2] * z
            d = d0 * d0 + d1 * d1 + d2 * d2
            if d < best:
                best = d
        out[e] = math.sqrt(best)
    return out


@njit(cache=True, nogil=True)
def rod_pose(tip_a: np.ndarray, tip_b: np.ndarray, t: float, samples: np.ndarray,
             tip: np.ndarray, rotation: np.ndarray) -> None:
    """A rigid rod turned the fraction ``t`` of the way from tip ``tip_a`` to ``tip_b``
    (spherical interpolation of the direction, linear of the length): its samples,
    tip and the smallest rotation taking z onto it (as ``rotation_z_to``)."""
    la = math.sqrt(tip_a[0] ** 2 + tip_a[1] ** 2 + tip_a[2] ** 2)
    lb = math.sqrt(tip_b[0] ** 2 + tip_b[1] ** 2 + tip_b[2] ** 2)
    ua, ub = tip_a / la, tip_b / lb
    cos_w = min(1.0, max(-1.0, ua[0] * ub[0] + ua[1] * ub[1] + ua[2] * ub[2]))
    w = math.acos(cos_w)
    if w < 1e-12:
        d = ua.copy()
    else:
        d = (math.sin((1 - t) * w) * ua + math.sin(t * w) * ub) / math.sin(w)
    d = d / math.sqrt(d[0] ** 2 + d[1] ** 2 + d[2] ** 2)
    length = (1 - t) * la + t * lb
    n = samples.shape[0]
    for k in range(n):
        samples[k] = d * (length * (k + 1) / n)
    tip[:] = d * length
    kx, ky, c = -d[1], d[0], d[2]
    f = 1.0 / (1.0 + c)
    rotation[0, 0], rotation[0, 1], rotation[0, 2] = c + kx * kx * f, kx * ky * f, ky
    rotation[1, 0], rotation[1, 1], rotation[1, 2] = kx * ky * f, c + ky * ky * f, -kx
    rotation[2, 0], rotation[2, 1], rotation[2, 2] = -ky, kx, c


@njit(cache=True, nogil=True, inline="always")
def compose(frame: np.ndarray, base: np.ndarray, tip: np.ndarray, rotation: np.ndarray
            ) -> None:
    """Move ``(frame, base)`` in place onto the tip frame of a section whose local tip and
    rotation are given: ``base += frame tip``, ``frame = frame rotation`` (scalar loops:
    numba's ``@`` on 3 x 3 arrays allocates and calls BLAS)."""
    for r in range(3):
        f0, f1, f2 = frame[r, 0], frame[r, 1], frame[r, 2]
        base[r] += f0 * tip[0] + f1 * tip[1] + f2 * tip[2]
        for c in range(3):
            frame[r, c] = f0 * rotation[0, c] + f1 * rotation[1, c] + f2 * rotation[2, c]


@njit(cache=True, nogil=True)
def section_distance(frame: np.ndarray, base: np.ndarray, samples: np.ndarray,
                     scene: tuple[np.ndarray, np.ndarray, np.ndarray, float]) -> float:
    """Smallest distance (mm) from a section's ``samples`` (n, 3), placed by ``(frame,
    base)``, to an obstacle."""
    spheres, boxes, cylinders, _ = scene
    best = np.inf
    for j in range(samples.shape[0]):
        x, y, z = samples[j, 0], samples[j, 1], samples[j, 2]
        d = point_distance(base[0] + frame[0, 0] * x + frame[0, 1] * y + frame[0, 2] * z,
                           base[1] + frame[1, 0] * x + frame[1, 1] * y + frame[1, 2] * z,
                           base[2] + frame[2, 0] * x + frame[2, 1] * y + frame[2, 2] * z,
                           spheres, boxes, cylinders)
        if d < best:
            best = d
    return best


#: Backbone samples per chunk of :func:`chunk_radii` (about 20 mm of arc at 2 mm).
CHUNK = 10


@njit(cache=True, nogil=True)
def chunk_radii(samples: np.ndarray) -> np.ndarray:
    """For every stop's samples (N, n, 3), the radius (mm) of a ball around each chunk's
    middle sample (sample ``c CHUNK + CHUNK // 2``, clipped to the last) holding all of
    the chunk's :data:`CHUNK` samples: ``(N, ceil(n / CHUNK))``, for
    :func:`section_bound_distance`."""
    size = CHUNK
    n_stops, n = samples.shape[0], samples.shape[1]
    n_chunks = (n + size - 1) // size
    out = np.zeros((n_stops, n_chunks))
    for i in range(n_stops):
        for c in range(n_chunks):
            mid = min(c * size + size // 2, n - 1)
            best = 0.0
            for j in range(c * size, min((c + 1) * size, n)):
                d0 = samples[i, j, 0] - samples[i, mid, 0]
                d1 = samples[i, j, 1] - samples[i, mid, 1]
                d2 = samples[i, j, 2] - samples[i, mid, 2]
                best = max(best, math.sqrt(d0 * d0 + d1 * d1 + d2 * d2))
            out[i, c] = best
    return out


@njit(cache=True, nogil=True, inline="always")
def section_bound_distance(frames: np.ndarray, bases: np.ndarray, k: int,
                           samples: np.ndarray, i: int, radii: np.ndarray,
                           spheres: np.ndarray, boxes: np.ndarray, cylinders: np.ndarray,
                           enough: float) -> float:
    """The smallest distance (mm) from stop ``i``'s ``samples`` placed by the frame
    ``frames[k]``, ``bases[k]`` to an obstacle where it is below ``enough``, else a lower
    bound of it that is at least ``enough``: a chunk of :data:`CHUNK` samples (``radii``:
    :func:`chunk_radii`) whose middle sample is farther than ``enough`` plus the chunk's
    radius from every obstacle is not visited sample by sample. Exact below ``enough``:
    every skipped sample is farther than ``enough``. Indices, not array views, and
    inlined: the search's innermost loop calls it."""
    n = samples.shape[1]
    best = np.inf
    for c in range(radii.shape[1]):
        lo, hi = c * CHUNK, min((c + 1) * CHUNK, n)
        mid = min(lo + CHUNK // 2, n - 1)
        x, y, z = samples[i, mid, 0], samples[i, mid, 1], samples[i, mid, 2]
        d = point_distance_inlined(
            bases[k, 0] + frames[k, 0, 0] * x + frames[k, 0, 1] * y + frames[k, 0, 2] * z,
            bases[k, 1] + frames[k, 1, 0] * x + frames[k, 1, 1] * y + frames[k, 1, 2] * z,
            bases[k, 2] + frames[k, 2, 0] * x + frames[k, 2, 1] * y + frames[k, 2, 2] * z,
            spheres, boxes, cylinders) - radii[i, c]
        if d >= enough:
            best = min(best, d)
            continue
        for j in range(lo, hi):
            x, y, z = samples[i, j, 0], samples[i, j, 1], samples[i, j, 2]
            d = point_distance_inlined(
                bases[k, 0] + frames[k, 0, 0] * x + frames[k, 0, 1] * y + frames[k, 0, 2] * z,
                bases[k, 1] + frames[k, 1, 0] * x + frames[k, 1, 1] * y + frames[k, 1, 2] * z,
                bases[k, 2] + frames[k, 2, 0] * x + frames[k, 2, 1] * y + frames[k, 2, 2] * z,
                spheres, boxes, cylinders)
            best = min(best, d)
    return best


@njit(cache=True, nogil=True)
def chain_points(poses: tuple[np.ndarray, np.ndarray, np.ndarray]) -> np.ndarray:
    """World backbone ``(1 + S n, 3)`` of sections whose local ``(samples (S, n, 3), tips
    (S, 3), rotations (S, 3, 3))`` are given, composed base to tip."""
    samples, tips, rotations = poses
    n_sec, n = samples.shape[0], samples.shape[1]
    out = np.zeros((1 + n_sec * n, 3))
    frame = np.eye(3)
    base = np.zeros(3)
    for k in range(n_sec):
        for j in range(n):
            for r in range(3):
                out[1 + k * n + j, r] = base[r] + frame[r, 0] * samples[k, j, 0] + \
                    frame[r, 1] * samples[k, j, 1] + frame[r, 2] * samples[k, j, 2]
        compose(frame, base, tips[k], rotations[k])
    return out


@njit(cache=True, nogil=True)
def chain_clearance(indices: np.ndarray, poses: tuple[np.ndarray, np.ndarray, np.ndarray],
                    scene: tuple[np.ndarray, np.ndarray, np.ndarray, float]) -> float:
    """Clearance (mm) of the configuration whose section k is stop ``indices[k]`` of
    ``poses`` (samples, tips, rotations per stop), the robot's base included; ``scene``
    is ``(spheres, boxes, cylinders, body_radius)``."""
    samples, tips, rotations = poses
    spheres, boxes, cylinders, body_radius = scene
    best = point_distance(0.0, 0.0, 0.0, spheres, boxes, cylinders)
    frame = np.eye(3)
    base = np.zeros(3)
    for k in range(indices.shape[0]):
        i = indices[k]
        d = section_distance(frame, base, samples[i], scene)
        if d < best:
            best = d
        compose(frame, base, tips[i], rotations[i])
    return best - body_radius


@njit(cache=True, nogil=True)
def stop_clearances(poses: tuple[np.ndarray, np.ndarray, np.ndarray],
                    scene: tuple[np.ndarray, np.ndarray, np.ndarray, float]) -> np.ndarray:
    """Clearance (mm) of every stop as the robot's lowest section (its base included)."""
    n = poses[0].shape[0]
    out = np.empty(n)
    one = np.zeros(1, dtype=np.int64)
    for i in range(n):
        one[0] = i
        out[i] = chain_clearance(one, poses, scene)
    return out


@njit(cache=True, nogil=True)
def _local_poses(indices: np.ndarray, poses: tuple[np.ndarray, np.ndarray, np.ndarray]
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Copies of the stops' local poses, one per section (for one to be overwritten)."""
    samples, tips, rotations = poses
    n_sec = indices.shape[0]
    local_s = np.empty((n_sec,) + samples.shape[1:])
    local_t = np.empty((n_sec, 3))
    local_r = np.empty((n_sec, 3, 3))
    for k in range(n_sec):
        local_s[k] = samples[indices[k]]
        local_t[k] = tips[indices[k]]
        local_r[k] = rotations[indices[k]]
    return local_s, local_t, local_r


@njit(cache=True, nogil=True)
def _step_clearance(indices: np.ndarray, section: int, target: int, step: int,
                    params: tuple[int, float, int, int, np.ndarray],
                    poses: tuple[np.ndarray, np.ndarray, np.ndarray],
                    local: tuple[np.ndarray, np.ndarray, np.ndarray],
                    scene: tuple[np.ndarray, np.ndarray, np.ndarray, float]) -> float:
    """Clearance ``step`` motor steps into the move of ``section`` toward ``target``
    (``local``: :func:`_local_poses` of ``indices``, its ``section`` overwritten)."""
    model, length, motor_range, steps_per_move, stop_steps = params
    tips = poses[1]
    a = indices[section]
    t = step / steps_per_move
    local_s, local_t, local_r = local
    if model == ARC:
        s1 = stop_steps[a, 0] + t * (stop_steps[target, 0] - stop_steps[a, 0])
        s2 = stop_steps[a, 1] + t * (stop_steps[target, 1] - stop_steps[a, 1])
        arc_pose(s1, s2, length, motor_range, local_s[section], local_t[section],
                 local_r[section])
    else:
        rod_pose(tips[a], tips[target], t, local_s[section], local_t[section],
                 local_r[section])
    return chain_clearance(np.arange(indices.shape[0]), local, scene)


@njit(cache=True, nogil=True)
def move_clearance(indices: np.ndarray, section: int, target: int,
                   params: tuple[int, float, int, int, np.ndarray],
                   poses: tuple[np.ndarray, np.ndarray, np.ndarray],
                   scene: tuple[np.ndarray, np.ndarray, np.ndarray, float]) -> float:
    """The smallest clearance over the move of ``section`` from stop ``indices[section]``
    to ``target``, at both ends and every intermediate motor step."""
    local = _local_poses(indices, poses)
    best = min(chain_clearance(indices, poses, scene),
               chain_clearance(_replace(indices, section, target), poses, scene))
    for step in range(1, params[3]):
        c = _step_clearance(indices, section, target, step, params, poses, local, scene)
        if c < best:
            best = c
    return best


@njit(cache=True, nogil=True)
def move_free(indices: np.ndarray, section: int, target: int, ends: tuple[float, float],
              bound: float, params: tuple[int, float, int, int, np.ndarray],
              poses: tuple[np.ndarray, np.ndarray, np.ndarray],
              scene: tuple[np.ndarray, np.ndarray, np.ndarray, float]) -> bool:
    """Whether every intermediate motor step of the move of ``section`` to ``target``
    is free, given the clearances ``ends`` (>= 0) of its two ends and ``bound``, the
    most a backbone sample moves per motor step (:meth:`Body.step_bound`; ``inf``
    checks every step). Bisection: a stretch of steps between clearances ``c0`` and
    ``c1`` is free when ``c0 + c1 >= bound x its steps`` (no sample can reach an
    obstacle from both ends in time); else its middle step is checked and both halves
    are. Exact for the discrete steps: returns False only at a colliding step."""
    steps_per_move = params[3]
    if steps_per_move <= 1 or ends[0] + ends[1] >= bound * steps_per_move:
        return True
    local = _local_poses(indices, poses)
    stack = [(0, steps_per_move, ends[0], ends[1])]
    while len(stack) > 0:
        lo, hi, c_lo, c_hi = stack.pop()
        if hi - lo <= 1 or c_lo + c_hi >= bound * (hi - lo):
            continue
        mid = (lo + hi) // 2
        c_mid = _step_clearance(indices, section, target, mid, params, poses, local, scene)
        if c_mid < 0.0:
            return False
        stack.append((lo, mid, c_lo, c_mid))
        stack.append((mid, hi, c_mid, c_hi))
    return True


@njit(cache=True, nogil=True)
def _replace(indices: np.ndarray, k: int, value: int) -> np.ndarray:
    out = indices.copy()
    out[k] = value
    return out


__all__ = ["ARC", "CHUNK", "ROD", "SAMPLE_SPACING_MM", "Body", "arc_pose", "chain_clearance",
           "chain_points", "chunk_radii", "section_bound_distance",
           "move_clearance", "move_free", "path_motor_steps",
           "rod_pose", "stop_clearances", "stops_of_steps"]
