"""``crplan plan``: plan a robot's motion with one of the planners."""

from __future__ import annotations

import argparse
import json
import math
import sys
from typing import Any

from crplan.app.catalog import PLANNER_NAMES
from crplan.app.validate import (
    FIGURE_EXTENSIONS,
    MAX_CANDIDATES,
    MAX_SEED,
    check_input_file,
    check_output_file,
    describe_parameters,
)
from crplan.cli.common import (
    PATH_TEXT_POINTS,
    add_environment_args,
    add_weight_args,
    bounded_int,
    criteria_names,
    criteria_text,
    emit,
    environment_spec,
    int_list,
    milliseconds,
    path_text,
    point3,
    port_url,
    seconds_up_to,
    text_value,
    weights_from,
    yes_no,
)
from crplan.decision.names import DEFAULT_CRITERIA
from crplan.errors import ParameterError

#: Planners of the whole body in a scene (crplan.planners.coupled.WHOLE_BODY_PLANNERS;
#: kept here so that --help imports no planner).
SCENE_PLANNERS = ("optimal", "astar", "wear-spreading")


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "plan", help="plan a motion (ga, astar, optimal, optimal-relaxed, pareto, ...)",
        description="Plan each section from its start to its goal (the paper's Algorithm 1) "
        "and add the sections' F. Without --db no wear history is used.")
    add_environment_args(p, sections=True)
    st = p.add_mutually_exclusive_group()
    st.add_argument("--start", type=int_list, help="start index coordinates, e.g. 50,47 "
                    "(default: the robot's pose with --db, else straight up)")
    st.add_argument("--start-steps", type=int_list, help="start as motor steps per section "
                    "s1,s2,s1,s2,... (on the grid of --steps-per-move)")
    p.add_argument("--scene", help="scene file (JSON, SPEC §10: spheres, boxes, cylinders, "
                   "body_radius): plan the whole body around the obstacles in the robot's "
                   "configuration space (sections compose by their frames; planners "
                   f"{', '.join(SCENE_PLANNERS)}); the plan gains collision_free and "
                   "clearance_mm. A coupled robot (--env cc) is planned so by "
                   f"{', '.join(SCENE_PLANNERS)} without --scene too, among no "
                   "obstacles: the same plan and F")
    g = p.add_mutually_exclusive_group(required=True)
    g.add_argument("--goal", type=int_list, help="goal index coordinates, e.g. 3,14")
    g.add_argument("--goal-point", type=point3, help="spatial goal X,Y,Z in mm")
    p.add_argument("--candidates", type=bounded_int(1, MAX_CANDIDATES), default=5,
                   help=f"alternative goal points tried for --goal-point, 1..{MAX_CANDIDATES} "
                   f"(default 5)")
    p.add_argument("--goal-mode", choices=("reach", "soft"), default=None,
                   help="with --goal-point in a whole-body plan (--scene, or --env cc's "
                   "whole-body planners): 'reach' (default) plans to the best "
                   "reachable free configuration, the one whose tip lies nearest the point "
                   "(exact where the point is a configuration's tip; the tip error is "
                   "reported); 'soft' (optimal only) lets any free state end the path, F = "
                   "path cost + accuracy weight x end distance (with the distance weight at "
                   "least the accuracy weight the robot may stay where it is)")
    p.add_argument("--time-limit", type=seconds_up_to(3600), default=None, metavar="S",
                   help="whole-body optimal only: anytime -- a first path fast (weighted A* "
                   "with an inflated heuristic), improved until S seconds (0 < S <= 3600); "
                   "the plan says its bound (1 = the proven optimum, else at most that "
                   "many times the optimal F)")
    add_weight_args(p)
    p.add_argument("--criteria", type=criteria_names, default=DEFAULT_CRITERIA,
                   help=f"criteria by name, one weight each (default {','.join(DEFAULT_CRITERIA)})")
    p.add_argument("--planner", default="astar", help=f"one of {', '.join(PLANNER_NAMES)}")
    p.add_argument("--param", action="append", default=[], metavar="NAME=VALUE",
                   help="planner parameter, e.g. population=100 (repeatable); accepted: "
                   + describe_parameters())
    p.add_argument("--seed", type=bounded_int(0, MAX_SEED), default=1,
                   help=f"random seed 0..{MAX_SEED} (default 1)")
    p.add_argument("--db", help="wear store: plan with the robot's wear")
    p.add_argument("--robot", help="robot name in --db")
    p.add_argument("--execute", action="store_true",
                   help="execute the plan: without --port record it in --db as planned (a dry "
                   "run); with --port drive the robot and record what its encoders measured")
    p.add_argument("--port", type=port_url,
                   help="with --execute: the robot's board (/dev/ttyACM0, sim://, simavr://; "
                   "see 'crplan robot --help')")
    p.add_argument("--plot", help="figure of the sections' environments with the path "
                   "(Fig. 18; with --goal-point also the tip error; with --scene the body "
                   f"among the obstacles): {', '.join(FIGURE_EXTENSIONS)}")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=cmd_plan)


