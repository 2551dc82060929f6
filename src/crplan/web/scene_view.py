"""Plotly figure of the robot's body among obstacles (issue 17), data only, no I/O.

Obstacles of a :class:`~crplan.geometry.scene.Scene` as ``mesh3d`` surfaces (spheres,
axis-aligned boxes, cylinders with any axis), the robot's body as a tube of the scene's
``body_radius`` around each section's backbone (each section its colour, the backbone a
thin line inside it), drawn in equal aspect (mm alike on every axis: ``aspectmode``
``"manual"`` with the axes' ranges as the ratio; plotly's ``"data"`` follows the data's
extent, not the ranges set, and stretched the view), and, for whole-body plans
(``crplan plan --scene ... --json``), one animation frame per step of the path with a
slider and play/pause buttons: each frame moves every plan's body to its configuration
at that step (a plan that has ended stays at its last configuration) and says the step's
motor positions and clearance. The end tip's path is drawn once, in full.
"""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from crplan.errors import ParameterError
from crplan.geometry.body import Body
from crplan.geometry.scene import Scene
from crplan.web.static import plan_label

#: Section colours along the body (section 1 first).
SECTION_COLOURS = ("#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b")
#: Line styles of the 1st, 2nd, ... plan.
PLAN_DASHES = ("solid", "dash", "dot", "dashdot", "longdash", "longdashdot")
OBSTACLE_COLOUR = "#7f7f7f"
#: The backbone drawn every this many samples (mm apart: 2 x this), ends always kept.
DRAW_EVERY = 3
#: Facets around a sphere or cylinder.
FACETS = 24
#: Most steps of one plan the view animates (each frame holds every plan's body).
MAX_FRAMES = 2000


#: Most stops of one section's workspace the view builds a body for (the body keeps every
#: stop's backbone samples: 70 x 3 floats each, about 100 MB at this size).
MAX_VIEW_STOPS = 60_000


def check_view_size(env: Any) -> None:
    """A :class:`ParameterError` where ``env`` has more stops than the view draws a body
    for (:data:`MAX_VIEW_STOPS`); checked before the body is built."""
    if env.n_points > MAX_VIEW_STOPS:
        raise ParameterError(f"Environment {env.kind} at steps_per_move "
                             f"{env.section.steps_per_move} has {env.n_points} stops per "
                             f"section: the scene view accepts at most {MAX_VIEW_STOPS} "
                             f"(raise --steps-per-move)")


@dataclass(frozen=True)
class BodyPlan:
    """A whole-body path to show: a label and its configurations, one stop per section."""

    label: str
    states: list[list[int]]


# ---------------------------------------------------------------- obstacles
def _mesh(vertices: np.ndarray, triangles: np.ndarray, name: str) -> dict[str, Any]:
    return {"type": "mesh3d", "x": vertices[:, 0].tolist(), "y": vertices[:, 1].tolist(),
            "z": vertices[:, 2].tolist(), "i": triangles[:, 0].tolist(),
            "j": triangles[:, 1].tolist(), "k": triangles[:, 2].tolist(),
            "color": OBSTACLE_COLOUR, "opacity": 0.45, "flatshading": True, "name": name,
            "legendgroup": "obstacles", "showlegend": False, "hoverinfo": "name",
            "scene": "scene"}


def sphere_mesh(center: Sequence[float], radius: float) -> tuple[np.ndarray, np.ndarray]:
    """Vertices and triangles of a UV sphere (``FACETS`` around, ``FACETS // 2`` rings).

    Examples
    --------
    >>> v, t = sphere_mesh([0, 0, 0], 2.0)
    >>> bool(np.allclose(np.linalg.norm(v, axis=1), 2.0)), t.shape[1]
    (True, 3)
    """
    rings, around = FACETS // 2, FACETS
    polar = np.linspace(0, math.pi, rings + 1)[1:-1]
    azimuth = np.linspace(0, 2 * math.pi, around, endpoint=False)
    p, a = np.meshgrid(polar, azimuth, indexing="ij")
    ring = np.stack([np.sin(p) * np.cos(a), np.sin(p) * np.sin(a), np.cos(p)], -1)
    v = np.concatenate([[[0, 0, 1]], ring.reshape(-1, 3), [[0, 0, -1]]])
    last = len(v) - 1
    tris = []
    for j in range(around):
        jn = (j + 1) % around
        tris.append((0, 1 + j, 1 + jn))
        tris.append((last, 1 + (rings - 2) * around + jn, 1 + (rings - 2) * around + j))
        for r in range(rings - 2):
            a0, a1 = 1 + r * around + j, 1 + r * around + jn
            b0, b1 = a0 + around, a1 + around
            tris += [(a0, b0, b1), (a0, b1, a1)]
    return np.asarray(center, dtype=float) + radius * v, np.array(tris, dtype=np.int64)


