"""Property-based CLI fuzzing over each command's argument grammar (issue 14).

For every command, hypothesis draws a set of its options, each with a value from a pool
that mixes valid values with hostile ones (huge, negative, NaN, empty items, foreign or
missing files, unsafe names, unknown extensions). Every call must keep the promises of
:meth:`tests.hostile.harness.Workspace.check`. ``reproduce``, ``bench`` and ``serve``
would run for minutes (or listen) when their arguments are valid: their bad arguments
are named regressions instead.
"""

from __future__ import annotations

from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from tests.hostile.harness import Workspace, _template, outcome, snapshot

SETTINGS = settings(max_examples=20, deadline=None, derandomize=True, database=None,
                    suppress_health_check=list(HealthCheck))

HUGE = "9" * 30
ENV = ["1", "2", "3", "0", "", "x" * 100]
ENV_OPTIONS = {
    "--env": ENV,
    "--steps-per-move": ["70", "35", "14", "33", "0", "-70", "7e1", HUGE],
    "--motor-range": ["700", "1400", "0", "-700", "7000000", "x"],
    "--radius": ["140", "0", "-5", "nan", "inf", "1e308", "1e5", "0.001"],
}
SECTIONS = {"--sections": ["1", "2", "3", "0", "-2", "17", "1000000000", "two"],
            "--composition": ["translate", "rotate", "stack", ""]}
INDEX = ["50", "82", "3", "-1", "165", "999999", HUGE, "1.5", "", "nan", "0x10"]
INDICES = ["50,47", "3,14", "82,82", "50,,47", "50,47,", ",", "50", "50,47,1", "-1,3",
           "999,3", "a,b", "1e2,3", f"{HUGE},1", "82,82,82"]
POINT = ["100,50,150", "0,50,250", "1e308,1e308,1e308", "1e200,0,0", "nan,0,0", "0,0",
         "0,0,0", "10000,10000,10000", "inf,1,1", "-0,-0,280", "1,,2,3"]
PLANNERS = ["astar", "optimal", "ga", "wear-spreading", "ga-waypoints", "optimal-relaxed",
            "pareto", "nope", ""]
PARAMS = ["generations=2", "generations=100000000", "population=1", "population=4",
          "repair_to_goal=maybe", "repair_to_goal=true", "x=1", "=", "mutation_rate=NaN",
          "compiled=false", "max_genes=0", "strength=-1", "exponent=1e308", "population",
          "max_detour=null", "population=[1]", "population=1e9"]
SEED = ["1", "0", "-1", str(2**63), str(2**64), "x", ""]
WEIGHTS = ["1,1,1,1", "0.45,0.05,0.05,0.45", "0,0,0,0", "1e308,1,1,1", "-1,1,1,1",
           "nan,1,1,1", "1,1", "1,,1,1", "inf,0,0,0", "1e9,0,0,0"]
JUDGEMENTS = ["distance:motor=3", "distance:motor=1e400", "distance:motor=0", "x:y=2",
              "distance:motor=1/0", "distance=3", "motor:distance=1/9",
              "distance:motor=3=4", "distance:distance=2", ":=", "distance:motor=-3"]
PRESET = ["1", "7", "15", "0", "16", "-1", HUGE]
DB = ["fleet.db", "foreign.db", "foreign_wal.db", "empty.db", "notes.txt", "missing.db",
      "sub", ""]
ROBOT = ["arm", "small", "ghost", "../../etc/passwd", "<img src=x onerror=alert(1)>", " ",
         "a\x00b", "a" * 200, "arm\n", "new-robot", "ok.2"]
FIGURE = ["p.png", "p.svg", "p.txt", "sub", "sub/new/p.png", "notes.txt/p.png", "",
          "p.PNG", "fleet.db", "bad.ext"]
HTML = ["v.html", "sub/v.html", "v.png", "sub", "notes.txt/v.html", ""]
PLAN_FILES = ["plan.json", "evil_plan.json", "notes.txt", "missing.json", "sub",
              "fleet.db", "empty.db"]

