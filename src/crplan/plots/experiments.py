"""Figures of the paper's experiments: Table 4 bars, Figs. A1-A2 paths, Figs. 19-20
stacked bars, Table 5 timings, and the resolution scaling."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import matplotlib.pyplot as plt
import numpy as np

from crplan.geometry.environments import build_environment
from crplan.plots.environment import _save, draw_environment


def plot_table4(rows: list[dict[str, Any]], out: Path) -> Path:
    fig, axes = plt.subplots(2, 2, figsize=(14, 8.5), dpi=100)
    for ax, (env, sec) in zip(axes.ravel(), [(1, 2), (1, 4), (2, 2), (2, 4)]):
        sel = sorted((r for r in rows if r["environment"] == env and r["sections"] == sec),
                     key=lambda r: r["combination"])
        x = np.arange(len(sel))
        series = [("GA (ours, mean of seeds)", "ga_mean", "#1f77b4"),
                  ("A* (ours)", "astar", "#ff7f0e"), ("optimal", "optimal", "#2ca02c"),
                  ("GA (paper)", "paper_ga", "#aec7e8"), ("A* (paper)", "paper_astar", "#ffbb78")]
        wdt = 0.16
        for k, (label, key, colour) in enumerate(series):
            ax.bar(x + (k - 2) * wdt, [r[key] for r in sel], wdt, label=label, color=colour)
        ax.set_yscale("log")
        ax.set_xticks(x, [str(r["combination"]) for r in sel])
        ax.set_xlabel("weight combination (Table 3)")
        ax.set_ylabel("fitness F (log scale, lower is better)")
        ax.set_title(f"Environment {env}, {sec}-section robot")
    axes[0, 0].legend(fontsize=8, ncol=2)
    fig.suptitle("Table 4: F of the paper's start -> goal task, ours beside the paper's")
    return _save(fig, out)


def plot_appendix_paths(rows: list[dict[str, Any]], env_kind: int, out: Path) -> Path:
    """Figs. A1/A2: section 1 of the 2-section robot, paths of all 15 combinations."""
    env = build_environment(env_kind)
    sel = sorted((r for r in rows if r["environment"] == env_kind and r["sections"] == 2),
                 key=lambda r: r["combination"])
    fig = plt.figure(figsize=(13, 6), dpi=100)
    cmap = plt.get_cmap("tab20")
    for k, (label, key) in enumerate([("GA (seed 0)", "ga_paths"), ("A*", "astar_paths")]):
        ax = fig.add_subplot(1, 2, k + 1, projection="3d")
        draw_environment(ax, env, label_points=False, edge_colour="0.85")
        seen: dict[tuple[int, ...], int] = {}
        for r in sel:
            path = r[key][0][0] if key == "ga_paths" else r[key][0]
            seen.setdefault(tuple(path), r["combination"])
        for i, (path, first) in enumerate(seen.items()):
            p = env.points[list(path)]
            jitter = (i - len(seen) / 2) * 0.8
            ax.plot(p[:, 0] + jitter, p[:, 1] + jitter, p[:, 2], lw=2.2, color=cmap(i % 20),
                    label=f"path first seen at combination {first}")
        ax.set_title(f"{label}: {len(seen)} distinct section-1 paths over 15 combinations")
        ax.set_xlabel("x (mm)")
        ax.set_ylabel("y (mm)")
        ax.set_zlabel("z (mm)")
        ax.legend(fontsize=6, loc="upper left")
        ax.view_init(elev=35, azim=-60)
    fig.suptitle(f"Fig. A{env_kind}: paths of the 2-section robot, Environment {env_kind}, "
                 f"start 50 -> goal 3")
    return _save(fig, out)


def plot_task_counts(rows: list[dict[str, Any]], env_kind: int, out: Path) -> Path:
    """Figs. 19/20: per combination, tasks where A* is better / equal / GA is better."""
    fig, axes = plt.subplots(1, 2, figsize=(13, 4.8), dpi=100, sharey=True)
    for ax, sec in zip(axes, (2, 4)):
        sel = sorted((r for r in rows if r["environment"] == env_kind and r["sections"] == sec),
                     key=lambda r: r["combination"])
        x = np.array([r["combination"] for r in sel])
        a = np.array([r["astar_better_mean"] for r in sel])
        e = np.array([r["equal_mean"] for r in sel])
        g = np.array([r["ga_better_mean"] for r in sel])
        ax.bar(x, a, label="A* better", color="#ff7f0e")
        ax.bar(x, e, bottom=a, label="equal", color="#c7c7c7")
        ax.bar(x, g, bottom=a + e, label="GA better", color="#1f77b4")
        ax.set_xticks(x)
        ax.set_xlabel("weight combination (Table 3)")
        ax.set_title(f"{sec}-section robot")
    axes[0].set_ylabel("tasks (mean over seeds)")
    axes[1].legend(fontsize=9, loc="center left", bbox_to_anchor=(1.01, 0.5))
    fig.suptitle(f"Fig. {18 + env_kind}: sequential random tasks, Environment {env_kind}")
    return _save(fig, out)


def plot_table5(summary: list[dict[str, Any]], out: Path) -> Path:
    fig, ax = plt.subplots(figsize=(11, 4.8), dpi=100)
    labels = [f"E{r['environment']} S{r['sections']} {r['planner']}" for r in summary]
    x = np.arange(len(summary))
    ax.bar(x - 0.2, [r["seconds"] for r in summary], 0.4, label="crplan (this machine)")
    ax.bar(x + 0.2, [r["paper_seconds"] or np.nan for r in summary], 0.4,
           label="paper (Intel i5-10310U)")
    ax.set_yscale("log")
    ax.set_xticks(x, labels, rotation=30, ha="right")
    ax.set_ylabel("mean seconds per plan (log)")
    ax.set_title("Table 5: planning time, mean over combinations")
    ax.legend()
    return _save(fig, out)


def plot_resolution(rows: list[dict[str, Any]], out: Path) -> Path:
    fig, axes = plt.subplots(1, 2, figsize=(12, 4.8), dpi=100)
    for ax, env in zip(axes, (1, 2)):
        for name, colour in (("ga", "#1f77b4"), ("astar", "#ff7f0e"), ("optimal", "#2ca02c")):
            sel = sorted((r for r in rows if r["environment"] == env and r["planner"] == name),
                         key=lambda r: r["points_per_arc"])
            if sel:
                ax.loglog([r["points"] for r in sel], [r["seconds"] for r in sel], "o-",
                          label=name, color=colour)
        ax.set_xlabel("points in the section's environment (log)")
        ax.set_ylabel("median seconds per section plan (log)")
        ax.set_title(f"Environment {env}")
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
    """Section 1's segments coloured by traversals, one panel per setting."""
    env = build_environment(env_kind)
    n = len(results)
    cols = min(4, n)
    rows = (n + cols - 1) // cols
    fig = plt.figure(figsize=(4.6 * cols, 4.4 * rows), dpi=90)
    vmax = max(max(r["traversals"][0]) for r in results)
    from mpl_toolkits.mplot3d.art3d import Line3DCollection

    for k, r in enumerate(results):
        ax = fig.add_subplot(rows, cols, k + 1, projection="3d")
        lc = Line3DCollection(env.points[env.edges], cmap="inferno_r", linewidths=2.2)
        lc.set_array(np.asarray(r["traversals"][0], dtype=float))
        lc.set_clim(0, vmax)
        ax.add_collection3d(lc)
        ax.scatter(*env.points.T, s=3, c="0.5")
        rr = env.section.radius
        ax.set_xlim(-rr, rr)
        ax.set_ylim(-rr, rr)
        ax.set_zlim(0, rr)
        ax.set_title(f"{r['setting']}\nmax {max(r['traversals'][0])}", fontsize=9)
        ax.set_xlabel("x (mm)", fontsize=7)
        ax.set_ylabel("y (mm)", fontsize=7)
        ax.view_init(elev=40, azim=-60)
    fig.colorbar(lc, ax=fig.axes, shrink=0.6, label="segment traversals (section 1)")
    fig.suptitle(f"Wear maps, Environment {env_kind}, section 1")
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
    ax.set_ylabel("lifetime motor steps")
    ax.set_title("Motor usage")
    ax.legend(fontsize=8)
    return _save(fig, out)
