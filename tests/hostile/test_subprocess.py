"""A handful of hostile calls as a user makes them, through a new Python process: the
exit code the shell sees, one line on stderr, no traceback (issue 14)."""

import os
import subprocess
import sys
from pathlib import Path

import pytest

from tests.hostile.harness import Workspace, count

CASES = [
    (["plan", "--env", "1", "--goal", "3,14", "--plot", "p.txt"], 2),
    (["plan", "--db", "fleet.db", "--robot", "arm", "--goal", "50,47", "--execute", "--plot",
      "bad.ext"], 2),
    (["env", "nearest", "--env", "1", "--sections", "8", "--point", "0,0,300"], 2),
    (["wear", "show", "--db", "foreign_wal.db", "--robot", "arm"], 2),
    (["env", "check-path", "--env", "1", "--path", "50,72,3"], 1),
    (["ahp", "--judgement", "distance:motor=1e400"], 2),
    (["env", "info", "--json"], 0),
]


@pytest.mark.parametrize("argv,code", CASES, ids=[" ".join(a[:2]) + f"-{i}"
                                                  for i, (a, _) in enumerate(CASES)])
def test_exit_code_and_one_line(argv, code):
    with Workspace() as ws:
        # this checkout's package, not whatever "src" means in the case's folder
        src = str(Path(__import__("crplan").__file__).resolve().parents[1])
        env = {**os.environ, "CRPLAN_DEBUG": "", "PYTHONPATH": src}
        r = subprocess.run([sys.executable, "-m", "crplan.cli.main", *argv], cwd=ws.root,
                           capture_output=True, text=True, timeout=60, env=env)
        count("cli")
        assert r.returncode == code, r.stderr
        assert "Traceback" not in r.stderr
        if code == 2:
            assert r.stderr.count("\n") == 1 and r.stderr.startswith("crplan")
        from tests.hostile.harness import Result

        ws.check(Result(r.returncode, r.stdout, r.stderr), argv)
