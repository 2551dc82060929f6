"""The robot's body as a model solves it, among obstacles: the backbone between the
disks and its clearance to a scene (:class:`crplan.geometry.scene.Scene`).

A model gives the backbone at the disks with their frames (:attr:`Solution.disk_frames`);
between two disks the backbone is the cubic Hermite curve through both points with both
tangents (scaled by the chord's length): on the prototype's section bent by 90 degrees
(20 mm gaps) it is 0.004 mm off the arc at most (measured against
:func:`~crplan.geometry.constant_curvature.arc_point`), where the chords alone sag by
``h^2 / (8 rho)`` = 0.6 mm.
"""

from __future__ import annotations

import math

import numpy as np

from crplan.geometry.scene import Scene
from crplan.mechanics.model import Solution


def backbone_samples(sol: Solution, spacing_mm: float = 1.0) -> np.ndarray:
    """Points along the backbone about ``spacing_mm`` apart, base and disks included,
    shape (n, 3), mm.

    Examples
    --------
    >>> from crplan.mechanics.models import make_model
    >>> sol = make_model("cc", "prototype").solve_steps([350, 0, 0, 0])
    >>> pts = backbone_samples(sol, 1.0)
    >>> pts.shape, pts[-1].round(1).tolist()
    ((281, 3), [229.1, 0.0, 89.1])
    """
    frames = sol.disk_frames
    if frames is None:
        raise ValueError(f"model {sol.model}: its solution has no disk frames")
    p, t = frames[:, :3, 3], frames[:, :3, 2]
    out = [p[:1]]
    for k in range(len(p) - 1):
        h = float(np.linalg.norm(p[k + 1] - p[k]))
        n = max(1, math.ceil(h / spacing_mm - 1e-9))
        s = (np.arange(1, n + 1) / n)[:, None]
        h00, h10 = 2 * s ** 3 - 3 * s ** 2 + 1, s ** 3 - 2 * s ** 2 + s
        h01, h11 = -2 * s ** 3 + 3 * s ** 2, s ** 3 - s ** 2
        out.append(h00 * p[k] + h10 * h * t[k] + h01 * p[k + 1] + h11 * h * t[k + 1])
    return np.concatenate(out)


def clearance_mm(sol: Solution, scene: Scene, spacing_mm: float = 1.0) -> float:
    """The smallest distance (mm) from the backbone to an obstacle, less the scene's
    body radius: negative is a collision; ``inf`` in an empty scene."""
    return float(scene.distance(backbone_samples(sol, spacing_mm)).min() - scene.body_radius)
