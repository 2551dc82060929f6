"""crplan plan --scene / --start-steps and motor_steps in every plan's JSON."""

import json
import math
from pathlib import Path

import pytest

from crplan.geometry.body import Body
from crplan.geometry.environments import build_environment
from crplan.geometry.scene import Scene
from crplan.planners.whole_body import ANYTIME_INFLATIONS
from tests.cli_runner import run

SCENES = Path(__file__).resolve().parents[2] / "scenes"




def plan_json(capsys, *argv):
    code, out, err = run(capsys, "plan", *argv, "--json")
    assert code == 0, err
    return json.loads(out)


def test_scene_plan_is_collision_free_and_reports_motor_steps(capsys):
    d = plan_json(capsys, "--env", "cc", "--sections", "2", "--scene",
                  str(SCENES / "sphere.json"), "--start-steps", "0,0,0,0",
                  "--goal-point", "150,0,150", "--planner", "optimal",
                  "--weights", "1,0.01,0.01,10")
    assert d["collision_free"] is True and d["clearance_mm"] >= 0
    env = build_environment("cc")
    body = Body(env, 2, Scene.load(SCENES / "sphere.json"))
    # every state's motor steps are its stops' and the clearance is the body's
    for state, steps in zip(d["states"], d["motor_steps"]):
        assert steps == body.stop_steps[state].tolist()
    assert d["clearance_mm"] == pytest.approx(min(d["step_clearance_mm"]))
    assert min(body.clearance_of_indices(s) for s in d["states"]) >= d["clearance_mm"] - 1e-9
    assert d["states"][0] == [env.straight_up, env.straight_up]


def test_start_steps_and_start_indices_agree(capsys):
    env = build_environment("cc")
    a = plan_json(capsys, "--env", "cc", "--scene", str(SCENES / "open.json"),
                  "--start-steps", "70,0,0,-70", "--goal", "60,60", "--planner", "astar")
    start = a["states"][0]
    b = plan_json(capsys, "--env", "cc", "--scene", str(SCENES / "open.json"),
                  "--start", f"{start[0]},{start[1]}", "--goal", "60,60", "--planner", "astar")
    assert a["fitness"] == b["fitness"] and a["states"] == b["states"]
    assert env.grid_coordinates[start].tolist() == [[1, 0], [0, -1]]


@pytest.mark.parametrize("env", ["1", "2", "cc"])
def test_motor_steps_in_every_plan_without_a_scene(capsys, env):
    e = build_environment(env if env == "cc" else int(env))
    d = plan_json(capsys, "--env", env, "--sections", "2", "--goal-point", "100,50,150",
                  "--planner", "optimal")
    tables = e.motor_position_tables()
    if env == "cc":  # coupled sections: planned over the configurations, scene or not
        assert d["whole_body"] and d["scene"] is None and d["composition"] == "frames"
        assert len(d["motor_steps"]) == len(d["states"])
        points = d["states"]
    else:
        paths = [s["path"] for s in d["sections"]]
        assert len(d["motor_steps"]) == max(len(p) for p in paths)
        points = [[p[min(k, len(p) - 1)] for p in paths] for k in range(len(d["motor_steps"]))]
    for step, config in zip(d["motor_steps"], points):
        for pair, point in zip(step, config):
            assert any(t[point].tolist() == pair for t in tables)
    # each move of a section turns one motor
    for j in range(2):
        seq = [step[j] for step in d["motor_steps"]]
        for a, b in zip(seq[:-1], seq[1:]):
            assert sum(x != y for x, y in zip(a, b)) <= 1


def test_plain_text_output(capsys):
    code, out, _ = run(capsys, "plan", "--env", "cc", "--scene", str(SCENES / "open.json"),
                       "--goal", "61,60", "--planner", "optimal")
    assert code == 0 and "collision-free yes" in out and "motor steps" in out


