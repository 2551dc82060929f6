"""crplan in a few lines of Python: load an environment or a robot, plan, evaluate a path,
execute on a board, read wear.

Every function takes the keyword arguments of the CLI's options, with the CLI's
defaults (``crplan plan --help``): the environment (``env``, ``sections``,
``steps_per_move``, ``motor_range``, ``radius``, ``composition``), the weights (at most one
of ``preset``, ``weights`` or ``judgements``; ``allow_inconsistent``; ``criteria``), the
plan (``start``, ``goal`` or ``goal_point``, ``candidates``, ``planner``, ``params``,
``seed``) and a wear store's robot (``db=..., robot=...``: planned from its pose, with its
wear, on its motor-state graph; the environment is the store's). A misspelt option is
refused, naming the accepted ones. Everything is done through :mod:`crplan.app` (the
sessions and weights the CLI and the web server use) and, on a board,
:class:`crplan.hardware.execution.Executor`, as ``crplan robot execute`` does.

Examples
--------
>>> import crplan.api
>>> p = crplan.api.plan(env=1, sections=2, start=(50, 47), goal=(3, 14), preset=7,
...                     planner="astar")
>>> round(p.fitness, 3), p.paths[0][-1], p.paths[1][-1], p.reached
(280.508, 3, 14, True)
>>> sorted(p.criteria)
['accuracy', 'distance', 'mechanical', 'motor']
>>> p.motor_steps[0]  # the first step's [s1, s2] per section, motor steps
[[-210, 140], [-140, 140]]
>>> e = crplan.api.evaluate(p.paths, env=1, sections=2, preset=7)
>>> e.valid, round(e.fitness, 3) == round(p.fitness, 3)
(True, True)
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, TypedDict

from crplan.errors import ParameterError

if TYPE_CHECKING:
    from typing import Unpack

    from crplan.app.session import EnvironmentSpec, PlanQuery, Session
    from crplan.geometry.global_environment import GlobalEnvironment
    from crplan.planners.base import PlanResult
    from crplan.planners.whole_body import WholeBodyResult

__all__ = ["EnvironmentOptions", "Evaluation", "ExecuteOptions", "Execution", "Plan",
           "PlanOptions", "Wear", "WeightOptions", "add_robot", "environment", "evaluate",
           "execute", "home", "plan", "session", "wear"]


class EnvironmentOptions(TypedDict, total=False):
    """The environment, as ``crplan plan``'s options (its defaults in brackets)."""

    env: int | str  #: workspace kind: 1, 2, "cc" or a registered one [1]
    sections: int  #: number of sections, 1..16 [2]
    steps_per_move: int  #: motor steps per move [70]
    motor_range: int  #: steps across a half-circle arc [700]
    radius: float  #: section length R, mm [140]
    #: how sections stack: "translate" or "rotate" [the workspace's: translate for 1 and
    #: 2, the tip frames for cc]
    composition: str


class WeightOptions(TypedDict, total=False):
    """The weights: at most one of ``preset``, ``weights``, ``judgements`` (none: every
    weight 1, Table 3's combination 15), and the criteria they weigh."""

    preset: int  #: Table 3 combination 1..15
    weights: Sequence[float]  #: one weight per criterion
    judgements: Sequence[str] | Mapping[str, float]  #: AHP, e.g. ["distance:motor=3"]
    allow_inconsistent: bool  #: accept a consistency ratio above 0.1 [False]
    criteria: Sequence[str] | str  #: by registry name [distance, motor, mechanical, accuracy]


class PlanOptions(EnvironmentOptions, WeightOptions, total=False):
    """Everything :func:`plan` takes besides the goal."""

    start: Sequence[int]  #: start index coordinates [the robot's pose, else straight up]
    goal_point: Sequence[float]  #: a spatial goal x, y, z in mm, instead of ``goal``
    candidates: int  #: alternative goal points tried for ``goal_point`` [5]
    planner: str  #: astar, ga, ga-waypoints, optimal, optimal-relaxed, pareto, ... ["astar"]
    params: Mapping[str, Any]  #: the planner's parameters, e.g. {"population": 100}
    seed: int  #: random seed [1]
    db: str | Path  #: a wear store, with ``robot``: plan that robot from its pose
    robot: str  #: a robot's name in ``db``


