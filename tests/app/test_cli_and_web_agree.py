"""The CLI and the web server turn the same judgements into the same weights."""

import json

import pytest
from fastapi.testclient import TestClient

from crplan.cli.main import main
from crplan.web.server import create_app

CASES = [
    {"distance:motor": 3},
    {"distance:motor": 3, "distance:mechanical": 5, "motor:accuracy": 0.5},
    {"accuracy:distance": 2, "mechanical:motor": 4, "accuracy:motor": 3},
]


@pytest.fixture(scope="module")
def client(tmp_path_factory):
    db = tmp_path_factory.mktemp("web") / "app.db"
    with TestClient(create_app(db), raise_server_exceptions=False) as c:
        yield c


def _argv(judgements):
    out = []
    for pair, v in judgements.items():
        out += ["--judgement", f"{pair}={v}"]
    return out


@pytest.mark.parametrize("judgements", CASES)
def test_plan_weights_agree(client, capsys, judgements):
    assert main(["plan", "--env", "1", "--sections", "2", "--goal", "3,14", "--planner",
                 "optimal", "--json", *_argv(judgements)]) == 0
    cli = json.loads(capsys.readouterr().out)
    web = client.post("/api/plan", json={"robot": "demo", "goal": [3, 14],
                                         "judgements": judgements, "planners": ["optimal"]})
    assert web.status_code == 200, web.text
    assert web.json()["weights"] == cli["weights"]
    assert web.json()["plans"][0]["paths"] == [s["path"] for s in cli["sections"]]


@pytest.mark.parametrize("judgements", CASES)
def test_ahp_weights_agree(client, capsys, judgements):
    assert main(["ahp", "--fill-equal", "--json", *_argv(judgements)]) == 0
    cli = json.loads(capsys.readouterr().out)
    web = client.post("/api/ahp", json={"judgements": judgements}).json()
    assert web == cli


def test_the_same_inconsistency_error(client, capsys):
    cyclic = {"distance:motor": 9, "motor:mechanical": 9, "mechanical:distance": 9}
    assert main(["plan", "--goal", "3,14", *_argv(cyclic)]) == 2
    cli = capsys.readouterr().err.strip().removeprefix("crplan: error: ")
    web = client.post("/api/plan", json={"robot": "demo", "goal": [3, 14],
                                         "judgements": cyclic})
    assert web.status_code == 400 and web.json()["error"] == cli
