"""The wear store (SPEC §6): one SQLite file per fleet.

Tables: ``meta`` (application tag, schema version), ``robots`` (sections, environment,
parameters, pose), ``motors`` (lifetime steps), ``segments`` (traversal counts) and
``moves`` (an append-only log of executed plans). Executing a plan updates all of them
in one ``BEGIN IMMEDIATE`` transaction, so a crash never leaves a half-recorded move and
concurrent writers queue instead of losing updates (WAL, busy timeout).

Files that are not crplan's are never changed: every file is first opened read-only and
checked (application tag, schema version, tables) before a writing connection, which
switches a crplan store to WAL, is made. Commands that only read open read-only
(``WearStore.open(path, readonly=True)``) and never create a file. Numbers that are not
finite never enter the store.
"""

from __future__ import annotations

import json
import math
import os
import sqlite3
import stat
import time
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

import numpy as np

from crplan.errors import MotorRangeError, ParameterError, WearStoreError
from crplan.geometry.environments import Environment
from crplan.geometry.workspace import NO_POSITION

APPLICATION = "crplan-wear-store"
SCHEMA_VERSION = 1
BUSY_TIMEOUT_S = 60.0
#: Path of a store kept in memory (simulations): same code, no file, no fsync.
MEMORY = ":memory:"
#: The largest count SQLite stores (a LIMIT beyond it is an error there).
SQLITE_MAX_INT = 2**63 - 1
#: Tables a store of this schema version has (more may be added by other modules).
TABLES = ("meta", "robots", "motors", "segments", "moves")

_SCHEMA = """
CREATE TABLE meta (key TEXT PRIMARY KEY, value TEXT NOT NULL);
CREATE TABLE robots (
    id INTEGER PRIMARY KEY,
    name TEXT NOT NULL UNIQUE,
    environment INTEGER NOT NULL,
    sections INTEGER NOT NULL,
    radius REAL NOT NULL,
    motor_range INTEGER NOT NULL,
    steps_per_move INTEGER NOT NULL,
    composition TEXT NOT NULL,
    pose TEXT NOT NULL,
    created_utc TEXT NOT NULL
);
CREATE TABLE motors (
    robot_id INTEGER NOT NULL REFERENCES robots(id) ON DELETE CASCADE,
    section INTEGER NOT NULL,
    motor INTEGER NOT NULL,
    steps INTEGER NOT NULL DEFAULT 0,
    PRIMARY KEY (robot_id, section, motor)
);
CREATE TABLE segments (
    robot_id INTEGER NOT NULL REFERENCES robots(id) ON DELETE CASCADE,
    section INTEGER NOT NULL,
    u INTEGER NOT NULL,
    v INTEGER NOT NULL,
    traversals INTEGER NOT NULL,
    PRIMARY KEY (robot_id, section, u, v)
);
CREATE TABLE moves (
    id INTEGER PRIMARY KEY,
    robot_id INTEGER NOT NULL REFERENCES robots(id) ON DELETE CASCADE,
    utc TEXT NOT NULL,
    planner TEXT NOT NULL,
    params TEXT NOT NULL,
    weights TEXT NOT NULL,
    paths TEXT NOT NULL,
    motor_steps TEXT NOT NULL,
    criteria TEXT NOT NULL,
    fitness REAL NOT NULL
);
CREATE INDEX moves_robot ON moves(robot_id);
"""


def _finite(label: str, value: object) -> float:
    try:
        out = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError, OverflowError):
        out = math.nan
    if isinstance(value, bool) or not math.isfinite(out):
        raise ParameterError(f"{label} {value!r}: expected a finite number; nothing recorded")
    return out


def _finite_json(label: str, value: object) -> str:
    """JSON of ``value``; NaN or infinity anywhere in it is refused."""
    try:
        return json.dumps(value, default=str, allow_nan=False)
    except ValueError:
        raise ParameterError(f"{label} {value!r}: holds a number that is not finite; "
                             f"nothing recorded") from None


@dataclass(frozen=True)
class RobotRecord:
    id: int
    name: str
    environment: int | str
    sections: int
    radius: float
    motor_range: int
    steps_per_move: int
    composition: str
    pose: tuple[int, ...]


