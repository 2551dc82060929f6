"""``crplan view --scene F`` and ``POST /api/scene``: obstacles, the robot's body, and a
whole-body plan animated step by step (issue 17)."""

import json
import re

import numpy as np
import pytest
from fastapi.testclient import TestClient

from crplan.cli.main import main
from crplan.geometry.body import Body
from crplan.geometry.environments import build_environment
from crplan.geometry.scene import Scene
from crplan.geometry.section import SectionParameters
from crplan.web.scene_view import box_mesh, cylinder_mesh, scene_figure, sphere_mesh
from crplan.web.server import create_app

SCENE = {"obstacles": [{"type": "sphere", "center": [60, 0, 250], "radius": 25},
                       {"type": "box", "min": [-150, -40, 150], "max": [-100, 40, 200]},
                       {"type": "cylinder", "base": [0, 120, 0], "axis": [0, 0, 1],
                        "radius": 15, "height": 220}],
         "body_radius": 15}
M = 175  # 5 x 5 motor positions per section: small and quick


@pytest.fixture(scope="module")
def body():
    env = build_environment("cc", SectionParameters(steps_per_move=M))
    return Body(env, 2, Scene.from_dict(SCENE))


def stop(env, s1, s2):
    """The cc stop at motor steps (s1, s2)."""
    return int(np.flatnonzero((env.grid_coordinates * M == [s1, s2]).all(axis=1))[0])


def walk(env):
    """A path of single moves: section 1's motor 1 from -175 to 175 steps, then section
    2's motor 2 from 0 to 350."""
    states = [[stop(env, s, 0), stop(env, 0, 0)] for s in (-175, 0, 175)]
    states += [[stop(env, 175, 0), stop(env, 0, s)] for s in (175, 350)]
    return states


def figure_of(html_text):
    line = re.search(r"^const figure = (.*);$", html_text, re.MULTILINE).group(1)
    return json.loads(line)


def test_meshes_are_closed_surfaces_of_the_right_size():
    v, t = sphere_mesh([1, 2, 3], 5.0)
    assert np.allclose(np.linalg.norm(v - [1, 2, 3], axis=1), 5.0)
    v, t = box_mesh([0, 0, 0], [1, 2, 3])
    assert len(t) == 12 and v.min(axis=0).tolist() == [0, 0, 0]
    assert v.max(axis=0).tolist() == [1, 2, 3]
    v, t = cylinder_mesh([0, 0, 0], [0, 0, 2], 3.0, 10.0)
    assert np.allclose(np.hypot(v[:-2, 0], v[:-2, 1]), 3.0) and v[:, 2].max() == 10.0
    for _, t in (sphere_mesh([0, 0, 0], 1), box_mesh([0, 0, 0], [1, 1, 1]),
                 cylinder_mesh([0, 0, 0], [1, 1, 0], 1, 2)):
        # closed: every edge belongs to exactly two triangles, in opposite directions
        edges = [(a, b) for tri in t for a, b in zip(tri, np.roll(tri, -1))]
        assert sorted(edges) == sorted((b, a) for a, b in edges)


def test_frames_move_the_body_along_the_path(body):
    states = walk(body.env)
    fig = scene_figure(body, [], None)
    assert "frames" not in fig  # a pose only: nothing to animate
    from crplan.web.scene_view import BodyPlan

    fig = scene_figure(body, [BodyPlan("given", states)], None, "t")
    meshes = [t for t in fig["data"] if t["type"] == "mesh3d" and "body" not in t["name"]]
    assert len(meshes) == 3
    assert len(fig["frames"]) == len(states) == len(fig["layout"]["sliders"][0]["steps"])
    radius = body.scene.body_radius
    for t, frame in enumerate(fig["frames"]):
        lower, upper, lower_body, upper_body = frame["data"]
        assert [fig["data"][i]["name"] for i in frame["traces"]] == [
            "given: section 1", "given: section 2",
            f"given: section 1 body ({radius:g} mm radius)",
            f"given: section 2 body ({radius:g} mm radius)"]
        # the body drawn at its radius: every tube vertex radius mm from the backbone
        for line, tube in ((lower, lower_body), (upper, upper_body)):
            centre = np.array([line[c] for c in "xyz"]).T
            v = np.array([tube[c] for c in "xyz"]).T
            ring = v.reshape(len(centre), -1, 3)
            assert np.linalg.norm(ring - centre[:, None, :], axis=2) == pytest.approx(radius)
        tip = np.array([upper["x"][-1], upper["y"][-1], upper["z"][-1]])
        assert tip == pytest.approx(body.backbone_of_indices(states[t])[-1])
        # the upper section starts where the lower one ends
        assert [lower[c][-1] for c in "xyz"] == pytest.approx([upper[c][0] for c in "xyz"])
        assert f"clearance {body.clearance_of_indices(states[t]):.1f} mm" in \
            frame["layout"]["title"]["text"]