@pytest.mark.parametrize("content, names", [
    ("{obstacles", "not JSON"),
    ('{"obstacles": [{"type": "box", "min": [0, 0, 0], "max": [1, -1, 1]}]}', "on y"),
    ('{"obstacles": [], "body_radius": -3}', "-3"),
    ('{"obstacles": [{"type": "cylinder", "base": [0, 0, 0], "axis": [0, 0, 0], '
     '"radius": 1, "height": 1}]}', "[0, 0, 0]"),
    ('{"obstacles": [], "extra": 1}', "'extra'"),
])
def test_bad_scene_files_exit_2_with_one_line(capsys, tmp_path, content, names):
    f = tmp_path / "scene.json"
    f.write_text(content)
    code, out, err = run(capsys, "plan", "--env", "cc", "--scene", str(f), "--goal", "61,60")
    assert code == 2 and out == ""
    assert err.count("\n") == 1 and names in err


@pytest.mark.parametrize("argv, names", [
    (["--planner", "ga"], "expected one of optimal, astar"),
    (["--start-steps", "35,0,0,0"], "not a stop"),
    (["--start-steps", "0,0"], "expected 4 numbers"),
    (["--start-steps", "700,0,0,0"], "+-350"),
    (["--steps-per-move", "5", "--sections", "5"], "2**62"),
    (["--start", "60,60", "--goal", "5,60", "--db", "x.db"], "--db"),
])
def test_bad_requests_exit_2(capsys, argv, names):
    base = ["plan", "--env", "cc", "--scene", str(SCENES / "sphere.json")]
    if "--goal" not in argv:
        argv = argv + ["--goal", "61,60"]
    code, _, err = run(capsys, *base, *argv)
    assert code == 2 and names in err and err.count("\n") == 1


def test_a_start_inside_an_obstacle_is_refused(capsys, tmp_path):
    f = tmp_path / "s.json"
    f.write_text('{"obstacles": [{"type": "sphere", "center": [0, 0, 200], "radius": 20}]}')
    code, _, err = run(capsys, "plan", "--env", "cc", "--scene", str(f), "--goal", "0,0")
    assert code == 2 and "collides" in err


def _cc_robot(capsys, tmp_path):
    db = tmp_path / "f.db"
    code, _, err = run(capsys, "wear", "init", "--db", str(db), "--robot", "R", "--env", "cc",
                       "--sections", "2")
    assert code == 0, err
    return db


SCENE_GOAL = ["--scene", str(SCENES / "pillars.json"), "--goal-point", "100,0,200",
              "--planner", "optimal"]


def test_a_robots_scene_plan_is_driven_through_the_intent_log(capsys, tmp_path):
    """Issue 25/26: --scene with --db/--robot/--execute/--port plans from the robot's pose
    with its wear and drives the board in the plan's order; the store records what the
    encoders measured and stays in sync with them."""
    db = _cc_robot(capsys, tmp_path)
    port = f"sim://?state={tmp_path / 'board.json'}"
    robot = ["--db", str(db), "--robot", "R"]
    assert run(capsys, "robot", "home", *robot, "--port", port)[0] == 0
    d = plan_json(capsys, *robot, *SCENE_GOAL, "--execute", "--port", port)
    assert d["collision_free"] and d["execution"]["aborted"] is False
    assert d["execution"]["completed_edges"] == len(d["states"]) - 1
    code, out, err = run(capsys, "robot", "status", *robot, "--port", port, "--json")
    assert code == 0, err
    status = json.loads(out)
    assert status["in_sync"] is True and status["pose"] == d["states"][-1]
    from crplan.wear.store import WearStore

    with WearStore.open(db, readonly=True) as store:
        (move,) = store.export()["robots"][0]["moves"]
    assert move["paths"] == d["section_paths"] and move["params"]["measured"] is True