COMMANDS: dict[str, tuple[list[str], dict[str, list[str]], list[str]]] = {
    # name: (command words, options with value pools, flags)
    "env-info": (["env", "info"], dict(ENV_OPTIONS), ["--json"]),
    "env-show": (["env", "show"], {**ENV_OPTIONS, "--index": INDEX}, ["--json"]),
    "env-check-path": (["env", "check-path"], {**ENV_OPTIONS, "--path": INDICES + [
        "50,72,79", "50,72,3"]}, ["--json"]),
    "env-tip": (["env", "tip"], {**ENV_OPTIONS, **SECTIONS, "--index": INDICES}, ["--json"]),
    "env-nearest": (["env", "nearest"], {**ENV_OPTIONS, **SECTIONS, "--point": POINT,
                                         "--k": ["1", "5", "0", "-3", "1001", HUGE]},
                    ["--json"]),
    "env-plot": (["env", "plot"], {"--env": ENV, "--sections": ["1", "2", "3", "0"],
                                   "--index": INDEX, "--out": FIGURE}, []),
    "ahp": (["ahp"], {"--matrix": ["1,3;1/3,1", "1,3,5;1/3,1,9;1/5,1/9,1", "1,1e400;1,1",
                                   "1,2;3", "", ";", "1,0;0,1", "1,-2;-1/2,1", "a,b;c,d"],
                      "--judgement": JUDGEMENTS, "--preset": PRESET,
                      "--criteria": ["a,b", "distance,motor", "a,a", "", ",,"],
                      "--method": ["eigenvector", "geometric_mean", "magic"]},
            ["--json", "--fill-equal", "--allow-inconsistent", "--allow-outside-scale"]),
    "plan": (["plan"], {**ENV_OPTIONS, **SECTIONS, "--start": INDICES, "--goal": INDICES,
                        "--goal-point": POINT, "--candidates": ["1", "5", "0", "101", HUGE],
                        "--weights": WEIGHTS, "--judgement": JUDGEMENTS, "--preset": PRESET,
                        "--criteria": ["distance", "distance,motor", "speed", "", "a,a"],
                        "--planner": PLANNERS, "--param": PARAMS, "--seed": SEED,
                        "--plot": FIGURE},
             ["--json", "--allow-inconsistent"]),
    "plan-robot": (["plan"], {"--db": DB, "--robot": ROBOT, "--goal": INDICES,
                              "--start": INDICES, "--planner": PLANNERS[:4],
                              "--weights": WEIGHTS, "--seed": SEED, "--plot": FIGURE,
                              "--param": PARAMS},
                   ["--execute", "--json"]),
    "wear-init": (["wear", "init"], {"--db": DB + ["new.db", "sub/new.db", "nodir/x.db"],
                                     "--robot": ROBOT, **SECTIONS, "--env": ENV}, []),
    "wear-show": (["wear", "show"], {"--db": DB, "--robot": ROBOT,
                                     "--top": ["1", "0", "-1", str(2**64), "100001"]},
                  ["--json"]),
    "wear-export": (["wear", "export"], {"--db": DB, "--format": ["json", "csv", "xml"]}, []),
    "wear-reset": (["wear", "reset"], {"--db": DB, "--robot": ROBOT}, ["--yes"]),
    "view": (["view"], {"--env": ENV, "--sections": ["1", "2", "3"], "--index": INDICES,
                        "--plan": PLAN_FILES, "--db": DB, "--robot": ROBOT, "--out": HTML},
             []),
    "lifetime": (["lifetime"], {"--env": ENV, "--sections": ["1", "2", "0", "17"],
                                "--tasks": ["2", "0", "-1", "1e3", HUGE],
                                "--segment-limit": ["1", "0", "-5"],
                                "--motor-limit": ["1", "0", "-5", "1000"],
                                "--seed": SEED, "--planner": ["astar", "nope"],
                                "--weights": WEIGHTS, "--out": ["notes.txt", "fleet.db"],
                                "--db": ["foreign.db", "notes.txt", "sub"]},
                 ["--json", "--no-progress"]),
}

#: A valid call of each command (options the fuzzer keeps unless it mutates them).
BASE: dict[str, dict[str, str]] = {
    "env-info": {}, "env-show": {"--index": "50"}, "env-check-path": {"--path": "50,72,79"},
    "env-tip": {"--sections": "2", "--index": "50,47"},
    "env-nearest": {"--sections": "2", "--point": "100,50,150"},
    "env-plot": {"--out": "p.png"}, "ahp": {"--judgement": "distance:motor=3"},
    "plan": {"--goal": "3,14"},
    "plan-robot": {"--db": "fleet.db", "--robot": "arm", "--goal": "50,47"},
    "wear-init": {"--db": "fleet.db", "--robot": "new-robot"},
    "wear-show": {"--db": "fleet.db", "--robot": "arm"}, "wear-export": {"--db": "fleet.db"},
    "wear-reset": {"--db": "fleet.db", "--robot": "arm"}, "view": {"--out": "v.html"},
    "lifetime": {"--tasks": "2"},
}
#: Valid values of options the fuzzer adds without mutating them.
VALID = {"--env": ["1", "2"], "--steps-per-move": ["70", "35"], "--radius": ["140", "100"],
         "--sections": ["1", "2"], "--composition": ["translate", "rotate"],
         "--point": ["100,50,150", "0,50,250"], "--k": ["1", "5"],
         "--planner": ["astar", "optimal", "ga", "wear-spreading"],
         "--param": ["generations=2"], "--seed": ["1", "0"],
         "--weights": ["1,1,1,1", "0.45,0.05,0.05,0.45"], "--preset": ["7", "1"],
         "--plot": ["p.png", "sub/new/p.png"], "--top": ["1", "10"],
         "--format": ["json", "csv"], "--candidates": ["1", "5"],
         "--method": ["geometric_mean"], "--robot": ["arm", "small"]}

