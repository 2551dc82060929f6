"""Issue 29's generated hostile cases over the robot URL grammar (hypothesis, bounded and
derandomised like the suite's ``ci`` profile): ``sim://`` and ``simavr://`` URLs built
from valid and invalid keys and values (unknown, empty, repeated; numbers past their
range, NaN, words; state paths that are folders, devices, foreign files or missing
folders) and ``--fault`` specs, run in process through ``robot status``, ``robot demo``
and ``serve --board``.

Each case keeps :meth:`tests.hostile.harness.Workspace.check`'s promises: exit 0, 1 (the
board's refusal) or 2 (bad input, one line), no traceback, no internal error, under the
harness's time limit, every file byte for byte as before (sha256) and no file created
by a refused command. A board that was reached (exit 0 or 1) may leave its own files
(its ``state=`` file and lock, a simavr harness's ``.pty``/``.log``/...; the demo's
store): they are checked, then removed, and the folder must then be as before. A URL
the generator knows is wrong (an unknown key, an empty value, a key given twice,
``speed`` on ``sim://``) must be exit 2 naming the key. Counted by area
(:func:`tests.hostile.harness.count`) as ``robot-url`` (CLI) and ``robot-url-api`` (the
parser alone), outcomes by command and exit code (``outcome``).
"""

from __future__ import annotations

import os
import signal
import socket
from pathlib import Path
from urllib.parse import quote, unquote_plus, urlsplit

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from crplan.errors import CrplanError
from crplan.hardware.faults import NAMES as FAULT_NAMES
from crplan.hardware.faults import ONCE
from crplan.hardware.ports import MAX_SEED, parse_board_url
from tests.hostile.harness import Workspace, count, outcome, snapshot, time_limit

SETTINGS = settings(max_examples=170, deadline=None, derandomize=True, database=None,
                    suppress_health_check=list(HealthCheck))
ARM = ["--db", "fleet.db", "--robot", "arm"]
#: Where the workspace's robot ``arm`` is (its recorded motor positions): a board
#: started there agrees with the store (``robot status`` exit 0).
ARM_AT = "-210,280,-140,350"
#: The files a board keeps beside its ``state=`` path (the Python board's state and
#: lock, its atomic save's temporary file; a simavr harness's files).
BOARD_SUFFIXES = ("", ".lock", ".log", ".pty", ".cmd", ".stats", ".stats.tmp", ".tmp")

PROBABILITY = st.floats(0, 0.05).map(repr)
SECTION_MOTOR = st.tuples(st.integers(1, 4), st.integers(1, 2))  # the board's 4 sections
GOOD = {
    "seed": st.integers(0, MAX_SEED).map(str),
    "start": st.one_of(st.just(ARM_AT), st.lists(
        st.integers(-350, 350), min_size=4, max_size=4).map(lambda v: ",".join(map(str, v)))),
    "speed": st.sampled_from(["0", "1", "4", "0.5", "1e6", "2.0"]),
    "state": st.sampled_from(["b.json", "sub/b.json", "fresh", "sub/h"]),
    "uart-corrupt": PROBABILITY,
    "uart-drop": PROBABILITY,
    "lost-steps": st.tuples(SECTION_MOTOR, st.integers(1, 4), st.integers(1, 60)).map(
        lambda t: f"{t[0][0]}:{t[0][1]}:{t[1]}:{t[2]}"),
    "reset": st.integers(1, 40).map(str),
    "freeze": st.integers(1, 40).map(str),
    "encoder-misread": st.tuples(SECTION_MOTOR, st.integers(1, 4)).map(
        lambda t: f"{t[0][0]}:{t[0][1]}:{t[1]}"),
    "host-kill": st.integers(1, 40).map(str),
}
BAD = st.sampled_from([
    "abc", "-5", "1e400", "nan", "inf", "-inf", "-1", "0", "1.5", "4294967296",
    "2147483648", "2147483647", str(MAX_SEED + 1), "a,b", "nan,0,0,0", "1,2,3",
    "99999,0,0,0", "1,2,3,4,5", "0,0,0,351", "5:1:1:1", "1:3:1:1", "1:1:0:1", "1:1:1",
    "1:1:1:1:1", "1:1:1:4294967297", " ", "%20", "/dev/null", "/dev/zero", "sub", "fifo",
    "nowhere/b.json", "notes.txt", "foreign.db", "fleet.db", "..", "0x10", "1_000", "+3",
    "\u0663", "1; rm -rf x", "a&b", "%26", "%0A", "1e-400", "0.999999", "1.0"])
