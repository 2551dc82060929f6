"""The README's walkthrough runs as written: every ``sh``/``bash``/``console`` block, in a
temporary folder (one for the whole README, as a reader working through it would use),
with this checkout's ``crplan`` first on ``PATH``; each block exits 0. So the README
cannot drift from the program.

A block is run as it is unless an HTML comment just before it says otherwise (the
comment is invisible on GitHub; the block stays what a reader types)::

    <!-- walkthrough: skip: why -->            the block is not run (a synopsis, make)
    <!-- walkthrough:
    crplan lifetime --env 2 --tasks 10000 => crplan lifetime --env 2 --tasks 20
    crplan serve => skip: a server runs until it is stopped
    -->

Each ``PREFIX => SMALL`` line swaps every command that starts with ``PREFIX`` (the
longest prefix that fits a command wins; a prefix that fits none fails the test: a
marker cannot drift either) for its small form, or leaves it out (``skip: why``).
``console`` blocks run their ``$ `` lines only. The folder holds copies of the
checkout's ``scenes/`` and ``studies/`` (the README's paths are relative to the
checkout). A block's paragraphs (its runs of lines between blank lines) write files of
their own names and read none another paragraph writes (a shell variable lives in its
paragraph), so that they run three (or, on more cores, four) at a time, each
paragraph's commands in order: the walkthrough's wall time is then a third to a half of
its commands' total.

The walkthrough's wall time is measured and printed after the run (``README
walkthrough``: issue 30 sizes it to 60 s, 36-45 s in quiet suite runs here), not
asserted: a wall-clock bound fails on a loaded machine for no fault of the README. A
paragraph that hangs still fails (``HANG_SECONDS``). Compiling the kernels after an edit
of the source (numba's cache is named by the source's digest) is not the README's run
time, so a few commands warm the cache first, untimed (about 3 s where it is warm
already; a minute or more after an edit).
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path

import pytest

from tests.conftest import tally

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
#: A paragraph that runs longer hangs (its commands take seconds).
HANG_SECONDS = 300.0
#: Run untimed before the walkthrough: each compiles (or loads) kernels it uses.
WARM_UP = (
    "crplan plan --env 1 --sections 2 --start 50,47 --goal 3,14 --preset 7 --planner ga",
    "crplan plan --env 2 --goal-point 100,50,150 --weights 0.45,0.05,0.05,0.45 "
    "--planner optimal",
    "crplan plan --env cc --sections 2 --scene scenes/sphere.json --start-steps 0,0,0,0 "
    "--goal 70,50 --planner optimal --json",
    "crplan lifetime --env 2 --tasks 3 --planner wear-spreading --no-progress",
    "crplan lifetime compare --env 1 --tasks 2 --no-progress",
    "crplan model solve --robot tdcr-example --tendon-forces 4,0,0,0,2,0 --json",
)

_FENCE = re.compile(r"^```(sh|bash|console)[ \t]*\n(.*?)^```[ \t]*$", re.M | re.S)
_MARKER = re.compile(r"<!--\s*walkthrough:((?:(?!-->).)*)-->\s*\Z", re.S)


@dataclass
class Block:
    """One shell block of the README: its first line's number, its logical lines (a
    ``\\`` continuation joined), and what its marker asks."""

    line: int
    commands: list[str]
    skip: str | None = None
    small: dict[str, str] = field(default_factory=dict)


def logical_lines(body: str, console: bool = False) -> list[str]:
    """The block's lines with ``\\`` continuations joined (``console``: its ``$ ``
    lines only, prompt removed)."""
    out: list[str] = []
    pending = ""
    for raw in body.splitlines():
        if console and not pending:
            if not raw.startswith("$ "):
                continue
            raw = raw[2:]
        if raw.rstrip().endswith("\\"):
            pending += raw.rstrip()[:-1] + " "
            continue
        out.append(pending + raw)
        pending = ""
    if pending:
        out.append(pending)
    return out


def parse_marker(text: str) -> tuple[str | None, dict[str, str]]:
    """A marker's body: ``(skip reason, {})`` or ``(None, {prefix: small form})``."""
    text = text.strip()
    if text.startswith("skip:"):
        return text[len("skip:"):].strip() or "no reason given", {}
    small = {}
    for line in filter(None, (x.strip() for x in text.splitlines())):
        prefix, sep, form = line.partition(" => ")
        assert sep, f"walkthrough marker line without ' => ': {line!r}"
        small[prefix.strip()] = form.strip()
    return None, small


def blocks(text: str) -> list[Block]:
    """Every ``sh``/``bash``/``console`` block of ``text`` with its marker."""
    out = []
    for m in _FENCE.finditer(text):
        marker = _MARKER.search(text[:m.start()])
        skip, small = parse_marker(marker.group(1)) if marker else (None, {})
        out.append(Block(text.count("\n", 0, m.start()) + 2,
                         logical_lines(m.group(2), m.group(1) == "console"), skip, small))
    return out


