"""``crplan robot``: drive a board (a real one on a serial port, or a simulated one) and
record in the wear store what its encoders measured.

``crplan robot demo --board python ...`` boots the Python board, homes, plans, executes,
records, shuts the board down and prints what happened (see README, "Driving the robot").
"""

from __future__ import annotations

import argparse
from typing import TYPE_CHECKING, Any

from crplan.app.catalog import PLANNER_NAMES
from crplan.cli.common import (
    add_environment_args,
    add_weight_args,
    emit,
    environment_spec,
    int_list,
    port_url,
    seconds_up_to,
    weights_from,
)
from crplan.errors import ParameterError

if TYPE_CHECKING:
    from crplan.hardware.driver import BoardDriver
    from crplan.hardware.execution import Executor
    from crplan.wear.store import WearStore

BOARDS = ("python", "firmware")
#: The longest joystick session ``robot manual`` runs (an hour).
MAX_MANUAL_SECONDS = 3600.0


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("robot", help="drive a board: status, home, clear, stop, jog, manual, "
                       "execute, demo",
                       description="Drive the robot's board over its port and record what "
                       "the encoders measured in the wear store.")
    rsub = p.add_subparsers(dest="robot_command", required=True, metavar="ACTION")
    for name, helptext in (("status", "connect, reconcile open intents, print the board's "
                            "state beside the store's (exit 1 where they disagree)"),
                           ("home", "read the absolute encoders into the board's counts"),
                           ("clear", "home, then clear a latched alarm or a stop"),
                           ("stop", "emergency stop: halt now, drop the queue"),
                           ("sync", "take the encoders as the truth: the store's pose and "
                            "motor positions set to theirs, the difference logged")):
        q = rsub.add_parser(name, help=helptext, description=helptext)
        _port_args(q, port_required=True)
        q.set_defaults(func=cmd_board)
    q = rsub.add_parser("jog", help="turn one motor by some steps (recorded as a manual move)",
                        description="Turn one motor by some steps, off the grid; recorded with "
                        "its steps as the encoders measured them.")
    _port_args(q, port_required=True)
    q.add_argument("--section", type=int, required=True, help="section, from 1")
    q.add_argument("--motor", type=int, required=True, choices=(1, 2), help="motor, 1 or 2")
    q.add_argument("--steps", type=int, required=True, help="signed steps")
    q.set_defaults(func=cmd_jog)
    q = rsub.add_parser("manual", help="joystick mode for some seconds; manual moves recorded",
                        description="Let the joysticks move the motors for --seconds; every "
                        "manual move the board reports is recorded with its steps.")
    _port_args(q, port_required=True)
    q.add_argument("--seconds", type=seconds_up_to(MAX_MANUAL_SECONDS), default=30.0,
                   help=f"how long, more than 0 and at most {MAX_MANUAL_SECONDS:g} s "
                   f"(default 30)")
    q.set_defaults(func=cmd_manual)
    q = rsub.add_parser("execute", help="plan from the robot's pose, drive the board, record",
                        description="Plan from the robot's pose, drive the board along the "
                        "plan and record the move as the encoders measured it.")
    _port_args(q, port_required=True)
    _plan_args(q)
    q.set_defaults(func=cmd_execute)
    q = rsub.add_parser("demo", help="boot a simulated board, plan, execute, record, report",
                        description="Boot a simulated board (python: in this process), home, "
                        "plan, execute, record, shut the board down, print the outcome.")
    q.add_argument("--board", choices=BOARDS, default="python")
    _port_args(q, port_required=False)
    add_environment_args(q, sections=True)
    q.add_argument("--start", type=int_list, required=True, help="start indices, e.g. 50,47")
    _plan_args(q)
    q.add_argument("--fault", action="append", default=[], metavar="SPEC",
                   help="uart-corrupt=P, uart-drop=P, lost-steps=SECTION:MOTOR:K:N, reset=K, "
                   "encoder-misread=SECTION:MOTOR:K, host-kill=K (repeatable: lost-steps "
                   "and encoder-misread once per motor and activation, the others once)")
    q.set_defaults(func=cmd_demo)


def _port_args(p: argparse.ArgumentParser, port_required: bool) -> None:
    p.add_argument("--port", required=port_required, type=port_url,
                   help="/dev/ttyACM0, sim://[?state=FILE&seed=S&FAULT=V] (Python board)")
    p.add_argument("--db", required=True, help="wear store")
    p.add_argument("--robot", required=True, help="robot name in --db")
    p.add_argument("--json", action="store_true")


def _plan_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--goal", type=int_list, required=True, help="goal indices, e.g. 3,14")
    add_weight_args(p)
    p.add_argument("--planner", default="astar", help=f"one of {', '.join(PLANNER_NAMES)}")
    p.add_argument("--seed", type=int, default=1, help="random seed (default 1)")


def _connect(url: str, store: WearStore, robot: str, start: list[int] | None = None,
             driver: BoardDriver | None = None) -> tuple[BoardDriver, Executor]:
    """The board connected and an executor of the robot (:func:`crplan.app.board.connect`)."""
    from crplan.app.board import connect

    return connect(url, store, robot, start, driver)


