from __future__ import annotations

import json
from pathlib import Path

import pytest

from crplan.geometry.environments import build_environment

DATA = Path(__file__).parent / "data"


@pytest.fixture(scope="session")
def env1():
    return build_environment(1)


@pytest.fixture(scope="session")
def env2():
    return build_environment(2)


@pytest.fixture(scope="session")
def appendix_paths():
    return json.loads((DATA / "appendix_paths.json").read_text())


def validate_path(env, path, start, goal=None):
    """Every step joins neighbours, starts at start (and ends at goal if given)."""
    assert path[0] == start
    if goal is not None:
        assert path[-1] == goal
    assert env.first_invalid_step(path) is None
