"""``crplan reproduce``: every experiment of the paper's §5 with one command.

Writes CSV tables, PNG figures, ``report.md``, a self-contained ``report.html`` and
``manifest.json`` into the output folder.
"""

from __future__ import annotations

import csv
import dataclasses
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
from crplan.experiments import breakdown as B
from crplan.experiments import mechanics_report as M
from crplan.experiments import paper as P
from crplan.experiments import resilience as R
from crplan.experiments.report import to_html, to_markdown
from crplan.provenance import provenance

EXPECTED_FILES = (
    "table4.csv", "table4_paper.csv", "replay.csv", "paths.csv", "diversity.csv",
    "figs19_20.csv", "table5.csv",
    "table5_summary.csv", "resolution.csv", "claims.csv",
    "table4.png", "table4_ratio.png", "figA1_env1.png", "figA1_env1_s4.png", "figA2_env2.png",
    "figA2_env2_s4.png", "fig19_env1.png", "fig20_env2.png", "fig19_env1_paper.png",
    "fig20_env2_paper.png", "figs19_20_paper.csv",
    "table5.png", "resolution.png", "report.md", "report.html", "manifest.json",
    "figs19_20_shares.csv", "f_breakdown.csv", "f_breakdown.png", "lifetimes.csv",
    "lifetime_tests.csv", "cc_table4.csv", "cc_figs19_20.csv", "claims_by_workspace.csv",
    "fig19_20_cc.png", "headline_claim.csv", "model_error.csv", "model_error.png",
)
#: Written by the full run only (``Settings.mechanics_scenes``).
FULL_RUN_FILES = ("cosserat_scenes.csv",)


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


def _goal_mark(reached: int, runs: int) -> str:
    """How many of a Table 4 row's GA runs reached every section's goal, as the table
    marks it.

    Examples
    --------
    >>> _goal_mark(3, 3), _goal_mark(0, 3), _goal_mark(1, 3)
    ('reached (3 of 3 runs)', 'NOT REACHED (0 of 3 runs)', 'not reached in 2 of 3 runs')
    """
    if reached == runs:
        return f"reached ({reached} of {runs} runs)"
    if reached == 0:
        return f"NOT REACHED (0 of {runs} runs)"
    return f"not reached in {runs - reached} of {runs} runs"


def _spread(values: list[float]) -> tuple[float, float, float]:
    return float(statistics.mean(values)), float(min(values)), float(max(values))


def _gap(f: float, best: float) -> float:
    return (f - best) / best if best > 0 else 0.0


def make_manifest(settings: P.Settings, jobs: int, timings: dict[str, float]
                  ) -> dict[str, Any]:
    """``manifest.json``'s content: crplan's version, what it ran with
    (:func:`crplan.provenance.provenance`: the source digest, the git commit, Python's and
    the libraries' versions), the settings, the machine, the stages' timings, the files.

    Examples
    --------
    >>> m = make_manifest(P.Settings(), 2, {})
    >>> m["provenance"]["numpy"] == np.__version__ and m["jobs"] == 2
    True
    """
    return {
        "crplan_version": __version__,
        "provenance": provenance(),
        "settings": dataclasses.asdict(settings),
        "start": list(P.START), "goal": list(P.GOAL), "jobs": jobs,
        "platform": {"python": platform.python_version(), "system": platform.platform(),
                     "machine": platform.machine(), "cpus": os.cpu_count()},
        "timings_s": timings,
        "files": list(EXPECTED_FILES) + (list(FULL_RUN_FILES) if settings.mechanics_scenes
                                          else []),
    }