def box_mesh(low: Sequence[float], high: Sequence[float]) -> tuple[np.ndarray, np.ndarray]:
    """Vertices and the 12 triangles of an axis-aligned box."""
    lo, hi = np.asarray(low, dtype=float), np.asarray(high, dtype=float)
    corners = np.array([[x, y, z] for z in (0, 1) for y in (0, 1) for x in (0, 1)], float)
    v = lo + corners * (hi - lo)
    faces = [(0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4),
             (1, 5, 7, 3)]
    tris = [t for a, b, c, d in faces for t in ((a, b, c), (a, c, d))]
    return v, np.array(tris, dtype=np.int64)


def cylinder_mesh(base: Sequence[float], axis: Sequence[float], radius: float,
                  height: float) -> tuple[np.ndarray, np.ndarray]:
    """Vertices and triangles of a closed cylinder from ``base`` along the unit ``axis``."""
    b = np.asarray(base, dtype=float)
    u = np.asarray(axis, dtype=float)
    u = u / np.linalg.norm(u)
    helper = np.array([1.0, 0, 0]) if abs(u[0]) < 0.9 else np.array([0, 1.0, 0])
    e1 = np.cross(u, helper)
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(u, e1)
    a = np.linspace(0, 2 * math.pi, FACETS, endpoint=False)
    circle = radius * (np.cos(a)[:, None] * e1 + np.sin(a)[:, None] * e2)
    top = b + height * u
    v = np.concatenate([b + circle, top + circle, [b], [top]])
    cb, ct = 2 * FACETS, 2 * FACETS + 1
    tris = []
    for j in range(FACETS):
        jn = (j + 1) % FACETS
        tris += [(j, jn, FACETS + jn), (j, FACETS + jn, FACETS + j),
                 (cb, jn, j), (ct, FACETS + j, FACETS + jn)]
    return v, np.array(tris, dtype=np.int64)


def obstacle_traces(scene: Scene) -> list[dict[str, Any]]:
    """One ``mesh3d`` trace per obstacle, named by its kind and number."""
    out = []
    for k, s in enumerate(scene.spheres):
        out.append(_mesh(*sphere_mesh(s[:3], float(s[3])), f"sphere {k}"))
    for k, b in enumerate(scene.boxes):
        out.append(_mesh(*box_mesh(b[:3], b[3:6]), f"box {k}"))
    for k, c in enumerate(scene.cylinders):
        out.append(_mesh(*cylinder_mesh(c[:3], c[3:6], float(c[6]), float(c[7])),
                         f"cylinder {k}"))
    if out:
        out[0]["showlegend"] = True
        out[0]["name"] = f"obstacles ({len(out)})"
    return out


# ---------------------------------------------------------------- the body
def section_lines(body: Body, state: Sequence[int]) -> list[np.ndarray]:
    """Each section's backbone (world frame, mm) at ``state``, from its base (the lower
    section's tip) to its tip, every :data:`DRAW_EVERY`-th sample."""
    pts = body.backbone_of_indices(list(state))
    n = body.n_samples
    keep = sorted(set(range(DRAW_EVERY - 1, n, DRAW_EVERY)) | {n - 1})
    lines = []
    for k in range(body.n_sections):
        own = pts[1 + k * n: 1 + (k + 1) * n][keep]
        lines.append(np.concatenate([pts[k * n: k * n + 1], own]))
    return lines


