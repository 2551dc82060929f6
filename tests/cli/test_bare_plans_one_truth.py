"""Issue 25: a plan without a store is planned as a robot is, on the motor states: every
step turns one motor (the paper's merged equator points let a plan jump two motors in one
step: 50,47 -> 3,14 under preset 7 went 81 -> 64 with F 266.044), and a motor-state node
(165..180: an equator point reached motor 2 first) is a goal."""

import json

import pytest

from tests.cli_runner import run


@pytest.mark.parametrize("planner", ["optimal", "astar"])
@pytest.mark.parametrize("start, goal", [("50,47", "3,14"), ("82,82", "170,14"),
                                         ("3,14", "57,82"), ("170,14", "82,82")])
def test_every_step_of_a_bare_plan_turns_one_motor(capsys, planner, start, goal):
    code, out, err = run(capsys, "plan", "--env", "1", "--sections", "2", "--start", start,
                         "--goal", goal, "--preset", "7", "--planner", planner, "--json")
    assert code == 0, err
    d = json.loads(out)
    assert d["reached"] and [s["path"][-1] for s in d["sections"]] == [
        int(x) for x in goal.split(",")]
    steps = d["motor_steps"]
    for k in range(2):
        for a, b in zip(steps[:-1], steps[1:]):
            assert sum(x != y for x, y in zip(a[k], b[k])) <= 1, (k, a[k], b[k])


def test_the_demo_checks_its_goal_on_the_motor_states(capsys, tmp_path):
    code, _, err = run(capsys, "robot", "demo", "--db", str(tmp_path / "d.db"), "--robot",
                       "arm", "--start", "82,82", "--goal", "170,14", "--json")
    assert code == 0, err
