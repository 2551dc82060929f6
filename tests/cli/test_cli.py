import json
import subprocess
import sys

import pytest

from tests.cli_runner import run


def test_env_info_json(capsys):
    code, out, _ = run(capsys, "env", "info", "--env", "1", "--json")
    assert code == 0
    d = json.loads(out)
    assert d == {"environment": 1, "steps_per_move": 70, "motor_range": 700, "radius": 140.0,
                 "points": 165, "edges": 180, "multi_path": 37,
                 "single_path": {"motor1_first": 64, "motor2_first": 64}, "straight_up": 82}


def test_env_show(capsys):
    code, out, _ = run(capsys, "env", "show", "--env", "1", "--index", "50", "--json")
    d = json.loads(out)
    assert code == 0 and d["class"] == "motor1_first"
    assert {n["index"] for n in d["neighbours"]} == {46, 72}
    assert all(n["steps"] == 70 for n in d["neighbours"])


def test_check_path_exit_codes(capsys):
    code, out, _ = run(capsys, "env", "check-path", "--env", "1", "--path", "50,72,79", "--json")
    assert code == 0 and json.loads(out) == {"valid": True, "first_invalid_step": None}
    code, out, _ = run(capsys, "env", "check-path", "--env", "1", "--path", "50,72,3", "--json")
    assert code == 1 and json.loads(out)["first_invalid_step"] == [72, 3]
    code, _, err = run(capsys, "env", "check-path", "--env", "1", "--path", "50,999")
    assert code == 2 and "999" in err and err.count("\n") == 1


def test_tip_and_nearest(capsys):
    code, out, _ = run(capsys, "env", "tip", "--env", "1", "--sections", "2", "--index", "82,82",
                       "--json")
    assert json.loads(out)["tip"] == pytest.approx([0, 0, 280])
    code, out, _ = run(capsys, "env", "nearest", "--env", "1", "--sections", "2", "--point",
                       "0,0,280", "--k", "3", "--json")
    c = json.loads(out)["candidates"]
    assert c[0]["index"] == [82, 82] and c[0]["error"] == pytest.approx(0, abs=1e-9)
    assert [x["error"] for x in c] == sorted(x["error"] for x in c)


@pytest.mark.parametrize("argv,needle", [
    (["env", "info", "--steps-per-move", "33"], "steps_per_move 33"),
    (["env", "info", "--radius", "-5"], "radius -5"),
    (["env", "show", "--index", "500"], "index 500"),
    (["env", "check-path", "--path", ""], "at least one"),
    (["env", "tip", "--sections", "2", "--index", "1,2,3"], "expected 2 indices"),
    (["env", "nearest", "--point", "1,2"], "X,Y,Z"),
    (["env", "info", "--env", "3"], "environment '3': expected one of"),  # parse_kind's
    (["ahp", "--matrix", "1,3,5;1/3,1,9;1/5,1/9,1"], "consistency ratio 0.280"),
    (["ahp", "--matrix", "1,3;3,1"], "not reciprocal"),
    (["ahp", "--judgement", "distance:speed=3"], "speed"),
    (["ahp", "--preset", "0"], "preset 0"),
    (["plan", "--goal", "3,14", "--planner", "dfs"], "planner 'dfs'"),
    (["plan", "--goal", "3,999"], "999"),
    (["plan", "--goal", "3,14", "--weights", "1,1"], "expected 4"),
    (["plan", "--goal", "3,14", "--db", "x.db"], "--db and --robot"),
    (["wear", "show", "--db", "/nonexistent/x.db", "--robot", "r"], "does not exist"),
])
def test_bad_input_is_one_line_exit_2(capsys, argv, needle):
    code, _, err = run(capsys, *argv)
    assert code == 2
    assert needle in err
    assert err.count("\n") == 1 and "Traceback" not in err


def test_ahp_paper_example(capsys):
    code, out, _ = run(capsys, "ahp", "--matrix", "1,3,5;1/3,1,9;1/5,1/9,1",
                       "--allow-inconsistent", "--json")
    d = json.loads(out)
    assert code == 0 and [round(w, 3) for w in d["weights"]] == [0.589, 0.344, 0.067]
    assert d["cr"] == pytest.approx(0.28, abs=0.005) and d["consistent"] is False
    assert set(d) == {"criteria", "weights", "lambda_max", "ci", "cr", "consistent"}


