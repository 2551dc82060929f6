"""``crplan bench``: run the benchmark suites and write a table."""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

#: The benchmark suites (``crplan.experiments.bench.SUITES``; kept here so that building
#: the parser imports no experiment: a test keeps the two equal).
SUITES: tuple[str, ...] = ("paper", "hardware", "resolution", "startup", "whole-body",
                           "mechanics")


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("bench", help=f"benchmark suites ({', '.join(SUITES)})",
                       description="Timings of the planners, written as a table. Timings "
                       "are of this machine; the paper's Table 5 is of another.")
    p.add_argument("--suite", choices=SUITES + ("all",), default="all")
    p.add_argument("--quick", action="store_true", help="fewer repetitions")
    p.add_argument("--out", default="results/bench", help="folder for bench.md and bench.json")
    p.add_argument("--json", action="store_true")
    p.add_argument("--no-progress", action="store_true",
                   help="no progress lines on stderr (each suite, and the hardware suite's "
                   "stages, as they start)")
    p.set_defaults(func=cmd_bench)


def cmd_bench(args: argparse.Namespace) -> int:
    from crplan.app.validate import check_output_folder
    from crplan.experiments.bench import format_tables, machine, run_suites, write

    check_output_folder(args.out, "out")
    suites = list(SUITES) if args.suite == "all" else [args.suite]
    start = time.perf_counter()

    def progress(text: str) -> None:
        print(f"bench [{time.perf_counter() - start:.0f} s]: {text}", file=sys.stderr,
              flush=True)

    rows = run_suites(suites, quick=args.quick,
                      progress=None if args.no_progress else progress)
    write(rows, Path(args.out))
    if args.json:
        print(json.dumps({"machine": machine(), "rows": rows}, indent=2))
    else:
        print(format_tables(rows))
    return 0
