"""Benchmark (issue 18): the study runner's scaling. One study of lifetime cells (40 by
default) run three ways, each in a fresh Python process and a fresh folder: a plain loop
over the cells in one process (the same ``run_cell`` and file writes, no Dask), a
LocalCluster of 1 worker, one of 2 workers. Equal results are checked.

    .venv/bin/python studies/bench_scaling.py [--seeds 20] [--cell-seconds 3] [--out DIR]
    .venv/bin/python studies/bench_scaling.py --seeds 2 --tasks 20   # a smoke run

The cells' length is calibrated first (``--cell-seconds``, GA lifetimes in Environment
2, 2 sections, every task run), so that the cluster's start-up is amortised whatever the
GA's speed; ``--tasks`` fixes it instead. Prints one JSON line per mode (wall seconds
of the whole process; ``startup_seconds``: imports and the compiled kernels loaded, in
the loop's process or on each worker of the started cluster (``runner.worker_ready``);
``cells_seconds``: the rest but the process's own start), then a summary and one verdict
line per target:

- 2 workers at least 1.7x faster than 1 worker (wall);
- 1 worker within 10 % of the plain loop (wall).

Run it on an idle machine: the targets are about free cores (the load average before
and after is printed).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

SPEC = """
[study]
kind = "lifetime"
name = "bench"
[grid]
combination = [1, 3]
seed = {seeds}
[fixed]
env = 2
sections = 2
planner = "ga"
tasks = {tasks}
segment_limit = 1000000
"""

ONE_MODE = """
import json, sys, time
t0 = time.perf_counter()
from crplan.experiments.study.spec import load_spec
from crplan.experiments.study.store import StudyFolder
mode, spec_path, out = sys.argv[1:4]
spec = load_spec(spec_path)
if mode == "loop":
    from crplan.experiments.study.runner import run_cell, worker_ready
    worker_ready()  # the same imports a worker makes before its first cell
    startup = time.perf_counter() - t0
    folder = StudyFolder.create_or_resume(out, spec)
    for c in folder.cells:
        folder.write(run_cell(spec.kind, c["cell_id"], c["params"], spec.name))
    status = folder.status()
else:
    from crplan.experiments.study.runner import run_study
    imports = time.perf_counter() - t0
    status = run_study(spec, out, workers=int(mode), progress=False)
    startup = imports + status["startup_seconds"]
in_process = time.perf_counter() - t0
print(json.dumps({"mode": mode, "cells": status["cells_done"],
                  "in_process_seconds": round(in_process, 2),
                  "startup_seconds": round(startup, 2),
                  "cells_seconds": round(in_process - startup, 2)}))