class ExecuteOptions(WeightOptions, total=False):
    """What :func:`execute` takes besides the robot, its port and the goal."""

    planner: str  #: as for :func:`plan` ["astar"]
    params: Mapping[str, Any]  #: the planner's parameters
    seed: int  #: random seed [1]


_ENVIRONMENT = tuple(EnvironmentOptions.__annotations__)
_WEIGHTS = tuple(WeightOptions.__annotations__)
_PLAN = tuple(PlanOptions.__annotations__)
_EXECUTE = tuple(ExecuteOptions.__annotations__)


@dataclass(frozen=True)
class Plan:
    """A plan: F, one path per section (index coordinates; a robot's: motor states), each
    step's motor positions, the criteria summed over the sections.

    ``seconds`` is the plan's own time; ``startup_seconds`` what was paid first for the
    planner, measured apart (:meth:`~crplan.app.session.Session.warm_up`): the
    environment's search layout (each call builds its environment afresh) and the
    compiled kernels, loaded from numba's cache or compiled (once per process). In a
    :func:`session`, warm up once and plan many times. ``result`` is the planner's full
    :class:`~crplan.planners.base.PlanResult` (per section: criteria, F, evaluations,
    alternatives), or for a coupled robot's (``env="cc"``) whole-body planners its
    :class:`~crplan.planners.whole_body.WholeBodyResult` (every configuration, its motor
    steps, the end tip's path): the same plan and F as ``crplan plan --env cc``
    (:mod:`crplan.planners.coupled`).
    """

    planner: str
    fitness: float
    paths: list[list[int]]
    motor_steps: list[list[list[int]]]
    criteria: dict[str, float]
    reached: bool
    weights: list[float]
    seconds: float
    startup_seconds: float
    tip_error: float | None
    result: PlanResult | WholeBodyResult = field(repr=False)

    def as_dict(self) -> dict[str, Any]:
        """The plan as ``crplan plan --json`` writes it."""
        return {**self.result.as_dict(), "motor_steps": self.motor_steps,
                "startup_seconds": self.startup_seconds}


@dataclass(frozen=True)
class Evaluation:
    """Paths scored by the one multi-fitness function: F, the criteria summed over the
    sections, each section's F (empty for a robot's paths: its session scores them
    together, :meth:`~crplan.app.session.Session.score`), and whether every path steps
    neighbour to neighbour (a robot's invalid paths are refused instead)."""

    fitness: float
    criteria: dict[str, float]
    section_fitness: list[float]
    valid: bool


@dataclass(frozen=True)
class Execution:
    """A plan driven on a board: the plan, the intents reconciled before it, and what
    the executor measured (``outcome``: activations, steps, encoders, alarms)."""

    plan: Plan
    reconciled: list[int]
    outcome: dict[str, Any]

    @property
    def aborted(self) -> bool:
        """Whether the board stopped short (an alarm, a refusal): see ``outcome``."""
        return bool(self.outcome["aborted"])


@dataclass(frozen=True)
class Wear:
    """A robot's wear as its store holds it: steps each motor has made (sections x 2),
    traversals of every segment (one array per section, indexed by the section's
    edges), the pose (motor state per section) and the recorded motor positions
    (steps, ``[s1, s2]`` per section)."""

    robot: str
    motor_steps: list[list[int]]
    segment_traversals: list[list[int]]
    pose: tuple[int, ...]
    motor_positions: list[list[int]]
    moves: int


def _take(options: Mapping[str, Any], accepted: Sequence[str], what: str) -> None:
    unknown = sorted(set(options) - set(accepted))
    if unknown:
        raise ParameterError(f"{what}: option {unknown[0]!r} unknown; expected one of "
                             f"{', '.join(accepted)}")


