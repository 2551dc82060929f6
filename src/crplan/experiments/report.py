"""A tiny report builder: the same blocks rendered as Markdown and as self-contained HTML
(figures embedded as base64), so the two never disagree."""

from __future__ import annotations

import base64
import html
from pathlib import Path
from typing import Any

from crplan.app.tables import format_cell, format_table, table_columns

Block = tuple[Any, ...]


def to_markdown(blocks: list[Block]) -> str:
    out: list[str] = []
    for b in blocks:
        kind = b[0]
        if kind == "h1":
            out.append(f"# {b[1]}\n")
        elif kind == "h2":
            out.append(f"## {b[1]}\n")
        elif kind == "p":
            out.append(f"{b[1]}\n")
        elif kind == "table":
            if b[1]:
                out += [format_table(b[1]), ""]
        elif kind == "img":
            out.append(f"![{b[2]}]({Path(b[1]).name})\n")
    return "\n".join(out)


def to_html(blocks: list[Block], title: str) -> str:
    parts = [f"<!doctype html><html><head><meta charset='utf-8'><title>{html.escape(title)}"
             "</title><style>body{font-family:sans-serif;max-width:1100px;margin:2em auto;"
             "line-height:1.45}table{border-collapse:collapse;font-size:13px;margin:1em 0}"
             "td,th{border:1px solid #ccc;padding:3px 7px;text-align:right}"
             "th{background:#f0f0f0}img{max-width:100%}figcaption{color:#555}</style>"
             "</head><body>"]
    for b in blocks:
        kind = b[0]
        if kind in ("h1", "h2"):
            parts.append(f"<{kind}>{html.escape(b[1])}</{kind}>")
        elif kind == "p":
            parts.append(f"<p>{html.escape(b[1])}</p>")
        elif kind == "table":
            rows = b[1]
            if not rows:
                continue
            cols = table_columns(rows)
            parts.append("<table><tr>" + "".join(f"<th>{html.escape(c)}</th>" for c in cols)
                         + "</tr>")
            for r in rows:
                parts.append("<tr>" + "".join(f"<td>{html.escape(format_cell(r.get(c)))}</td>"
                                              for c in cols) + "</tr>")
            parts.append("</table>")
        elif kind == "img":
            data = base64.b64encode(Path(b[1]).read_bytes()).decode()
            parts.append(f"<figure><img alt='{html.escape(b[2])}' src='data:image/png;base64,"
                         f"{data}'><figcaption>{html.escape(b[2])}</figcaption></figure>")
    parts.append("</body></html>")
    return "\n".join(parts)
