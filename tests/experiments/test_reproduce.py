import csv
import json

import pytest

from crplan.cli.main import main
from crplan.experiments.reproduce import EXPECTED_FILES


@pytest.fixture(scope="module")
def quick_report(tmp_path_factory):
    """One ``crplan reproduce --quick`` run, shared by the tests that read its outputs.
    In this process (``--jobs 1``): a pool of two workers per stage cost this run 50 s
    of CPU against 31 s (and, on two busy cores, 83 s against 45 s); the stages' units
    in worker processes are test_same_seeds_same_tables's."""
    out = tmp_path_factory.mktemp("reproduce") / "results"
    assert main(["reproduce", "--quick", "--out", str(out), "--no-progress", "--jobs", "1"]) == 0
    return out


def test_reproduce_quick_writes_every_file(quick_report):
    out = quick_report
    for name in EXPECTED_FILES:
        assert (out / name).is_file(), name
        assert (out / name).stat().st_size > 0, name
    table4 = _rows(out, "table4.csv")
    assert len(table4) == 60
    assert {(r["environment"], r["sections"]) for r in table4} == {
        ("1", "2"), ("1", "4"), ("2", "2"), ("2", "4")}
    assert sorted({int(r["combination"]) for r in table4}) == list(range(1, 16))
    for r in table4:
        # the exact optimum bounds A*; the relaxed optimum bounds every GA run
        assert float(r["optimal"]) <= float(r["astar"]) * (1 + 1e-9)
        assert float(r["optimal_relaxed"]) <= float(r["ga_min"]) * (1 + 1e-9)
    figs = _rows(out, "figs19_20.csv")
    assert len(figs) == 60
    for r in figs:
        total = float(r["astar_better_mean"]) + float(r["equal_mean"]) + float(r["ga_better_mean"])
        assert abs(total - float(r["tasks"])) < 1e-9
    table5 = _rows(out, "table5.csv")
    assert len(table5) == 4 * 15 * 3
    claims = _rows(out, "claims.csv")
    assert all(c["verdict"] in ("holds", "does not hold", "not shown (sign test p >= 0.05)")
               for c in claims[:3])
    assert "sign test p " in claims[0]["numbers"]
    # the headline claim, per environment (quick: 2) and combination (1 and 3), computed
    headline = claims[3:]
    assert [c["claim"][:2] for c in headline] == ["4:", "4:"]
    assert all("Environment 2, combination" in c["claim"] for c in headline)
    for c in headline:
        assert c["verdict"].split(" (")[0] in ("holds", "does not hold", "not shown")
        for measure in ("first of both limits", "segment traversals", "motor steps"):
            assert f"by {measure}: GA " in c["numbers"]
    for r in table4:  # the GA's rows marked where it did not reach the goal
        share = float(r["ga_reached_share"])
        assert r["ga_goal"].startswith("reached") == (share == 1.0), r["ga_goal"]
        assert r["ga_goal"].startswith("NOT REACHED") == (share == 0.0), r["ga_goal"]
    paper4 = _rows(out, "table4_paper.csv")
    assert len(paper4) == 60
    for r in paper4:  # the exact optimum bounds A* under the paper profile too
        assert float(r["optimal"]) <= float(r["astar"]) * (1 + 1e-9)
    replay = _rows(out, "replay.csv")
    assert len(replay) == 240 and {r["profile"] for r in replay} == {"paper", "default"}
    table5 = _rows(out, "table5.csv")
    assert all(float(r["p10_seconds"]) <= float(r["median_seconds"]) <= float(r["p90_seconds"])
               for r in table5)
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["crplan_version"] and manifest["settings"]["seeds"] == [0, 1]
    html = (out / "report.html").read_text()
    pngs = sum(name.endswith(".png") for name in EXPECTED_FILES)
    assert html.count("data:image/png;base64,") == pngs and "http" not in html


def _seeded_tables(settings, jobs, out):
    """The tables of ``reproduce`` that its seeds decide, each made by the stage function
    that ``reproduce`` calls, and written as it writes them (CSV, 6 significant digits);
    not run: what no seed enters (the replay of the published paths, Table 5's timings,
    the figures and the report)."""
    from crplan.experiments import breakdown as B
    from crplan.experiments import paper as P
    from crplan.experiments import reproduce as R
    from crplan.experiments import resilience as L

    table4, paths, raw4 = R._table4(settings, jobs, False)
    raw_paper = [x for u in R._run_jobs([(P.unit_table4, (e, s, settings.seeds, "paper"))
                                         for e, s in P.ROBOTS], jobs, "", False) for x in u]
    figs, shares = R._figs19_20(settings, jobs, False)
    _, shares_paper = R._figs19_20(settings, jobs, False, "paper",
                                   settings.seeds[:settings.paper_task_seeds])
    lifetimes, _ = L.lifetime_tables(R._run_jobs(L.lifetime_jobs(
        settings.lifetime_envs, 2, tuple(range(settings.lifetime_seeds)),
        settings.lifetime_tasks, settings.lifetime_segment_limit,
        settings.lifetime_motor_limit), jobs, "", False))
    cc = R._cc_rerun(settings, jobs, False)
    tables = {"table4.csv": table4, "paths.csv": paths,
              "diversity.csv": R._diversity(raw4, settings), "figs19_20.csv": figs,
              "figs19_20_shares.csv": shares + shares_paper,
              "f_breakdown.csv": B.breakdown_rows(raw4, "default")
              + B.breakdown_rows(raw_paper, "paper"),
              "lifetimes.csv": lifetimes, "cc_table4.csv": cc["table4"],
              "cc_figs19_20.csv": cc["figs"]}
    out.mkdir()
    for name, rows in tables.items():
        assert name in EXPECTED_FILES, name
        R._write_csv(out / name, rows)
    return {name: (out / name).read_text() for name in tables}


