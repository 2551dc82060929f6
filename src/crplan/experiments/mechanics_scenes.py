"""Whole-body plans re-checked on the Cosserat backbone (issue 27): each problem of
``scenes/problems.json`` planned on the constant-curvature robot (``optimal``, at
``steps_per_move``), then every stop of the plan and the middle of every move solved
under the Cosserat rod (displacement control, the prototype's description, gravity and a
payload as asked) and its backbone's clearance measured in the same scene.

Per scene: the plan's clearance on the arcs (as the planner measured it at the same
configurations), on the Cosserat backbone, and the largest distance between the two
backbones at the same arc length (the margin a body radius needs so that a plan on the
arcs stays clear on the Cosserat backbone: a sufficient one).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from crplan.experiments.whole_body_bench import SCENES, load_problems


def _configurations(motor_steps: Sequence[Sequence[Sequence[float | None]]]
                    ) -> list[np.ndarray]:
    """The plan's stops and the middle of each move, as (sections, 2) motor steps."""
    stops = [np.asarray(s, dtype=float) for s in motor_steps]
    out = [stops[0]]
    for a, b in zip(stops, stops[1:]):
        out += [np.round((a + b) / 2), b]
    return out


def plans_on_cosserat(steps_per_move: int = 70, gravity: bool = True, payload_g: float = 0.0,
                      margin_mm: float = 0.0, folder: Path = SCENES) -> list[dict[str, Any]]:
    """One row per scene (module docstring); mm. ``margin_mm``: plan with the scene's
    body radius plus this margin, measure the clearances with the scene's own radius
    (a scene the wider body cannot pass says ``no_path``).

    Why this long: one loop over the problems and their configurations, both models
    side by side.
    """
    from crplan.errors import NoPath
    from crplan.geometry.body import Body
    from crplan.geometry.environments import build_environment
    from crplan.geometry.scene import Scene
    from crplan.geometry.section import SectionParameters
    from crplan.mechanics.body import backbone_samples
    from crplan.mechanics.model import Loads
    from crplan.mechanics.models import make_model
    from crplan.planners.whole_body import plan_whole_body

    spec = load_problems(folder)
    env = build_environment(spec["environment"], SectionParameters(steps_per_move=steps_per_move))
    cosserat, arc = make_model("cosserat", "prototype"), make_model("cc", "prototype")
    loads = Loads.of(cosserat.robot, gravity=gravity, payload_g=payload_g)
    rows = []
    for prob in spec["problems"]:
        scene = Scene.load(folder / prob["scene"])
        body = Body(env, spec["sections"], scene)
        wide = Body(env, spec["sections"], Scene.from_dict(
            {**scene.as_dict(), "body_radius": scene.body_radius + margin_mm}))
        try:
            plan = plan_whole_body(wide, "optimal",
                                   wide.indices_of_steps(prob["start_steps"]).tolist(),
                                   goal=wide.indices_of_steps(prob["goal_steps"]).tolist())
        except NoPath:
            rows.append({"scene": prob["scene"], "margin_mm": margin_mm, "no_path": True})
            continue
        arc_clear, rod_clear, deviation, failed = np.inf, np.inf, 0.0, 0
        for steps in _configurations(plan.motor_steps):
            motors = steps.ravel()
            rod = cosserat.solve_steps(motors, loads)
            failed += not rod.converged
            arc_points = backbone_samples(arc.solve_steps(motors))
            rod_points = backbone_samples(rod)
            arc_clear = min(arc_clear, body.clearance(steps))
            rod_clear = min(rod_clear, float(scene.distance(rod_points).min()
                                             - scene.body_radius))
            deviation = max(deviation, float(np.linalg.norm(rod_points - arc_points,
                                                            axis=1).max()))
        rows.append({"scene": prob["scene"], "margin_mm": margin_mm, "no_path": False,
                     "steps_per_move": steps_per_move,
                     "gravity": gravity, "payload_g": payload_g,
                     "configurations": len(_configurations(plan.motor_steps)),
                     "plan_clearance_mm": plan.clearance_mm + margin_mm,
                     "arc_clearance_mm": arc_clear, "cosserat_clearance_mm": rod_clear,
                     "largest_backbone_deviation_mm": deviation,
                     "collision_free_on_cosserat": rod_clear >= 0.0,
                     "not_converged": failed})
    return rows