@dataclass(frozen=True)
class Move:
    """What one executed plan does to a robot: paths per section and its scores."""

    paths: list[list[int]]
    planner: str = "manual"
    params: dict[str, Any] | None = None
    weights: list[float] | None = None
    criteria: dict[str, float] | None = None
    fitness: float = 0.0
    #: Steps the paths cannot count, as ``(section from 0, motor from 1, steps)``: a jog's
    #: or an activation cut short between grid points (added as their size), and the
    #: difference of the encoders from a grid point within the tolerance (signed: steps
    #: lost are subtracted). In the move's ``motor_steps`` and the totals alike.
    off_grid_steps: tuple[tuple[int, int, int], ...] = ()
    #: The motor positions (steps, two per section) the move ended at, as measured;
    #: default: the end points' (the motor-state graph's positions).
    positions: tuple[int, ...] | None = None


#: The robot's motor positions as last recorded (the truth when a robot stopped between
#: grid points; the pose is the last grid point reached). Created by the first write.
#: ``positions`` is JSON ``{"steps": [...], "left_grid": [board motor, ...]}``: the
#: motors off the pose's grid positions, in the order they last turned (Environment 1's
#: two-stage model puts the tip by that order, so a way back to the grid point undoes
#: it, last first); older stores hold the list of steps alone.
_POSITIONS_TABLE = """CREATE TABLE IF NOT EXISTS hw_positions (
    robot TEXT PRIMARY KEY,
    positions TEXT NOT NULL,
    utc TEXT NOT NULL
)"""


def read_positions_record(conn: sqlite3.Connection, name: str
                          ) -> tuple[list[int] | None, list[int]]:
    """A robot's row of ``hw_positions``: the steps (``None`` if never measured) and the
    motors off the grid, last turned last (``_POSITIONS_TABLE``)."""
    row = None
    if _has_table(conn, "hw_positions"):
        row = conn.execute("SELECT positions FROM hw_positions WHERE robot = ?",
                           (name,)).fetchone()
    if row is None:
        return None, []
    data = json.loads(row[0])
    if isinstance(data, list):  # an older store: the steps alone
        return [int(x) for x in data], []
    return [int(x) for x in data["steps"]], [int(m) for m in data["left_grid"]]


def write_positions_record(conn: sqlite3.Connection, name: str, steps: Sequence[int],
                           left_grid: Sequence[int]) -> None:
    """Set a robot's row of ``hw_positions`` (inside the caller's transaction)."""
    conn.execute(_POSITIONS_TABLE)
    record = {"steps": [int(x) for x in steps], "left_grid": [int(m) for m in left_grid]}
    conn.execute("INSERT INTO hw_positions (robot, positions, utc) VALUES (?, ?, ?) "
                 "ON CONFLICT(robot) DO UPDATE SET positions = excluded.positions, "
                 "utc = excluded.utc", (name, json.dumps(record), _utc()))


def pose_positions(envs: Sequence[Environment], pose: Sequence[int]) -> list[int]:
    """The motor positions (steps, two per section) that hold ``pose``: each point's
    from the first motor-position table that has it (a robot's motor-state graph has
    one table, so this is exact there).

    >>> from crplan.geometry.environments import build_environment
    >>> env = build_environment(2)
    >>> pose_positions([env, env], [31, 30])
    [70, 0, 0, 0]
    """
    out: list[int] = []
    for env, i in zip(envs, pose):
        for table in env.motor_position_tables():
            row = table[int(i)]
            if (row != NO_POSITION).all():
                out += [int(x) for x in row]
                break
        else:
            raise WearStoreError(f"point {i} of {env.name} has no motor positions")
    return out


def check_section_path(k: int, env: Environment, path: Sequence[int]) -> None:
    """Refuse a section's path (``k`` from 0) that steps between points that are not
    neighbours or drives a motor beyond the range (nothing recorded)."""
    bad = env.first_invalid_step(path)
    if bad is not None:
        raise ParameterError(f"section {k + 1} path steps {bad[0]}->{bad[1]} between "
                             f"points that are not neighbours; nothing recorded")
    if not env.within_motor_range(path):
        raise MotorRangeError(f"section {k + 1} path would drive a motor beyond "
                              f"+-{env.section.motor_range // 2} steps; nothing recorded")


