"""The application layer: what the CLI and the web server both call.

- :mod:`crplan.app.weights`  -- weights from a preset, judgements or a weight vector
- :mod:`crplan.app.session`  -- a robot or a bare environment to plan in, execute, record
- :mod:`crplan.app.catalog`  -- planner, criteria and workspace names
- :mod:`crplan.app.tables`   -- plain-text tables

It sits above the robot and below plots, experiments, the web server and the CLI, and
imports the planners and the wear store only when a function needs them, so that a
parser can be built from it cheaply.
"""

from crplan.app.catalog import PLANNER_NAMES, check_planner, parse_criteria
from crplan.app.session import EnvironmentSpec, Fleet, PlanQuery, Session
from crplan.app.tables import format_cell, format_table
from crplan.app.weights import (
    ahp_from_judgements,
    check_weights,
    distance_only_weights,
    normalise_judgements,
    resolve_weights,
)

__all__ = ["PLANNER_NAMES", "EnvironmentSpec", "Fleet", "PlanQuery", "Session",
           "ahp_from_judgements", "check_planner", "check_weights", "distance_only_weights",
           "format_cell", "format_table", "normalise_judgements", "parse_criteria",
           "resolve_weights"]