def parse_params(items: list[str]) -> dict[str, object]:
    """``NAME=VALUE`` items: values read as JSON (numbers, true/false, null), else kept as
    text; types and bounds are checked by the application layer."""
    out: dict[str, object] = {}
    for item in items:
        if "=" not in item:
            raise ParameterError(f"planner parameter {item!r}: expected NAME=VALUE")
        k, v = item.split("=", 1)
        key = k.strip().replace("-", "_")
        if not key.isidentifier():
            raise ParameterError(f"planner parameter {item!r}: expected NAME=VALUE with a "
                                 f"name such as population")
        if key in out:
            raise ParameterError(f"planner parameter {key!r} is given twice")
        try:
            out[key] = json.loads(v)
        except (json.JSONDecodeError, RecursionError):
            out[key] = v
    return out


def _plan_and_drive(args: argparse.Namespace, query: Any, plot: Any) -> int:
    """``--execute --port``: everything checked, then the board connected and the robot's
    intents reconciled with its encoders, the plan made from the reconciled pose and wear,
    driven, and recorded as the encoders measured it (exit 1 if the move was aborted)."""
    from crplan.app.board import connect
    from crplan.app.session import Session, plan_motor_steps
    from crplan.wear.store import WearStore

    with Session.open(args.db, args.robot, None, readonly=True) as session:
        session.check(query)  # before the board is touched
    with WearStore.open(args.db) as store:
        driver, executor = connect(args.port, store, args.robot)
        try:
            executor.reconcile()
            with Session.open(args.db, args.robot, None, readonly=True) as session:
                startup = session.warm_up(query)
                result = session.plan(query)
                genv = session.environment
            outcome = executor.execute(result.section_paths(), result.recorded_plan())
        finally:
            driver.close()
    data = {**result.as_dict(), "startup_seconds": startup,
            "environment": genv.sections[0].kind,
            "motor_steps": plan_motor_steps(genv, result),
            "execution": outcome.as_dict()}
    if plot is not None:
        from crplan.plots.environment import plot_paths

        plot_paths(genv, [(result.planner, [s.path for s in result.sections])], plot,
                   title=f"{result.planner}: F = {result.fitness:.2f}",
                   goals=[sec.goal for sec in result.sections],
                   goal_point=result.goal_point)
    lines = plan_lines(result, startup, None) + ["  driven: " + ", ".join(
        f"{k.replace('_', ' ')} {text_value(v)}" for k, v in outcome.as_dict().items())]
    emit(data, args.json, lines)
    return 1 if outcome.aborted else 0


def plan_lines(result: Any, startup: float, report: dict[str, Any] | None) -> list[str]:
    """A plan in text: F (the weighted sum of the criteria, no unit), the plan's own
    time and, apart, the start-up this process paid first; each section's path (long
    ones summarised), criteria with their units and F; for a goal point, the tip's
    error, which the sections' accuracy (to their own goals) does not show."""
    timing = milliseconds(result.seconds)
    if startup > 0:
        timing += f"; start-up {milliseconds(startup)}"
    lines = [f"{result.planner}: F = {result.fitness:.3f} ({timing}), reached the goal: "
             f"{yes_no(result.reached)}"]
    for k, s in enumerate(result.sections):
        crit = criteria_text(s.criteria)
        if report is not None and "accuracy" in s.criteria:
            crit = crit.replace(f"accuracy {s.criteria['accuracy']:.2f} mm",
                                f"accuracy {s.criteria['accuracy']:.2f} mm to its goal "
                                f"{s.goal}")
        lines.append(f"  section {k + 1}: {path_text(s.path)}  [{crit}; F {s.fitness:.3f}]")
    if report is not None:
        lines.append(f"  tip error {report['tip_error']:.3f} mm: the tip at the sections' "
                     f"goals from the goal point "
                     f"({', '.join(f'{v:g}' for v in result.goal_point or [])}) mm")
    return lines


