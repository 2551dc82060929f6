"""Benchmark (issue 18): the study runner's scaling. One study of lifetime cells (40 by
default) run three ways, each in a fresh Python process and a fresh folder: a plain loop
over the cells in one process (the same ``run_cell`` and file writes, no Dask), a
LocalCluster of 1 worker, one of 2 workers. Equal results are checked.

    .venv/bin/python studies/bench_scaling.py [--seeds 20] [--cell-seconds 3] [--rounds 3]
                                              [--out DIR]
    .venv/bin/python studies/bench_scaling.py --seeds 2 --tasks 20 --rounds 2   # smoke run
    .venv/bin/python studies/bench_scaling.py --paired 12   # cells in-process vs a worker

This machine's speed drifts by up to 2x between minutes (a shared host), so the modes run
in ``--rounds`` interleaved rounds (3 by default): each round runs the loop, 1 worker and
2 workers once, in an order rotated from round to round (loop, 1, 2; then 1, 2, loop;
then 2, loop, 1; ...), each in a fresh process and a fresh folder; the ratios are taken
within each round and the verdict is their median over the rounds. The cells' length is
calibrated first (``--cell-seconds``, GA lifetimes in Environment 2, 2 sections, every
task run), so that the cluster's start-up is amortised whatever the GA's speed;
``--tasks`` fixes it instead. Prints one JSON line per mode and round (wall seconds of the
whole process; ``startup_seconds``: imports and the compiled kernels loaded, in the loop's
process or on each worker of the started cluster (``runner.worker_ready``);
``cells_seconds``: the rest but the process's own start), one per round (its ratios),
then a summary (per-round ratios, their medians, each mode's median seconds) and one
verdict line per target:

- 2 workers at least 1.7x faster than 1 worker (wall, median over rounds);
- 1 worker within 10 % of the plain loop (wall, median over rounds).

``--paired N`` measures instead whether a cell itself runs slower in a worker: in one
fresh process with a 1-worker LocalCluster, N cells of the study (cycling through them),
each run once in the process and once on the worker (``client.submit(run_cell)``, one at a
time, the order alternating from pair to pair); the ratio worker / in-process of each
pair's cell seconds (timed inside ``run_cell`` on either side), their median and mean.

Run it on an idle machine: the targets are about free cores (the load average before
and after is printed).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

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

PAIRED = """
import json, sys
from crplan.experiments.study.runner import dask_client, run_cell, worker_ready
from crplan.experiments.study.spec import load_spec
spec_path, pairs = sys.argv[1], int(sys.argv[2])
spec = load_spec(spec_path)
cells = spec.cells()
worker_ready()  # warm on both sides before the first pair
with dask_client(1) as client:
    client.run(worker_ready)
    for i in range(pairs):
        c = cells[i % len(cells)]
        args = (spec.kind, c.cell_id, c.params, spec.name)
        seconds = {}
        for side in (("process", "worker") if i % 2 == 0 else ("worker", "process")):
            if side == "process":
                row = run_cell(*args)
            else:
                row = client.submit(run_cell, *args, pure=False).result()
            seconds[side] = row["cell_seconds"]
        print(json.dumps({"pair": i, "cell_id": c.cell_id, "first": "process" if i % 2 == 0
                          else "worker", "process_seconds": round(seconds["process"], 3),
                          "worker_seconds": round(seconds["worker"], 3),
                          "worker_vs_process": round(seconds["worker"] / seconds["process"],
                                                     3)}), flush=True)
"""

#: The modes of a round, rotated by one from each round to the next.
MODES = ("loop", "1", "2")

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


def round_order(r: int) -> list[str]:
    """The modes of round ``r`` (from 0): :data:`MODES` rotated left by ``r``.

    >>> round_order(0), round_order(1), round_order(3)
    (['loop', '1', '2'], ['1', '2', 'loop'], ['loop', '1', '2'])
    """
    k = r % len(MODES)
    return list(MODES[k:] + MODES[:k])


def ratios(rows: dict[str, dict[str, float]]) -> dict[str, Any]:
    """One round's ratios of the targets, on wall seconds and without the start-up."""
    wall = {m: rows[m]["wall_seconds"] for m in rows}
    cells = {m: rows[m]["cells_seconds"] for m in rows}
    return {"speedup_2_workers_vs_1": round(wall["1"] / wall["2"], 3),
            "one_worker_vs_loop": round(wall["1"] / wall["loop"], 3),
            "without_startup": {
                "speedup_2_workers_vs_1": round(cells["1"] / cells["2"], 3),
                "one_worker_vs_loop": round(cells["1"] / cells["loop"], 3)}}


def verdicts(summary: dict) -> list[str]:
    """One line per target: MET or NOT MET with the median ratio over the rounds and each
    round's."""
    lines = []
    for name, key, op, bound in TARGETS:
        value = summary[key]
        met = value >= bound if op == ">=" else value <= bound
        each = ", ".join(f"{r[key]:.3f}" for r in summary["per_round"])
        lines.append(f"target {name}: {'MET' if met else 'NOT MET'} "
                     f"({key} = {value:.3f}, the median of {len(summary['per_round'])} "
                     f"rounds: {each}; needs {op} {bound})")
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


