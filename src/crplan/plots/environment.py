"""3D figures of environments and paths, like the paper's Figs. 7-9 and 18."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import matplotlib.pyplot as plt
import numpy as np
from mpl_toolkits.mplot3d.art3d import Line3DCollection

from crplan.geometry.environments import Environment
from crplan.geometry.global_environment import GlobalEnvironment

#: Point-class colours by class value (a workspace's ``class_names`` order).
CLASS_COLOURS = ("#d62728", "#1f77b4", "#2ca02c", "#9467bd", "#8c564b", "#e377c2")
PATH_COLOURS = ["#ff7f0e", "#9467bd", "#17becf", "#8c564b", "#e377c2", "#7f7f7f"]
MAX_DRAWN_POINTS = 20_000


def _axes(title: str) -> tuple[plt.Figure, Any]:
    fig = plt.figure(figsize=(8, 7), dpi=110)
    ax = fig.add_subplot(111, projection="3d")
    ax.set_title(title)
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("y (mm)")
    ax.set_zlabel("z (mm)")
    return fig, ax


def draw_environment(
    ax: Any, env: Environment, offset: np.ndarray | None = None, label_points: bool = True,
    edge_colour: str = "0.7", edge_values: np.ndarray | None = None, legend: bool = True,
) -> None:
    """Points coloured by class and the arcs between them (optionally coloured by value);
    ``legend=False`` leaves the classes out of the legend (a second copy of the same
    environment in one axes: each class once)."""
    off = np.zeros(3) if offset is None else offset
    pts = env.points + off
    segs = pts[env.edges]
    if edge_values is not None:
        lc = Line3DCollection(segs, cmap="inferno_r", linewidths=1.6)
        lc.set_array(np.asarray(edge_values, dtype=float))
        ax.add_collection3d(lc)
        plt.colorbar(lc, ax=ax, shrink=0.6, pad=0.08, label="segment traversals")
    else:
        ax.add_collection3d(Line3DCollection(segs, colors=edge_colour, linewidths=0.6))
    step = max(1, env.n_points // MAX_DRAWN_POINTS)
    for cls, label in enumerate(env.class_labels):
        sel = np.flatnonzero(env.point_class[::step] == cls) * step
        if sel.size:
            ax.scatter(*pts[sel].T, s=10 if env.n_points < 2000 else 1,
                       c=CLASS_COLOURS[cls % len(CLASS_COLOURS)],
                       label=(f"{label} ({sel.size if step == 1 else '~'})" if legend
                              else None),
                       depthshade=False)
    if label_points and env.n_points <= 200:
        for i, p in enumerate(pts):
            ax.text(*p, str(i), fontsize=5, color="0.25")
    r = env.section.radius
    ax.set_xlim(off[0] - r, off[0] + r)
    ax.set_ylim(off[1] - r, off[1] + r)
    ax.set_zlim(off[2], off[2] + r)
    ax.set_aspect("equal")  # mm alike on every axis: a sphere drawn round


def plot_environment(env: Environment, out: str | Path) -> Path:
    """Fig. 7/8-like figure of a local environment."""
    info = env.info()
    fig, ax = _axes(
        f"Environment {env.kind} ({env.name}): {info['points']} points, {info['edges']} edges, "
        f"steps per move {env.section.steps_per_move}")
    draw_environment(ax, env)
    ax.scatter(*env.points[env.straight_up], s=60, marker="*", c="k",
               label=f"straight up ({env.straight_up})")
    ax.legend(loc="upper left", fontsize=8)
    ax.view_init(elev=25, azim=-60)
    return _save(fig, out)


def plot_global_environment(genv: GlobalEnvironment, lower_index: int, out: str | Path) -> Path:
    """Fig. 9-like figure: a 2-section global environment around a lower-section position."""
    lower, upper = genv.sections[0], genv.sections[1]
    fig, ax = _axes(f"2-section global environment, lower section at index {lower_index}")
    draw_environment(ax, lower, label_points=False, edge_colour="0.85")
    base = genv.section_points(np.array([lower_index, upper.straight_up]))[1]
    if genv.composition == "translate":
        draw_environment(ax, upper, offset=base, label_points=False, legend=False)
    else:
        tips = genv.tips(np.stack([np.full(upper.n_points, lower_index),
                                   np.arange(upper.n_points)], axis=1))
        colours = [CLASS_COLOURS[c % len(CLASS_COLOURS)] for c in upper.point_class]
        ax.scatter(*tips.T, s=6, c=colours)
    ax.plot(*np.stack([np.zeros(3), base]).T, color="k", lw=3, label="lower section rod")
    r = lower.section.radius
    ax.set_xlim(-2 * r, 2 * r)
    ax.set_ylim(-2 * r, 2 * r)
    ax.set_zlim(0, 2 * r)
    ax.set_aspect("equal")
    ax.legend(loc="upper left", fontsize=8)
    ax.view_init(elev=25, azim=-60)
    return _save(fig, out)


def plot_paths(
    genv: GlobalEnvironment, paths: Sequence[tuple[str, Sequence[Sequence[int]]]],
    out: str | Path, title: str = "Planned paths", goals: Sequence[int] | None = None,
    goal_point: Sequence[float] | None = None,
) -> Path:
    """Fig. 18-like figure: each section's environment with the planned path(s), each
    path's start (circle) and end (cross), and each section's goal (a star: every
    section's own), a legend in every panel. With ``goal_point`` (a plan to a point in
    mm) and ``goals``, a last panel draws the robot at the sections' goals, the goal
    point and the tip error between them (:func:`draw_tip_error`)."""
    n = genv.n_sections
    panels = n + (goal_point is not None and goals is not None)
    fig = plt.figure(figsize=(5.5 * panels, 5.5), dpi=110)
    for k, env in enumerate(genv.sections):
        ax = fig.add_subplot(1, panels, k + 1, projection="3d")
        ax.set_title(f"section {k + 1}")
        ax.set_xlabel("x (mm)")
        ax.set_ylabel("y (mm)")
        ax.set_zlabel("z (mm)")
        draw_environment(ax, env, label_points=env.n_points <= 70)
        for c, (label, sec_paths) in enumerate(paths):
            p = env.points[np.asarray(sec_paths[k], dtype=np.int64)]
            colour = PATH_COLOURS[c % len(PATH_COLOURS)]
            path = [int(x) for x in sec_paths[k]]
            ax.plot(*p.T, color=colour, lw=2.5, label=label)
            ax.scatter(*p[0], s=60, c=colour, marker="o", edgecolors="k", depthshade=False,
                       label=f"{label} start {path[0]}")
            ax.scatter(*p[-1], s=90, c=colour, marker="X", edgecolors="k", depthshade=False,
                       label=f"{label} end {path[-1]}")
        if goals is not None:
            ax.scatter(*env.points[goals[k]], s=160, c="gold", marker="*", edgecolors="k",
                       label=f"section {k + 1} goal {goals[k]}", depthshade=False)
        ax.view_init(elev=30, azim=-60)
        ax.legend(loc="upper left", fontsize=8)
    if panels > n and goals is not None and goal_point is not None:
        draw_tip_error(fig.add_subplot(1, panels, panels, projection="3d"), genv, goals,
                       goal_point)
    fig.suptitle(title)
    return _save(fig, out)


def draw_tip_error(ax: Any, genv: GlobalEnvironment, goals: Sequence[int],
                   goal_point: Sequence[float]) -> float:
    """The robot at the sections' goals (its sections' bases and tips joined), the goal
    point, and the tip error between the tip and the goal point, in mm (returned)."""
    points = genv.section_points(np.array([list(goals)]))[0]
    tip, target = points[-1], np.asarray(goal_point, dtype=float)
    error = float(np.linalg.norm(tip - target))
    ax.plot(*points.T, "-o", color="0.2", lw=3, ms=4, label=f"robot at the goals {list(goals)}")
    ax.scatter(*target, s=160, c="red", marker="*", edgecolors="k", depthshade=False,
               label=f"goal point ({', '.join(f'{v:g}' for v in target)}) mm")
    ax.plot(*np.stack([tip, target]).T, "--", color="red", lw=1.5,
            label=f"tip error {error:.1f} mm")
    reach = float(sum(env.section.radius for env in genv.sections))
    ax.set_xlim(-reach, reach)
    ax.set_ylim(-reach, reach)
    ax.set_zlim(0, reach)
    ax.set_aspect("equal")
    ax.set_title("the robot's tip and the goal point")
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("y (mm)")
    ax.set_zlabel("z (mm)")
    ax.view_init(elev=20, azim=-60)
    ax.legend(loc="upper left", fontsize=8)
    return error


def _save(fig: plt.Figure, out: str | Path) -> Path:
    p = Path(out)
    p.parent.mkdir(parents=True, exist_ok=True)
    fig.tight_layout()
    fig.savefig(p)
    plt.close(fig)
    return p
