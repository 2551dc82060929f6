"""The intent log of moves sent to a robot: written before a move is sent, closed after
the board reported it (or after a crash, when the encoders were read again).

Tables, in the wear store's file, created by the first write (inside its transaction):

- ``hw_intents``: one row per execution sent to a board: the robot, the plan (planner,
  parameters, weights, criteria, fitness, paths), the activations (board motor, signed
  steps) in order, the motor positions at the start (steps, from the encoders), its state
  (``open``, ``done``, ``aborted``) and, once closed, what the encoders measured.
- ``hw_positions``: each robot's motor positions in steps as last measured (the truth
  when a robot stopped between grid points; the store's pose is the last grid point
  reached).

The wear of a move is recorded by the store (:meth:`WearStore.execute`, one transaction),
with the intent's id in the move's parameters; that row is the move's commit point, so
closing an intent twice, or after a crash between the two, never counts a move twice.
Steps off the grid (a jog, an activation cut short, steps lost within the tolerance) are
part of that move (``Move.off_grid_steps``), so the moves add up to the totals.

Examples
--------
>>> import os, tempfile
>>> from crplan.wear.store import WearStore
>>> from crplan.geometry.environments import build_environment
>>> store = WearStore.create(os.path.join(tempfile.mkdtemp(), "f.db"))
>>> store.add_robot("r", build_environment(2), sections=1)
>>> open_intents(store, "r")
[]
>>> i = open_intent(store, "r", {"paths": [[30, 31]]}, [(0, 70)], [0, 0, 0, 0])
>>> [x["id"] for x in open_intents(store, "r")]
[1]
>>> close_intent(store, "r", i, "aborted", {"steps": [[40, 0]]}, [40, 0, 0, 0])
>>> store.motor_steps("r").tolist(), open_intents(store, "r"), positions(store, "r")
([[0, 0]], [], [40, 0, 0, 0])
"""

from __future__ import annotations

import json
import sqlite3
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from datetime import UTC, datetime
from typing import Any

from crplan.errors import WearStoreError
from crplan.wear.store import (
    BUSY_TIMEOUT_S,
    MEMORY,
    WearStore,
    read_positions_record,
    write_positions_record,
)

_TABLES = """
CREATE TABLE IF NOT EXISTS hw_intents (
    id INTEGER PRIMARY KEY,
    robot TEXT NOT NULL,
    utc TEXT NOT NULL,
    state TEXT NOT NULL CHECK (state IN ('open', 'done', 'aborted')),
    plan TEXT NOT NULL,
    activations TEXT NOT NULL,
    start TEXT NOT NULL,
    result TEXT,
    closed_utc TEXT
);
CREATE INDEX IF NOT EXISTS hw_intents_open ON hw_intents(robot, state);
CREATE TABLE IF NOT EXISTS hw_positions (
    robot TEXT PRIMARY KEY,
    positions TEXT NOT NULL,
    utc TEXT NOT NULL
)
"""


def _connect(store: WearStore) -> sqlite3.Connection:
    if str(store.path) == MEMORY:
        raise WearStoreError("the intent log needs a wear store file, not ':memory:'")
    conn = sqlite3.connect(str(store.path), timeout=BUSY_TIMEOUT_S, isolation_level=None)
    conn.execute(f"PRAGMA busy_timeout = {int(BUSY_TIMEOUT_S * 1000)}")
    conn.execute("PRAGMA synchronous = FULL")
    return conn


@contextmanager
def _writing(store: WearStore) -> Iterator[sqlite3.Connection]:
    """One ``BEGIN IMMEDIATE`` transaction, the tables created inside it if missing."""
    conn = _connect(store)
    try:
        conn.execute("BEGIN IMMEDIATE")
        try:
            for stmt in _TABLES.strip().split(";"):
                conn.execute(stmt)
            yield conn
        except BaseException:
            conn.execute("ROLLBACK")
            raise
        else:
            conn.execute("COMMIT")
    finally:
        conn.close()


def _reading(store: WearStore, sql: str, args: tuple[Any, ...]) -> list[tuple[Any, ...]]:
    conn = _connect(store)
    try:
        if not conn.execute("SELECT 1 FROM sqlite_master WHERE type='table' AND "
                            "name='hw_intents'").fetchone():
            return []
        return conn.execute(sql, args).fetchall()
    finally:
        conn.close()


