"""``crplan lifetime``: simulate a robot's long use and measure time to maintenance."""

from __future__ import annotations

import argparse
import csv
import json
from pathlib import Path
from typing import Any

from crplan.app.catalog import PLANNER_NAMES
from crplan.app.validate import MAX_SEED, check_output_folder
from crplan.cli.common import (
    add_weight_args,
    bounded_int,
    emit,
    kinds_help,
    weights_from,
    workspace_kind,
)
from crplan.errors import ParameterError

#: The most tasks one run simulates (each plans and records one move).
MAX_TASKS = 10_000_000

METRICS = ("tasks", "tasks_to_maintenance", "max_segment_wear", "mean_segment_wear",
           "segment_wear_gini", "motor_steps", "motor_balance", "distinct_path_ratio",
           "mean_extra_distance", "seconds_per_task")


def _common(p: argparse.ArgumentParser) -> None:
    p.add_argument("--env", type=workspace_kind, default=2,
                   help=f"local environment: {kinds_help()} (default 2)")
    p.add_argument("--sections", type=bounded_int(1, 16), default=2, help="1..16 (default 2)")
    p.add_argument("--tasks", type=bounded_int(1, MAX_TASKS), default=10_000,
                   help=f"random tasks, 1..{MAX_TASKS:,} (default 10,000)".replace("%", "%%"))
    p.add_argument("--segment-limit", type=bounded_int(1), default=500,
                   help="maintenance when a segment reaches this many traversals (>= 1)")
    p.add_argument("--motor-limit", type=bounded_int(1), default=None,
                   help="maintenance when a motor reaches this many steps (>= 1)")
    p.add_argument("--seed", type=bounded_int(0, MAX_SEED), default=1)
    p.add_argument("--out", help="folder for tables and figures")
    p.add_argument("--json", action="store_true")
    p.add_argument("--no-progress", action="store_true")


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("lifetime", help="simulate long use: time to maintenance, wear",
                       description="Random tasks (each start the previous goal), every plan "
                       "executed into a wear store; reports tasks to maintenance and wear "
                       "metrics. 'crplan lifetime compare' runs several settings on the same "
                       "goal sequence.")
    p.add_argument("mode", nargs="?", choices=("run", "compare"), default="run",
                   help="run one setting (default) or compare several")
    _common(p)
    p.add_argument("--planner", default="astar", help=f"one of {', '.join(PLANNER_NAMES)}")
    add_weight_args(p)
    p.add_argument("--db", help="wear store file to record into (default: in memory)")
    p.add_argument("--setting", action="append", metavar="PLANNER[:w1,w2,w3,w4][:LABEL]",
                   help="compare: a setting, repeatable (default: shortest, ga, astar, "
                   "optimal for combinations 1 and 3, and wear-spreading)")
    p.add_argument("--baseline", metavar="LABEL",
                   help="compare: the setting whose tasks to maintenance the others are "
                   "divided by (default: the first shortest-path setting, i.e. optimal "
                   "with distance-only weights)")
    p.set_defaults(func=cmd_lifetime)


def _parse_setting(text: str) -> Any:
    """``PLANNER[:w1,w2,w3,w4][:LABEL]`` (weights default to distance only)."""
    from crplan.app.catalog import registered_planners
    from crplan.app.weights import check_weights, distance_only_weights
    from crplan.experiments.lifetime import Setting

    parts = text.split(":")
    planner = parts[0]
    if planner not in registered_planners():
        raise ParameterError(f"setting {text!r}: planner {planner!r} is not one of "
                             f"{', '.join(registered_planners())}")
    weights = distance_only_weights()
    if len(parts) > 1 and parts[1]:
        try:
            weights = tuple(check_weights([float(x) for x in parts[1].split(",")]))
        except (ValueError, ParameterError) as exc:
            raise ParameterError(f"setting {text!r}: {exc}") from None
    return Setting(planner, weights, parts[2] if len(parts) > 2 else "")


