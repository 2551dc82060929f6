"""Hostile HTTP requests to the local app (issue 14): never a 500, always a JSON error
with one line for a 4xx, nothing recorded from a refused request, the wear invariants
kept. Named regressions for the issue's cases, then hypothesis over the request models'
fields (hostile values of every JSON type, NaN and infinity included, and raw bodies).

schemathesis was not used: it is not among the project's test dependencies; hypothesis
over the pydantic models' fields covers the same request shapes.
"""

from __future__ import annotations

import json

import pytest
from fastapi.testclient import TestClient
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from crplan.wear.store import WearStore
from crplan.web.server import create_app
from tests.hostile.harness import assert_wear_invariants, count, time_limit

SETTINGS = settings(max_examples=40, deadline=None, derandomize=True, database=None,
                    suppress_health_check=list(HealthCheck))


class App:
    """A client on a fresh store (robot ``demo``: Environment 1, 2 sections)."""

    def __init__(self, root) -> None:
        self.db = root / "app.db"
        self.client = TestClient(create_app(self.db), raise_server_exceptions=False)

    def __enter__(self) -> App:
        self.client.__enter__()  # the app's lifespan: its stores close at __exit__
        return self

    def __exit__(self, *exc: object) -> None:
        self.client.__exit__(*exc)

    def content(self):
        with WearStore.open(self.db, readonly=True) as s:
            return s.export()

    def send(self, method: str, url: str, body=None, raw: bytes | None = None,
             content_type: str = "application/json"):
        before = self.content()
        with time_limit():
            if raw is not None:
                r = self.client.request(method, url, content=raw,
                                        headers={"content-type": content_type})
            elif method == "get":
                r = self.client.get(url, params=body)
            else:
                r = self.client.request(method, url, content=json.dumps(body, allow_nan=True),
                                        headers={"content-type": content_type})
        count("http")
        assert r.status_code < 500, (url, body, raw, r.status_code, r.text[:300])
        if r.status_code >= 400:
            error = r.json()["error"]
            assert isinstance(error, str) and "\n" not in error, (url, body, error)
            assert self.content() == before, f"refused {url} {body!r} changed the store"
        self.invariants()
        return r

    def invariants(self) -> None:
        from crplan.app.session import Session

        with WearStore.open(self.db, readonly=True) as s:
            names = [r.name for r in s.robots()]
        for name in names:
            with Session.of_robot(self.db, name, readonly=True) as session:
                assert_wear_invariants(session.robot.store, name, session.environment.sections)


@pytest.fixture
def app(tmp_path):
    with App(tmp_path) as a:
        yield a


GOOD_PLAN = {"robot": "demo", "goal": [3, 14], "weights": [1, 1, 1, 1], "planners": ["astar"]}
LONG = [82, 83] * 100_001

