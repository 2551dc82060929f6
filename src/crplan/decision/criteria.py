"""The paper's four criteria (§4.2, SPEC §5) and the plug-in contract for more.

A criterion contributes an additive cost per edge of the section's environment and/or
a terminal cost of the path's end point. That split is what lets exact planners
optimise the multi-fitness function: ``f_dist``, ``f_mot`` and ``f_mech`` are sums over
edges, ``f_acc`` depends on the end point only.
"""

from __future__ import annotations

import threading
import weakref
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

from crplan.decision.names import DEFAULT_CRITERIA, DISTANCE
from crplan.errors import ParameterError
from crplan.geometry.environments import Environment


@dataclass(frozen=True)
class SectionWear:
    """Wear factors of one section, from the wear store's history.

    ``motor_factor[k]`` is ``(H_k + 1) / (H_mean + 1)`` for the section's motor ``k+1``
    (``H_mean`` over all the robot's motors); ``segment_factor[e]`` is
    ``(T_e + 1) / (T_mean + 1)`` over the section's edges.
    """

    motor_factor: np.ndarray
    segment_factor: np.ndarray
    #: Raw traversal counts ``T_e`` (for planners that reason about absolute wear).
    segment_traversals: np.ndarray | None = None
    #: ``min(segment_factor)`` when known from how the factors were made (else found on
    #: demand): the exact planner's bound needs it, and a scan of a million edges is not
    #: free.
    segment_floor: float | None = None

    @classmethod
    def none(cls, env: Environment) -> SectionWear:
        """No history: every step and every segment costs 1 (one read-only instance per
        environment: an objective is built before every plan, and at m = 1 these arrays
        hold a million edges)."""
        with _NO_WEAR_LOCK:
            wear = _NO_WEAR.get(env)
            if wear is None:
                arrays = np.ones(env.motors), np.ones(env.n_edges), np.zeros(env.n_edges)
                for a in arrays:
                    a.flags.writeable = False
                wear = _NO_WEAR[env] = cls(*arrays, 1.0 if env.n_edges else None)
            return wear

    @classmethod
    def from_counts(
        cls,
        motor_steps: np.ndarray,
        robot_mean_motor_steps: float,
        segment_traversals: np.ndarray,
    ) -> SectionWear:
        h = np.asarray(motor_steps, dtype=float)
        t = np.asarray(segment_traversals, dtype=float)
        mean = t.mean() + 1.0
        # the smallest factor by the same arithmetic as the factors: the same value
        floor = float((t.min() + 1.0) / mean) if t.size else None
        return cls((h + 1.0) / (robot_mean_motor_steps + 1.0), (t + 1.0) / mean, t, floor)

    @property
    def min_segment_factor(self) -> float:
        """The least-worn segment's factor (1 without edges)."""
        if self.segment_floor is not None:
            return self.segment_floor
        return float(self.segment_factor.min()) if self.segment_factor.size else 1.0


_NO_WEAR: weakref.WeakKeyDictionary[Environment, SectionWear] = weakref.WeakKeyDictionary()
_NO_WEAR_LOCK = threading.Lock()


class Criterion(Protocol):
    """What a criterion provides; either cost method may return ``None`` (no such cost).

    Optional, for the exact planner's heuristic: ``edge_bound(env, wear)`` returning
    ``(per_mm, floor)`` with every edge cost at least ``per_mm * length + floor`` (a
    criterion without it gets ``(0, min(edge_costs))``, found by one pass over its
    costs); ``terminal_is_goal_distance = True`` when the terminal cost is exactly the
    distance from the end point to the goal point (the paper's A* then computes it in the
    kernel; a coupled robot's whole-body search measures it at the end tip);
    ``end_tip_travel = True`` when, for a robot whose sections are coupled (planned as one
    body, :mod:`crplan.planners.whole_body`), the criterion is the end tip's travel, the
    sum of its moves' lengths (what a section's edge lengths add up to where the sections
    compose by translation).
    """

    name: str

    def edge_costs(self, env: Environment, wear: SectionWear) -> np.ndarray | None:
        """Additive cost of traversing each edge, shape (E,)."""

    def terminal_costs(
        self, env: Environment, goal_point: np.ndarray, nodes: np.ndarray | None
    ) -> np.ndarray | None:
        """Cost of ending the path at each of ``nodes`` (``None``: at every point)."""