def _spec(options: Mapping[str, Any]) -> EnvironmentSpec:
    from crplan.app.session import EnvironmentSpec
    from crplan.geometry.section import SectionParameters

    return EnvironmentSpec(
        kind=options.get("env", 1), sections=options.get("sections", 2),
        composition=options.get("composition"),
        section=SectionParameters(options.get("radius", 140.0),
                                  options.get("motor_range", 700),
                                  options.get("steps_per_move", 70)))


def _weights(options: Mapping[str, Any]) -> tuple[tuple[str, ...], list[float]]:
    from crplan.app.catalog import parse_criteria
    from crplan.app.weights import resolve_weights

    criteria = parse_criteria(options.get("criteria"))
    judgements = options.get("judgements")
    if isinstance(judgements, str):
        judgements = [judgements]
    return criteria, resolve_weights(
        preset=options.get("preset"), judgements=judgements,
        weights=options.get("weights"), criteria=criteria,
        allow_inconsistent=bool(options.get("allow_inconsistent", False)))


def environment(**options: Unpack[EnvironmentOptions]) -> GlobalEnvironment:
    """The global environment the options describe (from the on-disk cache when large).

    Examples
    --------
    >>> genv = environment(env=2, sections=2)
    >>> genv.n_sections, genv.sections[0].n_points
    (2, 61)
    """
    _take(options, _ENVIRONMENT, "environment()")
    return _spec(options).build()


@contextmanager
def session(db: str | Path | None = None, robot: str | None = None, *, readonly: bool = True,
            **options: Unpack[EnvironmentOptions]) -> Iterator[Session]:
    """A :class:`~crplan.app.session.Session` to plan in many times: a wear store's robot
    (``db`` and ``robot``; read-only unless ``readonly=False``) or a bare environment.

    Examples
    --------
    >>> from crplan.app.session import PlanQuery
    >>> with session(env=1, sections=2) as s:
    ...     r = s.plan(PlanQuery("optimal", start=(50, 47), goal=(3, 14)))
    >>> [sec.path[-1] for sec in r.sections]
    [3, 14]
    """
    from crplan.app.session import Session

    _take(options, _ENVIRONMENT, "session()")
    if db is not None and options:
        raise ParameterError(f"environment options {sorted(options)} with a robot of a wear "
                             f"store: its environment is the store's; give one or the other")
    s = Session.open(db, robot, None if db is not None else _spec(options), readonly=readonly)
    try:
        yield s
    finally:
        s.close()


def _query(goal: Sequence[int] | None, options: Mapping[str, Any]) -> PlanQuery:
    from crplan.app.session import PlanQuery

    criteria, weights = _weights(options)
    return PlanQuery(planner=options.get("planner", "astar"),
                     params=dict(options.get("params") or {}), goal=goal,
                     goal_point=options.get("goal_point"), start=options.get("start"),
                     weights=weights, seed=options.get("seed", 1),
                     candidates=options.get("candidates", 5), criteria=criteria)


def _plan_in(s: Session, query: PlanQuery) -> Plan:
    from crplan.app.session import plan_motor_steps

    s.check(query)
    startup = s.warm_up(query)
    result = s.plan(query)
    return Plan(planner=result.planner, fitness=result.fitness,
                paths=result.section_paths(),
                motor_steps=plan_motor_steps(s.environment, result),
                criteria=result.criteria_totals(), reached=result.reached,
                weights=list(result.weights), seconds=result.seconds,
                startup_seconds=startup, tip_error=result.tip_error, result=result)


def _split(options: Mapping[str, Any]) -> tuple[dict[str, Any], dict[str, Any]]:
    """``(session arguments, the rest)`` of :func:`plan`'s options."""
    env = {k: v for k, v in options.items() if k in _ENVIRONMENT}
    return ({"db": options.get("db"), "robot": options.get("robot"), **env},
            {k: v for k, v in options.items() if k not in _ENVIRONMENT})