def reproduce(out: Path, settings: P.Settings, jobs: int | None = None,
              progress: bool = True) -> dict[str, Any]:
    """Run the paper's experiments and write their tables, figures, report and manifest
    into ``out``; returns the manifest."""
    t_start = time.perf_counter()
    out.mkdir(parents=True, exist_ok=True)
    n_jobs = jobs or os.cpu_count() or 1
    timings: dict[str, float] = {}

    def stage(name: str, fn: Callable[[], Any]) -> Any:
        t = time.perf_counter()
        value = fn()
        timings[name] = time.perf_counter() - t
        return value

    r: dict[str, Any] = {}
    r["table4"], r["paths"], raw4 = stage("table4", lambda: _table4(settings, n_jobs, progress))
    r["diversity"] = _diversity(raw4, settings)
    r["table4_paper"], r["replay"], raw4_paper = stage(
        "paper_profile", lambda: _paper_profile(settings, n_jobs, progress))
    r["breakdown"] = B.breakdown_rows(raw4, "default") + B.breakdown_rows(raw4_paper, "paper")
    r["figs"], shares = stage("figs19_20", lambda: _figs19_20(settings, n_jobs, progress))
    r["figs_paper"], shares_paper = stage("figs19_20_paper", lambda: _figs19_20(
        settings, n_jobs, progress, "paper", settings.seeds[:settings.paper_task_seeds]))
    r["shares"] = shares + shares_paper
    lifetime_units = stage("lifetimes", lambda: _run_jobs(R.lifetime_jobs(
        settings.lifetime_envs, 2, tuple(range(settings.lifetime_seeds)),
        settings.lifetime_tasks, settings.lifetime_segment_limit,
        settings.lifetime_motor_limit), n_jobs, "Lifetimes", progress))
    r["lifetimes"], r["lifetime_tests"] = R.lifetime_tables(lifetime_units)
    r["headline"] = R.headline_verdicts(lifetime_units)
    r["cc"] = stage("constant_curvature", lambda: _cc_rerun(settings, n_jobs, progress))
    r["model_error"] = stage("mechanics", lambda: M.model_error(
        settings.mechanics_steps_per_move))
    r["cosserat_scenes"] = (stage("mechanics_scenes", M.scenes_on_cosserat)
                            if settings.mechanics_scenes else None)
    r["table5"], r["t5_summary"], r["resolution"], r["exponents"] = stage(
        "table5_and_resolution", lambda: _timings(settings, progress))
    r["claims"] = _claims(r["table4"], r["figs"], r["diversity"], r["t5_summary"],
                          r["exponents"], settings, r["table4_paper"], r["figs_paper"])
    r["claims"] += R.headline_claims(r["headline"])
    r["by_workspace"] = _claims_by_workspace(r["table4"], r["figs"], r["diversity"],
                                             r["exponents"], r["cc"])
    _write_tables(out, r)
    _write_figures(out, r, raw4, settings)
    manifest = make_manifest(settings, n_jobs, timings)
    blocks = _report_blocks(r["table4"], r["diversity"], r["figs"], r["t5_summary"],
                            r["resolution"], r["exponents"], r["claims"], settings, out,
                            r["table4_paper"], r["replay"])
    blocks[4:4] = [*_workspace_blocks(r["by_workspace"], settings),
                   *_figs_share_blocks(r["shares"]),
                   *_lifetime_blocks(r["lifetimes"], r["lifetime_tests"], settings,
                                     r["headline"]),
                   *_breakdown_blocks(r["breakdown"], out), *_cc_blocks(r["cc"], out),
                   *M.write(out, r["model_error"]),
                   *(M.write_scenes(out, r["cosserat_scenes"])
                     if r["cosserat_scenes"] is not None else [])]
    (out / "report.md").write_text(to_markdown(blocks))
    (out / "report.html").write_text(to_html(blocks, "crplan: reproduction of the paper"))
    manifest["timings_s"]["total"] = time.perf_counter() - t_start
    (out / "manifest.json").write_text(json.dumps(manifest, indent=2))
    return manifest


def _write_tables(out: Path, r: dict[str, Any]) -> None:
    """Every CSV table of the run."""
    exponents = [{"environment": e, "planner": n, "points_per_arc": "fit",
                  "growth_exponent": x} for (e, n), x in r["exponents"].items()]
    for name, rows in (
            ("table4.csv", r["table4"]), ("table4_paper.csv", r["table4_paper"]),
            ("replay.csv", r["replay"]["paper"]["rows"] + r["replay"]["default"]["rows"]),
            ("figs19_20_paper.csv", r["figs_paper"]), ("paths.csv", r["paths"]),
            ("diversity.csv", r["diversity"]), ("figs19_20.csv", r["figs"]),
            ("table5.csv", r["table5"]), ("table5_summary.csv", r["t5_summary"]),
            ("resolution.csv", r["resolution"] + exponents), ("claims.csv", r["claims"]),
            ("figs19_20_shares.csv", r["shares"]), ("f_breakdown.csv", r["breakdown"]),
            ("lifetimes.csv", r["lifetimes"]), ("lifetime_tests.csv", r["lifetime_tests"]),
            ("cc_table4.csv", r["cc"]["table4"]), ("cc_figs19_20.csv", r["cc"]["figs"]),
            ("claims_by_workspace.csv", r["by_workspace"]),
            ("headline_claim.csv", r["headline"])):
        _write_csv(out / name, rows)


