"""Whole-body planning among obstacles: one search in the robot's configuration space.

A state is every section's stop (one workspace index per section, motors in series as
the prototype); a move turns one motor of one section by ``m`` steps -- one edge of that
section's workspace. A lower section's pose moves every upper section's body, so the
sections cannot be planned apart: the search runs over the product of the sections'
workspaces, **implicitly** (neighbours generated on the fly from each section's CSR
adjacency; states and moves collision-checked lazily, when popped from the queue,
through :mod:`crplan.geometry.body`; the lower section's clearance computed once for all
its stops). The states live in a store (a record of g, clearance and parent, and the
flags) with a dense layout over the product index up to :data:`DENSE_MAX_STATES` (two
sections of 71 x 71 motor positions, ``m = 10`` on the arc model) and a sparse one (a
hash table that grows with the states touched) for larger products: the paper's
4-section robot at ``m = 70`` (121**4 configurations).

The criteria are the paper's four over the robot:

- ``distance``: the robot's end tip's travel (world frame, mm), which depends on every
  section's pose;
- ``motor``, ``mechanical`` (and any other criterion with edge costs and no terminal
  cost): each move's cost is the moved section's edge cost under that section's wear
  (the criteria's own ``edge_costs``);
- ``accuracy``: the end tip's distance to the goal point (a goal configuration's tip, or
  ``goal_point``).

A goal point is reached (``goal_mode="reach"``, the default): both planners plan to the
best reachable free configuration -- of the ``candidates`` configurations whose end tips
lie nearest the point (exactly, ties by index: :func:`crplan.geometry.global_environment.
GlobalEnvironment.nearest`), the first that is collision-free (``astar``, the paper's
alternative goal points) and, for ``optimal``, reachable from the start -- so a point that
is a configuration's tip is reached exactly, and the tip error (``accuracy``) is that
configuration's distance to the point. ``goal_mode="soft"`` is the other optimisation:
every free state may end the path, F = path cost + accuracy weight x end distance, exact
(``optimal`` only). With the distance weight at least the accuracy weight, staying where
the robot is may be its optimum: a choice to make by name, never by default.

Planners: ``optimal`` is A* with an admissible, consistent heuristic (the distance
weight times the larger of two bounds on the end tip's remaining travel -- the straight
line to the goal tip, and the sum over sections of a shortest path to the section's goal
stop whose moves weigh what they move the end tip at least (:attr:`Body.end_tip_travel`)
-- plus each section's hop bound times its cheapest move; toward a goal point
``min(w_dist, w_acc)`` times the tip's distance to it), reopening states whose cost
improves: the exact optimum on the grid.
``astar`` is the paper's A*-AHP over this space: a closed list, priority ``g + w_acc x
|tip - goal point|`` (its inadmissible heuristic), first-in first-out ties; toward a goal
point it plans to the nearest free configuration of the ``candidates`` nearest ones.
``wear-spreading`` is ``optimal`` under :data:`WEAR_SPREADING`. With a time limit
(:class:`SearchOptions`) ``optimal`` is anytime: weighted A* at falling inflations
(:data:`ANYTIME_INFLATIONS`), the best path so far and its bound. A GA is not offered
here (docs/decisions.md says why).

Examples
--------
>>> from crplan.geometry.environments import build_environment
>>> from crplan.geometry.scene import Scene
>>> from crplan.geometry.section import SectionParameters
>>> env = build_environment("cc", SectionParameters(steps_per_move=175))
>>> body = Body(env, 2, Scene.from_dict({"obstacles": []}))
>>> r = plan_whole_body(body, "optimal", (12, 12), goal=(13, 12))
>>> r.states, r.collision_free
([(12, 12), (13, 12)], True)
"""

from __future__ import annotations

import ctypes
import math
import mmap
import threading
import time
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numba import njit, typed, types

from crplan.decision.criteria import SectionWear, WearSpreading, make_criteria
from crplan.decision.names import DEFAULT_CRITERIA, DISTANCE
from crplan.errors import NoPath, ParameterError
from crplan.geometry.body import Body, move_clearance, move_free, section_bound_distance
from crplan.geometry.workspace import Environment
from crplan.planners.coupled import WHOLE_BODY_PLANNERS
from crplan.planners.kernels import checked_path, prefetch, tree_path

#: Products of at most this many states are searched over dense per-state arrays (17
#: bytes a state: about 430 MB at the most); larger ones over the sparse store, whose
#: memory grows with the states the search touches (:class:`_Workspace`).
DENSE_MAX_STATES = 26_000_000
#: The state store's layouts: ``auto`` (dense up to :data:`DENSE_MAX_STATES`, else
#: sparse), ``dense``, ``sparse`` (the same plans: a test holds them equal).
STORES = ("auto", "dense", "sparse")
#: The ``wear-spreading`` preset, as the section planner's: ``optimal`` on the distance and
#: the wear-spreading criterion (default strength and exponent), equal weights, the
#: objective's weights not used.
WEAR_SPREADING = ((DISTANCE, WearSpreading.name), (1.0, 1.0))
#: How a goal point ends a whole-body plan (the module docstring).
GOAL_MODES = ("reach", "soft")
#: Bits of a state's flags in the search: closed, clearance known, cost known (``g``,
#: ``parent`` and the clearance are allocated uninitialised: only the flags are zeroed),
#: cost checked (the lazy
#: search: ``g`` is the best queued cost until its move is checked).
CLOSED, KNOWN, SEEN, CHECKED = np.uint8(1), np.uint8(2), np.uint8(4), np.uint8(8)
#: Default cap on expansions.
DEFAULT_MAX_EXPANSIONS = 50_000_000
#: The anytime search's inflations of its heuristic, one weighted A* each, in order: each
#: finds a path of cost at most that many times the optimum (the heuristic is consistent),
#: the last (1.0) the proven optimum. A search is paused every
#: :data:`ANYTIME_CHECK_EXPANSIONS` expansions to look at the clock.
ANYTIME_INFLATIONS = (10.0, 3.0, 1.5, 1.2, 1.0)
ANYTIME_CHECK_EXPANSIONS = 1000
#: The clock of the time limit (a test may replace it).
_clock = time.perf_counter
#: A state's cost, clearance and checked parent side by side (one cache line holds four
#: states: a neighbour's costs come in one memory read); its flags are a dense array of
#: their own, which is all that a new search has to zero.
STATE_RECORD = np.dtype([("g", np.float64), ("clear", np.float32), ("parent", np.int32)])


@dataclass(frozen=True)
class SearchOptions:
    """How a whole-body search runs. ``lazy`` (``optimal`` only): collision-check a state
    and the move into it when its queue entry is popped, not when it is generated (same
    optimum, far fewer checks); ``False``: check every improving neighbour at once.
    ``store``: the state store's layout (:data:`STORES`; the same plans). ``time_limit``
    (seconds, ``optimal`` toward a configuration or a reached goal point): anytime -- a
    first path fast, improved until the limit (:data:`ANYTIME_INFLATIONS`); the result's
    ``params["bound"]`` says how far from the optimum it may be (1.0: proven)."""

    lazy: bool = True
    store: str = "auto"
    time_limit: float | None = None


@dataclass
class WholeBodyResult:
    """A whole-body plan.

    ``states``: each step's stop per section; ``motor_steps``: each step's ``[s1, s2]``
    per section (steps); ``criteria``: each criterion's raw value; ``fitness``: F;
    ``clearance_mm``: the smallest clearance along the path, every intermediate motor
    step included; ``step_clearance_mm``: the start's, then each move's smallest;
    ``expansions``; ``seconds`` (the search, wall).
    """

    planner: str
    states: list[tuple[int, ...]]
    motor_steps: list[list[list[int | float | None]]]
    fitness: float
    criteria: dict[str, float]
    weights: list[float]
    clearance_mm: float
    step_clearance_mm: list[float]
    expansions: int
    seconds: float
    goal: tuple[int, ...] | None = None
    goal_point: list[float] | None = None
    params: dict[str, Any] = field(default_factory=dict)
    #: The robot's end tip (world frame, mm) at each step.
    tips: list[list[float]] = field(default_factory=list)
    #: Seconds the search kernels took to load or compile before the plan (``warm_up``),
    #: apart from ``seconds``; 0.0 without a warm-up.
    startup_seconds: float = 0.0

    @property
    def collision_free(self) -> bool:
        return self.clearance_mm >= 0

    @property
    def reached(self) -> bool:
        """Whether the path ends at its goal configuration (the one given, or the one a
        goal point was reached by); a soft goal point's plan has none: ``False``."""
        return self.goal is not None and bool(self.states) and \
            tuple(self.states[-1]) == tuple(self.goal)

    @property
    def tip_error_mm(self) -> float:
        """The end tip's distance to the goal point (mm); 0.0 toward a goal configuration
        that is reached."""
        if not self.tips:
            return math.inf
        if self.goal_point is not None:
            return math.dist(self.tips[-1], self.goal_point)
        return 0.0 if self.reached else math.inf

    @property
    def tip_error(self) -> float | None:
        """:attr:`tip_error_mm` toward a goal point, else ``None`` (as
        :attr:`crplan.planners.base.PlanResult.tip_error`)."""
        return None if self.goal_point is None else self.tip_error_mm

    def criteria_totals(self) -> dict[str, float]:
        """Each criterion's raw value over the whole path (as
        :meth:`crplan.planners.base.PlanResult.criteria_totals`)."""
        return dict(self.criteria)

    def section_paths(self) -> list[list[int]]:
        """Each section's path: its stops, a repeat dropped where another section moved."""
        out: list[list[int]] = [[int(i)] for i in self.states[0]] if self.states else []
        for st in self.states[1:]:
            for k, i in enumerate(st):
                if out[k][-1] != i:
                    out[k].append(int(i))
        return out

    def move_order(self) -> list[int]:
        """The section (from 0) each move turns, in order: the bodies pass the obstacles
        only so (an executor interleaves the sections' paths by it)."""
        return [next(k for k in range(len(a)) if a[k] != b[k])
                for a, b in zip(self.states[:-1], self.states[1:])]

    def recorded_plan(self) -> dict[str, Any]:
        """What an executor records of the plan besides its paths (its ``plan``): the
        move order it drives the sections' paths in (``order``), recorded with the
        parameters too, so the store's move says how the body went."""
        order = self.move_order()
        return {"planner": self.planner,
                "params": {**self.params, "whole_body": True, "order": order},
                "weights": self.weights, "criteria": self.criteria, "fitness": self.fitness,
                "order": order}

    def as_dict(self) -> dict[str, Any]:
        return {
            "planner": self.planner, "whole_body": True,
            "states": [list(s) for s in self.states], "motor_steps": self.motor_steps,
            "fitness": self.fitness, "criteria": self.criteria, "weights": self.weights,
            "collision_free": self.collision_free, "clearance_mm": self.clearance_mm,
            "step_clearance_mm": self.step_clearance_mm, "expansions": self.expansions,
            "seconds": self.seconds, "startup_seconds": self.startup_seconds,
            "goal": None if self.goal is None else list(self.goal),
            "goal_point": self.goal_point, "end_tip_mm": self.tips[-1] if self.tips else None,
            "reached": self.reached, "tip_error_mm": self.tip_error_mm,
            "composition": "frames", "params": self.params,
        }


