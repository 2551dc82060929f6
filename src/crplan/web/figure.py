"""Plotly figure of a robot's section environments, paths and wear (data only, no I/O).

One 3D scene per section's local environment: points coloured by class (hover: index,
motor coordinates, class, wear), arcs coloured by segment traversals, planned paths as
toggleable traces; and one scene with the robot's rods at its pose.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from crplan.geometry.environments import Environment
from crplan.geometry.global_environment import GlobalEnvironment

#: Point-class colours by class value (a workspace's ``class_names`` order).
CLASS_COLOURS = ("#d62728", "#1f77b4", "#2ca02c", "#9467bd", "#8c564b", "#e377c2")
PATH_COLOURS = ["#ff7f0e", "#9467bd", "#17becf", "#8c564b", "#e377c2", "#bcbd22"]


def _coords_text(env: Environment, i: int) -> str:
    c = env.motor_coordinates(i)
    parts = [f"{k.replace('_', ' ')} ({v[0]}, {v[1]})" for k, v in c.items() if v is not None]
    return "; ".join(parts)


def points_trace(env: Environment, scene: str, section: int,
                 wear: np.ndarray | None) -> dict[str, Any]:
    """All points of a section's environment; ``customdata`` = [section, index]."""
    point_wear = np.zeros(env.n_points)
    if wear is not None:
        np.add.at(point_wear, env.edges[:, 0], wear)
        np.add.at(point_wear, env.edges[:, 1], wear)
    text = [f"index {i}<br>class {env.class_names[int(env.point_class[i])]}<br>"
            f"{_coords_text(env, i)}<br>wear (incident traversals) {int(point_wear[i])}"
            for i in range(env.n_points)]
    return {
        "type": "scatter3d", "mode": "markers", "scene": scene,
        "name": f"points, section {section + 1}", "legendgroup": f"points{section}",
        "x": env.points[:, 0].tolist(), "y": env.points[:, 1].tolist(),
        "z": env.points[:, 2].tolist(),
        "marker": {"size": 3 if env.n_points < 2000 else 1.5,
                   "color": [CLASS_COLOURS[int(c) % len(CLASS_COLOURS)] for c in env.point_class]},
        "text": text, "hoverinfo": "text",
        "customdata": [[section, i] for i in range(env.n_points)],
    }


def arcs_trace(env: Environment, scene: str, section: int,
               wear: np.ndarray | None) -> dict[str, Any]:
    """Edges as one line trace (None between segments), coloured by traversals."""
    seg = env.points[env.edges]
    xyz = [np.column_stack([seg[:, 0, k], seg[:, 1, k], np.full(len(seg), np.nan)]).ravel()
           for k in range(3)]
    trace: dict[str, Any] = {
        "type": "scatter3d", "mode": "lines", "scene": scene, "hoverinfo": "skip",
        "name": f"arcs, section {section + 1}", "legendgroup": f"points{section}",
        "x": [None if np.isnan(v) else float(v) for v in xyz[0]],
        "y": [None if np.isnan(v) else float(v) for v in xyz[1]],
        "z": [None if np.isnan(v) else float(v) for v in xyz[2]],
    }
    if wear is not None and np.any(wear > 0):
        colour = np.repeat(np.asarray(wear, dtype=float), 3)
        scale = [[0.0, "#d0d0d0"], [1e-9, "#fed976"], [0.5, "#fd8d3c"], [1.0, "#800026"]]
        trace["line"] = {"color": colour.tolist(), "colorscale": scale, "width": 5,
                         "cmin": 0, "cmax": float(max(1, wear.max())),
                         "colorbar": {"title": {"text": "traversals"}, "len": 0.5}}
    else:
        trace["line"] = {"color": "#bbbbbb", "width": 2}
    return trace


def path_trace(env: Environment, scene: str, path: Sequence[int], label: str,
               colour: str) -> dict[str, Any]:
    p = env.points[np.asarray(path, dtype=np.int64)]
    return {"type": "scatter3d", "mode": "lines+markers", "scene": scene, "name": label,
            "legendgroup": label, "x": p[:, 0].tolist(), "y": p[:, 1].tolist(),
            "z": p[:, 2].tolist(), "line": {"color": colour, "width": 7},
            "marker": {"size": 3, "color": colour},
            "text": [f"{label}: index {i}" for i in path], "hoverinfo": "text"}


