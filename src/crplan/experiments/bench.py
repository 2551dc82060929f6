"""Benchmarks (``crplan bench`` / ``make bench``): timings live here, never in tests.

Suites:

- ``paper``: per-plan time of ga, astar and optimal for 2- and 4-section robots in both
  environments at the paper's resolution, beside the paper's Table 5 seconds (measured
  on an Intel Core i5-10310U: a different machine); 2-section nearest lookup.
- ``hardware``: Environments 1 and 2 at the hardware limit (m = 1): build time and peak
  memory; astar and optimal against networkx's ``astar_path`` and scipy's ``dijkstra``
  on the same graph and edge costs, in the same run.
- ``resolution``: time per plan of every planner against points per arc, with the
  fitted growth exponent.
- ``startup``: wall time of whole ``crplan`` processes (``--help``, ``env info``, a
  paper-scale ``plan``) beside a bare ``python -c "import numpy"``, runs interleaved,
  with each command's median as a ratio to the baseline's.
- ``mechanics``: the Cosserat-rod model's solve times and the prototype's model-error
  table (:mod:`crplan.experiments.mechanics_bench`).
"""

from __future__ import annotations

import json
import platform
import statistics
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from crplan.app.tables import format_table
from crplan.errors import ParameterError

# The suites import the planners when they run: ``crplan bench`` is registered with the
# CLI's parser, which is built for every command and must stay cheap to import.

SUITES = ("paper", "hardware", "resolution", "startup", "whole-body", "mechanics")
PAPER_START = (50, 47, 30, 30)
PAPER_GOAL = (3, 14, 60, 29)


def median_time(fn: Callable[[], Any], repeat: int) -> float:
    """The median wall time (s) of ``repeat`` calls of ``fn``."""
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return statistics.median(times)


