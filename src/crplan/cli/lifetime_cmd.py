"""``crplan lifetime``: simulate a robot's long use and measure time to maintenance."""

from __future__ import annotations

import argparse
import csv
import json
from pathlib import Path
from typing import Any

from crplan.app.catalog import PLANNER_NAMES
from crplan.app.validate import MAX_SEED, check_output_folder, check_regular_or_absent
from crplan.cli.common import (
    add_weight_args,
    bounded_int,
    emit,
    kinds_help,
    text_value,
    weights_from,
    workspace_kind,
)
from crplan.errors import ParameterError

#: The most tasks one run simulates (each plans and records one move).
MAX_TASKS = 10_000_000

METRICS = ("tasks", "tasks_run", "tasks_to_maintenance", "max_segment_wear",
           "mean_segment_wear", "segment_wear_gini", "motor_steps", "motor_balance",
           "distinct_path_ratio", "mean_extra_distance", "fitness_mean", "seconds_per_task")


def _common(p: argparse.ArgumentParser) -> None:
    p.add_argument("--env", type=workspace_kind, default=2,
                   help=f"local environment: {kinds_help()} (default 2)")
    p.add_argument("--sections", type=bounded_int(1, 16), default=2, help="1..16 (default 2)")
    p.add_argument("--tasks", type=bounded_int(1, MAX_TASKS), default=10_000,
                   help=f"random tasks, 1..{MAX_TASKS:,} (default 10,000)".replace("%", "%%"))
    p.add_argument("--segment-limit", type=bounded_int(1), default=500,
                   help="maintenance when a segment reaches this many traversals (>= 1, "
                   "default 500)")
    p.add_argument("--motor-limit", type=bounded_int(1), default=None,
                   help="maintenance when a motor reaches this many steps (>= 1, default: "
                   "no motor limit)")
    p.add_argument("--seed", type=bounded_int(0, MAX_SEED), default=1)
    p.add_argument("--stop-at-maintenance", action="store_true",
                   help="end each lifetime at the task after which maintenance is due "
                   "(default: run every task)")
    p.add_argument("--profile", default="default", metavar="NAME",
                   help="criteria profile: default (crplan's) or paper (the paper's "
                   "decoded criteria at R = 350 mm)")
    p.add_argument("--steps-per-move", type=bounded_int(1), default=70, metavar="M",
                   help="motor steps per move, the environment's resolution (default 70; "
                   "2 x M must divide the motor range, 700)")
    p.add_argument("--out", help="folder for tables and figures; compare writes "
                   "lifetime.csv and lifetime.jsonl as each setting finishes")
    p.add_argument("--json", action="store_true")
    p.add_argument("--no-progress", action="store_true",
                   help="no progress bars (settings and tasks, on stderr)")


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
    from crplan.experiments.lifetime import check_lifetime_options

    if args.tasks < 1:
        raise ParameterError(f"tasks {args.tasks}: expected a whole number >= 1")
    if args.sections < 1:
        raise ParameterError(f"sections {args.sections}: expected a whole number >= 1")
    if args.segment_limit is not None and args.segment_limit < 1:
        raise ParameterError(f"segment-limit {args.segment_limit}: expected >= 1")
    if args.out:
        check_output_folder(args.out, "out")
    if args.db:
        check_regular_or_absent(args.db, "--db")
    if args.baseline is not None and args.mode != "compare":
        raise ParameterError(f"--baseline {args.baseline!r}: only 'crplan lifetime compare' "
                             f"has a baseline (a run has one setting)")
    settings = _settings(args)
    base = _baseline(settings, args.baseline) if args.mode == "compare" else None
    options = {"stop_at_maintenance": args.stop_at_maintenance, "profile": args.profile,
               "steps_per_move": args.steps_per_move}
    for s in settings:  # every setting's options checked before the first runs
        check_lifetime_options(options, s)
    results = _run_settings(settings, options, base, args)
    if args.out:
        _write(Path(args.out), results, args)
    if args.mode == "run":
        data = {k: results[0][k] for k in METRICS}
        if results[0].get("maintenance_note"):  # why tasks_to_maintenance is null
            data["maintenance_note"] = results[0]["maintenance_note"]
        emit(data, args.json, [f"{k}: {text_value(v)}" for k, v in data.items()])
    else:
        rows = [_summary_row(r) for r in results]
        emit(rows, args.json, [_table(rows)])
    return 0


