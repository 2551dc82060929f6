"""``make bench``: every benchmark suite, table to stdout and results/bench/; then OMPL
side by side with the whole-body planners (benchmarks/ompl_compare.py: skipped, saying
why, where OMPL is not installed)."""

import subprocess
import sys
from pathlib import Path

from crplan.cli.main import main

if __name__ == "__main__":
    code = main(["bench", "--suite", "all", *sys.argv[1:]])
    ompl = subprocess.run([sys.executable, str(Path(__file__).with_name("ompl_compare.py"))])
    sys.exit(code or ompl.returncode)
