"""Issue 29's cases outside the board and port layer, one named regression each: paths
that are devices, FIFOs or folders; stores of a bad schema version or read-only; scenes;
studies' specs and folders; the server's start and its request models; and the rest
(compare-models on cc, lifetime --baseline, --motor-range 1, negative numbers).

Every CLI case runs through :class:`tests.hostile.harness.Workspace` (exit code, one
line, nothing changed, no side file, foreign files byte for byte)."""

from __future__ import annotations

import json
import os
import socket
import sqlite3
import stat
import subprocess
import sys
from pathlib import Path

import pytest

from tests.hostile.harness import Result, Workspace, count, snapshot

ARM = ["--db", "fleet.db", "--robot", "arm"]
#: This checkout's package folder, for a child process that runs in another folder.
SRC = str(Path(__import__("crplan").__file__).resolve().parents[1])
SPEC = """[study]
kind = "lifetime"
[grid]
seed = [0, 1]
[fixed]
planner = "astar"
combination = 1
tasks = 2
env = 2
sections = 1
"""


def run_case(argv, code, needle, setup=None, may_change=()):
    """One CLI call in a fresh workspace (``setup(root)`` first), checked."""
    with Workspace() as ws:
        if setup is not None:
            setup(ws.root)
            ws.before = snapshot(ws.root)
        r = ws.cli(argv)
        ws.check(r, argv, may_change=may_change)
        assert r.code == code, (argv, r.code, r.err)
        assert needle in r.err, (argv, r.err)
        return r


def fifo(name):
    return lambda root: os.mkfifo(root / name)


def spec_file(text=SPEC, name="s.toml", raw=None):
    def make(root):
        (root / name).write_bytes(raw if raw is not None else text.encode())
    return make


# --------------------------------------------------------------------- 1. paths
PATH_CASES = {
    "init-db-device": (["wear", "init", "--db", "/dev/null", "--robot", "x"], "regular file",
                       None),
    "show-db-device": (["wear", "show", "--db", "/dev/null", "--robot", "x"], "regular file",
                       None),
    "plan-db-device": (["plan", "--db", "/dev/null", "--robot", "x", "--goal", "3,14"],
                       "regular file", None),
    "lifetime-db-device": (["lifetime", "--db", "/dev/null", "--tasks", "2", "--no-progress"],
                           "device", None),
    "serve-db-device": (["serve", "--db", "/dev/null", "--port", "1"], "device", None),
    "init-db-fifo": (["wear", "init", "--db", "f.db", "--robot", "x"], "regular file",
                     fifo("f.db")),
    "export-db-fifo": (["wear", "export", "--db", "f.db"], "regular file", fifo("f.db")),
    "view-out-device": (["view", "--env", "1", "--out", "d.html"], "device",
                        lambda root: os.symlink("/dev/null", root / "d.html")),
    "init-db-device-link": (["wear", "init", "--db", "d.db", "--robot", "x"], "regular file",
                            lambda root: os.symlink("/dev/null", root / "d.db")),
    "view-out-fifo": (["view", "--env", "1", "--out", "f.html"], "FIFO", fifo("f.html")),
    "plot-out-fifo": (["plan", "--env", "1", "--goal", "3,14", "--plot", "f.png"], "FIFO",
                      fifo("f.png")),
    "env-plot-out-fifo": (["env", "plot", "--env", "1", "--out", "f.png"], "FIFO",
                          fifo("f.png")),
    "lifetime-out-fifo": (["lifetime", "--tasks", "2", "--out", "f", "--no-progress"], "FIFO",
                          fifo("f")),
    "scene-fifo": (["plan", "--env", "2", "--sections", "1", "--scene", "s.json", "--goal",
                    "31"], "FIFO", fifo("s.json")),
    "scene-device": (["plan", "--env", "2", "--sections", "1", "--scene", "/dev/zero",
                      "--goal", "31"], "device", None),
    "scene-folder": (["plan", "--env", "2", "--sections", "1", "--scene", "sub", "--goal",
                      "31"], "folder", None),
    "view-scene-fifo": (["view", "--env", "2", "--sections", "1", "--scene", "s.json",
                         "--out", "v.html"], "FIFO", fifo("s.json")),
    "plan-file-device": (["view", "--env", "1", "--plan", "/dev/zero", "--out", "v.html"],
                         "is a device", None),
    "plan-file-fifo": (["view", "--env", "1", "--plan", "p.json", "--out", "v.html"],
                       "is a FIFO", fifo("p.json")),
    "plan-file-folder": (["view", "--env", "1", "--plan", "sub", "--out", "v.html"],
                         "is a folder", None),
    "study-spec-fifo": (["study", "run", "s.toml", "--out", "o", "--workers", "1"], "FIFO",
                        fifo("s.toml")),
    "study-spec-device": (["study", "run", "/dev/zero", "--out", "o", "--workers", "1"],
                          "device", None),
}


