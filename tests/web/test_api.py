import pytest
from fastapi.testclient import TestClient

from crplan.web.server import create_app


@pytest.fixture
def client(tmp_path):
    with TestClient(create_app(tmp_path / "app.db"), raise_server_exceptions=False) as c:
        yield c


def test_happy_path(client):
    robots = client.get("/api/robots").json()["robots"]
    assert robots[0]["name"] == "demo" and robots[0]["pose"] == [82, 82]
    view = client.get("/api/view", params={"robot_name": "demo"}).json()
    # a robot's sections are its motor states: Environment 1's 165 points, 16 of them
    # held two ways (crplan.geometry.motor_states)
    assert view["points"] == [181, 181] and view["total_traversals"] == 0
    w = client.post("/api/ahp", json={"judgements": {"distance:motor": 3}}).json()
    assert w["weights"][0] > w["weights"][1] and w["consistent"]
    plans = client.post("/api/plan", json={"robot": "demo", "goal": [3, 14],
                                           "weights": [1, 1, 1, 1]}).json()["plans"]
    assert [p["planner"] for p in plans] == ["ga", "astar", "optimal"]
    opt = plans[2]
    r = client.post("/api/execute", json={"robot": "demo", "planner": "optimal",
                                          "paths": opt["paths"], "weights": [1, 1, 1, 1],
                                          "fitness": opt["fitness"]})
    assert r.status_code == 200 and r.json()["pose"] == [3, 14]
    after = client.get("/api/view", params={"robot_name": "demo"}).json()
    assert after["total_traversals"] == sum(len(p) - 1 for p in opt["paths"])


BAD = [
    ("post", "/api/ahp", "not json at all", 422),
    ("post", "/api/ahp", {"judgements": {"distance:motor": 9, "motor:mechanical": 9,
                                         "mechanical:distance": 9}}, 400),  # inconsistent
    ("post", "/api/ahp", {"judgements": {"distance:speed": 3}}, 400),
    ("post", "/api/ahp", {"judgements": {"distance-motor": 3}}, 400),
    ("post", "/api/ahp", {"judgements": {"distance:motor": -1}}, 400),
    ("post", "/api/ahp", {"judgements": {"distance:motor": "lots"}}, 422),
    ("post", "/api/ahp", {"judgements": {}, "extra": 1}, 422),
    ("post", "/api/plan", {"robot": "demo", "goal": [3, 999]}, 400),
    ("post", "/api/plan", {"robot": "demo", "goal": [3]}, 400),
    ("post", "/api/plan", {"robot": "ghost", "goal": [3, 14]}, 400),
    ("post", "/api/plan", {"robot": "demo", "goal": [3, 14], "planners": ["dfs"]}, 400),
    ("post", "/api/plan", {"robot": "demo", "goal": [3, 14], "weights": [1, 1]}, 400),
    ("post", "/api/plan", {"robot": "demo"}, 422),
    ("post", "/api/execute", {"robot": "demo", "planner": "optimal", "paths": [[82, 3], [82]],
                              "weights": [1, 1, 1, 1]}, 400),  # not neighbours
    ("post", "/api/execute", {"robot": "demo", "planner": "optimal", "paths": [[50], [47]],
                              "weights": [1, 1, 1, 1]}, 400),  # not the pose
    ("post", "/api/execute", {"robot": "demo", "planner": "optimal", "paths": [[82]],
                              "weights": [1, 1, 1]}, 422),
    ("post", "/api/robots", {"name": "", "env": 1, "sections": 2}, 422),
    ("post", "/api/robots", {"name": "demo", "env": 1, "sections": 2}, 400),  # exists
    ("post", "/api/robots", {"name": "r2", "env": 3, "sections": 2}, 422),
    ("get", "/api/view?robot_name=ghost", None, 400),
]


@pytest.mark.parametrize("method,path,body,status", BAD)
def test_bad_requests_are_4xx_with_a_message(client, method, path, body, status):
    before = client.get("/api/view", params={"robot_name": "demo"}).json()
    if method == "get":
        r = client.get(path)
    elif isinstance(body, str):
        r = client.post(path, content=body, headers={"Content-Type": "application/json"})
    else:
        r = client.post(path, json=body)
    assert r.status_code == status, r.text
    assert r.json()["error"]
    after = client.get("/api/view", params={"robot_name": "demo"}).json()
    assert after["pose"] == before["pose"]
    assert after["total_traversals"] == before["total_traversals"]