class WearStore:
    """A crplan wear store file.

    Examples
    --------
    >>> import tempfile, os
    >>> from crplan.geometry.environments import build_environment
    >>> path = os.path.join(tempfile.mkdtemp(), "fleet.db")
    >>> store = WearStore.create(path)
    >>> env = build_environment(2)
    >>> store.add_robot("r1", env, sections=2)
    >>> store.execute("r1", [env, env], Move(paths=[[30, 31], [30]]))
    1
    >>> store.motor_steps("r1").tolist()
    [[70, 0], [0, 0]]
    """

    def __init__(self, path: str | Path, _conn: sqlite3.Connection) -> None:
        self.path = Path(path)
        self._conn = _conn

    # ------------------------------------------------------------- opening
    @classmethod
    def create(cls, path: str | Path) -> WearStore:
        """Open ``path``, creating an empty store if the file does not exist (or is
        empty); an existing file that is not a crplan store of a version this crplan
        reads is refused before anything is written to it."""
        if str(path) == MEMORY:
            memory = sqlite3.connect(MEMORY, isolation_level=None)
            _create_schema(memory)
            return cls(MEMORY, memory)
        p = Path(path)
        if p.is_dir():
            raise WearStoreError(f"wear store {str(p)!r} is a folder, not a file")
        _refuse_special(p)
        if p.exists() and p.stat().st_size > 0:
            return cls.open(p)
        if p.parent and not p.parent.is_dir():
            raise WearStoreError(f"database folder {str(p.parent)!r} does not exist")
        conn = None
        try:
            conn = _connect(p)
            with _transaction(conn):
                if not _has_table(conn, "meta"):
                    _create_schema(conn)
        except (sqlite3.Error, OSError, WearStoreError) as exc:
            if conn is not None:
                conn.close()
            raise WearStoreError(f"cannot create wear store {str(p)!r}: {exc}") from None
        store = cls(p, conn)
        store._check()
        return store

    @classmethod
    def open(cls, path: str | Path, readonly: bool = False) -> WearStore:
        """Open an existing store; clear errors for a missing file, a foreign database or
        a newer schema, and nothing is changed. ``readonly=True``: nothing is ever
        written (the file is opened read-only; the command only reads)."""
        p = Path(path)
        if not p.exists():
            raise WearStoreError(f"wear store {str(p)!r} does not exist (create it with "
                                 f"'crplan wear init')")
        _refuse_special(p)
        if not p.is_file():
            raise WearStoreError(f"wear store {str(p)!r} is not a file")
        probe = cls(p, _connect_readonly(p))
        probe._check()
        if readonly:
            return probe
        probe.close()
        try:
            conn = _connect(p)
        except sqlite3.Error as exc:
            raise WearStoreError(f"wear store {str(p)!r} cannot be written: {exc}") from None
        return cls(p, conn)

    def _check(self) -> None:
        """Refuse (and close) anything but a crplan store of a version this crplan reads."""
        try:
            self._check_meta()
        except BaseException:
            with _quiet():
                self._conn.close()
            raise

    def _check_meta(self) -> None:
        where = repr(str(self.path))
        try:
            if not _has_table(self._conn, "meta"):
                raise WearStoreError(f"{where} is not a crplan wear store (no meta table)")
            meta = dict(self._conn.execute("SELECT key, value FROM meta").fetchall())
            missing = [t for t in TABLES if not _has_table(self._conn, t)]
        except (sqlite3.Error, ValueError, TypeError) as exc:
            raise WearStoreError(f"{where} is not a crplan wear store: {exc}") from None
        if meta.get("application") != APPLICATION:
            raise WearStoreError(f"{where} is not a crplan wear store "
                                 f"(application {meta.get('application')!r})")
        raw = meta.get("schema_version", "0")
        try:
            version = int(str(raw))
        except ValueError:
            raise WearStoreError(f"{where} has schema version {raw!r}; expected a whole "
                                 f"number up to {SCHEMA_VERSION}") from None
        if version < 1:
            raise WearStoreError(f"{where} has schema version {raw!r}; expected a whole "
                                 f"number 1..{SCHEMA_VERSION}: not a crplan wear store")
        if version > SCHEMA_VERSION:
            raise WearStoreError(
                f"{where} has schema version {version}; this crplan reads versions "
                f"up to {SCHEMA_VERSION}: upgrade crplan"
            )
        if missing:
            raise WearStoreError(f"{where} is a damaged crplan wear store: table(s) "
                                 f"{', '.join(missing)} missing")

    def close(self) -> None:
        self._conn.close()

    def __enter__(self) -> WearStore:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # ------------------------------------------------------------- robots
    def add_robot(
        self, name: str, env: Environment, sections: int, composition: str = "translate",
        pose: Sequence[int] | None = None,
    ) -> None:
        """Register a robot whose sections all use ``env``; pose defaults to straight up.
        Its name is 1..128 printable characters without leading or trailing blanks (user
        input is held to the stricter ``crplan.app.validate.ROBOT_NAME_RULE``)."""
        if (not isinstance(name, str) or not 0 < len(name) <= 128 or not name.isprintable()
                or name.strip() != name):
            raise ParameterError(f"robot name {name!r}: expected 1..128 printable characters, "
                                 f"no leading or trailing blanks")
        if not isinstance(sections, int) or sections < 1:
            raise ParameterError(f"sections {sections!r}: expected a whole number >= 1")
        pose_t = [env.straight_up] * sections if pose is None else [int(x) for x in pose]
        if len(pose_t) != sections:
            raise ParameterError(f"pose {pose_t}: expected {sections} indices")
        for k in pose_t:
            env.check_index(k, "pose index")
        s = env.section
        with _transaction(self._conn):
            if self._conn.execute("SELECT 1 FROM robots WHERE name = ?", (name,)).fetchone():
                raise WearStoreError(f"robot {name!r} already exists in {str(self.path)!r}")
            cur = self._conn.execute(
                "INSERT INTO robots (name, environment, sections, radius, motor_range, "
                "steps_per_move, composition, pose, created_utc) VALUES (?,?,?,?,?,?,?,?,?)",
                (name, env.kind, sections, s.radius, s.motor_range, s.steps_per_move,
                 composition, json.dumps(pose_t), _utc()),
            )
            rid = cur.lastrowid
            self._conn.executemany(
                "INSERT INTO motors (robot_id, section, motor, steps) VALUES (?,?,?,0)",
                [(rid, k, m) for k in range(sections) for m in range(1, env.motors + 1)],
            )

    def robots(self) -> list[RobotRecord]:
        rows = self._conn.execute(
            "SELECT id, name, environment, sections, radius, motor_range, steps_per_move, "
            "composition, pose FROM robots ORDER BY id").fetchall()
        return [RobotRecord(id=r[0], name=r[1], environment=r[2], sections=r[3], radius=r[4],
                            motor_range=r[5], steps_per_move=r[6], composition=r[7],
                            pose=tuple(json.loads(r[8]))) for r in rows]

    def robot(self, name: str) -> RobotRecord:
        for r in self.robots():
            if r.name == name:
                return r
        known = ", ".join(r.name for r in self.robots()) or "none"
        raise WearStoreError(f"robot {name!r} is not in {str(self.path)!r} (robots: {known})")

    # ------------------------------------------------------------- reading
    def motor_steps(self, name: str) -> np.ndarray:
        """Lifetime steps, shape (sections, motors per section)."""
        r = self.robot(name)
        rows = self._conn.execute(
            "SELECT section, motor, steps FROM motors WHERE robot_id = ?", (r.id,)).fetchall()
        out = np.zeros((r.sections, max((m for _, m, _ in rows), default=2)), dtype=np.int64)
        for sec, mot, steps in rows:
            out[sec, mot - 1] = steps
        return out

    def segment_traversals(self, name: str, section: int, env: Environment) -> np.ndarray:
        """Traversal count of each edge of ``env`` for one section, shape (E,)."""
        r = self.robot(name)
        out = np.zeros(env.n_edges, dtype=np.int64)
        rows = self._conn.execute(
            "SELECT u, v, traversals FROM segments WHERE robot_id = ? AND section = ?",
            (r.id, section)).fetchall()
        if rows:
            arr = np.array(rows, dtype=np.int64)
            eid = env.edge_ids(arr[:, 0], arr[:, 1])
            out[eid[eid >= 0]] = arr[eid >= 0, 2]
        return out

    def top_segments(self, name: str, limit: int = 10) -> list[dict[str, int]]:
        if (isinstance(limit, bool) or not isinstance(limit, int)
                or not 0 <= limit <= SQLITE_MAX_INT):
            raise ParameterError(f"limit {limit!r}: expected a whole number 0..{SQLITE_MAX_INT}")
        r = self.robot(name)
        rows = self._conn.execute(
            "SELECT section, u, v, traversals FROM segments WHERE robot_id = ? "
            "ORDER BY traversals DESC, section, u, v LIMIT ?", (r.id, limit)).fetchall()
        return [{"section": s + 1, "u": u, "v": v, "traversals": t} for s, u, v, t in rows]

    def moves(self, name: str | None = None) -> list[dict[str, Any]]:
        q = ("SELECT m.id, r.name, m.utc, m.planner, m.params, m.weights, m.paths, "
             "m.motor_steps, m.criteria, m.fitness FROM moves m JOIN robots r ON r.id = "
             "m.robot_id")
        args: tuple[Any, ...] = ()
        if name is not None:
            q += " WHERE r.id = ?"
            args = (self.robot(name).id,)
        rows = self._conn.execute(q + " ORDER BY m.id", args).fetchall()
        return [
            {"id": i, "robot": rn, "utc": utc, "planner": pl, "params": json.loads(pa),
             "weights": json.loads(w), "paths": json.loads(p), "motor_steps": json.loads(ms),
             "criteria": json.loads(c), "fitness": f}
            for i, rn, utc, pl, pa, w, p, ms, c, f in rows
        ]

    def move_count(self, name: str) -> int:
        r = self.robot(name)
        return int(self._conn.execute(
            "SELECT COUNT(*) FROM moves WHERE robot_id = ?", (r.id,)).fetchone()[0])

    # ------------------------------------------------------------- writing
    def execute(self, name: str, envs: Sequence[Environment], move: Move) -> int:
        """Record an executed plan in one transaction; returns the move's id.

        Every check (pose, validity, motor range, finite scores) happens before anything
        is written.
        """
        r = self.robot(name)
        if not isinstance(move.paths, (list, tuple)) or not all(
                isinstance(p, (list, tuple)) and p and all(
                    isinstance(i, (int, np.integer)) and not isinstance(i, bool) for i in p)
                for p in move.paths):
            raise ParameterError(f"move paths {str(move.paths)[:80]}: expected one non-empty "
                                 f"list of point indices per section; nothing recorded")
        fitness = _finite("fitness", move.fitness)
        if not isinstance(move.weights, (list, tuple, np.ndarray, type(None))):
            raise ParameterError(f"weights {move.weights!r}: expected a list of numbers; "
                                 f"nothing recorded")
        if not isinstance(move.criteria, (dict, type(None))) or not isinstance(
                move.params, (dict, type(None))):
            raise ParameterError("criteria and params: expected mappings; nothing recorded")
        weights = [_finite("weight", w) for w in (move.weights if move.weights is not None
                                                  else [])]
        criteria = {str(k): _finite(f"criterion {k!r}", v)
                    for k, v in (move.criteria or {}).items()}
        params_json = _finite_json("planner parameters", move.params or {})
        if not isinstance(move.planner, str) or not 0 < len(move.planner) <= 64:
            raise ParameterError(f"planner {move.planner!r}: expected a name of 1..64 "
                                 f"characters; nothing recorded")
        if len(move.paths) != r.sections or len(envs) != r.sections:
            raise ParameterError(f"move with {len(move.paths)} paths: robot {name!r} has "
                                 f"{r.sections} sections")
        steps = np.zeros((r.sections, envs[0].motors if envs else 2), dtype=np.int64)
        traversed: list[tuple[int, int, int]] = []
        for k, (env, path) in enumerate(zip(envs, move.paths)):
            check_section_path(k, env, path)
            p = np.asarray(path, dtype=np.int64)
            if len(p) > 1:
                eid = env.edge_ids(p[:-1], p[1:])
                np.add.at(steps[k], env.edge_motor[eid].astype(np.int64) - 1,
                          env.edge_steps[eid])
                a, b = np.minimum(p[:-1], p[1:]), np.maximum(p[:-1], p[1:])
                traversed += [(k, int(x), int(y)) for x, y in zip(a, b)]
        self._add_off_grid_steps(r, steps, move.off_grid_steps)
        end = [int(p[-1]) for p in move.paths]
        positions = self._end_positions(r, envs, end, move.positions)
        with _transaction(self._conn):
            pose = tuple(json.loads(self._conn.execute(
                "SELECT pose FROM robots WHERE id = ?", (r.id,)).fetchone()[0]))
            starts = tuple(int(p[0]) for p in move.paths)
            if starts != pose:
                raise ParameterError(f"move starts at {list(starts)} but robot {name!r} is at "
                                     f"{list(pose)}; nothing recorded")
            self._conn.executemany(
                "UPDATE motors SET steps = steps + ? WHERE robot_id = ? AND section = ? "
                "AND motor = ?",
                [(int(steps[k, m]), r.id, k, m + 1) for k in range(r.sections)
                 for m in range(steps.shape[1]) if steps[k, m]])
            self._conn.executemany(
                "INSERT INTO segments (robot_id, section, u, v, traversals) VALUES (?,?,?,?,1) "
                "ON CONFLICT(robot_id, section, u, v) DO UPDATE SET traversals = traversals + 1",
                [(r.id, k, a, b) for k, a, b in traversed])
            cur = self._conn.execute(
                "INSERT INTO moves (robot_id, utc, planner, params, weights, paths, motor_steps, "
                "criteria, fitness) VALUES (?,?,?,?,?,?,?,?,?)",
                (r.id, _utc(), move.planner, params_json, json.dumps(weights),
                 json.dumps(move.paths), json.dumps(steps.tolist()), json.dumps(criteria),
                 fitness))
            totals = self.motor_steps(name)  # with this move's steps
            if (totals < 0).any():
                raise ParameterError(f"move would make motor totals negative "
                                     f"({totals.tolist()}); nothing recorded")
            self._conn.execute("UPDATE robots SET pose = ? WHERE id = ?",
                               (json.dumps(end), r.id))
            turned = [2 * k + int(m) - 1 for k, (env, path) in enumerate(zip(envs, move.paths))
                      for m in (env.edge_motor[env.edge_ids(np.asarray(path[:-1]), np.asarray(
                          path[1:]))] if len(path) > 1 else ())]
            turned += [2 * k + m - 1 for k, m, n in move.off_grid_steps if n]
            self._set_positions(name, positions, pose_positions(envs, end), turned)
            return int(cur.lastrowid or 0)

    @staticmethod
    def _add_off_grid_steps(r: RobotRecord, steps: np.ndarray,
                            items: Sequence[tuple[int, int, int]]) -> None:
        """``Move.off_grid_steps`` checked and added to ``steps`` (nothing written)."""
        for item in items:
            if (len(item) != 3 or not all(isinstance(x, (int, np.integer))
                                          and not isinstance(x, bool) for x in item)
                    or not 0 <= item[0] < r.sections or not 1 <= item[1] <= steps.shape[1]):
                raise ParameterError(f"off-grid steps {item!r}: expected (section 0.."
                                     f"{r.sections - 1}, motor 1..{steps.shape[1]}, steps); "
                                     f"nothing recorded")
            steps[item[0], item[1] - 1] += int(item[2])

    @staticmethod
    def _end_positions(r: RobotRecord, envs: Sequence[Environment], end: list[int],
                       measured: Sequence[int] | None) -> list[int]:
        """The motor positions a move ends at: as measured, else its end points'."""
        positions = (pose_positions(envs, end) if measured is None
                     else [int(x) for x in measured])
        if len(positions) != 2 * r.sections or any(abs(x) > 2**31 for x in positions):
            raise ParameterError(f"positions {positions}: expected {2 * r.sections} motor "
                                 f"positions in steps; nothing recorded")
        return positions

    def _set_positions(self, name: str, positions: Sequence[int], grid: Sequence[int],
                       turned: Sequence[int]) -> None:
        """Inside the caller's transaction: ``positions`` measured, ``grid`` the pose's,
        ``turned`` the board motors that turned, in order (``_POSITIONS_TABLE``)."""
        self._conn.execute(_POSITIONS_TABLE)
        order = [m for m in self._positions_record(name)[1] if m not in turned]
        for m in turned:
            order = [x for x in order if x != m] + [int(m)]
        left = [m for m in order if 0 <= m < len(grid) and positions[m] != grid[m]]
        write_positions_record(self._conn, name, positions, left)

    def _positions_record(self, name: str) -> tuple[list[int] | None, list[int]]:
        return read_positions_record(self._conn, name)

    def left_grid(self, name: str) -> list[int]:
        """The robot's board motors off its pose's grid positions, in the order they last
        turned (empty on the grid point; only a motor that turned since counts)."""
        self.robot(name)
        return self._positions_record(name)[1]

    def positions(self, name: str, envs: Sequence[Environment]) -> list[int]:
        """The robot's motor positions as recorded (steps, two per section): as last
        measured, or, where nothing was measured yet, its pose's (:func:`pose_positions`).
        """
        r = self.robot(name)
        values = self._positions_record(name)[0]
        if values is None:
            return pose_positions(envs, r.pose)
        return values[:2 * r.sections]  # older stores kept all four of the board's

    def sync(self, name: str, envs: Sequence[Environment], pose: Sequence[int],
             positions: Sequence[int], params: dict[str, Any]) -> int:
        """Take measured motor positions as the truth: the pose and positions set, and a
        ``sync`` move logged with ``params`` (the difference), no wear counted (how the
        motors got there is unknown). One transaction; returns the move's id."""
        r = self.robot(name)
        pose = [int(p) for p in pose]
        for k, (env, i) in enumerate(zip(envs, pose)):
            env.check_index(i, f"section {k + 1} pose")
        params_json = _finite_json("sync parameters", params)
        zeros = np.zeros((r.sections, 2), dtype=np.int64).tolist()
        with _transaction(self._conn):
            cur = self._conn.execute(
                "INSERT INTO moves (robot_id, utc, planner, params, weights, paths, "
                "motor_steps, criteria, fitness) VALUES (?,?,?,?,?,?,?,?,?)",
                (r.id, _utc(), "sync", params_json, "[]", json.dumps([[p] for p in pose]),
                 json.dumps(zeros), "{}", 0.0))
            self._conn.execute("UPDATE robots SET pose = ? WHERE id = ?",
                               (json.dumps(pose), r.id))
            grid = pose_positions(envs, pose)  # how the motors got here is unknown
            self._set_positions(name, positions, grid,
                                [m for m in range(len(grid)) if positions[m] != grid[m]])
            return int(cur.lastrowid or 0)

    def reset(self, name: str) -> None:
        """Forget a robot's wear history and log; pose back to straight up."""
        r = self.robot(name)
        from crplan.geometry.environments import build_environment  # noqa: PLC0415
        from crplan.geometry.section import SectionParameters  # noqa: PLC0415

        up = build_environment(r.environment, SectionParameters(
            r.radius, r.motor_range, r.steps_per_move)).straight_up
        with _transaction(self._conn):
            self._conn.execute("UPDATE motors SET steps = 0 WHERE robot_id = ?", (r.id,))
            self._conn.execute("DELETE FROM segments WHERE robot_id = ?", (r.id,))
            self._conn.execute("DELETE FROM moves WHERE robot_id = ?", (r.id,))
            self._conn.execute("UPDATE robots SET pose = ? WHERE id = ?",
                               (json.dumps([up] * r.sections), r.id))
            if _has_table(self._conn, "hw_positions"):  # straight up: every motor at 0
                self._conn.execute("DELETE FROM hw_positions WHERE robot = ?", (name,))

    def export(self) -> dict[str, Any]:
        """Everything in the store as plain data."""
        out: dict[str, Any] = {"schema_version": SCHEMA_VERSION, "robots": []}
        for r in self.robots():
            segs = self._conn.execute(
                "SELECT section, u, v, traversals FROM segments WHERE robot_id = ? "
                "ORDER BY section, u, v", (r.id,)).fetchall()
            out["robots"].append({
                "name": r.name, "environment": r.environment, "sections": r.sections,
                "radius": r.radius, "motor_range": r.motor_range,
                "steps_per_move": r.steps_per_move, "composition": r.composition,
                "pose": list(r.pose), "motor_steps": self.motor_steps(r.name).tolist(),
                "segments": [{"section": s + 1, "u": u, "v": v, "traversals": t}
                             for s, u, v, t in segs],
                "moves": self.moves(r.name),
            })
        return out


