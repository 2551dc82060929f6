"""What every hostile case is checked against (issue 14).

A :class:`Workspace` is a folder with a real crplan wear store (two robots, moves
recorded), foreign files (SQLite in rollback and WAL mode, an empty file, text), plan
files (one valid, one whose planner name holds a script) and a sub-folder. A case runs
one CLI call in it, in process, under a time limit; then:

- the exit code is 0, 1 or 2, with no traceback and no "internal error";
- exit 2 is one line on stderr;
- a failed call (exit != 0) changed nothing: every file byte-for-byte as before, no new
  file (validation happens before anything is written);
- a call that succeeded changed only what it may (its output file; the store, for the
  commands that write one), and foreign files are always unchanged;
- the store passes ``integrity_check`` and its wear invariants (motor totals = sum of
  logged moves, segment counts = steps of logged paths, pose = end of the last move).

Every case is counted by area (``count``); the session prints the totals.
"""

from __future__ import annotations

import contextlib
import hashlib
import io
import json
import os
import shutil
import signal
import sqlite3
import tempfile
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from crplan.cli.main import main
from tests.conftest import tally


def count(area: str, n: int = 1) -> None:
    """``n`` more hostile inputs run in ``area`` (cli, api, http, scene, study), printed at
    the end of the session (from every pytest-xdist worker: ``tests.conftest.tally``)."""
    tally("hostile inputs", area, n)


def outcome(command: str, code: int) -> None:
    """One more fuzzed call of ``command`` that exited ``code`` (how many got past
    validation: exit 0), printed at the end of the session."""
    tally("fuzzed calls", f"{command}\t{code}")
#: Seconds one case may take (each is milliseconds to a second; a hang fails).
CASE_LIMIT_S = 30

EVIL = "</script><script>document.title='pwned'</script>"
FOREIGN = ("foreign.db", "foreign_wal.db", "empty.db", "notes.txt")


class CaseTimeout(Exception):
    pass


@contextlib.contextmanager
def time_limit(seconds: float = CASE_LIMIT_S) -> Iterator[None]:
    """Fail a case that runs longer than ``seconds`` (SIGALRM: the main thread only)."""
    def expire(*_: object) -> None:
        raise CaseTimeout(f"case ran longer than {seconds} s")

    old = signal.signal(signal.SIGALRM, expire)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, old)


_TEMPLATE: Path | None = None


def _template() -> Path:
    """A folder made once per session and copied for every case."""
    global _TEMPLATE
    if _TEMPLATE is not None:
        return _TEMPLATE
    root = Path(tempfile.mkdtemp(prefix="crplan-hostile-"))
    with _cwd(root), contextlib.redirect_stdout(io.StringIO()), \
            contextlib.redirect_stderr(io.StringIO()):
        assert main(["wear", "init", "--db", "fleet.db", "--robot", "arm", "--env", "1",
                     "--sections", "2"]) == 0
        assert main(["wear", "init", "--db", "fleet.db", "--robot", "small", "--env", "2",
                     "--sections", "2"]) == 0
        assert main(["plan", "--db", "fleet.db", "--robot", "arm", "--goal", "3,14",
                     "--planner", "optimal", "--execute"]) == 0
        assert main(["plan", "--db", "fleet.db", "--robot", "small", "--goal", "31,20",
                     "--planner", "astar", "--execute"]) == 0
        out = io.StringIO()
        with contextlib.redirect_stdout(out):
            assert main(["plan", "--env", "1", "--goal", "3,14", "--json"]) == 0
    plan = json.loads(out.getvalue())
    (root / "plan.json").write_text(json.dumps(plan))
    (root / "evil_plan.json").write_text(json.dumps({**plan, "planner": EVIL}))
    conn = sqlite3.connect(root / "foreign.db")
    conn.execute("CREATE TABLE meta (key TEXT, value TEXT)")
    conn.execute("INSERT INTO meta VALUES ('application', 'someone-else')")
    conn.commit()
    conn.close()
    conn = sqlite3.connect(root / "foreign_wal.db")
    conn.execute("PRAGMA journal_mode = WAL")
    conn.execute("CREATE TABLE notes (body TEXT)")
    conn.commit()
    conn.close()
    (root / "empty.db").write_bytes(b"")
    (root / "notes.txt").write_text("not a database\n")
    (root / "sub").mkdir()
    _TEMPLATE = root
    return root


@contextlib.contextmanager
def _cwd(path: Path) -> Iterator[None]:
    old = os.getcwd()
    os.chdir(path)
    try:
        yield
    finally:
        os.chdir(old)


def snapshot(root: Path) -> dict[str, str]:
    """Every file under ``root`` (relative name) with its SHA-256; folders as ``dir``,
    FIFOs and links by their kind (issue 29: a FIFO must not block the snapshot)."""
    out = {}
    for p in sorted(root.rglob("*")):
        rel = str(p.relative_to(root))
        if p.is_symlink():
            out[rel] = "link " + os.readlink(p)
        elif p.is_dir():
            out[rel] = "dir"
        elif p.is_file():
            out[rel] = hashlib.sha256(p.read_bytes()).hexdigest()
        else:  # a FIFO or a socket a case placed: its kind, never its (blocking) bytes
            out[rel] = f"special {oct(p.stat().st_mode)}"
    return out