def _start_of_steps(args: argparse.Namespace, env: Any) -> list[int] | None:
    """``--start-steps`` as index coordinates (``None`` without it)."""
    from crplan.geometry.motor_positions import stops_of_steps

    if args.start_steps is None:
        return args.start
    steps = args.start_steps
    if len(steps) != 2 * args.sections:
        raise ParameterError(f"--start-steps {','.join(map(str, steps))}: expected "
                             f"{2 * args.sections} numbers, s1,s2 for each of "
                             f"{args.sections} sections")
    half = env.section.motor_range // 2
    if any(abs(v) > half for v in steps):
        raise ParameterError(f"--start-steps {','.join(map(str, steps))}: expected motor "
                             f"steps within +-{half}")
    return [int(i) for i in stops_of_steps(env, [steps[k:k + 2]
                                                 for k in range(0, len(steps), 2)])]


def _coupled(args: argparse.Namespace) -> bool:
    """Whether the robot's sections are coupled (their workspace composes them by the tip
    frames, ``cc``): then ``optimal`` and ``astar`` plan over its configurations, with or
    without a scene (no scene: no obstacles), one F for one task (docs/decisions.md)."""
    from crplan.geometry.environments import parse_kind, workspace_type

    kind = args.env
    if args.db and args.robot:
        from crplan.wear.store import WearStore

        with WearStore.open(args.db, readonly=True) as store:
            kind = store.robot(args.robot).environment
    try:
        return workspace_type(parse_kind(kind)).composition is not None
    except ParameterError:
        return False  # a bad kind is refused where the environment is built


def cmd_plan_scene(args: argparse.Namespace) -> int:
    """``--scene``: the whole body planned around the obstacles in the product space; with
    ``--db/--robot`` the robot's (from its pose, its wear feeding the criteria), recorded
    with ``--execute`` (a dry run) or driven on the board of ``--port``. A coupled robot
    (:func:`_coupled`) is planned so without a scene too, among no obstacles."""
    from crplan.geometry.scene import MAX_SCENE_BYTES, Scene

    if args.param:
        raise ParameterError("--param does not go with a whole-body plan (--scene, or a "
                             "coupled robot's (--env cc) whole-body planners: they take "
                             "their defaults)")
    plot = check_output_file(args.plot, "plot") if args.plot else None
    if args.planner not in SCENE_PLANNERS:
        raise ParameterError(f"planner {args.planner!r} with --scene: expected one of "
                             f"{', '.join(SCENE_PLANNERS)}")
    if (args.db or args.robot or args.execute) and not (args.db and args.robot):
        raise ParameterError("--db and --robot go together (and --execute needs both)")
    if args.port and not args.execute:
        raise ParameterError(f"--port {args.port!r} drives the robot: it needs --execute")
    if args.db and (args.start is not None or args.start_steps is not None):
        raise ParameterError("--start/--start-steps do not go with --db (plans start at the "
                             "robot's pose)")
    if args.scene is None:  # a coupled robot without obstacles: the same plan and F
        scene = Scene.from_dict({"obstacles": []})
    else:
        check_input_file(args.scene, "scene file", MAX_SCENE_BYTES)
        scene = Scene.load(args.scene)
    weights = weights_from(args, args.criteria)
    plan = {"goal": args.goal, "goal_point": args.goal_point, "weights": weights,
            "criteria": args.criteria, "candidates": args.candidates,
            "goal_mode": args.goal_mode or "reach"}
    if args.time_limit is not None:
        from crplan.planners.whole_body import SearchOptions

        plan["search"] = SearchOptions(time_limit=args.time_limit)
    if args.db:
        result, extra = _robot_plan_among(args, scene, {**plan, "warm_up": True})
    else:
        result, extra = _bare_plan_among(args, scene, plan), {}
    sections = len(result.states[0])
    data = {**result.as_dict(), "environment": result.params["environment"],
            "scene": args.scene, "section_paths": result.section_paths(), **extra}
    where = "no obstacles" if args.scene is None else args.scene
    lines = [f"{result.planner} (whole body, {sections} sections in {where}): "
             f"F = {result.fitness:.3f} ({milliseconds(result.seconds)}, {result.expansions} "
             f"expansions; start-up {milliseconds(result.startup_seconds)}), "
             f"{len(result.states) - 1} moves",
             f"  {criteria_text(result.criteria)}{_bound_text(result)}",
             f"  collision-free {'yes' if result.collision_free else 'NO'}, clearance "
             f"{result.clearance_mm:.2f} mm (every motor step; body radius "
             f"{scene.body_radius:g} mm)"]
    if result.goal_point is not None:
        error = math.dist(result.tips[-1], result.goal_point)
        to = ("" if result.goal is None else
              f", to configuration {','.join(str(i) for i in result.goal)}")
        lines.append(f"  goal point ({', '.join(f'{v:g}' for v in result.goal_point)}) mm: "
                     f"tip error {error:.3f} mm ({result.params['goal_mode']}{to})")
        data["tip_error_mm"] = error
    rows = [f"  {k:3d}: {' '.join(f'{i:6d}' for i in st)}   motor steps "
            + " ".join(f"[{int(a)},{int(b)}]" for a, b in ms)
            for k, (st, ms) in enumerate(zip(result.states, result.motor_steps))]
    if len(rows) > PATH_TEXT_POINTS:  # the whole path is in --json
        rows = rows[:5] + [f"  ... ({len(rows)} configurations; all of them with --json)"] \
            + rows[-5:]
    lines += rows
    if "execution" in extra:
        lines.append("  driven: " + ", ".join(f"{k.replace('_', ' ')} {text_value(v)}"
                                              for k, v in extra["execution"].items()))
    if plot is not None:
        _plot_among(args, scene, result, plot)
    emit(data, args.json, lines)
    if "move_id" in extra and not args.json:
        print(f"recorded as move {extra['move_id']} (a dry run: no board)", file=sys.stderr)
    return 1 if extra.get("execution", {}).get("aborted") else 0


