"""What the Cosserat rod says about the paper's geometry: the prototype's section tip
under ``cosserat`` (without gravity; with gravity and a payload at the robot's tip)
against the paper's rigid rod (Environment 1, both families: 242 motor-position pairs at
the default resolution) and against the constant-curvature arc, at the same motor
positions. Callable by the report (:func:`prototype_model_error`) and timed by the
``mechanics`` bench suite.

Section 1 moves over its motor grid, section 2 is held straight (its motors at 0); the
tip compared is section 1's last disk, in the robot's base frame, the frame of
Environment 1's section tips (motor 1 toward +x, motor 2 toward -y in both).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from crplan.geometry.section import SectionParameters
from crplan.geometry.two_stage import TwoStageEnvironment
from crplan.mechanics.cache import cached_result
from crplan.mechanics.compare import motor_grid
from crplan.mechanics.model import Loads
from crplan.mechanics.models import make_model
from crplan.mechanics.robot import load_robot


def _variants(payloads_g: Sequence[float]) -> list[tuple[str, str, bool, float]]:
    """(label, model, gravity, payload) of each row."""
    out = [("cc arc", "cc", False, 0.0), ("cosserat, no gravity", "cosserat", False, 0.0)]
    out += [(f"cosserat, gravity, {p:g} g", "cosserat", True, float(p)) for p in payloads_g]
    return out


def prototype_model_error(steps_per_move: int = 70, payloads_g: Sequence[float] = (0, 50, 100),
                          progress: Callable[[int], None] | None = None,
                          use_cache: bool = True) -> dict[str, Any]:
    """One row per model variant: the section tip's distance (mm) from the rigid rod's
    and from the arc's over Environment 1's motor-position pairs (mean, max, where),
    the robot tip's drop against the arc's (mean, max), and how many solves did not
    converge. ``progress(1)`` after every variant's grid point computed. Kept on disk
    (:mod:`crplan.mechanics.cache`) unless ``use_cache`` is False.
    """
    key = {"robot": dataclasses.asdict(load_robot("prototype")),
           "steps_per_move": steps_per_move, "payloads_g": [float(p) for p in payloads_g]}
    return cached_result("model-error", key, lambda: _model_error(
        steps_per_move, payloads_g, progress), use_cache)


def _model_error(steps_per_move: int, payloads_g: Sequence[float],
                 progress: Callable[[int], None] | None) -> dict[str, Any]:
    """:func:`prototype_model_error`, computed.

    Why this long: one loop over the variants and the grid, then the table's numbers,
    read best together.
    """
    robot = load_robot("prototype")
    section = SectionParameters(steps_per_move=steps_per_move)
    steps, rigid = TwoStageEnvironment.build(section).motor_pairs()
    grid = motor_grid(robot, 0, steps_per_move)
    index = {tuple(g[:2]): k for k, g in enumerate(grid)}
    pair_rows = np.array([index[(int(a), int(b))] for a, b in steps])
    disk = robot.sections[0].disks  # section 1's last disk in backbone_mm
    results: dict[str, tuple[np.ndarray, np.ndarray, int]] = {}
    for label, name, gravity, payload in _variants(payloads_g):
        model = make_model(name, robot)
        loads = Loads.of(robot, gravity=gravity, payload_g=payload) if name != "cc" else None
        section_tips, robot_tips, failed = np.zeros((len(grid), 3)), np.zeros((len(grid), 3)), 0
        for k, g in enumerate(grid):
            sol = model.solve_steps(g, loads)
            section_tips[k], robot_tips[k] = sol.backbone_mm[disk], sol.tip_mm
            failed += not sol.converged
            if progress is not None:
                progress(1)
        results[label] = (section_tips, robot_tips, failed)
    arc_section, arc_robot, _ = results["cc arc"]
    rows = []
    for label, _name, gravity, payload in _variants(payloads_g):
        section_tips, robot_tips, failed = results[label]
        to_rigid = np.linalg.norm(section_tips[pair_rows] - rigid, axis=1)
        to_arc = np.linalg.norm(section_tips - arc_section, axis=1)
        drop = arc_robot[:, 2] - robot_tips[:, 2]
        worst = int(np.argmax(to_rigid))
        rows.append({"model": label, "gravity": gravity, "payload_g": payload,
                     "to_rigid_mean_mm": float(to_rigid.mean()),
                     "to_rigid_max_mm": float(to_rigid.max()),
                     "to_rigid_max_at_steps": [int(x) for x in steps[worst]],
                     "to_arc_mean_mm": float(to_arc.mean()),
                     "to_arc_max_mm": float(to_arc.max()),
                     "robot_tip_drop_mean_mm": float(drop.mean()),
                     "robot_tip_drop_max_mm": float(drop.max()),
                     "not_converged": int(failed)})
    return {"robot": robot.name, "steps_per_move": steps_per_move,
            "rigid_pairs": int(len(steps)), "grid_points": int(len(grid)), "rows": rows}


def model_error_text(result: dict[str, Any]) -> list[str]:
    """The table as text lines (mm)."""
    out = [f"prototype, section 1 over {result['rigid_pairs']} rigid-rod motor-position "
           f"pairs ({result['grid_points']} grid points, steps per move "
           f"{result['steps_per_move']}), section 2 straight:",
           f"{'model':<28} {'to rigid mean':>13} {'max':>7} {'to arc mean':>11} {'max':>7} "
           f"{'tip drop mean':>13} {'max':>7} {'not conv.':>9}"]
    for r in result["rows"]:
        out.append(f"{r['model']:<28} {r['to_rigid_mean_mm']:>13.1f} {r['to_rigid_max_mm']:>7.1f} "
                   f"{r['to_arc_mean_mm']:>11.2f} {r['to_arc_max_mm']:>7.2f} "
                   f"{r['robot_tip_drop_mean_mm']:>13.2f} {r['robot_tip_drop_max_mm']:>7.2f} "
                   f"{r['not_converged']:>9}")
    return out
