"""A tiny report builder: the same blocks rendered as Markdown and as self-contained HTML
(figures embedded as base64), so the two never disagree.

Cells of a column named for seconds (``seconds``, ``median_seconds``,
``seconds_per_task``, ...) are written as times with their unit (:func:`format_time`);
the CSV tables keep the raw seconds. The HTML page fits a 1400 px window: a table wider
than the page scrolls in its own box, headers break after underscores, text cells are
left-aligned and wrap, numbers right-aligned."""

from __future__ import annotations

import base64
import html
from pathlib import Path
from typing import Any

from crplan.app.tables import format_cell, format_table, table_columns

Block = tuple[Any, ...]


def format_time(seconds: float) -> str:
    """A time in seconds as text with its unit, 4 significant digits.

    Examples
    --------
    >>> format_time(0.0002441), format_time(0.01234), format_time(2.5), format_time(95.0)
    ('244.1 µs', '12.34 ms', '2.5 s', '1 min 35 s')
    """
    if seconds >= 60:
        minutes, rest = divmod(round(seconds), 60)
        return f"{minutes} min {rest} s"
    for unit, scale in (("s", 1.0), ("ms", 1e-3), ("µs", 1e-6)):
        if abs(seconds) >= scale or unit == "µs":
            return f"{seconds / scale:.4g} {unit}"
    raise AssertionError("unreachable")  # pragma: no cover


def is_seconds(column: str) -> bool:
    """Whether a column holds seconds (its name says so).

    Examples
    --------
    >>> is_seconds("median_seconds"), is_seconds("seconds_per_task"), is_seconds("speedup")
    (True, True, False)
    """
    return column == "seconds" or column.endswith("_seconds") or column.startswith("seconds_")


def report_cell(column: str, value: Any) -> str:
    """A cell as the report writes it: a time with its unit in a seconds column, else
    :func:`~crplan.app.tables.format_cell`."""
    if is_seconds(column) and isinstance(value, (int, float)) and not isinstance(value, bool):
        return format_time(float(value))
    return format_cell(value)


def _report_rows(rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    return [{k: report_cell(k, v) for k, v in r.items()} for r in rows]


def to_markdown(blocks: list[Block]) -> str:
    out: list[str] = []
    for b in blocks:
        kind = b[0]
        if kind == "h1":
            out.append(f"# {b[1]}\n")
        elif kind == "h2":
            out.append(f"## {b[1]}\n")
        elif kind == "h3":
            out.append(f"### {b[1]}\n")
        elif kind == "p":
            out.append(f"{b[1]}\n")
        elif kind == "table":
            if b[1]:
                out += [format_table(_report_rows(b[1])), ""]
        elif kind == "img":
            out.append(f"![{b[2]}]({Path(b[1]).name})\n")
    return "\n".join(out)


def to_html(blocks: list[Block], title: str) -> str:
    parts = [f"<!doctype html><html><head><meta charset='utf-8'><title>{html.escape(title)}"
             f"</title><style>{_CSS}</style></head><body>"]
    for b in blocks:
        kind = b[0]
        if kind in ("h1", "h2", "h3"):
            parts.append(f"<{kind}>{html.escape(b[1])}</{kind}>")
        elif kind == "p":
            parts.append(f"<p>{html.escape(b[1])}</p>")
        elif kind == "table":
            rows = b[1]
            if not rows:
                continue
            cols = table_columns(rows)
            parts.append("<div class='table'><table><tr>" + "".join(
                f"<th>{html.escape(c).replace('_', '_<wbr>')}</th>" for c in cols) + "</tr>")
            for r in rows:
                parts.append("<tr>" + "".join(_html_cell(c, r.get(c)) for c in cols)
                             + "</tr>")
            parts.append("</table></div>")
        elif kind == "img":
            data = base64.b64encode(Path(b[1]).read_bytes()).decode()
            parts.append(f"<figure><img alt='{html.escape(b[2])}' src='data:image/png;base64,"
                         f"{data}'><figcaption>{html.escape(b[2])}</figcaption></figure>")
    parts.append("</body></html>")
    return "\n".join(parts)


#: The page's style: prose left-aligned at a readable width, tables within the window.
_CSS = ("body{font-family:sans-serif;max-width:1360px;margin:1.5em auto;padding:0 1em;"
        "line-height:1.45;text-align:left}p,figcaption{max-width:75em}"
        "div.table{max-width:100%;overflow-x:auto;margin:1em 0}"
        "table{border-collapse:collapse;font-size:12px}"
        "td,th{border:1px solid #ccc;padding:3px 6px;vertical-align:top}"
        "th{background:#f0f0f0;text-align:left;min-width:4em;max-width:12em}"
        "td.n{text-align:right;white-space:nowrap}td.t{text-align:left;min-width:8em}"
        "td.long{min-width:28em;max-width:60em}img{max-width:100%}figcaption{color:#555}")


def _html_cell(column: str, value: Any) -> str:
    """A ``<td>``: numbers (and times) right-aligned, text left-aligned (long text wide
    enough to read)."""
    text = report_cell(column, value)
    numeric = isinstance(value, (int, float)) and not isinstance(value, bool)
    kind = "n" if numeric else ("t long" if len(text) > 80 else "t")
    return f"<td class='{kind}'>{html.escape(text)}</td>"
