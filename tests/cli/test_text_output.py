"""Text a person reads (issue 30): units on numbers, no Python reprs, long paths
summarised (whole in --json), what ``wear show`` leaves out said."""

from __future__ import annotations

import json
import re

from tests.cli_runner import run

PAPER = ["plan", "--env", "1", "--sections", "2", "--start", "50,47", "--goal", "3,14",
         "--preset", "7", "--planner", "astar"]
#: A Python repr where a person reads text.
REPRS = re.compile(r"\bNone\b|\bTrue\b|\bFalse\b|\{'|': ")


def test_plan_text_has_units_and_the_start_up_apart(capsys):
    code, out, _ = run(capsys, *PAPER)
    assert code == 0
    head, *sections = out.splitlines()
    assert re.fullmatch(r"astar: F = [\d.]+ \([\d.]+ ms; start-up [\d.]+ m?s\), reached the "
                        r"goal: yes", head), head
    for line in sections:
        assert re.search(r"distance [\d.]+ mm, motor [\d.]+ steps, mechanical [\d.]+ "
                         r"traversals, accuracy [\d.]+ mm; F [\d.]+\]$", line), line
    assert not REPRS.search(out)


def test_a_long_path_is_summarised_in_text_and_whole_in_json(capsys):
    argv = ["plan", "--env", "1", "--sections", "1", "--steps-per-move", "14", "--start",
            "1", "--goal", "3000", "--planner", "astar"]
    code, out, _ = run(capsys, *argv)
    assert code == 0
    code, js, _ = run(capsys, *argv, "--json")
    path = json.loads(js)["sections"][0]["path"]
    assert len(path) > 20
    line = out.splitlines()[1]
    assert f"... {' '.join(map(str, path[-5:]))} ({len(path)} points; all of them with " \
           f"--json)" in line
    assert line.startswith(f"  section 1: {' '.join(map(str, path[:5]))} ...")


def test_a_goal_point_plan_says_what_accuracy_and_tip_error_measure(capsys):
    code, out, _ = run(capsys, "plan", "--env", "2", "--goal-point", "100,50,150",
                       "--weights", "0.45,0.05,0.05,0.45", "--planner", "astar")
    assert code == 0
    lines = out.splitlines()
    for line in lines[1:3]:
        assert re.search(r"accuracy [\d.]+ mm to its goal \d+;", line), line
    assert re.fullmatch(r"  tip error [\d.]+ mm: the tip at the sections' goals from the "
                        r"goal point \(100, 50, 150\) mm", lines[3])
    assert not REPRS.search(out)


def test_env_show_prints_no_repr(capsys):
    code, out, _ = run(capsys, "env", "show", "--env", "1", "--index", "50")
    assert code == 0
    assert "motor coordinates (moves of 70 steps) motor1_first [-3, 2]" in out
    assert not REPRS.search(out)


def test_wear_show_says_what_it_leaves_out_and_lists_all(capsys, tmp_path):
    db = str(tmp_path / "w.db")
    assert run(capsys, "wear", "init", "--db", db, "--robot", "r", "--env", "1")[0] == 0
    assert run(capsys, "plan", "--db", db, "--robot", "r", "--goal", "3,14", "--preset",
               "7", "--execute")[0] == 0
    code, out, _ = run(capsys, "wear", "show", "--db", db, "--robot", "r", "--top", "3")
    assert code == 0
    assert "segments traversed: 14; the 3 most traversed (--all lists every one):" in out
    assert len(re.findall(r"segment s\d", out)) == 3
    code, out, _ = run(capsys, "wear", "show", "--db", db, "--robot", "r", "--all")
    assert "segments traversed: 14:" in out
    assert len(re.findall(r"segment s\d .*: 1 traversals", out)) == 14
    code, out, _ = run(capsys, "wear", "show", "--db", db, "--robot", "r", "--json")
    assert json.loads(out)["segments_traversed"] == 14