REGRESSIONS = {
    "plan-text-plain": ("post", "/api/plan", None, b"robot=demo", "text/plain", 422),
    "plan-not-json": ("post", "/api/plan", None, b"{not json", "application/json", 422),
    "plan-binary": ("post", "/api/plan", None, b"\xff\xfe\x00", "application/json", 400),
    "plan-nan-literal": ("post", "/api/plan", None,
                         b'{"robot": "demo", "goal": [3, 14], "weights": [NaN, 1, 1, 1]}',
                         "application/json", 422),
    "plan-weights-1e308-ga": ("post", "/api/plan", {**GOOD_PLAN, "weights": [1e308, 1, 1, 1],
                                                    "planners": ["ga"]}, None, None, 422),
    "plan-weights-zero": ("post", "/api/plan", {**GOOD_PLAN, "weights": [0, 0, 0, 0]},
                          None, None, 400),
    "plan-weights-negative": ("post", "/api/plan", {**GOOD_PLAN, "weights": [-1, 1, 1, 1]},
                              None, None, 422),
    "plan-seed-negative": ("post", "/api/plan", {**GOOD_PLAN, "seed": -1}, None, None, 422),
    "plan-seed-huge": ("post", "/api/plan", {**GOOD_PLAN, "seed": 2**70}, None, None, 422),
    "plan-goal-huge": ("post", "/api/plan", {**GOOD_PLAN, "goal": [10**30, 1]}, None, None,
                       422),
    "plan-goal-float": ("post", "/api/plan", {**GOOD_PLAN, "goal": [3.5, 14]}, None, None,
                        422),
    "plan-robot-unknown": ("post", "/api/plan", {**GOOD_PLAN, "robot": "ghost"}, None, None,
                           400),
    "plan-robot-nul": ("post", "/api/plan", {**GOOD_PLAN, "robot": "a\x00b"}, None, None, 422),
    "plan-planner-unknown": ("post", "/api/plan", {**GOOD_PLAN, "planners": ["pareto"]}, None,
                             None, 400),
    "execute-nan-fitness": ("post", "/api/execute", None,
                            b'{"robot": "demo", "planner": "optimal", "paths": [[82, 83], [82]],'
                            b' "weights": [1, 1, 1, 1], "fitness": NaN}', "application/json",
                            422),
    "execute-nan-weights": ("post", "/api/execute", None,
                            b'{"robot": "demo", "planner": "optimal", "paths": [[82, 83], [82]],'
                            b' "weights": [NaN, 1, 1, 1]}', "application/json", 422),
    "execute-negative-weights": ("post", "/api/execute",
                                 {"robot": "demo", "planner": "optimal",
                                  "paths": [[82, 83], [82]], "weights": [-1, 1, 1, 1]},
                                 None, None, 422),
    "execute-long-path": ("post", "/api/execute",
                          {"robot": "demo", "planner": "optimal", "paths": [LONG, [82]],
                           "weights": [1, 1, 1, 1]}, None, None, 422),
    "execute-path-over-points": ("post", "/api/execute",
                                 {"robot": "demo", "planner": "optimal",
                                  "paths": [[82, 83] * 100, [82]], "weights": [1, 1, 1, 1]},
                                 None, None, 400),
    "execute-not-neighbours": ("post", "/api/execute",
                               {"robot": "demo", "planner": "optimal", "paths": [[82, 3], [82]],
                                "weights": [1, 1, 1, 1]}, None, None, 400),
    "execute-wrong-start": ("post", "/api/execute",
                            {"robot": "demo", "planner": "optimal", "paths": [[50], [82]],
                             "weights": [1, 1, 1, 1]}, None, None, 400),
    "execute-index-out": ("post", "/api/execute",
                          {"robot": "demo", "planner": "optimal", "paths": [[82, 999], [82]],
                           "weights": [1, 1, 1, 1]}, None, None, 400),
    "execute-unknown-plan-id": ("post", "/api/execute", {"robot": "demo", "plan_id": "abc"},
                                None, None, 400),
    "execute-plan-id-and-paths": ("post", "/api/execute",
                                  {"robot": "demo", "plan_id": "abc", "planner": "optimal",
                                   "paths": [[82], [82]], "weights": [1, 1, 1, 1]}, None, None,
                                  422),
    "robot-name-traversal": ("post", "/api/robots",
                             {"name": "../../etc/passwd", "env": 1, "sections": 2}, None, None,
                             422),
    "robot-name-html": ("post", "/api/robots",
                        {"name": "<img src=x onerror=alert(1)>", "env": 1, "sections": 2},
                        None, None, 422),
    "robot-name-blank": ("post", "/api/robots", {"name": " ", "env": 1, "sections": 2}, None,
                         None, 422),
    "robot-name-nul": ("post", "/api/robots", {"name": "a\x00", "env": 1, "sections": 2},
                       None, None, 422),
    "robot-duplicate": ("post", "/api/robots", {"name": "demo", "env": 1, "sections": 2},
                        None, None, 400),
    "robot-env-long": ("post", "/api/robots", {"name": "x", "env": "9" * 5000, "sections": 2},
                       None, None, 422),
    "view-unknown-robot": ("get", "/api/view", {"robot_name": "ghost"}, None, None, 400),
    "view-nul-robot": ("get", "/api/view", {"robot_name": "a\x00"}, None, None, 400),
    "ahp-1e400": ("post", "/api/ahp", None, b'{"judgements": {"distance:motor": 1e400}}',
                  "application/json", 422),
    "ahp-infinity": ("post", "/api/ahp", None, b'{"judgements": {"distance:motor": Infinity}}',
                     "application/json", 422),
    "ahp-zero": ("post", "/api/ahp", {"judgements": {"distance:motor": 0}}, None, None, 400),
}


@pytest.mark.parametrize("name", list(REGRESSIONS))
def test_named_bad_requests(app, name):
    method, url, body, raw, content_type, status = REGRESSIONS[name]
    r = app.send(method, url, body, raw, content_type or "application/json")
    assert r.status_code == status, (name, r.status_code, r.text[:300])


def test_execute_by_plan_id_only_what_the_server_planned(app):
    plans = app.send("post", "/api/plan", GOOD_PLAN).json()["plans"]
    plan_id = plans[0]["plan_id"]
    r = app.send("post", "/api/execute", {"robot": "demo", "plan_id": plan_id})
    assert r.status_code == 200 and r.json()["pose"] == [3, 14]
    again = app.send("post", "/api/execute", {"robot": "demo", "plan_id": plan_id})
    assert again.status_code == 400 and "plan again" in again.json()["error"]
    with WearStore.open(app.db, readonly=True) as s:
        assert s.move_count("demo") == 1
        move = s.moves("demo")[0]
    assert move["planner"] == "astar" and move["fitness"] == pytest.approx(plans[0]["fitness"])


def test_client_paths_are_scored_by_the_server(app):
    r = app.send("post", "/api/execute", {"robot": "demo", "planner": "optimal",
                                          "paths": [[82, 83], [82]], "weights": [1, 1, 1, 1],
                                          "fitness": -1e300})
    assert r.status_code == 200
    with WearStore.open(app.db, readonly=True) as s:
        assert s.moves("demo")[0]["fitness"] > 0