#: Options that take a value to write: a successful call may create or change it.
WRITES = {"--plot", "--out", "--db"}
#: Commands that record into their store when they succeed.
WRITING = {"wear-init", "wear-reset", "plan-robot", "lifetime"}


@st.composite
def argv_for(draw, name: str) -> list[str]:
    """A valid call with none, one or two options set to a value from their hostile pool
    (and a few valid options added)."""
    words, options, flags = COMMANDS[name]
    values = dict(BASE[name])
    extra = [o for o in sorted(VALID) if o in options and o not in values]
    for opt in draw(st.lists(st.sampled_from(extra), unique=True, max_size=2)) if extra else []:
        values[opt] = draw(st.sampled_from(VALID[opt]))
    mutated = draw(st.lists(st.sampled_from(sorted(options)), unique=True, max_size=2))
    for opt in mutated:
        values[opt] = draw(st.sampled_from(options[opt]))
    argv = list(words) + [f"{opt}={v}" for opt, v in values.items()]
    argv += draw(st.lists(st.sampled_from(flags), unique=True)) if flags else []
    if "--no-progress" in flags and "--no-progress" not in argv:
        argv.append("--no-progress")
    return argv


def may_change(name: str, argv: list[str]) -> list[str]:
    out = []
    for a in argv:
        opt, _, value = a.partition("=")
        if opt in WRITES and value:
            out.append(value)
    if name in WRITING:
        out.append("fleet.db")
    if any(a.startswith("--out=") for a in argv) and name == "view":
        out += [v for v in out if "/" in v]
    # a new store in a new folder: the folder and the file
    return out + [str(p) for v in out for p in Path(v).parents if str(p) != "."]


@pytest.mark.parametrize("name", list(COMMANDS))
def test_any_arguments_keep_the_promises(name):
    @SETTINGS
    @given(argv=argv_for(name))
    def case(argv):
        with Workspace() as ws:
            r = ws.cli(argv)
            ws.check(r, argv, may_change=may_change(name, argv))
            outcome(name, r.code)

    case()


JSON = st.recursive(
    st.one_of(st.none(), st.booleans(), st.integers(-(2**70), 2**70),
              st.floats(allow_nan=False), st.text(max_size=12),
              st.sampled_from(["</script><script>alert(1)</script>", "<img src=x>", "&amp;"])),
    lambda inner: st.one_of(st.lists(inner, max_size=4),
                            st.dictionaries(st.sampled_from(["sections", "path", "planner",
                                                             "fitness", "environment", "x"]),
                                            inner, max_size=4)),
    max_leaves=12)


@st.composite
def plan_files(draw):
    """A plan file of ``crplan plan --json`` with a few fields replaced by any JSON."""
    import json

    plan = json.loads((_template() / "plan.json").read_text())
    for key in draw(st.lists(st.sampled_from(["sections", "planner", "fitness", "environment"]),
                             unique=True, max_size=2)):
        plan[key] = draw(JSON)
    if draw(st.booleans()):
        k = draw(st.integers(0, 1))
        plan["sections"] = list(plan.get("sections") or []) if isinstance(
            plan.get("sections"), list) else plan.get("sections")
        if isinstance(plan["sections"], list) and len(plan["sections"]) > k and isinstance(
                plan["sections"][k], dict):
            plan["sections"][k] = {**plan["sections"][k], "path": draw(JSON)}
    return json.dumps(plan)


@SETTINGS
@given(text=plan_files())
def test_any_plan_file_for_view(text):
    argv = ["view", "--env", "1", "--plan", "fuzzed.json", "--out", "v.html"]
    with Workspace() as ws:
        (ws.root / "fuzzed.json").write_text(text)
        ws.before = snapshot(ws.root)
        r = ws.cli(argv)
        ws.check(r, argv, may_change=["v.html"])
        outcome("view-plan-file", r.code)
        if r.code == 0:
            html = (ws.root / "v.html").read_text()
            assert "<script>alert(1)" not in html and "<img src=x>" not in html