#: Facets around the body's tube.
TUBE_SIDES = 12


def tube_mesh(line: np.ndarray, radius: float, sides: int = TUBE_SIDES
              ) -> tuple[np.ndarray, np.ndarray]:
    """Vertices and triangles of an open tube of ``radius`` (mm) around the polyline
    ``line`` (n, 3): a ring of ``sides`` vertices at each of its points, square to the
    line there.

    Examples
    --------
    >>> v, t = tube_mesh(np.array([[0.0, 0, 0], [0, 0, 10]]), 2.0, 8)
    >>> v.shape, t.shape, bool(np.allclose(np.hypot(v[:, 0], v[:, 1]), 2.0))
    ((16, 3), (16, 3), True)
    """
    line = np.asarray(line, dtype=float)
    tangent = np.gradient(line, axis=0) if len(line) > 1 else np.array([[0.0, 0, 1]])
    tangent /= np.maximum(np.linalg.norm(tangent, axis=1, keepdims=True), 1e-12)
    ref = np.where(np.abs(tangent[:, 2:3]) < 0.9, [[0.0, 0, 1]], [[1.0, 0, 0]])
    e1 = np.cross(tangent, ref)
    e1 /= np.linalg.norm(e1, axis=1, keepdims=True)
    e2 = np.cross(tangent, e1)
    a = 2 * np.pi * np.arange(sides) / sides
    rings = line[:, None, :] + radius * (np.cos(a)[None, :, None] * e1[:, None, :]
                                         + np.sin(a)[None, :, None] * e2[:, None, :])
    tris = []
    for r in range(len(line) - 1):
        for q in range(sides):
            a0, a1 = r * sides + q, r * sides + (q + 1) % sides
            b0, b1 = a0 + sides, a1 + sides
            tris += [(a0, a1, b1), (a0, b1, b0)]
    return rings.reshape(-1, 3), np.array(tris, dtype=np.int64).reshape(-1, 3)


def _body_traces(body: Body, state: Sequence[int], label: str, plan: int) -> list[dict]:
    """Each section's backbone: a thin line (its hover names the section)."""
    return [{"type": "scatter3d", "mode": "lines", "scene": "scene",
             "name": f"{label}: section {k + 1}", "legendgroup": f"plan{plan}",
             "x": line[:, 0].tolist(), "y": line[:, 1].tolist(), "z": line[:, 2].tolist(),
             "line": {"color": SECTION_COLOURS[k % len(SECTION_COLOURS)], "width": 3,
                      "dash": PLAN_DASHES[plan % len(PLAN_DASHES)]},
             "hoverinfo": "name"}
            for k, line in enumerate(section_lines(body, state))]


def _tube_traces(body: Body, state: Sequence[int], label: str, plan: int) -> list[dict]:
    """Each section's body: a tube of the scene's ``body_radius`` around its backbone
    (the first plan's opaque, later plans' see-through)."""
    radius = body.scene.body_radius
    out = []
    for k, line in enumerate(section_lines(body, state)):
        v, t = tube_mesh(line, radius)
        out.append({"type": "mesh3d", "scene": "scene",
                    "name": f"{label}: section {k + 1} body ({radius:g} mm radius)",
                    "legendgroup": f"plan{plan}", "showlegend": k == 0,
                    "x": v[:, 0].tolist(), "y": v[:, 1].tolist(), "z": v[:, 2].tolist(),
                    "i": t[:, 0].tolist(), "j": t[:, 1].tolist(), "k": t[:, 2].tolist(),
                    "color": SECTION_COLOURS[k % len(SECTION_COLOURS)],
                    "opacity": 0.9 if plan == 0 else 0.35, "flatshading": False,
                    "hoverinfo": "name"})
    return out


def _describe(body: Body, state: Sequence[int]) -> str:
    steps = [[int(round(v)) for v in body.stop_steps[i]] for i in state]
    return (f"stops {list(state)}, motors {steps} steps, clearance "
            f"{body.clearance_of_indices(list(state)):.1f} mm")