@pytest.mark.parametrize("name", list(PATH_CASES))
def test_a_device_a_fifo_or_a_folder_is_refused(name):
    argv, needle, setup = PATH_CASES[name]
    journal = [Path("/dev/null-journal"), Path("/dev/null-wal"), Path("/dev/zero-journal")]
    r = run_case(argv, 2, needle, setup)
    assert not [p for p in journal if p.exists()], name
    assert stat.S_ISCHR(os.stat("/dev/null").st_mode)
    assert r.err.count("\n") == 1


# --------------------------------------------------------------------- 2. stores
def _schema_version(value):
    def make(root):
        conn = sqlite3.connect(root / "fleet.db")
        conn.execute("UPDATE meta SET value = ? WHERE key = 'schema_version'", (value,))
        conn.commit()
        conn.close()
    return make


@pytest.mark.parametrize("value", ["-1", "0", "abc", "1.5", ""])
@pytest.mark.parametrize("argv", [["wear", "show", *ARM], ["wear", "init", "--db", "fleet.db",
                                                           "--robot", "new"],
                                  ["plan", *ARM, "--goal", "50,47", "--execute"]],
                         ids=["show", "init", "execute"])
def test_a_schema_version_that_is_not_a_positive_number_is_refused(argv, value):
    with Workspace() as ws:
        _schema_version(value)(ws.root)
        ws.before = snapshot(ws.root)
        r = ws.cli(argv)
        assert r.code == 2 and "schema version" in r.err, r.err
        assert snapshot(ws.root) == ws.before


def _wal_store_0444(root):
    conn = sqlite3.connect(root / "fleet.db")
    assert conn.execute("PRAGMA journal_mode").fetchone()[0] == "wal"
    conn.close()
    os.chmod(root / "fleet.db", 0o444)


@pytest.mark.parametrize("forbid_write", [False, True], ids=["as-root", "as-a-user"])
@pytest.mark.parametrize("argv", [["wear", "show", *ARM], ["wear", "export", "--db",
                                                           "fleet.db"],
                                  ["plan", *ARM, "--goal", "50,47"]],
                         ids=["show", "export", "plan"])
def test_read_only_commands_on_a_0444_wal_store_leave_no_side_files(argv, forbid_write,
                                                                     monkeypatch):
    if forbid_write:  # what a user who may not write the file sees (this may run as root)
        real = os.access
        monkeypatch.setattr(os, "access", lambda p, mode, **kw: False if str(p).endswith(
            "fleet.db") and mode & os.W_OK else real(p, mode, **kw))
    with Workspace() as ws:
        _wal_store_0444(ws.root)
        ws.before = snapshot(ws.root)
        r = ws.cli(argv)
        assert r.code == 0, r.err
        names = os.listdir(ws.root)
        assert not [n for n in names if n.endswith(("-wal", "-shm", "-journal"))], names
        assert snapshot(ws.root) == ws.before


# --------------------------------------------------------------------- 3. scenes
def _scene(obstacles):
    return lambda root: (root / "s.json").write_text(json.dumps({"obstacles": obstacles}))


SCENE_ARGV = ["plan", "--env", "2", "--sections", "1", "--scene", "s.json", "--goal", "31"]


@pytest.mark.parametrize("kind", [["sphere"], {"a": 1}, 3, None, True, "", "SPHERE"])
def test_an_obstacle_type_that_is_not_a_name_is_one_line(kind):
    run_case(SCENE_ARGV, 2, "type", _scene([{"type": kind, "center": [0, 0, 0],
                                              "radius": 1}]))


@pytest.mark.parametrize("radius", ["1e-300", "1e-9", "0.5"])
@pytest.mark.parametrize("argv", [["env", "info"], ["env", "tip", "--index", "50"],
                                  ["wear", "init", "--db", "new.db", "--robot", "x"],
                                  ["plan", "--goal", "3,14"]],
                         ids=["info", "tip", "init", "plan"])