#: Keys the grammar does not have (``speed`` is one, for ``sim://``).
UNKNOWN = st.sampled_from(["Seed", "x", "seed ", "state.", "faults", "uart", "lost_steps",
                           "%00", "host kill"])
KEYS = ["state", "seed", "start", "speed", *FAULT_NAMES]


@st.composite
def pairs(draw, good: int = 6) -> list[tuple[str, str | None]]:
    """Up to six ``(key, value)`` pairs: mostly valid values (``good`` in ``good + 6``),
    some invalid, some keys unknown, repeated or without ``=`` (value ``None``)."""
    out: list[tuple[str, str | None]] = []
    for _ in range(draw(st.integers(0, 6))):
        kind = draw(st.sampled_from(["good"] * good + ["bad"] * 3 + ["empty", "bare",
                                                                    "unknown"]))
        key = draw(UNKNOWN) if kind == "unknown" else draw(st.sampled_from(KEYS))
        value = {"good": lambda: draw(GOOD.get(key, BAD)), "bad": lambda: draw(BAD),
                 "empty": lambda: "", "bare": lambda: None,
                 "unknown": lambda: draw(BAD)}[kind]()
        out.append((key, value))
    return out


def url_of(scheme: str, items: list[tuple[str, str | None]], encode: bool) -> str:
    parts = [k if v is None else f"{k}={quote(v, safe='/,:') if encode else v}"
             for k, v in items]
    return scheme + ("?" + "&".join(parts) if parts else "")


def surely_wrong(scheme: str, items: list[tuple[str, str | None]], encode: bool) -> str | None:
    """A key of ``items`` the generator knows is refused (an independent oracle for the
    grammar's structural rules), or ``None``."""
    seen: set[str] = set()
    for key, value in items:
        if "%" in key or ("&" in (value or "") and not encode):
            return None  # decoded or split differently: no structural verdict
        if key not in KEYS or (key == "speed" and scheme.startswith("sim:")):
            return key
        if value is None or not value.strip() or (
                not encode and value in ("%20", "%0A")):
            return key
        if key in seen and (key in ONCE or key not in FAULT_NAMES):
            return key
        seen.add(key)
    return None


def _prepare(root: Path) -> None:
    os.mkfifo(root / "fifo")


def _stop_harnesses(root: Path) -> None:
    """Stop the detached simavr harnesses a case started (by the pid in their ``.pty``
    file; they are this process's children, reaped here)."""
    for pty in root.rglob("*.pty"):
        try:
            pid = int(pty.read_text().split()[1])
            os.kill(pid, signal.SIGTERM)
            os.waitpid(pid, 0)
        except (OSError, ValueError, IndexError):
            pass


def _board_files(url: str, root: Path) -> set[str]:
    """The names (relative to ``root``) a reached board of ``url`` may leave."""
    states = [unquote_plus(v) for k, _, v in (item.partition("=") for item in
                                              urlsplit(url).query.split("&"))
              if unquote_plus(k) == "state"]
    return {os.path.relpath(os.path.abspath(root / state), root) + suffix
            for state in states for suffix in BOARD_SUFFIXES}


def run_case(argv: list[str], url: str, command: str, extra_allowed: tuple[str, ...] = ()):
    """One case in a fresh workspace, checked; returns its result."""
    with Workspace() as ws:
        _prepare(ws.root)
        ws.before = snapshot(ws.root)
        try:
            r = ws.cli(argv, area="robot-url")
        finally:
            _stop_harnesses(ws.root)
        outcome(command, r.code)
        if r.code in (0, 1):  # a reached board's own files: checked, then removed
            made = set(snapshot(ws.root)) - set(ws.before)
            allowed = _board_files(url, ws.root) | set(extra_allowed)
            assert made <= allowed, f"{argv}: made {made - allowed}"
            for name in extra_allowed:
                if name in made and name.endswith(".db"):
                    check_driven_store(ws.root / name)
            for name in made:
                (ws.root / name).unlink()
        ws.check(r, argv)
        return r


def check_driven_store(db: Path) -> None:
    """A store a board's run recorded into: ``integrity_check``, and every robot's
    motor totals the sum of its logged moves' (the moves hold the steps the encoders
    measured, which an aborted move's paths do not imply: not the dry-run invariant of
    :func:`tests.hostile.harness.check_store`)."""
    from crplan.wear.store import WearStore

    with WearStore.open(db, readonly=True) as store:
        assert store._conn.execute("PRAGMA integrity_check").fetchone()[0] == "ok"
        for robot in store.robots():
            totals = np.asarray(store.motor_steps(robot.name))
            logged = [np.asarray(m["motor_steps"]) for m in store.moves(robot.name)]
            assert np.array_equal(totals, sum(logged, np.zeros_like(totals)))
    for side in ("-wal", "-shm"):
        Path(str(db) + side).unlink(missing_ok=True)


