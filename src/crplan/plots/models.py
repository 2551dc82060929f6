"""The rigid-rod model against the constant-curvature model (issue 17): one figure.

For every motor-position pair of a rigid-rod workspace (:meth:`Environment.motor_pairs`),
the rigid-rod tip and the constant-curvature tip at the same motor positions (SPEC §10),
joined by a line coloured by their distance in mm, in 3-D; beside it a histogram of the
distances with the mean and the maximum marked. The largest differences are labelled with
their motor positions.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.colors import Normalize
from mpl_toolkits.mplot3d.art3d import Line3DCollection

from crplan.geometry.constant_curvature import compare_models, largest_distinct, tips
from crplan.geometry.workspace import Environment
from crplan.plots.environment import _save

#: How many of the largest differences the figure labels with their motor positions.
LABELLED = 5


def model_distances(env: Environment) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """``(steps (P, 2), rigid tips (P, 3), constant-curvature tips (P, 3), distances (P,))``
    for every motor-position pair of ``env``, tips in mm in the section's base frame.

    Examples
    --------
    >>> from crplan.geometry.diamond import DiamondEnvironment
    >>> from crplan.geometry.section import SectionParameters
    >>> steps, rod, arc, d = model_distances(DiamondEnvironment.build(SectionParameters()))
    >>> steps.shape, round(float(d.max()), 1)
    ((61, 2), 131.5)
    """
    steps, rod = env.motor_pairs()
    arc = tips(steps, env.section)
    return steps, rod, arc, np.linalg.norm(rod - arc, axis=1)


def plot_model_comparison(env: Environment, out: str | Path) -> Path:
    """Write the figure of :func:`model_distances` for ``env`` to ``out`` (png, svg, pdf).

    The summary (mean, max, the largest pairs) comes from
    :func:`~crplan.geometry.constant_curvature.compare_models`, the numbers
    ``crplan env compare-models`` prints.
    """
    steps, rod, arc, d = model_distances(env)
    summary = compare_models(env)
    fig = plt.figure(figsize=(13, 6), dpi=110)
    ax = fig.add_subplot(1, 2, 1, projection="3d")
    hist = fig.add_subplot(1, 2, 2)
    norm = Normalize(vmin=0.0, vmax=float(max(d.max(), 1e-9)))
    listed = _draw_pairs(ax, steps, rod, arc, d, norm)
    _draw_histogram(hist, d, summary)
    hist.text(0.02, 0.80, "largest differences:\n" + "\n".join(listed),
              transform=hist.transAxes, fontsize=8, verticalalignment="top",
              bbox={"facecolor": "white", "alpha": 0.9, "edgecolor": "0.7"})
    fig.suptitle(f"Environment {env.kind} ({env.name}): rigid-rod tip against "
                 f"constant-curvature tip, {summary['pairs']} motor-position pairs, "
                 f"steps per move {env.section.steps_per_move}")
    return _save(fig, out)


def _draw_pairs(ax: Any, steps: np.ndarray, rod: np.ndarray, arc: np.ndarray,
                d: np.ndarray, norm: Normalize) -> list[str]:
    """The pairs in 3-D; returns the numbered largest differences' descriptions."""
    lines = Line3DCollection(np.stack([rod, arc], axis=1), cmap="viridis", norm=norm,
                             linewidths=1.2)
    lines.set_array(d)
    ax.add_collection3d(lines)
    ax.scatter(*rod.T, s=8, c="#d62728", depthshade=False, label="rigid-rod tip")
    ax.scatter(*arc.T, s=8, c="#1f77b4", marker="^", depthshade=False,
               label="constant-curvature tip")
    # numbered marks on the rod tips, the motor positions in a box (long labels in 3-D
    # overlap where the largest pairs lie close together)
    listed = []
    for rank, k in enumerate(largest_distinct(steps, d, LABELLED), start=1):
        ax.text(*rod[k], str(rank), fontsize=9, fontweight="bold", color="black", zorder=10,
                bbox={"facecolor": "#ffff99", "alpha": 0.9, "pad": 1, "edgecolor": "none"})
        listed.append(f"{rank}: motors ({steps[k, 0]}, {steps[k, 1]}) steps, {d[k]:.1f} mm")
    both = np.concatenate([rod, arc])
    low, high = both.min(axis=0), both.max(axis=0)
    pad = 0.05 * float(max(np.max(high - low), 1.0))
    ax.set_xlim(low[0] - pad, high[0] + pad)
    ax.set_ylim(low[1] - pad, high[1] + pad)
    ax.set_zlim(min(0.0, low[2]), high[2] + pad)
    ax.set_aspect("equal")
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("y (mm)")
    ax.set_zlabel("z (mm)")
    ax.legend(loc="upper left", fontsize=8)
    ax.view_init(elev=25, azim=-60)
    plt.colorbar(lines, ax=ax, shrink=0.6, pad=0.1, label="tip distance (mm)")
    ax.set_title(f"tips joined per pair; numbered: the {LABELLED} largest differences",
                 fontsize=9)
    return listed


def _draw_histogram(ax: Any, d: np.ndarray, summary: dict[str, Any]) -> None:
    ax.hist(d, bins=min(40, max(5, d.size // 5)), color="#7f7f7f", edgecolor="white")
    ax.axvline(summary["mean_mm"], color="#1f77b4", linestyle="--",
               label=f"mean {summary['mean_mm']:.1f} mm")
    ax.axvline(summary["max_mm"], color="#d62728", linestyle="-",
               label=f"max {summary['max_mm']:.1f} mm")
    ax.set_xlabel("rigid-rod tip to constant-curvature tip (mm)")
    ax.set_ylabel("motor-position pairs")
    ax.legend(fontsize=8)
