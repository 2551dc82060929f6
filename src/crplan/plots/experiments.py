"""Figures of the paper's experiments: Table 4 bars, Figs. A1-A2 paths, Figs. 19-20
stacked bars, Table 5 timings, and the resolution scaling."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.collections import LineCollection

from crplan.geometry.environments import build_environment
from crplan.plots.environment import _save


def ga_label(seeds: int | None) -> str:
    """How a GA bar's value is named: one seed's F, or the mean over the seeds.

    Examples
    --------
    >>> ga_label(1), ga_label(5), ga_label(None)
    ('one seed', 'mean of 5 seeds', 'mean of seeds')
    """
    if seeds == 1:
        return "one seed"
    return f"mean of {seeds} seeds" if seeds else "mean of seeds"


def plot_table4(rows: list[dict[str, Any]], out: Path, seeds: int | None = None) -> Path:
    """Table 4 as bars, per robot two panels on their own axes: crplan's F under its own
    criteria (profile default: GA mean over seeds, A*, the exact optimum) and the paper's
    published F (its own criteria, 3-15x larger: not comparable on one axis). A GA bar
    is hatched where a GA run did not reach every goal (``ga_reached_share`` below 1)."""
    robots = [(1, 2), (1, 4), (2, 2), (2, 4)]
    fig, axes = plt.subplots(2, 4, figsize=(18, 8.5), dpi=100)
    for col, (env, sec) in enumerate(robots):
        sel = sorted((r for r in rows if r["environment"] == env and r["sections"] == sec),
                     key=lambda r: r["combination"])
        x = np.arange(len(sel))
        ours, theirs = axes[col // 2, 2 * (col % 2)], axes[col // 2, 2 * (col % 2) + 1]
        for ax, series, what in (
                (ours, [(f"GA ({ga_label(seeds)})", "ga_mean", "#1f77b4"),
                        ("A*", "astar", "#ff7f0e"), ("optimal", "optimal", "#2ca02c")],
                 "crplan, default profile"),
                (theirs, [("GA (paper)", "paper_ga", "#aec7e8"),
                          ("A* (paper)", "paper_astar", "#ffbb78")], "the paper's Table 4")):
            wdt = 0.8 / len(series)
            for k, (label, key, colour) in enumerate(series):
                bars = ax.bar(x + (k - (len(series) - 1) / 2) * wdt, [r[key] for r in sel],
                              wdt, label=label, color=colour)
                if key == "ga_mean":
                    for bar, r in zip(bars, sel):
                        if r.get("ga_reached_share", 1.0) < 1.0:
                            bar.set_hatch("///")
                            bar.set_edgecolor("black")
            ax.set_yscale("log")
            ax.set_xticks(x, [str(r["combination"]) for r in sel], fontsize=8)
            ax.set_xlabel("weight combination (Table 3)")
            ax.set_ylabel(f"F, {what} (log; lower is better)", fontsize=9)
            ax.set_title(f"E{env}, {sec} sections: {what}", fontsize=10)
    from matplotlib.patches import Patch

    key = [Patch(facecolor=c, label=label) for label, c in (
        (f"GA ({ga_label(seeds)})", "#1f77b4"), ("A*", "#ff7f0e"), ("optimal", "#2ca02c"))]
    if any(r.get("ga_reached_share", 1.0) < 1.0 for r in rows):
        key.append(Patch(facecolor="#1f77b4", hatch="///", edgecolor="black",
                         label="GA hatched: a run did not reach the goal"))
    axes[0, 0].legend(handles=key, fontsize=8)
    axes[0, 1].legend(fontsize=8)
    fig.suptitle("Table 4: F of the paper's start -> goal task; crplan's F (its own "
                 "criteria) and the paper's F on separate axes")
    return _save(fig, out)


#: One colour per section in the path panels (muted points stay grey).
SECTION_COLOURS = ("#1f5fbf", "#d95f02", "#1b9e77", "#7570b3")


def plot_appendix_paths(rows: list[dict[str, Any]], env_kind: int, out: Path,
                        start: tuple[int, ...], goal: tuple[int, ...], sections: int = 2,
                        published: dict[tuple[int, int, int, str], list[list[int]]] | None
                        = None) -> Path:
    """Figs. A1/A2 as small multiples, seen from above (x, y): one panel per combination
    and planner -- crplan's GA (seed 0) and A*, and, given ``published``, the paper's --
    every section of the robot in its own colour, the start (circle) and goal (star) of
    each, and a cross where a path stops short of its goal; the environment's points and
    arcs muted so that the paths stand out. ``start`` and ``goal``: index coordinates
    of the task (one per section)."""
    env = build_environment(env_kind)
    sel = sorted((r for r in rows if r["environment"] == env_kind and r["sections"] == sections),
                 key=lambda r: r["combination"])
    lines = [("crplan GA (seed 0)", lambda r: r["ga_paths"][0]),
             ("crplan A*", lambda r: r["astar_paths"])]
    if published is not None:
        lines += [("paper GA", lambda r: published[(env_kind, sections, r["combination"], "ga")]),
                  ("paper A*", lambda r: published[(env_kind, sections, r["combination"],
                                                    "astar")])]
    fig, axes = plt.subplots(len(lines), len(sel), figsize=(1.45 * len(sel), 1.6 * len(lines)),
                             dpi=110, squeeze=False)
    segs = env.points[env.edges][:, :, :2]
    for i, (label, get) in enumerate(lines):
        for j, r in enumerate(sel):
            ax = axes[i, j]
            ax.add_collection(LineCollection(segs, colors="0.88", linewidths=0.4))
            ax.scatter(env.points[:, 0], env.points[:, 1], s=1.2, c="0.75", linewidths=0)
            for k, path in enumerate(get(r)):
                p = env.points[list(path)]
                colour = SECTION_COLOURS[k % len(SECTION_COLOURS)]
                ax.plot(p[:, 0], p[:, 1], lw=1.1, color=colour)
                ax.plot(*env.points[start[k], :2], "o", ms=3, color=colour)
                ax.plot(*env.points[goal[k], :2], "*", ms=5, color=colour, mec="black",
                        mew=0.3)
                if path[-1] != goal[k]:
                    ax.plot(*p[-1, :2], "x", ms=5, mew=1.2, color="black")
            ax.set_aspect("equal")
            ax.set_xticks([])
            ax.set_yticks([])
            if i == 0:
                ax.set_title(f"{r['combination']}", fontsize=8)
            if j == 0:
                ax.set_ylabel(label, fontsize=7)
    fig.suptitle(f"Fig. A{env_kind}: {sections}-section robot, Environment {env_kind}, seen "
                 f"from above; columns: Table 3 combinations", fontsize=9)
    from matplotlib.lines import Line2D

    key = [Line2D([], [], color=SECTION_COLOURS[k % len(SECTION_COLOURS)], lw=1.5,
                  label=f"section {k + 1}") for k in range(sections)]
    key += [Line2D([], [], ls="", marker="o", ms=4, color="0.3", label="start"),
            Line2D([], [], ls="", marker="*", ms=7, color="0.3", mec="black", label="goal"),
            Line2D([], [], ls="", marker="x", ms=6, mew=1.2, color="black",
                   label="stopped short of the goal")]
    fig.tight_layout(rect=(0, 0.07, 1, 1))
    fig.legend(handles=key, loc="lower center", ncol=len(key), fontsize=8, frameon=False)
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out)  # not _save: its tight_layout would lay the key over the panels
    plt.close(fig)
    return out


def plot_table4_ratio(rows: list[dict[str, Any]], out: Path, seeds: int | None = None
                      ) -> Path:
    """Table 4 as the GA / A* ratio of F per combination, crplan's (``ga_over_astar``)
    beside the paper's (``paper_ga_over_astar``); above 1: A* better."""
    fig, axes = plt.subplots(2, 2, figsize=(13, 7.5), dpi=100, sharey=True)
    for ax, (env, sec) in zip(axes.ravel(), [(1, 2), (1, 4), (2, 2), (2, 4)]):
        sel = sorted((r for r in rows if r["environment"] == env and r["sections"] == sec),
                     key=lambda r: r["combination"])
        x = np.arange(len(sel))
        ax.bar(x - 0.2, [r["ga_over_astar"] for r in sel], 0.4, color="#404040",
               label=f"crplan (paper profile, GA {ga_label(seeds)})")
        ax.bar(x + 0.2, [r["paper_ga_over_astar"] for r in sel], 0.4, color="#9e9e9e",
               label="paper")
        ax.axhline(1.0, color="black", lw=0.8)
        ax.set_xticks(x, [str(r["combination"]) for r in sel])
        ax.set_xlabel("weight combination (Table 3)")
        ax.set_ylabel("F(GA) / F(A*)")
        ax.set_title(f"Environment {env}, {sec}-section robot")
    axes[0, 0].legend(fontsize=8)
    fig.suptitle("Table 4 as GA / A* ratios (above 1: A* better), under the paper profile")
    return _save(fig, out)


