"""A study's TOML grammar: tables ``[study]``, ``[grid]``, ``[fixed]`` and ``[quick]``.

::

    [study]
    kind = "lifetime"            # or "plan"
    name = "ga-vs-astar"         # optional; also "description"
    [grid]                       # every combination of these is a cell
    env = [2]
    sections = [2]
    planner = ["astar", "ga"]
    combination = [1, 3]         # Table 3 combinations 1..15 (or "weights": 4 numbers)
    seed = [0, 1]
    ga.population = [20, 50]     # a planner's parameter: applies to that planner's cells
    [fixed]
    tasks = 300
    segment_limit = 150
    stop_at_maintenance = true   # a lifetime ends when maintenance is due
    profile = "paper"            # criteria profile: "default" or "paper"
    steps_per_move = 35          # the environment's resolution
    [quick]                      # what --quick replaces (a list: grid, a value: fixed)
    tasks = 40

Every value is checked before anything runs; an unknown key or an impossible value is a
:class:`~crplan.errors.ParameterError` naming the file, the table, the key and what is
accepted. A cell's seed is its ``seed`` parameter: the goal sequence is drawn from
``[seed, 7]`` and the planner's draws from ``[seed, 11]`` (``lifetime.simulate``), so a
cell's result depends on the cell alone, never on the order cells run in, and cells that
differ only in planner or weights share their goals (comparisons are paired).
"""

from __future__ import annotations

import functools
import hashlib
import itertools
import json
import tomllib
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from crplan.errors import CrplanError, ParameterError

#: Study kinds this module expands: ``lifetime`` (one lifetime simulation a cell) and
#: ``plan`` (a cell plans ``queries`` random start-goal pairs on a fresh robot).
KINDS = ("lifetime", "plan")

#: Keys of ``[study]``.
STUDY_KEYS = ("kind", "name", "description")

#: A lifetime cell's parameters and their defaults (``None``: no default / no limit).
LIFETIME_DEFAULTS: dict[str, Any] = {
    "env": 2, "sections": 2, "planner": None, "combination": None, "weights": None,
    "seed": 1, "tasks": 10_000, "segment_limit": 500, "motor_limit": None,
    "stop_at_maintenance": False, "profile": "default", "steps_per_move": 70,
}

#: Keys a kind gained after studies had been run, with their defaults: left out of a
#: cell's id while at the default, so a folder made before them still resumes.
ADDED_KEYS: dict[str, dict[str, Any]] = {
    "lifetime": {"stop_at_maintenance": False, "profile": "default", "steps_per_move": 70},
    "plan": {},
}

#: A planning cell's parameters and their defaults.
PLAN_DEFAULTS: dict[str, Any] = {
    "env": 2, "sections": 1, "steps_per_move": 70, "planner": None, "combination": None,
    "weights": None, "seed": 1, "queries": 20,
}

#: Each kind's parameters.
DEFAULTS: dict[str, dict[str, Any]] = {"lifetime": LIFETIME_DEFAULTS, "plan": PLAN_DEFAULTS}

#: Most sections a cell may ask for (a global environment of S sections has n^S points).
MAX_SECTIONS = 8

#: Most cells a study may have, most tasks a lifetime, most plans a plan cell: beyond
#: them a typo (an extra zero) would run for years.
MAX_CELLS = 1_000_000
MAX_TASKS = 10_000_000
MAX_QUERIES = 1_000_000

#: The largest study file read (bytes): a spec is a few tables of keys.
MAX_SPEC_BYTES = 1_000_000

#: Largest whole number a cell's row can hold (Parquet int64).
MAX_INT64 = 2**63 - 1


@dataclass(frozen=True)
class Cell:
    """One simulation of a study: its parameters (JSON values) and its id, a hash of them.

    ``params`` holds every key of its kind's :data:`DEFAULTS` plus ``planner_params`` (a
    dict); ``weights`` is resolved from ``combination`` when that is given.
    """

    cell_id: str
    params: dict[str, Any]


