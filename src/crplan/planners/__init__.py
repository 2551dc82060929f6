"""Planners: the paper's GA-AHP and A*-AHP, and exact planners beyond the paper."""

from __future__ import annotations

import inspect
from typing import Any

from crplan.errors import ParameterError
from crplan.planners.astar import PaperAStarPlanner
from crplan.planners.base import Planner, PlanResult, SectionResult, SectionSearch
from crplan.planners.ga import GeneticPlanner
from crplan.planners.optimal import OptimalPlanner, RelaxedOptimalPlanner
from crplan.planners.pareto import ParetoPlanner
from crplan.planners.waypoint_ga import WaypointGAPlanner
from crplan.planners.wear_spreading import WearSpreadingPlanner

PLANNERS: dict[str, type[Planner]] = {
    p.name: p
    for p in (GeneticPlanner, PaperAStarPlanner, OptimalPlanner, RelaxedOptimalPlanner,
              ParetoPlanner, WearSpreadingPlanner, WaypointGAPlanner)
}


def register(cls: type[Planner]) -> type[Planner]:
    """Add a planner class to the registry under its ``name``."""
    PLANNERS[cls.name] = cls
    return cls


def make_planner(name: str, **params: Any) -> Planner:
    """A planner by its registry name, configured with keyword parameters."""
    if name not in PLANNERS:
        raise ParameterError(f"planner {name!r}: expected one of {', '.join(sorted(PLANNERS))}")
    cls = PLANNERS[name]
    accepted = [k for k, v in inspect.signature(cls.__init__).parameters.items()
                if k != "self" and v.kind == v.KEYWORD_ONLY]
    for key in params:
        if key not in accepted:
            raise ParameterError(f"planner {name!r} has no parameter {key!r} (accepted: "
                                 f"{', '.join(accepted) or 'none'})")
    return cls(**params)


__all__ = ["PLANNERS", "Planner", "PlanResult", "SectionResult", "SectionSearch",
           "make_planner", "register"]