def test_a_whole_body_plan_is_driven_in_its_order(tmp_path):
    """The executor interleaves the sections' moves as the whole-body plan does (the
    bodies pass the obstacles only so): the board's activations, motor by motor, are
    the plan's moves in order."""
    from crplan.app.board import connect
    from crplan.geometry.environments import build_environment as build
    from crplan.robot import Robot
    from crplan.wear.store import WearStore

    with WearStore.create(tmp_path / "f.db") as store:
        store.add_robot("R", build("cc"), 2)
        driver, executor = connect("sim://", store, "R")
        try:
            machine = executor.driver.port.machine
            turned, real = [], machine.pulse

            def pulse(motor, direction, turns):
                real(motor, direction, turns)
                if not turned or turned[-1] != motor:
                    turned.append(motor)
            machine.pulse = pulse
            driver.home()
            result = Robot(store, "R").plan_among(Scene.load(SCENES / "pillars.json"),
                                                  "optimal", goal_point=(100, 0, 200))
            outcome = executor.execute(result.section_paths(), result.recorded_plan())
        finally:
            driver.close()
    assert not outcome.aborted
    env = build("cc")
    expected = []
    for a, b in zip(result.states[:-1], result.states[1:]):
        k = next(i for i in range(2) if a[i] != b[i])
        m = 2 * k + int(env.edge_motor[env.edge_ids([a[k]], [b[k]])[0]]) - 1
        if not expected or expected[-1] != m:
            expected.append(m)
    assert set(result.move_order()) == {0, 1}  # both sections move: the order matters
    assert turned == expected


def test_a_dry_run_records_the_whole_body_plan_with_its_order(capsys, tmp_path):
    db = _cc_robot(capsys, tmp_path)
    d = plan_json(capsys, "--db", str(db), "--robot", "R", *SCENE_GOAL, "--execute")
    from crplan.wear.store import WearStore

    with WearStore.open(db, readonly=True) as store:
        (move,) = store.export()["robots"][0]["moves"]
        assert list(store.robot("R").pose) == d["states"][-1]
    assert move["params"]["dry_run"] is True and move["params"]["whole_body"] is True
    assert move["params"]["order"] == [
        next(k for k in range(2) if a[k] != b[k])
        for a, b in zip(d["states"][:-1], d["states"][1:])]


@pytest.mark.parametrize("argv, names", [
    (["--port", "sim://"], "needs --execute"),
    (["--start", "60,60"], "plans start at the robot's pose"),
    (["--robot", "nobody"], "nobody"),
])
def test_a_robots_scene_plan_refuses_bad_requests(capsys, tmp_path, argv, names):
    db = _cc_robot(capsys, tmp_path)
    before = db.read_bytes()
    robot = ["--robot", "R"] if "--robot" not in argv else []
    code, out, err = run(capsys, "plan", "--db", str(db), *robot, *SCENE_GOAL, *argv)
    assert code == 2 and names in err and err.count("\n") == 1, err
    assert db.read_bytes() == before


def test_a_scene_plan_draws_its_figure(capsys, tmp_path):
    out = tmp_path / "wb.png"
    code, text, err = run(capsys, "plan", "--env", "cc", "--sections", "2", "--scene",
                          str(SCENES / "sphere.json"), "--start-steps", "0,0,0,0",
                          "--goal", "70,50", "--planner", "optimal", "--plot", str(out))
    assert code == 0, err
    assert "collision-free yes" in text and out.stat().st_size > 10_000


@pytest.mark.parametrize("planner, task", [
    ("optimal", ["--start", "60,60", "--goal", "75,40"]),
    ("astar", ["--start", "60,60", "--goal", "75,40"]),
    ("optimal", ["--goal-point", "-40,30,240"]),
])
def test_a_coupled_robot_plans_the_same_with_no_scene_and_an_empty_one(capsys, tmp_path,
                                                                        planner, task):
    """One F for one task (issue 26): cc's sections are coupled, so its plans run over
    its configurations with or without a scene; an empty scene changes nothing, and the
    end tip's travel is the distance of both (not the sum of the sections' own)."""
    empty = tmp_path / "empty.json"
    empty.write_text('{"obstacles": []}')
    base = ["--env", "cc", "--sections", "2", "--planner", planner, *task]
    bare = plan_json(capsys, *base)
    among = plan_json(capsys, *base, "--scene", str(empty))
    for key in ("states", "fitness", "criteria", "motor_steps", "end_tip_mm", "reached",
                "tip_error_mm"):
        assert bare[key] == among[key], key
    body = Body(build_environment("cc"), 2, Scene.from_dict({"obstacles": []}))
    tips = [body.backbone_of_indices(st)[-1] for st in bare["states"]]
    assert bare["criteria"]["distance"] == pytest.approx(
        sum(math.dist(a, b) for a, b in zip(tips[:-1], tips[1:])))
    assert bare["whole_body"] and bare["composition"] == "frames" and bare["reached"]