def test_plan_json_contract(capsys, tmp_path):
    code, out, _ = run(capsys, "plan", "--env", "1", "--sections", "2", "--start", "50,47",
                       "--goal", "3,14", "--preset", "7", "--planner", "astar", "--json",
                       "--plot", str(tmp_path / "p.png"))
    d = json.loads(out)
    assert code == 0
    for key in ("planner", "environment", "weights", "seed", "seconds", "fitness", "sections"):
        assert key in d
    assert d["weights"] == [0.45, 0.05, 0.05, 0.45]
    s = d["sections"][0]
    for key in ("start", "goal", "path", "reached", "valid", "criteria", "fitness"):
        assert key in s
    assert set(s["criteria"]) == {"distance", "motor", "mechanical", "accuracy"}
    assert d["fitness"] == pytest.approx(sum(x["fitness"] for x in d["sections"]))
    assert (tmp_path / "p.png").stat().st_size > 10_000


def test_wear_cycle_and_execute(capsys, tmp_path):
    db = str(tmp_path / "f.db")
    assert run(capsys, "wear", "init", "--db", db, "--robot", "r", "--env", "2")[0] == 0
    code, out, _ = run(capsys, "plan", "--db", db, "--robot", "r", "--goal", "40,20",
                       "--planner", "optimal", "--execute", "--json")
    assert code == 0 and json.loads(out)["move_id"] == 1
    code, out, _ = run(capsys, "wear", "show", "--db", db, "--robot", "r", "--json")
    d = json.loads(out)
    assert d["pose"] == [40, 20] and d["moves"] == 1 and sum(map(sum, d["motor_steps"])) > 0
    code, out, _ = run(capsys, "wear", "export", "--db", db, "--format", "csv")
    assert code == 0 and out.splitlines()[0].startswith("robot,move")
    assert run(capsys, "wear", "reset", "--db", db, "--robot", "r")[0] == 2
    assert run(capsys, "wear", "reset", "--db", db, "--robot", "r", "--yes")[0] == 0
    code, _, err = run(capsys, "wear", "show", "--db", db, "--robot", "ghost")
    assert code == 2 and "ghost" in err


def test_console_script_help():
    out = subprocess.run([sys.executable, "-m", "crplan.cli.main", "--help"],
                         capture_output=True, text=True, check=True).stdout
    assert "plan" in out and "ahp" in out and "wear" in out


def test_plan_with_criteria_by_name(capsys):
    code, out, _ = run(capsys, "plan", "--env", "2", "--goal", "40,20", "--planner", "optimal",
                       "--criteria", "distance,accuracy", "--weights", "1,1", "--json")
    d = json.loads(out)
    assert code == 0 and d["weights"] == [1.0, 1.0]
    assert set(d["sections"][0]["criteria"]) == {"distance", "accuracy"}
    code, _, err = run(capsys, "plan", "--goal", "3,14", "--criteria", "distance,speed")
    assert code == 2 and "criterion 'speed'" in err and err.count("\n") == 1
    code, _, err = run(capsys, "plan", "--goal", "3,14", "--criteria", "distance", "--preset", "3")
    assert code == 2 and "preset 3" in err


def _compare(capsys, *extra):
    return run(capsys, "lifetime", "compare", "--env", "2", "--tasks", "40", "--segment-limit",
               "4", "--setting", "astar:0.1,0.3,0.5,0.1:mech", "--setting",
               "optimal:2,0,0,0:short", "--setting", "wear-spreading", "--json",
               "--no-progress", *extra)


def test_lifetime_baseline_is_explicit(capsys):
    code, out, _ = _compare(capsys)  # default: the distance-only optimal setting
    rows = {r["setting"]: r for r in json.loads(out)}
    assert code == 0
    short = rows["short"]["tasks_to_maintenance"]
    assert short and rows["short"]["maintenance_ratio_vs_shortest"] == 1.0
    for r in rows.values():
        if r["tasks_to_maintenance"]:
            assert r["maintenance_ratio_vs_shortest"] == r["tasks_to_maintenance"] / short
    code, out, _ = _compare(capsys, "--baseline", "mech")
    rows = {r["setting"]: r for r in json.loads(out)}
    assert code == 0 and rows["mech"]["maintenance_ratio_vs_shortest"] == 1.0
    code, _, err = _compare(capsys, "--baseline", "ghost")
    assert code == 2 and "baseline 'ghost'" in err and "'short'" in err


def test_env_accepts_registered_kinds_as_text(capsys):
    code, out, _ = run(capsys, "env", "info", "--env", " 2", "--json")
    assert code == 0 and json.loads(out)["points"] == 61
