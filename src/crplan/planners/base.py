"""The planners' shared contract: one interface, one result type (SPEC §7).

A planner searches one section's local environment for a path from a start index to a
goal index under a :class:`~crplan.decision.objective.MultiFitness`. It never prints,
plots or touches the wear store. All randomness comes from the ``numpy.random.Generator``
it is given.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np

from crplan.decision.objective import MultiFitness
from crplan.errors import ParameterError


@dataclass
class SectionSearch:
    """What a planner found in one section."""

    path: list[int]
    evaluations: int = 0
    expansions: int = 0
    alternatives: list[list[int]] = field(default_factory=list)


@dataclass
class SectionResult:
    """One section's planned path with each criterion's value and F."""

    start: int
    goal: int
    path: list[int]
    reached: bool
    valid: bool
    criteria: dict[str, float]
    fitness: float
    evaluations: int = 0
    expansions: int = 0
    alternatives: list[dict[str, Any]] = field(default_factory=list)

    def as_dict(self) -> dict[str, Any]:
        d: dict[str, Any] = {
            "start": self.start,
            "goal": self.goal,
            "path": list(self.path),
            "reached": self.reached,
            "valid": self.valid,
            "criteria": dict(self.criteria),
            "fitness": self.fitness,
            "evaluations": self.evaluations,
            "expansions": self.expansions,
        }
        if self.alternatives:
            d["alternatives"] = self.alternatives
        return d


@dataclass
class PlanResult:
    """A robot's plan: one :class:`SectionResult` per section, F summed."""

    planner: str
    params: dict[str, Any]
    environment: int | str
    weights: list[float]
    seed: int | None
    seconds: float
    fitness: float
    sections: list[SectionResult]
    goal_point: list[float] | None = None
    tip_error: float | None = None

    @property
    def reached(self) -> bool:
        return all(s.reached for s in self.sections)

    @property
    def valid(self) -> bool:
        return all(s.valid for s in self.sections)

    @property
    def evaluations(self) -> int:
        return sum(s.evaluations for s in self.sections)

    def criteria_totals(self) -> dict[str, float]:
        out: dict[str, float] = {}
        for s in self.sections:
            for k, v in s.criteria.items():
                out[k] = out.get(k, 0.0) + v
        return out

    def section_paths(self) -> list[list[int]]:
        """Each section's path (what an executor drives and the store records)."""
        return [list(s.path) for s in self.sections]

    def recorded_plan(self) -> dict[str, Any]:
        """What an executor records of the plan besides its paths: planner, parameters,
        weights, criteria totals and F (a whole-body plan's adds its move order:
        :meth:`crplan.planners.whole_body.WholeBodyResult.recorded_plan`)."""
        return {"planner": self.planner, "params": self.params, "weights": self.weights,
                "criteria": self.criteria_totals(), "fitness": self.fitness}

    def as_dict(self) -> dict[str, Any]:
        d: dict[str, Any] = {
            "planner": self.planner,
            "params": self.params,
            "environment": self.environment,
            "weights": list(self.weights),
            "seed": self.seed,
            "seconds": self.seconds,
            "fitness": self.fitness,
            "reached": self.reached,
            "valid": self.valid,
            "sections": [s.as_dict() for s in self.sections],
        }
        if self.goal_point is not None:
            d["goal_point"] = self.goal_point
            d["tip_error"] = self.tip_error
        return d


def require_whole(label: str, value: object, lowest: int) -> None:
    """A planner parameter that must be a whole number >= ``lowest``."""
    if not isinstance(value, int) or isinstance(value, bool) or value < lowest:
        raise ParameterError(f"{label} {value!r}: expected a whole number >= {lowest}")


def require_probability(label: str, value: object) -> None:
    """A planner parameter that must be a probability."""
    if not isinstance(value, (int, float)) or not 0.0 <= value <= 1.0:
        raise ParameterError(f"{label} {value!r}: expected a probability in 0..1")


class Planner(ABC):
    """Base class: constructors take configuration only (keyword arguments)."""

    name: ClassVar[str]

    def get_params(self) -> dict[str, Any]:
        """The configuration, to store next to every result so a run can be repeated."""
        return {k: v for k, v in vars(self).items() if not k.startswith("_")}

    @abstractmethod
    def plan_section(
        self, objective: MultiFitness, start: int, goal: int, rng: np.random.Generator
    ) -> SectionSearch:
        """Search ``objective.env`` from ``start`` to ``goal``."""
