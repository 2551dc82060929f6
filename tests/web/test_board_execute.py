"""The web app's Execute with a board: the CLI's one execution path (intent log, the
encoders recorded), the board's pose beside the store's, no execute while they
disagree; without a board a dry run that says so."""

from __future__ import annotations

import pytest
from fastapi.testclient import TestClient

from crplan.robot import Robot
from crplan.wear import intent_log
from crplan.wear.store import Move, WearStore
from crplan.web.server import create_app


@pytest.fixture
def app(tmp_path):
    db = tmp_path / "app.db"
    with TestClient(create_app(db, board="sim://?seed=3"),
                    raise_server_exceptions=False) as client:
        yield client, db


def _plans(client, goal):
    r = client.post("/api/plan", json={"robot": "demo", "goal": goal,
                                       "weights": [1, 1, 1, 1]})
    assert r.status_code == 200, r.text
    return {p["planner"]: p for p in r.json()["plans"]}


def test_execute_drives_the_board_and_records_its_encoders(app):
    client, db = app
    plans = _plans(client, [3, 14])
    r = client.post("/api/execute", json={"robot": "demo", "plan_id": plans["optimal"]["plan_id"]})
    assert r.status_code == 409 and "not homed" in r.json()["error"]  # the board refuses
    with WearStore.open(db, readonly=True) as store:
        assert store.move_count("demo") == 0  # a refusal records nothing
    assert client.post("/api/home", json={}).json() == {"homed": True}
    plans = _plans(client, [3, 14])
    r = client.post("/api/execute", json={"robot": "demo", "plan_id": plans["optimal"]["plan_id"]})
    assert r.status_code == 200, r.text
    out = r.json()
    assert out["dry_run"] is False and out["pose"] == [3, 14]
    assert out["message"].startswith("executed optimal") and not out["execution"]["aborted"]
    live = client.get("/api/live", params={"robot_name": "demo"}).json()
    assert live["in_sync"] and live["encoders"] == live["recorded_positions"]
    # point 3 is motor 1 first (-3, 4) activations, point 14 (-2, 5): 70 steps each
    assert live["encoders"] == [[-210, 280], [-140, 350]]
    with WearStore.open(db, readonly=True) as store:
        (move,) = store.moves("demo")
        assert move["params"]["measured"] is True and "dry_run" not in move["params"]
        assert [i["state"] for i in intent_log.intents(store, "demo")] == ["done"]


def test_no_execute_while_the_board_and_the_store_disagree(app):
    client, db = app
    client.post("/api/home", json={})
    with WearStore.open(db) as store:  # a move recorded that the board never made
        store.execute("demo", Robot(store, "demo").environment.sections,
                      Move(paths=[[82, 81], [82]]))
    live = client.get("/api/live", params={"robot_name": "demo"}).json()
    assert not live["in_sync"] and "differ from the recorded" in live["mismatch"]
    plans = _plans(client, [3, 14])
    r = client.post("/api/execute", json={"robot": "demo", "plan_id": plans["optimal"]["plan_id"]})
    assert r.status_code == 409 and "crplan robot sync" in r.json()["error"]


def test_a_plan_that_stops_short_is_not_executed(app):
    client, db = app
    client.post("/api/home", json={})
    for seed in range(1, 40):  # the paper's GA stops short of some goals
        r = client.post("/api/plan", json={"robot": "demo", "goal": [150, 10], "seed": seed,
                                           "weights": [1, 1, 1, 1], "planners": ["ga"]})
        (ga,) = r.json()["plans"]
        if not ga["reached"]:
            break
    else:
        pytest.fail("no GA plan stopped short in 39 seeds")
    r = client.post("/api/execute", json={"robot": "demo", "plan_id": ga["plan_id"]})
    assert r.status_code == 400 and "stops short" in r.json()["error"]


def test_without_a_board_execute_is_a_dry_run_and_says_so(tmp_path):
    with TestClient(create_app(tmp_path / "app.db"), raise_server_exceptions=False) as client:
        plans = _plans(client, [3, 14])
        r = client.post("/api/execute", json={"robot": "demo",
                                              "plan_id": plans["optimal"]["plan_id"]})
        assert r.status_code == 200
        assert r.json()["dry_run"] is True and "dry run" in r.json()["message"]
        assert client.get("/api/live").json() == {"connected": False}
    with WearStore.open(tmp_path / "app.db", readonly=True) as store:
        (move,) = store.moves("demo")
        assert move["params"]["dry_run"] is True
