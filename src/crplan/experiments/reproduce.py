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
    "table4.csv", "table4_paper.csv", "replay.csv", "paths.csv", "diversity.csv",
    "figs19_20.csv", "table5.csv",
    "table5_summary.csv", "resolution.csv", "claims.csv",
    "table4.png", "table4_ratio.png", "figA1_env1.png", "figA1_env1_s4.png", "figA2_env2.png",
    "figA2_env2_s4.png", "fig19_env1.png", "fig20_env2.png", "fig19_env1_paper.png",
    "fig20_env2_paper.png", "figs19_20_paper.csv",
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
    table4_paper, replay = _paper_profile(settings, n_jobs, progress)
    timings["paper_profile"] = time.perf_counter() - t
    t = time.perf_counter()
    figs = _figs19_20(settings, n_jobs, progress)
    timings["figs19_20"] = time.perf_counter() - t
    t = time.perf_counter()
    figs_paper = _figs19_20(settings, n_jobs, progress, "paper",
                            settings.seeds[:settings.paper_task_seeds])
    timings["figs19_20_paper"] = time.perf_counter() - t
    t = time.perf_counter()
    table5, t5_summary, resolution, exponents = _timings(settings, progress)
    timings["table5_and_resolution"] = time.perf_counter() - t
    claims = _claims(table4, figs, diversity, t5_summary, exponents, settings, table4_paper,
                     figs_paper)
    for name, rows in (("table4.csv", table4), ("table4_paper.csv", table4_paper),
                       ("replay.csv", replay["paper"]["rows"] + replay["default"]["rows"]),
                       ("figs19_20_paper.csv", figs_paper), ("paths.csv", paths_rows),
                       ("diversity.csv", diversity), ("figs19_20.csv", figs),
                       ("table5.csv", table5), ("table5_summary.csv", t5_summary),
                       ("resolution.csv", resolution +
                        [{"environment": e, "planner": n, "points_per_arc": "fit",
                          "growth_exponent": x} for (e, n), x in exponents.items()]),
                       ("claims.csv", claims)):
        _write_csv(out / name, rows)
    from crplan.plots import experiments as F

    F.plot_table4(table4, out / "table4.png")
    published = P.paper_paths()
    for env_kind in (1, 2):
        for sec, suffix in ((2, ""), (4, "_s4")):
            F.plot_appendix_paths(raw4, env_kind,
                                  out / f"figA{env_kind}_env{env_kind}{suffix}.png",
                                  P.START, P.GOAL, sec, published)
    F.plot_table4_ratio(table4_paper, out / "table4_ratio.png")
    seeds = f"{min(settings.seeds)}-{max(settings.seeds)}"
    F.plot_task_counts(figs, 1, out / "fig19_env1.png", seeds)
    F.plot_task_counts(figs, 2, out / "fig20_env2.png", seeds)
    paper_seeds = settings.seeds[:settings.paper_task_seeds]
    paper_label = f"{min(paper_seeds)}-{max(paper_seeds)}, paper profile"
    F.plot_task_counts(figs_paper, 1, out / "fig19_env1_paper.png", paper_label)
    F.plot_task_counts(figs_paper, 2, out / "fig20_env2_paper.png", paper_label)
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
                            settings, out, table4_paper, replay)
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
        lo, hi = P.bootstrap_interval(r["ga"], P._rng(0, *key))
        reached_f = [f for f, ok in zip(r["ga"], r["ga_reached"]) if ok]
        table4.append({
            "environment": key[0], "sections": key[1], "combination": key[2],
            "ga_mean": ga_mean, "ga_min": ga_min, "ga_max": ga_max,
            "ga_ci95_low": lo, "ga_ci95_high": hi,
            "ga_reached_share": float(np.mean(r["ga_reached"])),
            "ga_mean_reached": float(np.mean(reached_f)) if reached_f else None,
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


def _paper_profile(settings: P.Settings, n_jobs: int, progress: bool
                   ) -> tuple[list[dict[str, Any]], dict[str, dict[str, Any]]]:
    """Table 4 re-run under the ``paper`` profile (the paper's decoded criteria and
    fitted wear), beside the paper's F and paths; and the replay of the published paths
    under both profiles."""
    units = _run_jobs([(P.unit_table4, (e, s, settings.seeds, "paper")) for e, s in P.ROBOTS],
                      n_jobs, "Table 4 (paper profile)", progress)
    paper4 = P.paper_table4()
    pp = P.paper_paths()
    rows = []
    for r in (x for u in units for x in u):
        key = (r["environment"], r["sections"], r["combination"])
        pa = paper4[key]
        ga_mean = float(np.mean(r["ga"]))
        lo, hi = P.bootstrap_interval(r["ga"], P._rng(1, *key))
        published_ga = pp[(*key, "ga")]
        rows.append({
            "environment": key[0], "sections": key[1], "combination": key[2],
            "ga_mean": ga_mean, "ga_ci95_low": lo, "ga_ci95_high": hi,
            "ga_reached_share": float(np.mean(r["ga_reached"])),
            "paper_ga": pa["ga"],
            "paper_ga_reached": all(p[-1] == P.GOAL[k] for k, p in enumerate(published_ga)),
            "astar": r["astar"], "paper_astar": pa["astar"],
            "astar_relative_error": abs(r["astar"] - pa["astar"]) / pa["astar"],
            "astar_same_path_as_paper": r["astar_paths"] == pp[(*key, "astar")],
            "optimal": r["optimal"],
            "ga_over_astar": ga_mean / r["astar"],
            "paper_ga_over_astar": pa["ga"] / pa["astar"],
            "winner_ours": _winner(r["astar"], ga_mean),
            "winner_paper": _winner(pa["astar"], pa["ga"]),
        })
    replay = {name: P.replay_table4(name) for name in ("paper", "default")}
    for name, res in replay.items():
        for row in res["rows"]:
            row["profile"] = name
    return rows, replay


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


def _figs19_20(settings: P.Settings, n_jobs: int, progress: bool, profile: str = "default",
               seeds: tuple[int, ...] | None = None) -> list[dict[str, Any]]:
    """Figs. 19-20: per robot and combination, the tasks where A* is better, both are
    equal, GA is better (mean, min, max over seeds), under a criteria profile."""
    seeds = settings.seeds if seeds is None else seeds
    task_units = _run_jobs(
        [(P.unit_tasks, (e, s, c, seed, settings.tasks, profile))
         for e, s in P.ROBOTS for c in P.COMBINATIONS for seed in seeds],
        n_jobs, f"Figs. 19-20 ({profile})", progress)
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
            medians = [r["median_seconds"] for r in sel]
            theirs_l = [r["paper_seconds"] for r in sel if r["paper_seconds"] is not None]
            theirs = statistics.mean(theirs_l) if theirs_l else None
            t5_summary.append({"environment": e, "sections": s, "planner": name,
                               "seconds": ours, "median_seconds": statistics.median(medians),
                               "fastest_combination_median": min(medians),
                               "slowest_combination_median": max(medians),
                               "paper_seconds": theirs,
                               "paper_fastest_combination": min(theirs_l) if theirs_l else None,
                               "paper_slowest_combination": max(theirs_l) if theirs_l else None,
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


def _p(p_value: float) -> str:
    """A p-value as text: "= 0.012", or "< 1e-300" where it underflows."""
    return "< 1e-300" if p_value < 1e-300 else f"= {p_value:.2g}"


def _claims(table4: list[dict[str, Any]], figs: list[dict[str, Any]],
            diversity: list[dict[str, Any]], t5: list[dict[str, Any]],
            exponents: dict[tuple[int, str], float], settings: P.Settings,
            table4_paper: list[dict[str, Any]] | None = None,
            figs_paper: list[dict[str, Any]] | None = None) -> list[dict[str, Any]]:
    """The paper's three claims, each with its numbers; claim 1 by a sign test over the
    paired tasks of Figs. 19-20 (same goal, twin robots; ties dropped)."""
    a = sum(round(r["astar_better_mean"] * r["seeds"]) for r in figs)
    g = sum(round(r["ga_better_mean"] * r["seeds"]) for r in figs)
    e = sum(round(r["equal_mean"] * r["seeds"]) for r in figs)
    p_value = P.sign_test(a, g)
    wins_a = sum(r["winner_ours"] == "A*" for r in table4)
    wins_g = sum(r["winner_ours"] == "GA" for r in table4)
    per_env = []
    for env in (1, 2):
        ae = sum(round(r["astar_better_mean"] * r["seeds"]) for r in figs
                 if r["environment"] == env)
        ge = sum(round(r["ga_better_mean"] * r["seeds"]) for r in figs
                 if r["environment"] == env)
        per_env.append(f"E{env}: {ae} vs {ge}, p {_p(P.sign_test(ae, ge))}")
    paper_part = ""
    if table4_paper:
        pa = sum(r["winner_ours"] == "A*" for r in table4_paper)
        pg = sum(r["winner_ours"] == "GA" for r in table4_paper)
        paper_part = (f"; Table 4 task under the paper profile: A* wins {pa}, GA wins {pg} "
                      f"of 60 (sign test p {_p(P.sign_test(pa, pg))})")
    if figs_paper:
        ap = sum(round(r["astar_better_mean"] * r["seeds"]) for r in figs_paper)
        gp = sum(round(r["ga_better_mean"] * r["seeds"]) for r in figs_paper)
        ep = sum(round(r["equal_mean"] * r["seeds"]) for r in figs_paper)
        paper_part += (f"; paired sequential tasks under the paper profile "
                       f"({figs_paper[0]['seeds']} seeds): A* better {ap}, equal {ep}, "
                       f"GA better {gp}, sign test p {_p(P.sign_test(ap, gp))}")
    significant = p_value < 0.05
    c1 = {"claim": "1: A* finds better F more often than GA",
          "verdict": ("holds" if a > g else "does not hold") if significant
          else "not shown (sign test p >= 0.05)",
          "numbers": f"paired sequential tasks ({settings.tasks} per robot, combination and "
                     f"seed; {len(settings.seeds)} seeds; crplan's criteria): A* better {a}, "
                     f"equal {e}, GA better {g}; two-sided sign test p {_p(p_value)} "
                     f"({'; '.join(per_env)}); Table 4 task: A* wins {wins_a}, GA wins "
                     f"{wins_g} of 60 (p {_p(P.sign_test(wins_a, wins_g))})" + paper_part}
    more = sum(d["ga_distinct_mean"] > d["astar_distinct"] for d in diversity)
    c2 = {"claim": "2: GA gives more diverse paths",
          "verdict": "holds" if more > len(diversity) / 2 else "does not hold",
          "numbers": "; ".join(
              f"E{d['environment']} S{d['sections']}: GA {d['ga_distinct_mean']:.1f} "
              f"(min {d['ga_distinct_min']:.0f}) vs A* {d['astar_distinct']} distinct paths "
              f"over 15 combinations (paper: {d['paper_ga_distinct']} vs "
              f"{d['paper_astar_distinct']})" for d in diversity)
          + ". The paper's text says A* tends to generate the same path; its own appendix "
            "shows " + ", ".join(f"{d['paper_astar_distinct']}" for d in diversity)
          + " distinct A* paths (E1 S2, E1 S4, E2 S2, E2 S4) over the 15 combinations"}
    parts = []
    holds = True
    for env in (1, 2):
        xg, xa = exponents.get((env, "ga")), exponents.get((env, "astar"))
        if xg is None or xa is None:
            continue
        parts.append(f"E{env}: growth exponent of time vs points GA {xg:.2f}, A* {xa:.2f}")
        holds &= xg < xa

    def median(env: int, name: str) -> float:
        return float(next(r["median_seconds"] for r in t5 if (
            r["environment"], r["sections"], r["planner"]) == (env, 2, name)))

    ratio = {name: median(1, name) / median(2, name) for name in ("ga", "astar")}
    parts.append(f"Table 5 ratio of median times (warmed up; median over combinations of "
                 f"each combination's median) Environment 1 (165 pts) / Environment 2 "
                 f"(61 pts), 2 sections: GA {ratio['ga']:.2f}, A* {ratio['astar']:.2f}")
    c3 = {"claim": "3: GA time hardly depends on the environment's size, A*'s grows with it",
          "verdict": "holds" if holds else "does not hold",
          "numbers": "; ".join(parts) + f" (resolutions {list(settings.resolutions)} points "
                     f"per arc)"}
    return [c1, c2, c3]


def _report_blocks(table4: list[dict[str, Any]], diversity: list[dict[str, Any]],
                   figs: list[dict[str, Any]], t5: list[dict[str, Any]],
                   resolution: list[dict[str, Any]], exponents: dict[tuple[int, str], float],
                   claims: list[dict[str, Any]], settings: P.Settings, out: Path,
                   table4_paper: list[dict[str, Any]] | None = None,
                   replay: dict[str, dict[str, Any]] | None = None) -> list:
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
    short = [{k: r[k] for k in ("environment", "sections", "combination", "ga_mean",
                                "ga_ci95_low", "ga_ci95_high", "ga_reached_share",
                                "ga_mean_reached", "astar", "optimal", "optimal_relaxed",
                                "paper_ga", "paper_astar", "winner_ours", "winner_paper")}
             for r in table4]
    return [
        ("h1", "crplan: reproduction of Shamilyan et al., section 5"),
        ("p", f"crplan {__version__}; seeds {list(settings.seeds)}; {settings.tasks} sequential "
              f"tasks per robot, combination and seed; {settings.timing_runs} timing runs. "
              "Paper values come from its Tables 4-5 and appendix. Under crplan's own "
              "criteria (profile default) F magnitudes are not the paper's: its criteria "
              "are decoded from its own tables (docs/decisions.md, 'The paper's own "
              "numbers') as the profile paper, under which Table 4 is re-run below. GA F "
              "is shown beside the share of GA runs that reached every section's goal."),
        ("h2", "The paper's claims"),
        ("table", claims),
        *_paper_blocks(table4_paper, replay, out),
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
        ("img", str(out / "figA1_env1.png"), "Fig. A1, 2 sections"),
        ("img", str(out / "figA1_env1_s4.png"), "Fig. A1, 4 sections"),
        ("img", str(out / "figA2_env2.png"), "Fig. A2, 2 sections"),
        ("img", str(out / "figA2_env2_s4.png"), "Fig. A2, 4 sections"),
        ("h2", "Figs. 19-20: sequential random tasks, twin robots"),
        ("img", str(out / "fig19_env1.png"), "Fig. 19"),
        ("img", str(out / "fig20_env2.png"), "Fig. 20"),
        ("p", "Under the paper profile (its decoded criteria at R = 350; each twin's f_mech "
              "the raw counts of its own store, from an empty history), fewer seeds:"),
        ("img", str(out / "fig19_env1_paper.png"), "Fig. 19, paper profile"),
        ("img", str(out / "fig20_env2_paper.png"), "Fig. 20, paper profile"),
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


def _paper_blocks(table4_paper: list[dict[str, Any]] | None,
                  replay: dict[str, dict[str, Any]] | None, out: Path) -> list:
    """The report's sections on the paper's own numbers: the replay of its published
    paths under both profiles, and Table 4 re-run under the ``paper`` profile."""
    if not table4_paper or not replay:
        return []
    s = replay["paper"]["summary"]
    summary = [{"profile": name, "A* within 1 %": f"{r['summary']['astar']['within']}/"
                f"{r['summary']['astar']['rows']}",
                "GA (valid path) within 1 %": f"{r['summary']['ga_valid']['within']}/"
                f"{r['summary']['ga_valid']['rows']}",
                "worst A*": r["summary"]["astar"]["worst"],
                "worst GA": r["summary"]["ga_valid"]["worst"]} for name, r in replay.items()]
    misses = [r for r in replay["paper"]["rows"] if r["path_valid"]
              and r["relative_error"] > replay["paper"]["tolerance"]]
    held = s.get("ga_valid_held_out", {})
    tested = s.get("ga_tested", {})
    replayed = {(r["environment"], r["sections"], r["combination"], r["planner"]):
                r["replayed_fitness"] for r in replay["paper"]["rows"]}
    reach = []
    for e, sec in P.ROBOTS:
        sel = [r for r in table4_paper if (r["environment"], r["sections"]) == (e, sec)]
        cheaper = sum(r["astar"] < replayed[(e, sec, r["combination"], "astar")] * (1 - 1e-9)
                      for r in sel)
        def share(flags: Any) -> str:
            return f"{sum(flags)}/{len(sel)}"

        reach.append({"environment": e, "sections": sec,
                      "GA runs reaching every goal (paper profile)":
                          statistics.mean(r["ga_reached_share"] for r in sel),
                      "published GA paths reaching every goal":
                          share(r["paper_ga_reached"] for r in sel),
                      "A* same path as published":
                          share(r["astar_same_path_as_paper"] for r in sel),
                      "A* F within 1 % of the paper's":
                          share(r["astar_relative_error"] <= 0.01 for r in sel),
                      "winner agrees with the paper":
                          share(r["winner_ours"] == r["winner_paper"] for r in sel),
                      "A* cheaper than the published A* path": f"{cheaper}/{len(sel)}"})
    cols = ("environment", "sections", "combination", "ga_mean", "ga_reached_share",
            "paper_ga", "astar", "paper_astar", "astar_same_path_as_paper", "ga_over_astar",
            "paper_ga_over_astar", "winner_ours", "winner_paper")
    return [
        ("h2", "The paper's own numbers: its published paths replayed"),
        ("p", "F of every published path (appendix) under each criteria profile, beside "
              "the paper's Table 4 (crplan paper replay). Under paper, the segment counts "
              f"are fitted to the published rows: only {tested.get('rows', 0)} GA rows "
              "test the fit (their paths occur in other rows too) and "
              f"{tested.get('within', 0)} of them are within 1 %; with counts fitted on the "
              f"A* rows only, {held.get('within', 0)} of {held.get('rows', 0)} GA rows are "
              "predicted within 1 %. Paths with a jump between non-neighbours "
              f"({len(s['invalid_paths'])}) are left out."),
        ("table", summary),
        ("table", s["by_group"]),
        ("p", "Rows off by more than 1 % under paper: " + ("; ".join(
            f"E{r['environment']} S{r['sections']} {r['planner']} combination "
            f"{r['combination']}: {r['relative_error']:.1%} (no non-negative segment "
            "counts fit its F together with the other rows: its F was not computed for "
            "the published path)" for r in misses) or "none") + "."),
        ("h2", "Table 4 under the paper profile"),
        ("img", str(out / "table4_ratio.png"), "Table 4 as GA / A* ratios"),
        ("p", "Algorithm 1 re-run with the paper's decoded criteria and fitted wear: like "
              "with like. Where crplan's A* (the paper's algorithm) finds a path cheaper "
              "than the published A* path under the same profile, the fitted counts price "
              "segments that no published A* path crosses (fixed by GA rows or left at the "
              "uniform history) lower than the paper's database did: the counts are "
              "identified only along the published paths."),
        ("table", reach),
        ("table", [{k: r[k] for k in cols} for r in table4_paper]),
    ]