def _write_figures(out: Path, r: dict[str, Any], raw4: list[dict[str, Any]],
                   settings: P.Settings) -> None:
    """Every PNG figure of the run."""
    from crplan.plots import experiments as F

    F.plot_table4(r["table4"], out / "table4.png", len(settings.seeds))
    published = P.paper_paths()
    for env_kind in (1, 2):
        for sec, suffix in ((2, ""), (4, "_s4")):
            F.plot_appendix_paths(raw4, env_kind,
                                  out / f"figA{env_kind}_env{env_kind}{suffix}.png",
                                  P.START, P.GOAL, sec, published)
    F.plot_table4_ratio(r["table4_paper"], out / "table4_ratio.png", len(settings.seeds))
    seeds = f"{min(settings.seeds)}-{max(settings.seeds)}"
    F.plot_task_counts(r["figs"], 1, out / "fig19_env1.png", seeds)
    F.plot_task_counts(r["figs"], 2, out / "fig20_env2.png", seeds)
    paper_seeds = settings.seeds[:settings.paper_task_seeds]
    paper_label = f"{min(paper_seeds)}-{max(paper_seeds)}, paper profile"
    F.plot_task_counts(r["figs_paper"], 1, out / "fig19_env1_paper.png", paper_label)
    F.plot_task_counts(r["figs_paper"], 2, out / "fig20_env2_paper.png", paper_label)
    cc_seeds = r["cc"]["seeds"]
    F.plot_task_counts(r["cc"]["figs"], "cc", out / "fig19_20_cc.png",
                       f"{min(cc_seeds)}-{max(cc_seeds)}, default profile")
    F.plot_breakdown(r["breakdown"], B.criterion_names(r["breakdown"]) + list(B.EXTRA_PARTS),
                     out / "f_breakdown.png")
    F.plot_table5(r["t5_summary"], out / "table5.png")
    F.plot_resolution(r["resolution"], out / "resolution.png")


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
        n_reached = int(sum(r["ga_reached"]))
        table4.append({
            "environment": key[0], "sections": key[1], "combination": key[2],
            "ga_mean": ga_mean, "ga_min": ga_min, "ga_max": ga_max,
            "ga_ci95_low": lo, "ga_ci95_high": hi,
            "ga_reached_share": float(np.mean(r["ga_reached"])),
            "ga_goal": _goal_mark(n_reached, len(r["ga_reached"])),
            "ga_mean_reached": float(np.mean(reached_f)) if reached_f else None,
            "astar": r["astar"], "optimal": r["optimal"], "optimal_relaxed": r["optimal_relaxed"],
            "paper_ga": pa["ga"], "paper_astar": pa["astar"],
            "winner_ours": _winner(r["astar"], ga_mean),
            "winner_reached": (_winner(r["astar"], float(np.mean(reached_f)))
                               if reached_f and r["astar_reached"] else None),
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
                   ) -> tuple[list[dict[str, Any]], dict[str, dict[str, Any]],
                              list[dict[str, Any]]]:
    """Table 4 re-run under the ``paper`` profile (the paper's decoded criteria and
    fitted wear), beside the paper's F and paths; the replay of the published paths
    under both profiles; and the raw units (for F by criterion)."""
    from crplan.decision.profiles import paper_sum_identified

    units = _run_jobs([(P.unit_table4, (e, s, settings.seeds, "paper")) for e, s in P.ROBOTS],
                      n_jobs, "Table 4 (paper profile)", progress)
    paper4 = P.paper_table4()
    pp = P.paper_paths()
    rows = []
    for r in (x for u in units for x in u):
        key = (r["environment"], r["sections"], r["combination"])
        pa = paper4[key]
        ga_mean = float(np.mean(r["ga"]))
        reached_f = [f for f, ok in zip(r["ga"], r["ga_reached"]) if ok]
        lo, hi = P.bootstrap_interval(r["ga"], P._rng(1, *key))
        published_ga = pp[(*key, "ga")]
        rows.append({
            "environment": key[0], "sections": key[1], "combination": key[2],
            "ga_mean": ga_mean, "ga_ci95_low": lo, "ga_ci95_high": hi,
            "ga_reached_share": float(np.mean(r["ga_reached"])),
            "ga_mean_reached": float(np.mean(reached_f)) if reached_f else None,
            "paper_ga": pa["ga"],
            "paper_ga_reached": all(p[-1] == P.GOAL[k] for k, p in enumerate(published_ga)),
            "astar": r["astar"], "paper_astar": pa["astar"],
            "astar_relative_error": abs(r["astar"] - pa["astar"]) / pa["astar"],
            "astar_same_path_as_paper": r["astar_paths"] == pp[(*key, "astar")],
            "astar_f_mech_identified": paper_sum_identified(key[0], r["astar_paths"]),
            "optimal": r["optimal"],
            "ga_over_astar": ga_mean / r["astar"],
            "paper_ga_over_astar": pa["ga"] / pa["astar"],
            "winner_ours": _winner(r["astar"], ga_mean),
            "winner_reached": (_winner(r["astar"], float(np.mean(reached_f)))
                               if reached_f and r["astar_reached"] else None),
            "winner_paper": _winner(pa["astar"], pa["ga"]),
        })
    replay = {name: P.replay_table4(name) for name in ("paper", "default")}
    for name, res in replay.items():
        for row in res["rows"]:
            row["profile"] = name
    return rows, replay, [x for u in units for x in u]


def _diversity(raw4: list[dict[str, Any]], settings: P.Settings,
               robots: list[tuple[int | str, int]] | None = None) -> list[dict[str, Any]]:
    """Distinct paths per robot: ours (GA per seed, A*) beside the paper's (where the
    robot is one of the paper's)."""
    diversity = []
    pp = P.paper_paths()
    for e, s in (P.ROBOTS if robots is None else robots):
        sel = [r for r in raw4 if r["environment"] == e and r["sections"] == s]
        ga_counts = [len({tuple(map(tuple, r["ga_paths"][i])) for r in sel})
                     for i in range(len(sel[0]["ga_paths"]))]
        m, lo, hi = _spread([float(c) for c in ga_counts])
        row: dict[str, Any] = {
            "environment": e, "sections": s,
            "ga_distinct_mean": m, "ga_distinct_min": lo, "ga_distinct_max": hi,
            "astar_distinct": len({tuple(map(tuple, r["astar_paths"])) for r in sel}),
        }
        if e in P.RIGID_KINDS:
            row["paper_ga_distinct"] = len({tuple(map(tuple, pp[(e, s, c, "ga")]))
                                            for c in P.COMBINATIONS})
            row["paper_astar_distinct"] = len({tuple(map(tuple, pp[(e, s, c, "astar")]))
                                               for c in P.COMBINATIONS})
        diversity.append(row)
    return diversity


OUTCOMES = ("astar_better", "equal", "ga_better")


def _figs19_20(settings: P.Settings, n_jobs: int, progress: bool, profile: str = "default",
               seeds: tuple[int, ...] | None = None,
               robots: list[tuple[int | str, int]] | None = None
               ) -> tuple[list[dict[str, Any]], list[dict[str, Any]]]:
    """Figs. 19-20: per robot and combination, the tasks where A* is better, both are
    equal, GA is better (mean, min, max and bootstrap 95 % interval over seeds), under a
    criteria profile; and per environment the share of tasks of each outcome with its
    bootstrap interval over seeds (:func:`_outcome_shares`)."""
    seeds = settings.seeds if seeds is None else seeds
    robots = P.ROBOTS if robots is None else robots
    task_units = _run_jobs(
        [(P.unit_tasks, (e, s, c, seed, settings.tasks, profile))
         for e, s in robots for c in P.COMBINATIONS for seed in seeds],
        n_jobs, f"Figs. 19-20 ({profile}{'' if robots is P.ROBOTS else ', ' + str(robots[0][0])})",
        progress)
    figs = []
    for e, s in robots:
        for c in P.COMBINATIONS:
            sel = [u for u in task_units if (u["environment"], u["sections"],
                                             u["combination"]) == (e, s, c)]
            row: dict[str, Any] = {"environment": e, "sections": s, "combination": c,
                                   "profile": profile, "tasks": settings.tasks,
                                   "seeds": len(sel)}
            for k, outcome in enumerate(OUTCOMES):
                values = [float(u[outcome]) for u in sel]
                m, lo, hi = _spread(values)
                ci = P.bootstrap_interval(values, P._rng(2, k, s, c))
                row.update({f"{outcome}_mean": m, f"{outcome}_min": lo, f"{outcome}_max": hi,
                            f"{outcome}_ci95_low": ci[0], f"{outcome}_ci95_high": ci[1]})
            figs.append(row)
    return figs, _outcome_shares(task_units, profile, settings.tasks)


def _outcome_shares(task_units: list[dict[str, Any]], profile: str, tasks: int
                    ) -> list[dict[str, Any]]:
    """Per environment: each seed's share of tasks (over both robots and all 15
    combinations) where A* is better, both are equal, GA is better; their mean with a
    bootstrap 95 % interval over seeds, beside the sign test over all the paired tasks."""
    out = []
    for e in sorted({u["environment"] for u in task_units}, key=str):
        sel = [u for u in task_units if u["environment"] == e]
        seeds = sorted({u["seed"] for u in sel})
        row: dict[str, Any] = {"environment": e, "profile": profile, "seeds": len(seeds),
                               "paired_tasks": tasks * len(sel)}
        for k, outcome in enumerate(OUTCOMES):
            per_seed = [sum(u[outcome] for u in sel if u["seed"] == seed)
                        / (tasks * sum(u["seed"] == seed for u in sel)) for seed in seeds]
            lo, hi = P.bootstrap_interval(per_seed, P._rng(3, k, len(seeds)))
            row.update({f"{outcome}_share": float(np.mean(per_seed)),
                        f"{outcome}_ci95_low": lo, f"{outcome}_ci95_high": hi})
        a = sum(u["astar_better"] for u in sel)
        g = sum(u["ga_better"] for u in sel)
        ar = sum(u["astar_better_reached"] for u in sel)
        gr = sum(u["ga_better_reached"] for u in sel)
        both = ar + gr + sum(u["equal_reached"] for u in sel)
        row.update({"astar_better_tasks": a, "ga_better_tasks": g,
                    "sign_test_p": P.sign_test(a, g), "tasks_both_reached": both,
                    "astar_better_reached": ar, "ga_better_reached": gr,
                    "sign_test_p_reached": P.sign_test(ar, gr)})
        out.append(row)
    return out


def _timings(settings: P.Settings, progress: bool) -> tuple[
        list[dict[str, Any]], list[dict[str, Any]], list[dict[str, Any]],
        dict[tuple[int, str], float]]:
    """Table 5 (rows and summary beside the paper's seconds) and the resolution suite
    with its fitted growth exponents; run one at a time, so that parallel work does not
    distort them."""
    t5_units = _run_jobs([(P.unit_timing, (e, s, settings.timing_runs)) for e, s in P.ROBOTS],
                         1, "Table 5", progress)
    res_units = _run_jobs([(P.unit_resolution, (e, ppa, settings.resolution_pairs))
                           for e in (1, 2, "cc") for ppa in settings.resolutions],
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
                               "fastest_combination_median_seconds": min(medians),
                               "slowest_combination_median_seconds": max(medians),
                               "paper_seconds": theirs,
                               "paper_fastest_combination_seconds":
                                   min(theirs_l) if theirs_l else None,
                               "paper_slowest_combination_seconds":
                                   max(theirs_l) if theirs_l else None,
                               "speedup": theirs / ours if theirs else None})
    resolution = [x for u in res_units for x in u]
    exponents = {}
    for e in (1, 2, "cc"):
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
                       f"({figs_paper[0]['seeds']} seed(s)): A* better {ap}, equal {ep}, "
                       f"GA better {gp}, sign test p {_p(P.sign_test(ap, gp))}")
    significant = p_value < 0.05
    c1 = {"claim": "1: A* finds better F more often than GA",
          "verdict": ("holds" if a > g else "does not hold") if significant
          else "not shown (sign test p >= 0.05)",
          "numbers": f"paired sequential tasks ({settings.tasks} per robot, combination and "
                     f"seed; {len(settings.seeds)} seeds; crplan's criteria): A* better {a}, "
                     f"equal {e}, GA better {g}; two-sided sign test p {_p(p_value)} "
                     f"({'; '.join(per_env)}); Table 4 task: A* wins {wins_a}, GA wins "
                     f"{wins_g} of 60 (p {_p(P.sign_test(wins_a, wins_g))}; "
                     f"{_short_wins(table4)} of the GA's wins short of the goal)" + paper_part}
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
    theirs = P.paper_table5_average()
    parts.append("the paper's own Table 5 averages give GA "
                 f"{theirs[(1, 2, 'ga')] / theirs[(2, 2, 'ga')]:.2f}, A* "
                 f"{theirs[(1, 2, 'astar')] / theirs[(2, 2, 'astar')]:.2f}; the verdict "
                 "rests on the growth exponents (sizes beyond the paper's; timings on a "
                 "shared machine are noisy)")
    c3 = {"claim": "3: GA time hardly depends on the environment's size, A*'s grows with it",
          "verdict": "holds" if holds else "does not hold",
          "numbers": "; ".join(parts) + f" (resolutions {list(settings.resolutions)} points "
                     f"per arc)"}
    return [c1, c2, c3]


