"""Where plans are made and recorded: a robot of a wear store, or a bare environment.

A :class:`Session` is what ``crplan plan`` and the web app plan in: a robot (its
environment, pose and wear from the store) or an environment built from parameters (no
wear; the start defaults to straight up). A :class:`Fleet` is a wear store file with
its robots, each opened once (the web server keeps them). Inputs are normalised here,
once: planner names and parameters, criteria names, weights, workspace kinds.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

from crplan.app.catalog import parse_criteria
from crplan.app.validate import (
    MAX_CANDIDATES,
    check_count,
    check_nearest,
    check_planner_memory,
    check_planner_params,
    check_point,
    check_robot_name,
    check_seed,
)
from crplan.app.weights import check_weights, resolve_weights
from crplan.decision.names import DEFAULT_CRITERIA
from crplan.errors import CrplanError, ParameterError
from crplan.geometry.section import SectionParameters

if TYPE_CHECKING:
    import numpy as np

    from crplan.geometry.environments import Environment
    from crplan.geometry.global_environment import GlobalEnvironment
    from crplan.planners.base import PlanResult
    from crplan.planners.whole_body import WholeBodyResult
    from crplan.robot import Robot
    from crplan.wear.store import RobotRecord


#: Sections a robot may have (the global environment holds one local one per section).
MAX_SECTIONS = 16
#: Moves across a motor's range (motor range / steps per move): 700 is the paper's motors
#: at one step per move, Environment 1's 977,205 points; finer would not fit in memory.
MAX_MOVES_PER_RANGE = 700
#: Section length bound (mm): keeps every coordinate far inside the point bound.
MAX_RADIUS_MM = 1e5


@dataclass(frozen=True)
class EnvironmentSpec:
    """A robot's environments by parameters: workspace kind (as registered, or text such
    as ``"1"``), number of sections, how they stack, and the section model.

    Examples
    --------
    >>> EnvironmentSpec("2", sections=2).build().sections[0].n_points
    61
    """

    kind: int | str = 1
    sections: int = 1
    #: ``None``: the workspace's (translation for the paper's, tip frames for ``cc``)
    composition: str | None = None
    section: SectionParameters = field(default_factory=SectionParameters)

    def check(self) -> None:
        """Refuse sizes that would not fit (checked when built)."""
        check_count("sections", self.sections, 1, MAX_SECTIONS)
        if self.composition not in (None, "translate", "rotate"):
            raise ParameterError(f"composition {self.composition!r}: expected translate or "
                                 f"rotate")
        if self.composition is not None:
            from crplan.geometry.environments import parse_kind, workspace_type

            fixed = workspace_type(parse_kind(self.kind)).composition
            if fixed is not None and fixed != self.composition:
                raise ParameterError(
                    f"composition {self.composition!r}: {self.kind} composes its sections "
                    f"by their tip frames (SPEC §10); --composition is for the paper's "
                    f"environments (1, 2)")
        moves = self.section.motor_range // self.section.steps_per_move
        if moves > MAX_MOVES_PER_RANGE:
            raise ParameterError(
                f"motor range {self.section.motor_range} / steps per move "
                f"{self.section.steps_per_move} = {moves} moves: expected at most "
                f"{MAX_MOVES_PER_RANGE} (the paper's motors at one step per move; about a "
                f"million points)")
        if not self.section.radius <= MAX_RADIUS_MM:
            raise ParameterError(f"radius {self.section.radius!r} mm: expected at most "
                                 f"{MAX_RADIUS_MM:g}")

    def local(self) -> Environment:
        """One section's environment (from the on-disk cache when it is large)."""
        from crplan.geometry.cache import load_environment
        from crplan.geometry.environments import parse_kind

        self.check()
        return load_environment(parse_kind(self.kind), self.section)

    def build(self, motor_states: bool = False) -> GlobalEnvironment:
        """The global environment: every section in the same local environment; with
        ``motor_states``, on the workspace's motor-state graph, as a robot is planned
        (:meth:`crplan.robot.Robot.section_graph`: Environment 1's equator points split
        by the motor that moved first, every step one motor)."""
        from crplan.geometry.global_environment import GlobalEnvironment

        self.check()
        local = self.local()
        if motor_states:
            from crplan.geometry.motor_states import motor_state_environment

            local = motor_state_environment(local)
        return GlobalEnvironment.uniform(local, self.sections, self.composition)


