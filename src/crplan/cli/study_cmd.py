"""``crplan study``: grids of lifetime simulations on Dask (``run``), their progress
(``status``) and their statistics (``report``)."""

from __future__ import annotations

import argparse

from crplan.cli.common import bounded_int, emit, text_value


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "study", help="studies on Dask: many lifetimes, resumable, local or on a cluster",
        description="A study is a grid of cells declared in TOML ([study] kind, [grid], "
        "[fixed], [quick]; see studies/ and docs/decisions.md), each cell one lifetime "
        "simulation. Results are written cell by cell into the --out folder, so a killed "
        "study resumes where it stopped.")
    ssub = p.add_subparsers(dest="study_command", required=True, metavar="SUBCOMMAND")
    r = ssub.add_parser(
        "run", help="run the cells not yet done",
        description="Run a study's cells on a local Dask cluster (--workers processes, "
        "default the machine's cores) or on the cluster at --scheduler; each finished "
        "cell becomes DIR/cells/<id>.parquet. Rerun on the same DIR to resume.")
    r.add_argument("spec", help="the study's TOML file")
    r.add_argument("--out", required=True, metavar="DIR", help="the study's folder")
    where = r.add_mutually_exclusive_group()
    where.add_argument("--workers", type=bounded_int(1), metavar="N",
                       help="local cluster of N worker processes (default: the cores)")
    where.add_argument("--scheduler", metavar="ADDRESS",
                       help="a running scheduler, e.g. tcp://10.0.0.5:8786")
    r.add_argument("--quick", action="store_true",
                   help="apply the spec's [quick] table (a small version of the study)")
    r.add_argument("--no-progress", action="store_true")
    r.add_argument("--json", action="store_true")
    r.set_defaults(func=cmd_run)
    s = ssub.add_parser("status", help="cells declared, done and duplicated",
                        description="How far a study's folder is: cells_total, "
                        "cells_done, duplicates (rows beyond a cell's first).")
    s.add_argument("dir", metavar="DIR")
    s.add_argument("--json", action="store_true")
    s.set_defaults(func=cmd_status)
    rep = ssub.add_parser(
        "report", help="means over seeds with bootstrap intervals, paired tests",
        description="Per group of cells (every grid value but the seed): tasks to "
        "maintenance, extra distance, wear Gini and distinct-path ratio, each the mean "
        "over seeds with a bootstrap 95 % interval; paired comparisons of the planners "
        "(else the first grid key) on the same seeds with Wilcoxon signed-rank p-values. "
        "Writes report.md, report.json and a figure into --out (default DIR/report).")
    rep.add_argument("dir", metavar="DIR")
    rep.add_argument("--out", metavar="FOLDER", help="where to write (default DIR/report)")
    rep.add_argument("--compare", metavar="KEY",
                     help="the grid key whose values are paired on the seeds, within each "
                     "setting of the others (default: planner where the grid has it, else "
                     "its first key; e.g. ga.population)")
    rep.add_argument("--json", action="store_true")
    rep.set_defaults(func=cmd_report)


def cmd_run(args: argparse.Namespace) -> int:
    from crplan.app.validate import check_output_folder
    from crplan.experiments.study.runner import check_scheduler, run_study
    from crplan.experiments.study.spec import load_spec

    if args.scheduler is not None:
        check_scheduler(args.scheduler)
    check_output_folder(args.out, "--out")
    spec = load_spec(args.spec, quick=args.quick)  # every error before anything runs
    result = run_study(spec, args.out, workers=args.workers, scheduler=args.scheduler,
                       progress=not args.no_progress)
    lines = [f"{spec.name}: {result['cells_done']} of {result['cells_total']} cells done "
             f"({result['cells_run']} run now, {result['duplicates']} duplicates) in "
             f"{result['out']}"]
    before = result["cells_done"] - result["cells_run"]
    if before and result["cells_run"] == 0 and not result["cells_failed"]:
        lines.append(f"the study was already finished: all {before} cells were done before "
                     f"this run, none was run (crplan study report {result['out']})")
    elif before:
        lines.append(f"resumed: {before} cells were done before this run")
    lines += [f"cell {cid} failed: {msg}" for cid, msg in result["failures"].items()]
    emit(result, args.json, lines)
    return 1 if result["cells_failed"] else 0


def cmd_status(args: argparse.Namespace) -> int:
    from crplan.experiments.study.store import StudyFolder

    status = StudyFolder.open(args.dir).status()
    emit(status, args.json, [f"{k}: {text_value(v)}" for k, v in status.items()])
    return 0


def cmd_report(args: argparse.Namespace) -> int:
    from pathlib import Path

    from crplan.app.validate import check_output_folder
    from crplan.experiments.study.report import report_lines, study_report, write_report

    out = check_output_folder(args.out or Path(args.dir) / "report", "--out")
    report = study_report(args.dir, compare=args.compare)  # checked before the work
    write_report(report, out)
    emit(report, args.json, report_lines(report))
    return 0
