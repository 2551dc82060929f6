"""Hostile values through the Python API (issue 14): the application layer and the wear
store raise a :class:`~crplan.errors.CrplanError` with a one-line message, or succeed;
never another exception. A refused move changes nothing; non-finite numbers never
enter the store."""

from __future__ import annotations

import math

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from crplan.app import validate
from crplan.app.session import EnvironmentSpec, PlanQuery, Session
from crplan.app.weights import resolve_weights
from crplan.errors import CrplanError
from crplan.geometry.section import SectionParameters
from crplan.wear.store import Move, WearStore
from tests.hostile.harness import assert_wear_invariants, count, time_limit

SETTINGS = settings(max_examples=30, deadline=None, derandomize=True, database=None,
                    suppress_health_check=list(HealthCheck))

ANY = st.one_of(
    st.none(), st.booleans(), st.integers(-(2**70), 2**70),
    st.floats(allow_nan=True, allow_infinity=True), st.text(max_size=20),
    st.lists(st.one_of(st.integers(-5, 200), st.floats(allow_nan=True)), max_size=5),
    st.dictionaries(st.text(max_size=5), st.integers(), max_size=2))


def refused_or_done(call, *args, **kwargs):
    """``call`` returns or raises a CrplanError with a one-line message."""
    count("api")
    with time_limit():
        try:
            return call(*args, **kwargs)
        except CrplanError as exc:
            assert "\n" not in str(exc), str(exc)
            return exc


@SETTINGS
@given(preset=st.one_of(st.none(), ANY), weights=st.one_of(st.none(), ANY),
       judgements=st.one_of(st.none(), ANY, st.lists(st.sampled_from(
           ["distance:motor=3", "distance:motor=1e400", "x=y", "distance:motor=0",
            "motor:distance=1/9", "a:b:c=1"]), max_size=3)))
def test_weights(preset, weights, judgements):
    out = refused_or_done(resolve_weights, preset=preset, weights=weights,
                          judgements=judgements)
    if isinstance(out, list):
        assert all(math.isfinite(w) and w >= 0 for w in out) and any(out)


@SETTINGS
@given(kind=st.one_of(st.sampled_from([1, 2, "1", "2"]), ANY),
       sections=st.one_of(st.integers(0, 3), ANY),
       composition=st.one_of(st.sampled_from(["translate", "rotate"]), ANY),
       steps=st.one_of(st.sampled_from([70, 35]), ANY))
def test_environment_specs(kind, sections, composition, steps):
    def build():
        section = SectionParameters(steps_per_move=steps)
        return EnvironmentSpec(kind, sections=sections, composition=composition,
                               section=section).build()

    refused_or_done(build)


@pytest.fixture(scope="module")
def session():
    with Session.open(environment=EnvironmentSpec(1, sections=2)) as s:
        yield s


def test_plan_queries(session):
    @SETTINGS
    @given(planner=st.one_of(st.sampled_from(["astar", "optimal", "ga"]), ANY),
           goal=st.one_of(st.sampled_from([(3, 14), [50, 47]]), ANY),
           goal_point=st.one_of(st.none(), st.just([0, 50, 250]), ANY),
           weights=st.one_of(st.none(), st.just([1, 1, 1, 1]), ANY),
           seed=st.one_of(st.just(1), ANY),
           candidates=st.one_of(st.just(5), ANY),
           params=st.one_of(st.just({}), ANY, st.dictionaries(
               st.sampled_from(["generations", "population", "repair_to_goal", "x", "",
                                "max_genes"]), ANY, max_size=2)))
    def case(planner, goal, goal_point, weights, seed, candidates, params):
        query = PlanQuery(planner=planner, params=params, goal=goal, goal_point=goal_point,
                          weights=weights, seed=seed, candidates=candidates)
        refused_or_done(session.plan, query)

    case()


def test_moves_into_the_store(tmp_path, env2):
    db = tmp_path / "f.db"
    with WearStore.create(db) as store:
        store.add_robot("r", env2, sections=2)
        store.execute("r", [env2, env2], Move(paths=[[30, 31], [30, 20]], planner="x",
                                               weights=[1, 1, 1, 1], fitness=1.0))

        @SETTINGS
        @given(paths=st.one_of(ANY, st.lists(st.lists(st.integers(-3, 70), max_size=4),
                                             max_size=3)),
               weights=st.one_of(st.none(), ANY), fitness=st.one_of(st.just(0.0), ANY),
               criteria=st.one_of(st.none(), st.dictionaries(
                   st.text(max_size=4), st.floats(allow_nan=True), max_size=2)),
               planner=st.one_of(st.just("x"), ANY), params=st.one_of(st.none(), st.dictionaries(
                   st.text(max_size=4), st.floats(allow_nan=True), max_size=2)))
        def case(paths, weights, fitness, criteria, planner, params):
            before = store.export()
            move = Move(paths=paths, planner=planner, params=params, weights=weights,
                        criteria=criteria, fitness=fitness)
            out = refused_or_done(store.execute, "r", [env2, env2], move)
            if isinstance(out, Exception):
                assert store.export() == before
            assert_wear_invariants(store, "r", [env2, env2])
            for m in store.moves("r"):
                assert math.isfinite(m["fitness"])
                assert all(math.isfinite(v) for v in m["criteria"].values())

        case()


@SETTINGS
@given(value=ANY, low=st.integers(-3, 3))
def test_validators(value, low):
    refused_or_done(validate.check_count, "n", value, low, 100)
    refused_or_done(validate.check_seed, value)
    refused_or_done(validate.check_point, value)
    refused_or_done(validate.check_robot_name, value)
    refused_or_done(validate.parse_bool, "flag", value)
    refused_or_done(validate.check_planner_params, "ga", {"population": value})
    refused_or_done(validate.check_planner_params, "wear-spreading", {"max_detour": value})


def test_relaxed_optimal_memory_is_estimated_before_it_starts():
    from types import SimpleNamespace

    fine = SimpleNamespace(sections=[SimpleNamespace(n_points=165)] * 2)
    m1 = SimpleNamespace(sections=[SimpleNamespace(n_points=977_205)] * 2)  # Env 1, m = 1
    validate.check_planner_memory("optimal-relaxed", {"max_genes": 1000}, fine)
    validate.check_planner_memory("optimal-relaxed", {"max_genes": 13}, m1)
    with pytest.raises(CrplanError, match="about 3.7 GiB"):
        validate.check_planner_memory("optimal-relaxed", {"max_genes": 1000}, m1)