#: Figs. 19-20 in the paper's colours: black A* better, blue equal, grey GA better.
TASK_COLOURS = {"astar_better": "#000000", "equal": "#1f5fbf", "ga_better": "#9e9e9e"}


def seeds_title(seeds: str) -> str:
    """``"seeds 0-4"``, or ``"seed 0"`` where the range is one seed; what follows a
    comma is kept (``"0-0, paper profile"``: ``"seed 0, paper profile"``).

    Examples
    --------
    >>> seeds_title("0-4"), seeds_title("0-0, paper profile")
    ('seeds 0-4', 'seed 0, paper profile')
    """
    span, sep, rest = seeds.partition(",")
    low, dash, high = span.partition("-")
    text = f"seed {low}" if dash and low == high else f"seeds {span}"
    return text + sep + rest


def plot_task_counts(rows: list[dict[str, Any]], env_kind: int, out: Path,
                     seeds: str = "") -> Path:
    """Figs. 19/20 in the paper's colours: per combination, tasks where A* is better /
    both are equal / GA is better (mean over seeds), each count written in its bar;
    ``seeds`` names the seed range in the title."""
    fig, axes = plt.subplots(1, 2, figsize=(13, 4.8), dpi=100, sharey=True)
    for ax, sec in zip(axes, (2, 4)):
        sel = sorted((r for r in rows if r["environment"] == env_kind and r["sections"] == sec),
                     key=lambda r: r["combination"])
        x = np.array([r["combination"] for r in sel])
        bottom = np.zeros(len(sel))
        small = 0.04 * max((r["astar_better_mean"] + r["equal_mean"] + r["ga_better_mean"]
                            for r in sel), default=0.0)  # too thin a bar for its number
        for key, label in (("astar_better", "A* better"), ("equal", "equal"),
                           ("ga_better", "GA better")):
            h = np.array([r[f"{key}_mean"] for r in sel])
            bars = ax.bar(x, h, bottom=bottom, label=label, color=TASK_COLOURS[key])
            text = "white" if key != "ga_better" else "black"
            ax.bar_label(bars, labels=[f"{v:.0f}" if v >= small else "" for v in h],
                         label_type="center", fontsize=8, color=text)
            bottom += h
        ax.set_xticks(x)
        ax.set_xlabel("weight combination (Table 3)")
        ax.set_title(f"{sec}-section robot")
    axes[0].set_ylabel("tasks" + (" (mean over seeds)" if sel and sel[0].get("seeds", 2) > 1
                                   else ""))
    axes[1].legend(fontsize=9, loc="center left", bbox_to_anchor=(1.01, 0.5))
    name = (f"Fig. {18 + env_kind}: sequential random tasks, Environment {env_kind}"
            if env_kind in (1, 2) else
            f"Figs. 19-20 re-run: sequential random tasks, workspace {env_kind}")
    fig.suptitle(name + (f" ({seeds_title(seeds)})" if seeds else ""))
    return _save(fig, out)