def _executed_twice(first: dict[str, Any] | None, last: dict[str, Any] | None) -> int:
    """Activations the board started more than once between two harness counts (the
    Python board counts them per activation id; the simavr harness cannot)."""
    if not first or not last or "executions" not in last:
        return 0
    return sum(max(0, c - first["executions"].get(act, 0) - 1)
               for act, c in last["executions"].items())


def _split(values: list[int], sections: int) -> list[list[int]]:
    return [values[2 * k:2 * k + 2] for k in range(sections)]


def cmd_board(args: argparse.Namespace) -> int:
    """status, home, clear, stop, sync: what the board and the store say, side by side
    (exit 1 where they disagree, sync excepted: it makes them agree)."""
    from crplan.wear.store import WearStore

    with WearStore.open(args.db) as store:
        driver, executor = _connect(args.port, store, args.robot)
        synced = None
        try:
            if args.robot_command in ("home", "clear"):
                driver.home()
            if args.robot_command == "clear":
                driver.clear()
            if args.robot_command == "stop":
                driver.stop()
            if args.robot_command == "sync":
                synced = executor.sync()
            reconciled = executor.reconcile() if args.robot_command != "stop" else []
            status = driver.status()
        finally:
            driver.close()
        sections = store.robot(args.robot).sections
        mismatch = executor.mismatch(status["encoders"])
        board = {k: v for k, v in status.items() if k not in ("encoders", "positions")}
        data = {"robot": args.robot, "reconciled": reconciled,
                "pose": list(store.robot(args.robot).pose),
                "recorded_positions": _split(executor.recorded_positions(), sections),
                "encoders": _split(executor.mine(status["encoders"]), sections),
                "board_counts": _split(status["positions"][:2 * sections], sections),
                "in_sync": mismatch is None, "mismatch": mismatch,
                "motor_steps": store.motor_steps(args.robot).tolist(), "board": board}
        if synced is not None:
            data["sync"] = synced
    lines = [f"robot {args.robot}: pose {data['pose']} (store), motor positions "
             f"{data['recorded_positions']} steps (store), encoders {data['encoders']} steps "
             f"(board): {'in sync' if mismatch is None else 'NOT in sync'}",
             f"motor totals {data['motor_steps']} steps; board: " + ", ".join(
                 f"{k} {v}" for k, v in board.items())]
    if reconciled:
        lines.append(f"reconciled intents {reconciled}")
    if synced is not None:
        lines.append("sync: " + (f"pose {synced['from_pose']} -> {synced['pose']}, positions "
                                 f"{synced['from_positions']} -> {synced['positions']} steps "
                                 f"(move {synced['move']})" if synced["synced"]
                                 else "already in sync, nothing recorded"))
    emit(data, args.json, lines)
    if mismatch is not None:
        import sys

        print(f"crplan: {mismatch}", file=sys.stderr)
        return 1
    return 0


def _query(args: argparse.Namespace) -> Any:
    from crplan.app.session import PlanQuery

    return PlanQuery(planner=args.planner, goal=args.goal, weights=weights_from(args),
                     seed=args.seed)


def _check_plan(args: argparse.Namespace) -> None:
    """The plan's options checked against the robot before the board or the store is
    touched (a bad goal or planner writes nothing, not even a reconciliation)."""
    from crplan.app.session import Session

    with Session.of_robot(args.db, args.robot, readonly=True) as session:
        session.check(_query(args))


def _plan_and_execute(args: argparse.Namespace, executor: Executor) -> dict[str, Any]:
    """Plan from the robot's pose (with its wear), then execute and record."""
    from crplan.app.session import Session

    with Session.of_robot(args.db, args.robot, readonly=True) as session:
        result = session.plan(_query(args))
    paths = result.section_paths()
    outcome = executor.execute(paths, result.recorded_plan())
    return {"paths": paths, "reached": result.reached, "outcome": outcome}


def cmd_jog(args: argparse.Namespace) -> int:
    from crplan.wear.store import WearStore

    with WearStore.open(args.db) as store:
        sections = store.robot(args.robot).sections
        if not 1 <= args.section <= sections:
            raise ParameterError(f"--section {args.section}: robot {args.robot!r} has "
                                 f"sections 1..{sections}")
        if args.steps == 0:
            raise ParameterError("--steps 0: expected a non-zero number of steps")
        driver, executor = _connect(args.port, store, args.robot)
        try:
            executor.reconcile()
            outcome = executor.jog(2 * (args.section - 1) + args.motor - 1, args.steps)
        finally:
            driver.close()
    emit(outcome.as_dict(), args.json, [f"{k}: {v}" for k, v in outcome.as_dict().items()])
    return 0 if not outcome.aborted else 1


