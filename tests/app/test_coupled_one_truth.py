"""A coupled robot (``cc``) is planned the same wherever a plan is made (issue 26): the
command line, the Python API, a session and the web app give one plan and one F for one
task, record it alike, and drive it on a board through the whole-body plan's move order.

The oracle is the command line's whole-body route, tested against brute force and an
empty scene elsewhere (tests/planners/test_whole_body.py, tests/cli/test_plan_scene.py).
"""

import json

import numpy as np
import pytest
from fastapi.testclient import TestClient

import crplan.api
import crplan.errors
from crplan.app.session import EnvironmentSpec, PlanQuery, Session
from crplan.cli.plan_cmd import SCENE_PLANNERS
from crplan.decision.criteria import CRITERION_TYPES, Distance, register_criterion
from crplan.planners.base import PlanResult
from crplan.planners.coupled import WHOLE_BODY_PLANNERS
from crplan.planners.whole_body import WholeBodyResult
from crplan.wear.store import WearStore
from crplan.web.server import create_app
from tests.cli_runner import run

GOAL = (75, 40)
WEIGHTS = [1.0, 0.5, 2.0, 1.0]


def cli_json(capsys, *argv):
    code, out, err = run(capsys, "plan", *argv, "--json")
    assert code == 0, err
    return json.loads(out)


def test_the_cli_names_the_same_whole_body_planners():
    assert SCENE_PLANNERS == WHOLE_BODY_PLANNERS


@pytest.mark.parametrize("planner", ["optimal", "astar", "wear-spreading"])
def test_cli_api_session_and_web_give_one_plan(capsys, tmp_path, planner):
    db = tmp_path / "fleet.db"
    with TestClient(create_app(db), raise_server_exceptions=False) as client:
        made = client.post("/api/robots", json={"name": "arm", "env": "cc", "sections": 2})
        assert made.status_code == 200, made.text
        web = client.post("/api/plan", json={"robot": "arm", "goal": list(GOAL),
                                             "weights": WEIGHTS, "planners": [planner]})
    if planner == "wear-spreading":  # the web app offers the paper's and optimal only
        assert web.status_code == 400 and "planners" in web.json()["error"]
        web = None
    else:
        assert web.status_code == 200, web.text
        web = web.json()["plans"][0]
    cli = cli_json(capsys, "--db", str(db), "--robot", "arm", "--goal", "75,40",
                   "--planner", planner, "--weights", ",".join(map(str, WEIGHTS)))
    assert cli["whole_body"] and cli["composition"] == "frames" and cli["reached"]
    api = crplan.api.plan(GOAL, db=db, robot="arm", planner=planner, weights=WEIGHTS)
    with Session.of_robot(db, "arm", readonly=True) as s:
        session = s.plan(PlanQuery(planner, goal=GOAL, weights=WEIGHTS))
    assert isinstance(api.result, WholeBodyResult) and isinstance(session, WholeBodyResult)
    for result in (api.result, session):
        assert [list(st) for st in result.states] == cli["states"]
        assert result.fitness == cli["fitness"] and result.criteria == cli["criteria"]
    assert api.paths == cli["section_paths"] and api.reached
    assert api.motor_steps == cli["motor_steps"]
    if web is not None:
        assert web["whole_body"] and web["paths"] == cli["section_paths"]
        assert web["fitness"] == cli["fitness"] and web["criteria"] == cli["criteria"]


def test_a_bare_coupled_environment_plans_alike(capsys):
    """Without a store: the API's environment options and the command line's."""
    cli = cli_json(capsys, "--env", "cc", "--sections", "2", "--start", "60,60",
                   "--goal", "75,40", "--planner", "optimal")
    api = crplan.api.plan(GOAL, env="cc", sections=2, start=(60, 60), planner="optimal")
    assert api.fitness == cli["fitness"] and api.paths == cli["section_paths"]
    point = crplan.api.plan(None, env="cc", sections=2, planner="optimal",
                            goal_point=cli["end_tip_mm"])
    assert point.reached and point.tip_error == pytest.approx(0.0, abs=1e-9)
    # the other planners still go section by section, and say so by their result
    ga = crplan.api.plan(GOAL, env="cc", sections=2, start=(60, 60), planner="ga")
    assert isinstance(ga.result, PlanResult)


def test_parameters_are_refused_for_a_whole_body_plan():
    with Session.open(environment=EnvironmentSpec("cc", sections=2)) as s:
        with pytest.raises(crplan.errors.ParameterError, match="whole body"):
            s.plan(PlanQuery("optimal", goal=GOAL, params={"max_expansions": 10}))


