"""Which plans of a robot are whole-body plans: a robot whose sections are coupled is
planned over its configurations, by one search (:mod:`crplan.planners.whole_body`).

The paper's Environments 1 and 2 compose their sections by translation: a section's
path does not move another section's tip, so the sections are planned apart, exactly
(:mod:`crplan.planners.robot_plan`). The constant-curvature workspace (``cc``) composes
them by the tip frames (SPEC §10): a lower section's pose turns every section above it,
and F -- the end tip's travel among the criteria -- is a property of the whole body.
Its :data:`WHOLE_BODY_PLANNERS` then plan the whole body wherever a plan is made: the
command line, :mod:`crplan.api`, the web app (:class:`crplan.app.session.Session`), with
or without a scene (no scene: no obstacles) -- one F for one task (docs/decisions.md,
"One F for a coupled robot"). The other planners (the paper's GA, pareto, ...) still go
section by section there, under the section composition's F.

This module imports nothing heavy: a plan of Environment 1 asks it without loading the
whole-body search's compiled kernels.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

if TYPE_CHECKING:  # pragma: no cover
    from crplan.geometry.workspace import Environment

#: The planners of a whole body (among a scene's obstacles, or a coupled robot's).
WHOLE_BODY_PLANNERS = ("optimal", "astar", "wear-spreading")


def is_coupled(sections: Sequence[Environment]) -> bool:
    """Whether a robot of these sections' workspaces has coupled sections: their
    workspace composes them by the tip frames (:attr:`Environment.composition`)."""
    return bool(sections) and sections[0].composition is not None


def plans_whole_body(sections: Sequence[Environment], planner: str) -> bool:
    """Whether ``planner`` plans a robot of ``sections`` as one body (:func:`is_coupled`
    and one of :data:`WHOLE_BODY_PLANNERS`)."""
    return planner in WHOLE_BODY_PLANNERS and is_coupled(sections)


def sequential_order(paths: Sequence[Sequence[int]]) -> list[int]:
    """The move order an executor drives paths in when the plan gives none: section after
    section (:func:`crplan.hardware.execution.plan_edges`), the section of each move."""
    return [k for k, path in enumerate(paths) for _ in range(len(path) - 1)]


def states_of_paths(paths: Sequence[Sequence[int]], order: Sequence[int] | None = None
                    ) -> list[tuple[int, ...]]:
    """The configurations a coupled robot passes through when its sections' ``paths`` are
    driven in ``order`` (the section of each move; ``None``: :func:`sequential_order`),
    the start's first: what its whole-body F is measured on.

    Examples
    --------
    >>> states_of_paths([[1, 2], [5, 6, 7]])
    [(1, 5), (2, 5), (2, 6), (2, 7)]
    """
    order = sequential_order(paths) if order is None else order
    at = [0] * len(paths)
    states = [tuple(int(p[0]) for p in paths)]
    for k in order:
        at[k] += 1
        states.append(tuple(int(p[i]) for p, i in zip(paths, at)))
    return states
