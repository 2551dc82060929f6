"""``crplan reproduce``: every experiment of the paper's §5 with one command.

Writes CSV tables, PNG figures, ``report.md``, a self-contained ``report.html`` and
``manifest.json`` into the output folder.
"""

from __future__ import annotations

import csv
import json
import os
import platform
import statistics
import sys
import time
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

import numpy as np

from crplan import __version__
from crplan.experiments import paper as P
from crplan.experiments.report import to_html, to_markdown

EXPECTED_FILES = (
    "table4.csv", "paths.csv", "diversity.csv", "figs19_20.csv", "table5.csv",
    "table5_summary.csv", "resolution.csv", "claims.csv",
    "table4.png", "figA1_env1.png", "figA2_env2.png", "fig19_env1.png", "fig20_env2.png",
    "table5.png", "resolution.png", "report.md", "report.html", "manifest.json",
)


def _call(job: tuple[Callable[..., Any], tuple[Any, ...]]) -> Any:
    fn, args = job
    return fn(*args)


def _run_jobs(jobs: list[tuple[Callable[..., Any], tuple[Any, ...]]], n_jobs: int,
              label: str, progress: bool) -> list[Any]:
    from tqdm import tqdm

    bar = tqdm(total=len(jobs), desc=label, disable=not progress, file=sys.stderr,
               leave=True)
    results: list[Any] = []
    if n_jobs <= 1:
        for j in jobs:
            results.append(_call(j))
            bar.update()
    else:
        with ProcessPoolExecutor(max_workers=n_jobs) as pool:
            for r in pool.map(_call, jobs, chunksize=1):
                results.append(r)
                bar.update()
    bar.close()
    return results