def check_criteria(env: Environment, criteria: Sequence[str]) -> tuple[Any, ...]:
    """The criteria by registry name, or a :class:`ParameterError` for one a whole body
    cannot measure: one with a terminal cost of a section's point that is not the end
    tip's distance to the goal point (accepted: edge-cost criteria, the end tip's travel,
    its distance to the goal point: :meth:`_Problem.make`)."""
    crit = make_criteria(tuple(criteria))
    for cr in crit:
        if getattr(cr, "end_tip_travel", False) or \
                getattr(cr, "terminal_is_goal_distance", False):
            continue
        if cr.terminal_costs(env, env.points[0], np.array([0])) is not None:
            raise ParameterError(f"criterion {cr.name!r} has a terminal cost of a section's "
                                 f"point: not defined for the whole body (accepted: "
                                 f"edge-cost criteria, the end tip's travel, its distance "
                                 f"to the goal point)")
    return crit


def check_product_size(n_points: int, n_sections: int) -> int:
    """The number of product states of ``n_sections`` sections of ``n_points`` stops, or
    a :class:`ParameterError` where a state's product index would not fit the search's
    64-bit integers (no other ceiling: the sparse store holds the states a search
    touches, :class:`_Workspace`)."""
    n = n_points ** n_sections
    if n >= 2 ** 62:
        raise ParameterError(
            f"{n_sections} sections of {n_points} points: {n} configurations; the "
            f"whole-body search numbers them in 64-bit integers (fewer than 2**62)")
    return n


def plan_whole_body(body: Body, planner: str, start: Sequence[int],
                    goal: Sequence[int] | None = None,
                    goal_point: Sequence[float] | None = None,
                    weights: Sequence[float] | None = None,
                    criteria: Sequence[str] = DEFAULT_CRITERIA,
                    wear: Sequence[SectionWear] | None = None,
                    candidates: int = 5,
                    max_expansions: int = DEFAULT_MAX_EXPANSIONS,
                    goal_mode: str = "reach", search: SearchOptions | None = None
                    ) -> WholeBodyResult:
    """Plan ``body`` from ``start`` (one stop per section) to ``goal`` (a configuration)
    or toward ``goal_point`` (x, y, z mm) with ``planner`` (:data:`WHOLE_BODY_PLANNERS`;
    ``wear-spreading``: ``optimal`` under :data:`WEAR_SPREADING`, ``criteria`` and
    ``weights`` not used).

    Raises :class:`ParameterError` for bad input (a colliding start or goal included)
    and :class:`NoPath` when no collision-free path exists (or none was found within
    ``max_expansions`` expansions). ``goal_mode`` (with ``goal_point``): ``reach`` or
    ``soft`` (the module's docstring). ``search``: how the search runs
    (:class:`SearchOptions`; the plan is the same).
    """
    opts = SearchOptions() if search is None else search
    lazy, store = opts.lazy, opts.store
    label, planner = planner, "optimal" if planner == "wear-spreading" else planner
    if label == "wear-spreading":
        criteria, weights = WEAR_SPREADING
    if opts.time_limit is not None:
        limit = opts.time_limit
        if isinstance(limit, bool) or not isinstance(limit, (int, float)) or \
                not 0 < limit <= 3600:
            raise ParameterError(f"time limit {limit!r}: expected seconds in (0, 3600]")
        if planner != "optimal" or goal_mode == "soft" and goal is None:
            raise ParameterError(f"a time limit goes with planner 'optimal' (or "
                                 f"wear-spreading) toward a configuration or a reached goal "
                                 f"point, not planner {label!r} with goal mode {goal_mode!r}")
    if not isinstance(max_expansions, int) or max_expansions < 1:
        raise ParameterError(f"max_expansions {max_expansions!r}: expected a whole number "
                             f">= 1")
    if label not in WHOLE_BODY_PLANNERS:
        raise ParameterError(f"planner {label!r} with a scene: expected one of "
                             f"{', '.join(WHOLE_BODY_PLANNERS)}")
    if goal_mode not in GOAL_MODES:
        raise ParameterError(f"goal mode {goal_mode!r}: expected one of {', '.join(GOAL_MODES)}")
    if store not in STORES:
        raise ParameterError(f"store {store!r}: expected one of {', '.join(STORES)}")
    if goal_mode == "soft" and planner != "optimal":
        raise ParameterError(f"goal mode 'soft' is an exact optimisation: planner 'optimal' "
                             f"only, not {planner!r}")
    check_product_size(body.env.n_points, body.n_sections)
    problem = _Problem.make(body, criteria, weights, wear, store, opts.time_limit)
    start_idx = problem.check_free(start, "start")
    if opts.time_limit is not None:  # one deadline for the plan, its candidates included
        problem.started = _clock()
        problem.deadline = problem.started + float(opts.time_limit)
    if (goal is None) == (goal_point is None):
        raise ParameterError("give exactly one of a goal configuration or a goal point")
    target_point = None if goal_point is None else _point(goal_point)
    t0 = time.perf_counter()
    if goal is not None or goal_mode == "soft":
        goal_idx = None if goal is None else problem.check_free(goal, "goal")
        states, expansions = problem.search(start_idx, goal_idx, target_point,
                                            planner == "optimal", max_expansions, bool(lazy))
    else:
        assert target_point is not None
        goal_idx, states, expansions = _reach(problem, planner, start_idx, target_point,
                                              candidates, max_expansions, bool(lazy))
    seconds = time.perf_counter() - t0
    point = target_point if target_point is not None else problem.tip(states[-1])
    out = problem.result(label, states, point, expansions, seconds, goal_idx, goal_point)
    out.params["goal_mode"] = goal_mode if goal_point is not None else None
    out.params["bound"] = problem.bound if planner == "optimal" else None
    if problem.anytime:
        out.params["anytime"] = problem.anytime
    return out


def warm_up(body: Body, planner: str, start: Sequence[int], toward_point: bool = False,
            criteria: Sequence[str] = DEFAULT_CRITERIA
            ) -> float:
    """Load (or compile) the search kernels a plan of ``planner`` from ``start`` uses,
    with a search from the start to itself (and a nearest-tip query where the plan goes
    ``toward_point``); returns its seconds, the start-up a plan's ``seconds`` then leaves
    out (:attr:`WholeBodyResult.startup_seconds`)."""
    t0 = time.perf_counter()
    if planner == "wear-spreading":
        planner, criteria = "optimal", WEAR_SPREADING[0]
    problem = _Problem.make(body, criteria, None, None)
    idx = problem.check_free(start, "start")
    point = problem.tip(idx) if toward_point else None
    problem.search(idx, idx, point, planner == "optimal", 1)
    if point is not None:
        problem.free_nearest(point, 1)
    return time.perf_counter() - t0


def _reach(problem: _Problem, planner: str, start: np.ndarray, point: np.ndarray,
           candidates: int, limit: int, lazy: bool
           ) -> tuple[np.ndarray, list[tuple[int, ...]], int]:
    """A goal point reached: the goal configuration chosen (module docstring), the path
    to it and the expansions of the search that found it."""
    if planner == "astar":  # the paper's rule: the nearest free of the candidates
        goal = problem.nearest_free(point, candidates)
        states, expansions = problem.search(start, goal, point, False, limit, lazy)
        return goal, states, expansions
    for goal in problem.free_nearest(point, candidates):
        try:
            states, expansions = problem.search(start, goal, point, True, limit, lazy)
        except NoPath as exc:
            if "gave up" in str(exc):
                raise
            continue  # free, but walled off from the start: the next nearest
        return goal, states, expansions
    raise NoPath(f"none of the {candidates} configurations nearest the goal point "
                 f"{point.tolist()} is collision-free and reachable from {start.tolist()}: "
                 f"raise --candidates")


def evaluate_path(body: Body, states: Sequence[Sequence[int]],
                  goal_point: Sequence[float] | None = None,
                  weights: Sequence[float] | None = None,
                  criteria: Sequence[str] = DEFAULT_CRITERIA,
                  wear: Sequence[SectionWear] | None = None,
                  planner: str = "given") -> WholeBodyResult:
    """F, its criteria, and the clearance (every intermediate motor step) of a given grid
    path of ``body`` -- one stop per section per state, consecutive states one move
    apart -- under the same criteria as :func:`plan_whole_body` (accuracy toward
    ``goal_point``, default the last state's tip). For scoring other planners' paths
    (e.g. OMPL's, snapped to the grid). A :class:`ParameterError` names the first step
    that is not one move."""
    problem = _Problem.make(body, criteria, weights, wear)
    if len(states) == 0:
        raise ParameterError("path is empty: expected at least one configuration")
    path = [tuple(int(v) for v in _sized(st, body.n_sections, "state")) for st in states]
    for k, st in enumerate(path):
        for j, v in enumerate(st):
            body.env.check_index(v, f"state {k} section {j + 1} index")
    for k, (a, b) in enumerate(zip(path[:-1], path[1:])):
        moved = [j for j in range(len(a)) if a[j] != b[j]]
        if len(moved) != 1 or body.env.edge_ids([a[moved[0]]], [b[moved[0]]])[0] < 0:
            raise ParameterError(f"step {k}: {list(a)} -> {list(b)} is not one move (one "
                                 f"section along one edge of its workspace)")
    point = problem.tip(path[-1]) if goal_point is None else _point(goal_point)
    return problem.result(planner, path, point, 0, 0.0, None, goal_point)


