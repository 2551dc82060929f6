"""The bad CLI inputs issue 14 lists, one named case each: the answer (exit code and a
word of the one-line message), and nothing changed where nothing should change."""

import pytest

from tests.hostile.harness import Workspace

PLAN = ["plan", "--env", "1", "--sections", "2", "--goal", "3,14"]
ARM = ["--db", "fleet.db", "--robot", "arm"]

CASES = {
    # tracebacks before
    "point-huge": (["env", "nearest", "--env", "1", "--sections", "2", "--point",
                    "1e308,1e308,1e308"], 2, "within"),
    "goal-point-huge": (["plan", "--env", "1", "--goal-point", "1e200,0,0"], 2, "within"),
    "plot-unknown-ext": ([*PLAN, "--plot", "p.txt"], 2, ".png"),
    "env-plot-unknown-ext": (["env", "plot", "--env", "1", "--out", "x.txt"], 2, ".png"),
    "env-plot-out-folder": (["env", "plot", "--env", "1", "--out", "sub"], 2, "sub"),
    "seed-negative": ([*PLAN, "--seed", "-1"], 2, "0..9223372036854775807"),
    "seed-huge": ([*PLAN, "--seed", str(2**70)], 2, "seed"),
    "judgement-1e400": ([*PLAN, "--judgement", "distance:motor=1e400"], 2, "positive number"),
    "judgement-zero": ([*PLAN, "--judgement", "distance:motor=0"], 2, "positive number"),
    "judgement-div0": (["ahp", "--judgement", "distance:motor=1/0"], 2, "positive"),
    "matrix-1e400": (["ahp", "--matrix", "1,1e400;1e-400,1", "--allow-outside-scale"], 2,
                     "matrix entry"),
    "top-beyond-sqlite": (["wear", "show", *ARM, "--top", str(2**64)], 2, "0..100000"),
    "top-negative": (["wear", "show", *ARM, "--top", "-1"], 2, "0..100000"),
    "lifetime-out-is-file": (["lifetime", "--tasks", "2", "--out", "notes.txt",
                              "--no-progress"], 2, "is a file"),
    "reproduce-out-is-file": (["reproduce", "--out", "notes.txt"], 2, "is a file"),
    "bench-out-is-file": (["bench", "--out", "notes.txt"], 2, "is a file"),
    "view-out-folder": (["view", "--env", "1", "--out", "sub"], 2, ".html"),
    "view-plan-missing": (["view", "--env", "1", "--plan", "nope.json", "--out", "v.html"], 2,
                          "does not exist"),
    "view-plan-not-json": (["view", "--env", "1", "--plan", "notes.txt", "--out", "v.html"],
                           2, "expected the JSON"),
    "view-plan-wrong-sections": (["view", "--env", "1", "--sections", "3", "--plan",
                                  "plan.json", "--out", "v.html"], 2, "sections"),
    "view-plan-other-environment": (["view", "--env", "2", "--plan", "plan.json", "--out",
                                     "v.html"], 2, "Environment 1"),
    # recorded then crashed before
    "execute-then-bad-plot": (["plan", *ARM, "--goal", "50,47", "--execute", "--plot",
                               "bad.ext"], 2, ".png"),
    "execute-then-plot-in-file": (["plan", *ARM, "--goal", "50,47", "--execute", "--plot",
                                   "notes.txt/p.png"], 2, "is a file"),
    # hangs and memory blow-ups before
    "ga-generations-huge": ([*PLAN, "--planner", "ga", "--param", "generations=100000000"], 2,
                            "0..10000"),
    "ga-population-huge": ([*PLAN, "--planner", "ga", "--param", "population=10000",
                            "--param", "generations=10000"], 2, "evaluations"),
    "nearest-8-sections": (["env", "nearest", "--env", "1", "--sections", "8", "--point",
                            "0,0,300"], 2, "GiB"),
    "goal-point-8-sections": (["plan", "--env", "1", "--sections", "8", "--goal-point",
                               "0,0,300"], 2, "GiB"),
    "sections-huge": (["env", "tip", "--sections", "1000000000", "--index", "1"], 2, "1..16"),
    "resolution-huge": (["env", "info", "--steps-per-move", "1", "--motor-range", "7000000"],
                        2, "at most 700"),
    "k-huge": (["env", "nearest", "--point", "0,0,100", "--k", "100000000"], 2, "1..1000"),
    "candidates-huge": (["plan", "--env", "1", "--goal-point", "0,0,200", "--candidates",
                         "1000000"], 2, "1..100"),
    "tasks-huge": (["lifetime", "--tasks", "100000000000"], 2, "1..10000000"),
    # misleading before
    "weights-1e308": ([*PLAN, "--weights", "1e308,1,1,1"], 2, "at most 1e+09"),
    "weights-all-zero": ([*PLAN, "--weights", "0,0,0,0"], 2, "all zero"),
    "weights-negative": ([*PLAN, "--weights=-1,1,1,1"], 2, ">= 0"),
    "weights-nan": ([*PLAN, "--weights", "nan,1,1,1"], 2, "finite"),
    # junk accepted before
    "path-empty-item": (["env", "check-path", "--path", "50,,72"], 2, "empty item"),
    "path-trailing-comma": (["env", "check-path", "--path", "50,72,"], 2, "empty item"),
    "param-bool-maybe": ([*PLAN, "--planner", "ga", "--param", "repair_to_goal=maybe"], 2,
                         "true or false"),
    "param-nan": ([*PLAN, "--planner", "ga", "--param", "mutation_rate=NaN"], 2, "0..1"),
    "param-bad-name": ([*PLAN, "--param", "=3"], 2, "NAME=VALUE"),
    "param-twice": ([*PLAN, "--planner", "ga", "--param", "population=4", "--param",
                     "population=5"], 2, "twice"),
    "motor-limit-zero": (["lifetime", "--motor-limit", "0", "--tasks", "2"], 2, ">= 1"),
    "robot-name-traversal": (["wear", "init", "--db", "fleet.db", "--robot",
                              "../../etc/passwd"], 2, "robot name"),
    "robot-name-html": (["wear", "init", "--db", "fleet.db", "--robot",
                         "<img src=x onerror=alert(1)>"], 2, "robot name"),
    "robot-name-blank": (["wear", "init", "--db", "fleet.db", "--robot", " "], 2, "robot name"),
    "robot-name-empty": (["wear", "init", "--db", "fleet.db", "--robot", ""], 2, "robot name"),
    "robot-name-nul": (["wear", "init", "--db", "fleet.db", "--robot", "a\x00b"], 2,
                       "robot name"),
    "robot-name-long": (["wear", "init", "--db", "fleet.db", "--robot", "a" * 65], 2,
                        "robot name"),
    # foreign files changed before
    "show-foreign": (["wear", "show", "--db", "foreign.db", "--robot", "arm"], 2,
                     "not a crplan wear store"),
    "show-foreign-wal": (["wear", "show", "--db", "foreign_wal.db", "--robot", "arm"], 2,
                         "not a crplan wear store"),
    "export-foreign": (["wear", "export", "--db", "foreign.db"], 2, "not a crplan"),
    "init-foreign": (["wear", "init", "--db", "foreign.db", "--robot", "x"], 2, "not a crplan"),
    "init-foreign-wal": (["wear", "init", "--db", "foreign_wal.db", "--robot", "x"], 2,
                         "not a crplan"),
    "init-text-file": (["wear", "init", "--db", "notes.txt", "--robot", "x"], 2, "not a"),
    "show-empty-file": (["wear", "show", "--db", "empty.db", "--robot", "arm"], 2,
                        "not a crplan"),
    "show-missing-file": (["wear", "show", "--db", "missing.db", "--robot", "arm"], 2,
                          "does not exist"),
    "export-missing-file": (["wear", "export", "--db", "missing.db"], 2, "does not exist"),
    "plan-missing-store": (["plan", "--db", "missing.db", "--robot", "arm", "--goal", "3,14"],
                           2, "does not exist"),
    "plan-store-is-folder": (["plan", "--db", "sub", "--robot", "arm", "--goal", "3,14"], 2,
                             "not a file"),
    "serve-foreign": (["serve", "--db", "foreign.db", "--port", "1"], 2, "not a crplan"),
    "serve-port": (["serve", "--db", "fleet.db", "--port", "70000"], 2, "1..65535"),
    "reset-unknown-robot": (["wear", "reset", "--db", "fleet.db", "--robot", "ghost", "--yes"],
                            2, "ghost"),
    "execute-wrong-start": (["plan", *ARM, "--start", "82,82", "--goal", "50,47", "--execute"],
                            2, "pose"),
}


