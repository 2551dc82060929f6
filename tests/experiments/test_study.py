"""Studies on Dask: a small study on a LocalCluster of 2 workers on loopback, the same
results with 1 worker and on the local cluster that ``run_study`` starts itself (cells in
child processes, which end with a killed parent), resume after the client is killed,
one-line errors for bad specs.

The cluster is started once for the module and stopped at its end; cells are tiny
(30 tasks in Environment 2), so the module takes seconds.
"""

from __future__ import annotations

import contextlib
import logging
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from crplan.cli.main import main
from crplan.errors import ParameterError
from crplan.experiments.study.runner import run_study
from crplan.experiments.study.spec import parse_spec
from crplan.experiments.study.store import StudyFolder, comparable

distributed = pytest.importorskip("distributed")

SPEC = """
[study]
kind = "lifetime"
name = "tiny"
[grid]
planner = ["astar", "ga", "wear-spreading"]
combination = [1, 3]
seed = [0, 1]
[fixed]
env = 2
sections = 2
tasks = 30
segment_limit = 6
"""


@pytest.fixture(scope="module")
def cluster():
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  host="127.0.0.1", dashboard_address=":0",
                                  silence_logs=logging.ERROR) as c:
        yield c


@pytest.fixture(scope="module")
def reference(cluster, tmp_path_factory):
    """The study run once, uninterrupted, on the 2 workers: its folder and rows."""
    out = tmp_path_factory.mktemp("study") / "reference"
    result = run_study(parse_spec(SPEC), out, scheduler=cluster.scheduler_address,
                       progress=False)
    return result, StudyFolder.open(out).rows()


def test_two_workers_run_every_cell_once(reference):
    result, rows = reference
    assert result["cells_total"] == result["cells_done"] == result["cells_run"] == 12
    assert result["duplicates"] == 0 and result["cells_failed"] == 0
    assert len({r["cell_id"] for r in rows}) == 12
    assert len({r["worker"] for r in rows}) == 2  # both workers took cells
    r = rows[0]
    assert (r["planner"], r["combination"], r["seed"], r["env"]) == ("astar", 1, 0, "2")
    assert r["crplan_version"] and r["weights"] == pytest.approx([0.75, 0.083, 0.083, 0.083])
    assert {row["planner"] for row in rows} == {"astar", "ga", "wear-spreading"}


def test_same_results_with_one_worker(reference, tmp_path):
    _, rows = reference
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=False,
                                  dashboard_address=":0", silence_logs=logging.ERROR) as one:
        run_study(parse_spec(SPEC), tmp_path, scheduler=one.scheduler_address,
                  progress=False)
    again = StudyFolder.open(tmp_path).rows()
    assert [comparable(r) for r in again] == [comparable(r) for r in rows]
    # the cells differ among themselves: the comparison above can fail
    assert len({r["tasks_to_maintenance"] for r in rows}) > 1


def test_the_local_cluster_runs_the_cells_in_child_processes(reference, tmp_path):
    """``--workers 2`` without ``--scheduler``: the cluster run_study starts itself, its
    cells in each worker's child process (not this one), with the reference's results."""
    _, rows = reference
    result = run_study(parse_spec(SPEC), tmp_path, workers=2, progress=False)
    assert (result["cells_run"], result["cells_failed"]) == (12, 0)
    again = StudyFolder.open(tmp_path).rows()
    assert [comparable(r) for r in again] == [comparable(r) for r in rows]
    ran_in = {r["worker"] for r in again}  # a Dask worker's own thread names its address
    assert len(ran_in) == 2 and all(w.startswith("pid ") for w in ran_in)
    assert f"pid {os.getpid()}" not in ran_in


CHILD_OF_A_KILLED_PARENT = """
import multiprocessing, os, sys, threading
from concurrent.futures import ProcessPoolExecutor
from crplan.experiments.study.executor import exit_with_parent
if __name__ == "__main__":
    pool = ProcessPoolExecutor(1, mp_context=multiprocessing.get_context("spawn"),
                               initializer=exit_with_parent)
    print(pool.submit(os.getpid).result(), flush=True)
    threading.Event().wait()  # until the test's SIGKILL
"""


def test_a_cells_process_ends_with_its_killed_parent(tmp_path):
    psutil = pytest.importorskip("psutil")
    script = tmp_path / "parent.py"
    script.write_text(CHILD_OF_A_KILLED_PARENT)
    parent = subprocess.Popen([sys.executable, str(script)], stdout=subprocess.PIPE)
    child = psutil.Process(int(parent.stdout.readline()))
    try:
        assert child.is_running()
        parent.kill()
        parent.wait()
        parent.stdout.close()
        child.wait(timeout=60)  # raises psutil.TimeoutExpired if the child outlives it
    finally:
        with contextlib.suppress(psutil.NoSuchProcess):
            child.kill()