class Distance:
    """``f_dist``: sum of Euclidean distances between consecutive points (mm)."""

    name = DISTANCE
    end_tip_travel = True

    def edge_costs(self, env: Environment, wear: SectionWear) -> np.ndarray:
        return env.edge_lengths()

    def edge_bound(self, env: Environment, wear: SectionWear) -> tuple[float, float]:
        return 1.0, 0.0  # the cost is the length

    def terminal_costs(self, env: Environment, goal_point: np.ndarray,
                       nodes: np.ndarray | None) -> None:
        return None


class MotorDamage:
    """``f_mot``: motor steps, each weighted by its motor's wear factor."""

    name = "motor"

    def edge_costs(self, env: Environment, wear: SectionWear) -> np.ndarray:
        factor = wear.motor_factor
        if np.all(factor == factor[0]):  # no gather needed (no history: all 1)
            return env.edge_steps * factor[0]
        return env.edge_steps * factor[env.edge_motor_index]

    def edge_cost_floor(self, env: Environment, wear: SectionWear) -> float:
        # the same products as edge_costs, over each motor's fewest steps an edge (in
        # plain floats: two of them, before every exact plan)
        floors = [steps * factor for steps, factor in
                  zip(env.motor_min_steps.tolist(), wear.motor_factor.tolist())
                  if steps != float("inf")]
        return min(floors) if floors else 0.0

    def edge_bound(self, env: Environment, wear: SectionWear) -> tuple[float, float]:
        return 0.0, self.edge_cost_floor(env, wear)

    def terminal_costs(self, env: Environment, goal_point: np.ndarray,
                       nodes: np.ndarray | None) -> None:
        return None


class MechanicalDamage:
    """``f_mech``: traversed tendon segments, each weighted by its wear factor."""

    name = "mechanical"

    def edge_costs(self, env: Environment, wear: SectionWear) -> np.ndarray:
        return np.asarray(wear.segment_factor, dtype=float)

    def edge_cost_floor(self, env: Environment, wear: SectionWear) -> float:
        return wear.min_segment_factor

    def edge_bound(self, env: Environment, wear: SectionWear) -> tuple[float, float]:
        return 0.0, self.edge_cost_floor(env, wear)

    def terminal_costs(self, env: Environment, goal_point: np.ndarray,
                       nodes: np.ndarray | None) -> None:
        return None


class Accuracy:
    """``f_acc``: distance (mm) from the path's last point to the goal point."""

    name = "accuracy"
    terminal_is_goal_distance = True

    def edge_costs(self, env: Environment, wear: SectionWear) -> None:
        return None

    def terminal_costs(
        self, env: Environment, goal_point: np.ndarray, nodes: np.ndarray | None
    ) -> np.ndarray:
        pts = env.points if nodes is None else env.points[nodes]
        d = pts - goal_point
        # summed x, y, z in this order: the compiled A* computes the same value
        return np.sqrt(d[..., 0] * d[..., 0] + d[..., 1] * d[..., 1] + d[..., 2] * d[..., 2])


@dataclass(frozen=True)
class CustomCriterion:
    """A user-defined criterion from callables.

    Examples
    --------
    >>> height = CustomCriterion("height", terminal=lambda env, g, n: env.points[n, 2])
    """

    name: str
    edge: Callable[[Environment, SectionWear], np.ndarray] | None = None
    terminal: Callable[[Environment, np.ndarray, np.ndarray], np.ndarray] | None = None
    _: None = field(default=None, repr=False)

    def __post_init__(self) -> None:
        if self.edge is None and self.terminal is None:
            raise ParameterError(
                f"criterion {self.name!r}: expected an edge cost, a terminal cost, or both"
            )

    def edge_costs(self, env: Environment, wear: SectionWear) -> np.ndarray | None:
        return None if self.edge is None else np.asarray(self.edge(env, wear), dtype=float)

    def terminal_costs(
        self, env: Environment, goal_point: np.ndarray, nodes: np.ndarray | None
    ) -> np.ndarray | None:
        if self.terminal is None:
            return None
        at = np.arange(env.n_points) if nodes is None else nodes
        return np.asarray(self.terminal(env, goal_point, at), dtype=float)


