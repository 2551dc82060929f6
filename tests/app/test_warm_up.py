"""Session.warm_up: the start-up paid apart from the plan, once per planner, changing
nothing of the plan."""

from __future__ import annotations

import pytest

from crplan.app.session import EnvironmentSpec, PlanQuery, Session


@pytest.mark.parametrize("query", [
    PlanQuery("astar", start=(50, 47), goal=(3, 14)),
    PlanQuery("ga", start=(50, 47), goal=(3, 14), seed=4),
    PlanQuery("astar", goal_point=(100, 50, 150)),
])
def test_a_warmed_up_plan_is_the_plan(query):
    with Session.open(environment=EnvironmentSpec(1, sections=2)) as cold:
        plain = cold.plan(query)
    with Session.open(environment=EnvironmentSpec(1, sections=2)) as s:
        assert s.warm_up(query) > 0
        assert s.warm_up(query) == 0.0  # once per planner and parameters
        warmed = s.plan(query)
    assert [sec.path for sec in warmed.sections] == [sec.path for sec in plain.sections]
    assert warmed.fitness == plain.fitness


def test_a_robots_warm_up_records_nothing(tmp_path):
    from crplan.app.session import Fleet
    from crplan.wear.store import WearStore

    db = tmp_path / "w.db"
    Fleet.create(db).add_robot("r", EnvironmentSpec(1, sections=2))
    with Session.of_robot(db, "r") as s:
        s.warm_up(PlanQuery("astar", goal=(3, 14)))
    with WearStore.open(db, readonly=True) as store:
        assert store.move_count("r") == 0 and store.robot("r").pose == (82, 82)