def cmd_manual(args: argparse.Namespace) -> int:
    from crplan.wear.store import WearStore

    with WearStore.open(args.db) as store:
        driver, executor = _connect(args.port, store, args.robot)
        try:
            executor.reconcile()
            if not driver.status()["homed"]:
                driver.home()
            executor.check_sync(driver.status()["encoders"])  # the invariant, as everywhere
            driver.checked("MANUAL_MODE", on=1)
            recorded = 0
            end = driver.port.now() + args.seconds
            while driver.port.now() < end:
                driver.pump(0.05)
                recorded += executor.record_manual()
            driver.checked("MANUAL_MODE", on=0)
            status = driver.wait_idle()
            driver.flush()
            recorded += executor.record_manual()
        finally:
            driver.close()
        data = {"manual_moves": recorded, "encoders": status["encoders"],
                "motor_steps": store.motor_steps(args.robot).tolist()}
    emit(data, args.json, [f"{k}: {v}" for k, v in data.items()])
    return 0


def cmd_execute(args: argparse.Namespace) -> int:
    from crplan.wear.store import WearStore

    _check_plan(args)
    with WearStore.open(args.db) as store:
        driver, executor = _connect(args.port, store, args.robot)
        try:
            executor.reconcile()
            done = _plan_and_execute(args, executor)
        finally:
            driver.close()
    data = {"paths": done["paths"], **done["outcome"].as_dict()}
    emit(data, args.json, [f"{k}: {v}" for k, v in data.items()])
    return 0 if not done["outcome"].aborted else 1


def cmd_demo(args: argparse.Namespace) -> int:
    """Why this long: the demo's contract is one JSON object assembled from the store,
    the plan, the board and the simulated machine; each field is one or two lines."""
    from crplan.app.session import PlanQuery, Session
    from crplan.app.validate import check_robot_name
    from crplan.hardware.driver import BoardDriver
    from crplan.hardware.execution import Executor, Progress, grid_positions, plan_edges
    from crplan.hardware.faults import parse_faults
    from crplan.hardware.ports import check_port_url, open_port, simulated
    from crplan.robot import Robot
    from crplan.wear.store import WearStore

    # everything checked before the store, the robot or the board is touched
    faults = parse_faults(args.fault)
    check_robot_name(args.robot)
    spec = environment_spec(args)
    Executor.check_sections(args.robot, spec.sections)
    genv = spec.build(motor_states=True)  # as the robot will be planned
    with Session(genv) as bare:
        bare.check(PlanQuery(planner=args.planner, goal=args.goal, start=args.start,
                             weights=weights_from(args), seed=args.seed))
    url = args.port or (f"sim://demo?seed={args.seed}" if args.board == "python"
                        else f"simavr://?seed={args.seed}")
    if faults.host_kill is not None and "state=" not in url:
        raise ParameterError(f"--fault host-kill={faults.host_kill}: the killed host's move "
                             f"can only be recovered on a board that outlives it: give "
                             f"--port 'sim://?state=FILE' (python) or 'simavr://?state=PATH' "
                             f"(firmware)")
    if faults.specs() and not simulated(url):
        raise ParameterError(f"--fault {args.fault[0]!r}: only a simulated board (sim://, "
                             f"simavr://) injects faults; --port {url!r} is not one")
    url += ("&" if "?" in url else "?") + "&".join(faults.specs()) if faults.specs() else ""
    check_port_url(url)  # the URL's faults beside --fault's, its values: before anything
    envs = [Robot.section_graph(env) for env in genv.sections]
    start = [x for p in grid_positions(envs, args.start)[0:1] for x in p]  # the others at 0
    driver = BoardDriver(open_port(url, start))
    try:
        driver.connect()
        store = WearStore.create(args.db)
    except BaseException:
        driver.close()
        raise
    with store:
        if args.robot not in [r.name for r in store.robots()]:
            store.add_robot(args.robot, genv.sections[0], genv.n_sections, genv.composition,
                            pose=args.start)
        pose = store.robot(args.robot).pose
        if list(pose) != list(args.start):
            driver.close()
            raise ParameterError(f"--start {args.start}: robot {args.robot!r} is at "
                                 f"{list(pose)} in {args.db!r}")
        driver, executor = _connect(url, store, args.robot, driver=driver)
        envs = executor.envs
        counts = getattr(driver.port, "harness_counts", None)
        try:
            driver.home()
            executor.reconcile()
            first = counts() if counts else None
            before = store.motor_steps(args.robot)
            done = _plan_and_execute(args, executor)
            final = driver.status()
            last = counts() if counts else None
        finally:
            driver.close()
        outcome = done["outcome"]
        edges = plan_edges(envs, done["paths"])
        n = len(envs)
        data = {
            "board": args.board,
            "moves_planned": outcome.activations,
            "moves_executed": outcome.completed_activations,
            "moves_aborted": int(outcome.aborted),
            "planned_steps": Progress(len(edges)).steps(edges, n).tolist(),
            "pulses": None if not (first and last) else _split(
                [a - b for a, b in zip(last["pulses"], first["pulses"])], n),
            "encoders": _split(final["encoders"], n),
            "recorded_steps": (store.motor_steps(args.robot) - before).tolist(),
            "alarms": outcome.alarms,
            "resends": driver.link.resends + final["board_resends"],
            "duplicates": driver.duplicates + _executed_twice(first, last),
            "paths": done["paths"], "reason": outcome.reason,
        }
    emit(data, args.json, [f"{k}: {v}" for k, v in data.items()])
    return 1 if outcome.aborted else 0
