"""A whole-body plan among obstacles as a still figure (for ``crplan plan --scene F --plot``):
the obstacles, the body's backbone at the start and at the end of the plan (each section
its colour), the end tip's path, in equal aspect (mm alike on every axis). The animated
view is ``crplan view --scene`` (:mod:`crplan.web.scene_view`)."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import matplotlib.pyplot as plt
import numpy as np

from crplan.geometry.body import Body
from crplan.plots.environment import _save

#: Section colours along the body (section 1 first), as in the web view.
SECTION_COLOURS = ("#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b")
OBSTACLE_COLOUR = "0.55"


def _draw_obstacles(ax: Any, body: Body) -> int:
    """The scene's spheres, boxes and cylinders as surfaces; returns how many."""
    u, v = np.meshgrid(np.linspace(0, 2 * np.pi, 25), np.linspace(0, np.pi, 13))
    scene = body.scene
    for x, y, z, r in scene.spheres.tolist():
        ax.plot_surface(x + r * np.cos(u) * np.sin(v), y + r * np.sin(u) * np.sin(v),
                        z + r * np.cos(v), color=OBSTACLE_COLOUR, alpha=0.45, linewidth=0)
    for lo_x, lo_y, lo_z, hi_x, hi_y, hi_z in scene.boxes.tolist():
        ax.bar3d(lo_x, lo_y, lo_z, hi_x - lo_x, hi_y - lo_y, hi_z - lo_z,
                 color=OBSTACLE_COLOUR, alpha=0.35, shade=True)
    for bx, by, bz, ax_x, ax_y, ax_z, r, length in scene.cylinders.tolist():
        axis = np.array([ax_x, ax_y, ax_z]) / max(np.linalg.norm([ax_x, ax_y, ax_z]), 1e-12)
        ref = np.array([0.0, 0, 1]) if abs(axis[2]) < 0.9 else np.array([1.0, 0, 0])
        e1 = np.cross(axis, ref)
        e1 /= np.linalg.norm(e1)
        e2 = np.cross(axis, e1)
        a, t = np.meshgrid(np.linspace(0, 2 * np.pi, 25), np.linspace(0, length, 2))
        pts = (np.array([bx, by, bz])[:, None, None] + axis[:, None, None] * t
               + r * (e1[:, None, None] * np.cos(a) + e2[:, None, None] * np.sin(a)))
        ax.plot_surface(*pts, color=OBSTACLE_COLOUR, alpha=0.45, linewidth=0)
    return len(scene.spheres) + len(scene.boxes) + len(scene.cylinders)


def _draw_body(ax: Any, body: Body, state: Sequence[int], when: str, style: str) -> None:
    """The backbone at ``state``, one line per section, from its base to its tip."""
    pts = body.backbone_of_indices(list(state))
    n = body.n_samples
    for k in range(body.n_sections):
        line = np.concatenate([pts[k * n: k * n + 1], pts[1 + k * n: 1 + (k + 1) * n]])
        ax.plot(*line.T, style, color=SECTION_COLOURS[k % len(SECTION_COLOURS)], lw=3,
                alpha=1.0 if when == "end" else 0.5, label=f"section {k + 1} at the {when}")


def plot_whole_body(body: Body, states: Sequence[Sequence[int]], out: str | Path,
                    title: str = "whole-body plan") -> Path:
    """Write the figure of a whole-body plan (its ``states``, stop indices per section)
    among ``body``'s obstacles to ``out``."""
    fig = plt.figure(figsize=(8, 7.5), dpi=110)
    ax = fig.add_subplot(111, projection="3d")
    count = _draw_obstacles(ax, body)
    _draw_body(ax, body, states[0], "start", "--")
    _draw_body(ax, body, states[-1], "end", "-")
    tips = np.array([body.backbone_of_indices(list(st))[-1] for st in states])
    ax.plot(*tips.T, ":", color="black", lw=1.5, label="end tip's path")
    ax.scatter(*tips[0], s=50, c="white", edgecolors="black", depthshade=False,
               label="tip at the start")
    ax.scatter(*tips[-1], s=70, c="black", marker="X", depthshade=False,
               label="tip at the end")
    reach = body.n_sections * body.length
    ax.set_xlim(-reach, reach)
    ax.set_ylim(-reach, reach)
    ax.set_zlim(-0.2 * reach, 1.1 * reach)
    ax.set_aspect("equal")
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("y (mm)")
    ax.set_zlabel("z (mm)")
    ax.view_init(elev=20, azim=-60)
    ax.set_title(f"{title}\n{len(states) - 1} moves among {count} obstacle(s); body radius "
                 f"{body.scene.body_radius:g} mm (lines: backbones)", fontsize=10)
    ax.legend(loc="upper left", fontsize=8)
    return _save(fig, out)