def plan(goal: Sequence[int] | None = None, **options: Unpack[PlanOptions]) -> Plan:
    """Plan each section from its start to ``goal`` (index coordinates; or give
    ``goal_point``), as ``crplan plan`` does; nothing is recorded.

    Parameters
    ----------
    goal
        One index per section (a robot's: motor states), e.g. ``(3, 14)``.
    **options
        :class:`PlanOptions`: the environment, the weights, ``start``, ``goal_point``,
        ``planner``, ``params``, ``seed``, ``candidates``; or ``db`` and ``robot``.

    Returns
    -------
    Plan
        ``.fitness``, ``.paths``, ``.motor_steps``, ``.criteria``, ``.reached``, ...

    Examples
    --------
    >>> p = plan((3, 14), env=1, sections=2, start=(50, 47), planner="optimal",
    ...          weights=(0.45, 0.05, 0.05, 0.45))
    >>> p.reached, [path[-1] for path in p.paths]
    (True, [3, 14])
    >>> q = plan(env=2, goal_point=(100, 50, 150), planner="optimal")
    >>> q.tip_error is not None and q.tip_error >= 0
    True
    """
    _take(options, _PLAN, "plan()")
    where, rest = _split(options)
    with session(**where) as s:
        return _plan_in(s, _query(goal, rest))


def evaluate(paths: Sequence[Sequence[int]], **options: Unpack[PlanOptions]) -> Evaluation:
    """Score ``paths`` (one per section) by the multi-fitness function, each aimed at its
    own last point; with ``db`` and ``robot`` from the robot's pose with its wear (the
    paths checked: from the pose, neighbour to neighbour, within the motor range). A
    coupled robot's (``env="cc"``) are scored as one body, the motion they make driven
    section after section (:func:`crplan.app.session.coupled_score`; no per-section F;
    a step that is not a move is refused).

    Examples
    --------
    >>> e = evaluate([[50, 72, 79]], env=1, sections=1)
    >>> e.valid, sorted(e.criteria)
    (True, ['accuracy', 'distance', 'mechanical', 'motor'])
    >>> evaluate([[50, 3]], env=1, sections=1).valid
    False
    """
    from crplan.planners.robot_plan import section_objectives

    _take(options, _ENVIRONMENT + _WEIGHTS + ("db", "robot"), "evaluate()")
    where, rest = _split(options)
    criteria, weights = _weights(rest)
    with session(**where) as s:
        if s.robot is not None:
            _, scored, fitness = s.score(paths, weights)
            return Evaluation(fitness, scored, [], True)
        sections = s.environment.sections
        if isinstance(paths, (str, bytes)) or len(paths) != len(sections):
            raise ParameterError(f"{len(paths)} paths: the environment has {len(sections)} "
                                 f"sections, one path each")
        for k, (env, p) in enumerate(zip(sections, paths)):
            if not p:
                raise ParameterError(f"section {k + 1} path is empty: expected indices")
            for i in p:
                env.check_index(i, f"section {k + 1} path index")
        from crplan.planners.coupled import is_coupled

        if is_coupled(sections):  # one body: the motion, section after section
            from crplan.app.session import coupled_score

            scored, fitness = coupled_score(s.environment, paths, weights, criteria, None)
            return Evaluation(fitness, scored, [], True)
        goal = [int(p[-1]) for p in paths]
        objectives = section_objectives(s.environment, goal, weights, None, criteria)
        evals = [obj.evaluate([int(i) for i in p]) for obj, p in zip(objectives, paths)]
    totals: dict[str, float] = {}
    for e in evals:
        for name, v in e.criteria.items():
            totals[name] = totals.get(name, 0.0) + v
    valid = all(env.first_invalid_step([int(i) for i in p]) is None
                for env, p in zip(sections, paths))
    return Evaluation(float(sum(e.fitness for e in evals)), totals,
                      [float(e.fitness) for e in evals], valid)


def add_robot(db: str | Path, robot: str, **options: Unpack[EnvironmentOptions]) -> None:
    """Add a robot at straight up to the wear store ``db`` (created if missing), as
    ``crplan wear init`` does.

    Examples
    --------
    >>> import os, tempfile
    >>> db = os.path.join(tempfile.mkdtemp(), "arm.db")
    >>> add_robot(db, "arm", env=1, sections=2)
    >>> wear(db=db, robot="arm").pose
    (82, 82)
    """
    from crplan.app.session import Fleet

    _take(options, _ENVIRONMENT, "add_robot()")
    Fleet(db).add_robot(robot, _spec(options))


