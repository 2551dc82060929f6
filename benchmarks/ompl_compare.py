"""OMPL side by side with crplan's whole-body planners (issue 17): a benchmark, not a test.

The problems are ``scenes/problems.json`` (a 2-section constant-curvature robot, start
and goal in motor steps, five scenes from open to a narrow passage), or with
``--problems problems_4.json`` the paper's 4-section robot (an 8-D motor space; crplan's
``optimal`` only, the paper's A* left out). For each scene:

- crplan: ``optimal`` (exact on the motor grid) and ``astar`` (the paper's) at each
  ``steps_per_move`` m, warm (compiled first), the median of ``--repeat`` runs; and
  ``optimal --time-limit`` (anytime, one run): its time to a first path and its best F
  after 0.1 s;
- OMPL (``pip install 'crplan[bench]'``): RRT*, PRM* and AORRTC in the continuous 4-D
  motor space (|s| <= 350 steps), the state validity checker crplan's own
  (:meth:`Body.clearance` >= 0 at real-valued motor positions), a motion validator that
  proves a straight motion free with the body's per-step bound (:meth:`Body.step_bound`:
  no backbone sample moves more than that per motor step, so from a state of clearance
  ``c`` the next ``c / bound`` steps are free; a motion whose clearance falls below
  ``MIN_CLEARANCE_MM`` on the way is refused, conservatively), objective OMPL's path
  length in motor space (a Python objective in the end tip's space deadlocks PRM*'s
  solution thread, see docs/decisions.md). Each run records the time to its first
  solution, then continues the same planner to 0.1 s and 1 s of planning.
- OMPL's paths are snapped to each grid (:func:`snap`: the fewest single-motor moves of
  ``m`` steps through the grid cells around the densely resampled path, every state and
  move checked by crplan's checker at every motor step), then scored by crplan's
  :func:`evaluate_path` -- the same criteria and weights as crplan's plans (all four,
  weights 1). A run succeeds when it has a snapped, collision-free grid path.

Each (seed, planner) runs in its own process: OMPL's seed (``RNG.setSeed``) takes effect
only before its first sampler, and a crashing planner takes only its own runs with it.

Usage: ``python benchmarks/ompl_compare.py [--seeds 10] [--out results/bench/ompl.json]``.
Without OMPL it prints why and exits 0.
"""

from __future__ import annotations

import argparse
import collections
import itertools
import json
import math
import statistics
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
PROBLEMS = ROOT / "scenes" / "problems.json"
OMPL_PLANNERS = ("RRTstar", "PRMstar", "AORRTC")
CHECKPOINTS = (0.1, 1.0)  # seconds of planning at which the best path is scored
#: A motion is refused where its clearance falls below this on the way (mm): the bound
#: then allows steps too small to finish.
MIN_CLEARANCE_MM = 0.05


def have_ompl() -> bool:
    try:
        import ompl.base  # noqa: F401
        import ompl.geometric  # noqa: F401
    except ImportError:
        return False
    return True


# ---------------------------------------------------------------- the problems
def load_problems(name: str = PROBLEMS.name) -> dict[str, Any]:
    return json.loads((PROBLEMS.parent / name).read_text())


def make_body(scene_file: str, m: int, sections: int = 2) -> Any:
    from crplan.geometry.body import Body
    from crplan.geometry.environments import build_environment
    from crplan.geometry.scene import Scene
    from crplan.geometry.section import SectionParameters

    env = build_environment("cc", SectionParameters(steps_per_move=m))
    return Body(env, sections, Scene.load(ROOT / "scenes" / scene_file))


def grid_index(body: Any) -> dict[tuple[int, int], int]:
    """Motor steps (s1, s2) -> the stop's index."""
    return {(int(a), int(b)): i for i, (a, b) in enumerate(body.stop_steps)}


