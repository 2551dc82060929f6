"""The ``whole-body`` bench suite: ``optimal`` and ``astar`` planning a 2-section
constant-curvature robot around the obstacles of the scenes in ``scenes/`` (the problems
of ``scenes/problems.json``), at ``m = 70`` and ``m = 10``, and ``optimal`` planning the
paper's 4-section robot (``scenes/problems_4.json``, m = 70: 214 M configurations, the
sparse state store), warm (compiled first). The 4-section rows give the process's peak
resident memory so far (``peak_rss_mb``: monotone over the rows).

Timings are the planners' own search (``WholeBodyResult.seconds``: the product arrays'
allocation (kept from the run before: the planner reuses its workspace), the lazy
collision checks and the search; not the body's per-stop tables and its moves' bounds on
the end tip's travel, built once per scene and resolution), median over the runs.
"""

from __future__ import annotations

import json
import statistics
from pathlib import Path
from typing import Any

#: The repository's scenes (next to src/ in a checkout).
SCENES = Path(__file__).resolve().parents[3] / "scenes"


#: The problem files of the suite, and which planners run on each.
PROBLEM_FILES = {"problems.json": ("optimal", "astar"), "problems_4.json": ("optimal",)}


def load_problems(folder: Path = SCENES, name: str = "problems.json") -> dict[str, Any]:
    """``scenes/problems.json`` (or ``name``): the environment, sections, resolutions and
    problems."""
    return json.loads((folder / name).read_text())


#: The paper's A* expands most of the product space at m = 10 (its heuristic is weak): it
#: gives up after this many expansions there, and its row says so.
ASTAR_EXPANSIONS_AT_FINE = 1_000_000


def suite_whole_body(runs: dict[int, int] | None = None, planners: tuple[str, ...] = (
        "optimal", "astar"), folder: Path = SCENES) -> list[dict[str, Any]]:
    """One row per scene, resolution and planner; ``runs`` maps steps_per_move to how
    many timed runs (after one warm-up plan per planner, which compiles its kernels);
    the 4-section problems run once."""
    if not (folder / "problems.json").is_file():
        return [{"suite": "whole-body", "scene": "-", "note": f"no {folder}/problems.json "
                 "(the scenes ship with the repository, not the package)"}]
    runs = runs or {70: 15, 10: 3}
    rows: list[dict[str, Any]] = []
    for name, file_planners in PROBLEM_FILES.items():
        if (folder / name).is_file():
            rows += _suite_file(load_problems(folder, name), runs if name == "problems.json"
                                else {m: 1 for m in runs},
                                tuple(p for p in planners if p in file_planners), folder)
    return rows


def _suite_file(spec: dict[str, Any], runs: dict[int, int], planners: tuple[str, ...],
                folder: Path) -> list[dict[str, Any]]:
    """The rows of one problem file (:func:`suite_whole_body`)."""
    import resource

    from crplan.errors import NoPath
    from crplan.geometry.body import Body
    from crplan.geometry.environments import build_environment
    from crplan.geometry.scene import Scene
    from crplan.geometry.section import SectionParameters
    from crplan.planners.whole_body import DEFAULT_MAX_EXPANSIONS, plan_whole_body

    rows: list[dict[str, Any]] = []
    warm = False
    for m in spec["steps_per_move"]:
        env = build_environment(spec["environment"], SectionParameters(steps_per_move=m))
        for prob in spec["problems"]:
            body = Body(env, spec["sections"], Scene.load(folder / prob["scene"]))
            _ = body.end_tip_travel  # built now: a per-body table, like the per-stop ones
            start = body.indices_of_steps(prob["start_steps"]).tolist()
            goal = body.indices_of_steps(prob["goal_steps"]).tolist()
            if not warm:  # compile once (the kernels' types do not depend on the scene)
                for planner in planners:
                    plan_whole_body(body, planner, start, goal=goal)
                _warm_anytime(body, start, goal)
                warm = True
            for planner in planners:
                cap = (ASTAR_EXPANSIONS_AT_FINE if planner == "astar" and m < 70
                       else DEFAULT_MAX_EXPANSIONS)
                try:
                    results = [plan_whole_body(body, planner, start, goal=goal,
                                               max_expansions=cap)
                               for _ in range(max(1, runs.get(m, 1)))]
                except NoPath as exc:
                    rows.append({"suite": "whole-body", "scene": prob["scene"],
                                 "steps_per_move": m, "planner": planner, "note": str(exc)})
                    continue
                first, times = results[0], [r.seconds for r in results]
                rows.append({
                    "suite": "whole-body", "scene": prob["scene"], "steps_per_move": m,
                    "states": env.n_points ** spec["sections"], "planner": planner,
                    "F": round(first.fitness, 3), "moves": len(first.states) - 1,
                    "expansions": first.expansions,
                    "clearance_mm": round(first.clearance_mm, 2),
                    "collision_free": first.collision_free, "runs": len(times),
                    "median_ms": round(1000 * statistics.median(times), 2),
                    "sections": spec["sections"]})
                if spec["sections"] > 2:  # (ru_maxrss: KiB on Linux)
                    rows[-1]["peak_rss_mb"] = round(
                        resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024, 1)
            if "optimal" in planners and (m < 70 or spec["sections"] > 2):
                rows.append({"suite": "whole-body", "scene": prob["scene"],
                             "steps_per_move": m, "sections": spec["sections"],
                             **anytime_row(body, start, goal)})
    return rows


#: The anytime row's look at the best path so far (seconds after the plan's start).
ANYTIME_AT_S = 0.1


def anytime_row(body: Any, start: Any, goal: Any) -> dict[str, Any]:
    """``optimal`` with a time limit (anytime, to its end): the time to its first path
    and that path's F, the best F and its bound after :data:`ANYTIME_AT_S`, and the time
    to the proven optimum (one run)."""
    from crplan.planners.whole_body import SearchOptions, plan_whole_body

    r = plan_whole_body(body, "optimal", start, goal=goal,
                        search=SearchOptions(time_limit=3600))
    runs = r.params["anytime"]
    done = [x for x in runs if x["seconds"] <= ANYTIME_AT_S]
    return {"planner": "optimal --time-limit", "first_path_ms": round(
                1000 * runs[0]["seconds"], 2), "first_F": round(runs[0]["cost"], 3),
            f"F_at_{ANYTIME_AT_S:g}s": round(min(x["cost"] for x in done), 3) if done else None,
            f"bound_at_{ANYTIME_AT_S:g}s": done[-1]["inflation"] if done else None,
            "proven_ms": round(1000 * runs[-1]["seconds"], 2), "F": round(r.fitness, 3),
            "searches": len(runs)}


def _warm_anytime(body: Any, start: Any, goal: Any) -> None:
    """Compile what an anytime plan adds (its sparse store's growth included)."""
    import numpy as np

    from crplan.planners import whole_body

    whole_body.plan_whole_body(body, "optimal", start, goal=goal,
                               search=whole_body.SearchOptions(time_limit=3600))
    whole_body._Workspace(64, True).grown(np.zeros((1, 4)), 0,
                                          np.zeros(whole_body.STATUS_FIELDS))
