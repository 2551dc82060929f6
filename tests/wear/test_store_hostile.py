"""The wear store against files that are not (or no longer) its own (issue 14): refused
before anything is written, byte-for-byte unchanged, no side files, nothing created by a
read-only open; non-finite numbers never stored."""

import hashlib
import os
import sqlite3

import pytest

from crplan.errors import CrplanError, ParameterError, WearStoreError
from crplan.wear.store import Move, WearStore


def digest(path):
    return hashlib.sha256(path.read_bytes()).hexdigest()


def files(folder):
    return sorted(p.name for p in folder.iterdir())


def make_store(tmp_path, env2, name="fleet.db"):
    db = tmp_path / name
    with WearStore.create(db) as s:
        s.add_robot("r", env2, sections=2)
    return db


def tamper(db, sql):
    conn = sqlite3.connect(db)
    conn.executescript(sql)
    conn.commit()
    conn.close()


@pytest.mark.parametrize("sql,needle", [
    ("UPDATE meta SET value = 'one' WHERE key = 'schema_version'", "schema version 'one'"),
    ("UPDATE meta SET value = '99' WHERE key = 'schema_version'", "upgrade crplan"),
    ("DROP TABLE moves; DROP TABLE segments", "table(s) segments, moves missing"),
    ("UPDATE meta SET value = 'other' WHERE key = 'application'", "not a crplan wear store"),
    ("DELETE FROM meta", "not a crplan wear store"),
], ids=["version-text", "version-newer", "tables-missing", "application", "meta-empty"])
@pytest.mark.parametrize("how", ["open", "open-readonly", "create"])
def test_damaged_or_newer_store_refused_unchanged(tmp_path, env2, sql, needle, how):
    db = make_store(tmp_path, env2)
    tamper(db, sql)
    before, names = digest(db), files(tmp_path)
    with pytest.raises(WearStoreError, match=needle.replace("(", r"\(").replace(")", r"\)")):
        if how == "create":
            WearStore.create(db)
        else:
            WearStore.open(db, readonly=how == "open-readonly")
    assert digest(db) == before and files(tmp_path) == names


@pytest.mark.parametrize("wal", [False, True], ids=["rollback-journal", "wal"])
def test_foreign_sqlite_file_keeps_its_header(tmp_path, wal):
    db = tmp_path / "theirs.db"
    conn = sqlite3.connect(db)
    if wal:
        conn.execute("PRAGMA journal_mode = WAL")
    conn.execute("CREATE TABLE t (x)")
    conn.commit()
    conn.close()
    before = digest(db)
    for call in (lambda: WearStore.open(db, readonly=True), lambda: WearStore.open(db),
                 lambda: WearStore.create(db)):
        with pytest.raises(WearStoreError, match="not a crplan wear store"):
            call()
    assert digest(db) == before and files(tmp_path) == ["theirs.db"]


def test_read_only_open_changes_and_leaves_nothing(tmp_path, env2):
    db = make_store(tmp_path, env2)
    before = digest(db)
    with WearStore.open(db, readonly=True) as s:
        assert s.robot("r").pose == (30, 30)
        with pytest.raises(WearStoreError):  # a write through a read-only store
            s.execute("r", [env2, env2], Move(paths=[[30, 31], [30]]))
    assert digest(db) == before and files(tmp_path) == ["fleet.db"]


def test_read_only_open_creates_no_file(tmp_path):
    for name in ("missing.db", "sub"):
        with pytest.raises(WearStoreError):
            WearStore.open(tmp_path / name, readonly=True)
    (tmp_path / "empty.db").write_bytes(b"")
    with pytest.raises(WearStoreError, match="no meta table"):
        WearStore.open(tmp_path / "empty.db", readonly=True)
    assert files(tmp_path) == ["empty.db"] and (tmp_path / "empty.db").stat().st_size == 0


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes read-only files")
def test_read_only_file_is_one_line(tmp_path, env2):
    db = make_store(tmp_path, env2)
    db.chmod(0o444)
    with pytest.raises(WearStoreError), WearStore.create(db) as s:
        s.add_robot("q", env2, sections=2)


@pytest.mark.parametrize("move", [
    Move(paths=[[30, 31], [30]], fitness=float("nan")),
    Move(paths=[[30, 31], [30]], fitness=float("inf")),
    Move(paths=[[30, 31], [30]], weights=[1, float("nan"), 1, 1]),
    Move(paths=[[30, 31], [30]], criteria={"distance": float("-inf")}),
    Move(paths=[[30, 31], [30]], params={"x": float("nan")}),
    Move(paths=[[30, 31], [30]], planner=""),
    Move(paths=[[30, 31], []]),
    Move(paths=[[30, 31.5], [30]]),
    Move(paths="30,31"),
], ids=["fitness-nan", "fitness-inf", "weight-nan", "criterion-inf", "param-nan",
        "planner-empty", "path-empty", "index-float", "paths-text"])
def test_non_finite_and_malformed_moves_never_stored(tmp_path, env2, move):
    db = make_store(tmp_path, env2)
    with WearStore.open(db) as s:
        before = s.export()
        with pytest.raises(ParameterError, match="nothing recorded"):
            s.execute("r", [env2, env2], move)
        assert s.export() == before


@pytest.mark.parametrize("name", ["", " r", "r ", "a\x00b", "a\nb", "x" * 129, 7, None])
def test_store_refuses_names_no_robot_may_have(tmp_path, env2, name):
    with WearStore.create(tmp_path / "f.db") as s, pytest.raises(CrplanError):
        s.add_robot(name, env2, sections=2)


@pytest.mark.parametrize("limit", [-1, 2**63, True, 1.5])
def test_top_segments_limit_within_sqlite(tmp_path, env2, limit):
    db = make_store(tmp_path, env2)
    with WearStore.open(db, readonly=True) as s, pytest.raises(ParameterError):
        s.top_segments("r", limit)