def _write(tmp_path, name, data):
    f = tmp_path / name
    f.write_text(json.dumps(data))
    return str(f)


def test_static_html_has_the_obstacles_and_a_frame_per_step(body, tmp_path, capsys):
    states = walk(body.env)
    plan = _write(tmp_path, "plan.json", {"planner": "optimal", "fitness": 12.5,
                                          "states": states, "params": {"environment": "cc"}})
    scene = _write(tmp_path, "scene.json", SCENE)
    out = tmp_path / "view.html"
    code = main(["view", "--env", "cc", "--steps-per-move", str(M), "--sections", "2",
                 "--scene", scene, "--plan", plan, "--out", str(out)])
    assert code == 0, capsys.readouterr().err
    text = out.read_text()
    assert "<script src=" not in text  # self-contained
    fig = figure_of(text)
    scene3d = fig["layout"]["scene"]  # mm alike on every axis: the box as the ranges
    span = {a: np.ptp(scene3d[f"{a}axis"]["range"]) for a in "xyz"}
    assert scene3d["aspectmode"] == "manual"
    assert [scene3d["aspectratio"][a] / span[a] for a in "yz"] == pytest.approx(
        [scene3d["aspectratio"]["x"] / span["x"]] * 2)
    assert sorted(t["name"] for t in fig["data"] if t["type"] == "mesh3d"
                  and "body" not in t["name"]) == [
        "box 0", "cylinder 0", "obstacles (3)"]
    assert len(fig["frames"]) == len(states)
    assert fig["frames"][-1]["layout"]["title"]["text"].count("motors [[175, 0], [0, 350]]")


@pytest.mark.parametrize("plan, says", [
    ({"states": [[0, 0], [24, 24]]}, "is not one move"),
    ({"states": [[0, 0, 0]]}, "expected 2 stop indices"),
    ({"states": [[0, 99]]}, "expected 2 stop indices 0..24"),
    ({"sections": [{"path": [1]}]}, "with its states"),
    ({"states": [[0, 0]], "params": {"environment": 1}}, "was planned in Environment '1'"),
    ({"states": [[0, 0]], "fitness": "NaN"}, "fitness 'NaN'"),
])
def test_bad_plans_are_one_line_errors(tmp_path, capsys, plan, says):
    out = tmp_path / "view.html"
    code = main(["view", "--env", "cc", "--steps-per-move", str(M), "--sections", "2",
                 "--scene", _write(tmp_path, "s.json", SCENE),
                 "--plan", _write(tmp_path, "p.json", plan), "--out", str(out)])
    err = capsys.readouterr().err
    assert code == 2 and says in err and err.count("\n") == 1, err
    assert not out.exists()


@pytest.mark.parametrize("scene, says", [
    ("not json", "is not JSON"),
    ({"obstacles": [{"type": "cube"}]}, "type 'cube'"),
    ({"obstacles": [], "colour": "red"}, "scene key 'colour'"),
])
def test_bad_scene_files_are_one_line_errors(tmp_path, capsys, scene, says):
    f = tmp_path / "scene.json"
    f.write_text(scene if isinstance(scene, str) else json.dumps(scene))
    out = tmp_path / "view.html"
    code = main(["view", "--env", "1", "--sections", "2", "--scene", str(f),
                 "--out", str(out)])
    err = capsys.readouterr().err
    assert code == 2 and says in err and err.count("\n") == 1, err
    assert not out.exists()


@pytest.fixture(scope="module")
def client(tmp_path_factory):
    db = tmp_path_factory.mktemp("scene") / "app.db"
    with TestClient(create_app(db), raise_server_exceptions=False) as c:
        yield c


def test_api_draws_the_scene_and_plans_around_it(client):
    r = client.post("/api/scene", json={"robot": "demo", "scene": SCENE})
    assert r.status_code == 200, r.text
    d = r.json()
    assert d["pose"] == [82, 82] and d["plan"] is None and d["clearance_mm"] > 0
    assert sum(t["type"] == "mesh3d" and "body" not in t["name"]
               for t in d["figure"]["data"]) == 3
    r = client.post("/api/scene", json={"robot": "demo", "scene": SCENE, "goal": [3, 14]})
    assert r.status_code == 200, r.text
    d = r.json()
    plan = d["plan"]
    assert plan["collision_free"] and plan["states"][0] == [82, 82]
    assert plan["states"][-1] == [3, 14]
    assert len(d["figure"]["frames"]) == len(plan["states"])
    # no obstacles: an infinite clearance, sent as null (JSON has no infinity)
    r = client.post("/api/scene", json={"robot": "demo", "scene": {"obstacles": []}})
    assert r.status_code == 200 and r.json()["clearance_mm"] is None