#: One colour per part of F in the breakdown (criteria in Table 3's order, then extras).
PART_COLOURS = ("#4c72b0", "#dd8452", "#55a868", "#c44e52", "#8c8c8c", "#000000")


def plot_breakdown(rows: list[dict[str, Any]], parts: list[str], out: Path) -> Path:
    """F by criterion: per profile (rows of panels) and robot (columns), per combination
    a pair of stacked bars (A* left, GA right, the GA's the mean over seeds), each part's
    share of F, so that robots of very different F read alike."""
    profiles = sorted({r["profile"] for r in rows}, key=lambda p: p != "default")
    robots = sorted({(r["environment"], r["sections"]) for r in rows}, key=str)
    fig, axes = plt.subplots(len(profiles), len(robots), figsize=(4.2 * len(robots),
                                                                 3.6 * len(profiles)),
                             dpi=100, sharey=True, squeeze=False)
    for i, prof in enumerate(profiles):
        for j, (env, sec) in enumerate(robots):
            ax = axes[i, j]
            for off, planner in ((-0.2, "astar"), (0.2, "ga")):
                sel = sorted((r for r in rows if (r["profile"], r["environment"],
                                                  r["sections"], r["planner"])
                              == (prof, env, sec, planner)), key=lambda r: r["combination"])
                x = np.array([r["combination"] for r in sel]) + off
                bottom = np.zeros(len(sel))
                for k, part in enumerate(parts):
                    h = np.array([r[part] / r["F"] if r["F"] > 0 else 0.0 for r in sel])
                    ax.bar(x, h, 0.38, bottom=bottom, color=PART_COLOURS[k % 6],
                           label=part if (i, j, planner) == (0, 0, "astar") else None)
                    bottom += h
            ax.set_xticks(range(1, 16))
            ax.tick_params(axis="x", labelsize=7)
            ax.set_title(f"{prof}: E{env} S{sec} (A* left, GA right)", fontsize=9)
            if j == 0:
                ax.set_ylabel("share of F")
            if i == len(profiles) - 1:
                ax.set_xlabel("weight combination (Table 3)")
    fig.suptitle("F by criterion: each part's weighted contribution, Table 4's rows")
    fig.tight_layout(rect=(0, 0.05, 1, 1))
    fig.legend(loc="lower center", ncol=len(parts), fontsize=8)
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out)  # not _save: its tight_layout would lay the legend over the labels
    plt.close(fig)
    return out


