"""Counts of hostile inputs, printed after the run (issue 14's target: >= 300)."""

from tests.hostile.harness import COUNTS, OUTCOMES


def pytest_terminal_summary(terminalreporter):
    if COUNTS:
        parts = ", ".join(f"{area} {n}" for area, n in sorted(COUNTS.items()))
        terminalreporter.write_line(f"hostile inputs run: {parts}; total {sum(COUNTS.values())}")
    if OUTCOMES:
        by = {}
        for (name, code), n in sorted(OUTCOMES.items()):
            by.setdefault(name, []).append(f"exit {code}: {n}")
        terminalreporter.write_line("fuzzed CLI calls: " + "; ".join(
            f"{name} ({', '.join(v)})" for name, v in by.items()))