BAD_SCENES = [
    ({"scene": {"obstacles": [{"type": "cube"}]}}, 400),
    ({"scene": {"obstacles": [{"type": "sphere", "center": [0, 0], "radius": 1}]}}, 400),
    ({"scene": {"obstacles": [{"type": "sphere", "center": [0, 0, 0], "radius": -1}]}}, 400),
    ({"scene": {"obstacles": [{"type": "box", "min": [1, 1, 1], "max": [0, 0, 0]}]}}, 400),
    ({"scene": {"obstacles": [{"type": "cylinder", "base": [0, 0, 0], "axis": [0, 0, 0],
                               "radius": 1, "height": 1}]}}, 400),
    ({"scene": {"body_radius": "wide"}}, 400),
    ({"scene": {"obstacles": "many"}}, 400),
    ({"scene": {"extra": 1}}, 400),
    ({"scene": [1, 2, 3]}, 422),
    ({"scene": {}, "goal": [3, 999]}, 400),
    ({"scene": {}, "goal": [3, 14], "planner": "ga"}, 400),
    ({"scene": {"obstacles": [{"type": "sphere", "center": [0, 0, 280], "radius": 5}]},
      "goal": [3, 14]}, 400),  # the pose collides
    ({"scene": {}, "robot": "ghost"}, 400),
    ({"scene": {}, "more": 1}, 422),
    ({"scene": {"obstacles": [{"type": "sphere", "center": [10 ** 400, 0, 0],
                               "radius": 1}]}}, 400),  # was a 500 (OverflowError)
    ({"scene": {"obstacles": [{"type": "sphere", "center": [2000 + i, 0, 0], "radius": 1}
                              for i in range(101)]}}, 400),  # MAX_API_OBSTACLES
]


@pytest.mark.parametrize("body, status", BAD_SCENES)
def test_api_refuses_bad_scenes_with_4xx(client, body, status):
    r = client.post("/api/scene", json={"robot": "demo", **body})
    assert r.status_code == status, r.text
    assert r.json()["error"]


def test_static_scene_view_animates_in_chromium(body, tmp_path, capsys):
    from tests.web.test_browser import ARGS, ARTIFACTS, CHROMIUM, _page

    states = walk(body.env)
    plan = _write(tmp_path, "plan.json", {"planner": "optimal", "fitness": 1.0,
                                          "states": states})
    out = tmp_path / "view.html"
    assert main(["view", "--env", "cc", "--steps-per-move", str(M), "--sections", "2",
                 "--scene", _write(tmp_path, "scene.json", SCENE), "--plan", plan,
                 "--out", str(out)]) == 0
    from playwright.sync_api import sync_playwright

    with sync_playwright() as p:
        b = p.chromium.launch(executable_path=CHROMIUM, args=ARGS)
        page, errors = _page(b)
        page.goto(out.as_uri())
        page.wait_for_function("document.querySelector('#view').data !== undefined")
        frames = page.evaluate("document.querySelector('#view')._transitionData._frames"
                               ".length")
        last = str(len(states) - 1)
        page.evaluate(f"Plotly.animate('view', ['{last}'], {{mode: 'immediate', frame: "
                      f"{{duration: 0, redraw: true}}, transition: {{duration: 0}}}})")
        page.wait_for_function("document.querySelector('#view').layout.title.text"
                               f".includes('step {last},')")
        ARTIFACTS.mkdir(parents=True, exist_ok=True)
        page.screenshot(path=str(ARTIFACTS / "scene_view.png"))
        b.close()
    assert frames == len(states)
    assert errors == []


def test_a_workspace_too_fine_for_the_view_is_refused_before_the_body_is_built(
        tmp_path, capsys):
    out = tmp_path / "view.html"
    code = main(["view", "--env", "cc", "--steps-per-move", "1", "--sections", "2",
                 "--scene", _write(tmp_path, "s.json", SCENE), "--out", str(out)])
    err = capsys.readouterr().err
    assert code == 2 and "491401 stops per section" in err and err.count("\n") == 1, err
    assert not out.exists()