def _refuse_special(path: Path) -> None:
    """A device, a FIFO or a socket is never opened as a store: SQLite would write a
    ``-journal`` beside it, or block on it (``crplan.app.validate.path_kind`` names
    these for the CLI's other paths; the store, a lower layer, checks for itself)."""
    try:
        mode = os.stat(path).st_mode
    except (FileNotFoundError, NotADirectoryError):
        return
    except (OSError, ValueError) as exc:
        raise WearStoreError(f"wear store {str(path)[:200]!r} cannot be examined: "
                             f"{getattr(exc, 'strerror', None) or exc}") from None
    if not (stat.S_ISREG(mode) or stat.S_ISDIR(mode)):
        raise WearStoreError(f"wear store {str(path)!r} is not a regular file (a device, "
                             f"a FIFO or a socket): expected a file")


def _connect_readonly(path: Path) -> sqlite3.Connection:
    """A connection that never writes and leaves nothing behind.

    A rollback-journal file is opened ``mode=ro``. A WAL file read ``mode=ro`` keeps its
    ``-wal`` and ``-shm`` side files after closing, so a WAL file that may be written is
    opened ``mode=rw`` with ``query_only`` (SQLite then removes its side files on close
    and the database file is not touched), and one that may not (0444), with no ``-wal``
    beside it, ``immutable=1``.
    """
    try:
        with path.open("rb") as f:
            header = f.read(100)
    except OSError as exc:
        raise WearStoreError(f"wear store {str(path)!r} cannot be read: {exc}") from None
    wal = len(header) == 100 and header[:16] == b"SQLite format 3\x00" and header[18] == 2
    mode = "rw" if wal and os.access(path, os.W_OK) else "ro"
    if wal and mode == "ro" and not Path(str(path) + "-wal").exists():
        # a WAL file we may not write (0444) read mode=ro would leave -wal and -shm in
        # its (writable) folder; with no -wal beside it every page is in the file itself,
        # and immutable=1 reads it without either side file
        mode = "ro&immutable=1"
    uri = "file:" + _uri_path(path) + f"?mode={mode}"
    try:
        conn = sqlite3.connect(uri, uri=True, timeout=BUSY_TIMEOUT_S, isolation_level=None,
                               check_same_thread=False)
        conn.execute("PRAGMA query_only = ON")
    except sqlite3.Error as exc:
        raise WearStoreError(f"{str(path)!r} is not a crplan wear store: {exc}") from None
    return conn