@pytest.mark.parametrize("name", list(CASES))
def test_bad_input_is_one_line_and_changes_nothing(name):
    argv, code, needle = CASES[name]
    with Workspace() as ws:
        r = ws.cli(argv)
        ws.check(r, argv)
        assert r.code == code, f"{name}: {r.code} {r.err}"
        assert needle in r.err, f"{name}: {r.err!r}"


def test_spatial_goal_reports_the_tip_error_and_warns_outside(capsys):
    argv = ["plan", "--env", "1", "--goal-point", "10000,10000,10000", "--planner", "astar"]
    with Workspace() as ws:
        text = ws.cli(argv)
        ws.check(text, argv)
        as_json = ws.cli([*argv, "--json"])
        ws.check(as_json, argv)
    assert text.code == 0 and "tip error 17" in text.out
    assert "outside the workspace" in text.err and "280 mm" in text.err
    import json

    d = json.loads(as_json.out)
    assert d["tip_error"] > 17000 and d["goal_outside_workspace"] is True
    inside = ["plan", "--env", "1", "--goal-point", "0,50,250", "--json"]
    with Workspace() as ws:
        r = ws.cli(inside)
        ws.check(r, inside)
    d = json.loads(r.out)
    assert d["goal_outside_workspace"] is False and d["tip_error"] < 30 and r.err == ""