def _short_wins(table4: list[dict[str, Any]]) -> int:
    """Table 4 rows the GA wins where a GA run did not reach every goal ("short of the
    goal" in claim 1's numbers)."""
    return sum(r["winner_ours"] == "GA" and r["ga_reached_share"] < 1 for r in table4)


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
                                "ga_ci95_low", "ga_ci95_high", "ga_goal",
                                "ga_mean_reached", "astar", "optimal", "optimal_relaxed",
                                "paper_ga", "paper_astar", "winner_ours", "winner_reached",
                                "winner_paper")}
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
                      "other A* paths whose f_mech the paper's rows identify":
                          share(r["astar_f_mech_identified"] and not
                                r["astar_same_path_as_paper"] for r in sel),
                      "A* F within 1 % of the paper's":
                          share(r["astar_relative_error"] <= 0.01 for r in sel),
                      "winner agrees with the paper":
                          share(r["winner_ours"] == r["winner_paper"] for r in sel),
                      "A* cheaper than the published A* path": f"{cheaper}/{len(sel)}"})
    cols = ("environment", "sections", "combination", "ga_mean", "ga_reached_share",
            "ga_mean_reached", "paper_ga", "astar", "paper_astar", "astar_same_path_as_paper",
            "ga_over_astar", "paper_ga_over_astar", "winner_ours", "winner_reached",
            "winner_paper")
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
              "with like. " + _astar_path_note(table4_paper)),
        ("table", reach),
        ("table", [{k: r[k] for k in cols} for r in table4_paper]),
    ]