def _uri_path(path: Path) -> str:
    from urllib.parse import quote

    return quote(str(path.resolve()))


@contextmanager
def _quiet() -> Iterator[None]:
    try:
        yield
    except sqlite3.Error:
        pass


def _connect(path: Path) -> sqlite3.Connection:
    # check_same_thread=False: a web server's worker threads share a store; callers
    # serialise access (one connection is not used by two threads at once)
    conn = sqlite3.connect(str(path), timeout=BUSY_TIMEOUT_S, isolation_level=None,
                           check_same_thread=False)
    conn.execute(f"PRAGMA busy_timeout = {int(BUSY_TIMEOUT_S * 1000)}")
    mode = conn.execute("PRAGMA journal_mode = WAL").fetchone()
    if mode and str(mode[0]).lower() != "wal":  # pragma: no cover - network filesystems
        conn.execute("PRAGMA journal_mode = DELETE")
    conn.execute("PRAGMA synchronous = FULL")
    conn.execute("PRAGMA foreign_keys = ON")
    return conn


def _create_schema(conn: sqlite3.Connection) -> None:
    """Tables and the meta rows of an empty store (inside the caller's transaction)."""
    for stmt in _SCHEMA.strip().split(";"):
        if stmt.strip():
            conn.execute(stmt)
    conn.execute("INSERT INTO meta VALUES ('application', ?)", (APPLICATION,))
    conn.execute("INSERT INTO meta VALUES ('schema_version', ?)", (str(SCHEMA_VERSION),))


