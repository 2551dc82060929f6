"""A/B benchmark of the exact planner and the paper's A* at m = 1: this tree against
another checkout of crplan (e.g. the commit before a refactor), interleaved in one run.

    python benchmarks/ab_search.py --baseline /tmp/baseline/src [--pairs 50]

Each side runs in its own worker process (its own numba cache and environment cache
file), prepares the search once, and then plans the same start/goal pairs with the same
objective as the hardware suite (combination 15, no wear), one pair at a time,
alternating which side goes first. Reports medians per planner and environment and the
median of the pair-by-pair time ratios; checks both sides found paths of equal F.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
from pathlib import Path

WORKER = r'''
import json, sys, time
import numpy as np
import crplan
from crplan.decision.ahp import preset_weights
from crplan.decision.objective import MultiFitness
from crplan.geometry.cache import load_environment
from crplan.geometry.section import SectionParameters
from crplan.planners import make_planner
from crplan.planners.graph_search import prepare_search
kind = int(sys.argv[1])
env = load_environment(kind, SectionParameters(steps_per_move=1))
prepare_search(env)
base = MultiFitness(env, preset_weights(15), env.points[0])
planners = {n: make_planner(n) for n in ("optimal", "astar")}
rng = np.random.default_rng(0)
print(json.dumps({"ready": crplan.__file__}), flush=True)
for line in sys.stdin:
    s, g = json.loads(line)
    obj = base.with_goal(env.points[g])
    out = {}
    for name, p in planners.items():
        t = time.perf_counter()
        path = p.plan_section(obj, s, g, rng).path
        out[name] = time.perf_counter() - t
        out[name + "_F"] = obj.evaluate(path).fitness
    print(json.dumps(out), flush=True)
'''


def _worker(src: str, kind: int) -> subprocess.Popen[str]:
    env = {**os.environ, "PYTHONPATH": src}
    proc = subprocess.Popen([sys.executable, "-c", WORKER, str(kind)], stdin=subprocess.PIPE,
                            stdout=subprocess.PIPE, text=True, env=env, cwd="/")
    ready = json.loads(proc.stdout.readline())  # type: ignore[union-attr]
    if not ready["ready"].startswith(src):
        raise SystemExit(f"worker for {src} imported {ready['ready']}")
    return proc


def _ask(proc: subprocess.Popen[str], pair: tuple[int, int]) -> dict[str, float]:
    proc.stdin.write(json.dumps(pair) + "\n")  # type: ignore[union-attr]
    proc.stdin.flush()  # type: ignore[union-attr]
    return json.loads(proc.stdout.readline())  # type: ignore[union-attr]


def main() -> None:
    import numpy as np

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--baseline", required=True, help="src folder of the other checkout")
    ap.add_argument("--pairs", type=int, default=50)
    ap.add_argument("--envs", default="1,2", help="environments, e.g. 2")
    ap.add_argument("--out", default="results/bench/ab_search.json")
    args = ap.parse_args()
    here = str(Path(__file__).resolve().parent.parent / "src")
    rows = []
    sizes = {1: 977_205, 2: 245_701}
    for kind in (int(k) for k in args.envs.split(",")):
        n_points = sizes[kind]
        sides = {"baseline": _worker(str(Path(args.baseline).resolve()), kind),
                 "this": _worker(here, kind)}
        rng = np.random.default_rng(kind)  # the hardware suite's pairs (its first 50)
        times: dict[str, dict[str, list[float]]] = {s: {"optimal": [], "astar": []}
                                                     for s in sides}
        same_f = 0
        for k in range(args.pairs):
            pair = tuple(int(x) for x in rng.integers(n_points, size=2))
            order = list(sides) if k % 2 == 0 else list(sides)[::-1]
            got = {side: _ask(sides[side], pair) for side in order}
            for side, r in got.items():
                for name in ("optimal", "astar"):
                    times[side][name].append(r[name])
            fb, ft = got["baseline"]["optimal_F"], got["this"]["optimal_F"]
            same_f += abs(fb - ft) <= 1e-9 * max(1.0, abs(fb))
        for p in sides.values():
            p.stdin.close()  # type: ignore[union-attr]
            p.wait()
        for name in ("optimal", "astar"):
            b, t = times["baseline"][name], times["this"][name]
            rows.append({"environment": kind, "planner": f"{name} (m=1)", "pairs": args.pairs,
                         "baseline_median_ms": 1e3 * statistics.median(b),
                         "this_median_ms": 1e3 * statistics.median(t),
                         "median_ratio_this_over_baseline":
                             statistics.median(x / y for x, y in zip(t, b)),
                         "optimal_equal_F": f"{same_f}/{args.pairs}"})
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text(json.dumps(rows, indent=1))
    for r in rows:
        print(json.dumps(r))


if __name__ == "__main__":
    main()
