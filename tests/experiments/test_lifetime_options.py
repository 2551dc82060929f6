"""``simulate``'s options (stop at maintenance, criteria profile, resolution), F per plan
among its metrics, and ``crplan lifetime compare`` writing each setting as it finishes."""

from __future__ import annotations

import json

import numpy as np
import pytest

from crplan.cli.main import main
from crplan.errors import ParameterError
from crplan.experiments import lifetime
from crplan.experiments.lifetime import Setting, simulate

SHORTEST = Setting("optimal", (1.0, 0.0, 0.0, 0.0))


def test_stop_at_maintenance_ends_the_run_where_maintenance_is_due():
    full = simulate(2, 2, SHORTEST, 200, seed=3, segment_limit=12)
    stopped = simulate(2, 2, SHORTEST, 200, seed=3, segment_limit=12,
                       stop_at_maintenance=True)
    due = full["tasks_to_maintenance"]
    assert due is not None and due < 200
    assert (full["tasks_run"], full["stop_at_maintenance"]) == (200, False)  # today's default
    assert stopped["tasks_to_maintenance"] == stopped["tasks_run"] == due
    assert stopped["tasks"] == 200 and stopped["max_segment_wear"] == 12
    # the same run as one of exactly `due` tasks: the same goals and draws, cut short
    short = simulate(2, 2, SHORTEST, due, seed=3, segment_limit=12)
    assert stopped["traversals"] == short["traversals"]
    assert stopped["motor_steps"] == short["motor_steps"]


def test_a_run_that_never_reaches_maintenance_runs_every_task_when_asked_to_stop():
    r = simulate(2, 1, SHORTEST, 20, seed=1, segment_limit=10_000, stop_at_maintenance=True)
    assert (r["tasks_run"], r["tasks_to_maintenance"]) == (20, None)


def test_the_paper_profile_measures_at_its_radius_and_counts_moves():
    from crplan.geometry.environments import build_environment
    from crplan.geometry.section import SectionParameters

    tasks = 40
    paper = simulate(2, 1, SHORTEST, tasks, seed=2, segment_limit=None, profile="paper")
    default = simulate(2, 1, SHORTEST, tasks, seed=2, segment_limit=None)
    assert paper["profile"] == "paper"
    walked = np.asarray(paper["traversals"][0])  # every path reaches its goal here
    for radius, run in ((350.0, paper), (140.0, default)):
        lengths = build_environment(2, SectionParameters(radius=radius)).edge_lengths()
        assert run["criteria_means"]["distance"] == pytest.approx(
            np.asarray(run["traversals"][0]) @ lengths / tasks)
    assert paper["criteria_means"]["distance"] > 2 * default["criteria_means"]["distance"]
    # the paper's f_mot is one per move; crplan's the steps (70 a move, no wear yet)
    assert paper["criteria_means"]["motor"] == pytest.approx(walked.sum() / tasks)
    assert paper["criteria_means"]["motor"] == pytest.approx(
        sum(paper["motor_steps"][0]) / 70 / tasks)


def test_steps_per_move_sets_the_environments_resolution():
    from crplan.geometry.environments import build_environment
    from crplan.geometry.section import SectionParameters

    r = simulate(2, 1, SHORTEST, 15, seed=1, segment_limit=None, steps_per_move=35)
    env = build_environment(2, SectionParameters(steps_per_move=35))
    assert r["steps_per_move"] == 35 and env.n_points == 221  # K = 10: 2K^2 + 2K + 1
    assert len(r["traversals"][0]) == env.n_edges
    assert all(s % 35 == 0 for s in r["motor_steps"][0]) and any(
        s % 70 for s in r["motor_steps"][0])


def test_fitness_per_plan_is_the_recorded_moves_mean(tmp_path):
    from crplan.wear.store import WearStore

    db = str(tmp_path / "life.db")
    w = (0.25, 0.25, 0.25, 0.25)
    r = simulate(2, 2, Setting("astar", w), 30, seed=5, db=db)
    with WearStore.open(db) as store:
        moves = store.moves(store.robots()[0].name)
    assert r["fitness_mean"] == pytest.approx(np.mean([m["fitness"] for m in moves]))
    assert list(r["criteria_means"]) == ["distance", "motor", "mechanical", "accuracy"]
    for name, mean in r["criteria_means"].items():
        assert mean == pytest.approx(np.mean([m["criteria"][name] for m in moves]))
    # F is the weighted sum of the criteria, plan by plan, so also on average
    assert r["fitness_mean"] == pytest.approx(
        sum(wi * m for wi, m in zip(w, r["criteria_means"].values())))


@pytest.mark.parametrize("options, message", [
    ({"profile": "papers"}, "profile 'papers': expected one of default, paper"),
    ({"steps_per_move": 33}, "steps_per_move 33: motor_range / (2 * steps_per_move)"),
    ({"steps_per_move": 0}, "steps_per_move 0: expected a whole number of steps > 0"),
    ({"stop_at_maintenance": "yes"}, "stop_at_maintenance 'yes': expected true or false"),
    ({"stop_after": 3}, "lifetime option 'stop_after': expected one of stop_at_maintenance"),
])
def test_impossible_options_are_one_line_errors_before_anything_runs(tmp_path, options,
                                                                     message):
    db = tmp_path / "life.db"
    with pytest.raises(ParameterError) as info:
        simulate(2, 2, SHORTEST, 10, db=str(db), **options)
    assert message in str(info.value) and "\n" not in str(info.value)
    assert not db.exists()