# ------------------------------------------------------------------ issue 17: cc re-run
CC_ROBOTS: list[tuple[int | str, int]] = [("cc", 2), ("cc", 4)]


def _cc_rerun(settings: P.Settings, n_jobs: int, progress: bool) -> dict[str, Any]:
    """Table 4 (its task at the same motor positions: :func:`paper.task_endpoints`),
    the paths' diversity and Figs. 19-20 on the constant-curvature workspace, default
    profile (the paper profile's constants were fitted on the rigid-rod workspaces),
    with the first ``cc_seeds`` seeds."""
    seeds = settings.seeds[:settings.cc_seeds]
    units = _run_jobs([(P.unit_table4, (e, s, seeds)) for e, s in CC_ROBOTS], n_jobs,
                      "Table 4 (cc)", progress)
    raw = [x for u in units for x in u]
    table4 = []
    for r in raw:
        reached_f = [f for f, ok in zip(r["ga"], r["ga_reached"]) if ok]
        lo, hi = P.bootstrap_interval(r["ga"], P._rng(4, r["sections"], r["combination"]))
        table4.append({
            "environment": r["environment"], "sections": r["sections"],
            "combination": r["combination"], "ga_mean": float(np.mean(r["ga"])),
            "ga_ci95_low": lo, "ga_ci95_high": hi,
            "ga_reached_share": float(np.mean(r["ga_reached"])),
            "ga_mean_reached": float(np.mean(reached_f)) if reached_f else None,
            "astar": r["astar"], "astar_reached": r["astar_reached"], "optimal": r["optimal"],
            "winner_ours": _winner(r["astar"], float(np.mean(r["ga"]))),
            "winner_reached": (_winner(r["astar"], float(np.mean(reached_f)))
                               if reached_f and r["astar_reached"] else None)})
    figs, shares = _figs19_20(settings, n_jobs, progress, "default", seeds, CC_ROBOTS)
    return {"table4": table4, "diversity": _diversity(raw, settings, CC_ROBOTS),
            "figs": figs, "shares": shares, "seeds": seeds}


