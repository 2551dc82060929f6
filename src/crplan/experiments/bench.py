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
"""

from __future__ import annotations

import csv
import json
import platform
import statistics
import subprocess
import sys
import time
from importlib import resources
from pathlib import Path
from typing import Any, Callable

import numpy as np

from crplan.decision.ahp import preset_weights
from crplan.decision.objective import MultiFitness
from crplan.geometry.environments import build_environment
from crplan.geometry.global_environment import GlobalEnvironment
from crplan.geometry.section import SectionParameters
from crplan.planners import make_planner
from crplan.planners.robot_plan import plan_robot

SUITES = ("paper", "hardware", "resolution")
PAPER_START = (50, 47, 30, 30)
PAPER_GOAL = (3, 14, 60, 29)


def _median_time(fn: Callable[[], Any], repeat: int) -> float:
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return statistics.median(times)


def paper_table5() -> dict[tuple[int, int, str], float]:
    """The paper's Table 5 average seconds per (environment, sections, planner)."""
    text = resources.files("crplan.data").joinpath("table5_seconds.csv").read_text()
    out = {}
    for r in csv.DictReader(text.splitlines()):
        name = "astar" if r["planner"] == "A*" else "ga"
        out[(int(r["environment"]), int(r["sections"]), name)] = float(r["average"])
    return out


def suite_paper(repeat: int = 100) -> list[dict[str, Any]]:
    rows = []
    paper = paper_table5()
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
                    per_combination.append(_median_time(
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
    t = _median_time(lambda: g.nearest(next(it), 5), 49)
    rows.append({"suite": "paper", "environment": 1, "sections": 2, "planner": "nearest(k=5)",
                 "seconds": t, "paper_seconds": None, "speedup_vs_paper": None})
    return rows


_BUILD_SNIPPET = """
import resource, sys, time, json
from crplan.geometry.environments import build_environment
from crplan.geometry.section import SectionParameters
t = time.perf_counter()
env = build_environment({kind}, SectionParameters(steps_per_move=1))
dt = time.perf_counter() - t
base = {base}
peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
print(json.dumps({{"seconds": dt, "peak_mb": peak, "points": env.n_points}}))
"""


def _build_in_subprocess(kind: int) -> dict[str, float]:
    """Build in a fresh interpreter so peak memory (ru_maxrss) is the build's own."""
    out = subprocess.run([sys.executable, "-c", _BUILD_SNIPPET.format(kind=kind, base=0)],
                         capture_output=True, text=True, check=True).stdout
    base = subprocess.run([sys.executable, "-c", "import resource, crplan.geometry.environments;"
                           "print(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss/1024)"],
                          capture_output=True, text=True, check=True).stdout
    d = json.loads(out)
    d["baseline_mb"] = float(base)
    return d


def suite_hardware(pairs: int = 10) -> list[dict[str, Any]]:
    import networkx as nx
    from scipy.sparse.csgraph import dijkstra

    rows = []
    for kind in (1, 2):
        b = _build_in_subprocess(kind)
        rows.append({"suite": "hardware", "environment": kind, "planner": "build(m=1)",
                     "seconds": b["seconds"], "peak_mb": b["peak_mb"],
                     "interpreter_baseline_mb": b["baseline_mb"], "points": b["points"]})
        env = build_environment(kind, SectionParameters(steps_per_move=1))
        rng = np.random.default_rng(kind)
        w = preset_weights(15)
        t_opt, t_ast, t_sp, t_nx, equal = [], [], [], [], 0
        graph = None
        for k in range(pairs):
            s, gl = (int(x) for x in rng.integers(env.n_points, size=2))
            obj = MultiFitness(env, w, env.points[gl])
            t = time.perf_counter()
            p_opt = make_planner("optimal").plan_section(obj, s, gl, rng).path
            t_opt.append(time.perf_counter() - t)
            t = time.perf_counter()
            make_planner("astar").plan_section(obj, s, gl, rng)
            t_ast.append(time.perf_counter() - t)
            mat = env.to_scipy(obj.edge_weight)
            t = time.perf_counter()
            d = dijkstra(mat, indices=s)
            t_sp.append(time.perf_counter() - t)
            f_opt = obj.evaluate(p_opt).fitness
            equal += abs(f_opt - d[gl]) <= 1e-6 * max(1.0, f_opt)
            if k < 3:  # networkx is slow at a million points: three pairs suffice
                if graph is None:
                    graph = env.to_networkx(obj.edge_weight)
                else:
                    for (a, bb), wt in zip(env.edges.tolist(), obj.edge_weight.tolist()):
                        graph[a][bb]["weight"] = wt
                pts = env.points
                wd = obj.weight_of("distance")
                h = lambda u, v: wd * float(np.linalg.norm(pts[u] - pts[v]))  # noqa: E731
                t = time.perf_counter()
                nx.astar_path(graph, s, gl, heuristic=h, weight="weight")
                t_nx.append(time.perf_counter() - t)
        med = statistics.median
        rows += [
            {"suite": "hardware", "environment": kind, "planner": "optimal(m=1)",
             "seconds": med(t_opt), "networkx_astar_seconds": med(t_nx),
             "scipy_dijkstra_seconds": med(t_sp), "ratio_vs_networkx": med(t_nx) / med(t_opt),
             "ratio_vs_scipy": med(t_sp) / med(t_opt), "equal_F": f"{equal}/{pairs}"},
            {"suite": "hardware", "environment": kind, "planner": "astar(m=1)",
             "seconds": med(t_ast), "networkx_astar_seconds": med(t_nx),
             "scipy_dijkstra_seconds": med(t_sp), "ratio_vs_networkx": med(t_nx) / med(t_ast),
             "ratio_vs_scipy": med(t_sp) / med(t_ast)},
        ]
    return rows


RESOLUTION_POINTS_PER_ARC = (11, 21, 51, 101, 201, 351, 701)


def suite_resolution(pairs: int = 5, points_per_arc: tuple[int, ...] = RESOLUTION_POINTS_PER_ARC,
                     planners: tuple[str, ...] = ("ga", "astar", "optimal")
                     ) -> list[dict[str, Any]]:
    rows = []
    for kind in (1, 2):
        for name in planners:
            xs, ys = [], []
            for ppa in points_per_arc:
                m = 700 // (ppa - 1)
                env = build_environment(kind, SectionParameters(steps_per_move=m))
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
                         "points_per_arc": "fit", "growth_exponent": slope})
    return rows