def script(block: Block) -> str:
    """The block as a bash script (blank lines kept): its marker's small forms swapped
    in; stops at the first command that fails, naming it."""
    lines = list(block.commands)
    used = set()
    for k, command in enumerate(block.commands):
        fits = [p for p in block.small if command.lstrip().startswith(p)]
        if fits:
            prefix = max(fits, key=len)
            used.add(prefix)
            form = block.small[prefix]
            lines[k] = "" if form.startswith("skip:") else form
    unused = sorted(set(block.small) - used)
    assert not unused, (f"README block at line {block.line}: marker prefix {unused[0]!r} "
                        "fits no command")
    return ("set -e\ntrap 'echo \"README command failed: $BASH_COMMAND\" >&2' ERR\n"
            + "\n".join(lines) + "\n")


def test_the_parser_reads_continuations_markers_and_console_prompts():
    text = ("<!-- walkthrough:\ncrplan a => crplan a --small\n"
            "crplan a --big --x => skip: y\n-->\n"
            "```sh\ncrplan a --big \\\n    --more   # note\necho x\ncrplan a --big --x\n```\n"
            "<!-- walkthrough: skip: a synopsis -->\n```bash\ncrplan robot X|Y\n```\n"
            "```console\n$ echo hi\nhi\n```\n```python\nprint(1)\n```\n")
    a, b, c = blocks(text)
    assert a.commands == ["crplan a --big      --more   # note", "echo x",
                          "crplan a --big --x"]
    assert a.small["crplan a"] == "crplan a --small" and a.skip is None
    assert script(a).endswith("crplan a --small\necho x\n\n")  # the longest prefix wins
    assert len(paragraphs(a)) == 1 and paragraphs(a)[0].startswith("set -e\ntrap ")
    a.small["crplan b"] = "crplan b"
    with pytest.raises(AssertionError, match="fits no command"):
        script(a)
    assert (b.skip, c.commands) == ("a synopsis", ["echo hi"])


def test_the_readme_has_walkthrough_blocks_and_most_run():
    found = blocks(README.read_text())
    assert len(found) >= 6
    assert sum(b.skip is None for b in found) >= 4


@pytest.fixture()
def walkthrough_folder(tmp_path):
    for name in ("scenes", "studies"):
        shutil.copytree(ROOT / name, tmp_path / name)
    return tmp_path


def paragraphs(block: Block) -> list[str]:
    """The block's script cut at its blank lines, each part a script of its own."""
    set_e, trap, body = script(block).split("\n", 2)
    return [f"{set_e}\n{trap}\n{part}\n" for part in re.split(r"\n[ \t]*\n", body)
            if any(x.strip() and not x.lstrip().startswith("#") for x in part.splitlines())]


def _run(unit: tuple[int, str], folder: Path, env: dict[str, str]
         ) -> tuple[int, str, subprocess.CompletedProcess[str], float]:
    t = time.perf_counter()
    r = subprocess.run(["bash", "-c", unit[1]], cwd=folder, env=env,
                       capture_output=True, text=True, timeout=HANG_SECONDS)
    return unit[0], unit[1], r, time.perf_counter() - t


def test_the_readme_walkthrough_runs(walkthrough_folder):
    env = dict(os.environ)
    env["PATH"] = str(Path(sys.executable).parent) + os.pathsep + env.get("PATH", "")
    units = [(b.line, p) for b in blocks(README.read_text()) if b.skip is None
             for p in paragraphs(b)]
    for command in WARM_UP:
        subprocess.run(["bash", "-c", command + " > /dev/null"], cwd=walkthrough_folder,
                       env=env, check=True, capture_output=True, timeout=600)
    t0 = time.perf_counter()
    with ThreadPoolExecutor(max_workers=max(3, min(4, os.cpu_count() or 1))) as pool:
        done = list(pool.map(lambda u: _run(u, walkthrough_folder, env), units))
    wall = time.perf_counter() - t0
    for line, text, r, _ in done:
        assert r.returncode == 0, (f"README block at line {line} exited {r.returncode} "
                                   f"in:\n{text}\n{r.stderr[-3000:]}")
    print(f"README walkthrough: {len(done)} paragraphs, {sum(s for *_, s in done):.1f} s "
          f"of commands, wall {wall:.1f} s; " + ", ".join(
              f"{next(x for x in text.splitlines()[2:] if x.strip())[:40]!r} {s:.1f} s"
              for _, text, _, s in done))
    tally("README walkthrough", "paragraphs", len(done))
    tally("README walkthrough", "wall (s)", round(wall))
    tally("README walkthrough", "commands (s)", round(sum(s for *_, s in done)))
