"""``crplan wear``: the SQLite wear store."""

from __future__ import annotations

import argparse
import csv
import io

from crplan.app.validate import ROBOT_NAME_RULE
from crplan.cli.common import add_environment_args, bounded_int, emit, environment_spec, robot_name
from crplan.errors import ParameterError

#: The most segments ``wear show --top`` lists.
MAX_TOP = 100_000


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("wear", help="wear store: init, show, export, reset",
                       description="The SQLite wear store: motors' steps, segments' "
                       "traversals and the log of executed moves.")
    s = p.add_subparsers(dest="wear_command", required=True, metavar="COMMAND")

    q = s.add_parser("init", help="create the store (if needed) and add a robot",
                     description="Create the wear store if the file does not exist (an "
                     "existing file must be a crplan wear store; anything else is refused "
                     "and left unchanged) and add a robot at straight up.")
    q.add_argument("--db", required=True)
    q.add_argument("--robot", required=True, type=robot_name,
                   help=f"the new robot's name: {ROBOT_NAME_RULE}")
    add_environment_args(q, sections=True)
    q.set_defaults(func=cmd_init)

    q = s.add_parser("show", help="a robot's motors, most-worn segments, moves and pose")
    q.add_argument("--db", required=True)
    q.add_argument("--robot", required=True)
    t = q.add_mutually_exclusive_group()
    t.add_argument("--top", type=bounded_int(0, MAX_TOP), default=10,
                   help=f"how many of the most-traversed segments, 0..{MAX_TOP} (default 10; "
                   f"the text says how many it leaves out)")
    t.add_argument("--all", action="store_true", help="every traversed segment")
    q.add_argument("--json", action="store_true")
    q.set_defaults(func=cmd_show)

    q = s.add_parser("export", help="the whole store as JSON or CSV (moves)")
    q.add_argument("--db", required=True)
    q.add_argument("--format", choices=("json", "csv"), default="json")
    q.set_defaults(func=cmd_export)

    q = s.add_parser("reset", help="forget a robot's history (pose back to straight up)")
    q.add_argument("--db", required=True)
    q.add_argument("--robot", required=True)
    q.add_argument("--yes", action="store_true", help="do it (required)")
    q.set_defaults(func=cmd_reset)


def cmd_init(args: argparse.Namespace) -> int:
    from crplan.app.session import Fleet

    Fleet(args.db).add_robot(args.robot, environment_spec(args))
    print(f"robot {args.robot!r} added to {args.db}")
    return 0


def cmd_show(args: argparse.Namespace) -> int:
    from crplan.wear.store import SQLITE_MAX_INT, WearStore

    with WearStore.open(args.db, readonly=True) as store:
        r = store.robot(args.robot)
        steps = store.motor_steps(args.robot)
        worn = store.top_segments(args.robot, SQLITE_MAX_INT)
        shown = worn if args.all else worn[:args.top]
        data = {
            "robot": r.name, "environment": r.environment, "sections": r.sections,
            "steps_per_move": r.steps_per_move, "pose": list(r.pose),
            "motor_steps": steps.tolist(), "moves": store.move_count(args.robot),
            "top_segments": shown, "segments_traversed": len(worn),
        }
    lines = [f"robot {r.name}: Environment {r.environment}, {r.sections} sections, pose "
             f"{list(r.pose)}, {data['moves']} moves"]
    for k, row in enumerate(steps):
        lines.append(f"  section {k + 1}: " + ", ".join(
            f"motor {m + 1} {n} steps" for m, n in enumerate(row)))
    lines.append(f"  segments traversed: {len(worn)}" + (
        f"; the {len(shown)} most traversed (--all lists every one):" if len(shown) < len(worn)
        else ":" if worn else ""))
    lines += [f"  segment s{t['section']} {t['u']}-{t['v']}: {t['traversals']} traversals"
              for t in shown]
    emit(data, args.json, lines)
    return 0


def cmd_export(args: argparse.Namespace) -> int:
    from crplan.wear.store import WearStore

    with WearStore.open(args.db, readonly=True) as store:
        data = store.export()
    if args.format == "json":
        emit(data, True)
        return 0
    buf = io.StringIO()
    w = csv.writer(buf)
    w.writerow(["robot", "move", "utc", "planner", "fitness", "weights", "paths", "motor_steps"])
    for r in data["robots"]:
        for m in r["moves"]:
            w.writerow([r["name"], m["id"], m["utc"], m["planner"], m["fitness"],
                        " ".join(map(str, m["weights"])),
                        "|".join(",".join(map(str, p)) for p in m["paths"]),
                        "|".join(",".join(map(str, s)) for s in m["motor_steps"])])
    print(buf.getvalue(), end="")
    return 0


def cmd_reset(args: argparse.Namespace) -> int:
    if not args.yes:
        raise ParameterError("reset forgets all of the robot's history: add --yes to confirm")
    from crplan.wear.store import WearStore

    with WearStore.open(args.db) as store:
        store.reset(args.robot)
    print(f"robot {args.robot!r} reset")
    return 0