def _bound_text(result: Any) -> str:
    """How far from the optimum a whole-body plan may be (its ``params["bound"]``)."""
    bound = result.params.get("bound")
    runs = result.params.get("anytime")
    if bound is None:
        return ""  # the paper's A*: no bound
    where = (f" (anytime: {len(runs)} of its searches in "
             f"{milliseconds(runs[-1]['seconds'])}, the first path in "
             f"{milliseconds(runs[0]['seconds'])})" if runs else "")
    if bound == 1.0:
        return f"; the proven optimum{where}"
    return f"; F at most {bound:g} x the optimum{where}"


def _plot_among(args: argparse.Namespace, scene: Any, result: Any, plot: Any) -> None:
    """``--plot`` of a whole-body plan: the body among the obstacles at its start and its
    end, and the end tip's path (:func:`crplan.plots.whole_body.plot_whole_body`), on the
    environment it was planned on (the robot's, with ``--db``)."""
    from crplan.geometry.body import Body
    from crplan.plots.whole_body import plot_whole_body

    if args.db:
        from crplan.robot import Robot
        from crplan.wear.store import WearStore

        with WearStore.open(args.db, readonly=True) as store:
            env = Robot(store, args.robot).environment.sections[0]
    else:
        env = environment_spec(args).local()
    plot_whole_body(Body(env, len(result.states[0]), scene), result.states, plot,
                    title=f"{result.planner}: F = {result.fitness:.2f}")


def _bare_plan_among(args: argparse.Namespace, scene: Any, plan: dict[str, Any]) -> Any:
    """A whole-body plan on a bare environment (the command line's)."""
    from crplan.geometry.body import Body
    from crplan.planners.whole_body import check_product_size, plan_whole_body, warm_up

    spec = environment_spec(args)
    spec.check()
    env = spec.local()
    check_product_size(env.n_points, spec.sections)
    start = _start_of_steps(args, env)
    if start is None:
        start = [env.straight_up] * spec.sections
    body = Body(env, spec.sections, scene)
    startup = warm_up(body, args.planner, start, args.goal_point is not None, args.criteria)
    result = plan_whole_body(body, args.planner, start, **plan)
    result.startup_seconds = startup
    return result


