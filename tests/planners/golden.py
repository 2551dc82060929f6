"""Regression oracle: every planner's path, F, expansions and evaluations on fixed cases.

``tests/data/golden_plans.json`` was written by :func:`run_cases` on the code before the
architecture refactor (commit dd91e78); ``test_golden.py`` checks that today's code gives
the very same results. Regenerate only for a deliberate change of an algorithm:
``python -m tests.planners.golden``.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from crplan.decision.ahp import preset_weights
from crplan.decision.criteria import SectionWear
from crplan.decision.objective import MultiFitness
from crplan.geometry.environments import build_environment
from crplan.geometry.section import SectionParameters
from crplan.planners import make_planner

GOLDEN = Path(__file__).parent.parent / "data" / "golden_plans.json"
#: (environment, steps per move, pairs): the paper's resolution, a middle one, and one
#: large enough for the search layout and the chain search (Environment 1 at m = 5)
RESOLUTIONS = ((1, 70, 12), (2, 70, 12), (1, 7, 8), (2, 7, 8), (1, 5, 6), (2, 5, 6))
EXACT = ("astar", "optimal")
SMALL_ONLY = ("ga", "optimal-relaxed", "pareto", "ga-waypoints", "wear-spreading")


def _planners(m: int) -> list[tuple[str, dict[str, Any]]]:
    out: list[tuple[str, dict[str, Any]]] = [(n, {}) for n in EXACT]
    out += [(n, {"compiled": False}) for n in EXACT]
    if m >= 7:
        out += [(n, {}) for n in SMALL_ONLY]
    return out


def run_cases() -> list[dict[str, Any]]:
    rows = []
    for kind, m, pairs in RESOLUTIONS:
        env = build_environment(kind, SectionParameters(steps_per_move=m))
        rng = np.random.default_rng([kind, m])
        for k in range(pairs):
            s, g = (int(x) for x in rng.integers(env.n_points, size=2))
            combination = int(rng.integers(1, 16))
            wear = None
            if k % 2 == 1:
                wear = SectionWear.from_counts(rng.integers(0, 900, 2), 400.0,
                                               rng.integers(0, 40, env.n_edges))
            obj = MultiFitness(env, preset_weights(combination), env.points[g], wear=wear)
            for name, params in _planners(m):
                if name == "pareto" and env.n_points > 2000:
                    continue
                search = make_planner(name, **params).plan_section(
                    obj, s, g, np.random.default_rng(k))
                rows.append({
                    "environment": kind, "steps_per_move": m, "start": s, "goal": g,
                    "combination": combination, "wear": wear is not None, "planner": name,
                    "params": params, "path": [int(x) for x in search.path],
                    "fitness": float(obj.evaluate(search.path).fitness),
                    "expansions": int(search.expansions),
                    "evaluations": int(search.evaluations),
                    "alternatives": [[int(x) for x in p] for p in search.alternatives],
                })
    return rows


if __name__ == "__main__":  # pragma: no cover
    GOLDEN.write_text(json.dumps(run_cases(), indent=0))
    print(f"wrote {GOLDEN}")