def test_a_cell_running_when_the_cluster_closes_is_ended():
    """An exception in the client while a cell runs: closing the local cluster ends the
    cell's process instead of waiting for the cell (the interpreter's exit would)."""
    import threading

    psutil = pytest.importorskip("psutil")
    from crplan.experiments.study.runner import dask_client

    closed, waited = threading.Event(), []

    def watchdog(child):  # a close that waits for the cell fails the test, not hangs it
        if not closed.wait(timeout=60):
            waited.append(True)
            child.kill()

    with pytest.raises(RuntimeError, match="the client failed"), dask_client(1) as client:
        child = psutil.Process(client.submit(os.getpid, pure=False).result())
        client.submit(time.sleep, 600, pure=False)
        deadline = time.monotonic() + 60
        while not sum(client.run(lambda dask_worker: dask_worker.state.executing_count)
                      .values()):  # until the worker runs the long cell
            assert time.monotonic() < deadline, "the cell did not start in 60 s"
        threading.Thread(target=watchdog, args=(child,), daemon=True).start()
        raise RuntimeError("the client failed")
    closed.set()
    assert not waited, "the cluster's close waited for the running cell"
    assert not child.is_running()  # ended (and reaped) by the close


def test_resume_after_the_client_is_killed(cluster, reference, tmp_path):
    spec = tmp_path / "tiny.toml"
    spec.write_text(SPEC)
    out = tmp_path / "out"
    client = subprocess.Popen(
        [sys.executable, "-m", "crplan.cli.main", "study", "run", str(spec), "--out", str(out),
         "--scheduler", cluster.scheduler_address, "--no-progress"],
        stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    deadline = time.monotonic() + 120
    while not list((out / "cells").glob("*.parquet")):  # wait for the first cell's file
        assert client.poll() is None, client.stderr.read().decode()
        assert time.monotonic() < deadline, "no cell finished in 120 s"
        time.sleep(0.005)
    os.kill(client.pid, signal.SIGKILL)
    client.wait()
    client.stderr.close()
    killed = StudyFolder.open(out).status()
    assert 0 < killed["cells_done"] < killed["cells_total"] == 12
    assert killed["duplicates"] == 0

    result = run_study(parse_spec(SPEC), out, scheduler=cluster.scheduler_address,
                       progress=False)
    assert result["cells_run"] == 12 - killed["cells_done"]
    assert (result["cells_done"], result["duplicates"]) == (12, 0)
    assert not list((out / "cells").glob(".*"))  # no temporary file left behind
    _, rows = reference
    assert [comparable(r) for r in StudyFolder.open(out).rows()] == [
        comparable(r) for r in rows]


def test_status_json(reference, capsys):
    result, _ = reference
    assert main(["study", "status", result["out"], "--json"]) == 0
    import json

    assert json.loads(capsys.readouterr().out) == {
        "cells_total": 12, "cells_done": 12, "duplicates": 0}


def test_another_spec_on_the_same_folder_is_refused(reference):
    result, _ = reference
    with pytest.raises(ParameterError, match="holds another study"):
        run_study(parse_spec(SPEC.replace("seed = [0, 1]", "seed = [0]")), result["out"],
                  workers=1)


def test_a_grown_study_runs_only_its_new_cells(cluster, reference, tmp_path):
    import shutil

    result, rows = reference
    out = tmp_path / "grown"
    shutil.copytree(result["out"], out)
    grown = run_study(parse_spec(SPEC.replace("seed = [0, 1]", "seed = [0, 1, 2]")), out,
                      scheduler=cluster.scheduler_address, progress=False)
    assert (grown["cells_run"], grown["cells_done"], grown["cells_total"]) == (6, 18, 18)
    assert StudyFolder.open(out).status() == {"cells_total": 18, "cells_done": 18,
                                              "duplicates": 0}
    old = [comparable(r) for r in StudyFolder.open(out).rows() if r["seed"] < 2]
    assert old == [comparable(r) for r in rows]  # the done cells were kept, not rerun


@pytest.mark.parametrize("change, message", [
    (("planner =", "planer ="), "[grid] planer: unknown key"),
    (("combination = [1, 3]", "combination = [1, 16]"),
     "[grid] combination = 16: expected a whole number 1..15"),
    (("tasks = 30", "tasks = 0"), "[fixed] tasks = 0: expected a whole number 1..10000000"),
    (("[fixed]", "[fixed]\nga.population = 1"),
     "ga.population = 1: ga parameter population 1: expected a whole number 2..10000"),
    (("[fixed]", "[fixed]\nga.population = 5000\nga.generations = 500"),
     "ga population 5000 x (generations 500 + 1) = 2,505,000 evaluations"),
    (("seed = [0, 1]", f"seed = {list(range(1000))}\nmotor_limit = {list(range(1, 1001))}"),
     "the grid has 6,000,000 combinations: expected at most 1,000,000"),
    (("[fixed]", "[quick]\nseed = -1\n[fixed]"),
     "bad.toml [quick]: [fixed] seed = -1: expected a whole number 0.."),
    (("kind = \"lifetime\"", "kind = \"lifetime\"\nworkers = 3"), "[study] workers: unknown"),
    (("[fixed]", "[fixed]\nstop_at_maintenance = \"yes\""),
     "[fixed] stop_at_maintenance = \"yes\": expected true or false"),
    (("[fixed]", "[fixed]\nprofile = \"papers\""),
     "[fixed] profile = \"papers\": expected a criteria profile, one of 'default', 'paper'"),
    (("[fixed]", "[fixed]\nsteps_per_move = 33"), "[fixed] steps_per_move = 33: "),
    (("seed = [0, 1]", "seed = [0, 1]\nsteps_per_move = [70, 0]"),
     "[grid] steps_per_move = 0: expected a whole number >= 1"),
])
def test_a_bad_spec_is_one_line_and_nothing_runs(tmp_path, capsys, change, message):
    spec = tmp_path / "bad.toml"
    spec.write_text(SPEC.replace(*change))
    out = tmp_path / "out"
    assert main(["study", "run", str(spec), "--out", str(out), "--workers", "1"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and message in err and err.startswith("crplan: error: bad.toml")
    assert not out.exists()


def test_cells_carry_a_planners_parameters_only_on_its_cells():
    spec = parse_spec('[study]\nkind = "lifetime"\n[grid]\nplanner = ["astar", "ga"]\n'
                      'ga.population = [10, 20]\nseed = [0]\n[fixed]\ncombination = 2\n')
    cells = spec.cells()
    assert [(c.params["planner"], c.params["planner_params"]) for c in cells] == [
        ("astar", {}), ("ga", {"population": 10}), ("ga", {"population": 20})]
    # an id depends on the cell's values, not on how the spec is written
    other = parse_spec('[study]\nkind = "lifetime"\n[fixed]\ncombination = 2\n[grid]\n'
                       'seed = [0]\nga.population = [20]\nplanner = ["ga"]\n')
    assert other.cells()[0].cell_id == cells[2].cell_id


def test_quick_without_a_quick_table_is_an_error():
    with pytest.raises(ParameterError, match=r"--quick, but the spec has no \[quick\]"):
        parse_spec(SPEC, quick=True)


def test_quick_replaces_keys_of_the_grid_and_the_fixed_table():
    text = SPEC + "[quick]\ntasks = 5\nseed = [0]\n"
    assert len(parse_spec(text).cells()) == 12
    quick = parse_spec(text, quick=True)
    assert len(quick.cells()) == 6 and {c.params["tasks"] for c in quick.cells()} == {5}
    with pytest.raises(ParameterError, match=r"\[quick\].*tasks = -1"):
        parse_spec(SPEC + "[quick]\ntasks = -1\n")


def test_the_folder_reads_as_one_parquet_table(reference):
    import pyarrow.parquet as pq

    result, _ = reference
    table = pq.read_table(Path(result["out"]) / "cells")
    assert table.num_rows == 12 and "tasks_to_maintenance" in table.column_names


def test_report_groups_over_seeds_and_pairs_planners(reference, tmp_path, capsys):
    import json

    result, rows = reference
    assert main(["study", "report", result["out"], "--out", str(tmp_path), "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["group_keys"] == ["planner", "combination"]
    assert len(report["groups"]) == 6 and {g["seeds"] for g in report["groups"]} == {2}
    first = report["groups"][0]
    due = [r["tasks_to_maintenance"] or r["tasks"] for r in rows
           if (r["planner"], r["combination"]) == ("astar", 1)]
    m = first["tasks_to_maintenance"]
    assert m["mean"] == pytest.approx(sum(due) / 2) and m["low"] <= m["mean"] <= m["high"]
    # 3 planner pairs within each of the 2 combinations, each paired on both seeds
    assert len(report["paired"]) == 6 and {p["pairs"] for p in report["paired"]} == {2}
    assert all(0 <= p["p_value"] <= 1 for p in report["paired"])
    assert {f.name for f in tmp_path.iterdir()} == {
        "report.json", "report.md", "tasks_to_maintenance.png"}


def test_report_pairs_the_key_asked_for(reference, tmp_path, capsys):
    import json

    result, rows = reference
    assert main(["study", "report", result["out"], "--out", str(tmp_path), "--compare",
                 "combination", "--json"]) == 0
    paired = json.loads(capsys.readouterr().out)["paired"]
    # combinations 1 and 3 paired within each of the 3 planners, on both seeds
    assert sorted(p["planner"] for p in paired) == ["astar", "ga", "wear-spreading"]
    assert {(p["a"], p["b"], p["pairs"]) for p in paired} == {(1, 3, 2)}
    ga = next(p for p in paired if p["planner"] == "ga")
    due = {(r["combination"], r["seed"]): r["tasks_to_maintenance"] or r["tasks"]
           for r in rows if r["planner"] == "ga"}
    assert ga["mean_difference"] == pytest.approx(
        sum(due[1, s] - due[3, s] for s in (0, 1)) / 2)
    assert main(["study", "report", result["out"], "--out", str(tmp_path / "x"),
                 "--compare", "seed"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--compare 'seed': not a key to pair" in err
    assert not (tmp_path / "x").exists()  # nothing written


def test_planners_with_their_own_parameters_are_paired_as_such():
    """A grid of planners and a planner's table key (``ga.population``): each population
    of the GA is its own value to pair with A*, none overwrites another."""
    import json

    import numpy as np

    from crplan.experiments.study.report import _paired

    def row(planner, params, seed, due):
        return {"planner": planner, "planner_params": json.dumps(params), "seed": seed,
                "tasks_to_maintenance": due, "tasks": 1000}

    rows = [row("ga", {"population": 50}, s, 100 + s) for s in range(3)]
    rows += [row("ga", {"population": 100}, s, 200 + s) for s in range(3)]
    rows += [row("astar", {}, s, 150) for s in range(3)]
    paired = _paired(rows, ["planner", "ga.population"], "planner",
                     "tasks_to_maintenance", np.random.default_rng(0))
    got = {(p["a"], p["b"]): (p["pairs"], p["mean_difference"]) for p in paired}
    assert got[("ga population=50", "astar")] == (3, pytest.approx(-49.0))
    assert got[("ga population=100", "astar")] == (3, pytest.approx(51.0))
    assert got[("ga population=50", "ga population=100")] == (3, pytest.approx(-100.0))


def test_paired_p_value_and_bootstrap_by_hand():
    import numpy as np

    from crplan.experiments.study.report import bootstrap_interval, paired_p_value

    # six positive differences: the exact two-sided signed-rank p is 2 / 2**6
    assert paired_p_value(np.arange(1.0, 7.0)) == pytest.approx(2 / 64)
    assert paired_p_value(np.zeros(4)) == 1.0
    assert bootstrap_interval(np.full(5, 3.0), np.random.default_rng(0)) == (3.0, 3.0)


def test_a_plan_study_times_plans_and_describes_the_environment(cluster, tmp_path):
    spec = parse_spec('[study]\nkind = "plan"\n[grid]\nsteps_per_move = [70, 35]\n'
                      'planner = ["astar", "optimal"]\nseed = [0]\n[fixed]\nenv = 1\n'
                      'combination = 3\nqueries = 3\n')
    result = run_study(spec, tmp_path, scheduler=cluster.scheduler_address, progress=False)
    assert (result["cells_done"], result["cells_failed"]) == (4, 0)
    rows = {(r["steps_per_move"], r["planner"]): r for r in StudyFolder.open(tmp_path).rows()}
    assert rows[70, "astar"]["n_points"] == 165 and rows[35, "astar"]["n_points"] == 725
    assert rows[70, "astar"]["multi_path_share"] == pytest.approx(37 / 165)
    for m in (70, 35):  # the exact planner's F is a lower bound of the paper's A*'s
        assert rows[m, "optimal"]["fitness_mean"] <= rows[m, "astar"]["fitness_mean"] + 1e-9
        assert rows[m, "optimal"]["reached_share"] == 1.0


@pytest.mark.parametrize("spec", sorted((Path(__file__).parents[2] / "studies").glob("*.toml")),
                         ids=lambda p: p.name)
def test_the_shipped_specs_parse_and_their_quick_variants_are_smaller(spec):
    from crplan.experiments.study.spec import load_spec

    full = load_spec(spec)
    assert full.cells()
    if "[quick]" in spec.read_text():
        assert len(load_spec(spec, quick=True).cells()) < len(full.cells())


def test_cells_keep_their_ids_when_the_new_lifetime_keys_are_at_their_defaults():
    """A folder made before stop_at_maintenance, profile and steps_per_move existed
    resumes: its cells' ids are the hash of the keys they had then."""
    import hashlib
    import json

    cell = parse_spec(SPEC).cells()[0]
    before = ("env", "sections", "planner", "combination", "seed", "tasks",
              "segment_limit", "motor_limit", "planner_params")
    old_id = hashlib.sha256(json.dumps({k: cell.params[k] for k in before},
                                       sort_keys=True).encode()).hexdigest()[:16]
    assert cell.cell_id == old_id
    assert (cell.params["stop_at_maintenance"], cell.params["profile"],
            cell.params["steps_per_move"]) == (False, "default", 70)
    declared = parse_spec(SPEC.replace("[fixed]", "[fixed]\nprofile = \"default\"\n"
                                       "stop_at_maintenance = false\nsteps_per_move = 70"))
    assert declared.cells()[0].cell_id == old_id
    other = parse_spec(SPEC.replace("[fixed]", "[fixed]\nstop_at_maintenance = true"))
    assert other.cells()[0].cell_id != old_id


def test_a_lifetime_cell_with_the_new_keys_and_its_row(tmp_path):
    """Run in this process (the same function the workers run): stopped at maintenance,
    under the paper profile, at m = 35; F per plan and each criterion's mean in the row."""
    from crplan.experiments.study.runner import run_cell

    spec = parse_spec('[study]\nkind = "lifetime"\n[grid]\nprofile = ["default", "paper"]\n'
                      '[fixed]\nplanner = "astar"\ncombination = 3\nenv = 2\nsections = 1\n'
                      'tasks = 80\nsegment_limit = 5\nstop_at_maintenance = true\n'
                      'steps_per_move = 35\nseed = 2\n')
    folder = StudyFolder.create_or_resume(tmp_path, spec)
    for c in folder.cells:
        folder.write(run_cell(spec.kind, c["cell_id"], c["params"], spec.name))
    rows = {r["profile"]: r for r in StudyFolder.open(tmp_path).rows()}
    assert set(rows) == {"default", "paper"}
    for r in rows.values():
        assert r["steps_per_move"] == 35 and r["stop_at_maintenance"] is True
        assert r["tasks_run"] == r["tasks_to_maintenance"] < 80 and r["tasks"] == 80
        w = r["weights"]
        assert r["fitness_mean"] == pytest.approx(
            w[0] * r["distance_mean"] + w[1] * r["motor_mean"]
            + w[2] * r["mechanical_mean"] + w[3] * r["accuracy_mean"])
    assert rows["paper"]["distance_mean"] > 2 * rows["default"]["distance_mean"]  # R = 350


def test_workers_of_another_crplan_version_are_refused_before_any_cell():
    from crplan import __version__
    from crplan.experiments.study.runner import check_workers, worker_version

    class Client:  # answers as distributed.Client.run(f, on_error="return") does
        def __init__(self, answers):
            self.answers = answers

        def run(self, function, on_error):
            assert function is worker_version and on_error == "return"
            return self.answers

    assert check_workers(Client({"tcp://a:1": __version__, "tcp://b:1": __version__})) == 2
    with pytest.raises(ParameterError, match=r"worker tcp://b:1 runs crplan 0\.0\.1, this "
                                             r"client .*: install the same version"):
        check_workers(Client({"tcp://a:1": __version__, "tcp://b:1": "0.0.1"}))
    with pytest.raises(ParameterError, match=r"worker tcp://a:1: cannot import crplan "
                                             r"\(ModuleNotFoundError"):
        check_workers(Client({"tcp://a:1": ModuleNotFoundError("No module named 'crplan'")}))


def test_run_on_a_finished_study_says_so(cluster, reference, tmp_path, capsys):
    result, _ = reference
    spec = tmp_path / "tiny.toml"
    spec.write_text(SPEC)
    assert main(["study", "run", str(spec), "--out", result["out"], "--scheduler",
                 cluster.scheduler_address, "--no-progress"]) == 0
    out = capsys.readouterr().out
    assert "12 of 12 cells done (0 run now, 0 duplicates)" in out
    assert "the study was already finished: all 12 cells were done before this run, " \
           "none was run" in out
