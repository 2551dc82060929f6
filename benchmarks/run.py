"""``make bench``: every benchmark suite, table to stdout and results/bench/."""

import sys

from crplan.cli.main import main

if __name__ == "__main__":
    sys.exit(main(["bench", "--suite", "all", *sys.argv[1:]]))