def test_a_soft_goal_on_a_coupled_robot_without_a_scene(capsys):
    """--goal-mode goes with every whole-body plan toward a point: --env cc's optimal
    without a scene too; the section planners refuse it."""
    d = plan_json(capsys, "--env", "cc", "--sections", "2", "--goal-point", "-40,30,240",
                  "--planner", "optimal", "--goal-mode", "soft", "--start", "60,60")
    assert d["params"]["goal_mode"] == "soft" and d["goal"] is None and not d["reached"]
    code, _, err = run(capsys, "plan", "--env", "1", "--goal-point", "10,10,100",
                       "--goal-mode", "soft")
    assert code == 2 and "--goal-mode soft" in err and err.count("\n") == 1


def test_time_limit_on_the_command_line(capsys):
    """--time-limit: the anytime search of a whole-body optimal, its bound said; refused
    elsewhere in one line."""
    d = plan_json(capsys, "--env", "cc", "--sections", "2", "--scene",
                  str(SCENES / "wall.json"), "--start-steps", "0,0,0,0", "--goal", "70,50",
                  "--planner", "optimal", "--time-limit", "600")
    plain = plan_json(capsys, "--env", "cc", "--sections", "2", "--scene",
                      str(SCENES / "wall.json"), "--start-steps", "0,0,0,0", "--goal",
                      "70,50", "--planner", "optimal")
    assert d["params"]["bound"] == 1.0 and d["states"] == plain["states"]
    assert [r["inflation"] for r in d["params"]["anytime"]] == list(ANYTIME_INFLATIONS)
    code, out, _ = run(capsys, "plan", "--env", "cc", "--sections", "2", "--goal", "70,50",
                       "--planner", "optimal", "--time-limit", "600")
    assert code == 0 and (f"the proven optimum (anytime: {len(ANYTIME_INFLATIONS)} of its "
                          f"searches") in out
    for argv in (["--env", "cc", "--planner", "astar"], ["--env", "1", "--planner", "optimal"],
                 ["--env", "cc", "--planner", "optimal", "--time-limit", "0"]):
        code, _, err = run(capsys, "plan", *argv, "--goal", "70,50",
                           *([] if "0" in argv else ["--time-limit", "1"]))
        assert code == 2 and "time-limit" in err and err.count("\n") == 1, err


def test_wear_spreading_among_obstacles_with_the_robots_wear(capsys, tmp_path):
    """--planner wear-spreading with --scene and --db: the robot's wear read, the plan
    recorded (a dry run) as the whole body's, the same plan as optimal under the preset's
    criteria."""
    db = _cc_robot(capsys, tmp_path)
    robot = ["--db", str(db), "--robot", "R"]
    scene = ["--scene", str(SCENES / "sphere.json"), "--goal", "70,50"]
    e = plan_json(capsys, *robot, *scene, "--planner", "optimal", "--criteria",
                  "distance,wear_spreading", "--weights", "1,1")
    d = plan_json(capsys, *robot, *scene, "--planner", "wear-spreading", "--execute")
    assert d["planner"] == "wear-spreading" and d["collision_free"] and "move_id" in d
    assert set(d["criteria"]) == {"distance", "wear_spreading"}
    assert (d["states"], d["fitness"]) == (e["states"], e["fitness"])
    after = plan_json(capsys, *robot, *scene, "--planner", "wear-spreading")
    assert after["states"][0] == d["states"][-1]  # the recorded move left the robot there