def test_the_web_app_records_what_the_cli_records(capsys, tmp_path):
    """A whole-body plan executed from the web app (a dry run) and by ``plan --execute``:
    the same paths, F, criteria and move order in the store, the same pose after."""
    db = tmp_path / "fleet.db"
    with TestClient(create_app(db), raise_server_exceptions=False) as client:
        for name in ("web", "cli"):
            assert client.post("/api/robots", json={"name": name, "env": "cc",
                                                    "sections": 2}).status_code == 200
        plan = client.post("/api/plan", json={"robot": "web", "goal": list(GOAL),
                                              "weights": WEIGHTS, "planners": ["optimal"]})
        done = client.post("/api/execute",
                           json={"robot": "web", "plan_id": plan.json()["plans"][0]["plan_id"]})
        assert done.status_code == 200, done.text
        assert done.json()["pose"] == list(GOAL)
    cli_json(capsys, "--db", str(db), "--robot", "cli", "--goal", "75,40", "--planner",
             "optimal", "--weights", ",".join(map(str, WEIGHTS)), "--execute")
    with WearStore.open(db, readonly=True) as store:
        web_move, cli_move = store.moves("web")[-1], store.moves("cli")[-1]
        assert store.robot("web").pose == store.robot("cli").pose == GOAL
        assert (store.motor_steps("web") == store.motor_steps("cli")).all()
    for key in ("paths", "fitness", "criteria", "weights", "motor_steps"):
        assert web_move[key] == cli_move[key], key
    assert web_move["params"]["order"] == cli_move["params"]["order"]
    assert web_move["params"]["whole_body"] and web_move["params"]["dry_run"]


def test_the_api_drives_a_coupled_robot_in_the_whole_body_order(tmp_path):
    db, port = tmp_path / "arm.db", f"sim://?state={tmp_path}/board.json"
    crplan.api.add_robot(db, "arm", env="cc", sections=2)
    crplan.api.home(db=db, robot="arm", port=port)
    done = crplan.api.execute(GOAL, db=db, robot="arm", port=port, weights=WEIGHTS)
    assert not done.aborted and isinstance(done.plan.result, WholeBodyResult)
    assert crplan.api.wear(db=db, robot="arm").pose == GOAL
    with WearStore.open(db, readonly=True) as store:
        move = store.moves("arm")[-1]
    assert move["params"]["order"] == done.plan.result.move_order()
    assert move["fitness"] == done.plan.fitness


def test_criteria_are_measured_as_they_declare(capsys):
    """No criterion names in the whole-body search: a criterion registered under another
    name that declares the end tip's travel is the distance, to the bit."""

    @register_criterion
    class TipTravel(Distance):
        name = "tip_travel"

    try:
        base = ["--env", "cc", "--sections", "2", "--start", "60,60", "--goal", "75,40",
                "--planner", "optimal", "--weights", "1,0.5,2,1"]
        paper = cli_json(capsys, *base)
        renamed = cli_json(capsys, *base, "--criteria", "tip_travel,motor,mechanical,accuracy")
    finally:
        del CRITERION_TYPES["tip_travel"]
    assert renamed["states"] == paper["states"] and renamed["fitness"] == paper["fitness"]
    assert renamed["criteria"]["tip_travel"] == paper["criteria"]["distance"]



def test_the_web_app_never_sets_two_f_side_by_side(tmp_path):
    """A coupled robot's GA plans section by section, under another F than the whole
    body's planners: the page's default plans are the whole body's, a request that mixes
    the two kinds is a 400 naming them, and the GA alone is still offered."""
    with TestClient(create_app(tmp_path / "fleet.db"), raise_server_exceptions=False) as c:
        c.post("/api/robots", json={"name": "arm", "env": "cc", "sections": 2})
        default = c.post("/api/plan", json={"robot": "arm", "goal": list(GOAL)})
        assert default.status_code == 200, default.text
        assert [p["planner"] for p in default.json()["plans"]] == ["astar", "optimal"]
        assert all(p["whole_body"] for p in default.json()["plans"])
        mixed = c.post("/api/plan", json={"robot": "arm", "goal": list(GOAL),
                                          "planners": ["ga", "optimal"]})
        assert mixed.status_code == 400
        assert "ga section by section" in mixed.json()["error"]
        ga = c.post("/api/plan", json={"robot": "arm", "goal": list(GOAL), "planners": ["ga"]})
        assert ga.status_code == 200 and not ga.json()["plans"][0]["whole_body"]
        # Environment 1's robots: every planner as before, side by side
        c.post("/api/robots", json={"name": "e1", "env": 1, "sections": 2})
        e1 = c.post("/api/plan", json={"robot": "e1", "goal": [3, 14]})
        assert [p["planner"] for p in e1.json()["plans"]] == ["ga", "astar", "optimal"]


