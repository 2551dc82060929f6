"""``crplan view`` and ``crplan serve``: see environments, paths and wear in a browser."""

from __future__ import annotations

import argparse
import sys
from typing import Any

from crplan.cli.common import add_environment_args, global_environment_from, int_list, port_url
from crplan.errors import ParameterError


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("view", help="write a self-contained interactive 3D view (HTML)",
                       description="Points coloured by class, arcs, the robot's rods, planned "
                       "paths (toggle them in the legend) and segment wear; hover a point for "
                       "its index, motor coordinates, class and wear. No network needed.")
    add_environment_args(p, sections=True)
    p.add_argument("--index", type=int_list, help="pose: index coordinates of the rods")
    p.add_argument("--plan", action="append", default=[], metavar="FILE.json",
                   help="a plan from 'crplan plan --json' (repeatable); with --scene, a "
                   "whole-body plan from 'crplan plan --scene F --json'")
    p.add_argument("--scene", metavar="FILE.json",
                   help="a scene file (obstacles, body radius): draw the obstacles and the "
                   "robot's body, and each --plan's body along its path (a slider)")
    p.add_argument("--db", help="wear store: use a robot's environment, pose and wear")
    p.add_argument("--robot", help="robot name in --db")
    p.add_argument("--out", required=True, help="HTML file to write (.html)")
    p.set_defaults(func=cmd_view)

    q = sub.add_parser("serve", help="local web app: judgements, plans, execute",
                       description="A local web app on the wear store: set AHP judgements, "
                       "click a goal, compare ga, astar and optimal, execute one.")
    q.add_argument("--host", default="127.0.0.1", help="bind address (default loopback)")
    q.add_argument("--port", type=int, default=8765)
    q.add_argument("--db", default="crplan-fleet.db", help="wear store (created if missing)")
    q.add_argument("--board", metavar="URL", type=port_url,
                   help="the robot's board (/dev/ttyACM0, sim://, simavr://): the page shows "
                   "its encoders live; checked at start (a simulated board's URL whole, a "
                   "device's path to exist), before the store is made or a port listens")
    q.set_defaults(func=cmd_serve)


def cmd_view(args: argparse.Namespace) -> int:
    from crplan.app.validate import check_output_file
    from crplan.web.static import load_plans, write_view

    check_output_file(args.out, "out", (".html", ".htm"))
    wear = None
    pose = args.index
    if args.db or args.robot:
        if not (args.db and args.robot):
            raise ParameterError("--db and --robot go together")
        from crplan.app.session import Session

        with Session.of_robot(args.db, args.robot, readonly=True) as session:
            genv = session.environment
            wear = session.segment_traversals()
            pose = pose or list(session.start)
    else:
        genv = global_environment_from(args)
    if pose is not None:
        genv.check_index_coordinates(pose)
    if args.scene is not None:
        return _view_scene(args, genv, pose)
    plans = load_plans(args.plan, genv)
    out = write_view(args.out, genv, pose, plans, wear,
                     f"Environment {genv.sections[0].kind}, {genv.n_sections} sections")
    print(out, file=sys.stderr)
    return 0


def _view_scene(args: argparse.Namespace, genv: Any, pose: Any) -> int:
    """``crplan view --scene F``: the body among the obstacles, plans animated."""
    from crplan.app.validate import check_input_file
    from crplan.geometry.body import Body
    from crplan.geometry.scene import MAX_SCENE_BYTES, Scene
    from crplan.web.scene_view import check_view_size, load_body_plans, scene_figure
    from crplan.web.static import write_figure

    check_input_file(args.scene, "scene file", MAX_SCENE_BYTES)
    scene = Scene.load(args.scene)
    check_view_size(genv.sections[0])
    body = Body(genv.sections[0], genv.n_sections, scene)
    plans = load_body_plans(args.plan, body)
    title = (f"Environment {genv.sections[0].kind}, {genv.n_sections} sections among "
             f"{scene.n_obstacles} obstacle{'' if scene.n_obstacles == 1 else 's'} "
             f"(body radius {scene.body_radius:g} mm)")
    out = write_figure(args.out, scene_figure(body, plans, pose, title), title)
    print(out, file=sys.stderr)
    return 0


def cmd_serve(args: argparse.Namespace) -> int:
    from pathlib import Path

    from crplan.app.session import Fleet
    from crplan.app.validate import check_regular_or_absent
    from crplan.wear.store import WearStore
    from crplan.web.server import listen, serve

    if not 0 < args.port < 65536:
        raise ParameterError(f"port {args.port}: expected 1..65535")
    if not args.host.strip():
        raise ParameterError(f"--host {args.host!r}: expected an address to listen on, e.g. "
                             f"127.0.0.1 (loopback) or 0.0.0.0 (every interface, on purpose)")
    check_regular_or_absent(args.db, "--db")
    if args.board is not None:
        from crplan.hardware.ports import check_port_url

        check_port_url(args.board)  # a bad URL was every /api/live's 500
    if Path(args.db).exists():  # a foreign or newer file is refused here, unchanged
        WearStore.open(args.db, readonly=True).close()
    sock = listen(args.host, args.port)  # a port in use: refused before the store is made
    try:
        Fleet.create(args.db).close()
    except BaseException:
        sock.close()
        raise
    print(f"crplan serving on http://{args.host}:{args.port}/ (wear store {args.db})",
          file=sys.stderr)
    serve(args.db, args.host, args.port, args.board, sock=sock)
    return 0