def _baseline(settings: list[Any], label: str | None) -> int | None:
    """The index of the setting the maintenance ratio divides by: the one named
    ``label``, else the first that plans the shortest path (optimal, distance only)."""
    from crplan.app.weights import is_distance_only

    if label is not None:
        names = [s.name for s in settings]
        if label not in names:
            raise ParameterError(f"baseline {label!r}: expected one of the settings' labels "
                                 f"({', '.join(repr(n) for n in names)})")
        return names.index(label)
    return next((i for i, s in enumerate(settings)
                 if s.planner == "optimal" and is_distance_only(s.weights)), None)


def _settings(args: argparse.Namespace) -> list[Any]:
    from crplan.app.catalog import check_planner
    from crplan.experiments.lifetime import Setting, default_compare_settings

    if args.mode == "run":
        return [Setting(check_planner(args.planner), tuple(weights_from(args)))]
    return ([_parse_setting(s) for s in args.setting] if args.setting
            else default_compare_settings())


def cmd_lifetime(args: argparse.Namespace) -> int:
    import numpy as np

    from crplan.app.session import EnvironmentSpec
    from crplan.experiments.lifetime import simulate
    from crplan.experiments.simulation import random_goals

    if args.tasks < 1:
        raise ParameterError(f"tasks {args.tasks}: expected a whole number >= 1")
    if args.sections < 1:
        raise ParameterError(f"sections {args.sections}: expected a whole number >= 1")
    if args.segment_limit is not None and args.segment_limit < 1:
        raise ParameterError(f"segment-limit {args.segment_limit}: expected >= 1")
    if args.out:
        check_output_folder(args.out, "out")
    settings = _settings(args)
    base = _baseline(settings, args.baseline) if args.mode == "compare" else None
    genv = EnvironmentSpec(args.env, args.sections).build()
    goals = random_goals(genv, args.tasks, np.random.default_rng([args.seed, 7]))
    results = []
    for s in settings:
        db = args.db if (args.db and args.mode == "run") else ":memory:"
        results.append(simulate(args.env, args.sections, s, args.tasks, seed=args.seed,
                                segment_limit=args.segment_limit, motor_limit=args.motor_limit,
                                db=db, goals=goals,
                                history_every=max(1, args.tasks // 200) if args.out else 0,
                                progress=not args.no_progress))
    _add_maintenance_ratio(results, base)
    if args.out:
        _write(Path(args.out), results, args)
    if args.mode == "run":
        data = {k: results[0][k] for k in METRICS}
        emit(data, args.json, [f"{k}: {v}" for k, v in data.items()])
    else:
        rows = [{"setting": r["setting"], **{k: r[k] for k in METRICS if k != "motor_steps"},
                 "maintenance_ratio_vs_shortest": r.get("maintenance_ratio_vs_shortest")}
                for r in results]
        emit(rows, args.json, [_table(rows)])
    return 0


def _add_maintenance_ratio(results: list[dict[str, Any]], base: int | None) -> None:
    """Each result's tasks to maintenance over the baseline's (where both are known)."""
    due = results[base]["tasks_to_maintenance"] if base is not None else None
    for r in results:
        if due and r["tasks_to_maintenance"]:
            r["maintenance_ratio_vs_shortest"] = r["tasks_to_maintenance"] / due


def _table(rows: list[dict[str, Any]]) -> str:
    from crplan.app.tables import format_table

    return format_table(rows)


def _write(out: Path, results: list[dict[str, Any]], args: argparse.Namespace) -> None:
    from crplan.plots.experiments import plot_motor_usage, plot_wear_maps, plot_wear_over_time

    out.mkdir(parents=True, exist_ok=True)
    with (out / "lifetime.csv").open("w", newline="") as f:
        cols = ["setting", "planner", "weights", *METRICS, "maintenance_ratio_vs_shortest"]
        w = csv.DictWriter(f, fieldnames=cols, extrasaction="ignore")
        w.writeheader()
        for r in results:
            w.writerow({**r, "weights": " ".join(f"{x:g}" for x in r["weights"]),
                        "motor_steps": json.dumps(r["motor_steps"])})
    (out / "lifetime.json").write_text(json.dumps(results, indent=1))
    plot_wear_over_time(results, args.segment_limit, out / "wear_over_time.png")
    plot_wear_maps(results, args.env, out / "wear_maps.png")
    plot_motor_usage(results, out / "motor_usage.png")
