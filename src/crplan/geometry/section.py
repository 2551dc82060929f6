"""The section model of paper §3.1: a straight rod hinged at its base, moved by two motors."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

from crplan.errors import ParameterError

#: Defaults of the paper's prototype (SPEC §1).
DEFAULT_RADIUS = 140.0
DEFAULT_MOTOR_RANGE = 700
DEFAULT_STEPS_PER_MOVE = 70
#: Shortest section accepted (mm): the stop points of a shorter rod lie closer than the
#: merge tolerance of the workspaces (1e-9 mm at 700 moves per range starts near 1e-4 mm),
#: and no tendon-driven section is shorter than a millimetre.
MIN_RADIUS = 1.0


@dataclass(frozen=True)
class SectionParameters:
    """Geometry and motor discretisation of one section.

    Parameters
    ----------
    radius : float
        Rod length ``R`` in millimetres (the arcs' radius).
    motor_range : int
        Steps ``M`` a motor needs to pass a whole half-circle arc.
    steps_per_move : int
        Steps ``m`` of one activation; ``M / (2 m)`` must be a whole number.

    Examples
    --------
    >>> p = SectionParameters()
    >>> p.activations_to_quarter, p.points_per_arc
    (5, 11)
    """

    radius: float = DEFAULT_RADIUS
    motor_range: int = DEFAULT_MOTOR_RANGE
    steps_per_move: int = DEFAULT_STEPS_PER_MOVE

    def __post_init__(self) -> None:
        if not (isinstance(self.radius, (int, float)) and math.isfinite(self.radius)) or (
            self.radius <= 0
        ):
            raise ParameterError(f"radius {self.radius!r} mm: expected a finite number > 0")
        if not isinstance(self.motor_range, int) or self.motor_range <= 0:
            raise ParameterError(
                f"motor_range {self.motor_range!r}: expected a whole number of steps > 0"
            )
        if not isinstance(self.steps_per_move, int) or self.steps_per_move <= 0:
            raise ParameterError(
                f"steps_per_move {self.steps_per_move!r}: expected a whole number of steps > 0"
            )
        if self.radius < MIN_RADIUS:
            raise ParameterError(f"radius {self.radius!r} mm: expected at least "
                                 f"{MIN_RADIUS:g} mm (shorter sections' stop points merge)")
        if self.motor_range < 2 * self.steps_per_move:
            raise ParameterError(
                f"motor_range {self.motor_range} with steps_per_move {self.steps_per_move}: "
                f"expected a motor range of at least 2 * steps_per_move = "
                f"{2 * self.steps_per_move} steps (a whole number of moves to each side)")
        if self.motor_range % (2 * self.steps_per_move) != 0:
            raise ParameterError(
                f"steps_per_move {self.steps_per_move}: motor_range / (2 * steps_per_move) = "
                f"{self.motor_range}/{2 * self.steps_per_move} is not a whole number; accepted "
                f"values divide {self.motor_range // 2}"
            )

    @property
    def activations_to_quarter(self) -> int:
        """``K = M / (2 m)``: activations from straight up to 90 degrees."""
        return self.motor_range // (2 * self.steps_per_move)

    @property
    def angle_per_move(self) -> float:
        """``phi = pi m / M`` in radians."""
        return math.pi * self.steps_per_move / self.motor_range

    @property
    def points_per_arc(self) -> int:
        """``2K + 1`` stop points on one half-circle arc."""
        return 2 * self.activations_to_quarter + 1

    def as_dict(self) -> dict[str, float | int]:
        return asdict(self)


def valid_steps_per_move(motor_range: int = DEFAULT_MOTOR_RANGE) -> list[int]:
    """All accepted ``steps_per_move`` for a motor range, smallest first."""
    half = motor_range // 2 if motor_range % 2 == 0 else 0
    return [m for m in range(1, half + 1) if half % m == 0]
