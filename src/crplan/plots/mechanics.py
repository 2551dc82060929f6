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
