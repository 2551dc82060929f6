"""The README's "Python API" section runs as written: each of its ``python`` blocks in
a fresh temporary folder (one folder for the section: a later block may use an earlier
one's files), so the README cannot drift from :mod:`crplan.api`."""

from __future__ import annotations

import re
from pathlib import Path

README = Path(__file__).resolve().parents[1] / "README.md"
SECTION = "## Python API"


def python_blocks(text: str, heading: str = SECTION) -> list[str]:
    """The ``python`` blocks of the section that starts with ``heading``."""
    start = text.index(heading)
    end = text.find("\n## ", start + len(heading))
    body = text[start:end if end >= 0 else None]
    return re.findall(r"```python\n(.*?)```", body, flags=re.DOTALL)


def test_the_section_has_examples():
    blocks = python_blocks(README.read_text())
    assert len(blocks) >= 2
    assert all("crplan.api" in b for b in blocks)


def test_the_python_api_examples_run(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    for k, block in enumerate(python_blocks(README.read_text())):
        exec(compile(block, f"README.md python block {k + 1}", "exec"), {})
    out = capsys.readouterr().out
    assert "F = " in out and "tip error" in out
    assert "(3, 14) [[-210, 280], [-140, 350]]" in out  # the robot's pose and positions