@dataclass
class Result:
    code: int
    out: str
    err: str


class Workspace:
    """A fresh copy of the template folder."""

    def __init__(self) -> None:
        self.root = Path(tempfile.mkdtemp(prefix="crplan-case-"))
        shutil.copytree(_template(), self.root, dirs_exist_ok=True)
        self.before = snapshot(self.root)

    def cli(self, argv: Sequence[str], area: str = "cli") -> Result:
        """One in-process CLI call in the folder, under the time limit (counted in
        ``area``: :func:`count`)."""
        out, err = io.StringIO(), io.StringIO()
        with _cwd(self.root), contextlib.redirect_stdout(out), \
                contextlib.redirect_stderr(err), time_limit():
            try:
                code = main(list(argv))
            except SystemExit as exc:  # argparse: --help (0) and usage errors (2)
                code = exc.code if isinstance(exc.code, int) else 2
        count(area)
        return Result(int(code), out.getvalue(), err.getvalue())

    def check(self, r: Result, argv: Sequence[str], may_change: Sequence[str] = ()) -> None:
        """The promises every case keeps (see the module docstring)."""
        shown = " ".join(repr(a) for a in argv)
        assert r.code in (0, 1, 2), f"{shown}: exit {r.code}: {r.err}"
        assert "Traceback" not in r.err + r.out, f"{shown}: {r.err}"
        assert "internal error" not in r.err, f"{shown}: {r.err}"
        if r.code == 2:
            assert r.err.count("\n") == 1 and "error" in r.err, f"{shown}: {r.err!r}"
        after = snapshot(self.root)
        if r.code != 0:
            assert after == self.before, f"{shown} failed yet changed {_diff(self.before, after)}"
        else:
            changed = _diff(self.before, after)
            allowed = set(may_change)
            assert changed <= allowed, f"{shown} changed {changed - allowed}"
        for name in FOREIGN:
            assert after.get(name) == self.before[name], f"{shown} changed foreign {name}"
        assert not [n for n in after if n.endswith(("-wal", "-shm", "-journal"))], (
            f"{shown} left SQLite side files: {sorted(after)}")
        check_store(self.root / "fleet.db")

    def close(self) -> None:
        shutil.rmtree(self.root, ignore_errors=True)

    def __enter__(self) -> Workspace:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def _diff(a: dict[str, str], b: dict[str, str]) -> set[str]:
    return {k for k in set(a) | set(b) if a.get(k) != b.get(k)}


def check_store(db: Path) -> None:
    """``integrity_check`` and the wear invariants of every robot of a crplan store."""
    from crplan.app.session import Session
    from crplan.wear.store import WearStore

    if not db.exists() or db.stat().st_size == 0:
        return
    conn = sqlite3.connect(f"file:{db}?mode=ro", uri=True)
    try:
        wal = conn.execute("PRAGMA journal_mode").fetchone()[0] == "wal"
        if not wal:
            assert conn.execute("PRAGMA integrity_check").fetchone()[0] == "ok"
    finally:
        conn.close()
    with WearStore.open(db, readonly=True) as store:
        if wal:
            assert store._conn.execute("PRAGMA integrity_check").fetchone()[0] == "ok"
        names = [r.name for r in store.robots()]
    for name in names:
        with Session.of_robot(db, name, readonly=True) as s:
            assert_wear_invariants(s.robot.store, name, s.environment.sections)
    for side in ("-wal", "-shm"):
        Path(str(db) + side).unlink(missing_ok=True)  # a ro probe above may leave them


def assert_wear_invariants(store, name: str, envs) -> int:
    """Motor totals = sum of logged moves; segment counts = steps of logged paths;
    pose = end of the last move. Returns the number of moves."""
    moves = store.moves(name)
    motors = envs[0].motors
    steps = np.zeros((len(envs), motors), dtype=np.int64)
    traversals = [np.zeros(env.n_edges, dtype=np.int64) for env in envs]
    for m in moves:
        implied = np.zeros((len(envs), motors), dtype=np.int64)
        for k, (env, p) in enumerate(zip(envs, m["paths"])):
            if len(p) > 1:
                eid = env.edge_ids(p[:-1], p[1:])
                assert np.all(eid >= 0)
                np.add.at(implied[k], env.edge_motor[eid].astype(np.int64) - 1,
                          env.edge_steps[eid])
                np.add.at(traversals[k], eid, 1)
        assert np.array_equal(implied, np.array(m["motor_steps"]))
        assert all(np.isfinite(w) for w in m["weights"]) and np.isfinite(m["fitness"])
        steps += implied
    assert np.array_equal(store.motor_steps(name), steps)
    for k, env in enumerate(envs):
        assert np.array_equal(store.segment_traversals(name, k, env), traversals[k])
    if moves:
        assert list(store.robot(name).pose) == [p[-1] for p in moves[-1]["paths"]]
    return len(moves)