def test_a_tiny_radius_is_a_clear_error_and_wear_init_leaves_no_store(argv, radius):
    r = run_case([*argv, "--radius", radius], 2, "at least 1 mm")
    assert "radius" in r.err


# --------------------------------------------------------------------- 4. studies
STUDY_CASES = {
    "spec-not-utf8": (["study", "run", "s.toml", "--out", "o", "--workers", "1"],
                      "not UTF-8", spec_file(raw=b"[study]\nkind = \"lifetime\"\n\xff\xfe")),
    "spec-description-number": (["study", "run", "s.toml", "--out", "o", "--workers", "1"],
                                "description", spec_file("[study]\ndescription = 123\n"
                                                         + SPEC.split("[study]\n", 1)[1])),
    "spec-name-list": (["study", "run", "s.toml", "--out", "o", "--workers", "1"], "name",
                       spec_file("[study]\nname = [1]\n" + SPEC.split("[study]\n", 1)[1])),
    "spec-kind-list": (["study", "run", "s.toml", "--out", "o", "--workers", "1"], "kind",
                       spec_file(SPEC.replace('kind = "lifetime"', 'kind = ["lifetime"]'))),
    "scheduler-bogus": (["study", "run", "s.toml", "--out", "o", "--scheduler", "bogus://x"],
                        "scheduler", spec_file()),
    "scheduler-empty": (["study", "run", "s.toml", "--out", "o", "--scheduler", ""],
                        "scheduler", spec_file()),
    "scheduler-port": (["study", "run", "s.toml", "--out", "o", "--scheduler",
                        "tcp://h:99999"], "scheduler", spec_file()),
    "run-out-file": (["study", "run", "s.toml", "--out", "notes.txt", "--workers", "1"],
                     "is a file", spec_file()),
}


@pytest.mark.parametrize("name", list(STUDY_CASES))
def test_study_run_refused_before_any_work(name):
    argv, needle, setup = STUDY_CASES[name]
    run_case(argv, 2, needle, setup)


@pytest.fixture(scope="module")
def study_dir(tmp_path_factory):
    """A finished study of two cells (run in this process: no cluster)."""
    from tests.hostile.test_issue29_fuzz import make_study

    return make_study(tmp_path_factory.mktemp("study"))


def _study(study_dir, edit=None):
    import shutil

    def make(root):
        shutil.copytree(study_dir, root / "st")
        if edit is not None:
            edit(root / "st")
    return make


def _manifest(value):
    return lambda d: (d / "study.json").write_text(json.dumps(value))


def _spec_without_kind(d):
    data = json.loads((d / "study.json").read_text())
    del data["spec"]["kind"]
    (d / "study.json").write_text(json.dumps(data))


MANIFESTS = {"list": _manifest([1]), "empty-spec": _manifest({"spec": {}}),
             "no-kind": _spec_without_kind, "not-json": lambda d: (d / "study.json")
             .write_bytes(b"\xff{"), "folder": lambda d: ((d / "study.json").unlink(),
                                                         (d / "study.json").mkdir())}


@pytest.mark.parametrize("command", ["status", "report"])
@pytest.mark.parametrize("name", list(MANIFESTS))
def test_a_damaged_study_json_is_one_line(study_dir, name, command):
    run_case(["study", command, "st"], 2, "study.json", _study(study_dir, MANIFESTS[name]))


def _junk_cells(d):
    from tests.hostile.test_issue29_fuzz import foreign_parquet

    cells = d / "cells"
    (cells / "junk.parquet").write_bytes(b"not parquet")
    (cells / "x.parquet").mkdir()
    foreign_parquet(cells / "foreign.parquet")
    foreign_parquet(cells / "cell-less.parquet", {"kind": ["lifetime"], "seed": [1]})


def test_junk_foreign_and_cell_less_parquet_files_are_not_cells(study_dir):
    r = run_case(["study", "status", "st", "--json"], 0, "", _study(study_dir, _junk_cells))
    assert json.loads(r.out) == {"cells_total": 2, "cells_done": 2, "duplicates": 0}
    run_case(["study", "report", "st", "--json"], 0, "", _study(study_dir, _junk_cells),
             may_change=["st/report", "st/report/report.json", "st/report/report.md",
                         "st/report/tasks_to_maintenance.png"])


