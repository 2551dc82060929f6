"""``crplan reproduce``: the paper's experiments with one command."""

from __future__ import annotations

import argparse
import json
from pathlib import Path


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "reproduce", help="run every experiment of the paper's section 5 into a folder",
        description="Table 4, Figs. A1-A2, Figs. 19-20, Table 5 and the paper's claims with "
        "verdicts (the headline one: the GA's diversity and the time to maintenance, paired "
        "on seeds), the time to maintenance of GA, A* and wear-spreading, the re-run on the "
        "constant-curvature workspace and the physical model (the Cosserat rod against the "
        "rigid rod and the arc; the scenes' plans on the Cosserat backbone, full run only); "
        "as CSV tables, PNG figures, report.md, report.html and manifest.json.")
    p.add_argument("--out", default="results", help="output folder (default results)")
    p.add_argument("--seeds", type=int, default=5,
                   help="seeds for the randomised parts, 1..1000 (default 5)")
    p.add_argument("--quick", action="store_true",
                   help="fewer tasks, runs and resolutions (about a minute)")
    p.add_argument("--jobs", type=int, default=None, help="processes (default: all cores)")
    p.add_argument("--no-progress", action="store_true", help="no progress bars")
    p.set_defaults(func=cmd_reproduce)


def cmd_reproduce(args: argparse.Namespace) -> int:
    from crplan.app.validate import check_count, check_output_folder
    from crplan.experiments.paper import Settings
    from crplan.experiments.reproduce import reproduce

    check_count("seeds", args.seeds, 1, 1000)
    if args.jobs is not None:
        check_count("jobs", args.jobs, 1, 1024)
    check_output_folder(args.out, "out")
    settings = Settings.quick(min(args.seeds, 2)) if args.quick else Settings(
        seeds=tuple(range(args.seeds)))
    manifest = reproduce(Path(args.out), settings, jobs=args.jobs,
                         progress=not args.no_progress)
    print(json.dumps({"out": args.out, "timings_s": manifest["timings_s"]}, indent=2))
    return 0
