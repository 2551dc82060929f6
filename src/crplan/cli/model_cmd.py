"""``crplan model``: the robot's mechanics (SPEC §11): solve one shape, compare models."""

from __future__ import annotations

import argparse
import sys
from typing import Any

from crplan.cli.common import bounded_int, emit, float_list, int_list
from crplan.mechanics import MODEL_NAMES

_ROBOT_HELP = "a robot description's JSON file, or a shipped robot: prototype, tdcr-example"


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("model", help="the robot's mechanics: Cosserat rod, constant "
                       "curvature (solve, compare)",
                       description="Shapes of a tendon-driven robot under tendon forces or "
                       "motor steps (SPEC section 11).")
    s = p.add_subparsers(dest="model_command", required=True, metavar="COMMAND")

    q = s.add_parser("solve", help="the shape under tendon forces or motor steps",
                     description="Exit 0: solved; 1: the solver did not converge (the "
                     "result says converged false and its residual); 2: bad input.")
    q.add_argument("--robot", required=True, help=_ROBOT_HELP)
    q.add_argument("--model", default="cosserat", help=f"{', '.join(MODEL_NAMES)} "
                   f"(default cosserat)")
    how = q.add_mutually_exclusive_group(required=True)
    how.add_argument("--tendon-forces", type=float_list, metavar="F1,...",
                     help="one tension per tendon (N), sections' tendons in order")
    how.add_argument("--motor-steps", type=int_list, metavar="S1,...",
                     help="one position per motor (steps from straight up)")
    q.add_argument("--tip-force", type=float_list, metavar="FX,FY,FZ",
                   help="force at the tip, base frame (N)")
    q.add_argument("--tip-moment", type=float_list, metavar="MX,MY,MZ",
                   help="moment at the tip, base frame (N mm)")
    q.add_argument("--gravity", action="store_true",
                   help="the backbone's and disks' weight (the description's gravity_m_s2)")
    q.add_argument("--payload-g", type=float, default=0.0,
                   help="a mass at the tip (g), weighing with --gravity")
    q.add_argument("--json", action="store_true")
    q.set_defaults(func=cmd_solve)

    q = s.add_parser("compare", help="models' tips over a section's motor grid (mm)",
                     description="At every motor-position pair of one section (the other "
                     "motors at 0), the distance between the first model's tip and each "
                     "other model's (mm): mean, max and where.")
    q.add_argument("--robot", required=True, help=_ROBOT_HELP)
    q.add_argument("--models", default="cosserat,cc",
                   help=f"comma-separated, the first is the reference: {', '.join(MODEL_NAMES)}")
    q.add_argument("--gravity", action="store_true")
    q.add_argument("--payload-g", type=float, default=0.0, help="a mass at the tip (g)")
    q.add_argument("--section", type=bounded_int(1), default=1,
                   help="the section whose motors span the grid (default 1)")
    q.add_argument("--steps-per-move", type=bounded_int(1), default=70,
                   help="the grid's spacing in motor steps (default 70)")
    q.add_argument("--json", action="store_true")
    q.add_argument("--figure", metavar="PATH", help="also draw the tips and the distances")
    q.add_argument("--no-progress", action="store_true", help="no progress bar (stderr)")
    q.add_argument("--no-cache", action="store_true",
                   help="compute afresh (results are kept on disk, keyed by every input "
                   "and crplan's source)")
    q.set_defaults(func=cmd_compare)


def _vector_text(v: Any, digits: int = 2) -> str:
    return "(" + ", ".join(f"{float(x):.{digits}f}" for x in v) + ")"


def cmd_solve(args: argparse.Namespace) -> int:
    from crplan.mechanics.model import Loads
    from crplan.mechanics.models import make_model

    model = make_model(args.model, args.robot)
    robot = model.robot
    if args.tendon_forces is not None:
        loads = Loads.of(robot, args.tendon_forces, args.tip_force, args.tip_moment,
                         args.gravity, args.payload_g)
        sol = model.solve(loads)
    else:
        loads = Loads.of(robot, None, args.tip_force, args.tip_moment, args.gravity,
                         args.payload_g)
        sol = model.solve_steps(args.motor_steps, loads)
    data = sol.to_dict()
    data["robot"] = robot.name
    text = [f"robot {robot.name}, model {sol.model}: tip {_vector_text(sol.tip_mm)} mm",
            "tensions (N): " + ", ".join(f"{t:.3f}" for t in sol.tensions_n),
            f"converged: {'yes' if sol.converged else 'NO'}, residual {sol.residual:.2e}, "
            f"{sol.iterations} iterations, {sol.seconds * 1e3:.2f} ms"]
    emit(data, args.json, text)
    return 0 if sol.converged else 1


def cmd_compare(args: argparse.Namespace) -> int:
    from tqdm import tqdm

    from crplan.app.validate import check_output_file
    from crplan.mechanics.compare import compare_models, motor_grid
    from crplan.mechanics.model import Loads
    from crplan.mechanics.models import check_model_names
    from crplan.mechanics.robot import load_robot

    if args.figure is not None:
        check_output_file(args.figure, "figure")
    robot = load_robot(args.robot)
    models = check_model_names(args.models.split(","), least=2)
    Loads.of(robot, gravity=args.gravity, payload_g=args.payload_g)  # checked before the bar
    total = len(motor_grid(robot, args.section - 1, args.steps_per_move))
    with tqdm(total=total, desc="motor grid", unit="pair", file=sys.stderr,
              disable=args.no_progress, leave=False) as bar:
        result = compare_models(robot, models, args.gravity, args.payload_g, args.section - 1,
                                args.steps_per_move, progress=bar.update,
                                use_cache=not args.no_cache)
    if args.figure is not None:
        from crplan.plots.mechanics import plot_mechanics_comparison

        result["figure"] = str(plot_mechanics_comparison(result, args.figure))
        print(result["figure"], file=sys.stderr)
    loads = ("gravity" if result["gravity"] else "no gravity") + (
        f", payload {result['payload_g']:g} g" if result["payload_g"] else "")
    lines = [f"robot {result['robot']}, section {result['section']}'s "
             f"{result['pairs']} motor-position pairs ({loads}), against "
             f"{result['against']}:"]
    for name, c in result["comparisons"].items():
        lines.append(f"  {name}: mean {c['mean_mm']:.2f} mm, median {c['median_mm']:.2f} mm, "
                     f"max {c['max_mm']:.2f} mm at motors {c['where']['motor_steps']} steps")
    lines.append("not converged: " + ", ".join(f"{n} {k}" for n, k in
                                               result["not_converged"].items()))
    lines.append("time: " + ", ".join(f"{n} {s:.2f} s" for n, s in result["seconds"].items())
                 + (" (when computed; this result is from the cache)"
                    if result.get("from_cache") else ""))
    emit(result, args.json, lines)
    return 0
