"""``crplan bench`` says on stderr what it is running (a suite can run for minutes),
unless told not to; the tables on stdout are unchanged."""

from __future__ import annotations

from crplan.cli.main import main
from crplan.experiments import bench


def _fake_paper(repeat):
    return [{"suite": "paper", "planner": "astar", "seconds": 0.001, "repeat": repeat}]


def test_run_suites_tells_each_suite_as_it_starts_and_ends(monkeypatch):
    monkeypatch.setattr(bench, "suite_paper", _fake_paper)
    said: list[str] = []
    rows = bench.run_suites(["paper"], quick=True, progress=said.append)
    assert rows == _fake_paper(15)
    assert said[0] == "suite paper (1 of 1), quick"
    assert said[1].startswith("suite paper done in ") and said[1].endswith(" s")
    assert bench.run_suites(["paper"], quick=True) == rows  # no progress: nothing told


def test_the_command_writes_progress_on_stderr_unless_told_not_to(monkeypatch, tmp_path,
                                                                     capsys):
    monkeypatch.setattr(bench, "suite_paper", _fake_paper)
    assert main(["bench", "--suite", "paper", "--quick", "--out", str(tmp_path / "b")]) == 0
    captured = capsys.readouterr()
    assert "bench [0 s]: suite paper (1 of 1), quick" in captured.err
    assert "suite paper done in" in captured.err and "bench [" not in captured.out
    assert main(["bench", "--suite", "paper", "--quick", "--no-progress",
                 "--out", str(tmp_path / "c")]) == 0
    assert capsys.readouterr().err == ""
