"""Counts of hostile inputs, printed after the run (issue 14's target: >= 300)."""

from tests.hostile.harness import COUNTS


def pytest_terminal_summary(terminalreporter):
    if COUNTS:
        parts = ", ".join(f"{area} {n}" for area, n in sorted(COUNTS.items()))
        terminalreporter.write_line(f"hostile inputs run: {parts}; total {sum(COUNTS.values())}")
