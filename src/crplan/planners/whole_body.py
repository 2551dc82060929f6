"""Whole-body planning among obstacles: one search in the robot's configuration space.

A state is every section's stop (one workspace index per section, motors in series as
the prototype); a move turns one motor of one section by ``m`` steps -- one edge of that
section's workspace. A lower section's pose moves every upper section's body, so the
sections cannot be planned apart: the search runs over the product of the sections'
workspaces, **implicitly** (neighbours generated on the fly from each section's CSR
adjacency; states and moves collision-checked lazily, when popped from the queue,
through :mod:`crplan.geometry.body`; the lower section's clearance computed once for all
its stops). Dense per-state arrays (g, parent, clearance, closed: 17 bytes a state) are
allocated over the product index up to :data:`MAX_STATES` (two sections of 71 x 71 motor
positions, ``m = 10`` on the arc model); larger products are refused.

The criteria are the paper's four over the robot:

- ``distance``: the robot's end tip's travel (world frame, mm), which depends on every
  section's pose;
- ``motor``, ``mechanical`` (and any other criterion with edge costs and no terminal
  cost): each move's cost is the moved section's edge cost under that section's wear
  (the criteria's own ``edge_costs``);
- ``accuracy``: the end tip's distance to the goal point (a goal configuration's tip, or
  ``goal_point``: then every free state may end the path, F = path cost + accuracy
  weight x end distance, and the search stays exact).

Planners: ``optimal`` is A* with an admissible, consistent heuristic (the distance
weight times the straight-line tip distance to the goal tip, plus each section's hop
bound times its cheapest move; toward a goal point ``min(w_dist, w_acc)`` times the tip's
distance to it), reopening states whose cost improves: the exact optimum on the grid.
``astar`` is the paper's A*-AHP over this space: a closed list, priority ``g + w_acc x
|tip - goal point|`` (its inadmissible heuristic), first-in first-out ties; toward a goal
point it plans to the nearest free configuration of the ``candidates`` nearest ones. A GA
is not offered here (docs/decisions.md says why).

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

import heapq
import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numba import njit, typed, types

from crplan.decision.criteria import SectionWear, make_criteria
from crplan.errors import NoPath, ParameterError
from crplan.geometry.body import Body, move_clearance, move_free, section_bound_distance

#: Most product states planned on (dense arrays of 17 bytes a state: about 430 MB).
MAX_STATES = 26_000_000
#: Planners of the configuration space.
WHOLE_BODY_PLANNERS = ("optimal", "astar")
#: Bits of a state's flags in the search: closed, clearance known, cost known (``g``,
#: ``parent`` and the clearance are allocated uninitialised: only the flags are zeroed,
#: which costs no page of memory until a state is reached), cost checked (the lazy
#: search: ``g`` is the best queued cost until its move is checked).
CLOSED, KNOWN, SEEN, CHECKED = np.uint8(1), np.uint8(2), np.uint8(4), np.uint8(8)
#: Default cap on expansions (every state of the largest product space, once).
DEFAULT_MAX_EXPANSIONS = MAX_STATES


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

    @property
    def collision_free(self) -> bool:
        return self.clearance_mm >= 0

    def as_dict(self) -> dict[str, Any]:
        return {
            "planner": self.planner, "whole_body": True,
            "states": [list(s) for s in self.states], "motor_steps": self.motor_steps,
            "fitness": self.fitness, "criteria": self.criteria, "weights": self.weights,
            "collision_free": self.collision_free, "clearance_mm": self.clearance_mm,
            "step_clearance_mm": self.step_clearance_mm, "expansions": self.expansions,
            "seconds": self.seconds, "goal": None if self.goal is None else list(self.goal),
            "goal_point": self.goal_point, "end_tip_mm": self.tips[-1] if self.tips else None,
            "params": self.params,
        }


def check_product_size(n_points: int, n_sections: int) -> int:
    """The number of product states of ``n_sections`` sections of ``n_points`` stops, or
    a :class:`ParameterError` above :data:`MAX_STATES` (checked before a body is built)."""
    n = n_points ** n_sections
    if n > MAX_STATES:
        raise ParameterError(
            f"{n_sections} sections of {n_points} points: {n} configurations; "
            f"whole-body planning accepts at most {MAX_STATES} (e.g. 2 sections at "
            f"steps_per_move >= 10 on --env cc)")
    return n


def plan_whole_body(body: Body, planner: str, start: Sequence[int],
                    goal: Sequence[int] | None = None,
                    goal_point: Sequence[float] | None = None,
                    weights: Sequence[float] | None = None,
                    criteria: Sequence[str] = ("distance", "motor", "mechanical", "accuracy"),
                    wear: Sequence[SectionWear] | None = None,
                    candidates: int = 5,
                    max_expansions: int = DEFAULT_MAX_EXPANSIONS,
                    lazy: bool = True) -> WholeBodyResult:
    """Plan ``body`` from ``start`` (one stop per section) to ``goal`` (a configuration)
    or toward ``goal_point`` (x, y, z mm) with ``planner`` (``optimal`` or ``astar``).

    Raises :class:`ParameterError` for bad input (a colliding start or goal included)
    and :class:`NoPath` when no collision-free path exists (or none was found within
    ``max_expansions`` expansions). ``lazy`` (``optimal`` only): collision-check a state
    and the move into it when its queue entry is popped, not when it is generated (same
    optimum, far fewer checks); ``False``: check every improving neighbour at once.
    """
    if not isinstance(max_expansions, int) or max_expansions < 1:
        raise ParameterError(f"max_expansions {max_expansions!r}: expected a whole number "
                             f">= 1")
    if planner not in WHOLE_BODY_PLANNERS:
        raise ParameterError(f"planner {planner!r} with a scene: expected one of "
                             f"{', '.join(WHOLE_BODY_PLANNERS)}")
    check_product_size(body.env.n_points, body.n_sections)
    problem = _Problem.make(body, criteria, weights, wear)
    start_idx = problem.check_free(start, "start")
    if (goal is None) == (goal_point is None):
        raise ParameterError("give exactly one of a goal configuration or a goal point")
    target_point = None if goal_point is None else _point(goal_point)
    goal_idx = None if goal is None else problem.check_free(goal, "goal")
    if planner == "astar" and goal_idx is None and target_point is not None:
        goal_idx = problem.nearest_free(target_point, candidates)
    t0 = time.perf_counter()
    end, expansions, parent = problem.search(start_idx, goal_idx, target_point,
                                             planner == "optimal", max_expansions,
                                             bool(lazy))
    seconds = time.perf_counter() - t0
    states = problem.path(parent, problem.encode(start_idx), end)
    point = target_point if target_point is not None else problem.tip(states[-1])
    return problem.result(planner, states, point, expansions, seconds,
                          goal_idx if goal is not None else None, goal_point)


def evaluate_path(body: Body, states: Sequence[Sequence[int]],
                  goal_point: Sequence[float] | None = None,
                  weights: Sequence[float] | None = None,
                  criteria: Sequence[str] = ("distance", "motor", "mechanical", "accuracy"),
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
    edge_other: np.ndarray  # (S, E): weighted edge costs of all but distance

    @classmethod
    def make(cls, body: Body, criteria: Sequence[str], weights: Sequence[float] | None,
             wear: Sequence[SectionWear] | None) -> _Problem:
        crit = make_criteria(tuple(criteria))
        names = [c.name for c in crit]
        w = np.ones(len(names)) if weights is None else np.asarray(weights, dtype=float)
        if w.shape != (len(names),) or not np.all(np.isfinite(w)) or np.any(w < 0):
            raise ParameterError(f"weights {np.ravel(w).tolist()}: expected {len(names)} "
                                 f"finite numbers >= 0 for {', '.join(names)}")
        env, s = body.env, body.n_sections
        if wear is not None and len(wear) != s:
            raise ParameterError(f"wear of {len(wear)} sections: expected {s}")
        raw = np.zeros((s, len(names), env.n_edges))
        for k in range(s):
            sw = SectionWear.none(env) if wear is None else wear[k]
            for c, cr in enumerate(crit):
                if cr.name in ("distance", "accuracy"):
                    continue
                if cr.terminal_costs(env, env.points[0], np.array([0])) is not None:
                    raise ParameterError(f"criterion {cr.name!r} has a terminal cost of a "
                                         f"section's point: not defined for the whole "
                                         f"body (accepted: edge-cost criteria, distance, "
                                         f"accuracy)")
                costs = cr.edge_costs(env, sw)
                if costs is not None:
                    raw[k, c] = costs
        other = np.einsum("c,sce->se", np.where(
            [n in ("distance", "accuracy") for n in names], 0.0, w), raw)
        return cls(body, names, w, raw, np.ascontiguousarray(other))

    def weight(self, name: str) -> float:
        return float(self.weights[self.names.index(name)]) if name in self.names else 0.0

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

    def nearest_free(self, point: np.ndarray, candidates: int) -> np.ndarray:
        """The configuration nearest ``point`` among the ``candidates`` nearest ones that
        is free (the paper's alternative goal points)."""
        from crplan.geometry.global_environment import GlobalEnvironment

        genv = GlobalEnvironment.uniform(self.body.env, self.body.n_sections, "rotate")
        for idx, _, _ in genv.nearest(point, candidates):
            if self.body.clearance_of_indices(idx) >= 0:
                return np.asarray(idx)
        raise NoPath(f"none of the {candidates} configurations nearest the goal point "
                     f"{point.tolist()} is collision-free: raise --candidates or use "
                     f"--planner optimal")

    # ---------------------------------------------------------- search
    def search(self, start: np.ndarray, goal: np.ndarray | None, point: np.ndarray | None,
               exact: bool, limit: int, lazy: bool = True) -> tuple[int, int, np.ndarray]:
        body, env = self.body, self.body.env
        s, n = body.n_sections, env.n_points
        indptr, nbr, eid = env.adjacency
        space = (s, n, indptr.astype(np.int64), nbr.astype(np.int64), eid.astype(np.int64))
        w_dist, w_acc = self.weight("distance"), self.weight("accuracy")
        target: np.ndarray
        if goal is not None:
            goal_state = self.encode(goal)
            target = self.tip(goal) if point is None else point
            hops = np.stack([env.hop_bound().hops(int(goal[k])).astype(float)
                             for k in range(s)])
            cmin = self.edge_other.min(axis=1) if env.n_edges else np.zeros(s)
            scale = w_dist
        else:
            assert point is not None  # a goal or a goal point (checked by the caller)
            goal_state, target = -1, point
            hops, cmin = np.zeros((s, n)), np.zeros(s)
            scale = min(w_dist, w_acc)
        if not exact:  # the paper's priority: F of the path so far, accuracy included
            hops, cmin, scale = np.zeros((s, n)), np.zeros(s), w_acc
        costs = (self.edge_other, w_dist, w_acc, np.asarray(target, dtype=float),
                 goal_state, exact, lazy and exact)
        heuristic = (hops, cmin.astype(float), float(scale))
        low = body.lowest_clearance
        bounds = np.array([body.step_bound(k) for k in range(s)])
        # a state's clearance above half the largest move's bound proves each of its
        # moves free at once (with the other end's): no need to know it exactly
        enough = float(bounds.max()) * env.section.steps_per_move / 2 + body.scene.body_radius
        model = (body.poses, body.kernel_params, body.kernel_scene, low, bounds,
                 body.chunk_radii, enough)
        total = n ** s
        parent = np.empty(total, dtype=np.int32 if total < 2 ** 31 else np.int64)
        scratch = (np.empty(total), parent, np.empty(total, dtype=np.float32),
                   np.zeros(total, dtype=np.uint8))
        end, expansions = _search(space, costs, heuristic, model, scratch,
                                  self.encode(start), limit)
        if end < 0 and expansions > limit:
            raise NoPath(f"no path found from {start.tolist()} within max_expansions "
                         f"{limit} (gave up)")
        if end < 0:
            raise NoPath(f"no collision-free path from {start.tolist()} to "
                         f"{'the goal point' if goal is None else goal.tolist()} "
                         f"({expansions} states expanded)")
        return int(end), int(expansions), parent

    def path(self, parent: np.ndarray, start: int, end: int) -> list[tuple[int, ...]]:
        """The states from ``start`` to ``end`` along ``parent``; a chain longer than the
        state space (a loop of parents: a bug) raises instead of running forever."""
        out = [end]
        while out[-1] != start:
            if len(out) > parent.size:
                raise RuntimeError(f"whole-body search: the parents of state {end} loop "
                                   f"without reaching the start {start} (a bug: report it)")
            out.append(int(parent[out[-1]]))
        return [self.decode(x) for x in reversed(out)]

    # ---------------------------------------------------------- result
    def result(self, planner: str, states: list[tuple[int, ...]], point: np.ndarray,
               expansions: int, seconds: float, goal: np.ndarray | None,
               goal_point: Sequence[float] | None) -> WholeBodyResult:
        body, env = self.body, self.body.env
        tips = np.array([self.tip(st) for st in states])
        raw = {n: 0.0 for n in self.names}
        clear = [body.clearance_of_indices(list(states[0]))]
        for a, b in zip(states[:-1], states[1:]):
            k = next(i for i in range(len(a)) if a[i] != b[i])
            e = int(env.edge_ids([a[k]], [b[k]])[0])
            for c, name in enumerate(self.names):
                raw[name] += float(self.edge_raw[k, c, e])
            clear.append(float(move_clearance(np.asarray(a, dtype=np.int64), k, b[k],
                                              body.kernel_params, body.poses,
                                              body.kernel_scene)))
        if "distance" in raw:
            raw["distance"] = float(np.linalg.norm(np.diff(tips, axis=0), axis=1).sum())
        if "accuracy" in raw:
            raw["accuracy"] = float(np.linalg.norm(tips[-1] - point))
        fitness = float(sum(self.weight(n) * v for n, v in raw.items()))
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


@njit(cache=True, nogil=True, inline="always")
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


@njit(cache=True, nogil=True)
def _requeue(s: int, idx: np.ndarray, space: Any, costs: Any, heuristic: Any, poses: Any,
             frames: Any, state: Any, bad: Any, heap: Any, counter: int) -> int:
    """Queue state ``s`` (decoded in ``idx``, its :func:`_prefix` in ``frames[0:2]``)
    again from each neighbour whose cost is checked, but over a move known to collide
    (``bad``) or from a neighbour reached from ``s`` itself (which would close a loop of
    parents where a move costs nothing), where that improves ``g[s]``; returns the next
    entry counter."""
    n_sec, n_pts, indptr, nbr, eid = space
    edge_other, w_dist, w_acc, target, goal_state, exact, lazy = costs
    hops, cmin, scale = heuristic
    frames_s, bases_s, frames_u, bases_u = frames
    g, flags, parent = state
    tip_s, tip_u = bases_s[n_sec], bases_u[n_sec]
    h = scale * _distance(tip_s, target)
    for j in range(n_sec):
        h += hops[j, idx[j]] * cmin[j]
    power, total = 1, n_pts ** n_sec
    for k in range(n_sec):
        a = idx[k]
        for q in range(indptr[a], indptr[a + 1]):
            u = s + (nbr[q] - a) * power
            if not flags[u] & CHECKED or parent[u] == s or (u * total + s) in bad:
                continue
            idx[k] = nbr[q]
            _moved_frames(idx, k, poses[1], poses[2], frames_s, bases_s, frames_u, bases_u)
            idx[k] = a
            cand = g[u] + edge_other[k, eid[q]] + w_dist * _distance(tip_u, tip_s)
            if cand < g[s]:
                g[s] = cand
                heapq.heappush(heap, (cand + h, -cand, counter, s, cand, u))
                counter += 1
        power *= n_pts
    return counter


@njit(cache=True, nogil=True)
def _search(space: Any, costs: Any, heuristic: Any, model: Any, scratch: Any, start: int,
            limit: int) -> tuple[int, int]:
    """A* over the product space; returns ``(end state or -1, expansions)``.

    Lazy (``optimal``'s default): a neighbour is queued with its cost unchecked when it
    improves the state's best queued or checked cost (``g``), and an entry is
    collision-checked (its state, then its move) when popped, discarded if not free.
    Where a move collides though its ends are free (rare), the state's cost is forgotten
    and requeued from its checked neighbours (:func:`_requeue`): the entries not queued
    for it are recovered. Exact still: an invalid move is never used, and an entry's
    key is a lower bound of every path through it. Eager (the paper's A*, or
    ``lazy=False``): an improving neighbour is checked before it is queued.

    Why this long: the loop keeps the state's decoded indices, its sections' frames and
    the model's arrays in locals across its neighbours (one decode and one composition
    per expansion); helpers that unpacked the model's tuples per call spent more time
    counting references than checking collisions (docs/decisions.md).
    """
    n_sec, n_pts, indptr, nbr, eid = space
    edge_other, w_dist, w_acc, target, goal_state, exact, lazy = costs
    hops, cmin, scale = heuristic
    poses, params, scene, low, bounds, radii, enough = model
    samples, tips, rotations = poses
    spheres, boxes, cylinders, body_radius = scene
    g, parent, clear, flags = scratch
    powers = np.empty(n_sec, dtype=np.int64)
    p = 1
    for k in range(n_sec):
        powers[k] = p
        p *= n_pts
    idx = np.empty(n_sec, dtype=np.int64)
    for k in range(n_sec):
        idx[k] = start // powers[k] % n_pts
    frames, bases = np.empty((n_sec + 1, 3, 3)), np.empty((n_sec + 1, 3))
    frames_t, bases_t = np.empty((n_sec + 1, 3, 3)), np.empty((n_sec + 1, 3))
    tip_s, tip_t = bases[n_sec], bases_t[n_sec]
    g[start] = 0.0
    parent[start] = -1  # read by _requeue: no state's child
    flags[start] |= SEEN | CHECKED
    _prefix(idx, tips, rotations, frames, bases)
    _store_clearance(start, _framed_clearance(idx, samples, radii, spheres, boxes, cylinders,
                                              body_radius, enough, low, frames, bases),
                     clear, flags)
    best_end, best_f = -1, np.inf
    if goal_state < 0:
        best_end, best_f = start, w_acc * _distance(tip_s, target)
    h0 = scale * _distance(tip_s, target)
    for k in range(n_sec):
        h0 += hops[k, idx[k]] * cmin[k]
    heap = [(h0, -0.0, 0, start, 0.0, -1)]
    counter = 1
    total = powers[n_sec - 1] * n_pts
    bad = typed.Dict.empty(key_type=types.int64, value_type=types.boolean)
    expansions = 0
    while len(heap) > 0:
        f, _, _, s, gs, ps = heapq.heappop(heap)
        if lazy and ps >= 0:
            if gs > g[s] or (gs == g[s] and flags[s] & CHECKED):
                continue  # a cheaper entry is queued, or this one was checked
        elif gs > g[s] or (flags[s] & CLOSED and not exact):
            continue
        if goal_state < 0 and f >= best_f:
            break
        for k in range(n_sec):
            idx[k] = s // powers[k] % n_pts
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
            k = _moved_section(s, ps, idx, powers, n_pts)
            b = idx[k]
            idx[k] = ps // powers[k] % n_pts
            free = _move_ok(idx, k, b, float(clear[ps]), cs, bounds, params, poses, scene)
            idx[k] = b
            if not free:  # rare: the move collides though both its ends are free
                bad[ps * total + s] = True
                g[s] = np.inf
                flags[s] &= ~CHECKED
                counter = _requeue(s, idx, space, costs, heuristic, poses,
                                   (frames, bases, frames_t, bases_t), (g, flags, parent),
                                   bad, heap, counter)
                continue
            g[s] = gs
            parent[s] = ps
            flags[s] |= SEEN | CHECKED
            if goal_state < 0:
                fe = gs + w_acc * _distance(tip_s, target)
                if fe < best_f:
                    best_end, best_f = s, fe
        if s == goal_state:
            return s, expansions
        flags[s] |= CLOSED
        expansions += 1
        if expansions > limit:
            break
        cs = float(clear[s])
        for k in range(n_sec):
            a = idx[k]
            for q in range(indptr[a], indptr[a + 1]):
                b = nbr[q]
                t = s + (b - a) * powers[k]
                if flags[t] & CLOSED and not exact:
                    continue
                if lazy and flags[t] & KNOWN and clear[t] < 0.0:
                    continue  # known to collide: never worth queueing
                idx[k] = b
                _moved_frames(idx, k, tips, rotations, frames, bases, frames_t, bases_t)
                ng = gs + edge_other[k, eid[q]] + w_dist * _distance(tip_t, tip_s)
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
                        h = scale * _distance(tip_t, target)
                        for j in range(n_sec):
                            h += hops[j, idx[j]] * cmin[j]
                        # ties: the deeper state first for the exact search (fewer
                        # expansions on the grid's plateaus of equal F), first-in
                        # first-out for the paper's
                        heapq.heappush(heap, (ng + h, -ng if exact else 0.0, counter, t, ng,
                                              s if lazy else -1))
                        counter += 1
                        if goal_state < 0 and not lazy:
                            fe = ng + w_acc * _distance(tip_t, target)
                            if fe < best_f:
                                best_end, best_f = t, fe
                idx[k] = a
    if goal_state < 0 and expansions <= limit:
        return best_end, expansions
    return -1, expansions


__all__ = ["DEFAULT_MAX_EXPANSIONS", "MAX_STATES", "WHOLE_BODY_PLANNERS", "WholeBodyResult",
           "check_product_size", "evaluate_path", "plan_whole_body"]
