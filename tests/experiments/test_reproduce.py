import csv
import json

from crplan.cli.main import main
from crplan.experiments.reproduce import EXPECTED_FILES


def test_reproduce_quick_writes_every_file(tmp_path, capsys):
    out = tmp_path / "results"
    assert main(["reproduce", "--quick", "--out", str(out), "--no-progress", "--jobs", "2"]) == 0
    for name in EXPECTED_FILES:
        assert (out / name).is_file(), name
        assert (out / name).stat().st_size > 0, name
    table4 = list(csv.DictReader((out / "table4.csv").open()))
    assert len(table4) == 60
    assert {(r["environment"], r["sections"]) for r in table4} == {
        ("1", "2"), ("1", "4"), ("2", "2"), ("2", "4")}
    assert sorted({int(r["combination"]) for r in table4}) == list(range(1, 16))
    for r in table4:
        # the exact optimum bounds A*; the relaxed optimum bounds every GA run
        assert float(r["optimal"]) <= float(r["astar"]) * (1 + 1e-9)
        assert float(r["optimal_relaxed"]) <= float(r["ga_min"]) * (1 + 1e-9)
    figs = list(csv.DictReader((out / "figs19_20.csv").open()))
    assert len(figs) == 60
    for r in figs:
        total = float(r["astar_better_mean"]) + float(r["equal_mean"]) + float(r["ga_better_mean"])
        assert abs(total - float(r["tasks"])) < 1e-9
    table5 = list(csv.DictReader((out / "table5.csv").open()))
    assert len(table5) == 4 * 15 * 3
    claims = list(csv.DictReader((out / "claims.csv").open()))
    assert len(claims) == 3 and all(c["verdict"] in ("holds", "does not hold",
                                                     "not shown (sign test p >= 0.05)")
                                    for c in claims)
    assert "sign test p " in claims[0]["numbers"]
    paper4 = list(csv.DictReader((out / "table4_paper.csv").open()))
    assert len(paper4) == 60
    for r in paper4:  # the exact optimum bounds A* under the paper profile too
        assert float(r["optimal"]) <= float(r["astar"]) * (1 + 1e-9)
    replay = list(csv.DictReader((out / "replay.csv").open()))
    assert len(replay) == 240 and {r["profile"] for r in replay} == {"paper", "default"}
    table5 = list(csv.DictReader((out / "table5.csv").open()))
    assert all(float(r["p10_seconds"]) <= float(r["median_seconds"]) <= float(r["p90_seconds"])
               for r in table5)
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["crplan_version"] and manifest["settings"]["seeds"] == [0, 1]
    html = (out / "report.html").read_text()
    pngs = sum(name.endswith(".png") for name in EXPECTED_FILES)
    assert html.count("data:image/png;base64,") == pngs and "http" not in html


def test_same_seeds_same_tables(tmp_path):
    from crplan.experiments.paper import Settings
    from crplan.experiments.reproduce import reproduce

    s = Settings(seeds=(0,), tasks=3, timing_runs=1, resolutions=(11, 21), resolution_pairs=1)
    a, b = tmp_path / "a", tmp_path / "b"
    reproduce(a, s, jobs=2, progress=False)
    reproduce(b, s, jobs=1, progress=False)
    for name in ("table4.csv", "paths.csv", "diversity.csv", "figs19_20.csv"):
        assert (a / name).read_text() == (b / name).read_text(), name
