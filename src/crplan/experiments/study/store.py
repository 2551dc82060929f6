"""A study's folder: ``study.json`` (the spec and its cells) and ``cells/<id>.parquet``.

Each finished cell is one Parquet file of one row, written to a hidden temporary name
and renamed into place, so a file is either whole or absent whatever moment the writer
is killed at; a cell is done when its file exists, and a rerun skips it. The files share
one schema (:func:`row_schema`), so ``pyarrow.parquet.read_table(DIR / "cells")`` reads
the whole study as one table (pyarrow skips names that start with a dot).
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from crplan.errors import ParameterError
from crplan.experiments.study.spec import ADDED_KEYS, Cell, StudySpec

#: Columns that record how a cell ran rather than what it found: left out when two runs'
#: results are compared.
TIMING_COLUMNS = ("seconds_per_task", "first_plan_seconds", "plan_seconds_mean",
                  "plan_seconds_median", "cell_seconds", "worker", "finished_at")
#: A row's columns that record what it ran with -> their key in
#: :func:`crplan.provenance.provenance` (crplan's version has its own column,
#: ``crplan_version``).
PROVENANCE_COLUMNS = {"crplan_source": "crplan_source", "git_commit": "git_commit",
                      "git_dirty": "git_dirty", "python_version": "python",
                      "numpy_version": "numpy", "scipy_version": "scipy",
                      "numba_version": "numba", "llvmlite_version": "llvmlite",
                      "dask_version": "dask"}


def row_schema(kind: str) -> Any:
    """The Arrow schema of a cell's row of a study of ``kind``: its parameters, the
    package version, what it ran with (:data:`PROVENANCE_COLUMNS`), its metrics and how
    it ran."""
    import pyarrow as pa

    ints, floats = pa.list_(pa.list_(pa.int64())), pa.float64()
    ran_with = [(c, pa.bool_() if c == "git_dirty" else pa.string())
                for c in PROVENANCE_COLUMNS]
    head = [("cell_id", pa.string()), ("study", pa.string()), ("kind", pa.string()),
            ("env", pa.string()), ("sections", pa.int64()), ("planner", pa.string()),
            ("combination", pa.int64()), ("weights", pa.list_(floats)),
            ("seed", pa.int64())]
    tail = [("cell_seconds", floats), ("worker", pa.string()), ("finished_at", pa.string())]
    if kind == "plan":
        return pa.schema(head + [
            ("steps_per_move", pa.int64()), ("queries", pa.int64()),
            ("planner_params", pa.string()), ("crplan_version", pa.string()),
            *ran_with,
            ("n_points", pa.int64()), ("n_edges", pa.int64()),
            ("multi_path_share", floats), ("fitness_mean", floats),
            ("reached_share", floats), ("evaluations_mean", floats),
            ("expansions_mean", floats),
            ("first_plan_seconds", floats), ("plan_seconds_mean", floats),
            ("plan_seconds_median", floats)] + tail)
    return pa.schema(head + [
        ("tasks", pa.int64()), ("segment_limit", pa.int64()), ("motor_limit", pa.int64()),
        ("stop_at_maintenance", pa.bool_()), ("profile", pa.string()),
        ("steps_per_move", pa.int64()),
        ("planner_params", pa.string()), ("crplan_version", pa.string()),
        *ran_with,
        ("tasks_run", pa.int64()),
        ("tasks_to_maintenance", pa.int64()), ("max_segment_wear", pa.int64()),
        ("mean_segment_wear", floats), ("segment_wear_gini", floats),
        ("motor_balance", floats), ("distinct_path_ratio", floats),
        ("mean_extra_distance", floats), ("fitness_mean", floats),
        ("distance_mean", floats), ("motor_mean", floats), ("mechanical_mean", floats),
        ("accuracy_mean", floats), ("motor_steps", ints), ("traversals", ints),
        ("seconds_per_task", floats)] + tail)


@dataclass
class StudyFolder:
    """The folder of one study: its cells as declared, and the files of those done."""

    path: Path
    cells: list[dict[str, Any]]
    grown: bool = False  # the manifest on disk lists fewer cells than these
    kind: str = "lifetime"
    spec: dict[str, Any] | None = None  # the manifest's spec (study.json's "spec")

    @property
    def cells_dir(self) -> Path:
        return self.path / "cells"

    @classmethod
    def create_or_resume(cls, path: str | Path, spec: StudySpec) -> StudyFolder:
        """The folder for ``spec``: made if new, resumed if it holds the same cells, else
        a :class:`ParameterError` (another study's results are never mixed in)."""
        folder = cls.for_spec(path, spec)
        folder.materialise(spec)
        return folder

    @classmethod
    def for_spec(cls, path: str | Path, spec: StudySpec) -> StudyFolder:
        """The folder for ``spec``, checked: new, or holding a subset of its cells (the
        study grown: the manifest is replaced by ``spec``'s, the done cells kept), else a
        :class:`ParameterError`."""
        p = Path(path)
        cells = [{"cell_id": c.cell_id, "params": c.params} for c in spec.cells()]
        if (p / "study.json").exists():
            old = {c["cell_id"] for c in cls.open(p).cells}
            missing = old - {c["cell_id"] for c in cells}
            if missing:
                raise ParameterError(
                    f"--out {str(p)!r} holds another study ({len(missing)} of its "
                    f"{len(old)} cells are not in this spec); give a new folder, or a spec "
                    f"with all of its cells (a grown one: more seeds, more values)")
            return cls(p, cells, grown=len(old) < len(cells), kind=spec.kind,
                       spec=spec.to_json())
        if p.exists() and not p.is_dir():
            raise ParameterError(f"--out {str(p)!r}: a file, not a folder")
        return cls(p, cells, kind=spec.kind, spec=spec.to_json())

    def materialise(self, spec: StudySpec) -> None:
        """Write ``study.json`` if absent or grown, make ``cells/``, remove temporary
        files left by a killed writer."""
        manifest = self.path / "study.json"
        if self.grown or not manifest.exists():
            self.path.mkdir(parents=True, exist_ok=True)
            write_atomic(manifest, json.dumps(
                {"spec": spec.to_json(), "cells": self.cells}, indent=1).encode())
        self.cells_dir.mkdir(exist_ok=True)
        for stale in self.cells_dir.glob(".*.tmp"):
            stale.unlink(missing_ok=True)

    @classmethod
    def open(cls, path: str | Path) -> StudyFolder:
        """The folder of a study run before, its ``study.json`` checked: a damaged or
        foreign manifest is a :class:`ParameterError` naming what is wrong."""
        from crplan.app.validate import check_input_file

        p = Path(path)
        where = f"study folder {str(p)!r}"
        manifest = p / "study.json"
        if not manifest.exists() and not manifest.is_symlink():
            raise ParameterError(f"{where}: no study.json; expected the --out folder of "
                                 f"'crplan study run'")
        check_input_file(manifest, f"{where}: study.json", MAX_MANIFEST_BYTES)
        try:
            data = json.loads(manifest.read_bytes().decode("utf-8"))
        except UnicodeDecodeError:
            raise ParameterError(f"{where}: study.json is not UTF-8 text") from None
        except (json.JSONDecodeError, RecursionError) as exc:
            raise ParameterError(f"{where}: study.json is not JSON "
                                 f"({getattr(exc, 'msg', type(exc).__name__)})") from None
        spec, cells = _checked_manifest(data, where)
        return cls(p, cells, kind=spec["kind"], spec=spec)

    def cell_file(self, cell_id: str) -> Path:
        return self.cells_dir / f"{cell_id}.parquet"

    def done_ids(self) -> set[str]:
        """Ids of the declared cells whose file holds that cell's row (its ``cell_id``
        and ``kind`` columns read, not the rest: cheap at any size). A file that is not
        one (junk, another program's Parquet, a folder named ``x.parquet``) is not done,
        and is replaced when the cell runs."""
        declared = {c["cell_id"] for c in self.cells}
        done = set()
        for f in self._files():
            if f.stem in declared:
                rows = _cell_rows(f, self.kind, ["cell_id", "kind"])
                if rows is not None and [r["cell_id"] for r in rows] == [f.stem]:
                    done.add(f.stem)
        return done

    def check_cell_paths(self) -> None:
        """Refuse, before any cell runs, a declared cell whose file's name is taken by a
        folder, a device or a FIFO (a cell's result could not be written there)."""
        from crplan.app.validate import path_kind

        for c in self.cells:
            kind = path_kind(self.cell_file(c["cell_id"]))
            if kind not in (None, "file"):
                raise ParameterError(f"{str(self.cell_file(c['cell_id']))!r} is a {kind}: "
                                     f"expected a cell's file or nothing; remove it")

    def _files(self) -> list[Path]:
        if not self.cells_dir.is_dir():
            return []
        return sorted(self.cells_dir.glob("*.parquet"))

    def write(self, row: dict[str, Any]) -> Path:
        """Write one cell's row as its file, atomically."""
        import pyarrow as pa
        import pyarrow.parquet as pq

        schema = row_schema(row["kind"])
        table = pa.Table.from_pylist([{k: row.get(k) for k in schema.names}], schema=schema)
        final = self.cell_file(row["cell_id"])
        tmp = self.cells_dir / f".{row['cell_id']}.{os.getpid()}.tmp"
        pq.write_table(table, tmp)
        os.replace(tmp, final)
        return final

    def rows(self) -> list[dict[str, Any]]:
        """Every row of a declared cell in the cell files, in the study's cell order (then
        file order); files that are not cell files of this study, and rows of cells it
        does not declare, are left out (never mixed into a report)."""
        order = {c["cell_id"]: i for i, c in enumerate(self.cells)}
        rows = [r for f in self._files() for r in _cell_rows(f, self.kind) or []
                if r["cell_id"] in order]
        for r in rows:  # a cell written before its kind gained a key ran at the default
            for key, default in ADDED_KEYS.get(r.get("kind", ""), {}).items():
                r.setdefault(key, default)
        return sorted(rows, key=lambda r: order[r["cell_id"]])

    def status(self) -> dict[str, int]:
        """``cells_total`` (declared), ``cells_done`` (declared cells with a row) and
        ``duplicates`` (rows beyond the first of a declared cell), read from the files'
        rows (files that are not cell files of this study are not counted)."""
        declared = {c["cell_id"] for c in self.cells}
        ids = [r["cell_id"] for f in self._files()
               for r in _cell_rows(f, self.kind, ["cell_id", "kind"]) or []
               if r["cell_id"] in declared]
        return {"cells_total": len(self.cells),
                "cells_done": len(set(ids)),
                "duplicates": len(ids) - len(set(ids))}


#: The largest ``study.json`` read (a million cells' ids and parameters).
MAX_MANIFEST_BYTES = 2**31


def _checked_manifest(data: Any, where: str) -> tuple[dict[str, Any], list[dict[str, Any]]]:
    """``study.json``'s spec and cells, each checked for the shape
    :meth:`StudyFolder.materialise` writes, else a :class:`ParameterError`."""
    from crplan.experiments.study.spec import KINDS

    expected = ('expected {"spec": {"kind", "name", "grid", "fixed"}, "cells": [{"cell_id", '
                '"params"}, ...]} as \'crplan study run\' writes it')
    if not isinstance(data, dict) or not isinstance(data.get("spec"), dict):
        raise ParameterError(f"{where}: study.json holds no study spec; {expected}")
    spec, cells = data["spec"], data.get("cells")
    if spec.get("kind") not in KINDS:
        raise ParameterError(f"{where}: study.json's kind {spec.get('kind')!r}: expected one "
                             f"of {', '.join(KINDS)}")
    if not isinstance(spec.get("name"), str) or not isinstance(spec.get("grid"), dict):
        raise ParameterError(f"{where}: study.json's spec lacks its name or grid; {expected}")
    if not isinstance(cells, list) or not all(
            isinstance(c, dict) and isinstance(c.get("cell_id"), str)
            and isinstance(c.get("params"), dict) for c in cells):
        raise ParameterError(f"{where}: study.json's cells are damaged; {expected}")
    return spec, cells


def _cell_rows(path: Path, kind: str, columns: list[str] | None = None
               ) -> list[dict[str, Any]] | None:
    """The rows of a cell file of a study of ``kind`` (``columns`` only, when given), or
    ``None`` when ``path`` is not one: not a regular file, not Parquet, without a text
    ``cell_id`` on every row, or of another kind."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    if not path.is_file():
        return None
    try:
        rows = pq.read_table(path, columns=columns).to_pylist()
    except (pa.ArrowException, OSError, ValueError, TypeError, KeyError):
        return None
    if not all(isinstance(r.get("cell_id"), str) and r.get("kind") == kind for r in rows):
        return None
    return rows


def write_atomic(path: Path, data: bytes) -> None:
    """Write ``data`` to a hidden temporary name beside ``path`` and rename it into
    place: ``path`` is whole or absent (or its previous version) whenever the writer
    dies."""
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    tmp.write_bytes(data)
    os.replace(tmp, path)


def comparable(row: dict[str, Any]) -> dict[str, Any]:
    """A row without its :data:`TIMING_COLUMNS` and :data:`PROVENANCE_COLUMNS`: what must
    be equal between two runs (what a run ran with is recorded, not compared: a run after
    an edit of a docstring has another source digest and the same results)."""
    return {k: v for k, v in row.items()
            if k not in TIMING_COLUMNS and k not in PROVENANCE_COLUMNS}


__all__ = ["Cell", "PROVENANCE_COLUMNS", "StudyFolder", "TIMING_COLUMNS", "comparable",
           "row_schema", "write_atomic"]