def plot_table5(summary: list[dict[str, Any]], out: Path) -> Path:
    fig, ax = plt.subplots(figsize=(11, 4.8), dpi=100)
    labels = [f"E{r['environment']} S{r['sections']} {r['planner']}" for r in summary]
    x = np.arange(len(summary))
    ax.bar(x - 0.2, [r["seconds"] for r in summary], 0.4, label="crplan (this machine)")
    ax.bar(x + 0.2, [r["paper_seconds"] or np.nan for r in summary], 0.4,
           label="paper (Intel i5-10310U)")
    ax.set_yscale("log")
    ax.set_xticks(x, labels, rotation=30, ha="right")
    ax.set_xlabel("environment, sections and planner")
    ax.set_ylabel("mean time per plan (s, log)")
    ax.set_title("Table 5: planning time, mean over combinations")
    ax.legend()
    return _save(fig, out)


def plot_resolution(rows: list[dict[str, Any]], out: Path) -> Path:
    envs = list(dict.fromkeys(r["environment"] for r in rows)) or [1, 2]
    fig, axes = plt.subplots(1, len(envs), figsize=(6 * len(envs), 4.8), dpi=100,
                             squeeze=False)
    for ax, env in zip(axes[0], envs):
        for name, colour in (("ga", "#1f77b4"), ("astar", "#ff7f0e"), ("optimal", "#2ca02c")):
            sel = sorted((r for r in rows if r["environment"] == env and r["planner"] == name),
                         key=lambda r: r["points_per_arc"])
            if sel:
                ax.loglog([r["points"] for r in sel], [r["seconds"] for r in sel], "o-",
                          label=name, color=colour)
        ax.set_xlabel("points in the section's environment (log)")
        ax.set_ylabel("median seconds per section plan (log)")
        ax.set_title(f"Environment {env}" if env in (1, 2) else f"workspace {env}")
        ax.legend()
    fig.suptitle("Planning time against environment size (claim 3)")
    return _save(fig, out)