def _robot_plan_among(args: argparse.Namespace, scene: Any, plan: dict[str, Any]
                      ) -> tuple[Any, dict[str, Any]]:
    """A robot's whole-body plan: planned, and with ``--execute`` recorded (no port: a
    dry run) or driven through the intent log on ``--port`` (reconciled first, planned
    from the reconciled pose, recorded as the encoders measured it)."""
    from crplan.planners.whole_body import check_product_size
    from crplan.robot import Robot
    from crplan.wear.store import WearStore

    with WearStore.open(args.db, readonly=not args.execute) as store:
        robot = Robot(store, args.robot)
        check_product_size(robot.environment.sections[0].n_points,
                           robot.environment.n_sections)
        if not args.port:
            result = robot.plan_among(scene, args.planner, **plan)
            extra = {"move_id": robot.execute(result)} if args.execute else {}
            return result, extra
        from crplan.app.board import connect

        driver, executor = connect(args.port, store, args.robot)
        try:
            executor.reconcile()
            result = robot.plan_among(scene, args.planner, **plan)
            outcome = executor.execute(result.section_paths(), result.recorded_plan())
        finally:
            driver.close()
    return result, {"execution": outcome.as_dict()}


def cmd_plan(args: argparse.Namespace) -> int:
    from crplan.app.session import PlanQuery, Session, plan_motor_steps

    whole_body = args.scene is not None or (args.planner in SCENE_PLANNERS and
                                            _coupled(args))
    if args.time_limit is not None and not (whole_body and args.planner in (
            "optimal", "wear-spreading")):
        raise ParameterError(f"--time-limit {args.time_limit:g}: goes with a whole-body "
                             f"plan's optimal (--scene, or --env cc), not {args.planner!r} "
                             f"here")
    if args.goal_mode is not None and (not whole_body or args.goal_point is None):
        raise ParameterError(f"--goal-mode {args.goal_mode}: goes with --goal-point and "
                             f"--scene or a coupled robot's (--env cc) whole-body planners "
                             f"(other plans reach their goal)")
    if whole_body:
        return cmd_plan_scene(args)
    if args.start_steps is not None:
        if args.db:
            raise ParameterError("--start-steps does not go with --db (plans start at the "
                                 "robot's pose)")
        args.start = _start_of_steps(args, environment_spec(args).local())
    if (args.db or args.robot or args.execute) and not (args.db and args.robot):
        raise ParameterError("--db and --robot go together (and --execute needs both)")
    if args.port and not args.execute:
        raise ParameterError(f"--port {args.port!r} drives the robot: it needs --execute")
    query = PlanQuery(planner=args.planner, params=parse_params(args.param), goal=args.goal,
                      goal_point=args.goal_point, start=args.start,
                      weights=weights_from(args, args.criteria), seed=args.seed,
                      candidates=args.candidates, criteria=args.criteria)
    plot = check_output_file(args.plot, "plot") if args.plot else None
    if args.port:
        return _plan_and_drive(args, query, plot)
    spec = None if args.db else environment_spec(args)
    # everything is checked before the plan is executed or a file written: a failed
    # command records nothing (and a retried one records once)
    with Session.open(args.db, args.robot, spec, readonly=not args.execute) as session:
        session.check(query)
        startup = session.warm_up(query)
        result = session.plan(query)
        executed = session.execute(result) if args.execute else None
        report = session.goal_report(result)
    genv = session.environment
    data = result.as_dict()
    data["startup_seconds"] = startup
    data["environment"] = genv.sections[0].kind
    data["motor_steps"] = plan_motor_steps(genv, result)
    if report is not None:
        data["reach"] = report["reach"]
        data["goal_outside_workspace"] = report["outside_workspace"]
    if executed is not None:
        data["move_id"] = executed
    if plot is not None:
        from crplan.plots.environment import plot_paths

        plot_paths(genv, [(result.planner, [s.path for s in result.sections])], plot,
                   title=f"{result.planner}: F = {result.fitness:.2f}",
                   goals=[sec.goal for sec in result.sections],
                   goal_point=result.goal_point)
    lines = plan_lines(result, startup, report)
    if report is not None and report["outside_workspace"]:
        print(f"crplan: warning: goal point lies outside the workspace (farther than the "
              f"robot's reach, {report['reach']:g} mm, from its base); the nearest tip "
              f"is {report['tip_error']:.1f} mm away", file=sys.stderr)
    emit(data, args.json, lines)
    if executed is not None and not args.json:
        print(f"recorded as move {executed}", file=sys.stderr)
    return 0