def _workspace_claims(env: int | str, table4: list[dict[str, Any]],
                      figs: list[dict[str, Any]], diversity: list[dict[str, Any]],
                      exponents: dict[tuple[Any, str], float]) -> list[tuple[str, str]]:
    """The three claims' verdicts and statistics on one workspace (both robots)."""
    fs = [r for r in figs if r["environment"] == env]
    a = sum(round(r["astar_better_mean"] * r["seeds"]) for r in fs)
    g = sum(round(r["ga_better_mean"] * r["seeds"]) for r in fs)
    p = P.sign_test(a, g)
    t4 = [r for r in table4 if r["environment"] == env]
    wa = sum(r["winner_ours"] == "A*" for r in t4)
    wg = sum(r["winner_ours"] == "GA" for r in t4)
    v1 = ("holds" if a > g else "does not hold") if p < 0.05 else "not shown"
    s1 = (f"paired tasks ({fs[0]['seeds']} seed(s)): A* better {a}, GA better {g}, sign "
          f"test p {_p(p)}; Table 4 task: A* wins {wa}, GA wins {wg} of {len(t4)}")
    dv = [d for d in diversity if d["environment"] == env]
    more = sum(d["ga_distinct_mean"] > d["astar_distinct"] for d in dv)
    v2 = "holds" if more > len(dv) / 2 else "does not hold"
    s2 = "; ".join(f"S{d['sections']}: GA {d['ga_distinct_mean']:.1f} vs A* "
                   f"{d['astar_distinct']} distinct paths" for d in dv)
    xg, xa = exponents.get((env, "ga")), exponents.get((env, "astar"))
    if xg is None or xa is None:
        v3, s3 = "not run", "no resolution suite"
    else:
        v3 = "holds" if xg < xa else "does not hold"
        s3 = f"time growth exponent GA {xg:.2f}, A* {xa:.2f}"
    return [(v1, s1), (v2, s2), (v3, s3)]