"""

#: The targets of issue 18: (name, measured ratio's key, comparison, bound).
TARGETS = (("2 workers >= 1.7x faster than 1 worker", "speedup_2_workers_vs_1", ">=", 1.7),
           ("1 worker within 10 % of the plain loop", "one_worker_vs_loop", "<=", 1.10))


def calibrate(cell_seconds: float, probe_tasks: int = 40) -> tuple[int, float]:
    """Tasks a cell needs to last about ``cell_seconds`` here: one probe lifetime to warm
    up (compiled kernels, caches), a second timed. Returns (tasks, seconds per task)."""
    from crplan.experiments.study.runner import run_cell
    from crplan.experiments.study.spec import parse_spec

    cell = parse_spec(SPEC.format(seeds=[0], tasks=probe_tasks)).cells()[0]
    run_cell("lifetime", cell.cell_id, cell.params)
    t0 = time.perf_counter()
    run_cell("lifetime", cell.cell_id, cell.params)
    per_task = (time.perf_counter() - t0) / probe_tasks
    return max(1, math.ceil(cell_seconds / per_task)), per_task


def verdicts(summary: dict[str, float]) -> list[str]:
    """One line per target: MET or NOT MET with the measured ratio."""
    lines = []
    for name, key, op, bound in TARGETS:
        value = summary[key]
        met = value >= bound if op == ">=" else value <= bound
        lines.append(f"target {name}: {'MET' if met else 'NOT MET'} "
                     f"({key} = {value:.3f}, needs {op} {bound})")
    return lines


def run_mode(mode: str, spec: Path, out: Path) -> dict[str, float]:
    """One mode in a fresh process; its JSON line with ``wall_seconds`` added."""
    t0 = time.perf_counter()
    done = subprocess.run([sys.executable, "-c", ONE_MODE, mode, str(spec), str(out)],
                          capture_output=True, text=True)
    if done.returncode:
        sys.exit(f"mode {mode} failed (exit {done.returncode}):\n{done.stderr[-3000:]}")
    row = json.loads(done.stdout.strip().splitlines()[-1])
    row["wall_seconds"] = round(time.perf_counter() - t0, 2)
    return row


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seeds", type=int, default=20, help="seeds (cells = 2 x seeds)")
    ap.add_argument("--cell-seconds", type=float, default=3.0,
                    help="calibrate each cell to about this long (s, default 3)")
    ap.add_argument("--tasks", type=int, default=None, help="tasks a cell (no calibration)")
    ap.add_argument("--out", default=None, help="folder (default: a new temporary one)")
    args = ap.parse_args()
    root = Path(args.out or tempfile.mkdtemp(prefix="crplan-bench-study-"))
    root.mkdir(parents=True, exist_ok=True)
    load_before = os.getloadavg()
    if args.tasks is None:
        tasks, per_task = calibrate(args.cell_seconds)
        print(json.dumps({"calibration": {"tasks_per_cell": tasks,
                                          "seconds_per_task": round(per_task, 5),
                                          "target_cell_seconds": args.cell_seconds}}),
              flush=True)
    else:
        tasks = args.tasks
    spec = root / "bench.toml"
    spec.write_text(SPEC.format(seeds=list(range(args.seeds)), tasks=tasks))
    rows = {}
    for mode in ("loop", "1", "2"):
        out = root / f"out-{mode}"
        if out.exists():
            import shutil

            shutil.rmtree(out)  # each mode runs every cell, in a fresh folder
        rows[mode] = run_mode(mode, spec, out)
        print(json.dumps(rows[mode]), flush=True)
    from crplan.experiments.study.store import StudyFolder, comparable

    reference = [comparable(r) for r in StudyFolder.open(root / "out-loop").rows()]
    same = all([comparable(r) for r in StudyFolder.open(root / f"out-{m}").rows()] ==
               reference for m in ("1", "2"))
    wall = {m: rows[m]["wall_seconds"] for m in rows}
    cells = {m: rows[m]["cells_seconds"] for m in rows}
    summary = {"cells": rows["2"]["cells"], "tasks_per_cell": tasks,
               "speedup_2_workers_vs_1": round(wall["1"] / wall["2"], 3),
               "one_worker_vs_loop": round(wall["1"] / wall["loop"], 3),
               "startup_seconds": {m: rows[m]["startup_seconds"] for m in rows},
               "without_startup": {
                   "speedup_2_workers_vs_1": round(cells["1"] / cells["2"], 3),
                   "one_worker_vs_loop": round(cells["1"] / cells["loop"], 3)},
               "same_results": same, "cpu_count": os.cpu_count(),
               "load_average_before": [round(x, 2) for x in load_before],
               "load_average_after": [round(x, 2) for x in os.getloadavg()],
               "folder": str(root)}
    print(json.dumps(summary), flush=True)
    (root / "bench_scaling.json").write_text(json.dumps(
        {"modes": rows, "summary": summary}, indent=1))
    for line in verdicts(summary):
        print(line)
    print(f"equal results in all three modes: {'YES' if same else 'NO'}")
    if not same:
        sys.exit(1)


if __name__ == "__main__":
    main()
