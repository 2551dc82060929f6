"""A robot that plans, executes and records: environments + wear store + planners."""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

from crplan.decision.criteria import SectionWear
from crplan.decision.names import DEFAULT_CRITERIA
from crplan.geometry.cache import load_environment
from crplan.geometry.environments import Environment
from crplan.geometry.global_environment import GlobalEnvironment
from crplan.geometry.motor_states import motor_state_environment
from crplan.geometry.section import SectionParameters
from crplan.wear.store import Move, WearStore

if TYPE_CHECKING:  # the planners are imported when a robot first plans
    import numpy as np

    from crplan.decision.criteria import Criterion
    from crplan.decision.objective import Weights
    from crplan.geometry.scene import Scene
    from crplan.planners.base import Planner, PlanResult
    from crplan.planners.whole_body import WholeBodyResult


class Robot:
    """A robot of a wear store, with its environments, current pose and wear.

    Its sections are planned on their workspace's motor states
    (:func:`~crplan.geometry.motor_states.motor_state_environment`): a pose is a motor
    state per section, and every step of a plan turns one motor. ``motor_states=False``
    keeps the paper's merged points (the paper's experiments replayed as published).

    Examples
    --------
    >>> import tempfile, os
    >>> from crplan.planners import make_planner
    >>> store = WearStore.create(os.path.join(tempfile.mkdtemp(), "f.db"))
    >>> store.add_robot("r", load_environment(1), sections=2)
    >>> robot = Robot(store, "r")
    >>> result = robot.plan(make_planner("optimal"), [3, 14], [1, 1, 1, 1])
    >>> robot.execute(result)
    1
    >>> robot.pose
    (3, 14)
    """

    def __init__(self, store: WearStore, name: str, *, motor_states: bool = True) -> None:
        self.store = store
        self.name = name
        rec = store.robot(name)
        section = SectionParameters(rec.radius, rec.motor_range, rec.steps_per_move)
        env = load_environment(rec.environment, section)
        if motor_states:
            env = self.section_graph(env)
        self.environment = GlobalEnvironment.uniform(env, rec.sections, rec.composition)

    @staticmethod
    def section_graph(env: Environment) -> Environment:
        """The graph a robot's section is planned, executed and recorded on: a node per
        motor state (:func:`~crplan.geometry.motor_states.motor_state_environment`)."""
        return motor_state_environment(env)

    def positions(self) -> list[list[int]]:
        """The recorded pose's motor positions in steps, per section (what the encoders
        must read for the store to be right)."""
        return [[int(x) for x in env.motor_position_tables()[0][i]]
                for env, i in zip(self.environment.sections, self.pose)]

    @property
    def pose(self) -> tuple[int, ...]:
        return self.store.robot(self.name).pose

    def wear(self) -> list[SectionWear]:
        """Wear factors of every section, read from the store now."""
        steps = self.store.motor_steps(self.name)
        mean = float(steps.mean())
        return [
            SectionWear.from_counts(
                steps[k], mean, self.store.segment_traversals(self.name, k, env))
            for k, env in enumerate(self.environment.sections)
        ]

    def plan(
        self,
        planner: Planner,
        goal: Sequence[int] | None,
        weights: Weights,
        *,
        goal_point: Sequence[float] | None = None,
        seed: int | None = None,
        rng: np.random.Generator | None = None,
        use_wear: bool = True,
        candidates: int = 5,
        criteria: Sequence[Criterion | str] | None = None,
    ) -> PlanResult:
        """Plan from the current pose, with the stored wear feeding the criteria
        (objects or registry names, one weight each; default the paper's four)."""
        from crplan.planners.robot_plan import plan_robot

        return plan_robot(
            self.environment, planner, self.pose, goal, weights, goal_point=goal_point,
            wear=self.wear() if use_wear else None, seed=seed, rng=rng, candidates=candidates,
            criteria=criteria,
        )

    def plan_among(self, scene: Scene, planner: str, *, use_wear: bool = True,
                   warm_up: bool = False, **plan: Any) -> WholeBodyResult:
        """The whole body planned among ``scene``'s obstacles from the current pose, the
        stored wear feeding the motor and tendon criteria (``use_wear``):
        :func:`crplan.planners.whole_body.plan_whole_body` with ``plan`` its keyword
        arguments (``goal``, ``goal_point``, ``weights``, ``criteria``, ``candidates``,
        ``max_expansions``, ``goal_mode``, ``search``; its defaults where not given);
        ``warm_up``: the kernels' start-up timed apart
        (:func:`crplan.planners.whole_body.warm_up`)."""
        from crplan.geometry.body import Body
        from crplan.planners import whole_body

        body = Body(self.environment.sections[0], self.environment.n_sections, scene)
        startup = (whole_body.warm_up(body, planner, self.pose,
                                      plan.get("goal_point") is not None,
                                      plan.get("criteria", DEFAULT_CRITERIA))
                   if warm_up else 0.0)
        out = whole_body.plan_whole_body(body, planner, self.pose,
                                         wear=self.wear() if use_wear else None, **plan)
        out.startup_seconds = startup
        return out

    def execute(self, result: PlanResult | WholeBodyResult) -> int:
        """Record a plan as planned, without a board (a dry run: ``dry_run`` in the
        move's parameters; a board's moves are recorded as its encoders measured them,
        by :class:`crplan.hardware.execution.Executor`); returns the move id. Refused for
        a robot a board has driven: its record is what the encoders measured, and a move
        recorded as planned would count wear it never had."""
        from crplan.errors import ParameterError
        from crplan.wear import intent_log

        if intent_log.driven_by_board(self.store, self.name):
            raise ParameterError(f"robot {self.name!r} is driven by a board (its moves are "
                                 f"measured): execute it with a port (--port URL; the web "
                                 f"app: crplan serve --board URL); nothing recorded")
        plan = result.recorded_plan()  # a whole-body plan's params hold its move order
        return self.store.execute(
            self.name, self.environment.sections,
            Move(paths=result.section_paths(), planner=plan["planner"],
                 params={**plan["params"], "dry_run": True},
                 weights=plan["weights"], criteria=plan["criteria"],
                 fitness=plan["fitness"]))