# ----------------------------------------------------------------- hypothesis
ANY = st.one_of(
    st.none(), st.booleans(), st.integers(-(2**70), 2**70),
    st.floats(allow_nan=True, allow_infinity=True), st.text(max_size=30),
    st.sampled_from(["demo", "ghost", "../x", "<script>", "", " ", "a\x00b", "astar", "ga"]),
    st.lists(st.integers(-5, 200), max_size=5))
INDEXES = st.lists(st.one_of(st.integers(-5, 170), st.integers(2**31, 2**64), ANY),
                   max_size=4)
WEIGHTS = st.one_of(ANY, st.lists(st.one_of(st.floats(-1, 1e12), st.just(float("nan")),
                                            st.just(1e308), st.just(0.0), ANY), max_size=5))
JUDGE = st.one_of(ANY, st.dictionaries(
    st.sampled_from(["distance:motor", "motor:accuracy", "distance-motor", "x:y", "",
                     "distance:distance", "motor:distance"]),
    st.one_of(st.floats(allow_nan=True), st.integers(-10, 10), st.text(max_size=5)),
    max_size=4))


def fields(base: dict, pools: dict) -> st.SearchStrategy[dict]:
    """``base`` with some fields replaced from ``pools``, some dropped, maybe an extra."""
    @st.composite
    def make(draw):
        body = dict(base)
        for key in draw(st.lists(st.sampled_from(sorted(pools)), unique=True, max_size=3)):
            body[key] = draw(pools[key])
        for key in draw(st.lists(st.sampled_from(sorted(base) or ["x"]), unique=True,
                                 max_size=1)):
            body.pop(key, None)
        if draw(st.booleans()) and draw(st.booleans()):
            body["extra"] = 1
        return body
    return make()


PLAN_BODIES = fields(GOOD_PLAN, {
    "robot": ANY, "goal": st.one_of(INDEXES, ANY), "weights": WEIGHTS, "judgements": JUDGE,
    "planners": st.one_of(ANY, st.lists(st.sampled_from(["ga", "astar", "optimal", "pareto",
                                                          "", "x" * 100]), max_size=4)),
    "seed": st.one_of(ANY, st.integers(-(2**64), 2**64))})
EXECUTE_BODIES = fields(
    {"robot": "demo", "planner": "optimal", "paths": [[82, 83], [82]], "weights": [1, 1, 1, 1]},
    {"robot": ANY, "planner": ANY, "weights": WEIGHTS, "fitness": ANY,
     "plan_id": st.one_of(ANY, st.text(max_size=80)),
     "paths": st.one_of(ANY, st.lists(INDEXES, max_size=3),
                        st.just([[82, 83, 84], [82, 83]]), st.just([[82], [82], [82]]))})
AHP_BODIES = fields({"judgements": {"distance:motor": 3}},
                    {"judgements": JUDGE, "allow_inconsistent": ANY})
ROBOT_BODIES = fields({"name": "arm2", "env": 1, "sections": 2},
                      {"name": st.one_of(ANY, st.text(max_size=70)), "env": ANY,
                       "sections": ANY})


@pytest.mark.parametrize("url,bodies", [
    ("/api/plan", PLAN_BODIES), ("/api/execute", EXECUTE_BODIES), ("/api/ahp", AHP_BODIES),
    ("/api/robots", ROBOT_BODIES)], ids=["plan", "execute", "ahp", "robots"])
def test_request_fields(tmp_path, url, bodies):
    with App(tmp_path) as app:  # one app for all examples: what they record accumulates

        @SETTINGS
        @given(body=bodies)
        def case(body):
            app.send("post", url, body)

        case()


def test_raw_bodies(tmp_path):
    with App(tmp_path) as app:

        @settings(max_examples=20, deadline=None, derandomize=True, database=None,
                  suppress_health_check=list(HealthCheck))
        @given(raw=st.one_of(st.binary(max_size=60), st.text(max_size=60).map(str.encode)),
               url=st.sampled_from(["/api/plan", "/api/execute", "/api/ahp", "/api/robots"]),
               content_type=st.sampled_from(["application/json", "text/plain", "",
                                             "multipart/form-data"]))
        def case(raw, url, content_type):
            app.send("post", url, raw=raw, content_type=content_type)

        case()


def test_view_and_other_routes(tmp_path):
    with App(tmp_path) as app:

        @SETTINGS
        @given(name=st.one_of(st.text(max_size=200), st.sampled_from(
                   ["demo", "ghost", "../../etc/passwd", "<script>", "a" * 5000, "%00"])),
               route=st.sampled_from([("get", "/api/view"), ("get", "/api/robots"),
                                      ("get", "/api/nope"), ("delete", "/api/robots"),
                                      ("put", "/api/plan")]))
        def case(name, route):
            method, url = route
            app.send(method, url, {"robot_name": name} if method == "get" else {"x": name})

        case()
