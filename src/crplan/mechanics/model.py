"""The mechanics models' contract: what a model is given (:class:`Loads`), what it
returns (:class:`Solution`), and the base class every model module subclasses
(:class:`MechanicsModel`), like the planners' ``planners/base.py``.

A model is made for one robot (``Model(robot, **options)``: options are configuration,
kept by :meth:`MechanicsModel.get_params`) and solves it under tendon forces
(:meth:`MechanicsModel.solve`) or motor steps (:meth:`MechanicsModel.solve_steps`,
displacement control: :mod:`crplan.mechanics.displacement`). A solve that does not meet
its tolerance says so (``converged`` False, its ``residual``); its shape is still the
last iterate's, for inspection, never presented as a solution.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np

from crplan.errors import ParameterError
from crplan.mechanics.robot import RobotDescription

#: Loads beyond these are refused as typos (a 1e9 N tendon force breaks any robot).
MAX_FORCE_N, MAX_MOMENT_NMM, MAX_PAYLOAD_G = 1e5, 1e8, 1e6


def _vector(value: Any, n: int, what: str, bound: float) -> np.ndarray:
    a = np.zeros(n) if value is None else np.asarray(value, dtype=float).ravel()
    if a.shape != (n,):
        shown = [float(x) for x in np.ravel(value)][:20]
        raise ParameterError(f"{what} = {shown!r}: expected {n} numbers")
    if not np.all(np.isfinite(a)) or np.any(np.abs(a) > bound):
        raise ParameterError(f"{what} = {a.tolist()!r}: expected finite numbers within "
                             f"+-{bound:g}")
    return a


@dataclass(frozen=True)
class Loads:
    """What acts on the robot besides its tendons' routing.

    ``tendon_forces_n``: one tension per tendon (N, >= 0; SPEC §11's order);
    ``tip_force_n`` and ``tip_moment_nmm`` act at the tip, in the base frame (N, N mm);
    ``gravity``: the backbone's and the disks' weight (the description's
    ``gravity_m_s2``); ``payload_g``: a mass at the tip, weighing only with ``gravity``.
    """

    tendon_forces_n: np.ndarray
    tip_force_n: np.ndarray = field(default_factory=lambda: np.zeros(3))
    tip_moment_nmm: np.ndarray = field(default_factory=lambda: np.zeros(3))
    gravity: bool = False
    payload_g: float = 0.0

    @classmethod
    def of(cls, robot: RobotDescription, tendon_forces_n: Any = None, tip_force_n: Any = None,
           tip_moment_nmm: Any = None, gravity: bool = False, payload_g: float = 0.0) -> Loads:
        """Loads checked against ``robot`` (counts, signs, bounds), or a ParameterError
        naming the value."""
        tau = _vector(tendon_forces_n, robot.n_tendons, "tendon forces (N)", MAX_FORCE_N)
        if np.any(tau < 0):
            raise ParameterError(f"tendon forces (N) = {tau.tolist()!r}: a tendon pulls, it "
                                 f"cannot push; expected forces >= 0")
        if not math.isfinite(payload_g) or not 0 <= payload_g <= MAX_PAYLOAD_G:
            raise ParameterError(f"payload = {payload_g!r} g: expected 0 to {MAX_PAYLOAD_G:g} g")
        if payload_g and not gravity:
            raise ParameterError(f"payload = {payload_g!r} g weighs nothing without gravity; "
                                 f"expected gravity on (--gravity) or no payload")
        return cls(tau, _vector(tip_force_n, 3, "tip force (N)", MAX_FORCE_N),
                   _vector(tip_moment_nmm, 3, "tip moment (N mm)", MAX_MOMENT_NMM),
                   bool(gravity), float(payload_g))

    def with_tensions(self, tendon_forces_n: np.ndarray) -> Loads:
        return Loads(np.asarray(tendon_forces_n, dtype=float), self.tip_force_n,
                     self.tip_moment_nmm, self.gravity, self.payload_g)

    def tip_load_n(self, robot: RobotDescription) -> np.ndarray:
        """The tip force plus the payload's weight (with gravity), base frame, N."""
        weight = (self.payload_g * 1e-3 * np.asarray(robot.gravity_m_s2)
                  if self.gravity else np.zeros(3))
        return self.tip_force_n + weight


@dataclass
class Solution:
    """A model's answer: the tip (mm) and its frame (4x4, mm), the backbone at the base
    and every disk (mm), the tendons' tensions (N) and the lengths of their paths over
    their own sections (mm), whether the solver met its tolerance and its last residual
    (dimensionless: the model's docstring defines it), the iterations and the time;
    ``base_strains``: a rod model's shear/extension and curvature at the base, ``(v(0),
    u(0))`` in 1 and 1/mm (the internal wrench there is ``(K_se (v - e3), K_bt u)``), for
    checks of the whole robot's equilibrium; ``disk_frames``: the base's and every
    disk's frame (4x4, mm), for the body between the disks (:mod:`crplan.mechanics.body`)."""

    model: str
    tip_mm: np.ndarray
    tip_frame: np.ndarray
    backbone_mm: np.ndarray
    tensions_n: np.ndarray
    tendon_lengths_mm: np.ndarray
    converged: bool
    residual: float
    iterations: int = 0
    seconds: float = 0.0
    base_strains: np.ndarray | None = None
    disk_frames: np.ndarray | None = None

    def to_dict(self) -> dict[str, Any]:
        """The JSON form (``crplan model solve --json``)."""
        return {"model": self.model, "tip_mm": self.tip_mm.tolist(),
                "tip_frame": self.tip_frame.tolist(), "backbone_mm": self.backbone_mm.tolist(),
                "tensions_n": self.tensions_n.tolist(),
                "tendon_lengths_mm": self.tendon_lengths_mm.tolist(),
                "converged": bool(self.converged), "residual": float(self.residual),
                "iterations": int(self.iterations), "seconds": float(self.seconds)}


class MechanicsModel:
    """Base of the mechanics models: one robot, configuration as keyword arguments.

    Subclasses set ``name`` and write :meth:`solve`; :meth:`solve_steps` defaults to
    displacement control through :meth:`solve` (an outer solve for the tensions).
    """

    name: ClassVar[str] = ""

    def __init__(self, robot: RobotDescription) -> None:
        self.robot = robot

    def get_params(self) -> dict[str, Any]:
        """The model's configuration (stored with results)."""
        return {"model": self.name}

    def reset(self) -> None:
        """Forget any solution kept for continuation (a model without any: nothing)."""

    def solve(self, loads: Loads) -> Solution:  # pragma: no cover - abstract
        raise NotImplementedError

    def solve_steps(self, motor_steps: Any, loads: Loads | None = None) -> Solution:
        """The shape at motor positions ``motor_steps`` (one per motor pair of the
        description): :func:`crplan.mechanics.displacement.solve_displacements`."""
        from crplan.mechanics.displacement import solve_displacements, tendon_displacements_mm

        loads = loads if loads is not None else Loads.of(self.robot)
        return solve_displacements(self, tendon_displacements_mm(self.robot, motor_steps),
                                   loads)
