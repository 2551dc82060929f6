import pytest

from crplan.app.session import EnvironmentSpec, Fleet, PlanQuery, Session
from crplan.errors import CrplanError, ParameterError, WearStoreError
from crplan.geometry.environments import build_environment
from crplan.geometry.global_environment import GlobalEnvironment
from crplan.planners import make_planner
from crplan.planners.robot_plan import plan_robot


def _same(a, b):
    assert [s.path for s in a.sections] == [s.path for s in b.sections]
    assert a.fitness == b.fitness and a.weights == b.weights


def test_a_bare_session_plans_as_plan_robot_does():
    """On the motor states, as a robot is planned (issue 25: one truth for plans with and
    without a store)."""
    from crplan.geometry.motor_states import motor_state_environment

    genv = GlobalEnvironment.uniform(motor_state_environment(build_environment(1)), 2)
    direct = plan_robot(genv, make_planner("ga"), (50, 47), (3, 14), [0.45, 0.05, 0.05, 0.45],
                        seed=3)
    with Session.open(environment=EnvironmentSpec("1", sections=2)) as s:
        assert s.start == (82, 82)
        via = s.plan(PlanQuery("ga", start=(50, 47), goal=(3, 14),
                               weights=[0.45, 0.05, 0.05, 0.45], seed=3))
    _same(via, direct)


def test_a_goal_point_and_planner_parameters():
    with Session.open(environment=EnvironmentSpec(2, sections=2)) as s:
        r = s.plan(PlanQuery("ga", params={"population": 20}, goal_point=(100, 50, 150)))
    assert r.params["population"] == 20 and r.goal_point == [100, 50, 150]
    assert r.tip_error is not None


def test_criteria_by_name():
    with Session.open(environment=EnvironmentSpec(1, sections=2)) as s:
        r = s.plan(PlanQuery("optimal", start=(50, 47), goal=(3, 14), weights=[1, 1],
                             criteria=("distance", "accuracy")))
        default = s.plan(PlanQuery("optimal", start=(50, 47), goal=(3, 14), weights=[1, 0, 0, 1]))
        with pytest.raises(ParameterError, match="expected 2 finite numbers"):
            s.plan(PlanQuery("optimal", goal=(3, 14), weights=[1, 0, 0, 1],
                             criteria=("distance", "accuracy")))
    assert set(r.sections[0].criteria) == {"distance", "accuracy"}
    assert r.fitness == pytest.approx(default.fitness)


def test_a_robot_session_plans_executes_and_records(tmp_path):
    db = tmp_path / "fleet.db"
    fleet = Fleet.create(db)
    fleet.add_robot("arm", EnvironmentSpec(2, sections=2))
    assert [(r.name, r.environment, r.sections, r.pose) for r in fleet.robots()] == [
        ("arm", 2, 2, (30, 30))]
    with Session.open(db, "arm") as s:
        r = s.plan(PlanQuery("optimal", goal=(40, 20)))
        assert r.sections[0].path[0] == 30
        assert s.execute(r) == 1
        assert s.start == (40, 20)
        with pytest.raises(ParameterError, match=r"start \[30, 30\] differs from robot 'arm'"):
            s.plan(PlanQuery("optimal", start=(30, 30), goal=(31, 31)))
        back = [list(reversed(p)) for p in (sec.path for sec in r.sections)]
        assert s.record("manual", back, [1, 1, 1, 1]) == 2
        assert s.start == (30, 30)
        assert int(s.motor_steps().sum()) == 2 * sum(70 * (len(p) - 1) for p in back)
        assert sum(int(t.sum()) for t in s.segment_traversals()) == 2 * sum(
            len(p) - 1 for p in back)


def test_sessions_refuse_what_they_cannot_do(tmp_path):
    with pytest.raises(ParameterError, match="give both or neither"):
        Session.open(db=tmp_path / "x.db")
    with pytest.raises(WearStoreError):
        Session.open(tmp_path / "missing.db", "arm")
    Fleet.create(tmp_path / "f.db")
    with pytest.raises(WearStoreError, match="robot 'ghost'"):
        Fleet(tmp_path / "f.db").session("ghost")
    with Session.open(environment=EnvironmentSpec(1)) as s, pytest.raises(
            ParameterError, match="no wear store"):
        s.record("manual", [[82]], [1, 1, 1, 1])


@pytest.mark.parametrize("spec,needle", [
    (EnvironmentSpec(3), "environment 3: expected one of 1 (two-stage), 2 (diamond)"),
    (EnvironmentSpec(1, sections=0), "sections 0"),
    (EnvironmentSpec(1, sections=2, composition="stack"), "composition 'stack'"),
])
def test_bad_environments_are_one_line_errors(tmp_path, spec, needle):
    with pytest.raises(CrplanError) as info:
        Fleet(tmp_path / "f.db").add_robot("r", spec)
    assert needle in str(info.value) and "\n" not in str(info.value)
    assert not (tmp_path / "f.db").exists()  # checked before the store is created