@dataclass(frozen=True)
class PlanQuery:
    """One plan, in plain values: a planner by registry name with its parameters, a goal
    (index coordinates) or a goal point (x, y, z in mm), an optional start, one weight
    per criterion (``None``: every weight 1), a seed, and the criteria by name."""

    planner: str = "astar"
    params: Mapping[str, Any] = field(default_factory=dict)
    goal: Sequence[int] | None = None
    goal_point: Sequence[float] | None = None
    start: Sequence[int] | None = None
    weights: Sequence[float] | None = None
    seed: int | None = 1
    candidates: int = 5
    criteria: Sequence[str] = DEFAULT_CRITERIA
    #: A coupled robot's whole-body search gives up after this many expansions (``None``:
    #: the planner's default; the web app's requests: its own cap).
    whole_body_expansions: int | None = None


class Session:
    """Plans in one place, a robot of a wear store or a bare environment.

    Examples
    --------
    >>> with Session.open(environment=EnvironmentSpec(1, sections=2)) as s:
    ...     r = s.plan(PlanQuery("optimal", start=(50, 47), goal=(3, 14)))
    >>> r.reached, [sec.path[-1] for sec in r.sections]
    (True, [3, 14])
    """

    def __init__(self, environment: GlobalEnvironment, robot: Robot | None = None) -> None:
        self.environment = environment
        self.robot = robot
        self._warm: set[tuple[str, str]] = set()

    @classmethod
    def of_robot(cls, db: str | Path, name: str, readonly: bool = False) -> Session:
        """The robot ``name`` of wear store ``db`` (its store stays open until closed;
        ``readonly``: opened read-only, for sessions that plan but never execute)."""
        from crplan.robot import Robot
        from crplan.wear.store import WearStore

        store = WearStore.open(db, readonly=readonly)
        try:
            robot = Robot(store, name)
        except CrplanError:
            store.close()
            raise
        return cls(robot.environment, robot)

    @classmethod
    def open(cls, db: str | Path | None = None, robot: str | None = None,
             environment: EnvironmentSpec | None = None, readonly: bool = False) -> Session:
        """A robot's session if ``db`` and ``robot`` are given, else one on the environment
        built from ``environment`` (default: Environment 1, one section)."""
        if (db is None) != (robot is None):
            raise ParameterError(f"wear store {db!r} and robot {robot!r}: give both or neither")
        if db is not None and robot is not None:
            return cls.of_robot(db, robot, readonly=readonly)
        # planned as a robot is: on the motor states (one truth for plans with and
        # without a store; the paper's replay builds its own graphs)
        return cls((environment or EnvironmentSpec()).build(motor_states=True))

    @property
    def start(self) -> tuple[int, ...]:
        """Where a plan starts by default: the robot's pose, else straight up."""
        if self.robot is not None:
            return self.robot.pose
        return tuple(env.straight_up for env in self.environment.sections)

    def check(self, query: PlanQuery) -> tuple[Any, list[float], dict[str, Any]]:
        """Everything ``query`` asks checked, before anything runs: the planner and its
        parameters (types and bounds), weights, seed, goal, goal point and candidates
        (the nearest search's memory), start. Returns the planner, the weights and the
        planning options."""
        from crplan.planners import make_planner

        criteria = parse_criteria(query.criteria)
        weights = (resolve_weights(criteria=criteria) if query.weights is None
                   else check_weights(query.weights, criteria))
        params = check_planner_params(query.planner, query.params)
        if self.whole_body(query):
            from crplan.planners.whole_body import check_criteria, check_product_size

            if query.planner != "wear-spreading":  # (it plans under its own criteria)
                check_criteria(self.environment.sections[0], criteria)
            if query.whole_body_expansions is not None:
                check_count("whole-body expansions", query.whole_body_expansions, 1)
            if params:
                raise ParameterError(f"planner parameters {sorted(params)}: a coupled "
                                     f"robot's {query.planner} plans the whole body and "
                                     f"takes its defaults (no parameters)")
            check_product_size(self.environment.sections[0].n_points,
                               self.environment.n_sections)
        else:
            check_planner_memory(query.planner, params, self.environment)
        planner = make_planner(query.planner, **params)
        seed = check_seed(query.seed)
        candidates = check_count("candidates", query.candidates, 1, MAX_CANDIDATES)
        if (query.goal is None) == (query.goal_point is None):
            raise ParameterError("give exactly one of a goal (index coordinates) or a goal "
                                 "point")
        goal_point = None
        if query.goal_point is not None:
            goal_point = check_point(query.goal_point, "goal point")
            check_nearest(self.environment, candidates, "candidates")
        else:
            self.environment.check_index_coordinates(_whole("goal", query.goal))
        if query.start is not None:
            self.environment.check_index_coordinates(_whole("start", query.start))
        options: dict[str, Any] = {"goal_point": goal_point, "seed": seed,
                                   "candidates": candidates, "criteria": criteria}
        return planner, weights, options

    def whole_body(self, query: PlanQuery) -> bool:
        """Whether ``query`` plans the whole body (a coupled robot's whole-body planner:
        :func:`crplan.planners.coupled.plans_whole_body`)."""
        from crplan.planners.coupled import plans_whole_body

        return plans_whole_body(self.environment.sections, query.planner)

    def plan(self, query: PlanQuery) -> PlanResult | WholeBodyResult:
        """Plan ``query`` here (with the robot's wear, if there is a robot); the query is
        checked first (:meth:`check`). A coupled robot's whole-body planners
        (:meth:`whole_body`) plan over its configurations among no obstacles: a
        :class:`~crplan.planners.whole_body.WholeBodyResult`, the same plan and F as
        ``crplan plan --env cc`` (both results give ``section_paths()``,
        ``criteria_totals()``, ``reached``, ``tip_error`` and ``recorded_plan()``)."""
        from crplan.planners.robot_plan import plan_robot

        planner, weights, options = self.check(query)
        if self.robot is not None and query.start is not None and \
                tuple(query.start) != self.robot.pose:
            raise ParameterError(f"start {list(query.start)} differs from robot "
                                 f"{self.robot.name!r}'s pose {list(self.robot.pose)}; plan "
                                 f"from the pose (give no start)")
        if self.whole_body(query):
            return self._plan_whole_body(query, weights, options)
        if self.robot is None:
            start = self.start if query.start is None else query.start
            return plan_robot(self.environment, planner, start, query.goal, weights, **options)
        return self.robot.plan(planner, query.goal, weights, **options)

    def _plan_whole_body(self, query: PlanQuery, weights: list[float],
                         options: dict[str, Any]) -> WholeBodyResult:
        """A coupled robot's whole-body plan among no obstacles (a robot's: its wear
        read)."""
        from crplan.geometry.body import Body
        from crplan.geometry.scene import Scene
        from crplan.planners.whole_body import plan_whole_body

        scene = Scene.from_dict({"obstacles": []})
        plan = {"goal": query.goal, "goal_point": options["goal_point"], "weights": weights,
                "criteria": options["criteria"], "candidates": options["candidates"]}
        if query.whole_body_expansions is not None:
            plan["max_expansions"] = query.whole_body_expansions
        if self.robot is not None:
            return self.robot.plan_among(scene, query.planner, **plan)
        body = Body(self.environment.sections[0], self.environment.n_sections, scene)
        start = self.start if query.start is None else query.start
        return plan_whole_body(body, query.planner, start, **plan)

    def warm_up(self, query: PlanQuery) -> float:
        """Pay the start-up of ``query``'s planner here, apart from its plan: a plan of the
        same planner, parameters, weights and criteria from the start to a neighbour of
        it (each section one move; for a goal point, to that neighbour's tip), which
        builds the environment's search layout and loads (or compiles) the planner's
        compiled kernels. Returns its seconds, measured;
        ``0.0`` when this session already warmed that planner up. Nothing is recorded.

        The first plan of a process otherwise reports the start-up as its own time
        (1-2 s where kernels load, against 0.5 ms for the plan itself at the paper's
        scale).
        """
        import json
        import time

        key = (query.planner, json.dumps(dict(query.params), sort_keys=True, default=str))
        if key in self._warm:
            return 0.0
        start = self.start if query.start is None else tuple(query.start)
        near = [int(env.neighbours(int(i))[0]) if len(env.neighbours(int(i))) else int(i)
                for env, i in zip(self.environment.sections, start)]
        goal: dict[str, Any] = {"goal": near}
        if query.goal_point is not None:  # the goal-point search's own parts too
            tip = self.environment.tip(near)
            goal = {"goal_point": [float(v) for v in tip], "candidates": query.candidates}
        warm = PlanQuery(planner=query.planner, params=query.params, start=query.start,
                         weights=query.weights, seed=query.seed, criteria=query.criteria,
                         **goal)
        t = time.perf_counter()
        self.plan(warm)
        seconds = time.perf_counter() - t
        self._warm.add(key)
        return seconds

    def goal_report(self, result: PlanResult | WholeBodyResult) -> dict[str, Any] | None:
        """For a plan to a spatial goal: the tip error (mm), the robot's reach from its
        base (the sections' lengths added) and whether the goal lies outside it (then no
        configuration reaches it); ``None`` for a plan to index coordinates."""
        if result.goal_point is None:
            return None
        import math

        reach = float(sum(env.section.radius for env in self.environment.sections))
        distance = math.dist(result.goal_point, (0.0, 0.0, 0.0))
        return {"tip_error": result.tip_error, "reach": reach,
                "outside_workspace": distance > reach * (1 + 1e-9)}

    def execute(self, result: PlanResult | WholeBodyResult) -> int:
        """Record a planned result as executed; returns the move id."""
        return self._require_robot().execute(result)

    def record(self, planner: str, paths: Sequence[Sequence[int]], weights: Sequence[float],
               fitness: float | None = None) -> int:
        """Record paths as executed from the pose without a board (a dry run, marked so
        in the move's parameters); returns the move id. The paths are
        checked and scored by :meth:`score` (``fitness`` is accepted for compatibility
        and ignored) and by the store (the environment's edges, the pose, the motor
        range)."""
        from crplan.wear import intent_log
        from crplan.wear.store import Move

        robot = self._require_robot()
        clean, criteria, total = self.score(paths, weights)
        if intent_log.driven_by_board(robot.store, robot.name):
            raise ParameterError(f"robot {robot.name!r} is driven by a board (its moves are "
                                 f"measured): execute it with a port; nothing recorded")
        move = Move(paths=clean, planner=planner, weights=check_weights(weights),
                    criteria=criteria, fitness=total, params={"dry_run": True})
        return robot.store.execute(robot.name, robot.environment.sections, move)

    def score(self, paths: Sequence[Sequence[int]], weights: Sequence[float]
              ) -> tuple[list[list[int]], dict[str, float], float]:
        """Paths from the robot's pose checked (whole numbers, at most as many points as
        its section's environment, from the pose, neighbour to neighbour, within the
        motor range) and scored with the robot's wear: ``(paths, criteria, F)``; never
        taken from the caller. A coupled robot's are scored as the motion an executor
        makes of them, section after section (:func:`coupled_score`). Nothing is
        written."""
        from crplan.planners.robot_plan import section_objectives
        from crplan.wear.store import check_section_path

        robot = self._require_robot()
        w = check_weights(weights)
        sections = robot.environment.sections
        if isinstance(paths, (str, bytes)) or len(paths) != len(sections):
            raise ParameterError(f"{len(paths)} paths: robot {robot.name!r} has "
                                 f"{len(sections)} sections, one path each")
        clean = []
        pose = robot.pose
        for k, (env, path) in enumerate(zip(sections, paths)):
            if not 0 < len(path) <= env.n_points:
                raise ParameterError(f"section {k + 1} path of {len(path)} points: expected "
                                     f"1..{env.n_points} (a path visits each point at most "
                                     f"once); nothing recorded")
            idx = _whole(f"section {k + 1} path", path)
            for i in idx:
                env.check_index(i, f"section {k + 1} path index")
            if idx[0] != pose[k]:
                raise ParameterError(f"section {k + 1} path starts at {idx[0]} but robot "
                                     f"{robot.name!r} is at {pose[k]}; nothing recorded")
            check_section_path(k, env, idx)
            clean.append(idx)
        from crplan.planners.coupled import is_coupled

        if is_coupled(sections):  # the motion the board makes of them, as one body
            return (clean, *coupled_score(robot.environment, clean, w, DEFAULT_CRITERIA,
                                          robot.wear()))
        goal = [p[-1] for p in clean]
        objectives = section_objectives(robot.environment, goal, w, robot.wear())
        evals = [obj.evaluate(p) for obj, p in zip(objectives, clean)]
        totals: dict[str, float] = {}
        for e in evals:
            for name, v in e.criteria.items():
                totals[name] = totals.get(name, 0.0) + v
        return clean, totals, float(sum(e.fitness for e in evals))

    def segment_traversals(self) -> list[np.ndarray]:
        """How often each segment of each section has been traversed (the store's)."""
        robot = self._require_robot()
        return [robot.store.segment_traversals(robot.name, k, env)
                for k, env in enumerate(self.environment.sections)]

    def motor_steps(self) -> np.ndarray:
        """Steps each motor has made, shape (sections, 2) (the store's)."""
        robot = self._require_robot()
        return robot.store.motor_steps(robot.name)

    def _require_robot(self) -> Robot:
        if self.robot is None:
            raise ParameterError("a bare environment has no wear store to record into: "
                                 "open a robot of a wear store")
        return self.robot

    def close(self) -> None:
        if self.robot is not None:
            self.robot.store.close()

    def __enter__(self) -> Session:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def coupled_score(environment: GlobalEnvironment, paths: Sequence[Sequence[int]],
                  weights: Sequence[float], criteria: Sequence[str],
                  wear: Sequence[Any] | None) -> tuple[dict[str, float], float]:
    """``(criteria, F)`` of a coupled robot's paths (one per section, each step a move)
    driven as an executor drives a plan without a move order, section after section
    (:func:`crplan.planners.coupled.states_of_paths`): the whole body's F of the motion
    the board makes (:func:`crplan.planners.whole_body.evaluate_path`, no obstacles),
    the one F of a coupled robot."""
    from crplan.geometry.body import Body
    from crplan.geometry.scene import Scene
    from crplan.planners.coupled import states_of_paths
    from crplan.planners.whole_body import evaluate_path

    body = Body(environment.sections[0], environment.n_sections,
                Scene.from_dict({"obstacles": []}))
    r = evaluate_path(body, states_of_paths(paths), weights=weights, criteria=criteria,
                      wear=wear)
    return r.criteria, r.fitness


