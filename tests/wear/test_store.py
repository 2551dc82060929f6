import json
import os
import queue
import signal
import sqlite3
import subprocess
import sys
import threading
from pathlib import Path

import numpy as np
import pytest

from crplan.errors import MotorRangeError, ParameterError, WearStoreError
from crplan.wear.store import SCHEMA_VERSION, Move, WearStore

WORKER = Path(__file__).with_name("worker.py")


@pytest.fixture
def store(tmp_path, env2):
    s = WearStore.create(tmp_path / "fleet.db")
    s.add_robot("r", env2, sections=2)
    yield s
    s.close()


def assert_consistent(store, name, envs):
    """Totals equal what the logged moves imply; every logged move is complete."""
    moves = store.moves(name)
    steps = np.zeros((len(envs), 2), dtype=np.int64)
    for m in moves:
        assert m["paths"] and all(m["paths"])
        steps += np.array(m["motor_steps"])
        implied = np.zeros((len(envs), 2), dtype=np.int64)
        for k, (env, p) in enumerate(zip(envs, m["paths"])):
            if len(p) > 1:
                eid = env.edge_ids(p[:-1], p[1:])
                assert np.all(eid >= 0)
                np.add.at(implied[k], env.edge_motor[eid] - 1, env.edge_steps[eid])
        assert np.array_equal(implied, np.array(m["motor_steps"]))
    assert np.array_equal(store.motor_steps(name), steps)
    for k, env in enumerate(envs):
        t = np.zeros(env.n_edges, dtype=np.int64)
        for m in moves:
            p = m["paths"][k]
            if len(p) > 1:
                np.add.at(t, env.edge_ids(p[:-1], p[1:]), 1)
        assert np.array_equal(store.segment_traversals(name, k, env), t)
    if moves:
        assert list(store.robot(name).pose) == [p[-1] for p in moves[-1]["paths"]]
    return len(moves)


def test_execute_updates_everything(store, env2):
    mid = store.execute("r", [env2, env2], Move(paths=[[30, 31, 32], [30, 20]], planner="x",
                                                 weights=[1, 1, 1, 1], fitness=3.5))
    assert mid == 1
    assert store.motor_steps("r").tolist() == [[140, 0], [0, 70]]
    assert store.robot("r").pose == (32, 20)
    assert store.move_count("r") == 1
    assert store.moves("r")[0]["fitness"] == 3.5
    assert_consistent(store, "r", [env2, env2])
    store.execute("r", [env2, env2], Move(paths=[[32, 31], [20]]))
    t = store.segment_traversals("r", 0, env2)
    assert t[env2.edge_ids([30], [31])[0]] == 1 and t[env2.edge_ids([31], [32])[0]] == 2
    assert store.top_segments("r", 1)[0]["traversals"] == 2


def test_refused_moves_change_nothing(store, env2):
    before = store.export()
    with pytest.raises(ParameterError, match="nothing recorded"):
        store.execute("r", [env2, env2], Move(paths=[[31, 32], [30]]))  # wrong start
    with pytest.raises(ParameterError, match="not neighbours"):
        store.execute("r", [env2, env2], Move(paths=[[30, 60], [30]]))
    with pytest.raises(ParameterError, match="2 sections"):
        store.execute("r", [env2, env2], Move(paths=[[30]]))
    assert store.export() == before


def test_motor_range_is_checked_before_writing(store, env2, monkeypatch):
    before = store.export()
    half = env2.section.motor_range // 2
    assert half == 350  # the paper's motors: +-350 steps
    bad = [table.copy() for table in env2.motor_position_tables()]
    bad[0][31] = [6 * 70, 0]  # pretend point 31 lies 6 moves of 70 steps out: beyond +-350
    monkeypatch.setattr(env2, "motor_position_tables", lambda: tuple(bad))
    with pytest.raises(MotorRangeError, match=rf"section 1 .* beyond \+-{half} steps"):
        store.execute("r", [env2, env2], Move(paths=[[30, 31], [30]]))
    monkeypatch.undo()
    assert store.export() == before
    # the same move with point 31 where it is: accepted, so the range was the refusal
    store.execute("r", [env2, env2], Move(paths=[[30, 31], [30]]))
    assert store.motor_steps("r").tolist() == [[70, 0], [0, 0]]


def test_missing_robot_foreign_file_newer_schema(tmp_path, store):
    with pytest.raises(WearStoreError, match="robot 'nobody'"):
        store.robot("nobody")
    with pytest.raises(WearStoreError, match="does not exist"):
        WearStore.open(tmp_path / "nope.db")
    junk = tmp_path / "junk.db"
    junk.write_bytes(b"this is not sqlite at all" * 100)
    with pytest.raises(WearStoreError, match="not a crplan wear store"):
        WearStore.open(junk)
    assert junk.read_bytes() == b"this is not sqlite at all" * 100
    other = tmp_path / "other.db"
    c = sqlite3.connect(other)
    c.execute("CREATE TABLE x (a)")
    c.commit()
    c.close()
    with pytest.raises(WearStoreError, match="no meta table"):
        WearStore.open(other)
    newer = tmp_path / "newer.db"
    WearStore.create(newer).close()
    c = sqlite3.connect(newer)
    c.execute("UPDATE meta SET value = ? WHERE key = 'schema_version'", (str(SCHEMA_VERSION + 1),))
    c.commit()
    c.close()
    with pytest.raises(WearStoreError, match="schema version"):
        WearStore.open(newer)