def home(*, db: str | Path, robot: str, port: str) -> list[list[int]]:
    """Home the robot's board on ``port`` (read its absolute encoders into its counts)
    and reconcile the robot's open intents, as ``crplan robot home`` does; returns the
    encoders, ``[s1, s2]`` steps per section."""
    from crplan.app.board import connect
    from crplan.hardware.ports import check_port_url
    from crplan.wear.store import WearStore

    check_port_url(port)  # a bad URL refused before the store is opened
    with WearStore.open(db) as store:
        driver, executor = connect(port, store, robot)
        try:
            driver.home()
            executor.reconcile()
            encoders = executor.mine(driver.status()["encoders"])
        finally:
            driver.close()
    return [encoders[k:k + 2] for k in range(0, len(encoders), 2)]


def execute(goal: Sequence[int], *, db: str | Path, robot: str, port: str,
            **options: Unpack[ExecuteOptions]) -> Execution:
    """Plan the robot ``robot`` of ``db`` from its pose to ``goal`` and drive its board on
    ``port`` (``/dev/ttyACM0``, ``sim://...``, ``simavr://...``), recording the move as
    the encoders measured it: as ``crplan robot execute`` does. The plan's options are
    checked before the board or the store is touched; then the board is connected, open
    intents reconciled, the plan made from the reconciled pose and wear, and executed
    (refused, nothing sent, when the board is in alarm, not homed or out of sync with
    the store). A :class:`~crplan.errors.HardwareError` names what the board refused.

    Examples
    --------
    >>> import os, tempfile
    >>> folder = tempfile.mkdtemp()
    >>> db, port = os.path.join(folder, "arm.db"), f"sim://?state={folder}/board.json"
    >>> add_robot(db, "arm", env=1, sections=2)
    >>> home(db=db, robot="arm", port=port)
    [[0, 0], [0, 0]]
    >>> done = execute((3, 14), db=db, robot="arm", port=port, preset=7)
    >>> done.aborted, done.plan.paths[0][-1], wear(db=db, robot="arm").pose
    (False, 3, (3, 14))
    """
    from crplan.app.board import connect
    from crplan.app.session import Session
    from crplan.hardware.ports import check_port_url
    from crplan.wear.store import WearStore

    _take(options, _EXECUTE, "execute()")
    check_port_url(port)  # a bad URL refused before the store is opened
    query = _query(goal, options)
    with Session.of_robot(db, robot, readonly=True) as s:
        s.check(query)  # before the board is touched
    with WearStore.open(db) as store:
        driver, executor = connect(port, store, robot)
        try:
            reconciled = executor.reconcile()
            with Session.of_robot(db, robot, readonly=True) as s:
                planned = _plan_in(s, query)
            outcome = executor.execute(planned.paths, planned.result.recorded_plan())
        finally:
            driver.close()
    return Execution(planned, list(reconciled), outcome.as_dict())


def wear(*, db: str | Path, robot: str) -> Wear:
    """The robot's wear as its store holds it (read-only).

    Examples
    --------
    >>> import os, tempfile
    >>> db = os.path.join(tempfile.mkdtemp(), "arm.db")
    >>> add_robot(db, "arm", env=2, sections=1)
    >>> w = wear(db=db, robot="arm")
    >>> w.motor_steps, w.pose, w.motor_positions, w.moves, len(w.segment_traversals[0])
    ([[0, 0]], (30,), [[0, 0]], 0, 100)
    """
    from crplan.robot import Robot
    from crplan.wear.store import WearStore

    with WearStore.open(db, readonly=True) as store:
        r = Robot(store, robot)
        envs = r.environment.sections
        positions = store.positions(robot, envs)
        return Wear(robot=robot, motor_steps=store.motor_steps(robot).tolist(),
                    segment_traversals=[store.segment_traversals(robot, k, env).tolist()
                                        for k, env in enumerate(envs)],
                    pose=r.pose,
                    motor_positions=[positions[k:k + 2] for k in range(0, len(positions), 2)],
                    moves=store.move_count(robot))