def _run_settings(settings: list[Any], options: dict[str, Any], base: int | None,
                  args: argparse.Namespace) -> list[dict[str, Any]]:
    """Simulate each setting in turn on the same goal sequence (each draws it from
    ``[seed, 7]``); in compare mode with ``--out``, each result is on disk as soon as it
    finishes (:func:`_write_so_far`). A bar over the settings above each one's bar over
    its tasks (stderr)."""
    from tqdm import tqdm

    from crplan.experiments import lifetime

    out = Path(args.out) if args.out and args.mode == "compare" else None
    results: list[dict[str, Any]] = []
    bar = tqdm(settings, desc="settings", unit="setting",
               disable=args.no_progress or args.mode == "run")
    for s in bar:
        bar.set_postfix_str(s.name)
        db = args.db if (args.db and args.mode == "run") else ":memory:"
        results.append(lifetime.simulate(
            args.env, args.sections, s, args.tasks, seed=args.seed,
            segment_limit=args.segment_limit, motor_limit=args.motor_limit, db=db,
            history_every=max(1, args.tasks // 200) if args.out else 0,
            progress=not args.no_progress, **options))
        _add_maintenance_ratio(results, base)
        if out is not None:
            _write_so_far(out, results)
    bar.close()
    return results


def _summary_row(result: dict[str, Any]) -> dict[str, Any]:
    """A setting's line of the compare table and of ``lifetime.csv``."""
    return {"setting": result["setting"],
            **{k: result[k] for k in METRICS if k != "motor_steps"},
            "maintenance_ratio_vs_shortest": result.get("maintenance_ratio_vs_shortest")}


def _write_so_far(out: Path, results: list[dict[str, Any]]) -> None:
    """``lifetime.jsonl`` (each finished setting's whole result, one line) and
    ``lifetime.csv`` (its summary row), each replaced whole by a rename: a reader sees
    every setting finished so far, never half a line."""
    from crplan.experiments.study.store import write_atomic

    out.mkdir(parents=True, exist_ok=True)
    write_atomic(out / "lifetime.jsonl",
                 "".join(json.dumps(r) + "\n" for r in results).encode())
    write_atomic(out / "lifetime.csv", _csv(results).encode())


def _add_maintenance_ratio(results: list[dict[str, Any]], base: int | None) -> None:
    """Each result's tasks to maintenance over the baseline's (where both are known;
    none while the baseline has not run)."""
    due = (results[base]["tasks_to_maintenance"]
           if base is not None and base < len(results) else None)
    for r in results:
        if due and r["tasks_to_maintenance"]:
            r["maintenance_ratio_vs_shortest"] = r["tasks_to_maintenance"] / due


def _table(rows: list[dict[str, Any]]) -> str:
    from crplan.app.tables import format_table

    return format_table(rows)


def _csv(results: list[dict[str, Any]]) -> str:
    import io

    buf = io.StringIO()
    cols = ["setting", "planner", "weights", *METRICS, "maintenance_ratio_vs_shortest"]
    w = csv.DictWriter(buf, fieldnames=cols, extrasaction="ignore", lineterminator="\n")
    w.writeheader()
    for r in results:
        w.writerow({**r, "weights": " ".join(f"{x:g}" for x in r["weights"]),
                    "motor_steps": json.dumps(r["motor_steps"])})
    return buf.getvalue()


def _write(out: Path, results: list[dict[str, Any]], args: argparse.Namespace) -> None:
    from crplan.experiments.study.store import write_atomic
    from crplan.plots.experiments import plot_motor_usage, plot_wear_maps, plot_wear_over_time

    out.mkdir(parents=True, exist_ok=True)
    write_atomic(out / "lifetime.csv", _csv(results).encode())
    write_atomic(out / "lifetime.json", json.dumps(results, indent=1).encode())
    plot_wear_over_time(results, args.segment_limit, out / "wear_over_time.png")
    plot_wear_maps(results, args.env, out / "wear_maps.png")
    plot_motor_usage(results, out / "motor_usage.png")