def run_rounds(spec: Path, root: Path, rounds: int) -> tuple[list[dict], bool]:
    """Every round's modes (fresh process, fresh folder ``round-R/out-MODE`` each),
    printing each mode's and each round's JSON line; returns the rounds' rows and ratios,
    and whether every run gave the first loop's results."""
    import shutil

    from crplan.experiments.study.store import StudyFolder, comparable

    done, reference, same = [], None, True
    for r in range(rounds):
        rows = {}
        for mode in round_order(r):
            out = root / f"round-{r}" / f"out-{mode}"
            if out.exists():
                shutil.rmtree(out)  # each mode runs every cell, in a fresh folder
            out.parent.mkdir(parents=True, exist_ok=True)
            rows[mode] = {"round": r, **run_mode(mode, spec, out)}
            print(json.dumps(rows[mode]), flush=True)
            got = [comparable(row) for row in StudyFolder.open(out).rows()]
            reference = got if reference is None else reference
            same = same and got == reference
        result = {"round": r, "order": round_order(r), **ratios(rows)}
        print(json.dumps(result), flush=True)
        done.append({"modes": rows, "ratios": result})
    return done, same


def summarise(done: list[dict]) -> dict:
    """The medians over the rounds: of each ratio (the verdict) and of each mode's
    seconds."""
    med = statistics.median
    per_round = [d["ratios"] for d in done]
    out: dict = {"rounds": len(done), "per_round": per_round}
    for key in ("speedup_2_workers_vs_1", "one_worker_vs_loop"):
        out[key] = round(med(r[key] for r in per_round), 3)
    out["without_startup"] = {
        key: round(med(r["without_startup"][key] for r in per_round), 3)
        for key in ("speedup_2_workers_vs_1", "one_worker_vs_loop")}
    for field in ("wall_seconds", "cells_seconds", "startup_seconds"):
        out[f"median_{field}"] = {m: round(med(d["modes"][m][field] for d in done), 2)
                                  for m in MODES}
    return out


def run_paired(spec: Path, pairs: int) -> dict:
    """``--paired``: the pairs in one fresh process (see the module's docstring), each
    pair's JSON line printed; returns their summary."""
    proc = subprocess.Popen([sys.executable, "-c", PAIRED, str(spec), str(pairs)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    assert proc.stdout is not None
    rows = []
    for line in proc.stdout:
        if line.startswith("{"):
            rows.append(json.loads(line))
            print(line.strip(), flush=True)
    err = proc.stderr.read() if proc.stderr else ""
    if proc.wait():
        sys.exit(f"--paired failed (exit {proc.returncode}):\n{err[-3000:]}")
    each = [r["worker_vs_process"] for r in rows]
    return {"pairs": len(rows), "worker_vs_process_median": round(statistics.median(each), 3),
            "worker_vs_process_mean": round(statistics.mean(each), 3),
            "worker_vs_process_min": min(each), "worker_vs_process_max": max(each),
            "process_seconds": round(sum(r["process_seconds"] for r in rows), 2),
            "worker_seconds": round(sum(r["worker_seconds"] for r in rows), 2)}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seeds", type=int, default=20, help="seeds (cells = 2 x seeds)")
    ap.add_argument("--cell-seconds", type=float, default=3.0,
                    help="calibrate each cell to about this long (s, default 3)")
    ap.add_argument("--tasks", type=int, default=None, help="tasks a cell (no calibration)")
    ap.add_argument("--rounds", type=int, default=3,
                    help="interleaved rounds of the three modes (default 3)")
    ap.add_argument("--paired", type=int, default=None, metavar="N",
                    help="instead: N cells each run in-process and on a 1-worker cluster")
    ap.add_argument("--out", default=None, help="folder (default: a new temporary one)")
    args = ap.parse_args()
    for name, value, least in (("--seeds", args.seeds, 1), ("--rounds", args.rounds, 1),
                               ("--tasks", args.tasks, 1), ("--paired", args.paired, 1)):
        if value is not None and value < least:
            ap.error(f"{name} {value}: expected a whole number >= {least}")
    if not args.cell_seconds > 0:
        ap.error(f"--cell-seconds {args.cell_seconds}: expected a number > 0")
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
    machine = {"cpu_count": os.cpu_count(),
               "load_average_before": [round(x, 2) for x in load_before]}
    if args.paired is not None:
        summary = {"tasks_per_cell": tasks, **run_paired(spec, args.paired), **machine,
                   "load_average_after": [round(x, 2) for x in os.getloadavg()]}
        print(json.dumps(summary), flush=True)
        (root / "bench_scaling_paired.json").write_text(json.dumps(summary, indent=1))
        print(f"paired: a cell on the worker / in the process: median "
              f"{summary['worker_vs_process_median']:.3f}, mean "
              f"{summary['worker_vs_process_mean']:.3f} over {summary['pairs']} pairs")
        return
    done, same = run_rounds(spec, root, args.rounds)
    summary = {"cells": done[0]["modes"]["2"]["cells"], "tasks_per_cell": tasks,
               **summarise(done), "same_results": same, **machine,
               "load_average_after": [round(x, 2) for x in os.getloadavg()],
               "folder": str(root)}
    print(json.dumps(summary), flush=True)
    (root / "bench_scaling.json").write_text(json.dumps(
        {"rounds": done, "summary": summary}, indent=1))
    for line in verdicts(summary):
        print(line)
    print(f"equal results in all {3 * args.rounds} runs: {'YES' if same else 'NO'}")
    if not same:
        sys.exit(1)


if __name__ == "__main__":
    main()
