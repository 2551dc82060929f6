"""``crplan env``: inspect local and global environments."""

from __future__ import annotations

import argparse
import sys
from typing import Any

from crplan.app.validate import (
    FIGURE_EXTENSIONS,
    MAX_NEIGHBOURS,
    NEAREST_MAX_BYTES,
    check_nearest,
    check_output_file,
)
from crplan.cli.common import (
    add_environment_args,
    bounded_int,
    emit,
    environment_from,
    global_environment_from,
    int_list,
    point3,
    text_value,
)
from crplan.errors import ParameterError


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("env", help="inspect environments (info, show, check-path, tip, "
                       "nearest, plot)", description="Inspect local and global environments.")
    s = p.add_subparsers(dest="env_command", required=True, metavar="COMMAND")

    q = s.add_parser("info", help="points, edges and classes of a local environment")
    add_environment_args(q)
    q.add_argument("--json", action="store_true", help="print JSON")
    q.set_defaults(func=cmd_info)

    q = s.add_parser("show", help="one point: position, motor coordinates, class, neighbours")
    add_environment_args(q)
    q.add_argument("--index", type=int, required=True, help="point index")
    q.add_argument("--json", action="store_true")
    q.set_defaults(func=cmd_show)

    q = s.add_parser("check-path", help="is a path valid (each step joins neighbours)? "
                     "exit 0 valid, 1 invalid, 2 bad input")
    add_environment_args(q)
    q.add_argument("--path", type=int_list, required=True, help="indices, e.g. 50,72,79")
    q.add_argument("--json", action="store_true")
    q.set_defaults(func=cmd_check_path)

    q = s.add_parser("tip", help="tip position of a multi-section robot")
    add_environment_args(q, sections=True)
    q.add_argument("--index", type=int_list, required=True,
                   help="index coordinates, one per section, e.g. 50,47,30,30")
    q.add_argument("--json", action="store_true")
    q.set_defaults(func=cmd_tip)

    q = s.add_parser("nearest", help="index coordinates whose tips are nearest to a point")
    add_environment_args(q, sections=True)
    q.add_argument("--point", type=point3, required=True, help="X,Y,Z in mm")
    q.add_argument("--k", type=bounded_int(1, MAX_NEIGHBOURS), default=5,
                   help=f"how many candidates, 1..{MAX_NEIGHBOURS} (default 5); the search "
                   f"is refused before it starts if it would need more than "
                   f"{NEAREST_MAX_BYTES // 2**30} GiB")
    q.add_argument("--json", action="store_true")
    q.set_defaults(func=cmd_nearest)

    q = s.add_parser("compare-models", help="rigid-rod tips against the constant-curvature "
                     "model's at the same motor positions (mm)",
                     description="For every motor-position pair of a rigid-rod environment "
                     "(Environment 1: both families; 2: every point), the distance in mm "
                     "between its tip and the constant-curvature tip (--env cc's model, SPEC "
                     "section 10) at the same motor positions; the largest five listed.")
    add_environment_args(q)
    q.add_argument("--json", action="store_true")
    q.add_argument("--figure", metavar="PATH",
                   help="also draw the tips joined per pair, coloured by distance, and a "
                   f"histogram of the distances: {', '.join(FIGURE_EXTENSIONS)}")
    q.set_defaults(func=cmd_compare_models)

    q = s.add_parser("plot", help="3D figure of an environment (Fig. 7/8) or, with "
                     "--sections 2 --index N, of a 2-section global environment (Fig. 9)")
    add_environment_args(q, sections=True)
    q.set_defaults(sections=1)
    q.add_argument("--index", type=int, help="lower section's index for the global figure")
    q.add_argument("--out", required=True,
                   help=f"figure file to write: {', '.join(FIGURE_EXTENSIONS)}")
    q.set_defaults(func=cmd_plot)


def cmd_info(args: argparse.Namespace) -> int:
    env = environment_from(args)
    info = env.info()
    if "single_path" in info:  # the paper's environments: their classes as the paper names them
        classes = (f"multi-path {info['multi_path']}, single-path motor 1 first "
                   f"{info['single_path']['motor1_first']}, motor 2 first "
                   f"{info['single_path']['motor2_first']}")
    else:
        classes = ", ".join(f"{name} {n}" for name, n in env.class_counts().items())
    text = (f"Environment {env.kind} ({env.name}), steps per move {env.section.steps_per_move}: "
            f"{info['points']} points, {info['edges']} edges; {classes}; "
            f"straight up = {info['straight_up']}")
    emit(info, args.json, text)
    return 0