def check_states(body: Body, states: Any, where: str) -> list[list[int]]:
    """``states`` if it is a non-empty list of configurations (one stop index per
    section) each one move (one motor of one section, one edge) from the previous; else
    a :class:`ParameterError` naming ``where`` and the first bad step."""
    env, s = body.env, body.n_sections
    if not isinstance(states, list) or not 1 <= len(states) <= MAX_FRAMES:
        raise ParameterError(f"{where}: states: expected a list of 1..{MAX_FRAMES} "
                             f"configurations")
    out = []
    for t, st in enumerate(states):
        if not (isinstance(st, list) and len(st) == s and all(
                isinstance(i, int) and not isinstance(i, bool) and 0 <= i < env.n_points
                for i in st)):
            raise ParameterError(f"{where}: state {t} {str(st)[:80]}: expected {s} stop "
                                 f"indices 0..{env.n_points - 1}, one per section")
        out.append([int(i) for i in st])
    for t, (a, b) in enumerate(zip(out[:-1], out[1:])):
        moved = [k for k in range(s) if a[k] != b[k]]
        if len(moved) != 1 or env.edge_ids([a[moved[0]]], [b[moved[0]]])[0] < 0:
            raise ParameterError(f"{where}: step {t} {a} -> {b} is not one move (one "
                                 f"section to a neighbouring stop)")
    return out


def load_body_plans(files: Sequence[str | Path], body: Body) -> list[BodyPlan]:
    """Whole-body plans written by ``crplan plan --scene F --json``: their ``states``
    checked against ``body`` (:func:`check_states`), their environment and sections
    (where the file names them) against the view's."""
    from crplan.app.validate import MAX_PLAN_FILE_BYTES, check_input_file

    plans = []
    for f in files:
        where = f"plan file {str(f)!r}"
        check_input_file(f, "plan file", MAX_PLAN_FILE_BYTES)
        try:
            d = json.loads(Path(f).read_text(encoding="utf-8"))
            states = d["states"]
        except (OSError, ValueError, KeyError, TypeError, RecursionError) as exc:
            raise ParameterError(f"{where}: expected the JSON of 'crplan plan --scene F "
                                 f"--json' with its states ({type(exc).__name__}: "
                                 f"{str(exc)[:100]})") from None
        params = d.get("params") if isinstance(d.get("params"), dict) else {}
        kind = d.get("environment", params.get("environment"))
        if kind is not None and str(kind) != str(body.env.kind):
            raise ParameterError(f"{where} was planned in Environment {str(kind)[:40]!r}; "
                                 f"the view shows Environment {body.env.kind}")
        plans.append(BodyPlan(plan_label(d, f, where), check_states(body, states, where)))
    return plans