def test_a_junk_file_named_after_a_cell_is_not_done(study_dir, tmp_path):
    import shutil

    from crplan.experiments.study.store import StudyFolder

    shutil.copytree(study_dir, tmp_path / "st")
    folder = StudyFolder.open(tmp_path / "st")
    first = folder.cells[0]["cell_id"]
    assert folder.done_ids() == {c["cell_id"] for c in folder.cells}
    (folder.cells_dir / f"{first}.parquet").write_bytes(b"junk")
    assert first not in folder.done_ids()
    assert folder.status()["cells_done"] == 1
    count("study")


def _undeclared_row_with_nan(d):
    import pyarrow.parquet as pq

    from crplan.experiments.study.store import StudyFolder

    folder = StudyFolder.open(d)
    f = sorted(folder.cells_dir.glob("*.parquet"))[0]
    row = pq.read_table(f).to_pylist()[0]
    folder.write({**row, "cell_id": "0123456789abcdef", "tasks_to_maintenance": 10**9})
    for r in pq.read_table(f).to_pylist():  # a declared cell whose metrics are NaN
        folder.write({**r, "segment_wear_gini": float("nan"), "fitness_mean": float("nan")})


def test_an_undeclared_row_is_left_out_and_no_nan_is_written(study_dir):
    written = ["st/report", "st/report/report.json", "st/report/report.md",
               "st/report/tasks_to_maintenance.png"]
    with Workspace() as ws:
        _study(study_dir, _undeclared_row_with_nan)(ws.root)
        ws.before = snapshot(ws.root)
        argv = ["study", "report", "st", "--json"]
        r = ws.cli(argv)
        ws.check(r, argv, may_change=written)
        assert r.code == 0, r.err
        text = (ws.root / "st/report/report.json").read_text()
    report = json.loads(text, parse_constant=lambda c: pytest.fail(f"{c} in report.json"))
    assert report["cells_done"] == 2
    assert all(g["tasks_to_maintenance"]["mean"] <= 2 for g in report["groups"])


def test_a_folder_named_after_a_cell_is_refused_before_any_work(study_dir):
    def make(root):
        _study(study_dir)(root)
        (root / "s.toml").write_text(SPEC)
        first = next((root / "st/cells").glob("*.parquet"))
        first.unlink()
        first.mkdir()
    run_case(["study", "run", "s.toml", "--out", "st", "--workers", "1"], 2, "is a folder",
             make)


def test_report_out_is_checked_before_the_work(study_dir):
    run_case(["study", "report", "st", "--out", "notes.txt"], 2, "is a file",
             _study(study_dir))
    run_case(["study", "report", "st", "--out", "st/study.json"], 2, "is a file",
             _study(study_dir))


# --------------------------------------------------------------------- 5. server
def test_serve_refuses_an_empty_host():
    run_case(["serve", "--db", "new.db", "--host", "", "--port", "18999"], 2, "host")
    run_case(["serve", "--db", "new.db", "--host", " ", "--port", "18999"], 2, "host")


def test_serve_on_a_port_in_use_is_one_line_and_creates_no_store():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        s.listen()
        port = s.getsockname()[1]
        with Workspace() as ws:
            r = subprocess.run([sys.executable, "-m", "crplan.cli.main", "serve", "--db",
                                "new.db", "--port", str(port)], cwd=ws.root,
                               capture_output=True, text=True, timeout=60,
                               env={**os.environ, "CRPLAN_DEBUG": "", "PYTHONPATH": SRC})
            count("cli")
            ws.check(Result(r.returncode, r.stdout, r.stderr), ["serve"])
            assert r.returncode == 2 and "in use" in r.stderr and "serving" not in r.stderr
            assert not (ws.root / "new.db").exists()


def test_serve_on_a_host_that_does_not_resolve_creates_no_store():
    run_case(["serve", "--db", "new.db", "--host", "no-such-host.invalid", "--port", "18999"],
             2, "cannot be resolved")


@pytest.fixture
def app(tmp_path):
    from tests.hostile.test_http import App

    with App(tmp_path) as running:  # the app's lifespan: its stores close at the end
        yield running


