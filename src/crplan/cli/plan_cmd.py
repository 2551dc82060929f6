"""``crplan plan``: plan a robot's motion with one of the planners."""

from __future__ import annotations

import argparse
import json
import sys

from crplan.cli.common import (
    add_environment_args,
    add_weight_args,
    emit,
    global_environment_from,
    int_list,
    point3,
    weights_from,
)
from crplan.errors import ParameterError
from crplan.planners import PLANNERS, make_planner
from crplan.planners.robot_plan import plan_robot


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "plan", help="plan a motion (ga, astar, optimal, optimal-relaxed, pareto, ...)",
        description="Plan each section from its start to its goal (the paper's Algorithm 1) "
        "and add the sections' F. Without --db no wear history is used.")
    add_environment_args(p, sections=True)
    p.add_argument("--start", type=int_list, help="start index coordinates, e.g. 50,47 "
                   "(default: the robot's pose with --db, else straight up)")
    g = p.add_mutually_exclusive_group(required=True)
    g.add_argument("--goal", type=int_list, help="goal index coordinates, e.g. 3,14")
    g.add_argument("--goal-point", type=point3, help="spatial goal X,Y,Z in mm")
    p.add_argument("--candidates", type=int, default=5,
                   help="alternative goal points tried for --goal-point (default 5)")
    add_weight_args(p)
    p.add_argument("--planner", default="astar", help=f"one of {', '.join(sorted(PLANNERS))}")
    p.add_argument("--param", action="append", default=[], metavar="NAME=VALUE",
                   help="planner parameter, e.g. population=100 (repeatable)")
    p.add_argument("--seed", type=int, default=1, help="random seed (default 1)")
    p.add_argument("--db", help="wear store: plan with the robot's wear")
    p.add_argument("--robot", help="robot name in --db")
    p.add_argument("--execute", action="store_true", help="record the plan in --db")
    p.add_argument("--plot", help="PNG of the sections' environments with the path (Fig. 18)")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=cmd_plan)


def parse_params(items: list[str]) -> dict[str, object]:
    out: dict[str, object] = {}
    for item in items:
        if "=" not in item:
            raise ParameterError(f"planner parameter {item!r}: expected NAME=VALUE")
        k, v = item.split("=", 1)
        try:
            out[k.strip().replace("-", "_")] = json.loads(v)
        except json.JSONDecodeError:
            out[k.strip().replace("-", "_")] = v
    return out


def cmd_plan(args: argparse.Namespace) -> int:
    planner = make_planner(args.planner, **parse_params(args.param))
    weights = weights_from(args)
    store = robot = None
    if args.db or args.robot or args.execute:
        if not (args.db and args.robot):
            raise ParameterError("--db and --robot go together (and --execute needs both)")
        from crplan.robot import Robot
        from crplan.wear.store import WearStore

        store = WearStore.open(args.db)
        robot = Robot(store, args.robot)
        genv = robot.environment
    else:
        genv = global_environment_from(args)
    try:
        if robot is not None:
            if args.start is not None and tuple(args.start) != robot.pose:
                raise ParameterError(f"start {args.start} differs from robot {args.robot!r}'s "
                                     f"pose {list(robot.pose)}; omit --start with --db")
            result = robot.plan(planner, args.goal, weights, goal_point=args.goal_point,
                                seed=args.seed, candidates=args.candidates)
        else:
            start = args.start or [genv.sections[0].straight_up] * genv.n_sections
            result = plan_robot(genv, planner, start, args.goal, weights,
                                goal_point=args.goal_point, seed=args.seed,
                                candidates=args.candidates)
        executed = None
        if args.execute and robot is not None:
            executed = robot.execute(result)
    finally:
        if store is not None:
            store.close()
    data = result.as_dict()
    data["environment"] = genv.sections[0].kind
    if executed is not None:
        data["move_id"] = executed
    if args.plot:
        from crplan.plots.environment import plot_paths

        plot_paths(genv, [(result.planner, [s.path for s in result.sections])], args.plot,
                   title=f"{result.planner}: F = {result.fitness:.2f}",
                   goals=[sec.goal for sec in result.sections])
    lines = [f"{result.planner}: F = {result.fitness:.3f} ({result.seconds * 1000:.2f} ms), "
             f"reached {result.reached}"]
    for k, s in enumerate(result.sections):
        crit = ", ".join(f"{n} {v:.2f}" for n, v in s.criteria.items())
        path = " ".join(map(str, s.path))
        lines.append(f"  section {k + 1}: {path}  [{crit}; F {s.fitness:.3f}]")
    emit(data, args.json, lines)
    if executed is not None and not args.json:
        print(f"recorded as move {executed}", file=sys.stderr)
    return 0