def open_intent(store: WearStore, robot: str, plan: dict[str, Any],
                activations: Sequence[tuple[int, int]], start: Sequence[int]) -> int:
    """Record that ``activations`` are about to be sent; returns the intent's id."""
    store.robot(robot)  # the robot exists, or a clear error
    with _writing(store) as conn:
        cur = conn.execute(
            "INSERT INTO hw_intents (robot, utc, state, plan, activations, start) "
            "VALUES (?, ?, 'open', ?, ?, ?)",
            (robot, _utc(), json.dumps(plan, default=str),
             json.dumps([[int(m), int(s)] for m, s in activations]),
             json.dumps([int(x) for x in start])))
        return int(cur.lastrowid or 0)


def open_intents(store: WearStore, robot: str) -> list[dict[str, Any]]:
    """The robot's intents not yet closed, oldest first."""
    rows = _reading(store, "SELECT id, utc, plan, activations, start FROM hw_intents "
                    "WHERE robot = ? AND state = 'open' ORDER BY id", (robot,))
    return [{"id": i, "utc": u, "plan": json.loads(p),
             "activations": [tuple(a) for a in json.loads(a_)], "start": json.loads(s)}
            for i, u, p, a_, s in rows]


def intents(store: WearStore, robot: str) -> list[dict[str, Any]]:
    """Every intent of the robot, with its state and result."""
    rows = _reading(store, "SELECT id, state, result FROM hw_intents WHERE robot = ? "
                    "ORDER BY id", (robot,))
    return [{"id": i, "state": s, "result": json.loads(r) if r else None}
            for i, s, r in rows]


def driven_by_board(store: WearStore, robot: str) -> bool:
    """Whether a board has driven the robot (an intent was logged for it): its record is
    then what its encoders measured, never a plan recorded as planned."""
    if str(store.path) == MEMORY:
        return False
    return bool(_reading(store, "SELECT 1 FROM hw_intents WHERE robot = ? LIMIT 1", (robot,)))


def last_result(store: WearStore, robot: str) -> dict[str, Any] | None:
    """The result of the robot's last closed intent (``None`` if there is none)."""
    rows = _reading(store, "SELECT result FROM hw_intents WHERE robot = ? AND state != "
                    "'open' ORDER BY id DESC LIMIT 1", (robot,))
    return json.loads(rows[0][0]) if rows and rows[0][0] else None


def close_intent(store: WearStore, robot: str, intent: int, state: str,
                 result: dict[str, Any], measured_positions: Sequence[int],
                 keep_positions: bool = False) -> None:
    """Close an open intent (``done`` or ``aborted``) and store the measured positions
    (unless ``keep_positions``: a sync logs the difference from the recorded ones
    first): one transaction. Closing a closed intent does nothing (so a reconciliation
    may run twice). The wear of what the intent did is the store's move
    (:meth:`WearStore.execute`), never added here."""
    if state not in ("done", "aborted"):
        raise WearStoreError(f"intent state {state!r}: expected 'done' or 'aborted'")
    store.robot(robot)  # the robot exists, or a clear error
    with _writing(store) as conn:
        row = conn.execute("SELECT state FROM hw_intents WHERE id = ? AND robot = ?",
                           (intent, robot)).fetchone()
        if row is None:
            raise WearStoreError(f"intent {intent} of robot {robot!r} is not in the log")
        if row[0] != "open":
            return
        conn.execute("UPDATE hw_intents SET state = ?, result = ?, closed_utc = ? "
                     "WHERE id = ?", (state, json.dumps(result), _utc(), intent))
        if not keep_positions:
            _set_positions(conn, robot, measured_positions)


def set_positions(store: WearStore, robot: str, measured: Sequence[int]) -> None:
    """Record the robot's motor positions as measured now (steps)."""
    with _writing(store) as conn:
        _set_positions(conn, robot, measured)


def _set_positions(conn: sqlite3.Connection, robot: str, measured: Sequence[int]) -> None:
    """The store's record of the positions (its format), the off-grid order kept: the
    store's move of the same measurement wrote it."""
    write_positions_record(conn, robot, measured, read_positions_record(conn, robot)[1])


def positions(store: WearStore, robot: str) -> list[int] | None:
    """The robot's last measured motor positions in steps, if any were recorded."""
    conn = _connect(store)
    try:
        return read_positions_record(conn, robot)[0]
    finally:
        conn.close()


def _utc() -> str:
    return datetime.now(UTC).isoformat(timespec="milliseconds")
