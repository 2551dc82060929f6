"""Start-up: a command imports only the modules it uses (issue 30).

Each command runs in a fresh interpreter (``python -X importtime`` showed what a call
paid for: the whole-body kinematics and numba for every plan, an experiment module for
every parser); the test lists what it loaded, from ``sys.modules`` after it returned, and
fails on any module of its list. Timings are the benchmarks' (``crplan bench --suite
startup``), never a test's.
"""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from crplan.cli import bench_cmd

#: Loaded by no command below: whole-body kinematics and its compiled search (numba at
#: import), the experiments, figures, the web stack, the hardware and the wear store.
HEAVY = ("crplan.geometry.body", "crplan.geometry.scene", "crplan.planners.whole_body",
         "crplan.planners.kernels", "numba", "crplan.experiments", "crplan.experiments.bench",
         "crplan.plots", "matplotlib", "crplan.web", "fastapi", "plotly", "crplan.hardware",
         "crplan.wear.store", "scipy", "networkx", "dask")
#: Not used by ``env info`` either: the planners, the criteria (the parsers take their
#: names from crplan.decision.names), AHP and the objective.
NOT_FOR_ENV_INFO = ("crplan.planners", "crplan.decision.criteria", "crplan.decision.objective",
                    "crplan.decision.ahp", "crplan.geometry.global_environment")

PAPER_PLAN = ["plan", "--env", "1", "--sections", "2", "--start", "50,47", "--goal", "3,14",
              "--preset", "7", "--planner", "astar", "--json"]

_RUN = ("import contextlib, io, json, sys\n"
        "from crplan.cli.main import main\n"
        "out = io.StringIO()\n"
        "with contextlib.redirect_stdout(out):\n"
        "    code = main(sys.argv[1:])\n"
        "print(json.dumps({'code': code, 'stdout': out.getvalue(),\n"
        "                  'modules': sorted(sys.modules)}))\n")


def loaded_by(argv: list[str]) -> tuple[int, str, set[str]]:
    """Exit code, stdout and the modules a fresh ``crplan ARGV`` process had loaded."""
    done = subprocess.run([sys.executable, "-c", _RUN, *argv], capture_output=True,
                          text=True, check=True)
    report = json.loads(done.stdout.splitlines()[-1])
    return report["code"], report["stdout"], set(report["modules"])


@pytest.mark.parametrize(("argv", "listed"), [
    (["env", "info", "--env", "1", "--json"], HEAVY + NOT_FOR_ENV_INFO),
    (PAPER_PLAN, HEAVY),
])
def test_a_command_imports_only_what_it_uses(argv, listed):
    code, stdout, modules = loaded_by(argv)
    assert code == 0, stdout
    json.loads(stdout)  # it did its work
    assert sorted(m for m in listed if m in modules) == []


def test_the_check_fails_on_a_heavy_import():
    """The same check sees a command that does import a listed module: a scene plan
    imports the whole-body kinematics (here refused for its goal, after the import)."""
    code, _, modules = loaded_by(["plan", "--env", "1", "--scene", "scenes/open.json",
                                  "--goal", "3", "--planner", "optimal", "--json"])
    assert code == 2
    assert {"crplan.geometry.body", "numba"} <= modules


def test_the_parser_names_the_benchmark_suites():
    from crplan.experiments.bench import SUITES

    assert bench_cmd.SUITES == SUITES


def test_the_parsers_default_criteria_are_registered():
    from crplan.decision.criteria import CRITERION_TYPES, DEFAULT_CRITERIA, Distance
    from crplan.decision.names import DISTANCE

    assert DEFAULT_CRITERIA == names_default() and set(DEFAULT_CRITERIA) <= set(CRITERION_TYPES)
    assert Distance.name == DISTANCE


def names_default() -> tuple[str, ...]:
    from crplan.decision.names import DEFAULT_CRITERIA

    return DEFAULT_CRITERIA