def _has_table(conn: sqlite3.Connection, name: str) -> bool:
    return conn.execute("SELECT 1 FROM sqlite_master WHERE type='table' AND name=?",
                        (name,)).fetchone() is not None


@contextmanager
def _transaction(conn: sqlite3.Connection) -> Iterator[None]:
    """``BEGIN IMMEDIATE`` takes the write lock up front: read-modify-write never races."""
    for attempt in range(50):
        try:
            conn.execute("BEGIN IMMEDIATE")
            break
        except sqlite3.OperationalError as exc:  # pragma: no cover - heavy contention
            if "locked" not in str(exc) or attempt == 49:  # e.g. a read-only file
                raise WearStoreError(f"wear store is locked: {exc}") from None
            time.sleep(0.05)
    try:
        yield
    except sqlite3.Error as exc:
        with _quiet():
            conn.execute("ROLLBACK")
        raise WearStoreError(f"wear store not changed: {exc}") from None
    except BaseException:
        conn.execute("ROLLBACK")
        raise
    else:
        try:
            conn.execute("COMMIT")
        except sqlite3.Error as exc:
            with _quiet():
                conn.execute("ROLLBACK")
            raise WearStoreError(f"wear store not changed: {exc}") from None


def _utc() -> str:
    return datetime.now(UTC).isoformat(timespec="milliseconds")