def plan_motor_steps(environment: GlobalEnvironment, result: PlanResult | WholeBodyResult
                     ) -> list[list[list[int]]]:
    """Each step's ``[s1, s2]`` (motor positions, steps) per section of a plan made section
    by section: step k has every section at its path's k-th point (its last once it has
    arrived). What ``crplan plan --json`` and :func:`crplan.api.plan` report as
    ``motor_steps``.

    Examples
    --------
    >>> with Session.open(environment=EnvironmentSpec(2, sections=2)) as s:
    ...     r = s.plan(PlanQuery("optimal", start=(30, 30), goal=(31, 30)))
    ...     plan_motor_steps(s.environment, r)
    [[[0, 0], [0, 0]], [[70, 0], [0, 0]]]
    """
    from crplan.geometry.motor_positions import path_motor_steps
    from crplan.planners.base import PlanResult

    if not isinstance(result, PlanResult):  # a whole-body plan: its own, move by move
        return result.motor_steps  # type: ignore[return-value]
    per = [path_motor_steps(env, sec.path)
           for env, sec in zip(environment.sections, result.sections)]
    steps = max(len(p) for p in per)
    return [[p[min(k, len(p) - 1)] for p in per] for k in range(steps)]


def _whole(label: str, values: Sequence[object] | None) -> list[int]:
    """Index coordinates as ints: whole numbers only (no floats, booleans or text)."""
    import numbers

    if values is None or isinstance(values, (str, bytes)) or not all(
            isinstance(v, numbers.Integral) and not isinstance(v, bool) for v in values):
        raise ParameterError(f"{label} {values!r}: expected whole numbers, one index per "
                             f"section")
    return [int(v) for v in values]  # type: ignore[call-overload]