def test_view_escapes_a_script_in_a_plan_file():
    argv = ["view", "--env", "1", "--plan", "evil_plan.json", "--out", "v.html"]
    with Workspace() as ws:
        r = ws.cli(argv)
        ws.check(r, argv, may_change=["v.html"])
        html = (ws.root / "v.html").read_text()
    assert r.code == 0
    assert "</script><script>document.title" not in html
    assert "\\u003c/script\\u003e\\u003cscript\\u003edocument.title" in html


def test_execute_with_good_plot_records_once_and_writes_the_figure():
    argv = ["plan", *ARM, "--goal", "50,47", "--execute", "--plot", "p.png"]
    with Workspace() as ws:
        r = ws.cli(argv)
        ws.check(r, argv, may_change=["fleet.db", "p.png"])
        from crplan.wear.store import WearStore

        with WearStore.open(ws.root / "fleet.db", readonly=True) as s:
            assert s.move_count("arm") == 2 and s.robot("arm").pose == (50, 47)
    assert r.code == 0


@pytest.mark.parametrize("argv", [
    ["wear", "show", *ARM, "--json"], ["wear", "export"], ["wear", "export", "--format", "csv"],
    ["plan", *ARM, "--goal", "50,47"], ["view", *ARM, "--out", "sub/v.html"],
], ids=["show", "export-json", "export-csv", "plan", "view"])
def test_read_only_commands_leave_the_store_byte_for_byte(argv):
    argv = [*argv, "--db", "fleet.db"] if argv[:2] == ["wear", "export"] else argv
    with Workspace() as ws:
        r = ws.cli(argv)
        ws.check(r, argv, may_change=["sub/v.html"])
    assert r.code == 0, r.err
