import subprocess
import sys

import pytest

from crplan.app.catalog import PLANNER_NAMES, check_planner, parse_criteria, registered_planners
from crplan.app.tables import format_table
from crplan.decision.criteria import CRITERION_TYPES, DEFAULT_CRITERIA
from crplan.errors import ParameterError


def test_the_cheap_planner_names_are_the_registry():
    assert PLANNER_NAMES == registered_planners()


def test_check_planner():
    assert check_planner("ga") == "ga"
    with pytest.raises(ParameterError, match="planner 'dfs': expected one of astar, ga"):
        check_planner("dfs")


def test_parse_criteria():
    assert parse_criteria(None) == DEFAULT_CRITERIA
    assert parse_criteria(["accuracy"]) == ("accuracy",)
    assert set(DEFAULT_CRITERIA) <= set(CRITERION_TYPES)
    for bad, needle in [("distance,speed", "criterion 'speed'"), ("motor,motor", "distinct"),
                        ([], "at least one")]:
        with pytest.raises(ParameterError, match=needle):
            parse_criteria(bad)


def test_tables_take_every_column():
    text = format_table([{"a": 1, "b": 0.123456}, {"a": None, "c": "x"}])
    assert text.splitlines() == ["| a | b | c |", "|---|---|---|", "| 1 | 0.1235 |  |",
                                 "|  |  | x |"]


def test_the_parser_is_built_without_the_heavy_dependencies():
    """``crplan`` builds its parser for every call: it must not import the planners, the
    wear store, plots or the web stack (each command imports what it needs)."""
    code = ("import sys; from crplan.cli.main import build_parser; build_parser(); "
            "print(' '.join(sorted(sys.modules)))")
    loaded = set(subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                                check=True).stdout.split())
    for name in ("crplan.planners", "crplan.robot", "crplan.wear.store", "crplan.plots",
                 "crplan.web.server", "crplan.geometry.global_environment", "scipy", "numba",
                 "matplotlib", "fastapi", "networkx", "plotly"):
        assert name not in loaded, name