def test_given_paths_are_scored_as_the_motion_they_make(tmp_path):
    """A coupled robot's paths given to be executed (the web app's planner, paths and
    weights) or evaluated (the API) are scored as one body: the configurations an
    executor passes through, driving them section after section, under the whole body's
    F -- not the sum of the sections' own."""
    from crplan.geometry.body import Body
    from crplan.geometry.scene import Scene
    from crplan.planners.whole_body import evaluate_path
    from crplan.robot import Robot

    paths = [[60, 61, 62], [60, 76, 87]]
    states = [(60, 60), (61, 60), (62, 60), (62, 76), (62, 87)]  # section 1, then 2
    db = tmp_path / "fleet.db"
    with TestClient(create_app(db), raise_server_exceptions=False) as client:
        client.post("/api/robots", json={"name": "arm", "env": "cc", "sections": 2})
        done = client.post("/api/execute", json={"robot": "arm", "planner": "optimal",
                                                 "paths": paths, "weights": WEIGHTS})
        assert done.status_code == 200, done.text
    with WearStore.open(db, readonly=True) as store:
        move = store.moves("arm")[-1]
        env = Robot(store, "arm").environment.sections[0]
    body = Body(env, 2, Scene.from_dict({"obstacles": []}))
    oracle = evaluate_path(body, states, weights=WEIGHTS)
    assert move["paths"] == paths and move["fitness"] == oracle.fitness
    assert move["criteria"] == oracle.criteria
    bare = crplan.api.evaluate(paths, env="cc", sections=2, weights=WEIGHTS)
    assert bare.fitness == oracle.fitness and bare.criteria == oracle.criteria
    assert bare.section_fitness == [] and bare.valid
    # the end tip's travel, not the sections' own distances added
    tips = [body.backbone_of_indices(list(st))[-1] for st in states]
    assert bare.criteria["distance"] == pytest.approx(
        sum(float(np.linalg.norm(b - a)) for a, b in zip(tips[:-1], tips[1:])))


@pytest.mark.parametrize("planner", ["optimal", "wear-spreading"])
def test_the_web_scene_route_plans_with_the_robots_wear(capsys, tmp_path, planner):
    """``POST /api/scene`` plans the robot's whole body among the obstacles from its pose
    with its wear, as ``crplan plan --scene --db --robot`` does: the same states and F
    once the robot has worn (the route read no wear before, and offered no
    wear-spreading)."""
    db = tmp_path / "fleet.db"
    scene = {"obstacles": [{"type": "sphere", "center": [120, 0, 180], "radius": 30}]}
    (tmp_path / "scene.json").write_text(json.dumps(scene))
    with TestClient(create_app(db), raise_server_exceptions=False) as client:
        client.post("/api/robots", json={"name": "arm", "env": "cc", "sections": 2})
        for goal in ("75,40", "60,60", "75,40", "60,60"):  # wear along one route
            cli_json(capsys, "--db", str(db), "--robot", "arm", "--goal", goal,
                     "--planner", "optimal", "--execute")
        web = client.post("/api/scene", json={"robot": "arm", "scene": scene,
                                              "goal": [70, 50], "planner": planner,
                                              "weights": WEIGHTS})
        assert web.status_code == 200, web.text
    cli = cli_json(capsys, "--db", str(db), "--robot", "arm", "--scene",
                   str(tmp_path / "scene.json"), "--goal", "70,50", "--planner", planner,
                   "--weights", ",".join(map(str, WEIGHTS)))
    plan = web.json()["plan"]
    assert plan["states"] == cli["states"] and plan["fitness"] == cli["fitness"]
    assert plan["criteria"] == cli["criteria"]


def test_a_criterion_the_body_cannot_measure_is_refused_before_anything_runs():
    """A criterion with a terminal cost of a section's point has no whole-body meaning:
    Session.check refuses it (so crplan.api.execute does before the board is touched),
    naming it."""
    from crplan.decision.criteria import Accuracy

    @register_criterion
    class Height(Accuracy):  # a terminal cost that is not the end tip's goal distance
        name = "height"
        terminal_is_goal_distance = False

    try:
        with Session.open(environment=EnvironmentSpec("cc", sections=2)) as s:
            query = PlanQuery("optimal", goal=GOAL, criteria=("distance", "height"),
                              weights=[1.0, 1.0])
            with pytest.raises(crplan.errors.ParameterError, match="'height' has a terminal"):
                s.check(query)
            s.check(PlanQuery("ga", goal=GOAL, criteria=("distance", "height"),
                              weights=[1.0, 1.0]))  # section by section: defined
    finally:
        del CRITERION_TYPES["height"]


def test_a_whole_body_expansion_cap_is_checked_and_kept():
    """``PlanQuery.whole_body_expansions``: checked with the query, and the search gives
    up there, saying so."""
    with Session.open(environment=EnvironmentSpec("cc", sections=2)) as s:
        with pytest.raises(crplan.errors.ParameterError, match="whole-body expansions"):
            s.check(PlanQuery("optimal", goal=GOAL, whole_body_expansions=0))
        with pytest.raises(crplan.errors.NoPath, match="max_expansions 3"):
            s.plan(PlanQuery("astar", goal=GOAL, whole_body_expansions=3))
        assert s.plan(PlanQuery("astar", goal=GOAL, whole_body_expansions=10**6)).reached
