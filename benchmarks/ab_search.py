"""A/B benchmark of the searches: this tree against another checkout of crplan (e.g. the
commit before a refactor), interleaved in one run.

    python benchmarks/ab_search.py --baseline /tmp/baseline/src [--suite all] [--pairs 50]

Two suites (``--suite m1``, ``whole-body`` or ``all``):

- ``m1``: the exact planner and the paper's A* at m = 1 (the hardware suite's section
  searches). Each side runs in its own worker process (its own numba cache and
  environment cache file), prepares the search once, and then plans the same start/goal
  pairs with the same objective as the hardware suite (combination 15, no wear), one pair
  at a time, alternating which side goes first.
- ``whole-body``: the whole-body bench's problems (this tree's ``scenes/problems.json``:
  2 sections of ``cc`` at m = 70 and m = 10), ``optimal`` (with ``--anytime`` also its
  anytime schedule run to the proven optimum), each problem planned once per round on
  each side (each side warmed up on it first), the sides alternating.

Reports medians per planner and environment (or problem) and the median of the
pair-by-pair (round-by-round) time ratios; checks both sides found paths of equal F.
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


WHOLE_BODY_WORKER = r'''
import json, sys, time
import crplan
from crplan.geometry.body import Body
from crplan.geometry.environments import build_environment
from crplan.geometry.scene import Scene
from crplan.geometry.section import SectionParameters
from crplan.planners.whole_body import SearchOptions, plan_whole_body
scenes = sys.argv[1]
MODES = {"optimal": None, "anytime": SearchOptions(time_limit=3600)}
with open(scenes + "/problems.json") as f:
    spec = json.load(f)
envs, bodies = {}, {}
def problem(i, m):
    if (i, m) not in bodies:
        if m not in envs:
            envs[m] = build_environment("cc", SectionParameters(steps_per_move=m))
        prob = spec["problems"][i]
        body = Body(envs[m], spec["sections"], Scene.load(scenes + "/" + prob["scene"]))
        start = body.indices_of_steps(prob["start_steps"]).tolist()
        goal = body.indices_of_steps(prob["goal_steps"]).tolist()
        for search in MODES.values():  # warm: kernels, bounds
            plan_whole_body(body, "optimal", start, goal=goal, search=search)
        bodies[(i, m)] = (body, start, goal)
    return bodies[(i, m)]
print(json.dumps({"ready": crplan.__file__}), flush=True)
for line in sys.stdin:
    i, m, mode = json.loads(line)
    body, start, goal = problem(i, m)
    t = time.perf_counter()
    r = plan_whole_body(body, "optimal", start, goal=goal, search=MODES[mode])
    print(json.dumps({"seconds": time.perf_counter() - t, "F": r.fitness,
                      "expansions": r.expansions}), flush=True)
'''


def _worker(src: str, *argv: str, code: str = WORKER) -> subprocess.Popen[str]:
    env = {**os.environ, "PYTHONPATH": src}
    proc = subprocess.Popen([sys.executable, "-c", code, *argv], stdin=subprocess.PIPE,
                            stdout=subprocess.PIPE, text=True, env=env, cwd="/")
    ready = json.loads(proc.stdout.readline())  # type: ignore[union-attr]
    if not ready["ready"].startswith(src):
        raise SystemExit(f"worker for {src} imported {ready['ready']}")
    return proc


def _ask(proc: subprocess.Popen[str], request: object) -> dict[str, float]:
    proc.stdin.write(json.dumps(request) + "\n")  # type: ignore[union-attr]
    proc.stdin.flush()  # type: ignore[union-attr]
    return json.loads(proc.stdout.readline())  # type: ignore[union-attr]


def _close(sides: dict[str, subprocess.Popen[str]]) -> None:
    for p in sides.values():
        p.stdin.close()  # type: ignore[union-attr]
        p.wait()


def _equal(a: float, b: float) -> bool:
    return abs(a - b) <= 1e-9 * max(1.0, abs(a))


def suite_m1(baseline: str, here: str, pairs: int, kinds: list[int]) -> list[dict[str, object]]:
    """The section searches at m = 1, pair by pair (see the module's docstring)."""
    import numpy as np

    rows: list[dict[str, object]] = []
    sizes = {1: 977_205, 2: 245_701}
    for kind in kinds:
        n_points = sizes[kind]
        sides = {"baseline": _worker(baseline, str(kind)), "this": _worker(here, str(kind))}
        rng = np.random.default_rng(kind)  # the hardware suite's pairs (its first 50)
        times: dict[str, dict[str, list[float]]] = {s: {"optimal": [], "astar": []}
                                                     for s in sides}
        same_f = 0
        for k in range(pairs):
            pair = tuple(int(x) for x in rng.integers(n_points, size=2))
            order = list(sides) if k % 2 == 0 else list(sides)[::-1]
            got = {side: _ask(sides[side], pair) for side in order}
            for side, r in got.items():
                for name in ("optimal", "astar"):
                    times[side][name].append(r[name])
            same_f += _equal(got["baseline"]["optimal_F"], got["this"]["optimal_F"])
        _close(sides)
        for name in ("optimal", "astar"):
            b, t = times["baseline"][name], times["this"][name]
            rows.append({"suite": "m1", "environment": kind, "planner": f"{name} (m=1)",
                         "pairs": pairs, "baseline_median_ms": 1e3 * statistics.median(b),
                         "this_median_ms": 1e3 * statistics.median(t),
                         "median_ratio_this_over_baseline":
                             statistics.median(x / y for x, y in zip(t, b)),
                         "optimal_equal_F": f"{same_f}/{pairs}"})
            print(json.dumps(rows[-1]), flush=True)
    return rows


def suite_whole_body(baseline: str, here: str, rounds: dict[int, int],
                     modes: tuple[str, ...] = ("optimal",)) -> list[dict[str, object]]:
    """The whole-body bench's problems, round by round (see the module's docstring)."""
    scenes = str(Path(here).parent / "scenes")
    with open(Path(scenes) / "problems.json") as f:
        problems = json.load(f)["problems"]
    sides = {"baseline": _worker(baseline, scenes, code=WHOLE_BODY_WORKER),
             "this": _worker(here, scenes, code=WHOLE_BODY_WORKER)}
    rows: list[dict[str, object]] = []
    try:
        for m, n_rounds in rounds.items():
            for i, prob, mode in ((i, p, mode) for i, p in enumerate(problems)
                                  for mode in modes):
                times: dict[str, list[float]] = {s: [] for s in sides}
                same_f, expansions = 0, {}
                for k in range(n_rounds):
                    order = list(sides) if k % 2 == 0 else list(sides)[::-1]
                    got = {side: _ask(sides[side], (i, m, mode)) for side in order}
                    for side, r in got.items():
                        times[side].append(r["seconds"])
                        expansions[side] = r["expansions"]
                    same_f += _equal(got["baseline"]["F"], got["this"]["F"])
                b, t = times["baseline"], times["this"]
                rows.append({"suite": "whole-body", "problem": prob["scene"], "m": m,
                             "planner": "optimal" if mode == "optimal" else
                             "optimal --time-limit 3600 (anytime, to the optimum)",
                             "rounds": n_rounds,
                             "baseline_median_ms": 1e3 * statistics.median(b),
                             "this_median_ms": 1e3 * statistics.median(t),
                             "median_ratio_this_over_baseline":
                                 statistics.median(x / y for x, y in zip(t, b)),
                             "equal_F": f"{same_f}/{n_rounds}",
                             "expansions": expansions})
                print(json.dumps(rows[-1]), flush=True)
    finally:
        _close(sides)
    return rows


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--baseline", required=True, help="src folder of the other checkout")
    ap.add_argument("--suite", choices=("m1", "whole-body", "all"), default="all")
    ap.add_argument("--pairs", type=int, default=50, help="m = 1 start/goal pairs [50]")
    ap.add_argument("--envs", default="1,2", help="m = 1 environments, e.g. 2 [1,2]")
    ap.add_argument("--rounds", default="70:15,10:3",
                    help="whole-body rounds per resolution, m:rounds,... [70:15,10:3]")
    ap.add_argument("--anytime", action="store_true",
                    help="whole-body: also the anytime schedule run to the proven optimum")
    ap.add_argument("--out", default="results/bench/ab_search.json")
    args = ap.parse_args()
    here = str(Path(__file__).resolve().parent.parent / "src")
    baseline = str(Path(args.baseline).resolve())
    rows: list[dict[str, object]] = []
    if args.suite in ("m1", "all"):
        rows += suite_m1(baseline, here, args.pairs, [int(k) for k in args.envs.split(",")])
    if args.suite in ("whole-body", "all"):
        rounds = {int(m): int(n) for m, n in (x.split(":") for x in args.rounds.split(","))}
        rows += suite_whole_body(baseline, here, rounds,
                                 ("optimal", "anytime") if args.anytime else ("optimal",))
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text(json.dumps(rows, indent=1))
    print(f"{len(rows)} rows (each printed as it came) written to {args.out}")


if __name__ == "__main__":
    main()