def _write_csv(path: Path, rows: list[dict[str, Any]]) -> None:
    cols: list[str] = []
    for r in rows:
        cols += [k for k in r if k not in cols]
    with path.open("w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=cols)
        w.writeheader()
        for r in rows:
            w.writerow({k: (f"{v:.6g}" if isinstance(v, float) else v) for k, v in r.items()})


def _winner(astar: float, ga: float) -> str:
    if abs(astar - ga) <= P.TOL * max(1.0, abs(ga)):
        return "equal"
    return "A*" if astar < ga else "GA"


def _spread(values: list[float]) -> tuple[float, float, float]:
    return float(statistics.mean(values)), float(min(values)), float(max(values))


def _gap(f: float, best: float) -> float:
    return (f - best) / best if best > 0 else 0.0


def reproduce(out: Path, settings: P.Settings, jobs: int | None = None,
              progress: bool = True) -> dict[str, Any]:
    """Run the paper's experiments and write their tables, figures, report and manifest
    into ``out``; returns the manifest."""
    t_start = time.perf_counter()
    out.mkdir(parents=True, exist_ok=True)
    n_jobs = jobs or os.cpu_count() or 1
    timings: dict[str, float] = {}
    t = time.perf_counter()
    table4, paths_rows, raw4 = _table4(settings, n_jobs, progress)
    diversity = _diversity(raw4, settings)
    timings["table4"] = time.perf_counter() - t
    t = time.perf_counter()
    figs = _figs19_20(settings, n_jobs, progress)
    timings["figs19_20"] = time.perf_counter() - t
    t = time.perf_counter()
    table5, t5_summary, resolution, exponents = _timings(settings, progress)
    timings["table5_and_resolution"] = time.perf_counter() - t
    claims = _claims(table4, figs, diversity, t5_summary, exponents, settings)
    for name, rows in (("table4.csv", table4), ("paths.csv", paths_rows),
                       ("diversity.csv", diversity), ("figs19_20.csv", figs),
                       ("table5.csv", table5), ("table5_summary.csv", t5_summary),
                       ("resolution.csv", resolution +
                        [{"environment": e, "planner": n, "points_per_arc": "fit",
                          "growth_exponent": x} for (e, n), x in exponents.items()]),
                       ("claims.csv", claims)):
        _write_csv(out / name, rows)
    from crplan.plots import experiments as F

    F.plot_table4(table4, out / "table4.png")
    F.plot_appendix_paths(raw4, 1, out / "figA1_env1.png")
    F.plot_appendix_paths(raw4, 2, out / "figA2_env2.png")
    F.plot_task_counts(figs, 1, out / "fig19_env1.png")
    F.plot_task_counts(figs, 2, out / "fig20_env2.png")
    F.plot_table5(t5_summary, out / "table5.png")
    F.plot_resolution(resolution, out / "resolution.png")
    manifest: dict[str, Any] = {
        "crplan_version": __version__,
        "settings": {"seeds": list(settings.seeds), "tasks": settings.tasks,
                     "timing_runs": settings.timing_runs,
                     "resolutions": list(settings.resolutions),
                     "resolution_pairs": settings.resolution_pairs},
        "start": list(P.START), "goal": list(P.GOAL), "jobs": n_jobs,
        "platform": {"python": platform.python_version(), "system": platform.platform(),
                     "machine": platform.machine(), "cpus": os.cpu_count()},
        "timings_s": {**timings, "total": time.perf_counter() - t_start},
        "files": list(EXPECTED_FILES),
    }
    blocks = _report_blocks(table4, diversity, figs, t5_summary, resolution, exponents, claims,
                            settings, out)
    (out / "report.md").write_text(to_markdown(blocks))
    (out / "report.html").write_text(to_html(blocks, "crplan: reproduction of the paper"))
    manifest["timings_s"]["total"] = time.perf_counter() - t_start
    (out / "manifest.json").write_text(json.dumps(manifest, indent=2))
    return manifest


def _table4(settings: P.Settings, n_jobs: int, progress: bool
            ) -> tuple[list[dict[str, Any]], list[dict[str, Any]], list[dict[str, Any]]]:
    """Table 4 and Figs. A1-A2: its rows, the paths planned, and the raw units."""
    t4_units = _run_jobs([(P.unit_table4, (e, s, settings.seeds)) for e, s in P.ROBOTS],
                         n_jobs, "Table 4", progress)
    paper4 = P.paper_table4()
    pp = P.paper_paths()
    table4, paths_rows = [], []
    raw4 = [r for unit in t4_units for r in unit]
    for r in raw4:
        key = (r["environment"], r["sections"], r["combination"])
        ga_mean, ga_min, ga_max = _spread(r["ga"])
        pa = paper4[key]
        table4.append({
            "environment": key[0], "sections": key[1], "combination": key[2],
            "ga_mean": ga_mean, "ga_min": ga_min, "ga_max": ga_max,
            "ga_reached_share": float(np.mean(r["ga_reached"])),
            "astar": r["astar"], "optimal": r["optimal"], "optimal_relaxed": r["optimal_relaxed"],
            "paper_ga": pa["ga"], "paper_astar": pa["astar"],
            "winner_ours": _winner(r["astar"], ga_mean),
            "winner_paper": _winner(pa["astar"], pa["ga"]),
            "astar_gap_to_optimal": _gap(r["astar"], r["optimal"]),
            "ga_gap_to_optimal": float(np.mean([_gap(f, r["optimal"]) for f in r["ga"]])),
            "ga_gap_to_relaxed": float(np.mean([_gap(f, r["optimal_relaxed"])
                                                for f in r["ga"]])),
        })
        for k, sec_path in enumerate(r["astar_paths"]):
            paths_rows.append({"environment": key[0], "sections": key[1], "combination": key[2],
                               "planner": "astar", "seed": "", "section": k + 1,
                               "path": " ".join(map(str, sec_path)),
                               "paper_path": " ".join(map(str, pp[(*key, "astar")][k]))})
        for seed, ga_paths in zip(settings.seeds, r["ga_paths"]):
            for k, sec_path in enumerate(ga_paths):
                paths_rows.append({"environment": key[0], "sections": key[1],
                                   "combination": key[2], "planner": "ga", "seed": seed,
                                   "section": k + 1, "path": " ".join(map(str, sec_path)),
                                   "paper_path": " ".join(map(str, pp[(*key, "ga")][k]))})
    return table4, paths_rows, raw4


def _diversity(raw4: list[dict[str, Any]], settings: P.Settings) -> list[dict[str, Any]]:
    """Distinct paths per robot: ours (GA per seed, A*) beside the paper's."""
    diversity = []
    pp = P.paper_paths()
    for e, s in P.ROBOTS:
        sel = [r for r in raw4 if r["environment"] == e and r["sections"] == s]
        ga_counts = [len({tuple(map(tuple, r["ga_paths"][i])) for r in sel})
                     for i in range(len(settings.seeds))]
        m, lo, hi = _spread([float(c) for c in ga_counts])
        diversity.append({
            "environment": e, "sections": s,
            "ga_distinct_mean": m, "ga_distinct_min": lo, "ga_distinct_max": hi,
            "astar_distinct": len({tuple(map(tuple, r["astar_paths"])) for r in sel}),
            "paper_ga_distinct": len({tuple(map(tuple, pp[(e, s, c, "ga")]))
                                      for c in P.COMBINATIONS}),
            "paper_astar_distinct": len({tuple(map(tuple, pp[(e, s, c, "astar")]))
                                         for c in P.COMBINATIONS}),
        })
    return diversity


def _figs19_20(settings: P.Settings, n_jobs: int, progress: bool) -> list[dict[str, Any]]:
    """Figs. 19-20: per robot and combination, the tasks where A* is better, both are
    equal, GA is better (mean, min, max over seeds)."""
    task_units = _run_jobs(
        [(P.unit_tasks, (e, s, c, seed, settings.tasks))
         for e, s in P.ROBOTS for c in P.COMBINATIONS for seed in settings.seeds],
        n_jobs, "Figs. 19-20", progress)
    figs = []
    for e, s in P.ROBOTS:
        for c in P.COMBINATIONS:
            sel = [u for u in task_units if (u["environment"], u["sections"],
                                             u["combination"]) == (e, s, c)]
            row: dict[str, Any] = {"environment": e, "sections": s, "combination": c,
                                   "tasks": settings.tasks, "seeds": len(sel)}
            for outcome in ("astar_better", "equal", "ga_better"):
                m, lo, hi = _spread([float(u[outcome]) for u in sel])
                row.update({f"{outcome}_mean": m, f"{outcome}_min": lo, f"{outcome}_max": hi})
            figs.append(row)
    return figs


def _timings(settings: P.Settings, progress: bool) -> tuple[
        list[dict[str, Any]], list[dict[str, Any]], list[dict[str, Any]],
        dict[tuple[int, str], float]]:
    """Table 5 (rows and summary beside the paper's seconds) and the resolution suite
    with its fitted growth exponents; run one at a time, so that parallel work does not
    distort them."""
    t5_units = _run_jobs([(P.unit_timing, (e, s, settings.timing_runs)) for e, s in P.ROBOTS],
                         1, "Table 5", progress)
    res_units = _run_jobs([(P.unit_resolution, (e, ppa, settings.resolution_pairs))
                           for e in (1, 2) for ppa in settings.resolutions],
                          1, "Resolution", progress)
    paper5 = P.paper_table5()
    table5 = []
    for r in (x for u in t5_units for x in u):
        theirs = paper5.get((r["environment"], r["sections"], r["planner"], r["combination"]))
        table5.append({**r, "paper_seconds": theirs,
                       "speedup": (theirs / r["seconds"]) if theirs else None})
    t5_summary = []
    for e, s in P.ROBOTS:
        for name in ("ga", "astar", "optimal"):
            sel = [r for r in table5 if (r["environment"], r["sections"], r["planner"])
                   == (e, s, name)]
            ours = statistics.mean(r["seconds"] for r in sel)
            theirs_l = [r["paper_seconds"] for r in sel if r["paper_seconds"] is not None]
            theirs = statistics.mean(theirs_l) if theirs_l else None
            t5_summary.append({"environment": e, "sections": s, "planner": name,
                               "seconds": ours, "paper_seconds": theirs,
                               "speedup": theirs / ours if theirs else None})
    resolution = [x for u in res_units for x in u]
    exponents = {}
    for e in (1, 2):
        for name in ("ga", "astar", "optimal"):
            sel = sorted((r for r in resolution if r["environment"] == e
                          and r["planner"] == name), key=lambda r: r["points"])
            if len(sel) >= 2:
                exponents[(e, name)] = float(np.polyfit(
                    np.log([r["points"] for r in sel]),
                    np.log([max(r["seconds"], 1e-9) for r in sel]), 1)[0])
    return table5, t5_summary, resolution, exponents


def _claims(table4: list[dict[str, Any]], figs: list[dict[str, Any]],
            diversity: list[dict[str, Any]], t5: list[dict[str, Any]],
            exponents: dict[tuple[int, str], float], settings: P.Settings
            ) -> list[dict[str, Any]]:
    a = sum(r["astar_better_mean"] for r in figs)
    g = sum(r["ga_better_mean"] for r in figs)
    e = sum(r["equal_mean"] for r in figs)
    wins_a = sum(r["winner_ours"] == "A*" for r in table4)
    wins_g = sum(r["winner_ours"] == "GA" for r in table4)
    c1 = {"claim": "1: A* finds better F more often than GA",
          "verdict": "holds" if a > g else "does not hold",
          "numbers": f"sequential tasks (mean over {len(settings.seeds)} seeds, all robots and "
                     f"combinations): A* better {a:.0f}, equal {e:.0f}, GA better {g:.0f}; "
                     f"Table 4 task: A* wins {wins_a}, GA wins {wins_g} of 60"}
    more = sum(d["ga_distinct_mean"] > d["astar_distinct"] for d in diversity)
    c2 = {"claim": "2: GA gives more diverse paths",
          "verdict": "holds" if more > len(diversity) / 2 else "does not hold",
          "numbers": "; ".join(
              f"E{d['environment']} S{d['sections']}: GA {d['ga_distinct_mean']:.1f} "
              f"(min {d['ga_distinct_min']:.0f}) vs A* {d['astar_distinct']} distinct paths "
              f"over 15 combinations (paper: {d['paper_ga_distinct']} vs "
              f"{d['paper_astar_distinct']})" for d in diversity)}
    parts = []
    holds = True
    for env in (1, 2):
        xg, xa = exponents.get((env, "ga")), exponents.get((env, "astar"))
        if xg is None or xa is None:
            continue
        parts.append(f"E{env}: growth exponent of time vs points GA {xg:.2f}, A* {xa:.2f}")
        holds &= xg < xa
    ratio = {name: (next(r["seconds"] for r in t5 if (r["environment"], r["sections"],
                                                      r["planner"]) == (1, 2, name))
                    / next(r["seconds"] for r in t5 if (r["environment"], r["sections"],
                                                        r["planner"]) == (2, 2, name)))
             for name in ("ga", "astar")}
    parts.append(f"Table 5 time ratio Environment 1 (165 pts) / Environment 2 (61 pts), "
                 f"2 sections: GA {ratio['ga']:.2f}, A* {ratio['astar']:.2f}")
    c3 = {"claim": "3: GA time hardly depends on the environment's size, A*'s grows with it",
          "verdict": "holds" if holds else "does not hold",
          "numbers": "; ".join(parts) + f" (resolutions {list(settings.resolutions)} points "
                     f"per arc)"}
    return [c1, c2, c3]


def _report_blocks(table4: list[dict[str, Any]], diversity: list[dict[str, Any]],
                   figs: list[dict[str, Any]], t5: list[dict[str, Any]],
                   resolution: list[dict[str, Any]], exponents: dict[tuple[int, str], float],
                   claims: list[dict[str, Any]], settings: P.Settings, out: Path) -> list:
    gaps = {
        "A* gap to optimal (mean)": statistics.mean(r["astar_gap_to_optimal"] for r in table4),
        "GA gap to optimal (mean; negative where GA stops short)":
            statistics.mean(r["ga_gap_to_optimal"] for r in table4),
        "GA gap to relaxed optimum (mean)": statistics.mean(r["ga_gap_to_relaxed"]
                                                            for r in table4),
        "GA reached the goal (share of runs)": statistics.mean(r["ga_reached_share"]
                                                               for r in table4),
    }
    agree = sum(r["winner_ours"] == r["winner_paper"] for r in table4)
    short = [{k: r[k] for k in ("environment", "sections", "combination", "ga_mean", "astar",
                                "optimal", "optimal_relaxed", "paper_ga", "paper_astar",
                                "winner_ours", "winner_paper")} for r in table4]
    return [
        ("h1", "crplan: reproduction of Shamilyan et al., section 5"),
        ("p", f"crplan {__version__}; seeds {list(settings.seeds)}; {settings.tasks} sequential "
              f"tasks per robot, combination and seed; {settings.timing_runs} timing runs. "
              "Paper values come from its Tables 4-5 and appendix. F magnitudes differ from "
              "the paper's, whose criteria scaling is not published; rankings, winners and "
              "diversity are the comparable quantities."),
        ("h2", "The paper's claims"),
        ("table", claims),
        ("h2", "Optimality gaps (Table 4 task)"),
        ("table", [{"quantity": k, "value": v} for k, v in gaps.items()]),
        ("p", "Gaps are (F - F_best) / F_best. The exact optimum reaches the goal; the GA "
              "mostly stops short of it (its paths end where 13 genes run out), so its gap to "
              "the optimum can be negative. The relaxed optimum is the best path of at most 13 "
              "genes ending anywhere, the GA's own search space: with small accuracy weights it "
              "barely moves, which is why the GA's gap to it is large."),
        ("p", f"Winner per combination agrees with the paper's in {agree} of 60 rows."),
        ("h2", "Table 4: F of the start -> goal task"),
        ("img", str(out / "table4.png"), "Table 4 as bars"),
        ("table", short),
        ("h2", "Figs. A1-A2: paths and their diversity"),
        ("table", diversity),
        ("img", str(out / "figA1_env1.png"), "Fig. A1"),
        ("img", str(out / "figA2_env2.png"), "Fig. A2"),
        ("h2", "Figs. 19-20: sequential random tasks, twin robots"),
        ("img", str(out / "fig19_env1.png"), "Fig. 19"),
        ("img", str(out / "fig20_env2.png"), "Fig. 20"),
        ("table", [{k: r[k] for k in ("environment", "sections", "combination",
                                      "astar_better_mean", "equal_mean", "ga_better_mean",
                                      "astar_better_min", "astar_better_max")} for r in figs]),
        ("h2", "Table 5: planning time (different machines: ratios are indicative)"),
        ("img", str(out / "table5.png"), "Table 5"),
        ("table", t5),
        ("h2", "Planning time against environment size"),
        ("img", str(out / "resolution.png"), "resolution scaling"),
        ("table", resolution),
        ("table", [{"environment": e, "planner": n, "growth_exponent": x}
                   for (e, n), x in exponents.items()]),
    ]
