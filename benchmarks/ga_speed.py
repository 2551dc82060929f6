"""The paper's GA, plain against compiled, side by side (issue 18).

Times whole plans (``plan_robot``: every section's objective, the GA, the result's
evaluation) at the paper's resolution, Environments 1 and 2, 2 and 4 sections, the
paper's GA (population 50, 3 generations, 13 genes), on the same random tasks and seeds
for both engines, taking turns 25 tasks at a time, warm (the kernel is loaded and run first;
that first call is timed apart). Also the GA alone (``plan_section``) per section.
By default on the thread's CPU time: on a shared machine a process descheduled for a
time slice (about 4 ms) would add it to some sub-millisecond plans and not to others.

    .venv/bin/python benchmarks/ga_speed.py [--tasks 200] [--clock cpu|wall]
                                            [--lifetime-tasks 1000] [--out F.json] [--json]

and a lifetime (``experiments.lifetime.simulate``) per engine, wall time.

Prints one row per environment and sections: medians in ms per plan and the speed-up;
``--json`` writes the rows as JSON to stdout.
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

from crplan.decision.ahp import preset_weights
from crplan.decision.objective import MultiFitness
from crplan.geometry.environments import build_environment
from crplan.geometry.global_environment import GlobalEnvironment
from crplan.planners.ga import GeneticPlanner
from crplan.planners.robot_plan import plan_robot
from crplan.provenance import provenance

#: Tasks each engine plans before the other takes its turn.
BLOCK = 25

FIRST_CALL = """
import time, numpy as np
from crplan.geometry.environments import build_environment
from crplan.decision.objective import MultiFitness
from crplan.planners.ga import GeneticPlanner
env = build_environment(1)
obj = MultiFitness(env, [1, 1, 1, 1], env.points[3])
t = time.perf_counter()
GeneticPlanner().plan_section(obj, 50, 3, np.random.default_rng(0))
print(time.perf_counter() - t)
"""


def first_call_seconds() -> float:
    """The compiled GA's first plan in a fresh process: importing numba and loading the
    kernel from numba's cache (compiling it if there is none)."""
    out = subprocess.run([sys.executable, "-c", FIRST_CALL], capture_output=True,
                         text=True, check=True)
    return float(out.stdout.split()[-1])


def _tasks(n_points: int, sections: int, count: int, seed: int) -> list[tuple]:
    rng = np.random.default_rng(seed)
    return [(rng.integers(n_points, size=sections).tolist(),
             rng.integers(n_points, size=sections).tolist(),
             int(rng.integers(1, 16))) for _ in range(count)]


def _timed(clock: Callable[[], float], fn: Callable[[], object]) -> float:
    t = clock()
    fn()
    return clock() - t


def time_plans(kind: int, sections: int, tasks: int, clock: Callable[[], float],
               block: int = BLOCK) -> dict[str, float]:
    """Median ms per plan (and per section, the GA alone) of each engine on ``clock``,
    the engines taking turns ``block`` tasks at a time (each runs warm, as in a lifetime;
    a change of the machine's load falls on both)."""
    env = build_environment(kind)
    genv = GlobalEnvironment.uniform(env, sections)
    engines = {"plain": GeneticPlanner(compiled=False), "compiled": GeneticPlanner()}
    plans: dict[str, list[float]] = {name: [] for name in engines}
    alone: dict[str, list[float]] = {name: [] for name in engines}
    todo = _tasks(env.n_points, sections, tasks, kind * 10 + sections)
    for first in range(0, tasks, block):
        for name, planner in engines.items():
            for i in range(first, min(first + block, tasks)):
                start, goal, combination = todo[i]
                weights = preset_weights(combination)
                plans[name].append(_timed(clock, lambda p=planner: plan_robot(
                    genv, p, start, goal, weights, seed=i)))
                obj = MultiFitness(env, weights, env.points[goal[0]])
                alone[name].append(_timed(clock, lambda p=planner: p.plan_section(
                    obj, start[0], goal[0], np.random.default_rng(i))))
    plain, compiled = (statistics.median(plans[n]) * 1e3 for n in engines)
    sp, sc = (statistics.median(alone[n]) * 1e3 for n in engines)
    return {"env": kind, "sections": sections, "points": env.n_points, "tasks": tasks,
            "plain_ms_per_plan": plain, "compiled_ms_per_plan": compiled,
            "speedup_plan": plain / compiled, "plain_ms_per_section": sp,
            "compiled_ms_per_section": sc, "speedup_section": sp / sc}