def scene_figure(body: Body, plans: Sequence[BodyPlan] = (), pose: Sequence[int] | None = None,
                 title: str = "crplan") -> dict[str, Any]:
    """The figure as a plotly JSON dict (``data``, ``layout`` and, with plans, ``frames``).

    Without plans the body stands at ``pose`` (default: every section straight up).
    Trace order (the frames rely on it): obstacles, then each plan's sections'
    backbones, then each plan's end-tip path, then each plan's sections' bodies (tubes).
    """
    data: list[dict[str, Any]] = obstacle_traces(body.scene)
    if not plans:
        state = list(pose) if pose is not None else [body.env.straight_up] * body.n_sections
        plans = [BodyPlan("pose", [state])]
    first_body = len(data)
    for c, plan in enumerate(plans):
        data += _body_traces(body, plan.states[0], plan.label, c)
    for c, plan in enumerate(plans):
        tips = np.array([body.backbone_of_indices(st)[-1] for st in plan.states])
        data.append({"type": "scatter3d", "mode": "lines+markers", "scene": "scene",
                     "name": f"{plan.label}: end tip", "legendgroup": f"plan{c}",
                     "x": tips[:, 0].tolist(), "y": tips[:, 1].tolist(),
                     "z": tips[:, 2].tolist(), "marker": {"size": 2, "color": "#333333"},
                     "line": {"color": "#333333", "width": 2,
                              "dash": PLAN_DASHES[c % len(PLAN_DASHES)]},
                     "text": [f"step {t}: {_describe(body, st)}"
                              for t, st in enumerate(plan.states)], "hoverinfo": "text"})
    first_tube = len(data)
    for c, plan in enumerate(plans):
        data += _tube_traces(body, plan.states[0], plan.label, c)
    reach = body.n_sections * body.length
    layout: dict[str, Any] = {
        "title": {"text": f"{title}<br><sub>{plans[0].label}: step 0, "
                          f"{_describe(body, plans[0].states[0])}</sub>"},
        "height": 680, "margin": {"l": 0, "r": 0, "t": 70, "b": 0},
        "legend": {"x": 1.0, "xanchor": "right", "y": 1.0},
        "scene": {"aspectmode": "manual",
                  "aspectratio": {"x": 1.0, "y": 1.0, "z": 1.3 / 2},  # the ranges below
                  "domain": {"x": [0, 1], "y": [0.12, 1]},
                  "xaxis": {"range": [-reach, reach], "title": {"text": "x (mm)"}},
                  "yaxis": {"range": [-reach, reach], "title": {"text": "y (mm)"}},
                  "zaxis": {"range": [-0.2 * reach, 1.1 * reach], "title": {"text": "z (mm)"}},
                  "camera": {"eye": {"x": 1.35, "y": 1.35, "z": 0.85}}},
    }
    steps = max(len(p.states) for p in plans)
    if steps > 1:
        frames = _frames(body, plans, (first_body, first_tube), steps, title)
        layout["sliders"] = [_slider(frames)]
        layout["updatemenus"] = [_buttons()]
        return {"data": data, "layout": layout, "frames": frames}
    return {"data": data, "layout": layout}


def _frames(body: Body, plans: Sequence[BodyPlan], first: tuple[int, int], steps: int,
            title: str) -> list[dict[str, Any]]:
    """One frame per step: every plan's backbones (from trace ``first[0]``), then its
    bodies (from ``first[1]``), at that step."""
    frames = []
    s = body.n_sections
    for t in range(steps):
        traces, indices = [], []
        for draw, start in ((_body_traces, first[0]), (_tube_traces, first[1])):
            for c, plan in enumerate(plans):
                state = plan.states[min(t, len(plan.states) - 1)]
                for k, tr in enumerate(draw(body, state, plan.label, c)):
                    traces.append({"x": tr["x"], "y": tr["y"], "z": tr["z"]})
                    indices.append(start + c * s + k)
        lead = plans[0].states[min(t, len(plans[0].states) - 1)]
        frames.append({"name": str(t), "data": traces, "traces": indices,
                       "layout": {"title": {"text": f"{title}<br><sub>{plans[0].label}: "
                                                    f"step {t}, {_describe(body, lead)}"
                                                    f"</sub>"}}})
    return frames


def _slider(frames: list[dict[str, Any]]) -> dict[str, Any]:
    return {"active": 0, "currentvalue": {"prefix": "step "}, "pad": {"t": 10},
            "x": 0.14, "len": 0.86, "y": 0.1, "yanchor": "top",
            "steps": [{"label": f["name"], "method": "animate",
                       "args": [[f["name"]], {"mode": "immediate",
                                              "frame": {"duration": 0, "redraw": True},
                                              "transition": {"duration": 0}}]}
                      for f in frames]}


def _buttons() -> dict[str, Any]:
    return {"type": "buttons", "showactive": False, "direction": "left", "x": 0.0,
            "y": 0.1, "xanchor": "left", "yanchor": "top", "pad": {"t": 10},
            "buttons": [
                {"label": "play", "method": "animate",
                 "args": [None, {"frame": {"duration": 250, "redraw": True},
                                 "fromcurrent": True, "transition": {"duration": 0}}]},
                {"label": "pause", "method": "animate",
                 "args": [[None], {"mode": "immediate", "frame": {"duration": 0},
                                   "transition": {"duration": 0}}]}]}
