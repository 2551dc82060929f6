"""``crplan paper replay``: the published paths under a profile against Table 4 (the
paper's F read from tests/data, not from the package)."""

import csv
import json
from pathlib import Path

import numpy as np
import pytest

from crplan.cli.main import main
from crplan.experiments.paper import replay_table4
from crplan.geometry.environments import build_environment

DATA = Path(__file__).resolve().parents[1] / "data"


@pytest.fixture(scope="module")
def paper_replay():
    return replay_table4("paper")


def _table4():
    out = {}
    for r in csv.DictReader((DATA / "table4_fitness.csv").read_text().splitlines()):
        for e in (1, 2):
            for planner in ("ga", "astar"):
                out[(e, int(r["sections"]), int(r["combination"]), planner)] = float(
                    r[f"env{e}_{planner}"])
    return out


def _row(result, e, s, c, planner):
    return next(r for r in result["rows"] if (r["environment"], r["sections"],
                                               r["combination"], r["planner"]) ==
                (e, s, c, planner))


@pytest.mark.parametrize("key", [(1, 2, 1, "astar"), (1, 4, 15, "astar"),
                                 (2, 2, 4, "astar"), (2, 4, 12, "astar"),
                                 (1, 2, 9, "ga"), (1, 2, 12, "ga")])
def test_rows_that_test_the_fit_match_the_paper(paper_replay, key):
    row = _row(paper_replay, *key)
    assert row["tested"]  # its F is not what fixed its path's counts
    assert row["paper_fitness"] == _table4()[key]
    assert row["replayed_fitness"] == pytest.approx(row["paper_fitness"], rel=1e-3)
    assert row["path_valid"]


def test_summary(paper_replay):
    s = paper_replay["summary"]
    assert len(paper_replay["rows"]) == 120
    assert s["astar"] == {"rows": 60, "within": 60, "worst": pytest.approx(
        s["astar"]["worst"])}
    assert s["astar"]["worst"] < 0.01
    assert s["ga_valid"]["rows"] == 57 and s["ga_valid"]["within"] >= 50
    assert len(s["invalid_paths"]) == 3
    # held out: counts fitted on A* rows only predict the GA rows less well
    assert s["ga_valid_held_out"]["within"] < s["ga_valid"]["within"]


def test_default_profile_is_crplan_criteria_without_wear():
    result = replay_table4("default")
    row = _row(result, 1, 2, 15, "astar")  # weights 1, 1, 1, 1; goal reached
    env = build_environment(1)
    paths = json.loads((DATA / "appendix_paths.json").read_text())["records"]
    rec = next(r for r in paths if (r["environment"], r["sections"], r["combination"],
                                    r["planner"]) == (1, 2, 15, "A*"))
    length = sum(float(np.linalg.norm(np.diff(env.points[p], axis=0), axis=1).sum())
                 for p in rec["paths"])
    moves = sum(len(p) - 1 for p in rec["paths"])
    assert row["replayed_fitness"] == pytest.approx(length + 70 * moves + moves)
    assert "tested" not in row


def test_cli_json(capsys):
    assert main(["paper", "replay", "--profile", "default", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["profile"] == "default"
    assert set(out["rows"][0]) >= {"environment", "sections", "combination", "planner",
                                   "paper_fitness", "replayed_fitness", "relative_error",
                                   "path_valid"}
    assert main(["paper", "replay", "--profile", "nope"]) == 2


@pytest.mark.parametrize("wins,losses", [(9, 1), (5, 5), (0, 7), (30, 12), (3000, 2900),
                                         (1, 0), (0, 0)])
def test_sign_test_against_scipy(wins, losses):
    from scipy.stats import binomtest

    from crplan.experiments.paper import sign_test

    expected = 1.0 if wins + losses == 0 else binomtest(wins, wins + losses, 0.5).pvalue
    assert sign_test(wins, losses) == pytest.approx(expected, rel=1e-9)


def test_bootstrap_interval_against_scipy():
    from scipy.stats import bootstrap

    from crplan.experiments.paper import bootstrap_interval

    values = np.array([1580.0, 1602.5, 1559.5, 1640.0, 1611.0])
    lo, hi = bootstrap_interval(values, np.random.default_rng(1), resamples=20000)
    ref = bootstrap((values,), np.mean, confidence_level=0.95, n_resamples=20000,
                    method="percentile", random_state=np.random.default_rng(2))
    assert lo == pytest.approx(ref.confidence_interval.low, abs=3.0)
    assert hi == pytest.approx(ref.confidence_interval.high, abs=3.0)
    assert bootstrap_interval([2.0, 2.0, 2.0], np.random.default_rng(0)) == (2.0, 2.0)