def run_suites(suites: list[str], quick: bool = False) -> list[dict[str, Any]]:
    rows: list[dict[str, Any]] = []
    for s in suites:
        if s == "paper":
            rows += suite_paper(repeat=15 if quick else 100)
        elif s == "hardware":
            rows += suite_hardware(pairs=3 if quick else 10)
        elif s == "resolution":
            rows += suite_resolution(pairs=2 if quick else 5,
                                     points_per_arc=(11, 21, 51) if quick else
                                     RESOLUTION_POINTS_PER_ARC)
    return rows


def machine() -> dict[str, str]:
    return {"python": platform.python_version(), "platform": platform.platform(),
            "processor": platform.processor() or platform.machine()}


def format_table(rows: list[dict[str, Any]]) -> str:
    cols: list[str] = []
    for r in rows:
        cols += [k for k in r if k not in cols]
    lines = ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
    for r in rows:
        cells = []
        for c in cols:
            v = r.get(c, "")
            cells.append(f"{v:.4g}" if isinstance(v, float) else str(v if v is not None else ""))
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def write(rows: list[dict[str, Any]], out: Path) -> None:
    out.mkdir(parents=True, exist_ok=True)
    (out / "bench.json").write_text(json.dumps({"machine": machine(), "rows": rows}, indent=2))
    (out / "bench.md").write_text(format_table(rows) + "\n")
