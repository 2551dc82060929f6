"""crplan.api: the same answers as the CLI, through the same application layer."""

from __future__ import annotations

import json

import pytest

import crplan.api
from crplan.errors import CrplanError, ParameterError
from tests.cli_runner import run

PLAN = dict(env=1, sections=2, start=(50, 47), goal=(3, 14), preset=7, planner="astar")


def test_plan_is_the_cli_plan(capsys):
    p = crplan.api.plan(**PLAN)
    code, out, _ = run(capsys, "plan", "--env", "1", "--sections", "2", "--start", "50,47",
                       "--goal", "3,14", "--preset", "7", "--planner", "astar", "--json")
    assert code == 0
    cli = json.loads(out)
    assert p.fitness == pytest.approx(cli["fitness"])
    assert p.paths == [s["path"] for s in cli["sections"]]
    assert p.motor_steps == cli["motor_steps"]
    assert p.criteria == pytest.approx({k: sum(s["criteria"][k] for s in cli["sections"])
                                        for k in p.criteria})
    assert p.startup_seconds >= 0 and p.seconds > 0


@pytest.mark.parametrize(("options", "names"), [
    ({"preset": 7, "presets": 3}, "presets"),
    ({"steps_per_mov": 35}, "steps_per_mov"),
])
def test_a_misspelt_option_is_refused_by_name(options, names):
    with pytest.raises(ParameterError, match=f"'{names}' unknown; expected one of env, "):
        crplan.api.plan((3, 14), **options)


def test_the_cli_options_reach_the_plan():
    p = crplan.api.plan((3, 14), env=1, sections=2, start=(50, 47), planner="ga", seed=3,
                        params={"population": 10}, judgements=["distance:motor=3"],
                        steps_per_move=70, radius=100.0, composition="rotate")
    assert p.result.params["population"] == 10 and p.result.seed == 3
    assert p.weights != [1.0, 1.0, 1.0, 1.0]


def test_a_robot_is_planned_from_its_pose_and_its_environment_is_the_stores(tmp_path):
    db = tmp_path / "w.db"
    crplan.api.add_robot(db, "arm", env=2, sections=1)
    p = crplan.api.plan((31,), db=db, robot="arm", planner="optimal")
    assert p.paths == [[30, 31]]
    with pytest.raises(ParameterError, match="environment"):
        crplan.api.plan((31,), db=db, robot="arm", env=1)
    assert crplan.api.wear(db=db, robot="arm").moves == 0  # planning records nothing


def test_evaluate_scores_a_plans_paths_as_the_planner_did():
    p = crplan.api.plan(**PLAN)
    e = crplan.api.evaluate(p.paths, env=1, sections=2, preset=7)
    assert e.valid
    assert e.fitness == pytest.approx(p.fitness)
    assert e.criteria == pytest.approx(p.criteria)


def test_execute_drives_the_board_and_wear_reads_what_it_measured(tmp_path):
    db, port = tmp_path / "arm.db", f"sim://?state={tmp_path}/board.json"
    crplan.api.add_robot(db, "arm", env=1, sections=2)
    crplan.api.home(db=db, robot="arm", port=port)
    done = crplan.api.execute((3, 14), db=db, robot="arm", port=port, preset=7)
    assert not done.aborted
    w = crplan.api.wear(db=db, robot="arm")
    assert w.pose == (3, 14) and w.moves == 1
    assert w.motor_positions == [[-210, 280], [-140, 350]]  # the README's walkthrough
    assert all(n > 0 for row in w.motor_steps for n in row)  # every motor turned
    assert sum(map(sum, w.segment_traversals)) == sum(len(p) - 1 for p in done.plan.paths)


def test_execute_checks_the_plan_before_the_board_is_touched(tmp_path):
    db, state = tmp_path / "arm.db", tmp_path / "board.json"
    crplan.api.add_robot(db, "arm", env=1, sections=2)
    with pytest.raises(CrplanError):
        crplan.api.execute((3, 999), db=db, robot="arm", port=f"sim://?state={state}")
    assert not state.exists()
