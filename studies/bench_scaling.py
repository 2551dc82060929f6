"""Benchmark (issue 18): one study of 40 lifetime cells run three ways, each in a fresh
Python process and a fresh folder: a plain loop over the cells in one process (the same
``run_cell`` and file writes, no Dask), a LocalCluster of 1 worker, one of 2 workers.

    .venv/bin/python studies/bench_scaling.py [--cells-seeds 20] [--tasks 150] [--out DIR]

Prints one JSON line per mode, then the ratios. Wall seconds include each process's
imports and, for Dask, starting and stopping the cluster: what a user waits for.
"""

from __future__ import annotations

import argparse
import json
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
segment_limit = 20
"""

ONE_MODE = """
import json, sys, time
t0 = time.perf_counter()
from crplan.experiments.study.spec import load_spec
from crplan.experiments.study.store import StudyFolder
mode, spec_path, out = sys.argv[1:4]
spec = load_spec(spec_path)
if mode == "loop":
    from crplan.experiments.study.runner import run_cell
    folder = StudyFolder.create_or_resume(out, spec)
    for c in folder.cells:
        folder.write(run_cell(spec.kind, c["cell_id"], c["params"], spec.name))
    status = folder.status()
else:
    from crplan.experiments.study.runner import run_study
    status = run_study(spec, out, workers=int(mode), progress=False)
print(json.dumps({"mode": mode, "cells": status["cells_done"],
                  "in_process_seconds": round(time.perf_counter() - t0, 2)}))
"""


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--seeds", type=int, default=20, help="seeds (cells = 2 x seeds)")
    ap.add_argument("--tasks", type=int, default=150)
    ap.add_argument("--out", default=None)
    args = ap.parse_args()
    root = Path(args.out or tempfile.mkdtemp(prefix="crplan-bench-study-"))
    root.mkdir(parents=True, exist_ok=True)
    spec = root / "bench.toml"
    spec.write_text(SPEC.format(seeds=list(range(args.seeds)), tasks=args.tasks))
    walls: dict[str, float] = {}
    rows = {}
    for mode in ("loop", "1", "2"):
        t0 = time.perf_counter()
        done = subprocess.run([sys.executable, "-c", ONE_MODE, mode, str(spec),
                               str(root / f"out-{mode}")], capture_output=True, text=True,
                              check=True)
        walls[mode] = time.perf_counter() - t0
        row = json.loads(done.stdout.strip().splitlines()[-1])
        row["wall_seconds"] = round(walls[mode], 2)
        rows[mode] = row
        print(json.dumps(row), flush=True)
    from crplan.experiments.study.store import StudyFolder, comparable

    same = all([comparable(r) for r in StudyFolder.open(root / f"out-{m}").rows()] ==
               [comparable(r) for r in StudyFolder.open(root / "out-loop").rows()]
               for m in ("1", "2"))
    print(json.dumps({"cells": rows["2"]["cells"],
                      "speedup_2_workers_vs_1": round(walls["1"] / walls["2"], 2),
                      "one_worker_vs_loop": round(walls["1"] / walls["loop"], 3),
                      "same_results": same, "folder": str(root)}))


if __name__ == "__main__":
    main()