STRICT = {
    "robot-env-true": ("/api/robots", {"name": "x", "env": True, "sections": 2}, 422),
    "robot-sections-true": ("/api/robots", {"name": "x", "env": 1, "sections": True}, 422),
    "robot-sections-float": ("/api/robots", {"name": "x", "env": 1, "sections": 2.0}, 422),
    "plan-goal-true": ("/api/plan", {"robot": "demo", "goal": [True, 14]}, 422),
    "plan-goal-float": ("/api/plan", {"robot": "demo", "goal": [3.0, 14.0]}, 422),
    "plan-seed-true": ("/api/plan", {"robot": "demo", "goal": [3, 14], "seed": True}, 422),
    "plan-weights-true": ("/api/plan", {"robot": "demo", "goal": [3, 14],
                                        "weights": [True, 1, 1, 1]}, 422),
    "execute-paths-float": ("/api/execute", {"robot": "demo", "planner": "optimal",
                                             "paths": [[3.0], [14.0]],
                                             "weights": [1, 1, 1, 1]}, 422),
    "execute-paths-true": ("/api/execute", {"robot": "demo", "planner": "optimal",
                                            "paths": [[82, True], [82]],
                                            "weights": [1, 1, 1, 1]}, 422),
    "ahp-allow-inconsistent-1": ("/api/ahp", {"judgements": {"distance:motor": 3},
                                              "allow_inconsistent": 1}, 422),
    "scene-type-list": ("/api/scene", {"robot": "demo", "scene": {"obstacles": [
        {"type": ["sphere"], "center": [0, 0, 0], "radius": 1}]}}, 400),
    "scene-type-object": ("/api/scene", {"robot": "demo", "scene": {"obstacles": [
        {"type": {"sphere": 1}}]}}, 400),
    "scene-goal-true": ("/api/scene", {"robot": "demo", "scene": {"obstacles": []},
                                       "goal": [True, 1]}, 422),
}


@pytest.mark.parametrize("name", list(STRICT))
def test_json_true_is_not_one_and_a_bad_scene_is_a_400(app, name):
    url, body, status = STRICT[name]
    r = app.send("post", url, body)
    assert r.status_code == status, (name, r.status_code, r.text[:300])


def test_good_requests_still_pass(app):
    assert app.send("post", "/api/robots", {"name": "x", "env": 1, "sections": 2}
                    ).status_code == 200
    assert app.send("post", "/api/robots", {"name": "y", "env": "2", "sections": 1}
                    ).status_code == 200
    assert app.send("post", "/api/plan", {"robot": "demo", "goal": [3, 14],
                                          "weights": [1, 0.5, 1, 1], "planners": ["astar"]}
                    ).status_code == 200


# --------------------------------------------------------------------- 6. others
OTHER_CASES = {
    "compare-models-cc": (["env", "compare-models", "--env", "cc"], 2, "constant-curvature"),
    "lifetime-baseline-run": (["lifetime", "--baseline", "x", "--tasks", "2",
                               "--no-progress"], 2, "--baseline"),
    "motor-range-1": (["env", "info", "--motor-range", "1"], 2, "at least 2 * steps_per_move"),
    "motor-range-1-m1": (["env", "info", "--motor-range", "1", "--steps-per-move", "1"], 2,
                         "at least 2 * steps_per_move"),
    "goal-negative": (["plan", "--env", "1", "--goal", "-1,0"], 2, "index -1"),
    "start-steps-off-range": (["plan", "--env", "2", "--sections", "2", "--start-steps",
                               "-1400,0,0,0", "--goal", "31,20"], 2, "within"),
    "index-negative": (["env", "show", "--index", "-5"], 2, "-5"),
}


@pytest.mark.parametrize("name", list(OTHER_CASES))
def test_others(name):
    argv, code, needle = OTHER_CASES[name]
    run_case(argv, code, needle)


@pytest.mark.parametrize("argv", [
    ["plan", "--env", "2", "--sections", "2", "--start-steps", "-140,0,0,0", "--goal", "31,20"],
    ["plan", "--env", "1", "--goal-point", "-50,20,230"],
    ["env", "nearest", "--point", "-50,20,230", "--k", "2"],
    ["plan", "--env", "1", "--sections", "1", "--goal", "3", "--weights", "1,-0,1,1"],
], ids=["start-steps", "goal-point", "nearest", "weights"])
def test_negative_numbers_need_no_equals_sign(argv):
    r = run_case(argv, 0, "")
    assert r.out


def test_a_negative_number_list_is_a_value_not_an_option():
    from crplan.cli.common import NEGATIVE_NUMBERS

    for text in ["-1", "-1,0", "-140,0,0,0", "-50,20,230", "-1e3,2", "-.5", "-0.5,-2"]:
        assert NEGATIVE_NUMBERS.match(text), text
    for text in ["--goal", "-h", "--json", "-x1", "-", "-,1"]:
        assert not NEGATIVE_NUMBERS.match(text), text