def _point(p: Sequence[float]) -> np.ndarray:
    a = np.asarray(p, dtype=float)
    if a.shape != (3,) or not np.all(np.isfinite(a)):
        raise ParameterError(f"goal point {list(np.ravel(p))}: expected x,y,z finite (mm)")
    return a


@dataclass(eq=False)
class _Problem:
    """The arrays a search over ``body``'s configuration space needs."""

    body: Body
    names: list[str]
    weights: np.ndarray
    edge_raw: np.ndarray  # (S, C, E): raw edge cost of each edge criterion per section
    edge_other: np.ndarray  # (S, E): weighted edge costs of the edge criteria
    travel: np.ndarray  # (C,): which criteria are the end tip's travel
    to_goal: np.ndarray  # (C,): which are its distance to the goal point

    store: str = "auto"
    time_limit: float | None = None
    #: The last search's bound on its path's cost over the optimum (1.0: proven), and the
    #: anytime search's runs (inflation, cost, seconds from its start, expansions).
    bound: float = 1.0
    anytime: list[dict[str, Any]] = field(default_factory=list)
    #: The time-limited plan's start and deadline on :data:`_clock` (set by
    #: :func:`plan_whole_body`: a goal point's candidates share them).
    started: float = 0.0
    deadline: float = math.inf
    #: What every search of this problem toward a goal stop shares (the adjacency as
    #: int64, each goal's hop bounds and travel bounds): an anytime plan searches the
    #: same goal five times.
    _shared: dict[Any, Any] = field(default_factory=dict)

    def _goal_bounds(self, goal: np.ndarray, travel: bool) -> tuple[np.ndarray, np.ndarray]:
        """``goal``'s hop bounds per section and stop, and (with ``travel``) its travel
        bounds (:meth:`travel_to`; zeros without), computed once per goal."""
        key = (tuple(int(v) for v in goal), travel)
        if key not in self._shared:
            env, s = self.body.env, self.body.n_sections
            hops = np.stack([env.hop_bound().hops(int(goal[k])).astype(float)
                             for k in range(s)])
            self._shared[key] = (hops, self.travel_to(goal) if travel else
                                 np.zeros((s, env.n_points)))
        return self._shared[key]

    @classmethod
    def make(cls, body: Body, criteria: Sequence[str], weights: Sequence[float] | None,
             wear: Sequence[SectionWear] | None, store: str = "auto",
             time_limit: float | None = None) -> _Problem:
        """The problem under ``criteria`` (registry names), each measured over the body
        as it declares (:class:`~crplan.decision.criteria.Criterion`): the end tip's travel
        (``end_tip_travel``), the end tip's distance to the goal point
        (``terminal_is_goal_distance``), or the moved section's edge costs."""
        env, s = body.env, body.n_sections
        crit = check_criteria(env, criteria)
        names = [c.name for c in crit]
        w = np.ones(len(names)) if weights is None else np.asarray(weights, dtype=float)
        if w.shape != (len(names),) or not np.all(np.isfinite(w)) or np.any(w < 0):
            raise ParameterError(f"weights {np.ravel(w).tolist()}: expected {len(names)} "
                                 f"finite numbers >= 0 for {', '.join(names)}")
        if wear is not None and len(wear) != s:
            raise ParameterError(f"wear of {len(wear)} sections: expected {s}")
        travel = np.array([bool(getattr(c, "end_tip_travel", False)) for c in crit])
        to_goal = np.array([bool(getattr(c, "terminal_is_goal_distance", False))
                            for c in crit])
        raw = np.zeros((s, len(names), env.n_edges))
        for k in range(s):
            sw = SectionWear.none(env) if wear is None else wear[k]
            for c, cr in enumerate(crit):
                if travel[c] or to_goal[c]:
                    continue
                costs = cr.edge_costs(env, sw)
                if costs is not None:
                    raw[k, c] = costs
        other = np.einsum("c,sce->se", np.where(travel | to_goal, 0.0, w), raw)
        return cls(body, names, w, raw, np.ascontiguousarray(other), travel, to_goal,
                   store, time_limit)

    @property
    def w_travel(self) -> float:
        """The weight on the end tip's travel (the criteria that measure it, summed)."""
        return float(self.weights[self.travel].sum())

    @property
    def w_goal(self) -> float:
        """The weight on the end tip's distance to the goal point."""
        return float(self.weights[self.to_goal].sum())

    # ---------------------------------------------------------- states
    def encode(self, idx: Sequence[int] | np.ndarray) -> int:
        n = self.body.env.n_points
        return int(sum(int(i) * n ** k for k, i in enumerate(idx)))

    def decode(self, state: int) -> tuple[int, ...]:
        n = self.body.env.n_points
        return tuple(int(state // n ** k % n) for k in range(self.body.n_sections))

    def check_free(self, config: Sequence[int], what: str) -> np.ndarray:
        idx = np.asarray([self.body.env.check_index(v, f"{what} section {k + 1} index")
                          for k, v in enumerate(_sized(config, self.body.n_sections, what))])
        c = self.body.clearance_of_indices(idx)
        if c < 0:
            raise ParameterError(f"{what} {idx.tolist()} collides: clearance {c:.2f} mm "
                                 f"(the body overlaps an obstacle by {-c:.2f} mm)")
        return idx

    def tip(self, idx: Sequence[int] | np.ndarray) -> np.ndarray:
        return self.body.backbone_of_indices(list(idx))[-1]

    def free_nearest(self, point: np.ndarray, candidates: int) -> Iterator[np.ndarray]:
        """The collision-free ones of the ``candidates`` configurations whose end tips
        lie nearest ``point``, nearest first (each checked only when it is asked for)."""
        from crplan.geometry.global_environment import GlobalEnvironment

        genv = GlobalEnvironment.uniform(self.body.env, self.body.n_sections, "rotate")
        return (np.asarray(idx) for idx, _, _ in genv.nearest(point, candidates)
                if self.body.clearance_of_indices(idx) >= 0)

    def nearest_free(self, point: np.ndarray, candidates: int) -> np.ndarray:
        """The configuration nearest ``point`` among the ``candidates`` nearest ones that
        is free (the paper's alternative goal points)."""
        free = next(self.free_nearest(point, candidates), None)
        if free is not None:
            return free
        raise NoPath(f"none of the {candidates} configurations nearest the goal point "
                     f"{point.tolist()} is collision-free: raise --candidates or use "
                     f"--planner optimal")

    def travel_to(self, goal: np.ndarray) -> np.ndarray:
        """``(S, N)``: for each section and stop, the shortest path to the section's goal
        stop in its workspace, each move weighted by its bound on the end tip's travel
        (:attr:`Body.end_tip_travel`): together a lower bound on the end tip's travel to
        the goal configuration, whatever the order of the sections' moves."""
        from scipy.sparse.csgraph import dijkstra

        env, bounds = self.body.env, self.body.end_tip_travel
        out = np.zeros((self.body.n_sections, env.n_points))
        for k, w in enumerate(bounds):
            if env.n_edges and w.max() > 0:  # (weights kept > 0: every move an edge)
                d = dijkstra(env.to_scipy(np.maximum(w, 1e-300)), indices=int(goal[k]))
                out[k] = np.where(np.isfinite(d), d, 0.0)
        return out

    # ---------------------------------------------------------- search
    def search(self, start: np.ndarray, goal: np.ndarray | None, point: np.ndarray | None,
               exact: bool, limit: int, lazy: bool = True
               ) -> tuple[list[tuple[int, ...]], int]:
        """The path from ``start`` to ``goal`` (or the soft goal toward ``point``) and the
        expansions; with a time limit (exact, toward a configuration) the anytime
        schedule (:meth:`_anytime`)."""
        self.bound, self.anytime = 1.0, []
        if self.time_limit is None or not exact or goal is None:
            states, expansions, _ = self._search_once(start, goal, point, exact, limit,
                                                      lazy, 1.0, math.inf)
            assert states is not None  # no deadline: never paused
            return states, expansions
        return self._anytime(start, goal, point, limit, lazy)

    def _anytime(self, start: np.ndarray, goal: np.ndarray, point: np.ndarray | None,
                 limit: int, lazy: bool) -> tuple[list[tuple[int, ...]], int]:
        """Weighted A* at each of :data:`ANYTIME_INFLATIONS` in turn until the plan's
        deadline: the cheapest path found, its bound the smallest inflation completed (a
        later search that gives up -- its expansions or its store -- ends the schedule,
        the path found kept); the exact search's path, once it completes. Each run's
        ``cost`` is F (the path's cost, and toward a goal point its accuracy term).

        Lazy (the default), the searches reuse each other as ARA* does: one store and
        one queue, each search going on from the last one's states (:func:`_next_search`:
        its queue and the cheaper ways into expanded states it kept, re-keyed), so the
        schedule expands each state far fewer times than fresh searches would. Eager
        (``lazy=False``), each search starts afresh."""
        t0, deadline = self.started, self.deadline
        if not math.isfinite(deadline):  # (called without plan_whole_body's deadline)
            t0 = _clock()
            deadline = t0 + float(self.time_limit or 0.0)
        terminal = 0.0 if point is None else \
            self.w_goal * float(np.linalg.norm(self.tip(goal) - point))
        best: tuple[float, list[tuple[int, ...]]] | None = None
        total = 0
        searches = self._reusing(start, goal, point, limit, deadline) if lazy else (
            (inflation, *self._fresh(start, goal, point, limit, inflation, deadline))
            for inflation in ANYTIME_INFLATIONS)
        try:
            for inflation, states, expansions, cost in searches:
                if isinstance(states, NoPath):
                    if best is None:
                        raise states
                    self.anytime.append({"inflation": inflation, "stopped": str(states)})
                    break
                total += expansions
                if states is None:
                    break  # the time is up
                self.anytime.append({"inflation": inflation, "cost": cost + terminal,
                                     "seconds": _clock() - t0, "expansions": expansions})
                if best is None or cost < best[0] or inflation == 1.0:
                    best = (cost, states)
                self.bound = inflation
                if _clock() > deadline:
                    break
        finally:
            searches.close()  # the shared store given back now
        if best is None:
            raise NoPath(f"no path found from {start.tolist()} within the time limit of "
                         f"{self.time_limit:g} s (gave up; {total} states expanded)")
        return best[1], total

    def _fresh(self, start: np.ndarray, goal: np.ndarray, point: np.ndarray | None,
               limit: int, inflation: float, deadline: float) -> tuple[Any, int, float]:
        """One fresh, eager search of the anytime schedule (``lazy=False``): ``(states or
        None or the NoPath, expansions, cost)``."""
        try:
            return self._search_once(start, goal, point, True, limit, False, inflation,
                                     deadline)
        except NoPath as exc:
            return exc, 0, math.inf

    def _reusing(self, start: np.ndarray, goal: np.ndarray, point: np.ndarray | None,
                 limit: int, deadline: float) -> Iterator[tuple[float, Any, int, float]]:
        """The lazy anytime schedule's searches as ARA* runs them (see :meth:`_anytime`),
        each ``(inflation, states or None where the time is up or the NoPath, expansions,
        cost)``; the store and the queue are shared and given back at the end."""
        work, heap, slack = self._store(ANYTIME_INFLATIONS[0])
        total = self.body.env.n_points ** self.body.n_sections
        dense_fits = total <= DENSE_MAX_STATES
        status = np.zeros(STATUS_FIELDS)
        status[STATUS_REUSE] = 1.0
        goal_state, previous = self.encode(goal), None
        last: tuple[list[tuple[int, ...]], float] = ([], math.inf)  # the last path, its cost
        # the heuristic at the goal, uninflated: its straight-line part toward a goal
        # point (toward a configuration every part is 0 there)
        goal_h = 0.0 if point is None else self.w_travel * float(
            np.linalg.norm(self.tip(goal) - point))
        try:
            for inflation in ANYTIME_INFLATIONS:
                arrays = self._arrays(goal, point, True, True, inflation)
                if previous is not None:
                    _next_search(heap, status, work.scratch, _find(
                        work.keys, work.meta, goal_state) if work.sparse else goal_state,
                        inflation / previous, goal_h * inflation)
                    if inflation == 1.0 and work.sparse and self.store == "auto" and \
                            dense_fits:  # the exact search, the longest: on the dense store
                        work = work.to_dense(total, heap, int(status[1]), status)
                status[STATUS_PAUSE] = ANYTIME_CHECK_EXPANSIONS
                try:
                    end, expansions, work, heap = self._run(arrays, work, heap, slack,
                                                            status, start, limit, deadline)
                except NoPath as exc:  # the store's ceiling
                    yield inflation, exc, 0, math.inf
                    return
                if end == PAUSED:
                    yield inflation, None, expansions, math.inf
                    return
                if end < 0:
                    yield inflation, self._no_path(start, goal, expansions, limit), 0, \
                        math.inf
                    return
                states = self.path(work, int(status[STATUS_START]), end)
                # a reused search may pop the goal before the descendants of a state it
                # made cheaper are expanded again: its path can cost less than the goal's
                # stored cost (the exact search's, reopening, cannot); the last path
                # found again costs what it cost
                if previous is None or inflation == 1.0:
                    cost = float(work.record["g"][end])
                elif states != last[0]:
                    cost = self.path_cost(states)
                else:
                    cost = last[1]
                yield inflation, states, expansions, cost
                previous, last = inflation, (states, cost)
        finally:
            work.give_back()

    def _arrays(self, goal: np.ndarray | None, point: np.ndarray | None, exact: bool,
                lazy: bool, inflation: float) -> tuple[Any, ...]:
        """What the compiled search of one problem takes: ``(space, costs, heuristic,
        model)``, the heuristic times ``inflation`` (see :func:`_search`)."""
        body, env = self.body, self.body.env
        s, n = body.n_sections, env.n_points
        indptr, nbr, eid = env.adjacency
        if "space" not in self._shared:
            self._shared["space"] = (s, n, indptr.astype(np.int64), nbr.astype(np.int64),
                                     eid.astype(np.int64))
        space = self._shared["space"]
        w_dist, w_acc = self.w_travel, self.w_goal
        target: np.ndarray
        travel, w_travel = np.zeros((s, n)), 0.0
        if goal is not None:
            goal_state = self.encode(goal)
            target = self.tip(goal) if point is None else point
            with_travel = exact and point is None and w_dist > 0
            hops, found = self._goal_bounds(goal, with_travel)
            if with_travel:
                travel, w_travel = found, w_dist * (1.0 - 1e-9)
            cmin = self.edge_other.min(axis=1) if env.n_edges else np.zeros(s)
            scale = w_dist
        else:
            assert point is not None  # a goal or a goal point (checked by the caller)
            goal_state, target = -1, point
            hops, cmin = np.zeros((s, n)), np.zeros(s)
            scale = min(w_dist, w_acc)
        if not exact:  # the paper's priority: F of the path so far, accuracy included
            hops, cmin, scale, travel, w_travel = (np.zeros((s, n)), np.zeros(s), w_acc,
                                                   np.zeros((s, n)), 0.0)
        costs = (self.edge_other, w_dist, w_acc, np.asarray(target, dtype=float),
                 goal_state, exact, lazy and exact, exact and inflation == 1.0)
        heuristic = (hops, cmin.astype(float) * inflation, float(scale) * inflation, travel,
                     float(w_travel) * inflation)
        low = body.lowest_clearance
        bounds = np.array([body.step_bound(k) for k in range(s)])
        # a state's clearance above half the largest move's bound proves each of its
        # moves free at once (with the other end's): no need to know it exactly
        enough = float(bounds.max()) * env.section.steps_per_move / 2 + body.scene.body_radius
        model = (body.poses, body.kernel_params, body.kernel_scene, low, bounds,
                 body.chunk_radii, enough)
        return space, costs, heuristic, model

    def _store(self, inflation: float) -> tuple[_Workspace, np.ndarray, int]:
        """A search's store (:class:`_Workspace`), its queue and the queue's slack."""
        env, s = self.body.env, self.body.n_sections
        total = env.n_points ** s
        if self.store == "dense" and total > DENSE_MAX_STATES:
            raise ParameterError(f"store 'dense' for {total} states: at most "
                                 f"{DENSE_MAX_STATES} (use 'sparse' or 'auto')")
        # auto: dense up to DENSE_MAX_STATES, but sparse for an inflated search (it
        # touches few states: no dense flags to zero)
        sparse = self.store == "sparse" or (self.store == "auto" and (
            total > DENSE_MAX_STATES or inflation > 1.0))
        degree = int(np.diff(env.adjacency[0]).max()) if env.n_edges else 0
        # room for an expansion's or a requeue's entries (and new states) after any pop
        slack = 2 * s * degree + 2
        return _Workspace.take(total, sparse), np.empty((min(total, HEAP_ROWS) + slack, 4)), \
            slack

    def _run(self, arrays: tuple[Any, ...], work: _Workspace, heap: np.ndarray, slack: int,
             status: np.ndarray, start: np.ndarray, limit: int, deadline: float
             ) -> tuple[int, int, _Workspace, np.ndarray]:
        """The compiled search run to its end (or :data:`PAUSED` where ``deadline`` on
        :data:`_clock` has passed), its queue or store grown where full: ``(end,
        expansions, store, queue)``."""
        space, costs, heuristic, model = arrays
        while True:  # a full queue or store grows, and the search goes on
            end, expansions = _search(space, costs, heuristic, model, work.scratch, heap,
                                      slack, self.encode(start), limit, status, work.bad)
            if end == QUEUE_FULL:
                heap = _grown(heap, int(status[1]), int(status[STATUS_KEPT]))
            elif end == STORE_FULL:
                work = work.grown(heap, int(status[1]), status)
            elif end == PAUSED:
                if _clock() > deadline:
                    return PAUSED, int(expansions), work, heap
                status[STATUS_PAUSE] = expansions + ANYTIME_CHECK_EXPANSIONS
            else:
                return int(end), int(expansions), work, heap

    def _no_path(self, start: np.ndarray, goal: np.ndarray | None, expansions: int,
                 limit: int) -> NoPath:
        if expansions > limit:
            return NoPath(f"no path found from {start.tolist()} within max_expansions "
                          f"{limit} (gave up)")
        return NoPath(f"no collision-free path from {start.tolist()} to "
                      f"{'the goal point' if goal is None else goal.tolist()} "
                      f"({expansions} states expanded)")

    def _search_once(self, start: np.ndarray, goal: np.ndarray | None,
                     point: np.ndarray | None, exact: bool, limit: int, lazy: bool,
                     inflation: float, deadline: float
                     ) -> tuple[list[tuple[int, ...]] | None, int, float]:
        """One search, its heuristic times ``inflation``: the path (``None`` where it was
        stopped at ``deadline``, on :data:`_clock`), the expansions and the path's cost."""
        arrays = self._arrays(goal, point, exact, lazy, inflation)
        work, heap, slack = self._store(inflation)
        status = np.zeros(STATUS_FIELDS)
        status[STATUS_PAUSE] = ANYTIME_CHECK_EXPANSIONS if math.isfinite(deadline) else np.inf
        try:
            end, expansions, work, heap = self._run(arrays, work, heap, slack, status, start,
                                                    limit, deadline)
            if end == PAUSED:
                return None, expansions, math.inf
            states = ([] if end < 0 else
                      self.path(work, int(status[STATUS_START]), int(end)))
            cost = float(work.record["g"][end]) if end >= 0 else math.inf
        finally:
            work.give_back()
        if end < 0:
            raise self._no_path(start, goal, expansions, limit)
        return states, int(expansions), cost

    def moves(self, states: Sequence[tuple[int, ...]]) -> list[tuple[int, int]]:
        """Each move of a path: the section it turns and that section's edge."""
        env = self.body.env
        out = []
        for a, b in zip(states[:-1], states[1:]):
            k = next(i for i in range(len(a)) if a[i] != b[i])
            out.append((k, int(env.edge_ids([a[k]], [b[k]])[0])))
        return out

    def path_cost(self, states: Sequence[tuple[int, ...]]) -> float:
        """The search's cost of a path: each move's edge costs (the moved section's)
        plus the travel weight times the end tip's travel, summed along it."""
        tips = [self.tip(st) for st in states]
        total = 0.0
        for (k, e), ta, tb in zip(self.moves(states), tips[:-1], tips[1:]):
            total += float(self.edge_other[k, e]) + self.w_travel * float(
                np.linalg.norm(tb - ta))
        return total

    def path(self, work: _Workspace, start: int, end: int) -> list[tuple[int, ...]]:
        """The states from slot ``start`` to slot ``end`` of ``work`` along the parents
        (the searches' one path reconstruction, :func:`kernels.tree_path`; a loop of
        parents, a bug, raises instead of running forever)."""
        slots = checked_path(tree_path(work.parent, start, end, True), "whole-body search")
        return [self.decode(work.state_of(int(x))) for x in slots]

    # ---------------------------------------------------------- result
    def result(self, planner: str, states: list[tuple[int, ...]], point: np.ndarray,
               expansions: int, seconds: float, goal: np.ndarray | None,
               goal_point: Sequence[float] | None) -> WholeBodyResult:
        body, env = self.body, self.body.env
        tips = np.array([self.tip(st) for st in states])
        sums = np.zeros(len(self.names))
        clear = [body.clearance_of_indices(list(states[0]))]
        for a, b, (k, e) in zip(states[:-1], states[1:], self.moves(states)):
            sums += self.edge_raw[k, :, e]
            clear.append(float(move_clearance(np.asarray(a, dtype=np.int64), k, b[k],
                                              body.kernel_params, body.poses,
                                              body.kernel_scene)))
        sums[self.travel] = float(np.linalg.norm(np.diff(tips, axis=0), axis=1).sum())
        sums[self.to_goal] = float(np.linalg.norm(tips[-1] - point))
        raw = {n: float(v) for n, v in zip(self.names, sums)}
        fitness = float(sum(float(w) * float(v) for w, v in zip(self.weights, sums)))
        out = WholeBodyResult(
            planner=planner, states=states,
            motor_steps=[[[_step_value(v) for v in body.stop_steps[i]] for i in st]
                         for st in states],
            fitness=fitness, criteria=raw, weights=self.weights.tolist(),
            clearance_mm=float(min(clear)), step_clearance_mm=clear, expansions=expansions,
            seconds=seconds, goal=None if goal is None else tuple(int(v) for v in goal),
            goal_point=None if goal_point is None else [float(v) for v in goal_point],
            params={"criteria": self.names, "sections": body.n_sections,
                    "environment": env.kind, "steps_per_move": env.section.steps_per_move,
                    "body_radius": body.scene.body_radius, "spacing_mm": body.spacing},
            tips=tips.tolist())
        return out


class _Workspace:
    """A search's state store: a record a state (``g``, the clearance, the parent slot:
    uninitialised, read only where the flags say so) and the flags (zeroed), in one of
    two layouts:

    - **dense**: a slot per state of the product (the slot is the state's product
      index); for products up to :data:`DENSE_MAX_STATES`;
    - **sparse**: an open-addressing hash table (``keys``: the state + 1 in its slot, 0
      where free; linear probing from a multiplicative hash) with the records beside it:
      memory grows with the states the search touches, not the product. It starts at
      :data:`SPARSE_FIRST_SLOTS` and doubles (:meth:`grown`, the search going on where
      it stopped) when more than :data:`SPARSE_LOAD` of its slots are used, up to
      :data:`SPARSE_MAX_SLOTS` (the slots the queue's entries can name).

    ``meta``: the states held, the table's log2 size. The last workspace given back is
    kept for the next search (one per layout, process-wide: dense of the same size, or
    sparse of at most :data:`SPARSE_KEEP_SLOTS`), so that repeated plans do not pay for
    fresh memory
    pages again; a search that finds it taken allocates its own. While a sparse store
    grows, the old table and the new one (twice its size) are both held."""

    _spare: dict[bool, _Workspace] = {}
    _lock = threading.Lock()

    def __init__(self, slots: int, sparse: bool, bad: Any = None) -> None:
        self.slots, self.sparse = slots, sparse
        #: The moves known to collide (parent state, state): emptied by each new search
        #: (a typed dict made once per workspace: making one costs a plan at m = 70 a
        #: third of its time)
        self.bad = bad if bad is not None else typed.Dict.empty(
            key_type=types.UniTuple(types.int64, 2), value_type=types.boolean)
        self.record = np.empty(slots, dtype=STATE_RECORD)
        _small_pages(self.record)
        self.flags = np.zeros(slots, dtype=np.uint8)
        self.keys = np.zeros(slots if sparse else 0, dtype=np.int64)
        self.meta = np.array([0, slots.bit_length() - 1], dtype=np.int64)
        self.parent = self.record["parent"]
        self.scratch = (self.record["g"], self.parent, self.record["clear"], self.flags,
                        self.keys, self.meta)

    @classmethod
    def take(cls, total: int, sparse: bool) -> _Workspace:
        slots = SPARSE_FIRST_SLOTS if sparse else total
        with cls._lock:
            spare = cls._spare.pop(sparse, None)
        if spare is None or spare.sparse != sparse or (not sparse and spare.slots != total):
            return cls(slots, sparse)
        spare.clear()
        return spare

    def clear(self) -> None:
        """Forget every state (the flags and keys zeroed: the records are read only where
        the flags say so)."""
        self.flags[:] = 0
        self.keys[:] = 0
        self.meta[0] = 0

    def state_of(self, slot: int) -> int:
        return int(self.keys[slot]) - 1 if self.sparse else slot

    def grown(self, heap: np.ndarray, size: int, status: np.ndarray) -> _Workspace:
        """A sparse store of twice the slots holding this one's states (their slots in the
        ``size`` entries of ``heap`` and in the search's ``status`` renamed); a
        :class:`NoPath` past
        :data:`SPARSE_MAX_SLOTS`."""
        if self.slots * 2 > SPARSE_MAX_SLOTS:
            raise NoPath(f"the search touched {int(self.meta[0])} states, the most its "
                         f"store holds ({SPARSE_LOAD:g} of {SPARSE_MAX_SLOTS} slots): gave "
                         f"up")
        out = _Workspace(self.slots * 2, True, self.bad)
        _rehash(self.scratch, out.scratch, heap, size, status)
        return out

    def to_dense(self, total: int, heap: np.ndarray, size: int, status: np.ndarray
                 ) -> _Workspace:
        """A dense store of ``total`` states holding this sparse one's states (as
        :meth:`grown`: the slots of the queue's ``size`` entries, of the entries kept at
        its far end and of ``status`` renamed, the moves known to collide copied); this
        one given back."""
        out = _Workspace.take(total, False)
        out.bad.clear()  # (a spare's holds its last search's)
        _rehash(self.scratch, out.scratch, heap, size, status)
        for key in self.bad.keys():
            out.bad[key] = True
        self.give_back()
        return out

    def give_back(self) -> None:
        if self.sparse and self.slots > SPARSE_KEEP_SLOTS:
            return  # not kept: its memory goes back
        with self._lock:
            _Workspace._spare[self.sparse] = self


def _grown(heap: np.ndarray, size: int, kept: int = 0) -> np.ndarray:
    """A queue of four times the rows holding ``heap``'s first ``size`` entries and the
    ``kept`` entries at its far end (there again)."""
    out = np.empty((heap.shape[0] * 4, heap.shape[1]))
    out[:size] = heap[:size]
    if kept:
        out[out.shape[0] - kept:] = heap[heap.shape[0] - kept:]
    return out


def _small_pages(array: np.ndarray) -> None:
    """Back ``array`` (not yet touched) with small memory pages where the system allows
    (Linux's ``madvise``; elsewhere, or where it refuses, nothing changes). A search
    touches a few per cent of the states, scattered over the record array: with 4 KiB
    pages only the pages around them are ever faulted in, where numpy's huge pages
    (2 MiB, asked for by numpy on every large array) fault in most of the array at
    the first search (measured: docs/decisions.md)."""
    advice = getattr(mmap, "MADV_NOHUGEPAGE", None)  # Linux's: no huge pages here
    if advice is None:
        return
    try:
        madvise = ctypes.CDLL(None).madvise
    except (OSError, AttributeError):
        return
    madvise.argtypes = [ctypes.c_void_p, ctypes.c_size_t, ctypes.c_int]
    page = mmap.PAGESIZE
    start = -(-array.ctypes.data // page) * page
    end = (array.ctypes.data + array.nbytes) // page * page
    if end > start:
        madvise(start, end - start, advice)


def _step_value(v: float) -> int | float | None:
    """A motor position for JSON: a whole number of steps as an int (as the plans of the
    other planners give them), ``None`` where no table has the stop (never NaN)."""
    if not np.isfinite(v):
        return None
    return int(v) if float(v).is_integer() else float(v)


def _sized(config: Sequence[int], n: int, what: str) -> Sequence[int]:
    if len(config) != n:
        raise ParameterError(f"{what} {list(config)}: expected {n} indices, one per section")
    return config


# ------------------------------------------------------------------ the compiled search
@njit(cache=True, nogil=True, inline="always")
def _compose_next(frames: np.ndarray, bases: np.ndarray, j: int, tips: np.ndarray,
                  rotations: np.ndarray, i: int) -> None:
    """``frames[j + 1]``, ``bases[j + 1]``: section j's tip frame, that section at stop
    ``i`` on its base frame ``frames[j]``, ``bases[j]`` (scalar loops: no array view or
    allocation in the search's inner loop)."""
    for r in range(3):
        f0, f1, f2 = frames[j, r, 0], frames[j, r, 1], frames[j, r, 2]
        bases[j + 1, r] = bases[j, r] + f0 * tips[i, 0] + f1 * tips[i, 1] + f2 * tips[i, 2]
        for c in range(3):
            frames[j + 1, r, c] = f0 * rotations[i, 0, c] + f1 * rotations[i, 1, c] + \
                f2 * rotations[i, 2, c]


@njit(cache=True, nogil=True, inline="always")
def _prefix(idx: np.ndarray, tips: np.ndarray, rotations: np.ndarray, frames: np.ndarray,
            bases: np.ndarray) -> None:
    """Each section's base frame in the world, in place: ``frames[k]``, ``bases[k]``
    for k = 0..S (``S``: the end tip's), composed base to tip."""
    for r in range(3):
        bases[0, r] = 0.0
        for c in range(3):
            frames[0, r, c] = 1.0 if r == c else 0.0
    for k in range(idx.shape[0]):
        _compose_next(frames, bases, k, tips, rotations, idx[k])


@njit(cache=True, nogil=True, inline="always")
def _moved_frames(idx: np.ndarray, k: int, tips: np.ndarray, rotations: np.ndarray,
                  frames: np.ndarray, bases: np.ndarray, out_frames: np.ndarray,
                  out_bases: np.ndarray) -> None:
    """:func:`_prefix` of ``idx`` into ``out_frames``, ``out_bases`` where only section
    ``k`` differs from the state whose prefix ``frames``, ``bases`` are: those below
    it copied, the rest composed."""
    for j in range(k + 1):
        for r in range(3):
            out_bases[j, r] = bases[j, r]
            for c in range(3):
                out_frames[j, r, c] = frames[j, r, c]
    for j in range(k, idx.shape[0]):
        _compose_next(out_frames, out_bases, j, tips, rotations, idx[j])


# not inlined (a call of its own at its three call sites): inlined, the search took 28 s
# to compile, 20 s so; plans as fast (docs/decisions.md, "A suite in minutes")
@njit(cache=True, nogil=True)
def _framed_clearance(idx: np.ndarray, samples: np.ndarray, radii: np.ndarray,
                      spheres: np.ndarray, boxes: np.ndarray, cylinders: np.ndarray,
                      body_radius: float, enough: float, low: np.ndarray, frames: np.ndarray,
                      bases: np.ndarray) -> float:
    """A state's clearance: the lowest section's (``low``, known per stop) and the upper
    sections' on the state's :func:`_prefix` frames, exact below ``enough`` (mm of
    distance: where it could stop a move's quick proof), else a lower bound at least
    that (:func:`~crplan.geometry.body.section_bound_distance`)."""
    best = np.inf
    for k in range(1, idx.shape[0]):
        d = section_bound_distance(frames, bases, k, samples, idx[k], radii, spheres, boxes,
                                   cylinders, enough)
        if d < best:
            best = d
    return min(low[idx[0]], best - body_radius)


@njit(cache=True, nogil=True, inline="always")
def _store_clearance(state: int, exact: float, clear: np.ndarray, flags: np.ndarray
                     ) -> float:
    """Keep a state's clearance (float32, rounded down: never more clearance than there
    is; ``flags`` bit 2: known); returns the kept value."""
    c = np.float32(exact)
    if c > exact:
        c = np.nextafter(c, np.float32(-np.inf))
    clear[state] = c
    flags[state] |= KNOWN
    return float(c)


@njit(cache=True, nogil=True, inline="always")
def _move_ok(idx: np.ndarray, section: int, target: int, c_from: float, c_to: float,
             bounds: np.ndarray, params: Any, poses: Any, scene: Any) -> bool:
    """Whether moving ``section`` of ``idx`` to ``target`` is free at every intermediate
    motor step, given its ends' clearances: at once where the per-step bound proves it
    (most moves), else :func:`crplan.geometry.body.move_free` (bisection)."""
    if c_from + c_to >= bounds[section] * params[3]:
        return True
    return move_free(idx, section, target, (c_from, c_to), bounds[section], params, poses,
                     scene)


@njit(cache=True, nogil=True, inline="always")
def _moved_section(s: int, ps: int, idx: np.ndarray, powers: np.ndarray, n_pts: int
                   ) -> int:
    """The one section whose stop differs between state ``s`` (decoded in ``idx``) and
    its neighbour ``ps``."""
    for k in range(idx.shape[0]):
        if ps // powers[k] % n_pts != idx[k]:
            return k
    return -1


@njit(cache=True, nogil=True, inline="always")
def _distance(a: np.ndarray, b: np.ndarray) -> float:
    d0, d1, d2 = a[0] - b[0], a[1] - b[1], a[2] - b[2]
    return math.sqrt(d0 * d0 + d1 * d1 + d2 * d2)


#: A heap entry's slot and its queued parent's share one float64 (exact below 2**53):
#: ``slot * 2**PAYLOAD_SHIFT + parent + 1``, with every slot below ``2**26``.
PAYLOAD_SHIFT = 27
#: The queue's first capacity in entries (32 bytes each): a search that fills it goes on
#: with four times as many (:func:`_grown`).
HEAP_ROWS = 1 << 20
#: The sparse store's first and largest sizes (slots) and the share of its slots used
#: before it doubles (:class:`_Workspace`).
SPARSE_FIRST_SLOTS, SPARSE_MAX_SLOTS, SPARSE_LOAD = 1 << 16, 1 << 26, 0.7
#: A sparse store larger than this is not kept for the next search (clearing it would cost
#: that search more than fresh pages, and it would stay resident).
SPARSE_KEEP_SLOTS = 1 << 20
assert DENSE_MAX_STATES <= SPARSE_MAX_SLOTS < 2 ** PAYLOAD_SHIFT
assert SPARSE_MAX_SLOTS * 2 ** PAYLOAD_SHIFT <= 2 ** 53
#: What :func:`_search` returns instead of an end slot when its queue or its store is
#: full (it stopped before popping: the caller grows it and calls again, the search going
#: on from ``status``); -1 is no path.
QUEUE_FULL, STORE_FULL = -2, -3
#: What :func:`_search` returns when its expansions reach ``status[STATUS_PAUSE]`` (the
#: anytime search looks at its clock, then lets it go on).
PAUSED = -4
#: ``status``: started, queue size, entry counter, expansions, best end, its F, the
#: start's slot, the expansions to pause at, the entries kept for the next search of a
#: reusing anytime schedule (at the queue's far end), and whether the search keeps them
#: (:func:`_next_search`).
STATUS_FIELDS, STATUS_START, STATUS_PAUSE, STATUS_KEPT, STATUS_REUSE = 10, 6, 7, 8, 9
_HASH = np.uint64(0x9E3779B97F4A7C15)  # 2**64 / the golden ratio (Fibonacci hashing)


@njit(cache=True, nogil=True, inline="always")
def _home(state: int, bits: int) -> int:
    """A state's first slot in a sparse table of ``2**bits`` slots."""
    return np.int64((np.uint64(state) * _HASH) >> np.uint64(64 - bits))


@njit(cache=True, nogil=True, inline="always")
def _probe(keys: np.ndarray, meta: np.ndarray, state: int, take: bool) -> int:
    """The slot of ``state`` (the state itself in the dense layout, ``keys`` empty);
    where the sparse table lacks it, the free slot its probe ends at, taken (flags zero:
    unknown) with ``take``, else -1."""
    if keys.shape[0] == 0:
        return state
    mask = np.int64(keys.shape[0] - 1)
    i = _home(state, meta[1])
    while True:
        k = keys[i]
        if k == state + 1:
            return i
        if k == 0:
            if not take:
                return -1
            keys[i] = state + 1
            meta[0] += 1
            return i
        i = (i + 1) & mask


@njit(cache=True, nogil=True, inline="always")
def _find(keys: np.ndarray, meta: np.ndarray, state: int) -> int:
    """The slot of ``state``, -1 where the sparse table does not hold it."""
    return _probe(keys, meta, state, False)


@njit(cache=True, nogil=True, inline="always")
def _slot(keys: np.ndarray, meta: np.ndarray, state: int) -> int:
    """The slot of ``state``, taken where the table lacks it."""
    return _probe(keys, meta, state, True)


@njit(cache=True, nogil=True, inline="always")
def _state_at(keys: np.ndarray, slot: int) -> int:
    return slot if keys.shape[0] == 0 else keys[slot] - 1


@njit(cache=True, nogil=True, inline="always")
def _entry_row(heap: np.ndarray, size: int, kept: int, i: int) -> int:
    """The row of entry ``i`` of a queue's ``size`` entries, then of the ``kept`` ones at
    its far end."""
    return i if i < size else heap.shape[0] - kept + (i - size)


@njit(cache=True, nogil=True)
def _rehash(old: Any, new: Any, heap: np.ndarray, size: int, status: np.ndarray) -> None:
    """Every state of the sparse store ``old`` into the larger ``new`` (records, flags,
    parents renamed to their new slots), and the slots of ``heap``'s first ``size``
    entries, of the entries kept at its far end (``status[STATUS_KEPT]``) and of
    ``status`` (the best end, the start) renamed."""
    g, parent, clear, flags, keys, meta = old
    g2, parent2, clear2, flags2, keys2, meta2 = new
    rename = np.full(keys.shape[0], -1, dtype=np.int64)
    for i in range(keys.shape[0]):
        if keys[i] != 0:
            j = _slot(keys2, meta2, keys[i] - 1)
            rename[i] = j
            g2[j], clear2[j], flags2[j] = g[i], clear[i], flags[i]
    for i in range(keys.shape[0]):
        if keys[i] != 0:
            p = parent[i]  # (uninitialised where no parent is known yet: kept in range)
            parent2[rename[i]] = rename[p] if 0 <= p < keys.shape[0] else -1
    low = (1 << PAYLOAD_SHIFT) - 1
    kept = int(status[STATUS_KEPT])
    for i in range(size + kept):
        r = _entry_row(heap, size, kept, i)
        pay = int(heap[r, 3])
        a, b = pay >> PAYLOAD_SHIFT, (pay & low) - 1
        heap[r, 3] = float(rename[a] * (1 << PAYLOAD_SHIFT) + (b if b < 0 else rename[b]) + 1)
    for f in (4, STATUS_START):
        if status[f] >= 0:
            status[f] = float(rename[int(status[f])])


@njit(cache=True, inline="always")
def _heap_before(heap: np.ndarray, i: int, f: float, t1: float, t2: float) -> bool:
    """Whether entry ``i`` comes before the key ``(f, t1, t2)``."""
    a = heap[i, 0]
    if a != f:
        return a < f
    b = heap[i, 1]
    if b != t1:
        return b < t1
    return heap[i, 2] < t2


@njit(cache=True, inline="always")
def _heap_push(heap: np.ndarray, size: int, f: float, t1: float, t2: float, state: int,
               parent: int) -> int:
    """Add an entry (key ``(f, t1, t2)``, payload the state and its queued parent) to a
    binary heap of rows ``(f, t1, t2, payload)``; returns the new size."""
    i = size
    while i > 0:
        p = (i - 1) >> 1
        if _heap_before(heap, p, f, t1, t2):
            break
        heap[i, 0], heap[i, 1], heap[i, 2], heap[i, 3] = (heap[p, 0], heap[p, 1],
                                                          heap[p, 2], heap[p, 3])
        i = p
    heap[i, 0], heap[i, 1], heap[i, 2] = f, t1, t2
    heap[i, 3] = float(state * (1 << PAYLOAD_SHIFT) + parent + 1)
    return size + 1


@njit(cache=True, inline="always")
def _heap_top(heap: np.ndarray, exact: bool) -> tuple[float, float, int, int]:
    """The smallest entry's ``(f, g, state, queued parent)``: ``g`` is ``-t1`` in the
    exact search's entries, ``-t2`` in the paper's (whose ties are first-in first-out)."""
    pay = int(heap[0, 3])
    g = -heap[0, 1] if exact else -heap[0, 2]
    return heap[0, 0], g, pay >> PAYLOAD_SHIFT, (pay & ((1 << PAYLOAD_SHIFT) - 1)) - 1


@njit(cache=True, inline="always")
def _heap_pop(heap: np.ndarray, size: int) -> int:
    """Remove the smallest entry; returns the new size."""
    size -= 1
    f, t1, t2, pay = heap[size, 0], heap[size, 1], heap[size, 2], heap[size, 3]
    i = 0
    while True:
        left = 2 * i + 1
        if left >= size:
            break
        best = left
        if left + 1 < size and _heap_before(heap, left + 1, heap[left, 0], heap[left, 1],
                                            heap[left, 2]):
            best = left + 1
        if not _heap_before(heap, best, f, t1, t2):
            break
        heap[i, 0], heap[i, 1], heap[i, 2], heap[i, 3] = (heap[best, 0], heap[best, 1],
                                                          heap[best, 2], heap[best, 3])
        i = best
    heap[i, 0], heap[i, 1], heap[i, 2], heap[i, 3] = f, t1, t2, pay
    return size


@njit(cache=True, inline="always")
def _estimate(idx: np.ndarray, tip: np.ndarray, target: np.ndarray, heuristic: Any
              ) -> float:
    """The search's heuristic at the state ``idx`` whose end tip is ``tip``: the larger of
    two bounds on the end tip's remaining travel (``scale`` x the straight line to
    ``target``; ``w_travel`` x the sum of each section's ``travel`` to its goal stop), plus
    each section's hop bound times its cheapest move (``hops``, ``cmin``)."""
    hops, cmin, scale, travel, w_travel = heuristic
    h = scale * _distance(tip, target)
    t = 0.0
    for j in range(idx.shape[0]):
        t += travel[j, idx[j]]
    t *= w_travel
    if t > h:
        h = t
    for j in range(idx.shape[0]):
        h += hops[j, idx[j]] * cmin[j]
    return h


@njit(cache=True, nogil=True)
def _requeue(s: int, idx: np.ndarray, space: Any, costs: Any, heuristic: Any,
             poses: Any, frames: Any, state: Any, bad: Any, heap: Any, size: int,
             counter: int) -> tuple[int, int]:
    """Queue the state in slot ``s`` (decoded in ``idx``, its :func:`_prefix` in
    ``frames[0:2]``) again from each neighbour whose cost is checked, but over a move
    known to collide (``bad``) or from a neighbour reached from ``s`` itself (which would
    close a loop of parents where a move costs nothing), where that improves ``g[s]``;
    returns the next entry counter."""
    n_sec, n_pts, indptr, nbr, eid = space
    edge_other, w_dist, w_acc, target, goal_state, exact, lazy, reopen = costs
    frames_s, bases_s, frames_u, bases_u = frames
    g, flags, parent, keys, meta = state
    sv = _state_at(keys, s)
    tip_s, tip_u = bases_s[n_sec], bases_u[n_sec]
    h = _estimate(idx, tip_s, target, heuristic)
    power = 1
    for k in range(n_sec):
        a = idx[k]
        for q in range(indptr[a], indptr[a + 1]):
            uv = sv + (nbr[q] - a) * power
            u = _find(keys, meta, uv)
            if u < 0 or not flags[u] & CHECKED or parent[u] == s or (uv, sv) in bad:
                continue
            idx[k] = nbr[q]
            _moved_frames(idx, k, poses[1], poses[2], frames_s, bases_s, frames_u, bases_u)
            idx[k] = a
            cand = g[u] + edge_other[k, eid[q]] + w_dist * _distance(tip_u, tip_s)
            if cand < g[s]:
                g[s] = cand
                size = _heap_push(heap, size, cand + h, -cand, counter, s, u)
                counter += 1
        power *= n_pts
    return size, counter


@njit(cache=True, nogil=True)
def _next_search(heap: np.ndarray, status: np.ndarray, scratch: Any, goal: int,
                 ratio: float, goal_h: float) -> None:
    """Make the store and queue of a finished search (ARA*'s reuse) the start of the next,
    whose heuristic is ``ratio`` times this one's: every queued entry not yet stale and
    every entry kept at the queue's far end (cheaper ways into expanded states) queued
    again, each key ``g + ratio * (key - g)``; the goal (slot ``goal``), where its cost is
    still the checked one, queued again at that cost plus ``goal_h`` (the next search's
    heuristic there: not 0 toward a goal point), its move re-checked when popped -- where a
    cheaper, unchecked way into it is queued, that entry stands for it; no state expanded.
    The next search then ends where the goal's key is the least, as a fresh one would."""
    g, parent, clear, flags, keys, meta = scratch
    size, kept, counter = int(status[1]), int(status[STATUS_KEPT]), int(status[2])
    rows = np.empty((size + kept + 1, 4))
    m = 0
    low = (1 << PAYLOAD_SHIFT) - 1
    for i in range(size + kept):
        r = _entry_row(heap, size, kept, i)
        gs, pay = -heap[r, 1], int(heap[r, 3])
        s, ps = pay >> PAYLOAD_SHIFT, (pay & low) - 1
        if ps >= 0 and (gs > g[s] or (gs == g[s] and flags[s] & CHECKED)):
            continue  # stale: a cheaper entry is queued, or this one was checked
        rows[m, 0] = gs + ratio * (heap[r, 0] - gs)
        rows[m, 1], rows[m, 2], rows[m, 3] = heap[r, 1], heap[r, 2], heap[r, 3]
        m += 1
    if flags[goal] & CHECKED:  # (else a cheaper unchecked entry for it is queued)
        rows[m, 0], rows[m, 1], rows[m, 2] = g[goal] + goal_h, -g[goal], counter
        rows[m, 3] = float(goal * (1 << PAYLOAD_SHIFT) + parent[goal] + 1)
        m += 1
        if parent[goal] >= 0:  # (the start, its own goal, has no move to check)
            flags[goal] &= ~CHECKED
    for i in range(flags.shape[0]):
        flags[i] &= ~CLOSED
    size = 0
    for r in range(m):
        pay = int(rows[r, 3])
        size = _heap_push(heap, size, rows[r, 0], rows[r, 1], rows[r, 2],
                          pay >> PAYLOAD_SHIFT, (pay & low) - 1)
    status[1], status[2], status[3], status[STATUS_KEPT] = size, counter + 1, 0.0, 0.0


@njit(cache=True, nogil=True)
def _search(space: Any, costs: Any, heuristic: Any, model: Any, scratch: Any,
            heap: np.ndarray, slack: int, start: int, limit: int, status: np.ndarray,
            bad: Any) -> tuple[int, int]:
    """A* over the product space; returns ``(end slot, expansions)``: the end slot is
    -1 where there is no path, :data:`QUEUE_FULL` where ``heap`` (rows of
    ``_heap_push``) has less than ``slack`` rows free, the most one iteration pushes,
    :data:`STORE_FULL` where the sparse store could not take ``slack`` more states, and
    :data:`PAUSED` at ``status[STATUS_PAUSE]`` expansions: the search stopped before its
    next pop, its counters in ``status``, and goes on from there when called again (the
    queue or the store grown; ``status[0]`` set).

    The states live in the store ``scratch`` (:class:`_Workspace`): each state has a
    slot (:func:`_slot`; its product index in the dense layout), the queue's entries
    and the parents name slots, the collision-known moves in ``bad`` name states.

    Lazy (``optimal``'s default): a neighbour is queued with its cost unchecked when it
    improves the state's best queued or checked cost (``g``), and an entry is
    collision-checked (its state, then its move) when popped, discarded if not free.
    Where a move collides though its ends are free (rare), the state's cost is forgotten
    and requeued from its checked neighbours (:func:`_requeue`): the entries not queued
    for it are recovered. Exact still: an invalid move is never used, and an entry's
    key is a lower bound of every path through it. Eager (the paper's A*, or
    ``lazy=False``): an improving neighbour is checked before it is queued. ``reopen``
    (the exact search at inflation 1): an expanded state is expanded again when its cost
    improves; the paper's A* and the inflated searches of the anytime schedule never do
    (weighted A* keeps its bound without, and is far faster so).

    Why this long: the loop keeps the state's decoded indices, its sections' frames and
    the model's arrays in locals across its neighbours (one decode and one composition
    per expansion); helpers that unpacked the model's tuples per call spent more time
    counting references than checking collisions (docs/decisions.md).
    """
    n_sec, n_pts, indptr, nbr, eid = space
    edge_other, w_dist, w_acc, target, goal_state, exact, lazy, reopen = costs
    poses, params, scene, low, bounds, radii, enough = model
    samples, tips, rotations = poses
    spheres, boxes, cylinders, body_radius = scene
    g, parent, clear, flags, keys, meta = scratch
    sparse = keys.shape[0] > 0
    room = int(keys.shape[0] * SPARSE_LOAD) - slack
    powers = np.empty(n_sec, dtype=np.int64)
    p = 1
    for k in range(n_sec):
        powers[k] = p
        p *= n_pts
    idx = np.empty(n_sec, dtype=np.int64)
    frames, bases = np.empty((n_sec + 1, 3, 3)), np.empty((n_sec + 1, 3))
    frames_t, bases_t = np.empty((n_sec + 1, 3, 3)), np.empty((n_sec + 1, 3))
    tip_s, tip_t = bases[n_sec], bases_t[n_sec]
    kept, reuse = int(status[STATUS_KEPT]), status[STATUS_REUSE] != 0.0 and lazy
    if status[0] == 0.0:  # a new search
        bad.clear()
        for k in range(n_sec):
            idx[k] = start // powers[k] % n_pts
        s0 = _slot(keys, meta, start)
        g[s0] = 0.0
        parent[s0] = -1  # read by _requeue: no state's child
        flags[s0] |= SEEN | CHECKED
        _prefix(idx, tips, rotations, frames, bases)
        _store_clearance(s0, _framed_clearance(idx, samples, radii, spheres, boxes,
                                               cylinders, body_radius, enough, low, frames,
                                               bases), clear, flags)
        best_end, best_f = -1, np.inf
        if goal_state < 0:
            best_end, best_f = s0, w_acc * _distance(tip_s, target)
        h0 = _estimate(idx, tip_s, target, heuristic)
        size = _heap_push(heap, 0, h0, -0.0, 0.0, s0, -1)
        counter, expansions = 1, 0
        status[0], status[STATUS_START] = 1.0, float(s0)
    else:  # going on after the queue or the store grew
        size, counter, expansions = int(status[1]), int(status[2]), int(status[3])
        best_end, best_f = int(status[4]), status[5]
    while size > 0:
        queue_full = size + slack >= heap.shape[0] - kept
        store_full = sparse and meta[0] > room
        if queue_full or store_full or expansions >= status[STATUS_PAUSE]:
            status[1], status[2], status[3] = float(size), float(counter), float(expansions)
            status[4], status[5] = float(best_end), best_f
            return (QUEUE_FULL if queue_full else STORE_FULL if store_full else PAUSED), \
                expansions
        f, gs, s, ps = _heap_top(heap, exact)
        size = _heap_pop(heap, size)
        if lazy and ps >= 0:
            if gs > g[s] or (gs == g[s] and flags[s] & CHECKED):
                continue  # a cheaper entry is queued, or this one was checked
        elif gs > g[s] or (flags[s] & CLOSED and not reopen):
            continue
        if goal_state < 0 and f >= best_f:
            break
        sv = _state_at(keys, s)
        for k in range(n_sec):
            idx[k] = sv // powers[k] % n_pts
        _prefix(idx, tips, rotations, frames, bases)
        if lazy and ps >= 0:  # check the state, then the move into it
            if flags[s] & KNOWN:
                cs = float(clear[s])
            else:
                cs = _store_clearance(s, _framed_clearance(
                    idx, samples, radii, spheres, boxes, cylinders, body_radius, enough,
                    low, frames, bases), clear, flags)
            if cs < 0.0:
                continue
            psv = _state_at(keys, ps)
            k = _moved_section(sv, psv, idx, powers, n_pts)
            b = idx[k]
            idx[k] = psv // powers[k] % n_pts
            free = _move_ok(idx, k, b, float(clear[ps]), cs, bounds, params, poses, scene)
            idx[k] = b
            if not free:  # rare: the move collides though both its ends are free
                bad[(psv, sv)] = True
                g[s] = np.inf
                flags[s] &= ~CHECKED
                size, counter = _requeue(s, idx, space, costs, heuristic, poses,
                                         (frames, bases, frames_t, bases_t),
                                         (g, flags, parent, keys, meta), bad, heap, size,
                                         counter)
                continue
            g[s] = gs
            parent[s] = ps
            flags[s] |= SEEN | CHECKED
            if goal_state < 0:
                fe = gs + w_acc * _distance(tip_s, target)
                if fe < best_f:
                    best_end, best_f = s, fe
        if sv == goal_state:  # (the queue kept for a reusing next search)
            status[1], status[2], status[3] = float(size), float(counter), float(expansions)
            return s, expansions
        flags[s] |= CLOSED
        expansions += 1
        if expansions > limit:
            break
        cs = float(clear[s])
        if size > 0:  # the next state to expand, and this one's neighbours
            nxt = int(heap[0, 3]) >> PAYLOAD_SHIFT
            prefetch(g, nxt)  # type: ignore[call-arg]
            prefetch(flags, nxt)  # type: ignore[call-arg]
        if not sparse:
            for k in range(n_sec):
                a = idx[k]
                for q in range(indptr[a], indptr[a + 1]):
                    prefetch(g, sv + (nbr[q] - a) * powers[k])  # type: ignore[call-arg]
                    prefetch(flags, sv + (nbr[q] - a) * powers[k])  # type: ignore[call-arg]
        for k in range(n_sec):
            a = idx[k]
            for q in range(indptr[a], indptr[a + 1]):
                b = nbr[q]
                tv = sv + (b - a) * powers[k]
                t = _slot(keys, meta, tv)
                if flags[t] & CLOSED and not reopen:
                    if reuse and g[t] > gs + edge_other[k, eid[q]]:
                        # ARA*: a cheaper way into an expanded state, kept at the queue's
                        # far end for the next (less inflated) search
                        idx[k] = b
                        _moved_frames(idx, k, tips, rotations, frames, bases, frames_t,
                                      bases_t)
                        ng = gs + edge_other[k, eid[q]] + w_dist * _distance(tip_t, tip_s)
                        if ng < g[t]:
                            kept += 1
                            r = heap.shape[0] - kept
                            heap[r, 0] = ng + _estimate(idx, tip_t, target, heuristic)
                            heap[r, 1], heap[r, 2] = -ng, counter
                            heap[r, 3] = float(t * (1 << PAYLOAD_SHIFT) + s + 1)
                            counter += 1
                            status[STATUS_KEPT] = kept
                        idx[k] = a
                    continue
                if lazy and flags[t] & KNOWN and clear[t] < 0.0:
                    continue  # known to collide: never worth queueing
                base = gs + edge_other[k, eid[q]]
                if flags[t] & SEEN and g[t] <= base:
                    continue  # no better even if the end tip did not move: skip its frames
                idx[k] = b
                _moved_frames(idx, k, tips, rotations, frames, bases, frames_t, bases_t)
                ng = base + w_dist * _distance(tip_t, tip_s)
                if not flags[t] & SEEN or ng < g[t]:
                    free = True
                    if lazy:  # the best queued cost: a costlier entry is not queued
                        g[t] = ng
                        flags[t] = (flags[t] | SEEN) & ~CHECKED
                    else:  # collision checks only where the move would improve
                        if flags[t] & KNOWN:
                            ct = float(clear[t])
                        else:
                            ct = _store_clearance(t, _framed_clearance(
                                idx, samples, radii, spheres, boxes, cylinders, body_radius,
                                enough, low, frames_t, bases_t), clear, flags)
                        free = ct >= 0.0
                        if free:
                            idx[k] = a
                            free = _move_ok(idx, k, b, cs, ct, bounds, params, poses, scene)
                            idx[k] = b
                    if free:
                        if not lazy:
                            g[t] = ng
                            parent[t] = s
                            flags[t] = (flags[t] & KNOWN) | SEEN
                        h = _estimate(idx, tip_t, target, heuristic)
                        # ties: the deeper state first for the exact search (fewer
                        # expansions on the grid's plateaus of equal F), first-in
                        # first-out for the paper's
                        if exact:
                            size = _heap_push(heap, size, ng + h, -ng, counter, t,
                                              s if lazy else -1)
                        else:
                            size = _heap_push(heap, size, ng + h, counter, -ng, t, -1)
                        counter += 1
                        if goal_state < 0 and not lazy:
                            fe = ng + w_acc * _distance(tip_t, target)
                            if fe < best_f:
                                best_end, best_f = t, fe
                idx[k] = a
    if goal_state < 0 and expansions <= limit:
        return best_end, expansions
    return -1, expansions


__all__ = ["DEFAULT_MAX_EXPANSIONS", "DENSE_MAX_STATES", "STORES", "WHOLE_BODY_PLANNERS",
           "SearchOptions", "WholeBodyResult", "check_criteria", "check_product_size",
           "evaluate_path", "plan_whole_body"]
