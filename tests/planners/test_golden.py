"""Every planner gives today's results: the same paths, F, expansions and evaluations as
the code before the architecture refactor (see :mod:`tests.planners.golden`)."""

import json
from collections import defaultdict

import pytest

from tests.planners.golden import GOLDEN, run_cases

_KEYS = ("path", "expansions", "evaluations", "alternatives")
#: Planners whose search changed on purpose: ``wear-spreading`` runs the exact engine on
#: its criterion (an admissible heuristic) instead of a plain Dijkstra, so it expands
#: fewer points. Its paths are the same on these cases; where two paths tie exactly it
#: may take the other one (seen in long lifetimes: docs/decisions.md).
_NEW_SEARCH = {"wear-spreading": ("expansions",)}


@pytest.fixture(scope="module")
def now():
    return run_cases()


def test_golden_cases_cover_every_planner_and_both_environments(now):
    seen = defaultdict(set)
    for row in now:
        seen[row["planner"]].add(row["environment"])
    assert set(seen) == {"astar", "optimal", "ga", "optimal-relaxed", "pareto",
                         "ga-waypoints", "wear-spreading"}
    assert all(envs == {1, 2} for envs in seen.values())


def test_every_planner_gives_the_recorded_results(now):
    recorded = json.loads(GOLDEN.read_text())
    assert len(now) == len(recorded)
    for old, new in zip(recorded, now):
        case = {k: old[k] for k in ("environment", "steps_per_move", "start", "goal",
                                    "combination", "wear", "planner", "params")}
        assert {k: new[k] for k in case} == case
        assert new["fitness"] == pytest.approx(old["fitness"], rel=1e-12, abs=1e-9), case
        for key in _KEYS:
            if key not in _NEW_SEARCH.get(old["planner"], ()):
                assert new[key] == old[key], (key, case)