class WearSpreading:
    """Beyond the paper: the most-worn tendon segments priced up, so that plans keep
    away from them and the time to maintenance (set by the most-worn segment) grows.

    ``cost_e = length_e * strength * r_e ** exponent`` with
    ``r_e = clip((T_e - mean T) / (max T - mean T), 0, 1)``: segments at or below the
    mean wear cost nothing, the most-worn one ``strength`` times its length; a steep
    exponent touches only the top of the wear distribution, so while wear is even the
    criterion is silent. Added to ``distance`` with equal weights it makes each edge
    ``1 + strength * r ** exponent`` times as long (the ``wear-spreading`` planner).
    """

    name = "wear_spreading"

    def __init__(self, strength: float = 2.0, exponent: float = 8.0) -> None:
        if not strength >= 0:
            raise ParameterError(f"strength {strength!r}: expected a number >= 0")
        if not exponent > 0:
            raise ParameterError(f"exponent {exponent!r}: expected a number > 0")
        self.strength = float(strength)
        self.exponent = float(exponent)

    def edge_costs(self, env: Environment, wear: SectionWear) -> np.ndarray:
        t = (np.zeros(env.n_edges) if wear.segment_traversals is None
             else np.asarray(wear.segment_traversals, dtype=float))
        if t.size == 0:
            return np.zeros(0)
        spread = t.max() - t.mean()
        r = np.clip((t - t.mean()) / spread, 0.0, 1.0) if spread > 0 else np.zeros_like(t)
        return env.edge_lengths() * (self.strength * r ** self.exponent)

    def edge_bound(self, env: Environment, wear: SectionWear) -> tuple[float, float]:
        return 0.0, 0.0  # a segment at or below the mean costs nothing

    def terminal_costs(self, env: Environment, goal_point: np.ndarray,
                       nodes: np.ndarray | None) -> None:
        return None


#: Criterion types by name: the one list of what criteria exist (CLI, AHP, web, store and
#: report derive names and counts from it). A new criterion is one class plus
#: :func:`register_criterion`.
CRITERION_TYPES: dict[str, type] = {}


def register_criterion(cls: type) -> type:
    """Add a criterion class (with a ``name`` and a no-argument constructor) to the
    registry; usable as a class decorator."""
    name = getattr(cls, "name", None)
    if not isinstance(name, str) or not name:
        raise ParameterError(f"criterion class {cls!r}: expected a non-empty 'name'")
    if CRITERION_TYPES.get(name, cls) is not cls:
        raise ParameterError(f"criterion {name!r} is taken by {CRITERION_TYPES[name].__name__}")
    CRITERION_TYPES[name] = cls
    return cls


for _cls in (Distance, MotorDamage, MechanicalDamage, Accuracy, WearSpreading):
    register_criterion(_cls)



def make_criteria(names: tuple[str, ...] | list[str] = DEFAULT_CRITERIA
                  ) -> tuple[Criterion, ...]:
    """Criterion instances by registry name, in the given order.

    Examples
    --------
    >>> [c.name for c in make_criteria(("motor", "distance"))]
    ['motor', 'distance']
    """
    out = []
    for name in names:
        if name not in CRITERION_TYPES:
            raise ParameterError(f"criterion {name!r}: expected one of "
                                 f"{', '.join(CRITERION_TYPES)}")
        out.append(CRITERION_TYPES[name]())
    if len({c.name for c in out}) != len(out):
        raise ParameterError(f"criteria {list(names)}: names must be distinct")
    return tuple(out)


def paper_criteria() -> tuple[Criterion, ...]:
    """The paper's four criteria in Table 3's order."""
    return make_criteria(DEFAULT_CRITERIA)
