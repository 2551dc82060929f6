"""Plain-text tables: rows of dicts as Markdown (the CLI, the benchmarks, the report)."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any


def format_cell(value: Any) -> str:
    """A table cell: floats to 4 significant digits, ``None`` as an empty cell.

    Examples
    --------
    >>> format_cell(3.14159), format_cell(None), format_cell(7)
    ('3.142', '', '7')
    """
    if isinstance(value, float):
        return f"{value:.4g}"
    return "" if value is None else str(value)


def table_columns(rows: Sequence[dict[str, Any]]) -> list[str]:
    """Every key of any row, in first-seen order: a table's columns."""
    cols: list[str] = []
    for r in rows:
        cols += [k for k in r if k not in cols]
    return cols


def format_table(rows: Sequence[dict[str, Any]]) -> str:
    """A Markdown table of ``rows``: every key of any row is a column, in first-seen order.

    Examples
    --------
    >>> print(format_table([{"a": 1, "b": 0.5}, {"a": 2, "c": None}]))
    | a | b | c |
    |---|---|---|
    | 1 | 0.5 |  |
    | 2 |  |  |
    """
    cols = table_columns(rows)
    lines = ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
    lines += ["| " + " | ".join(format_cell(r.get(c)) for c in cols) + " |" for r in rows]
    return "\n".join(lines)


def finite_or_none(o: Any) -> Any:
    """``o`` with every float that is not finite replaced by ``None`` (JSON has no NaN),
    through dicts, lists and tuples.

    >>> finite_or_none({"a": [1.0, float("nan")], "b": float("inf")})
    {'a': [1.0, None], 'b': None}
    """
    import math

    if isinstance(o, float):
        return o if math.isfinite(o) else None
    if isinstance(o, dict):
        return {k: finite_or_none(v) for k, v in o.items()}
    if isinstance(o, (list, tuple)):
        return [finite_or_none(v) for v in o]
    return o