@dataclass(frozen=True)
class StudySpec:
    """A checked study: its kind, name, the grid and fixed values, and where it came from."""

    kind: str
    name: str
    grid: dict[str, list[Any]]
    fixed: dict[str, Any]
    source: str = "<spec>"

    def cells(self) -> list[Cell]:
        """Every combination of the grid's values, with the fixed ones, as cells in a
        stable order (the grid's keys as written, the last fastest); a planner's
        parameters only on that planner's cells, so no cell appears twice."""
        keys = list(self.grid)
        seen: dict[str, Cell] = {}
        for values in itertools.product(*(self.grid[k] for k in keys)):
            raw = {**self.fixed, **dict(zip(keys, values))}
            cell = _make_cell(raw, DEFAULTS[self.kind], ADDED_KEYS[self.kind])
            seen.setdefault(cell.cell_id, cell)
        return list(seen.values())

    def to_json(self) -> dict[str, Any]:
        return {"kind": self.kind, "name": self.name, "grid": self.grid, "fixed": self.fixed}


def load_spec(path: str | Path, quick: bool = False) -> StudySpec:
    """Read and check a study file; ``quick`` applies its ``[quick]`` table.

    A missing file or bad TOML is a :class:`ParameterError` too (one line, exit 2).
    """
    from crplan.app.validate import check_input_file

    p = check_input_file(path, "study spec", MAX_SPEC_BYTES)
    try:
        text = p.read_bytes().decode("utf-8")
    except OSError as exc:
        raise ParameterError(f"study spec {str(p)!r}: cannot read it ({exc.strerror})") from None
    except UnicodeDecodeError as exc:
        raise ParameterError(f"study spec {str(p)!r}: not UTF-8 text (byte {exc.start}); "
                             f"expected a TOML file") from None
    return parse_spec(text, source=p.name, quick=quick)


def parse_spec(text: str, source: str = "<spec>", quick: bool = False) -> StudySpec:
    """Check a study's TOML text and return it as a :class:`StudySpec`.

    Examples
    --------
    >>> s = parse_spec('[study]\\nkind = "lifetime"\\n[grid]\\nplanner = ["astar", "ga"]\\n'
    ...                'seed = [0, 1]\\n[fixed]\\ncombination = 3\\ntasks = 20')
    >>> len(s.cells()), s.cells()[0].params["planner"], s.cells()[0].params["seed"]
    (4, 'astar', 0)
    >>> parse_spec('[study]\\nkind = "lifetime"\\n[grid]\\nplanet = ["ga"]')
    Traceback (most recent call last):
    ...
    crplan.errors.ParameterError: <spec>: [grid] planet: unknown key; expected one of env, \
sections, planner, combination, weights, seed, tasks, segment_limit, motor_limit, \
stop_at_maintenance, profile, steps_per_move or a planner's table (e.g. ga.population)
    """
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ParameterError(f"{source}: not valid TOML ({exc})") from None
    for table in doc:
        if table not in ("study", "grid", "fixed", "quick"):
            raise ParameterError(f"{source}: [{table}]: unknown table; expected [study], "
                                 f"[grid], [fixed] or [quick]")
    study = _table(doc, "study", source)
    for key in study:
        if key not in STUDY_KEYS:
            raise ParameterError(f"{source}: [study] {key}: unknown key; expected one of "
                                 f"{', '.join(STUDY_KEYS)}")
    for key in ("name", "description"):
        if key in study and not (isinstance(study[key], str) and study[key].strip()
                                 and len(study[key]) <= 10_000):
            raise ParameterError(f"{source}: [study] {key} = {_toml(study[key])}: expected "
                                 f"a non-empty text in quotes")
    kind = study.get("kind")
    if not isinstance(kind, str) or kind not in KINDS:
        raise ParameterError(f"{source}: [study] kind = {kind!r}: expected one of "
                             f"{', '.join(repr(k) for k in KINDS)}")
    keys = DEFAULTS[kind]
    grid = _flatten(_table(doc, "grid", source), "grid", source, keys)
    fixed = _flatten(_table(doc, "fixed", source), "fixed", source, keys)
    overrides = _flatten(_table(doc, "quick", source), "quick", source, keys)
    spec = _checked(kind, str(study.get("name", Path(source).stem)), grid, fixed, source)
    if overrides:
        quick_spec = _with_overrides(spec, overrides)
        if quick:
            return quick_spec
    elif quick:
        raise ParameterError(f"{source}: --quick, but the spec has no [quick] table")
    return spec


def _table(doc: dict[str, Any], name: str, source: str) -> dict[str, Any]:
    table = doc.get(name, {})
    if not isinstance(table, dict):
        raise ParameterError(f"{source}: {name} = {table!r}: expected a table [{name}]")
    return table


