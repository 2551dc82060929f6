"""Issue 29's generated hostile cases (hypothesis): the scene schema (the Python API, the
CLI's ``view --scene`` and ``POST /api/scene``), the study spec (TOML text and raw bytes,
through ``parse_spec`` and ``crplan study run`` refused before any work), the study
folder (``study.json`` and ``cells/`` damaged, then ``status`` and ``report``), and the
server's request models (JSON ``true``, floats where whole numbers go). Counted by area
with ``count`` like the first round's; every CLI case is held to
:meth:`tests.hostile.harness.Workspace.check`'s promises, every HTTP case to no 500 and
nothing recorded from a refusal."""

from __future__ import annotations

import json
import math
import shutil
import tempfile
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from crplan.errors import CrplanError
from tests.hostile.harness import Workspace, count, outcome, snapshot, time_limit

SETTINGS = settings(max_examples=60, deadline=None, derandomize=True, database=None,
                    suppress_health_check=list(HealthCheck))
FEW = settings(SETTINGS, max_examples=25)

SCALAR = st.one_of(st.none(), st.booleans(), st.integers(-(2**70), 2**70),
                   st.floats(allow_nan=True, allow_infinity=True), st.text(max_size=8))
ANY = st.recursive(SCALAR, lambda inner: st.one_of(
    st.lists(inner, max_size=4), st.dictionaries(st.text(max_size=6), inner, max_size=3)),
    max_leaves=8)