def snap(path: np.ndarray, body: Any) -> list[list[int]] | None:
    """A continuous path in motor space (P, 2 x sections steps) as a grid path of
    ``body``, or
    ``None`` where the grid has no free path along it.

    The path is resampled every m / 4 steps; the grid cells of the hypercube around each
    sample (each motor rounded down or up to a multiple of m) form a corridor; the grid
    path is the fewest single-motor moves of m steps from the start's cell to the goal's
    within the corridor, every state and every move (each intermediate motor step)
    collision-free by crplan's checker. Returns the states (stop indices)."""
    m = body.env.section.steps_per_move
    top = body.env.section.motor_range // 2 // m
    dense = [path[0]]
    for a, b in zip(path[:-1], path[1:]):
        n = max(1, int(math.ceil(np.abs(b - a).max() / (m / 4))))
        dense += [a + (b - a) * (k / n) for k in range(1, n + 1)]
    corridor: set[tuple[int, ...]] = set()
    for p in dense:
        q = p / m
        options = [sorted({int(np.clip(np.floor(v), -top, top)),
                           int(np.clip(np.ceil(v), -top, top))}) for v in q]
        corridor.update(itertools.product(*options))
    index = grid_index(body)

    def stops(cell: tuple[int, ...]) -> list[int]:
        return [index[(cell[2 * j] * m, cell[2 * j + 1] * m)] for j in range(len(cell) // 2)]

    start = tuple(int(v) for v in np.rint(path[0] / m))
    goal = tuple(int(v) for v in np.rint(path[-1] / m))
    parent: dict[tuple[int, ...], tuple[int, ...] | None] = {start: None}
    queue = collections.deque([start])
    while queue and goal not in parent:
        cell = queue.popleft()
        here = stops(cell)
        for k in range(len(cell)):
            for sign in (-1, 1):
                nxt = list(cell)
                nxt[k] += sign
                key = tuple(nxt)
                if key in parent or key not in corridor:
                    continue
                target = stops(key)[k // 2]
                if body.move_clearance(here, k // 2, target) < 0:
                    continue
                parent[key] = cell
                queue.append(key)
    if goal not in parent:
        return None
    cells = [goal]
    while parent[cells[-1]] is not None:
        cells.append(parent[cells[-1]])  # type: ignore[arg-type]
    return [stops(c) for c in reversed(cells)]


def score(body: Any, states: list[list[int]] | None) -> dict[str, Any]:
    from crplan.planners.whole_body import evaluate_path

    if states is None:
        return {"fitness": None, "collision_free": False,
                "snapped": "no collision-free grid path along it"}
    r = evaluate_path(body, states)
    return {"fitness": r.fitness, "distance_mm": r.criteria["distance"],
            "moves": len(states) - 1, "clearance_mm": r.clearance_mm,
            "collision_free": r.collision_free}


# ---------------------------------------------------------------- crplan
def run_crplan(problem: dict[str, Any], m: int, repeat: int, sections: int = 2
               ) -> list[dict[str, Any]]:
    """crplan's ``optimal`` and ``astar`` (2 sections) on one problem, warm, the median
    of ``repeat`` runs; the paper's A* below m = 70 capped as in the bench suite (a row
    that says it gave up); ``optimal --time-limit`` (one run): its first path."""
    from crplan.errors import NoPath
    from crplan.experiments.whole_body_bench import ASTAR_EXPANSIONS_AT_FINE, anytime_row
    from crplan.planners.whole_body import DEFAULT_MAX_EXPANSIONS, plan_whole_body

    body = make_body(problem["scene"], m, sections)
    start = body.indices_of_steps(problem["start_steps"]).tolist()
    goal = body.indices_of_steps(problem["goal_steps"]).tolist()
    rows = []
    for planner in ("optimal", "astar") if sections == 2 else ("optimal",):
        cap = ASTAR_EXPANSIONS_AT_FINE if planner == "astar" and m < 70 \
            else DEFAULT_MAX_EXPANSIONS
        t = time.perf_counter()
        try:
            plan_whole_body(body, planner, start, goal=goal, max_expansions=cap)  # warm
            runs = [plan_whole_body(body, planner, start, goal=goal, max_expansions=cap)
                    for _ in range(repeat)]
        except NoPath as exc:
            print(f"crplan {planner} {problem['scene']} m={m}: {exc}", file=sys.stderr)
            rows.append({"scene": problem["scene"], "m": m, "planner": f"crplan {planner}",
                         "fitness": None, "note": str(exc)})
            continue
        print(f"crplan {planner} {problem['scene']} m={m}: {runs[-1].seconds:.3f} s a plan "
              f"({time.perf_counter() - t:.1f} s wall for {repeat + 1})", file=sys.stderr)
        r = runs[-1]
        rows.append({"scene": problem["scene"], "m": m, "planner": f"crplan {planner}",
                     "fitness": r.fitness, "distance_mm": r.criteria["distance"],
                     "moves": len(r.states) - 1, "clearance_mm": r.clearance_mm,
                     "collision_free": r.collision_free, "expansions": r.expansions,
                     "seconds": statistics.median(x.seconds for x in runs)})
    a = anytime_row(body, start, goal)
    rows.append({"scene": problem["scene"], "m": m, "planner": "crplan optimal --time-limit",
                 "first_solution_s": a["first_path_ms"] / 1000, "first_fitness": a["first_F"],
                 "fitness_after_0.1s": a["F_at_0.1s"], "bound_after_0.1s": a["bound_at_0.1s"],
                 "fitness": a["F"], "seconds": a["proven_ms"] / 1000})
    return rows


# ---------------------------------------------------------------- OMPL (one process)
def _ompl_setup(body: Any) -> tuple[Any, Any]:
    """OMPL's space information for ``body``: bounds, crplan's validity checker, the
    bound-proved motion validator."""
    from ompl import base as ob

    half = body.env.section.motor_range / 2
    dim = 2 * body.n_sections
    space = ob.RealVectorStateSpace(dim)
    bounds = ob.RealVectorBounds(dim)
    bounds.setLow(-half)
    bounds.setHigh(half)
    space.setBounds(bounds)
    si = ob.SpaceInformation(space)
    per_step = np.array([body.step_bound(k) for k in range(body.n_sections)])

    def clearance(x: np.ndarray) -> float:
        return body.clearance(x.reshape(body.n_sections, 2))

    def valid(state: Any) -> bool:
        return clearance(np.array([state[i] for i in range(dim)])) >= 0

    class BoundMotionValidator(ob.MotionValidator):
        def checkMotion(self, s1: Any, s2: Any) -> bool:  # noqa: N802 (OMPL's name)
            a = np.array([s1[i] for i in range(dim)])
            b = np.array([s2[i] for i in range(dim)])
            d = b - a
            # most any backbone sample moves over the whole motion (mm)
            reach = float(per_step @ np.hypot(d[0::2], d[1::2]))
            t, c = 0.0, clearance(a)
            while True:
                if c < MIN_CLEARANCE_MM:
                    return False
                if reach <= 0 or t + c / reach >= 1.0:
                    return clearance(b) >= 0
                t += c / reach
                c = clearance(a + t * d)

    si.setStateValidityChecker(valid)
    validator = BoundMotionValidator(si)
    si.setMotionValidator(validator)
    si.setup()
    return si, validator


def _solution(pdef: Any, start: np.ndarray, goal: np.ndarray,
              flags: dict[str, int]) -> np.ndarray | None:
    """The best exact solution's states (P, motors), or ``None``; a "solution" that does not
    run from the start to the goal (AORRTC's zero-length paths in these bindings) is
    counted in ``flags`` and not taken."""
    if not pdef.hasExactSolution():
        return None
    path = pdef.getSolutionPath()
    states = np.array([[s[i] for i in range(start.size)] for s in path.getStates()])
    if len(states) < 2 or not (np.allclose(states[0], start, atol=1e-6)
                               and np.allclose(states[-1], goal, atol=1e-6)):
        flags["not_start_to_goal"] = flags.get("not_start_to_goal", 0) + 1
        return None
    return states


def ompl_run(planner_name: str, problem: dict[str, Any], grids: list[int],
             budget: float, sections: int = 2) -> dict[str, Any]:
    """One OMPL planner on one problem: time to first solution, the best path at each
    checkpoint snapped to every grid and scored."""
    from ompl import base as ob
    from ompl import geometric as og

    bodies = {m: make_body(problem["scene"], m, sections) for m in grids}
    si, _validator = _ompl_setup(bodies[grids[0]])
    start, goal = si.allocState(), si.allocState()
    a = np.ravel(problem["start_steps"]).astype(float)
    b = np.ravel(problem["goal_steps"]).astype(float)
    for i in range(a.size):
        start[i] = a[i]
        goal[i] = b[i]
    flags: dict[str, int] = {}
    pdef = ob.ProblemDefinition(si)
    pdef.setStartAndGoalStates(start, goal)
    objective = ob.PathLengthOptimizationObjective(si)
    objective.setCostThreshold(ob.Cost(math.inf))  # stop at the first solution
    pdef.setOptimizationObjective(objective)
    planner = getattr(og, planner_name)(si)
    planner.setProblemDefinition(pdef)
    planner.setup()
    t0 = time.perf_counter()
    planner.solve(budget)
    first = time.perf_counter() - t0
    best = _solution(pdef, a, b, flags)
    out: dict[str, Any] = {"first_solution_s": first if best is not None else None,
                           "checkpoints": {}, "flags": flags}
    objective.setCostThreshold(ob.Cost(0.0))  # from here: optimise until the time is up
    for at in CHECKPOINTS:
        left = at - (time.perf_counter() - t0)
        if left > 0:
            pdef.clearSolutionPaths()
            planner.solve(left)
            found = _solution(pdef, a, b, flags)
            best = found if found is not None else best
        out["checkpoints"][str(at)] = None if best is None else {
            "motor_length_steps": float(np.linalg.norm(np.diff(best, axis=0), axis=1).sum()),
            "grids": {str(m): score(bodies[m], snap(best, bodies[m])) for m in grids}}
    return out


def worker(spec: dict[str, Any]) -> None:
    """``--worker JSON``: one seed and one planner on every problem, JSON on stdout."""
    from ompl import util as ou

    ou.RNG.setSeed(int(spec["seed"]))
    ou.setLogLevel(ou.LogLevel.LOG_NONE)
    file = load_problems(spec["problems"])
    results = []
    for problem in file["problems"]:
        if spec["scenes"] and problem["scene"] not in spec["scenes"]:
            continue
        r = ompl_run(spec["planner"], problem, spec["grids"], spec["budget"],
                     file["sections"])
        results.append({"scene": problem["scene"], **r})
    print(json.dumps(results))


# ---------------------------------------------------------------- the report
def run_ompl(seeds: int, grids: list[int], scenes: list[str], planners: list[str],
             budget: float, problems: str = PROBLEMS.name
             ) -> tuple[list[dict[str, Any]], dict[str, str]]:
    runs, failures = [], {}
    for planner in planners:
        for seed in range(1, seeds + 1):
            spec = {"seed": seed, "planner": planner, "grids": grids, "scenes": scenes,
                    "budget": budget, "problems": problems}
            t = time.perf_counter()
            proc = subprocess.run([sys.executable, __file__, "--worker", json.dumps(spec)],
                                  capture_output=True, text=True, timeout=600)
            print(f"OMPL {planner} seed {seed}: exit {proc.returncode}, "
                  f"{time.perf_counter() - t:.1f} s wall", file=sys.stderr)
            if proc.returncode != 0:
                tail = (proc.stderr.strip().splitlines() or ["(no output)"])[-1]
                failures[f"{planner} seed {seed}"] = (f"exit {proc.returncode}: "
                                                      f"{tail[:200]}")
                continue
            for r in json.loads(proc.stdout.strip().splitlines()[-1]):
                runs.append({"planner": planner, "seed": seed, **r})
    return runs, failures


def _median(values: list[float]) -> float | None:
    return statistics.median(values) if values else None


def summarise(runs: list[dict[str, Any]], crplan_rows: list[dict[str, Any]],
              planners: list[str], grids: list[int], seeds: int) -> list[dict[str, Any]]:
    """One row per scene, grid and planner: OMPL's success rate, time to first solution,
    F after each checkpoint (median over successful runs, and best), beside crplan's."""
    rows = list(crplan_rows)
    scenes = sorted({r["scene"] for r in crplan_rows}, key=[r["scene"] for r in
                                                             crplan_rows].index)
    for scene in scenes:
        for m in grids:
            for planner in planners:
                mine = [r for r in runs if r["scene"] == scene and r["planner"] == planner]
                row: dict[str, Any] = {"scene": scene, "m": m, "planner": f"OMPL {planner}",
                                       "runs": seeds}
                firsts = [r["first_solution_s"] for r in mine
                          if r["first_solution_s"] is not None]
                row["solved"] = len(firsts)
                row["first_solution_s"] = _median(firsts)
                for at in CHECKPOINTS:
                    scored = [r["checkpoints"][str(at)]["grids"][str(m)] for r in mine
                              if r["checkpoints"][str(at)] is not None]
                    free = [s for s in scored if s["collision_free"]]
                    row[f"free_after_{at}s"] = len(free)
                    row[f"fitness_after_{at}s"] = _median([s["fitness"] for s in free])
                    row[f"best_fitness_after_{at}s"] = (min(s["fitness"] for s in free)
                                                        if free else None)
                rows.append(row)
    return rows


def verdicts(rows: list[dict[str, Any]], grids: list[int]) -> list[dict[str, Any]]:
    """Per scene and grid: does OMPL's best path after 1 s cost more than the optimum?"""
    out = []
    for scene in dict.fromkeys(r["scene"] for r in rows):
        for m in grids:
            opt = next(r for r in rows if r["scene"] == scene and r["m"] == m
                       and r["planner"] == "crplan optimal")
            ompl = [r["best_fitness_after_1.0s"] for r in rows if r["scene"] == scene and
                    r["m"] == m and r["planner"].startswith("OMPL") and
                    r.get("best_fitness_after_1.0s") is not None]
            best = min(ompl) if ompl else None
            out.append({"scene": scene, "m": m, "optimal_fitness": opt["fitness"],
                        "ompl_best_after_1s": best,
                        "ompl_costs_more": None if best is None or opt["fitness"] is None
                        else best > opt["fitness"] + 1e-9})
    return out


def _fmt(v: Any, digits: int = 1) -> str:
    if v is None:
        return "-"
    if isinstance(v, float):
        return f"{v:.{digits}f}"
    return str(v)


def table(rows: list[dict[str, Any]]) -> str:
    head = ["scene", "m", "planner", "solved", "first (s)", "free@0.1s", "F@0.1s med",
            "free@1s", "F@1s med", "F@1s best", "crplan F", "crplan (s)"]
    lines = [" | ".join(head), " | ".join("---" for _ in head)]
    for r in rows:
        if r["planner"].endswith("--time-limit"):
            cells = [r["scene"], r["m"], r["planner"], "1/1", _fmt(r["first_solution_s"], 3),
                     "-", _fmt(r["fitness_after_0.1s"]), "-", "-", "-", _fmt(r["fitness"]),
                     _fmt(r.get("seconds"), 4)]
        elif r["planner"].startswith("crplan"):
            cells = [r["scene"], r["m"], r["planner"], "-", "-", "-", "-", "-", "-", "-",
                     _fmt(r["fitness"]), _fmt(r.get("seconds"), 4)]
        else:
            cells = [r["scene"], r["m"], r["planner"], f"{r['solved']}/{r['runs']}",
                     _fmt(r["first_solution_s"], 3), f"{r['free_after_0.1s']}/{r['runs']}",
                     _fmt(r["fitness_after_0.1s"]), f"{r['free_after_1.0s']}/{r['runs']}",
                     _fmt(r["fitness_after_1.0s"]), _fmt(r["best_fitness_after_1.0s"]), "-",
                     "-"]
        lines.append(" | ".join(str(c) for c in cells))
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seeds", type=int, default=10, help="OMPL runs per planner and scene")
    p.add_argument("--grids", default="70,10", help="steps_per_move values (default 70,10)")
    p.add_argument("--scenes", default="", help="scene files to run (default: all)")
    p.add_argument("--planners", default=",".join(OMPL_PLANNERS))
    p.add_argument("--budget", type=float, default=1.0, help="OMPL seconds per run")
    p.add_argument("--repeat", type=int, default=5, help="crplan runs per plan (median)")
    p.add_argument("--out", default=str(ROOT / "results" / "bench" / "ompl.json"))
    p.add_argument("--problems", default=PROBLEMS.name,
                   help="problem file in scenes/ (default problems.json; problems_4.json: "
                   "the 4-section robot)")
    p.add_argument("--worker", help=argparse.SUPPRESS)
    args = p.parse_args(argv)
    if args.worker:
        worker(json.loads(args.worker))
        return 0
    if not have_ompl():
        print("OMPL side by side skipped: OMPL's Python bindings are not installed "
              "(pip install 'crplan[bench]' or pip install 'ompl>=2.0.1')")
        return 0
    grids = [int(v) for v in args.grids.split(",")]
    scenes = [s for s in args.scenes.split(",") if s]
    planners = [s for s in args.planners.split(",") if s]
    file = load_problems(args.problems)
    problems = [q for q in file["problems"] if not scenes or q["scene"] in scenes]
    t0 = time.perf_counter()
    crplan_rows = [row for q in problems for m in grids
                   for row in run_crplan(q, m, args.repeat, file["sections"])]
    runs, failures = run_ompl(args.seeds, grids, scenes, planners, args.budget,
                              args.problems)
    rows = summarise(runs, crplan_rows, planners, grids, args.seeds)
    result = {"about": "OMPL against crplan's whole-body planners (benchmarks/ompl_compare.py)",
              "command": "python benchmarks/ompl_compare.py " + " ".join(argv or sys.argv[1:]),
              "seeds": args.seeds, "budget_s": args.budget, "rows": rows,
              "verdicts": verdicts(rows, grids), "failures": failures, "runs": runs,
              "seconds": time.perf_counter() - t0}
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(result, indent=1))
    print(table(rows))
    for v in result["verdicts"]:
        print(f"{v['scene']} m={v['m']}: optimum F {_fmt(v['optimal_fitness'])}, OMPL best "
              f"after 1 s {_fmt(v['ompl_best_after_1s'])}: costs more: {v['ompl_costs_more']}")
    for k, v in failures.items():
        print(f"failed: {k}: {v}")
    print(f"written {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