def test_same_seeds_same_tables(tmp_path):
    """Stage by stage, the tables the seeds decide are the same whether the units run
    in two worker processes or one after another in this one (each unit seeded by its
    own arguments, whatever ran before it in the process)."""
    from crplan.experiments.paper import Settings

    s = Settings(seeds=(0,), tasks=3, timing_runs=1, resolutions=(11, 21), resolution_pairs=1,
                 lifetime_seeds=1, lifetime_tasks=5, lifetime_segment_limit=2,
                 lifetime_envs=(2,), cc_seeds=1)
    a = _seeded_tables(s, 2, tmp_path / "a")
    b = _seeded_tables(s, 1, tmp_path / "b")
    for name in a:
        assert a[name] == b[name], name
    # the tables hold results (the comparison can fail): GA runs, paths, lifetimes
    assert all(text.count("\n") > 1 for text in a.values())


def _rows(out, name):
    with (out / name).open(newline="") as f:
        return list(csv.DictReader(f))


def test_quick_report_has_the_lifetime_block(quick_report):
    from crplan.experiments.resilience import COMPARISONS, MEASURES, lifetime_settings

    lifetimes = _rows(quick_report, "lifetimes.csv")
    assert {r["setting"] for r in lifetimes} == {s.name for s in lifetime_settings()}
    assert len(lifetimes) == len(lifetime_settings()) * len(MEASURES)
    for r in lifetimes:  # the interval brackets the mean; tasks to maintenance within the run
        assert float(r["ci95_low"]) <= float(r["tasks_to_maintenance_mean"]) <= float(
            r["ci95_high"])
        assert 1 <= float(r["min"]) <= float(r["max"]) <= 60
    tests = _rows(quick_report, "lifetime_tests.csv")
    assert [(t["setting"], t["against"]) for t in tests] == [c for c in COMPARISONS
                                                             for _ in MEASURES]
    assert {t["maintenance by"] for t in tests} == {name for _, name in MEASURES}
    for t in tests:
        assert 0.0 <= float(t["wilcoxon_p"]) <= 1.0 and t["verdict"]
        assert int(t["seeds_longer"]) + int(t["seeds_shorter"]) <= int(t["seeds"]) == 2
    report = (quick_report / "report.md").read_text()
    assert "## Time to maintenance" in report and "wear-spreading" in report


def test_quick_report_sets_cc_verdicts_beside_the_rigid_rod_ones(quick_report):
    rows = _rows(quick_report, "claims_by_workspace.csv")
    assert [r["claim"][:2] for r in rows] == ["1:", "2:", "3:"]
    verdicts = ("holds", "does not hold", "not shown")
    for r in rows:
        for col in ("rigid-rod Env 1", "rigid-rod Env 2", "constant-curvature"):
            assert r[col].split(":")[0] in verdicts, (col, r[col])
        assert r["survives?"].split(" ")[0] in ("yes", "no", "rigid-rod")
    cc4 = _rows(quick_report, "cc_table4.csv")
    assert len(cc4) == 30 and {r["environment"] for r in cc4} == {"cc"}
    for r in cc4:  # the exact optimum bounds A* on the constant-curvature workspace too
        assert float(r["optimal"]) <= float(r["astar"]) * (1 + 1e-9)
    figs = _rows(quick_report, "cc_figs19_20.csv")
    assert len(figs) == 30
    assert "constant-curvature model (issue 17)" in (quick_report / "report.md").read_text()


def test_quick_report_figs_shares_with_intervals(quick_report):
    shares = _rows(quick_report, "figs19_20_shares.csv")
    assert {(r["environment"], r["profile"]) for r in shares} == {
        ("1", "default"), ("2", "default"), ("1", "paper"), ("2", "paper")}
    for r in shares:
        total = sum(float(r[f"{k}_share"]) for k in ("astar_better", "equal", "ga_better"))
        assert abs(total - 1.0) < 1e-4
        for k in ("astar_better", "equal", "ga_better"):
            assert float(r[f"{k}_ci95_low"]) <= float(r[f"{k}_share"]) + 1e-9
            assert float(r[f"{k}_share"]) <= float(r[f"{k}_ci95_high"]) + 1e-9
        assert int(r["astar_better_reached"]) <= int(r["astar_better_tasks"])
    breakdown = _rows(quick_report, "f_breakdown.csv")
    assert len(breakdown) == 2 * 60 * 2  # profiles x Table 4 rows x planners
