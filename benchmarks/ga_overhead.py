"""Whole GA plans of this checkout against an older crplan's, on the same tasks (issue 18).

Times ``plan_robot`` with the paper's GA, warm, on ``benchmarks/ga_speed.py``'s tasks and
seeds (Environments 1 and 2, 2 and 4 sections), in child processes that take turns:
the older code's GA (``--base``: its ``src`` folder, e.g. a worktree of the commit before
the GA was compiled), then this checkout's plain and compiled GA, ``--rounds`` times, so
that a change of the machine's load falls on all three. Each child checks that its plans
are those of the others (the sum of their F, bit for bit).

    .venv/bin/python benchmarks/ga_overhead.py --base /tmp/ga_base/src [--tasks 300]
                                               [--rounds 3] [--json]

Prints the median ms per plan (thread CPU time) of each and the ratios.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROWS = ((1, 2), (1, 4), (2, 2), (2, 4))
HERE = Path(__file__).resolve().parents[1] / "src"


def child(engine: str, tasks: int) -> dict:
    """Per-plan CPU seconds of ``engine`` (``plain`` or ``compiled``) on every row, and
    the sum of the plans' F per row (whatever crplan is on the path)."""
    import numpy as np

    from crplan.decision.ahp import preset_weights
    from crplan.geometry.environments import build_environment
    from crplan.geometry.global_environment import GlobalEnvironment
    from crplan.planners.ga import GeneticPlanner
    from crplan.planners.robot_plan import plan_robot

    planner = GeneticPlanner() if engine == "base" else GeneticPlanner(
        compiled=engine == "compiled")
    out = {}
    for kind, sections in ROWS:
        env = build_environment(kind)
        genv = GlobalEnvironment.uniform(env, sections)
        rng = np.random.default_rng(kind * 10 + sections)  # ga_speed.py's tasks
        todo = [(rng.integers(env.n_points, size=sections).tolist(),
                 rng.integers(env.n_points, size=sections).tolist(),
                 int(rng.integers(1, 16))) for _ in range(tasks)]
        for start, goal, combination in todo[:20]:  # warm: kernel loaded, caches filled
            plan_robot(genv, planner, start, goal, preset_weights(combination), seed=0)
        seconds, total = [], 0.0
        for i, (start, goal, combination) in enumerate(todo):
            weights = preset_weights(combination)
            t = time.thread_time()
            result = plan_robot(genv, planner, start, goal, weights, seed=i)
            seconds.append(time.thread_time() - t)
            total += result.fitness
        out[f"{kind},{sections}"] = {"seconds": seconds, "fitness_sum": total.hex()}
    return out


def _run(engine: str, src: Path, tasks: int) -> dict:
    env = dict(os.environ, PYTHONPATH=str(src))
    got = subprocess.run([sys.executable, __file__, "--child", engine, "--tasks", str(tasks)],
                         env=env, capture_output=True, text=True, check=True)
    return json.loads(got.stdout)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--base", type=Path, help="an older crplan's src folder")
    parser.add_argument("--tasks", type=int, default=300, help="tasks per row (>= 1)")
    parser.add_argument("--rounds", type=int, default=3, help="turns of the three (>= 1)")
    parser.add_argument("--json", action="store_true", help="rows as JSON on stdout")
    parser.add_argument("--child", choices=("base", "plain", "compiled"), help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.tasks < 1:
        parser.error(f"--tasks {args.tasks}: expected a whole number >= 1")
    if args.child:
        print(json.dumps(child(args.child, args.tasks)))
        return 0
    if args.rounds < 1:
        parser.error(f"--rounds {args.rounds}: expected a whole number >= 1")
    if args.base is None or not (args.base / "crplan").is_dir():
        parser.error(f"--base {args.base}: expected a src folder holding crplan")
    runs: dict[str, list[dict]] = {"base": [], "plain": [], "compiled": []}
    for _ in range(args.rounds):
        for engine in runs:
            runs[engine].append(_run(engine, args.base if engine == "base" else HERE,
                                     args.tasks))
    rows = []
    for kind, sections in ROWS:
        key = f"{kind},{sections}"
        sums = {r[key]["fitness_sum"] for engine in runs for r in runs[engine]}
        ms = {engine: statistics.median(s for r in runs[engine] for s in r[key]["seconds"]) * 1e3
              for engine in runs}
        rows.append({"env": kind, "sections": sections, "tasks": args.tasks,
                     "rounds": args.rounds, "same_plans": len(sums) == 1,
                     "base_ms_per_plan": ms["base"], "plain_ms_per_plan": ms["plain"],
                     "compiled_ms_per_plan": ms["compiled"],
                     "base_over_plain": ms["base"] / ms["plain"],
                     "base_over_compiled": ms["base"] / ms["compiled"]})
    if args.json:
        print(json.dumps(rows, indent=1))
        return 0
    print(f"medians of {args.rounds} x {args.tasks} plans per row, thread CPU time, ms/plan")
    print("env  sections  base (older)  plain (now)  compiled (now)  base/plain  "
          "base/compiled  same plans")
    for r in rows:
        print(f"{r['env']:>3}  {r['sections']:>8}  {r['base_ms_per_plan']:>12.3f}  "
              f"{r['plain_ms_per_plan']:>11.3f}  {r['compiled_ms_per_plan']:>14.3f}  "
              f"{r['base_over_plain']:>9.1f}x  {r['base_over_compiled']:>12.1f}x  "
              f"{r['same_plans']}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