def test_duplicate_robot_and_reset(store, env2):
    with pytest.raises(WearStoreError, match="already exists"):
        store.add_robot("r", env2, 2)
    store.execute("r", [env2, env2], Move(paths=[[30, 31], [30]]))
    store.reset("r")
    assert store.motor_steps("r").sum() == 0 and store.move_count("r") == 0
    assert store.robot("r").pose == (30, 30)


def test_export_is_json(store, env2):
    store.execute("r", [env2, env2], Move(paths=[[30, 31], [30]]))
    data = json.loads(json.dumps(store.export()))
    assert data["robots"][0]["motor_steps"] == [[70, 0], [0, 0]]


def _spawn(db, n, seed, *options):
    env = dict(os.environ)
    return subprocess.Popen([sys.executable, str(WORKER), str(db), "r", str(n), str(seed),
                             *options], env=env, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE)


class _Lines:
    """A child's stdout, line by line, read on a thread: a child that hangs or dies fails
    the test with its stderr instead of hanging it (the timeout is a guard, never the
    means of synchronising)."""

    def __init__(self, proc):
        self.proc = proc
        self.lines = queue.Queue()
        self.reader = threading.Thread(target=self._read, daemon=True)
        self.reader.start()

    def _read(self):
        for line in self.proc.stdout:
            self.lines.put(line.decode().strip())
        self.lines.put(None)

    def next(self, expected=("holding", "moved")):
        """The next line, which must be one of ``expected``."""
        try:
            line = self.lines.get(timeout=120)
        except queue.Empty:
            line = "(nothing within 120 s)"
        if line not in expected:
            self.proc.kill()
            _, err = self.proc.communicate()
            pytest.fail(f"child wrote {line!r}, expected {' or '.join(expected)}; stderr: "
                        f"{err.decode()}")
        return line

    def expect(self, text):
        self.next((text,))

    def kill(self):
        """SIGKILL the child; its pipes closed once the reader has seen their end."""
        self.proc.send_signal(signal.SIGKILL)
        self.proc.wait()
        self.reader.join(timeout=60)
        self.proc.stdout.close()
        self.proc.stderr.close()
        assert self.proc.returncode == -signal.SIGKILL


def test_sigkill_never_leaves_a_half_recorded_move(tmp_path, env2):
    """SIGKILL at moments chosen from the child's own reports, never from sleeps: before
    each SQL statement of a move in turn (``--hold-at K S``: the first kill comes before
    the move's first statement, the last after its commit), and a few times while the
    child runs on after N committed moves. After each kill the store holds exactly the
    committed moves, each complete, and the totals, segment counts and pose they
    imply."""
    db = tmp_path / "crash.db"
    with WearStore.create(db) as s:
        s.add_robot("r", env2, sections=2)
    committed = 0
    for statement in range(1, 100):  # the move's statements in turn, until it completes
        before = statement % 3  # moves committed before the held one
        proc = _spawn(db, -1, statement, "--report", "--hold-at", str(before), str(statement))
        lines = _Lines(proc)
        for _ in range(before):
            lines.expect("moved")
        complete = lines.next() == "moved"
        if complete:
            lines.expect("complete")
        with WearStore.open(db) as s:  # what others see of a move under way: nothing
            assert s.move_count("r") == committed + before + complete
        lines.kill()
        with WearStore.open(db) as s:
            count = assert_consistent(s, "r", [env2, env2])
        assert count == committed + before + complete, statement
        committed = count
        if complete:
            break
    assert statement > 5  # (BEGIN, reads and writes, COMMIT: there were statements to stop at)
    rng = np.random.default_rng(7)
    for k in range(4):
        n = int(rng.integers(1, 10))
        proc = _spawn(db, -1, 100 + k, "--report")
        lines = _Lines(proc)
        for _ in range(n):
            lines.expect("moved")
        lines.kill()  # anywhere in a later move, or between two
        with WearStore.open(db) as s:
            count = assert_consistent(s, "r", [env2, env2])
        assert count >= committed + n
        committed = count


def test_four_processes_lose_no_update(tmp_path, env2):
    db = tmp_path / "busy.db"
    with WearStore.create(db) as s:
        s.add_robot("r", env2, sections=2)
    procs = [_spawn(db, 250, k) for k in range(4)]
    for p in procs:
        _, err = p.communicate(timeout=600)
        assert p.returncode == 0, err.decode()
    with WearStore.open(db) as s:
        assert assert_consistent(s, "r", [env2, env2]) == 1000