def _flatten(table: dict[str, Any], name: str, source: str, keys: dict[str, Any]
             ) -> dict[str, Any]:
    """Top-level keys as they are, a planner's table as ``planner.param`` keys."""
    from crplan.app.catalog import registered_planners

    out: dict[str, Any] = {}
    for key, value in table.items():
        if key in keys:
            out[key] = value
        elif isinstance(value, dict) and key in registered_planners():
            for param, v in value.items():
                out[f"{key}.{param}"] = v
        else:
            raise ParameterError(
                f"{source}: [{name}] {key}: unknown key; expected one of "
                f"{', '.join(keys)} or a planner's table (e.g. ga.population)")
    return out


def _checked(kind: str, name: str, grid: dict[str, Any], fixed: dict[str, Any],
             source: str) -> StudySpec:
    """Each grid value a non-empty list of valid values, each fixed one valid, no key in
    both, a planner and weights (or a combination) for every cell."""
    for key, values in grid.items():
        if not isinstance(values, list) or not values:
            raise ParameterError(f"{source}: [grid] {key} = {values!r}: expected a non-empty "
                                 f"list of values (a single value goes in [fixed])")
        if key == "weights" and not all(isinstance(v, list) for v in values):
            raise ParameterError(f"{source}: [grid] weights = {values!r}: expected a list of "
                                 f"weight lists, e.g. [[1, 0, 0, 0], [1, 1, 1, 1]]")
    both = sorted(set(grid) & set(fixed))
    if both:
        raise ParameterError(f"{source}: {both[0]} is in both [grid] and [fixed]; give it "
                             f"once")
    declared = {**{k: v for k, v in fixed.items()}, **{k: v[0] for k, v in grid.items()}}
    if "planner" not in declared:
        raise ParameterError(f"{source}: no planner; give planner in [grid] or [fixed]")
    if ("combination" in declared) == ("weights" in declared):
        raise ParameterError(f"{source}: give either combination (Table 3, 1..15) or weights "
                             f"(4 numbers), in [grid] or [fixed], not both and not neither")
    size = 1
    for values in grid.values():
        size *= len(values)
    if size > MAX_CELLS:
        raise ParameterError(f"{source}: the grid has {size:,} combinations: expected at "
                             f"most {MAX_CELLS:,} (split the study)")
    planners = grid.get("planner", [fixed.get("planner")])
    for key, values in list(grid.items()) + [(k, [v]) for k, v in fixed.items()]:
        table = "grid" if key in grid else "fixed"
        for value in values:
            _check_value(key, value, planners, f"{source}: [{table}] {key} = {_toml(value)}")
    spec = StudySpec(kind, name, {k: list(v) for k, v in grid.items()}, dict(fixed), source)
    try:
        spec.cells()  # each cell's planner parameters together (the GA's evaluation cap)
    except ParameterError as exc:
        raise ParameterError(f"{source}: {exc}") from None
    return spec


def _check_value(key: str, value: Any, planners: list[Any], where: str) -> None:
    """A :class:`ParameterError` starting with ``where`` if ``value`` is not valid."""
    try:
        if "." in key:
            planner, param = key.split(".", 1)
            if planner not in planners:
                raise ParameterError(f"planner {planner!r} is not among the study's planners "
                                     f"({', '.join(map(str, planners))})")
            from crplan.app.validate import check_planner_params
            from crplan.planners import make_planner

            make_planner(planner, **check_planner_params(planner, {param: value}))
        else:
            CHECKS[key](value)
    except CrplanError as exc:
        raise ParameterError(f"{where}: {exc}") from None
    except (TypeError, ValueError) as exc:
        raise ParameterError(f"{where}: {exc}") from None


def _toml(value: Any) -> str:
    """A value as TOML writes it (``true``, ``"ga"``), for messages."""
    try:
        return json.dumps(value)
    except (TypeError, ValueError):
        return repr(value)


def _whole(name: str, low: int, high: int | None = None) -> Callable[[Any], None]:
    def check(value: Any) -> None:
        if isinstance(value, bool) or not isinstance(value, int) or value < low or (
                high is not None and value > high):
            span = f"{low}..{high}" if high is not None else f">= {low}"
            raise ParameterError(f"expected a whole number {span} for {name}")
    return check


def _check_env(value: Any) -> None:
    from crplan.geometry.environments import parse_kind

    if isinstance(value, bool) or not isinstance(value, (int, str)):
        raise ParameterError("expected a workspace kind such as 1 or 2")
    parse_kind(value)


def _check_planner(value: Any) -> None:
    from crplan.app.catalog import check_planner

    if not isinstance(value, str):
        raise ParameterError("expected a planner's name in quotes")
    check_planner(value)