SCHEMES = st.sampled_from(["sim://", "sim://demo", "sim:", "simavr://", "simavr:"])


@SETTINGS
@given(scheme=SCHEMES, items=pairs(), encode=st.booleans())
def test_robot_status_on_any_url(scheme, items, encode):
    url = url_of(scheme, items, encode)
    r = run_case(["robot", "status", "--port", url, *ARM], url, "robot-url-status")
    wrong = surely_wrong(scheme, items, encode)
    if wrong is not None:
        assert r.code == 2 and "argument --port" in r.err, (url, r.err)


@st.composite
def demo_cases(draw):
    """A ``sim://`` URL and ``--fault`` specs; no host-kill where the board outlives the
    host (that fault kills this process, as designed)."""
    items = draw(pairs(good=24))
    faults = draw(st.lists(st.one_of(
        *[st.sampled_from(FAULT_NAMES).flatmap(
            lambda k: GOOD[k].map(lambda v, k=k: f"{k}={v}"))] * 4,
        st.sampled_from(FAULT_NAMES).flatmap(lambda k: BAD.map(lambda v, k=k: f"{k}={v}")),
        st.sampled_from(["reset", "x=1", "=", "reset=", "lost-steps=1:1"])), max_size=3))
    if any(k == "state" for k, _ in items):
        items = [(k, v) for k, v in items if k != "host-kill"]
        faults = [f for f in faults if not f.startswith("host-kill")]
    return draw(st.sampled_from(["sim://", "sim://demo"])), items, faults


@settings(SETTINGS, max_examples=80)
@given(case=demo_cases(), encode=st.booleans())
def test_robot_demo_on_any_url_and_faults(case, encode):
    scheme, items, faults = case
    url = url_of(scheme, items, encode)
    argv = ["robot", "demo", "--db", "new.db", "--robot", "r", "--start", "50,47",
            "--goal", "3,14", "--port", url, *[a for f in faults for a in ("--fault", f)]]
    r = run_case(argv, url, "robot-url-demo", extra_allowed=("new.db",))
    if surely_wrong(scheme, items, encode) is not None:
        assert r.code == 2, (url, r.err)


@pytest.fixture(scope="module")
def port_in_use():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        s.listen()
        yield s.getsockname()[1]


def test_serve_on_any_board_url(port_in_use):
    """Every case exits 2: a bad URL is refused first, a good one then meets a port in
    use; no store is made either way."""
    @settings(SETTINGS, max_examples=60)
    @given(scheme=SCHEMES, items=pairs(), encode=st.booleans())
    def case(scheme, items, encode):
        url = url_of(scheme, items, encode)
        argv = ["serve", "--db", "new.db", "--port", str(port_in_use), "--board", url]
        r = run_case(argv, url, "robot-url-serve")
        assert r.code == 2 and "serving" not in r.err, (url, r.err)
        try:
            parse_board_url(url)
            good = True
        except CrplanError:
            good = False
        assert ("in use" in r.err) == good, (url, r.err)

    case()


@settings(SETTINGS, max_examples=300)
@given(scheme=SCHEMES, items=pairs(), encode=st.booleans())
def test_the_parser_alone(scheme, items, encode):
    """The parser's answer: one line, or values in their ranges; a structural error the
    generator knows is always refused."""
    url = url_of(scheme, items, encode)
    count("robot-url-api")
    with time_limit(5):
        try:
            board = parse_board_url(url)
        except CrplanError as exc:
            assert "\n" not in str(exc) and getattr(exc, "exit_code", 2) == 2
            return
    assert surely_wrong(scheme, items, encode) is None, url
    assert 0 <= board.seed <= MAX_SEED
    assert board.start is None or (len(board.start) == 4
                                   and all(abs(x) <= 350 for x in board.start))
    assert board.speed == 0 or 0.1 <= board.speed <= 1e6
    f = board.faults
    assert all(1 <= x < 2**31 for _, k, n in f.lost_steps for x in (k, n))
    assert all(1 <= k < 2**31 for _, k in f.encoder_misread)
    assert all(x is None or 1 <= x < 2**31 for x in (f.reset, f.host_kill))