def test_a_profile_and_own_criteria_together_are_refused():
    s = Setting("optimal", (1.0, 1.0), criteria=("distance", "wear_spreading"))
    with pytest.raises(ParameterError, match="brings its own four criteria"):
        simulate(2, 1, s, 5, profile="paper")


def test_lifetime_flags(capsys):
    code = main(["lifetime", "--env", "2", "--tasks", "60", "--planner", "optimal",
                 "--weights", "1,0,0,0", "--segment-limit", "8", "--stop-at-maintenance",
                 "--profile", "paper", "--steps-per-move", "35", "--json", "--no-progress"])
    data = json.loads(capsys.readouterr().out)
    assert code == 0
    assert data["tasks"] == 60 and data["tasks_run"] == data["tasks_to_maintenance"] < 60
    assert data["fitness_mean"] > 0
    for bad in (["--steps-per-move", "33"], ["--profile", "nope"], ["--steps-per-move", "0"]):
        assert main(["lifetime", "--tasks", "5", *bad]) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1, err


def test_compare_writes_each_setting_as_it_finishes(tmp_path, monkeypatch):
    """The second simulation starts only after the first's row is on disk: checked from
    inside the second call (the synchronisation point), not by waiting."""
    out = tmp_path / "cmp"
    real = lifetime.simulate
    seen: list[tuple[list[str], list[str]]] = []

    def watched(*args, **kwargs):
        if (out / "lifetime.jsonl").exists():
            lines = (out / "lifetime.jsonl").read_text().splitlines()
            csv_rows = (out / "lifetime.csv").read_text().splitlines()
            seen.append(([json.loads(x)["setting"] for x in lines], csv_rows))
        else:
            seen.append(([], []))
        return real(*args, **kwargs)

    monkeypatch.setattr(lifetime, "simulate", watched)
    # the baseline (the shortest setting) second: the first is written before it exists
    code = main(["lifetime", "compare", "--env", "2", "--tasks", "30", "--segment-limit", "4",
                 "--out", str(out), "--setting", "astar::other", "--setting",
                 "optimal:1,0,0,0:shortest", "--no-progress"])
    assert code == 0
    assert seen[0] == ([], [])  # nothing before the first finished
    names, csv_rows = seen[1]  # as the second began: the first, whole
    assert names == ["other"]
    assert len(csv_rows) == 2 and csv_rows[1].startswith("other,astar,")
    final = [json.loads(x) for x in (out / "lifetime.jsonl").read_text().splitlines()]
    assert [r["setting"] for r in final] == ["other", "shortest"]
    assert final[1]["maintenance_ratio_vs_shortest"] == 1.0  # filled in once it ran
    assert not list(out.glob(".*"))  # no temporary file left


def test_compare_shows_progress_on_stderr_unless_told_not_to(capsys):
    args = ["lifetime", "compare", "--env", "2", "--tasks", "5", "--json",
            "--setting", "optimal:1,0,0,0:shortest", "--setting", "astar::other"]
    assert main(args) == 0
    captured = capsys.readouterr()
    assert "settings: 100%" in captured.err and "2/2" in captured.err
    assert "shortest:" in captured.err and "/5 " in captured.err  # a setting's tasks
    assert len(json.loads(captured.out)) == 2  # stdout stays the JSON
    assert main([*args, "--no-progress"]) == 0
    assert capsys.readouterr().err == ""


def test_each_limit_has_its_own_task_and_a_run_to_both_stops_at_the_later():
    both = simulate(2, 2, SHORTEST, 300, seed=3, segment_limit=12, motor_limit=6000,
                    stop_at_every_limit=True)
    seg, mot = both["tasks_to_segment_limit"], both["tasks_to_motor_limit"]
    assert seg is not None and mot is not None and seg != mot
    assert both["tasks_to_maintenance"] == min(seg, mot)
    assert both["tasks_run"] == max(seg, mot) and both["maintenance_note"] is None
    # each limit alone, stopped at maintenance, is due where the run to both saw it
    alone = simulate(2, 2, SHORTEST, 300, seed=3, segment_limit=12, motor_limit=None,
                     stop_at_maintenance=True)
    assert alone["tasks_to_maintenance"] == alone["tasks_to_segment_limit"] == seg
    assert alone["tasks_to_motor_limit"] is None


def test_a_run_not_due_says_why():
    r = simulate(2, 1, SHORTEST, 5, seed=1, segment_limit=10_000, motor_limit=10**9,
                 stop_at_maintenance=True)
    assert r["tasks_to_maintenance"] is None
    assert r["maintenance_note"].startswith("not due within the 5 tasks run: most-worn "
                                            "segment ")
    assert "of 10000 traversals" in r["maintenance_note"]
    assert "of 1000000000 steps" in r["maintenance_note"]
    none = simulate(2, 1, SHORTEST, 3, seed=1, segment_limit=None)
    assert none["maintenance_note"].startswith("no limit given")


def test_the_command_says_why_maintenance_was_not_due(capsys):
    assert main(["lifetime", "--env", "2", "--tasks", "4", "--stop-at-maintenance",
                 "--no-progress"]) == 0
    out = capsys.readouterr().out
    assert "tasks_to_maintenance: none" in out
    assert "maintenance_note: not due within the 4 tasks run: most-worn segment " in out
    assert "of 500 traversals" in out
    main(["lifetime", "--help"])
    assert "traversals (>= 1, default 500)" in " ".join(capsys.readouterr().out.split())
