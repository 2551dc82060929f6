"""The ``whole-body`` bench suite: ``optimal`` and ``astar`` planning a 2-section
constant-curvature robot around the obstacles of the scenes in ``scenes/`` (the problems
of ``scenes/problems.json``), at ``m = 70`` and ``m = 10``, warm (compiled first).

Timings are the planners' own search (``WholeBodyResult.seconds``: the product arrays'
allocation, the lazy collision checks and the search; not the body's per-stop tables,
built once per scene and resolution), median over the runs.
"""

from __future__ import annotations

import json
import statistics
from pathlib import Path
from typing import Any

#: The repository's scenes (next to src/ in a checkout).
SCENES = Path(__file__).resolve().parents[3] / "scenes"


def load_problems(folder: Path = SCENES) -> dict[str, Any]:
    """``scenes/problems.json``: the environment, sections, resolutions and problems."""
    return json.loads((folder / "problems.json").read_text())


def suite_whole_body(runs: dict[int, int] | None = None, planners: tuple[str, ...] = (
        "optimal", "astar"), folder: Path = SCENES) -> list[dict[str, Any]]:
    """One row per scene, resolution and planner; ``runs`` maps steps_per_move to how
    many timed runs (after one warm-up run)."""
    from crplan.geometry.body import Body
    from crplan.geometry.environments import build_environment
    from crplan.geometry.scene import Scene
    from crplan.geometry.section import SectionParameters
    from crplan.planners.whole_body import plan_whole_body

    if not (folder / "problems.json").is_file():
        return [{"suite": "whole-body", "scene": "-", "note": f"no {folder}/problems.json "
                 "(the scenes ship with the repository, not the package)"}]
    spec = load_problems(folder)
    runs = runs or {70: 15, 10: 3}
    rows: list[dict[str, Any]] = []
    for m in spec["steps_per_move"]:
        env = build_environment(spec["environment"], SectionParameters(steps_per_move=m))
        for prob in spec["problems"]:
            body = Body(env, spec["sections"], Scene.load(folder / prob["scene"]))
            start = body.indices_of_steps(prob["start_steps"])
            goal = body.indices_of_steps(prob["goal_steps"])
            for planner in planners:
                first = plan_whole_body(body, planner, start, goal=goal)  # warm
                times = [plan_whole_body(body, planner, start, goal=goal).seconds
                         for _ in range(runs.get(m, 1))]
                rows.append({
                    "suite": "whole-body", "scene": prob["scene"], "steps_per_move": m,
                    "states": env.n_points ** spec["sections"], "planner": planner,
                    "F": round(first.fitness, 3), "moves": len(first.states) - 1,
                    "expansions": first.expansions,
                    "clearance_mm": round(first.clearance_mm, 2),
                    "collision_free": first.collision_free, "runs": len(times),
                    "median_ms": round(1000 * statistics.median(times), 2)})
    return rows
