"""Mechanics models against each other (``crplan model compare --figure``): one figure.

Left, in 3-D, every grid point's tip under the first model and under the second, joined
by a line coloured by their distance (mm); right, a histogram of the distances with the
mean and the maximum marked.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.colors import Normalize
from mpl_toolkits.mplot3d.art3d import Line3DCollection

from crplan.plots.environment import _save


def plot_mechanics_comparison(result: dict[str, Any], out: str | Path) -> Path:
    """Write the figure of a :func:`crplan.mechanics.compare.compare_models` result."""
    first, second = result["models"][0], result["models"][1]
    a = np.asarray(result["tips_mm"][first])
    b = np.asarray(result["tips_mm"][second])
    d = np.asarray(result["comparisons"][second]["distances_mm"])
    fig = plt.figure(figsize=(13, 6), dpi=110)
    ax = fig.add_subplot(1, 2, 1, projection="3d")
    hist = fig.add_subplot(1, 2, 2)
    norm = Normalize(vmin=0.0, vmax=float(max(d.max(), 1e-9)))
    lines = Line3DCollection(np.stack([a, b], axis=1), cmap="viridis", norm=norm,
                             linewidths=1.2)
    lines.set_array(d)
    ax.add_collection3d(lines)
    ax.scatter(*a.T, s=8, c="#d62728", depthshade=False, label=f"{first} tip")
    ax.scatter(*b.T, s=8, c="#1f77b4", marker="^", depthshade=False, label=f"{second} tip")
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("y (mm)")
    ax.set_zlabel("z (mm)")
    ax.legend(loc="upper left", fontsize=8)
    fig.colorbar(lines, ax=ax, shrink=0.6, pad=0.12, label="tip distance (mm)")
    hist.hist(d, bins=30, color="0.6", edgecolor="0.3")
    hist.axvline(result["mean_mm"], color="#1f77b4", label=f"mean {result['mean_mm']:.1f} mm")
    hist.axvline(result["max_mm"], color="#d62728", label=f"max {result['max_mm']:.1f} mm "
                 f"at motors {result['where']['motor_steps']}")
    hist.set_xlabel("tip distance (mm)")
    hist.set_ylabel("motor-position pairs")
    hist.legend(fontsize=8)
    loads = ("gravity" if result["gravity"] else "no gravity") + (
        f", payload {result['payload_g']:g} g" if result["payload_g"] else "")
    fig.suptitle(f"Robot {result['robot']}: {first} against {second}, section "
                 f"{result['section']}'s {result['pairs']} motor-position pairs "
                 f"(steps per move {result['steps_per_move']}; {loads})")
    return _save(fig, out)


def plot_model_error(result: dict[str, Any], out: str | Path) -> Path:
    """The prototype's model-error table as a figure
    (:func:`crplan.mechanics.model_error.prototype_model_error`): per model variant,
    section 1's tip distance from the rigid rod's and from the arc's, mean and maximum
    (mm), each bar labelled with its value."""
    rows = result["rows"]
    labels = [r["model"] for r in rows]
    x = np.arange(len(rows))
    fig, axes = plt.subplots(1, 2, figsize=(13, 5.2), dpi=110)
    for ax, key, title in ((axes[0], "to_rigid", "from the rigid rod's tip (the paper's model)"),
                           (axes[1], "to_arc", "from the constant-curvature arc's tip")):
        top = 0.0
        for shift, stat, colour in ((-0.2, "mean", "#1f77b4"), (0.2, "max", "#d62728")):
            values = [float(r[f"{key}_{stat}_mm"]) for r in rows]
            top = max(top, *values)
            bars = ax.bar(x + shift, values, 0.4, color=colour, label=stat)
            ax.bar_label(bars, labels=[f"{v:.1f}" if v >= 10 else f"{v:.2f}" for v in values],
                         fontsize=8, padding=2)
        ax.set_ylim(0, 1.25 * top if top > 0 else 1.0)  # room for the key above the bars
        ax.set_xticks(x, labels, rotation=20, ha="right", fontsize=9)
        ax.set_ylabel("section 1's tip distance (mm)")
        ax.set_title(title, fontsize=10)
        ax.legend(fontsize=9, loc="upper center", ncols=2)
    not_converged = sum(int(r["not_converged"]) for r in rows)
    fig.suptitle(f"Robot {result['robot']}: the tip under each model over "
                 f"{result['rigid_pairs']} motor-position pairs (steps per move "
                 f"{result['steps_per_move']}; {not_converged} solves did not converge)")
    fig.tight_layout()
    return _save(fig, out)
