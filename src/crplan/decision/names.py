"""The default criteria by name, apart from the criteria themselves.

A parser's help and defaults need the names, not the criteria (numpy, the workspace
registry): ``crplan``'s commands build their parsers from here, and
:mod:`crplan.decision.criteria` takes its :data:`DEFAULT_CRITERIA` from here (a test keeps
each name registered).

Examples
--------
>>> DEFAULT_CRITERIA
('distance', 'motor', 'mechanical', 'accuracy')
"""

from __future__ import annotations

#: The name of the path-length criterion (:class:`crplan.decision.criteria.Distance`).
DISTANCE = "distance"
#: The default criteria: the paper's four, in Table 3's order (its weight vectors and
#: presets are in this order).
DEFAULT_CRITERIA: tuple[str, ...] = (DISTANCE, "motor", "mechanical", "accuracy")
