"""The report's pages: times written with their unit, tables that fit the window (each
in a box of its own that scrolls, headers that break), text cells left-aligned."""

from __future__ import annotations

from crplan.experiments.report import format_time, to_html, to_markdown


def _blocks():
    wide = {f"column_number_{k}": 1000.0 * k for k in range(25)}
    return [("h1", "t"), ("p", "prose"),
            ("table", [{"planner": "ga", "median_seconds": 0.0002441, "speedup": 3.5,
                        "claim": "x" * 120}]),
            ("table", [wide])]


def test_seconds_columns_are_times_with_their_unit():
    md = to_markdown(_blocks())
    assert "244.1 µs" in md and "0.0002441" not in md
    html = to_html(_blocks(), "t")
    assert "244.1 µs" in html and "0.0002441" not in html
    assert format_time(3725.0) == "62 min 5 s" and format_time(0.5) == "500 ms"


def test_tables_scroll_in_their_own_box_and_text_is_left_aligned():
    html = to_html(_blocks(), "t")
    assert html.count("<div class='table'><table>") == 2
    assert "overflow-x:auto" in html and "max-width:1360px" in html
    assert "column_<wbr>number_<wbr>3" in html  # headers break after underscores
    assert "<td class='t'>ga</td>" in html and "<td class='n'>3.5</td>" in html
    assert "<td class='t long'>" + "x" * 120 in html
    assert "th{background:#f0f0f0;text-align:left" in html
