"""Constant-curvature arcs (``--model cc``): each section a circular arc, the model of
SPEC §10 and :mod:`crplan.geometry.constant_curvature`, whose arc and frame formulas
(:func:`~crplan.geometry.constant_curvature.arc_point`,
:func:`~crplan.geometry.constant_curvature.tip_frame`) this module reuses.

Under motor steps (displacement control), a section's curvature is the one whose arc
shortens its own tendons by their displacements: ``delta_i = -L (u x r_i)_z`` (an
inextensible backbone and tendons), fitted by least squares over the section's tendons.
For the prototype (shaft radius of SPEC §11's calibration) this is SPEC §10's
``theta = hypot(s1, s2) (pi/2) / 350`` exactly. Under tendon forces, a section's
curvature is linear beam theory: ``E I u = sum (r_i x -tau_i e3)`` over the tendons
passing through it (its own and those of the sections above), plus the tip moment in
its base frame. No tip force and no gravity: the arc has no way to carry them (use
``cosserat``).
"""

from __future__ import annotations

import math
import time
from typing import Any, ClassVar

import numpy as np

from crplan.errors import ParameterError
from crplan.geometry.constant_curvature import arc_point, tip_frame
from crplan.mechanics.model import Loads, MechanicsModel, Solution


def _moment_per_newton(r: np.ndarray) -> np.ndarray:
    """The moment (body frame, x and y) of 1 N of tension in tendons at ``r`` (n, 3):
    ``r x (-e3) = (-r_y, r_x)``."""
    return np.stack([-r[:, 1], r[:, 0]], axis=1)


class ConstantCurvatureModel(MechanicsModel):
    """Constant-curvature arcs (module docstring), for one robot.

    Examples
    --------
    >>> from crplan.mechanics.robot import load_robot
    >>> robot = load_robot("prototype")
    >>> ConstantCurvatureModel(robot).solve_steps([350, 0, 0, 0]).tip_mm.round(1).tolist()
    [229.1, 0.0, 89.1]
    """

    name: ClassVar[str] = "cc"

    def _refuse_unmodelled(self, loads: Loads) -> None:
        if loads.gravity or np.any(loads.tip_load_n(self.robot) != 0):
            raise ParameterError("model cc: a constant-curvature arc carries no tip force "
                                 "and no gravity; expected --model cosserat for those")

    def solve(self, loads: Loads) -> Solution:
        """Arcs of the linear beam curvature of the tendon forces and tip moment."""
        start = time.perf_counter()
        self._refuse_unmodelled(loads)
        robot = self.robot
        r = robot.tendon_positions_mm()
        section_of = robot.tendon_section()
        per_n = _moment_per_newton(r) * loads.tendon_forces_n[:, None]
        ei = robot.bending_stiffness_nmm2
        frames = [np.eye(4)]
        curvatures = []
        for k in range(len(robot.sections)):
            rotation = frames[-1][:3, :3]
            tip_moment = rotation.T @ loads.tip_moment_nmm
            curvatures.append((per_n[section_of >= k].sum(axis=0) + tip_moment[:2]) / ei)
            frames.append(frames[-1] @ self._section_transform(k, curvatures[-1]))
        return self._solution(np.array(curvatures), loads.tendon_forces_n.copy(), start)

    def solve_steps(self, motor_steps: Any, loads: Loads | None = None) -> Solution:
        """Arcs that shorten each section's tendons by their displacements; the tensions
        that hold them (non-negative least squares, top section first)."""
        from scipy.optimize import nnls

        from crplan.mechanics.displacement import tendon_displacements_mm

        start = time.perf_counter()
        if loads is not None:
            self._refuse_unmodelled(loads)
        robot = self.robot
        delta = tendon_displacements_mm(robot, motor_steps)
        r = robot.tendon_positions_mm()
        section_of = robot.tendon_section()
        per_n = _moment_per_newton(r)
        ei = robot.bending_stiffness_nmm2
        curvatures = np.zeros((len(robot.sections), 2))
        tensions = np.zeros(robot.n_tendons)
        for k in range(len(robot.sections) - 1, -1, -1):
            own = section_of == k
            length = robot.sections[k].length_mm
            # delta_i = -L (u_x r_y - u_y r_x): linear in (u_x, u_y)
            design = length * np.stack([-r[own, 1], r[own, 0]], axis=1)
            curvatures[k] = np.linalg.lstsq(design, delta[own], rcond=None)[0]
            above = (section_of > k)
            needed = ei * curvatures[k] - per_n[above].T @ tensions[above]
            tensions[own] = nnls(per_n[own].T, needed)[0]
        return self._solution(curvatures, tensions, start)

    def _section_transform(self, k: int, curvature: np.ndarray, at_mm: float | None = None
                           ) -> np.ndarray:
        """Section ``k``'s tip (or its point at arc length ``at_mm``) in its base frame,
        4x4, for body curvature ``(u_x, u_y)`` (1/mm)."""
        length = self.robot.sections[k].length_mm
        u = length if at_mm is None else at_mm
        theta = math.hypot(curvature[0], curvature[1]) * u
        phi = math.atan2(curvature[0], curvature[1])  # SPEC §10: phi from x toward -y
        out = np.eye(4)
        out[:3, :3] = tip_frame(np.array(theta), np.array(phi))
        out[:3, 3] = arc_point(np.array(theta), np.array(phi), u)
        return out

    def _solution(self, curvatures: np.ndarray, tensions: np.ndarray, start: float) -> Solution:
        robot = self.robot
        frame = np.eye(4)
        frames = [frame]
        lengths = []
        r = robot.tendon_positions_mm()
        for k, section in enumerate(robot.sections):
            gap = section.length_mm / section.disks
            for j in range(1, section.disks + 1):
                frames.append(frame @ self._section_transform(k, curvatures[k], j * gap))
            frame = frame @ self._section_transform(k, curvatures[k])
            own = robot.tendon_section() == k
            ux, uy = curvatures[k]
            lengths.append(section.length_mm * (1.0 + ux * r[own, 1] - uy * r[own, 0]))
        disk_frames = np.array(frames)
        return Solution(self.name, frame[:3, 3].copy(), frame, disk_frames[:, :3, 3].copy(),
                        tensions, np.concatenate(lengths), True, 0.0, 0,
                        time.perf_counter() - start, None, disk_frames)
