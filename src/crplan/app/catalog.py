"""What the application offers by name: planners, criteria, workspace kinds.

Names for a parser's help come from here without importing the planners (their compiled
and scipy-based dependencies cost more to import than most commands take to run); a name
is checked against the real registry only when it is used.
"""

from __future__ import annotations

from collections.abc import Sequence

from crplan.decision.names import DEFAULT_CRITERIA
from crplan.errors import ParameterError

#: The built-in planners' registry names, for help texts (a test keeps this equal to
#: ``sorted(crplan.planners.PLANNERS)``).
PLANNER_NAMES: tuple[str, ...] = (
    "astar", "ga", "ga-waypoints", "optimal", "optimal-relaxed", "pareto", "wear-spreading")


def registered_planners() -> tuple[str, ...]:
    """The planner registry's names, sorted (imports the planners)."""
    from crplan.planners import PLANNERS

    return tuple(sorted(PLANNERS))


def check_planner(name: str) -> str:
    """``name`` if it is a registered planner, else a :class:`ParameterError` naming the
    registered ones.

    Examples
    --------
    >>> check_planner("astar")
    'astar'
    """
    known = registered_planners()
    if name not in known:
        raise ParameterError(f"planner {name!r}: expected one of {', '.join(known)}")
    return name


def parse_criteria(names: str | Sequence[str] | None) -> tuple[str, ...]:
    """Criteria names (``"distance,accuracy"`` or a sequence) checked against the
    criteria registry; ``None`` gives the default four (Table 3's order).

    Examples
    --------
    >>> parse_criteria("motor, distance")
    ('motor', 'distance')
    >>> parse_criteria(None) == DEFAULT_CRITERIA
    True
    """
    from crplan.decision.criteria import CRITERION_TYPES

    if names is None:
        return DEFAULT_CRITERIA
    items = names.split(",") if isinstance(names, str) else list(names)
    out = tuple(str(n).strip() for n in items)
    for n in out:
        if n not in CRITERION_TYPES:
            raise ParameterError(f"criterion {n!r}: expected one of {', '.join(CRITERION_TYPES)}")
    if not out or len(set(out)) != len(out):
        raise ParameterError(f"criteria {list(out)}: expected distinct names, at least one")
    return out