def _check_combination(value: Any) -> None:
    from crplan.decision.ahp import table3_presets

    _whole("combination", 1, len(table3_presets()))(value)


def _check_weights(value: Any) -> None:
    from crplan.app.weights import check_weights

    if not isinstance(value, list):
        raise ParameterError("expected a list of 4 numbers, e.g. [1, 0, 0, 0]")
    check_weights(value)


def _check_steps_per_move(value: Any) -> None:
    from crplan.geometry.section import SectionParameters

    _whole("steps_per_move", 1)(value)
    SectionParameters(steps_per_move=value)  # the motor range must split into moves


def _check_flag(name: str) -> Callable[[Any], None]:
    def check(value: Any) -> None:
        if not isinstance(value, bool):
            raise ParameterError(f"expected true or false for {name}")
    return check


def _check_profile(value: Any) -> None:
    from crplan.decision.profiles import PROFILES

    if not isinstance(value, str) or value not in PROFILES:
        raise ParameterError(f"expected a criteria profile, one of "
                             f"{', '.join(repr(p) for p in PROFILES)}")


CHECKS: dict[str, Callable[[Any], None]] = {
    "env": _check_env,
    "sections": _whole("sections", 1, MAX_SECTIONS),
    "planner": _check_planner,
    "combination": _check_combination,
    "weights": _check_weights,
    "seed": _whole("seed", 0, MAX_INT64),
    "tasks": _whole("tasks", 1, MAX_TASKS),
    "segment_limit": _whole("segment_limit", 1, MAX_INT64),
    "motor_limit": _whole("motor_limit", 1, MAX_INT64),
    "queries": _whole("queries", 1, MAX_QUERIES),
    "steps_per_move": _check_steps_per_move,
    "stop_at_maintenance": _check_flag("stop_at_maintenance"),
    "profile": _check_profile,
}



def _with_overrides(spec: StudySpec, overrides: dict[str, Any]) -> StudySpec:
    """``spec`` with ``[quick]``'s keys in place of its own: a list into the grid, a value
    into the fixed table (a weights list of lists into the grid), checked again."""
    grid, fixed = dict(spec.grid), dict(spec.fixed)
    for key, value in overrides.items():
        to_grid = isinstance(value, list) and (key != "weights" or
                                               all(isinstance(v, list) for v in value))
        if to_grid and key in grid:
            grid[key] = value  # in its place: the grid's order is the cells' order
            continue
        grid.pop(key, None)
        fixed.pop(key, None)
        (grid if to_grid else fixed)[key] = value
    return _checked(spec.kind, spec.name, grid, fixed, f"{spec.source} [quick]")


def _make_cell(raw: dict[str, Any], defaults: dict[str, Any],
               added: dict[str, Any] | None = None) -> Cell:
    """A cell from one combination: defaults filled, the planner's own parameters kept
    (others dropped), weights resolved from the combination, the id hashed from the
    declared values (so it does not change with the order of keys or of cells; keys in
    ``added`` only where they differ from their default)."""
    params = {k: raw.get(k, d) for k, d in defaults.items()}
    params["env"] = _kind(params["env"])
    prefix = f"{params['planner']}."
    planner_params = {k[len(prefix):]: v for k, v in sorted(raw.items())
                      if k.startswith(prefix)}
    if planner_params:
        from crplan.app.validate import check_planner_params

        try:
            check_planner_params(params["planner"], planner_params)
        except ParameterError as exc:
            raise ParameterError(f"cell {json.dumps(planner_params)}: {exc}") from None
    params["planner_params"] = planner_params
    added = added or {}
    declared = json.dumps({k: v for k, v in params.items()
                           if (k != "weights" or params["combination"] is None)
                           and not (k in added and v == added[k]
                                    and type(v) is type(added[k]))}, sort_keys=True)
    cell_id = hashlib.sha256(declared.encode()).hexdigest()[:16]
    if params["combination"] is not None:
        params["weights"] = list(_preset_weights(params["combination"]))
    else:
        params["weights"] = [float(w) for w in params["weights"]]
    return Cell(cell_id, params)


@functools.cache
def _preset_weights(combination: int) -> tuple[float, ...]:
    """Table 3's weights of a combination, computed once per process (AHP per call
    would be most of the time of expanding a large grid)."""
    from crplan.decision.ahp import preset_weights

    return tuple(float(w) for w in preset_weights(combination))


def _kind(value: Any) -> Any:
    from crplan.geometry.environments import parse_kind

    return parse_kind(value)