class Fleet:
    """A wear store file and its robots; each robot's session is opened once and kept.

    Examples
    --------
    >>> import os, tempfile
    >>> fleet = Fleet.create(os.path.join(tempfile.mkdtemp(), "fleet.db"))
    >>> fleet.add_robot("arm", EnvironmentSpec(2, sections=2))
    >>> [(r.name, r.environment, r.pose) for r in fleet.robots()]
    [('arm', 2, (30, 30))]
    """

    def __init__(self, db: str | Path) -> None:
        self.db = db
        self._sessions: dict[str, Session] = {}

    @classmethod
    def create(cls, db: str | Path) -> Fleet:
        """The fleet of ``db``, creating an empty store if there is none."""
        from crplan.wear.store import WearStore

        WearStore.create(db).close()
        return cls(db)

    def robots(self) -> list[RobotRecord]:
        from crplan.wear.store import WearStore

        with WearStore.open(self.db, readonly=True) as store:
            return store.robots()

    def add_robot(self, name: str, spec: EnvironmentSpec) -> None:
        """Add a robot at straight up (the store is created if missing; the name and the
        environment are checked first: :data:`~crplan.app.validate.ROBOT_NAME_RULE`)."""
        from crplan.wear.store import WearStore

        check_robot_name(name)
        genv = spec.build()
        with WearStore.create(self.db) as store:
            store.add_robot(name, genv.sections[0], genv.n_sections, genv.composition)

    def session(self, name: str) -> Session:
        if name not in self._sessions:
            self._sessions[name] = Session.of_robot(self.db, name)
        return self._sessions[name]

    def close(self) -> None:
        for s in self._sessions.values():
            s.close()
        self._sessions.clear()
