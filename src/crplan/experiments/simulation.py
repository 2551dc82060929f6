"""Sequential tasks on a robot (SPEC §8): random goals, each start the previous goal,
every plan executed into the robot's wear store so wear feeds the next plan."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from crplan.decision.criteria import Criterion
from crplan.decision.objective import MultiFitness, Weights
from crplan.geometry.environments import build_environment
from crplan.geometry.global_environment import GlobalEnvironment
from crplan.planners.base import Planner, PlanResult
from crplan.planners.graph_search import dijkstra_path
from crplan.planners.robot_plan import criterion_objects, plan_robot
from crplan.robot import Robot
from crplan.wear.store import MEMORY, Move, WearStore


def random_goals(genv: GlobalEnvironment, n_tasks: int, rng: np.random.Generator
                 ) -> list[tuple[int, ...]]:
    """``n_tasks`` random goal index coordinates; a goal never equals the one before it."""
    goals: list[tuple[int, ...]] = []
    prev = tuple(env.straight_up for env in genv.sections)
    for _ in range(n_tasks):
        while True:
            g = tuple(int(rng.integers(env.n_points)) for env in genv.sections)
            if g != prev:
                break
        goals.append(g)
        prev = g
    return goals


@dataclass
class TaskRecord:
    start: tuple[int, ...]
    goal: tuple[int, ...]
    planned: PlanResult
    executed_paths: list[list[int]]


def twin_robot(env_kind: int, sections: int, steps_per_move: int = 70,
               db: str = MEMORY, name: str = "robot", radius: float | None = None) -> Robot:
    """A fresh robot at straight up with its own wear store (in memory by default);
    ``radius`` in mm (default the prototype's, SPEC §1)."""
    from crplan.geometry.section import DEFAULT_RADIUS, SectionParameters

    env = build_environment(env_kind, SectionParameters(
        radius=DEFAULT_RADIUS if radius is None else radius, steps_per_move=steps_per_move))
    store = WearStore.create(db)
    store.add_robot(name, env, sections)
    return Robot(store, name)


def run_task(robot: Robot, planner: Planner, goal: Sequence[int], weights: Weights,
             rng: np.random.Generator, use_wear: bool = True,
             criteria: Sequence[Criterion | str] | None = None) -> TaskRecord:
    """Plan from the robot's pose to ``goal`` under ``criteria`` (default: the paper's
    four; names or objects, one weight each) and execute it.

    A plan that stops short of the goal (the paper's GA may) is completed on execution by
    the cheapest connection under the same objective, so that each next task starts at
    the previous goal as SPEC §8 prescribes; the plan's F is the planned path's.
    """
    start = robot.pose
    wear = robot.wear() if use_wear else None  # read once: the plan and its completion
    crit = criterion_objects(criteria)
    result = plan_robot(robot.environment, planner, start, goal, weights, wear=wear, rng=rng,
                        criteria=crit)
    executed = []
    for k, sec in enumerate(result.sections):
        path = list(sec.path)
        if path[-1] != goal[k]:
            env = robot.environment.sections[k]
            obj = MultiFitness(env, weights, env.points[goal[k]],
                               wear=None if wear is None else wear[k], criteria=crit)
            path += dijkstra_path(obj.edge_weight, env, path[-1], int(goal[k]))[1:]
        executed.append(path)
    robot.store.execute(robot.name, robot.environment.sections, Move(
        paths=executed, planner=result.planner, params=result.params, weights=result.weights,
        criteria=result.criteria_totals(), fitness=result.fitness))
    return TaskRecord(tuple(start), tuple(goal), result, executed)