def cmd_compare_models(args: argparse.Namespace) -> int:
    from crplan.geometry.constant_curvature import compare_models

    if args.figure is not None:
        check_output_file(args.figure, "figure")
    env = environment_from(args)
    result = compare_models(env)
    if args.figure is not None:
        from crplan.plots.models import plot_model_comparison

        result["figure"] = str(plot_model_comparison(env, args.figure))
        print(result["figure"], file=sys.stderr)
    lines = [f"Environment {result['environment']} against constant curvature, "
             f"{result['pairs']} motor-position pairs: mean {result['mean_mm']:.1f} mm, "
             f"median {result['median_mm']:.1f} mm, max {result['max_mm']:.1f} mm"]
    lines += [f"  motors {r['motor_steps']} steps: {r['distance_mm']:.1f} mm"
              for r in result["largest"]]
    emit(result, args.json, lines)
    return 0


def cmd_show(args: argparse.Namespace) -> int:
    env = environment_from(args)
    i = env.check_index(args.index)
    indptr, nbr, eid = env.adjacency
    data: dict[str, Any] = {
        "environment": env.kind,
        "index": i,
        "point": [float(v) for v in env.points[i]],
        "motor_coordinates": env.motor_coordinates(i),
        "class": env.class_names[int(env.point_class[i])],
        "neighbours": [
            {"index": int(n), "motor": int(env.edge_motor[e]), "steps": int(env.edge_steps[e])}
            for n, e in zip(nbr[indptr[i]:indptr[i + 1]], eid[indptr[i]:indptr[i + 1]])
        ],
    }
    text = [f"point {i}: ({', '.join(f'{v:.3f}' for v in data['point'])}) mm, "
            f"class {data['class']}, motor coordinates (moves of "
            f"{env.section.steps_per_move} steps) " + ", ".join(
                f"{k} {text_value(v)}" for k, v in data["motor_coordinates"].items()
                if v is not None),
            "neighbours: " + ", ".join(f"{n['index']} (motor {n['motor']}, {n['steps']} steps)"
                                       for n in data["neighbours"])]
    emit(data, args.json, text)
    return 0


def cmd_check_path(args: argparse.Namespace) -> int:
    env = environment_from(args)
    bad = env.first_invalid_step(args.path)
    data = {"valid": bad is None, "first_invalid_step": None if bad is None else list(bad)}
    emit(data, args.json, "valid" if bad is None else
         f"invalid: {bad[0]} -> {bad[1]} are not neighbours")
    return 0 if bad is None else 1


def cmd_tip(args: argparse.Namespace) -> int:
    genv = global_environment_from(args)
    tip = genv.tip(args.index)
    emit({"tip": [float(v) for v in tip]}, args.json,
         "tip: (" + ", ".join(f"{v:.3f}" for v in tip) + ") mm")
    return 0


def cmd_nearest(args: argparse.Namespace) -> int:
    genv = global_environment_from(args)
    check_nearest(genv, args.k)
    found = genv.nearest(args.point, args.k)
    data = {"candidates": [{"index": list(i), "tip": [float(v) for v in t], "error": e}
                           for i, t, e in found]}
    emit(data, args.json, [f"{list(i)}: error {e:.3f} mm" for i, _, e in found])
    return 0


def cmd_plot(args: argparse.Namespace) -> int:
    from crplan.plots.environment import plot_environment, plot_global_environment

    check_output_file(args.out, "out")
    if args.sections == 1 or args.index is None:
        if args.index is not None:
            raise ParameterError("--index needs --sections 2 (the Fig. 9 global view)")
        out = plot_environment(environment_from(args), args.out)
    else:
        if args.sections != 2:
            raise ParameterError(f"sections {args.sections}: the global figure draws 2 sections")
        genv = global_environment_from(args)
        genv.sections[0].check_index(args.index)
        out = plot_global_environment(genv, args.index, args.out)
    print(out, file=sys.stderr)
    return 0