def robot_trace(genv: GlobalEnvironment, pose: Sequence[int], scene: str) -> dict[str, Any]:
    joints = genv.section_points(np.asarray(pose))
    return {"type": "scatter3d", "mode": "lines+markers", "scene": scene,
            "name": f"robot at {list(pose)}", "x": joints[:, 0].tolist(),
            "y": joints[:, 1].tolist(), "z": joints[:, 2].tolist(),
            "line": {"color": "#333333", "width": 10}, "marker": {"size": 5},
            "text": [f"base of section {k + 1}" if k < genv.n_sections else "tip"
                     for k in range(genv.n_sections + 1)], "hoverinfo": "text+x+y+z"}


#: Space between the scenes (a share of the page's width), and the cameras: far enough
#: that each scene's axes, their tick labels and titles included (z's stand at the
#: left), fit in its own column rather than under its neighbour or past the page's edge.
GAP = 0.01
SECTION_EYE = {"x": 2.3, "y": 2.3, "z": 1.5}
ROBOT_EYE = {"x": 1.9, "y": 1.9, "z": 1.1}


def robot_figure(
    genv: GlobalEnvironment,
    pose: Sequence[int] | None = None,
    plans: Sequence[tuple[str, Sequence[Sequence[int]]]] = (),
    wear: Sequence[np.ndarray] | None = None,
    title: str = "crplan",
) -> dict[str, Any]:
    """The figure as a plotly JSON dict (``data`` and ``layout``)."""
    n = genv.n_sections
    pose = list(pose) if pose is not None else [e.straight_up for e in genv.sections]
    data: list[dict[str, Any]] = []
    layout: dict[str, Any] = {"title": {"text": title}, "height": 620,
                              "margin": {"l": 0, "r": 0, "t": 40, "b": 0},
                              "legend": {"orientation": "h", "y": -0.02}}
    width = 1.0 / (n + 1)
    for k, env in enumerate(genv.sections):
        scene = "scene" if k == 0 else f"scene{k + 1}"
        w = None if wear is None else np.asarray(wear[k])
        data.append(points_trace(env, scene, k, w))
        data.append(arcs_trace(env, scene, k, w))
        for c, (label, paths) in enumerate(plans):
            data.append(path_trace(env, scene, paths[k], f"{label} (section {k + 1})",
                                   PATH_COLOURS[c % len(PATH_COLOURS)]))
        layout[scene] = {"domain": {"x": [k * width + GAP, (k + 1) * width - GAP],
                                    "y": [0, 1]},
                         "aspectmode": "data",
                         "xaxis": {"title": {"text": "x (mm)"}},
                         "yaxis": {"title": {"text": "y (mm)"}},
                         "zaxis": {"title": {"text": "z (mm)"}},
                         "camera": {"eye": SECTION_EYE}}
        layout.setdefault("annotations", []).append(
            {"text": f"section {k + 1} (Environment {env.kind})", "showarrow": False,
             "x": (k + 0.5) * width, "y": 1.0, "xref": "paper", "yref": "paper"})
    robot_scene = f"scene{n + 1}"
    data.append(robot_trace(genv, pose, robot_scene))
    reach = float(sum(e.section.radius for e in genv.sections))
    layout[robot_scene] = {"domain": {"x": [n * width + GAP, 1.0 - GAP], "y": [0, 1]},
                           "aspectmode": "manual", "aspectratio": {"x": 1, "y": 1, "z": 0.5},
                           "xaxis": {"range": [-reach, reach], "title": {"text": "x (mm)"}},
                           "yaxis": {"range": [-reach, reach], "title": {"text": "y (mm)"}},
                           "zaxis": {"range": [0, reach], "title": {"text": "z (mm)"}},
                           "camera": {"eye": ROBOT_EYE}}
    layout["annotations"].append({"text": "robot", "showarrow": False,
                                  "x": (n + 0.5) * width, "y": 1.0, "xref": "paper",
                                  "yref": "paper"})
    return {"data": data, "layout": layout}