def plot_wear_over_time(results: list[dict[str, Any]], limit: int | None, out: Path) -> Path:
    fig, ax = plt.subplots(figsize=(9, 5), dpi=100)
    for r in results:
        h = r.get("history", [])
        ax.plot([x["task"] for x in h], [x["max_segment_wear"] for x in h], label=r["setting"])
    if limit:
        ax.axhline(limit, color="k", ls="--", lw=1, label=f"segment limit {limit}")
    ax.set_xlabel("task")
    ax.set_ylabel("traversals of the most-worn segment")
    ax.set_title("Wear over time (same goal sequence for every setting)")
    ax.legend(fontsize=8)
    return _save(fig, out)


def plot_wear_maps(results: list[dict[str, Any]], env_kind: int, out: Path) -> Path:
    """Every section's segments coloured by traversals, one panel per setting and section
    (a setting's sections side by side), on one colour scale."""
    env = build_environment(env_kind)
    sections = len(results[0]["traversals"]) if results else 1
    n = len(results) * sections
    cols = sections * max(1, 4 // sections)
    rows = (n + cols - 1) // cols
    fig = plt.figure(figsize=(4.6 * cols, 4.4 * rows), dpi=90)
    vmax = max(max(max(t) for t in r["traversals"]) for r in results)
    from mpl_toolkits.mplot3d.art3d import Line3DCollection

    k = 0
    for r in results:
        for sec, traversals in enumerate(r["traversals"]):
            k += 1
            ax = fig.add_subplot(rows, cols, k, projection="3d")
            lc = Line3DCollection(env.points[env.edges], cmap="inferno_r", linewidths=2.2)
            lc.set_array(np.asarray(traversals, dtype=float))
            lc.set_clim(0, vmax)
            ax.add_collection3d(lc)
            ax.scatter(*env.points.T, s=3, c="0.5")
            rr = env.section.radius
            ax.set_xlim(-rr, rr)
            ax.set_ylim(-rr, rr)
            ax.set_zlim(0, rr)
            ax.set_aspect("equal")
            ax.set_title(f"{r['setting']}\nsection {sec + 1}: max {max(traversals)}",
                         fontsize=9)
            ax.set_xlabel("x (mm)", fontsize=7)
            ax.set_ylabel("y (mm)", fontsize=7)
            ax.set_zlabel("z (mm)", fontsize=7)
            ax.view_init(elev=40, azim=-60)
    fig.colorbar(lc, ax=fig.axes, shrink=0.6, label="segment traversals")
    fig.suptitle(f"Wear maps, Environment {env_kind}, every section")
    p = Path(out)
    p.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(p)
    plt.close(fig)
    return p


def plot_motor_usage(results: list[dict[str, Any]], out: Path) -> Path:
    fig, ax = plt.subplots(figsize=(10, 4.8), dpi=100)
    labels = [r["setting"] for r in results]
    steps = np.array([np.ravel(r["motor_steps"]) for r in results], dtype=float)
    x = np.arange(len(results))
    width = 0.8 / steps.shape[1]
    for m in range(steps.shape[1]):
        ax.bar(x + (m - steps.shape[1] / 2 + 0.5) * width, steps[:, m], width,
               label=f"section {m // 2 + 1} motor {m % 2 + 1}")
    ax.set_xticks(x, labels, rotation=25, ha="right", fontsize=8)
    ax.set_xlabel("setting")
    ax.set_ylabel("motor steps over the lifetime")
    ax.set_title("Motor usage")
    ax.legend(fontsize=8)
    return _save(fig, out)