def _claims_by_workspace(table4: list[dict[str, Any]], figs: list[dict[str, Any]],
                         diversity: list[dict[str, Any]],
                         exponents: dict[tuple[Any, str], float],
                         cc: dict[str, Any]) -> list[dict[str, Any]]:
    """Claim | rigid-rod Env 1 | Env 2 | constant-curvature | survives? -- the verdicts
    with their statistics; a claim survives where the constant-curvature verdict is the
    rigid-rod one on both environments."""
    names = ("1: A* finds better F more often than GA", "2: GA gives more diverse paths",
             "3: GA time hardly depends on the environment's size, A*'s grows with it")
    per = {1: _workspace_claims(1, table4, figs, diversity, exponents),
           2: _workspace_claims(2, table4, figs, diversity, exponents),
           "cc": _workspace_claims("cc", cc["table4"], cc["figs"], cc["diversity"],
                                   exponents)}
    rows = []
    for k, name in enumerate(names):
        (v1, s1), (v2, s2), (vc, sc) = per[1][k], per[2][k], per["cc"][k]
        if v1 != v2:
            survives = "rigid-rod verdicts differ"
        elif vc == v1:
            survives = "yes"
        else:
            survives = f"no ({v1} on rigid-rod, {vc} on constant-curvature)"
        rows.append({"claim": name, "rigid-rod Env 1": f"{v1}: {s1}",
                     "rigid-rod Env 2": f"{v2}: {s2}",
                     "constant-curvature": f"{vc}: {sc}", "survives?": survives})
    return rows


def _workspace_blocks(by_workspace: list[dict[str, Any]], settings: P.Settings) -> list:
    cc_seeds = settings.seeds[:settings.cc_seeds]
    return [
        ("h2", "The claims on the rigid-rod and the constant-curvature model (issue 17)"),
        ("p", "Each claim per workspace, default profile (crplan's criteria, Table 3's "
              "weights). The paper profile is for the rigid-rod environments only: its "
              "constants (R = 350, the motor history, the segment counts) were fitted "
              "there. Constant-curvature: the workspace --env cc (SPEC §10), the Table 4 "
              "task at the motor positions of Environment 1's start and goal, "
              f"{len(cc_seeds)} seed(s) (rigid-rod: {len(settings.seeds)}). Claim 1: "
              "two-sided sign test over the paired tasks of Figs. 19-20 (ties dropped), "
              "'not shown' at p >= 0.05; claim 2: GA distinct paths over the 15 "
              "combinations (mean over seeds) above A*'s on both robots; claim 3: the "
              "GA's fitted growth exponent of planning time against points below A*'s."),
        ("table", by_workspace),
    ]


def _figs_share_blocks(shares: list[dict[str, Any]]) -> list:
    return [
        ("h2", "Figs. 19-20 over seeds: shares with bootstrap 95 % intervals"),
        ("p", "Per environment and profile, each seed's share of its paired tasks (both "
              "robots, 15 combinations) where A* is better, both are equal, GA is better; "
              "the mean over seeds with its percentile bootstrap 95 % interval (one seed: "
              "no interval, shown as the value), beside the sign test over all the paired "
              "tasks (ties dropped). Per-combination intervals are in figs19_20.csv."),
        ("table", [{k: (_p(v).removeprefix("= ") if k.startswith("sign_test_p") else v)
                    for k, v in r.items()}
                   for r in shares]),
    ]