def time_lifetimes(tasks: int) -> list[dict[str, float]]:
    """A lifetime of ``tasks`` tasks per engine (Environment 2, 2 sections, combination 7,
    no maintenance stop): wall seconds of the whole run and the planning share the
    lifetime measures itself."""
    from crplan.experiments.lifetime import Setting, simulate

    weights = tuple(float(w) for w in preset_weights(7))
    rows = []
    for name, compiled in (("plain", False), ("compiled", True)):
        t = time.perf_counter()
        got = simulate(2, 2, Setting("ga", weights, params={"compiled": compiled}), tasks,
                       segment_limit=None)
        rows.append({"engine": name, "tasks": tasks, "wall_s": time.perf_counter() - t,
                     "plan_ms_per_task": got["seconds_per_task"] * 1e3})
    return rows


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--tasks", type=int, default=200, help="tasks per row (>= 1)")
    parser.add_argument("--json", action="store_true", help="rows as JSON on stdout")
    parser.add_argument("--clock", choices=("cpu", "wall"), default="cpu",
                        help="cpu: the thread's CPU time (a shared machine's other "
                             "processes do not count); wall: perf_counter")
    parser.add_argument("--lifetime-tasks", type=int, default=1000,
                        help="tasks of the lifetime run per engine (0: none)")
    parser.add_argument("--out", type=Path, help="also write the results as JSON here")
    args = parser.parse_args(argv)
    if args.tasks < 1:
        parser.error(f"--tasks {args.tasks}: expected a whole number >= 1")
    if args.lifetime_tasks < 0:
        parser.error(f"--lifetime-tasks {args.lifetime_tasks}: expected a whole number >= 0")
    first = first_call_seconds()
    env = build_environment(2)  # warm: the kernel loaded and run once here
    GeneticPlanner().plan_section(MultiFitness(env, [1, 1, 1, 1], env.points[3]), 30, 3,
                                  np.random.default_rng(0))
    clock = time.thread_time if args.clock == "cpu" else time.perf_counter
    rows = [time_plans(kind, sections, args.tasks, clock)
            for kind in (1, 2) for sections in (2, 4)]
    lifetimes = time_lifetimes(args.lifetime_tasks) if args.lifetime_tasks > 0 else []
    result = json.dumps({"first_call_s": first, "clock": args.clock, "rows": rows,
                         "lifetimes": lifetimes, "provenance": provenance()}, indent=1)
    if args.out is not None:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(result + "\n")
    if args.json:
        print(result)
        return 0
    print(f"compiled GA's first plan in a fresh process: {first:.2f} s wall (import + load)")
    print(f"medians of {args.tasks} tasks, {args.clock} time")
    print("env  sections  plain ms/plan  compiled ms/plan  speed-up  "
          "| GA alone: plain ms  compiled ms  speed-up")
    for r in rows:
        print(f"{r['env']:>3}  {r['sections']:>8}  {r['plain_ms_per_plan']:>13.3f}  "
              f"{r['compiled_ms_per_plan']:>16.3f}  {r['speedup_plan']:>7.1f}x  "
              f"| {r['plain_ms_per_section']:>16.3f}  {r['compiled_ms_per_section']:>11.4f}  "
              f"{r['speedup_section']:>7.1f}x")
    for r in lifetimes:
        print(f"lifetime, Environment 2, 2 sections, {r['tasks']} tasks, {r['engine']}: "
              f"{r['wall_s']:.2f} s wall, planning {r['plan_ms_per_task']:.3f} ms per task")
    return 0


if __name__ == "__main__":
    sys.exit(main())