def suite_paper(repeat: int = 100) -> list[dict[str, Any]]:
    from crplan.decision.ahp import preset_weights
    from crplan.experiments.paper import paper_table5_average
    from crplan.geometry.environments import build_environment
    from crplan.geometry.global_environment import GlobalEnvironment
    from crplan.planners import make_planner
    from crplan.planners.robot_plan import plan_robot

    rows = []
    paper = paper_table5_average()
    for env_kind in (1, 2):
        env = build_environment(env_kind)
        for sections in (2, 4):
            g = GlobalEnvironment.uniform(env, sections)
            start, goal = PAPER_START[:sections], PAPER_GOAL[:sections]
            for name in ("ga", "astar", "optimal"):
                planner = make_planner(name)
                per_combination = []
                for c in range(1, 16):
                    w = preset_weights(c)
                    seeds = iter(range(10**6))
                    per_combination.append(median_time(
                        lambda: plan_robot(g, planner, start, goal, w, seed=next(seeds)),
                        max(3, repeat // 15)))
                ours = statistics.mean(per_combination)
                theirs = paper.get((env_kind, sections, name))
                rows.append({
                    "suite": "paper", "environment": env_kind, "sections": sections,
                    "planner": name, "seconds": ours, "paper_seconds": theirs,
                    "speedup_vs_paper": (theirs / ours) if theirs else None,
                })
    env = build_environment(1)
    g = GlobalEnvironment.uniform(env, 2)
    rng = np.random.default_rng(0)
    pts = rng.uniform([-200, -200, 0], [200, 200, 280], size=(50, 3))
    it = iter(pts)
    g.nearest(pts[0], 5)
    t = median_time(lambda: g.nearest(next(it), 5), 49)
    rows.append({"suite": "paper", "environment": 1, "sections": 2, "planner": "nearest(k=5)",
                 "seconds": t, "paper_seconds": None, "speedup_vs_paper": None})
    return rows


_BUILD_SNIPPET = """
import resource, time, json, tempfile, os
from crplan.geometry.cache import load_environment
from crplan.geometry.environments import build_environment
from crplan.geometry.section import SectionParameters
sec = SectionParameters(steps_per_move=1)
t = time.perf_counter()
env = {call}
dt = time.perf_counter() - t
{extra}
# VmHWM starts afresh at exec (ru_maxrss would include the parent's peak)
peak = [int(l.split()[1]) for l in open("/proc/self/status") if l.startswith("VmHWM")][0] / 1024
print(json.dumps({{"seconds": dt, "peak_mb": peak, "points": env.n_points}}))
"""

_PLAN_SNIPPET = """
import numpy as np
from crplan.decision.objective import MultiFitness
from crplan.errors import ParameterError
from crplan.experiments.paper import paper_table5_average
from crplan.planners import make_planner
from crplan.planners.optimal import admissible_heuristic, heuristic_coefficients
rng = np.random.default_rng(0)
for name in ("optimal", "astar", "ga-waypoints"):
    for _ in range(3):
        s, g = (int(x) for x in rng.integers(env.n_points, size=2))
        make_planner(name).plan_section(MultiFitness(env, [1, 1, 1, 1], env.points[g]), s, g,
                                        rng)
"""


def _in_subprocess(call: str, extra: str = "") -> dict[str, float]:
    """Run in a fresh interpreter so peak memory is that work's own."""
    out = subprocess.run([sys.executable, "-c", _BUILD_SNIPPET.format(call=call, extra=extra)],
                         capture_output=True, text=True, check=True).stdout
    return json.loads(out)


def _paired_ratio(theirs: list[float], ours: list[float]) -> float:
    """Median over the pairs both were timed on of their time / our time."""
    return statistics.median(t / o for t, o in zip(theirs, ours))


def _interpreter_baseline_mb() -> float:
    out = subprocess.run([sys.executable, "-c", "import crplan.geometry.cache;print([int(l.split("
                          ")[1]) for l in open('/proc/self/status') if l.startswith('VmHWM')]"
                          "[0] / 1024)"], capture_output=True, text=True, check=True).stdout
    return float(out)


def suite_hardware(pairs: int = 50, ga_pairs: int = 50, nx_pairs: int = 50,
                   progress: Callable[[str], None] | None = None) -> list[dict[str, Any]]:
    """m = 1: build and cache, optimal/astar against scipy and networkx, waypoint GA,
    2-section nearest configurations; ``progress`` is told each stage as it starts."""
    say = progress or (lambda text: None)
    from crplan.geometry.cache import load_environment
    from crplan.geometry.global_environment import GlobalEnvironment
    from crplan.geometry.section import SectionParameters
    from crplan.planners.graph_search import prepare_search

    rows: list[dict[str, Any]] = []
    base = _interpreter_baseline_mb()
    for kind in (1, 2):
        say(f"hardware: Environment {kind} at m = 1: build, cache, load, plans")
        fresh = _in_subprocess(f"build_environment({kind}, sec)")
        load_environment(kind, SectionParameters(steps_per_move=1))  # make sure it is cached
        cached = _in_subprocess(f"load_environment({kind}, sec)")
        rows.append({"suite": "hardware", "environment": kind, "what": "build (m=1)",
                     "points": fresh["points"], "seconds": fresh["seconds"],
                     "peak_mb": fresh["peak_mb"], "interpreter_baseline_mb": base})
        rows.append({"suite": "hardware", "environment": kind, "what": "load from cache (m=1)",
                     "points": cached["points"], "seconds": cached["seconds"],
                     "peak_mb": cached["peak_mb"], "interpreter_baseline_mb": base})
        planning = _in_subprocess(f"load_environment({kind}, sec)", _PLAN_SNIPPET)
        rows.append({"suite": "hardware", "environment": kind,
                     "what": "load + 9 plans: optimal, astar, ga-waypoints (m=1)",
                     "points": planning["points"], "seconds": planning["seconds"],
                     "peak_mb": planning["peak_mb"], "interpreter_baseline_mb": base})
        env = load_environment(kind, SectionParameters(steps_per_move=1))
        t = time.perf_counter()
        prepare_search(env)
        rows.append({"suite": "hardware", "environment": kind,
                     "what": "prepare search arrays (once per environment, m=1)",
                     "points": env.n_points, "seconds": time.perf_counter() - t})
        say(f"hardware: Environment {kind}: crplan against scipy and networkx "
            f"({max(pairs, ga_pairs)} pairs)")
        rows += _peers(env, pairs, ga_pairs, nx_pairs)
    say("hardware: nearest configurations of 2 sections")
    g = GlobalEnvironment.uniform(load_environment(1, SectionParameters(steps_per_move=1)), 2)
    rng = np.random.default_rng(5)
    qt = []
    for _ in range(5):
        p = rng.uniform([-200, -200, 0], [200, 200, 280])
        t = time.perf_counter()
        g.nearest(p, 5)
        qt.append(time.perf_counter() - t)
    rows.append({"suite": "hardware", "environment": 1, "what": "nearest 2 sections (m=1)",
                 "points": g.sections[0].n_points, "seconds": statistics.median(qt),
                 "max_seconds": max(qt)})
    return rows



def _peers(env: Any, pairs: int, ga_pairs: int, nx_pairs: int) -> list[dict[str, Any]]:
    """optimal, astar and ga-waypoints against scipy and networkx on the same pairs.

    Peers, each timed on its search call alone, with what it needs prepared outside its
    timer (a conservative comparison: ours is timed from a built objective to the path,
    its heuristic's set-up included): scipy's ``dijkstra`` from the start on a matrix of the
    costs; networkx's ``astar_path`` with the admissible heuristic ``optimal`` uses, as an
    array (``nx``), and with the plain Euclidean bound (``nx_euclid``): both are exact, so
    F must equal ours; and for the paper's A*, ``astar_path`` with the paper's heuristic,
    the accuracy term (``nx_paper``: the same algorithm up to networkx reopening closed
    points, so its path may differ). A second ratio counts the time networkx's
    heuristic array takes to build (over every point) in its time.
    """
    from crplan.decision.ahp import preset_weights
    from crplan.decision.objective import MultiFitness

    # every pair has the same weights and no wear: F's edge costs are built once, as
    # networkx's graph and scipy's matrix are, and each pair only changes the goal (a
    # build's own time is measured apart, after the planners)
    base = MultiFitness(env, preset_weights(15), env.points[0])
    times: dict[str, list[float]] = {k: [] for k in (
        "objective", "optimal", "astar", "scipy", "nx", "nx_euclid", "nx_paper",
        "nx_setup", "nx_paper_setup", "ga-waypoints")}
    done, agree = _time_ours(env, base, pairs, ga_pairs, times)
    for _, gl, _, _ in done:
        t = time.perf_counter()
        MultiFitness(env, base.weights, env.points[gl])
        times["objective"].append(time.perf_counter() - t)
    # networkx last, on the same pairs: its graph holds millions of Python objects, which
    # would otherwise sit in memory (and in the collector's way) while ours are timed
    agree["same_paper"] = _time_networkx(env, base, done[:min(nx_pairs, pairs)], times)
    return _peer_rows(env, times, pairs, ga_pairs, agree)


def _time_ours(env: Any, base: Any, pairs: int, ga_pairs: int, times: dict[str, list[float]]
               ) -> tuple[list[tuple[int, int, float, list[int]]], dict[str, int]]:
    """Time optimal, astar, scipy's dijkstra and ga-waypoints on random start/goal pairs;
    returns the pairs (start, goal, optimum, astar's path) and the agreement counts."""
    import scipy.sparse as sp
    from scipy.sparse.csgraph import dijkstra

    from crplan.planners import make_planner

    rng = np.random.default_rng(env.kind)
    indptr, nbr, eid = env.adjacency
    mat = sp.csr_matrix((base.edge_weight[eid], nbr, indptr), shape=(env.n_points,) * 2)
    agree = {"equal": 0, "within5": 0}
    done: list[tuple[int, int, float, list[int]]] = []
    for k in range(max(pairs, ga_pairs)):
        s, gl = (int(x) for x in rng.integers(env.n_points, size=2))
        obj = base.with_goal(env.points[gl])
        t = time.perf_counter()
        p_opt = make_planner("optimal").plan_section(obj, s, gl, rng).path
        t_opt = time.perf_counter() - t
        f_opt = obj.evaluate(p_opt).fitness
        p_astar: list[int] = []
        if k < pairs:
            times["optimal"].append(t_opt)
            t = time.perf_counter()
            p_astar = make_planner("astar").plan_section(obj, s, gl, rng).path
            times["astar"].append(time.perf_counter() - t)
            t = time.perf_counter()
            d = dijkstra(mat, indices=s)
            times["scipy"].append(time.perf_counter() - t)
            agree["equal"] += abs(f_opt - d[gl]) <= 1e-6 * max(1.0, f_opt)
        if k < ga_pairs:
            t = time.perf_counter()
            p_ga = make_planner("ga-waypoints").plan_section(obj, s, gl, rng).path
            times["ga-waypoints"].append(time.perf_counter() - t)
            agree["within5"] += obj.evaluate(p_ga).fitness <= 1.05 * f_opt + 1e-9
        done.append((s, gl, f_opt, p_astar))
    return done, agree


def _time_networkx(env: Any, base: Any, done: list[tuple[int, int, float, list[int]]],
                   times: dict[str, list[float]]) -> int:
    """Time networkx's ``astar_path`` with each heuristic on the pairs ``done``; returns
    how often its paper-heuristic path equals our A*'s."""
    import networkx as nx

    from crplan.planners.graph_search import heuristic_values
    from crplan.planners.optimal import admissible_heuristic, heuristic_coefficients

    graph = env.to_networkx(base.edge_weight)
    pts = env.points
    same_paper = 0
    for s, gl, f_opt, p_astar in done:
        obj = base.with_goal(env.points[gl])
        # each peer's heuristic is prepared outside its timer: the search alone is timed
        # (the arrays' own time is kept apart, for the ratios that include it)
        t = time.perf_counter()
        h_same = heuristic_values(env, admissible_heuristic(obj), gl)
        times["nx_setup"].append(time.perf_counter() - t)
        t = time.perf_counter()
        h_paper = obj.terminal(None)
        times["nx_paper_setup"].append(time.perf_counter() - t)
        a_coef = heuristic_coefficients(obj).straight
        runs: tuple[tuple[str, Callable[[Any, Any], float]], ...] = (
            ("nx", lambda u, v: float(h_same[u])),
            ("nx_euclid", lambda u, v: a_coef * float(np.linalg.norm(pts[u] - pts[v]))),
            ("nx_paper", lambda u, v: float(h_paper[u])))
        for key, heuristic in runs:
            t = time.perf_counter()
            p_nx = nx.astar_path(graph, s, gl, heuristic=heuristic, weight="weight")
            times[key].append(time.perf_counter() - t)
            if key == "nx_paper":
                same_paper += list(p_nx) == list(p_astar)
            else:
                assert abs(obj.evaluate(p_nx).fitness - f_opt) <= 1e-6 * max(1.0, f_opt)
    return same_paper


def _peer_rows(env: Any, times: dict[str, list[float]], pairs: int, ga_pairs: int,
               agree: dict[str, int]) -> list[dict[str, Any]]:
    """The hardware suite's rows for the timings of :func:`_peers`."""
    nx_pairs = len(times["nx"])
    med = {k: statistics.median(v) for k, v in times.items() if v}
    rows: list[dict[str, Any]] = [{
        "suite": "hardware", "environment": env.kind,
        "what": "objective: F's edge costs built (when the weights or wear change; not in a "
                "planner's time)",
        "points": env.n_points, "seconds": med["objective"],
        "max_seconds": max(times["objective"]), "pairs": len(times["objective"])}]
    for name, peer in (("optimal", "nx"), ("astar", "nx_paper")):
        with_setup = [t + u for t, u in zip(times[peer], times[f"{peer}_setup"])]
        rows.append({
            "suite": "hardware", "environment": env.kind, "what": f"{name} (m=1)",
            "points": env.n_points, "seconds": med[name], "max_seconds": max(times[name]),
            "pairs": pairs, "scipy_dijkstra_seconds": med["scipy"],
            # ratios pair by pair on the same start/goal pairs, then the median
            "ratio_vs_scipy": _paired_ratio(times["scipy"], times[name]),
            "networkx_same_heuristic_seconds": med[peer],
            "ratio_vs_networkx_same_heuristic": _paired_ratio(times[peer], times[name]),
            # networkx timed with building its heuristic array (over every point) as well
            "ratio_vs_networkx_same_heuristic_with_its_array":
                _paired_ratio(with_setup, times[name]),
            "networkx_euclid_seconds": med["nx_euclid"],
            "ratio_vs_networkx_euclid": _paired_ratio(times["nx_euclid"], times[name]),
            "networkx_pairs": nx_pairs,
            "agrees": (f"equal F with scipy {agree['equal']}/{pairs}, with networkx "
                       f"{nx_pairs}/{nx_pairs}" if name == "optimal" else
                       f"same path as networkx {agree['same_paper']}/{nx_pairs}")})
    rows.append({"suite": "hardware", "environment": env.kind, "what": "ga-waypoints (m=1)",
                 "points": env.n_points, "seconds": med["ga-waypoints"],
                 "max_seconds": max(times["ga-waypoints"]), "pairs": ga_pairs,
                 "within_5pct_of_optimum": f"{agree['within5']}/{ga_pairs}"})
    return rows


#: 2K + 1 points per arc with K = 350 / m a whole number: 201 is not possible with a
#: 700-step range (K = 100 does not divide 350), so 141 (m = 5) stands in for it.
RESOLUTION_POINTS_PER_ARC = (11, 21, 51, 101, 141, 351, 701)


def suite_resolution(pairs: int = 11, points_per_arc: tuple[int, ...] = RESOLUTION_POINTS_PER_ARC,
                     planners: tuple[str, ...] = ("ga", "astar", "optimal", "ga-waypoints")
                     ) -> list[dict[str, Any]]:
    from crplan.decision.ahp import preset_weights
    from crplan.decision.objective import MultiFitness
    from crplan.geometry.cache import load_environment
    from crplan.geometry.section import SectionParameters
    from crplan.planners import make_planner
    from crplan.planners.graph_search import prepare_search

    rows = []
    for kind in (1, 2):
        for name in planners:
            xs, ys = [], []
            for ppa in points_per_arc:
                m = 700 // (ppa - 1)
                if 700 % (ppa - 1):
                    raise ParameterError(f"points per arc {ppa}: (points - 1) must divide 700")
                env = load_environment(kind, SectionParameters(steps_per_move=m))
                prepare_search(env)  # once per environment (timed in the hardware suite)
                rng = np.random.default_rng(ppa)
                planner = make_planner(name)
                times = []
                for _ in range(pairs):
                    s, gl = (int(x) for x in rng.integers(env.n_points, size=2))
                    obj = MultiFitness(env, preset_weights(15), env.points[gl])
                    t = time.perf_counter()
                    planner.plan_section(obj, s, gl, rng)
                    times.append(time.perf_counter() - t)
                xs.append(ppa)
                ys.append(statistics.median(times))
                rows.append({"suite": "resolution", "environment": kind, "planner": name,
                             "points_per_arc": ppa, "points": env.n_points,
                             "seconds": ys[-1]})
            slope = float(np.polyfit(np.log(xs), np.log(np.maximum(ys, 1e-9)), 1)[0])
            rows.append({"suite": "resolution", "environment": kind, "planner": name,
                         "points_per_arc": "fit", "growth_exponent_vs_points_per_arc": slope})
    return rows


#: The startup suite's commands: label and argv after the interpreter (``None``: the
#: ``crplan`` command's own arguments follow).
STARTUP_BASELINE = ("python -c 'import numpy'", ["-c", "import numpy"])
STARTUP_COMMANDS: tuple[tuple[str, list[str]], ...] = (
    ("crplan --help", ["--help"]),
    ("crplan env info --env 1 --json", ["env", "info", "--env", "1", "--json"]),
    ("crplan plan --env 1 --sections 2 --start 50,47 --goal 3,14 --preset 7 --planner astar "
     "--json", ["plan", "--env", "1", "--sections", "2", "--start", "50,47", "--goal", "3,14",
                "--preset", "7", "--planner", "astar", "--json"]),
)


def _crplan_argv() -> list[str]:
    """The installed ``crplan`` console script next to this interpreter, else the same
    entry point through ``-c``."""
    script = Path(sys.executable).with_name("crplan")
    if script.is_file():
        return [str(script)]
    return [sys.executable, "-c", "import sys; from crplan.cli.main import main; "
            "sys.exit(main())"]


def suite_startup(runs: int = 9) -> list[dict[str, Any]]:
    """Whole-process wall time of CLI calls against ``python -c "import numpy"``.

    One warm-up round, then ``runs`` rounds, each running every command once in the
    same order (interleaved, so that a busy moment of the machine touches all of them).
    """
    commands = [(STARTUP_BASELINE[0], [sys.executable, *STARTUP_BASELINE[1]])]
    commands += [(label, _crplan_argv() + args) for label, args in STARTUP_COMMANDS]
    times: dict[str, list[float]] = {label: [] for label, _ in commands}
    for r in range(runs + 1):
        for label, argv in commands:
            t = time.perf_counter()
            subprocess.run(argv, check=True, stdout=subprocess.DEVNULL)
            if r:
                times[label].append(time.perf_counter() - t)
    base = statistics.median(times[STARTUP_BASELINE[0]])
    return [{"suite": "startup", "command": label, "runs": runs,
             "median_seconds": statistics.median(v), "min_seconds": min(v),
             "ratio_to_numpy_import": statistics.median(v) / base}
            for label, v in times.items()]


def run_suites(suites: list[str], quick: bool = False,
               progress: Callable[[str], None] | None = None) -> list[dict[str, Any]]:
    """The rows of ``suites``; ``progress`` (e.g. a line on stderr) is told each suite,
    and the hardware suite's stages, as they start, and each suite's time when done."""
    say = progress or (lambda text: None)
    rows: list[dict[str, Any]] = []
    for n, s in enumerate(suites, start=1):
        say(f"suite {s} ({n} of {len(suites)}){', quick' if quick else ''}")
        t0 = time.perf_counter()
        if s == "paper":
            rows += suite_paper(repeat=15 if quick else 100)
        elif s == "hardware":
            rows += suite_hardware(pairs=5 if quick else 50, ga_pairs=3 if quick else 50,
                                   nx_pairs=1 if quick else 50, progress=progress)
        elif s == "resolution":
            rows += suite_resolution(pairs=2 if quick else 11,
                                     points_per_arc=(11, 21, 51) if quick else
                                     RESOLUTION_POINTS_PER_ARC)
        elif s == "startup":
            rows += suite_startup(runs=7 if quick else 15)
        elif s == "whole-body":
            from crplan.experiments.whole_body_bench import suite_whole_body

            rows += suite_whole_body(runs={70: 3, 10: 1} if quick else {70: 15, 10: 3})
        elif s == "mechanics":
            from crplan.experiments.mechanics_bench import suite_mechanics

            rows += suite_mechanics(repeats=5 if quick else 20,
                                    steps_per_move=175 if quick else 70)
        say(f"suite {s} done in {time.perf_counter() - t0:.0f} s")
    return rows


def machine() -> dict[str, Any]:
    """The machine and what the timings were measured with: the platform, the processor
    and :func:`crplan.provenance.provenance` (crplan's source digest and git commit,
    Python's and the libraries' versions)."""
    from crplan.provenance import provenance

    return {"python": platform.python_version(), "platform": platform.platform(),
            "processor": platform.processor() or platform.machine(),
            "provenance": provenance()}


def format_tables(rows: list[dict[str, Any]]) -> str:
    """One Markdown table per suite, each with only its own columns."""
    out = []
    for suite in dict.fromkeys(r.get("suite", "") for r in rows):
        out.append(f"### {suite}\n\n" + format_table([r for r in rows
                                                         if r.get("suite", "") == suite]))
    return "\n\n".join(out)


def write(rows: list[dict[str, Any]], out: Path) -> None:
    out.mkdir(parents=True, exist_ok=True)
    res = [r for r in rows if r.get("suite") == "resolution" and r.get("points_per_arc") != "fit"]
    if res:
        from crplan.plots.experiments import plot_resolution

        plot_resolution(res, out / "resolution.png")
    (out / "bench.json").write_text(json.dumps({"machine": machine(), "rows": rows}, indent=2))
    (out / "bench.md").write_text(format_tables(rows) + "\n")