def _lifetime_blocks(lifetimes: list[dict[str, Any]], tests: list[dict[str, Any]],
                     settings: P.Settings, headline: list[dict[str, Any]]) -> list:
    return [
        ("h2", "Time to maintenance: does the GA's diversity lengthen it?"),
        ("p", "The paper's central resilience claim, measured with crplan lifetime "
              "compare's GA, A* and wear-spreading settings (experiments/lifetime.py): "
              f"Environment(s) {', '.join(map(str, settings.lifetime_envs))}, 2 sections, "
              "random sequential tasks (each start the previous goal), seeds "
              f"0-{settings.lifetime_seeds - 1} (every setting of a seed walks the same "
              "goals). Maintenance is measured three ways: when a segment has been "
              f"traversed {settings.lifetime_segment_limit} times (lifetime compare's "
              "default is 500: sized to fit make run), when a motor has made "
              f"{settings.lifetime_motor_limit} steps, and whichever of the two comes "
              "first; each lifetime runs until both are reached or after "
              f"{settings.lifetime_tasks} tasks (one not due by then counts as "
              f"{settings.lifetime_tasks}, see not_due: a lower bound)."),
        ("p", "The verdict (claims table, claim 4): per environment and weight "
              "combination, the GA's tasks to maintenance against A*'s under the same "
              "weights, paired on seeds; the mean difference GA - A* with its paired "
              "Student t 95 % interval; 'holds' where the interval lies above 0, 'does "
              "not hold' where it lies below, 'not shown' where it spans 0 (or with one "
              "seed)."),
        ("table", headline),
        ("p", "Per setting: mean over seeds with percentile bootstrap 95 % intervals; the "
              "comparisons are paired on seeds (two-sided Wilcoxon signed-rank, exact at "
              "this size, and the sign test). Wear metrics are of the tasks run. "
              "wear-spreading is the beyond-the-paper planner aimed at the most-worn "
              "segment; its weights are its own (distance only)."),
        ("table", lifetimes),
        ("table", tests),
    ]


def _breakdown_blocks(breakdown: list[dict[str, Any]], out: Path) -> list:
    return [
        ("h2", "F by criterion (the paper's extension 3)"),
        ("p", "Each criterion's weighted contribution (weight times the criterion's value "
              "summed over the sections) to F of Table 4's rows, ours under both "
              "profiles: A*'s plan and the GA's (mean over seeds); the robot constant is "
              "the paper profile's motor history (weight x 6000 moves), the penalty that "
              "of steps between non-neighbours. The parts sum to F (f_breakdown.csv has "
              "every row). Mean shares of F per robot and planner:"),
        ("img", str(out / "f_breakdown.png"), "F by criterion"),
        ("table", B.breakdown_summary(breakdown)),
    ]


def _cc_blocks(cc: dict[str, Any], out: Path) -> list:
    return [
        ("h2", "The paper's experiments on the constant-curvature workspace (issue 17)"),
        ("p", "Table 4's task on --env cc (2 and 4 sections), default profile; "
              "winner_reached compares A* with the GA's runs that reached the goal only."),
        ("table", cc["table4"]),
        ("table", cc["diversity"]),
        ("img", str(out / "fig19_20_cc.png"), "Figs. 19-20 on the constant-curvature workspace"),
        ("table", [{k: (_p(v).removeprefix("= ") if k.startswith("sign_test_p") else v)
                    for k, v in r.items()}
                   for r in cc["shares"]]),
    ]


def _astar_path_note(table4_paper: list[dict[str, Any]]) -> str:
    """How many published A* paths crplan's A* reproduces under the paper profile, and
    why the others differ (issue 15's Environment 2 question)."""
    parts = []
    for e in P.RIGID_KINDS:
        sel = [r for r in table4_paper if r["environment"] == e]
        same = sum(r["astar_same_path_as_paper"] for r in sel)
        other = [r for r in sel if not r["astar_same_path_as_paper"]]
        ident = [r for r in other if r["astar_f_mech_identified"]]
        cheaper = sum(r["astar"] < r["paper_astar"] for r in ident)
        parts.append(f"Environment {e}: {same} of {len(sel)} published A* paths reproduced "
                     f"exactly; of the {len(other)} others, {len(ident)} have an f_mech the "
                     f"paper's rows identify ({cheaper} of them cheaper than the paper's F)")
    return ("; ".join(parts) + ". Where a path's f_mech is not identified (its segment "
            "incidence is outside the span of the published rows that fixed the counts), "
            "its F under this profile is the fit's choice, pulled toward the uniform "
            "history, not the paper's data: the fitted counts are identified only as sums "
            "along whole published paths, so a path that joins pieces of several of them "
            "is priced by counts the paper does not determine. Such a miss says nothing "
            "about the planner or the decoded formulas.")
