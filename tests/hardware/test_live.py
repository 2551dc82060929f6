"""The web app shows the live pose of a board it was started with (crplan serve --board)."""

import socket

from fastapi.testclient import TestClient

from crplan.web.server import create_app


def test_live_pose_from_the_board_and_none_without_one(tmp_path):
    with TestClient(create_app(tmp_path / "f.db")) as client:
        assert client.get("/api/live").json() == {"connected": False}
    board = f"sim://?state={tmp_path / 'board.pkl'}"
    with TestClient(create_app(tmp_path / "f.db", board)) as client:
        live = client.get("/api/live", params={"robot_name": "demo"}).json()
        assert live["connected"] and live["pose"] == [82, 82]
        assert live["encoders"] == [[0, 0], [0, 0]] and live["alarm"] is None
        assert client.get("/api/live", params={"robot_name": "nobody"}).status_code == 400


def test_an_unreachable_board_answers_503_not_500(tmp_path):
    """A board URL that passes the start-up check but answers nothing: a TCP port no one
    listens on (bound, then closed: the connection is refused)."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    with TestClient(create_app(tmp_path / "f.db", f"socket://127.0.0.1:{port}")) as client:
        r = client.get("/api/live")
        assert r.status_code == 503 and "board" in r.json()["error"]