NUMBER = st.one_of(st.floats(-1e7, 1e7), st.integers(-10, 400), st.just(1e-300),
                   st.just(float("nan")), st.just(float("inf")), st.just(10**400 // 10**300))
VECTOR = st.one_of(st.lists(NUMBER, min_size=3, max_size=3), ANY)
OBSTACLE = st.one_of(
    st.fixed_dictionaries({"type": st.just("sphere"), "center": VECTOR,
                           "radius": st.one_of(NUMBER, ANY)}),
    st.fixed_dictionaries({"type": st.just("box"), "min": VECTOR, "max": VECTOR}),
    st.fixed_dictionaries({"type": st.just("cylinder"), "base": VECTOR, "axis": VECTOR,
                           "radius": NUMBER, "height": NUMBER}),
    st.fixed_dictionaries({"type": st.one_of(ANY, st.sampled_from(
        ["sphere", "box", "cylinder", "cone", "", "Sphere"]))},
        optional={"center": VECTOR, "radius": NUMBER, "min": VECTOR, "extra": ANY}),
    ANY)
SCENE = st.one_of(
    st.fixed_dictionaries({"obstacles": st.lists(OBSTACLE, max_size=4)},
                          optional={"body_radius": st.one_of(NUMBER, ANY), "x": ANY}),
    ANY)


def _dumps(value) -> str:
    return json.dumps(value, allow_nan=True, default=str)


# ------------------------------------------------------------------ scene schema
@SETTINGS
@given(data=SCENE)
def test_scene_dictionaries(data):
    from crplan.geometry.scene import Scene

    count("scene")
    with time_limit():
        try:
            scene = Scene.from_dict(data)
        except CrplanError as exc:
            assert "\n" not in str(exc)
            return
    arrays = scene.arrays
    assert all(a.size == 0 or bool(abs(a).max() <= 1e6) for a in arrays)
    assert math.isfinite(scene.body_radius)


@FEW
@given(data=SCENE, raw=st.one_of(st.none(), st.binary(max_size=40)))
def test_scene_files_for_view(data, raw):
    argv = ["view", "--env", "2", "--sections", "1", "--scene", "s.json", "--out", "v.html"]
    with Workspace() as ws:
        (ws.root / "s.json").write_bytes(raw if raw is not None else _dumps(data).encode())
        ws.before = snapshot(ws.root)
        r = ws.cli(argv)
        ws.check(r, argv, may_change=["v.html"])
        outcome("view-scene-file", r.code)


@pytest.fixture(scope="module")
def scene_app():
    from tests.hostile.test_http import App

    root = Path(tempfile.mkdtemp(prefix="crplan-scene-app-"))
    yield App(root)
    shutil.rmtree(root, ignore_errors=True)


def test_scene_requests(scene_app):
    @FEW
    @given(scene=SCENE, goal=st.one_of(st.none(), st.lists(st.one_of(
        st.integers(-2, 200), st.booleans(), st.floats(0, 100)), max_size=3)))
    def case(scene, goal):
        body = {"robot": "demo", "scene": scene}
        if goal is not None:
            body["goal"] = goal
        scene_app.send("post", "/api/scene", body)

    case()


# ------------------------------------------------------------------ study spec
TOML_VALUE = st.one_of(
    st.integers(-5, 2**64).map(str), st.sampled_from(
        ['"lifetime"', '"plan"', '"astar"', '"ga"', "true", "false", "nan", "inf", "1.5",
         "[]", "[1, 2]", '["astar", "ga"]', "[[1, 0, 0, 0]]", "{a = 1}", '""', "123",
         '"x"', "[true]", '"2"', "-1", "0", "[0, 1]", "1e400"]))
TOML_KEY = st.sampled_from(
    ["kind", "name", "description", "env", "sections", "planner", "combination", "weights",
     "seed", "tasks", "segment_limit", "motor_limit", "stop_at_maintenance", "profile",
     "steps_per_move", "queries", "ga.population", "astar.compiled", "nope", "ga.nope"])


@st.composite
def spec_texts(draw) -> str:
    """A study TOML: the tables of a valid spec with some keys added or replaced."""
    tables = {"study": {"kind": '"lifetime"'}, "grid": {"seed": "[0, 1]"},
              "fixed": {"planner": '"astar"', "combination": "1", "tasks": "2", "env": "2",
                        "sections": "1"}}
    for _ in range(draw(st.integers(0, 3))):
        table = draw(st.sampled_from(["study", "grid", "fixed", "quick", "extra"]))
        tables.setdefault(table, {})[draw(TOML_KEY)] = draw(TOML_VALUE)
    if draw(st.booleans()):
        table = draw(st.sampled_from(sorted(tables)))
        if tables[table]:
            tables[table].pop(draw(st.sampled_from(sorted(tables[table]))))
    lines = []
    for table, keys in tables.items():
        lines.append(f"[{table}]")
        lines += [f"{k} = {v}" for k, v in keys.items()]
    return "\n".join(lines) + "\n"


@SETTINGS
@given(text=spec_texts())
def test_spec_texts(text):
    from crplan.experiments.study.spec import parse_spec

    count("study")
    with time_limit():
        try:
            spec = parse_spec(text)
        except CrplanError as exc:
            assert "\n" not in str(exc)
            return
    cells = spec.cells()
    assert cells and all(len(c.cell_id) == 16 for c in cells)
    assert isinstance(spec.name, str)


@FEW
@given(raw=st.one_of(st.binary(max_size=60), spec_texts().map(str.encode),
                     spec_texts().map(lambda t: t.encode() + b"\xff\xfe")),
       scheduler=st.sampled_from([None, "", "bogus://x", "tcp://", "tcp://h:0", " ",
                                  "tcp://h:99999", "x y"]))
def test_study_run_with_any_spec_file_is_refused_or_runs_nothing_here(raw, scheduler):
    """Valid specs are run elsewhere (a cluster is minutes here): a case whose spec is
    valid gets a bad scheduler, so every case is refused before any work."""
    from crplan.experiments.study.spec import parse_spec

    try:
        parse_spec(raw.decode("utf-8"))
        valid = True
    except (CrplanError, UnicodeDecodeError):
        valid = False
    if valid and scheduler is None:
        scheduler = "bogus://x"
    argv = ["study", "run", "s.toml", "--out", "o", "--no-progress"]
    argv += ["--workers", "1"] if scheduler is None else ["--scheduler", scheduler]
    with Workspace() as ws:
        (ws.root / "s.toml").write_bytes(raw)
        ws.before = snapshot(ws.root)
        r = ws.cli(argv)
        ws.check(r, argv)
        assert r.code == 2, (raw, scheduler, r.err)
        outcome("study-run-spec", r.code)


# ------------------------------------------------------------------ study folder
def make_study(root: Path) -> Path:
    """A finished two-cell lifetime study in ``root / "st"``, its cells run in this
    process (what a worker would return), written as ``study run`` writes them."""
    from crplan.experiments.study.runner import run_cell
    from crplan.experiments.study.spec import parse_spec
    from crplan.experiments.study.store import StudyFolder
    from tests.hostile.test_issue29 import SPEC

    spec = parse_spec(SPEC, source="s.toml")
    folder = StudyFolder.create_or_resume(root / "st", spec)
    for c in spec.cells():
        folder.write(run_cell(spec.kind, c.cell_id, c.params, spec.name))
    return root / "st"


def foreign_parquet(path: Path, columns: dict | None = None) -> None:
    import pyarrow as pa
    import pyarrow.parquet as pq

    pq.write_table(pa.table(columns or {"a": [1, 2], "b": ["x", None]}), path)


_STUDY: Path | None = None


def _study_template() -> Path:
    global _STUDY
    if _STUDY is None:
        _STUDY = make_study(Path(tempfile.mkdtemp(prefix="crplan-study-")))
    return _STUDY


CELL_FILE = st.one_of(
    st.binary(max_size=40).map(lambda b: ("bytes", b)),
    st.just(("folder", None)),
    st.dictionaries(st.sampled_from(["cell_id", "kind", "seed", "tasks", "planner",
                                     "tasks_to_maintenance", "segment_wear_gini"]),
                    st.one_of(st.integers(-3, 10**6), st.floats(allow_nan=True),
                              st.sampled_from(["lifetime", "plan", "astar", ""]),
                              st.text(max_size=5)),
                    min_size=1, max_size=5).map(lambda d: ("parquet", d)),
    st.just(("row", "nan")), st.just(("row", "undeclared")), st.just(("row", "other-kind")))


def _write_cell_file(folder, name: str, what, template: dict) -> None:
    """Damage one cell file; ``template`` is a good cell's row, read before any damage
    (the folder's first file may be one this damage already replaced)."""
    import pyarrow.parquet as pq

    kind, value = what
    path = folder.cells_dir / f"{name}.parquet"
    shutil.rmtree(path, ignore_errors=True) if path.is_dir() else path.unlink(missing_ok=True)
    if kind == "bytes":
        path.write_bytes(value)
    elif kind == "folder":
        path.mkdir()
    elif kind == "parquet":
        foreign_parquet(path, {k: [v] for k, v in value.items()})
    else:
        row = template
        if value == "nan":
            row = {**row, "fitness_mean": math.nan, "segment_wear_gini": math.inf}
        elif value == "undeclared":
            row = {**row, "cell_id": name}
        else:
            row = {**row, "kind": "plan"}
        import pyarrow as pa

        pq.write_table(pa.Table.from_pylist([row]), path)


@st.composite
def study_damage(draw):
    """What to do to a study folder: replace study.json (any JSON, or bytes), and put
    up to three files into cells/ (named after a cell, or not)."""
    manifest = draw(st.one_of(st.none(), ANY.map(lambda v: ("json", v)),
                              st.binary(max_size=30).map(lambda b: ("bytes", b)),
                              st.sampled_from([("edit", "no-kind"), ("edit", "cells"),
                                               ("edit", "grid"), ("edit", "kind-plan")])))
    files = draw(st.lists(st.tuples(st.sampled_from(["cell0", "cell1", "x", "0123abcd"]),
                                    CELL_FILE), max_size=3))
    return manifest, files


def _damage(root: Path, manifest, files) -> None:
    import pyarrow.parquet as pq

    from crplan.experiments.study.store import StudyFolder

    folder = StudyFolder.open(root)
    ids = [c["cell_id"] for c in folder.cells]
    template = pq.read_table(folder.cells_dir / f"{ids[0]}.parquet").to_pylist()[0]
    for name, what in files:
        name = {"cell0": ids[0], "cell1": ids[1]}.get(name, name)
        _write_cell_file(folder, name, what, template)
    if manifest is None:
        return
    kind, value = manifest
    target = root / "study.json"
    if kind == "json":
        target.write_text(json.dumps(value, allow_nan=True))
    elif kind == "bytes":
        target.write_bytes(value)
    else:
        data = json.loads(target.read_text())
        if value == "no-kind":
            del data["spec"]["kind"]
        elif value == "cells":
            data["cells"] = [{"cell_id": 1}]
        elif value == "grid":
            data["spec"]["grid"] = {"planner.x": [1], "seed": [0]}
        else:
            data["spec"]["kind"] = "plan"
        target.write_text(json.dumps(data))


REPORT_FILES = ["st/report", "st/report/report.json", "st/report/report.md",
                "st/report/tasks_to_maintenance.png", "st/report/plan_seconds_mean.png"]


@SETTINGS
@given(damage=study_damage(), command=st.sampled_from(["status", "report", "report-json",
                                                       "status-json"]))
def test_damaged_study_folders(damage, command):
    manifest, files = damage
    name, _, as_json = command.partition("-")
    argv = ["study", name, "st"] + (["--json"] if as_json else [])
    with Workspace() as ws:
        shutil.copytree(_study_template(), ws.root / "st")
        _damage(ws.root / "st", manifest, files)
        ws.before = snapshot(ws.root)
        r = ws.cli(argv)
        ws.check(r, argv, may_change=REPORT_FILES if name == "report" else [])
        outcome(f"study-{name}", r.code)
        count("study")
        if r.code == 0 and name == "report":
            text = (ws.root / "st/report/report.json").read_text()
            json.loads(text, parse_constant=lambda c: pytest.fail(f"{c} in report.json"))
        if r.code == 0 and name == "status" and as_json:
            status = json.loads(r.out)
            assert 0 <= status["cells_done"] <= status["cells_total"]


# ------------------------------------------------------------------ server models
LAX = st.one_of(st.booleans(), st.floats(-3, 200), st.integers(-3, 200),
                st.sampled_from([1.0, 2.0, 3.0, 14.0, True, False, "1", "2", None]))


@pytest.fixture(scope="module")
def model_app():
    from tests.hostile.test_http import App

    root = Path(tempfile.mkdtemp(prefix="crplan-models-"))
    yield App(root)
    shutil.rmtree(root, ignore_errors=True)


def _accepts_only_whole_numbers(r, values) -> None:
    if r.status_code == 200:
        assert all(type(v) is int for v in values), (values, r.text[:200])


def test_robot_model(model_app):
    names = iter(range(10**6))

    @SETTINGS
    @given(env=st.one_of(LAX, st.sampled_from([1, 2, "cc"])), sections=LAX)
    def case(env, sections):
        body = {"name": f"r{next(names)}", "env": env, "sections": sections}
        r = model_app.send("post", "/api/robots", body)
        _accepts_only_whole_numbers(r, [sections] + ([env] if not isinstance(env, str)
                                                     else []))

    case()


def test_plan_model(model_app):
    @SETTINGS
    @given(goal=st.lists(LAX, min_size=1, max_size=3), seed=st.one_of(st.just(1), LAX),
           weights=st.one_of(st.none(), st.lists(st.one_of(LAX, st.just(1)), min_size=4,
                                                 max_size=4)))
    def case(goal, seed, weights):
        body = {"robot": "demo", "goal": goal, "seed": seed, "planners": ["astar"]}
        if weights is not None:
            body["weights"] = weights
        r = model_app.send("post", "/api/plan", body)
        _accepts_only_whole_numbers(r, [*goal, seed])
        if r.status_code == 200 and weights is not None:
            assert not any(isinstance(w, bool) for w in weights)

    case()


def test_execute_paths_model(model_app):
    @FEW
    @given(paths=st.lists(st.lists(LAX, min_size=1, max_size=2), min_size=2, max_size=2))
    def case(paths):
        body = {"robot": "demo", "planner": "optimal", "paths": paths,
                "weights": [1, 1, 1, 1]}
        r = model_app.send("post", "/api/execute", body)
        _accepts_only_whole_numbers(r, [v for p in paths for v in p])

    case()
