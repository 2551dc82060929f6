"""The ``crplan`` command. Every :class:`~crplan.errors.CrplanError` becomes one line on
stderr and exit code 2.

Each command module registers its parser from cheap names and imports what the command
needs when it runs, so that a call pays only for its own command.
"""

from __future__ import annotations

import sys
from collections.abc import Sequence

from crplan import __version__
from crplan.cli import (
    ahp_cmd,
    bench_cmd,
    env_cmd,
    lifetime_cmd,
    paper_cmd,
    plan_cmd,
    reproduce_cmd,
    wear_cmd,
    web_cmd,
)
from crplan.cli.common import OneLineParser
from crplan.errors import CrplanError

#: The commands, in the order ``crplan --help`` lists them.
COMMAND_MODULES = [env_cmd, ahp_cmd, plan_cmd, wear_cmd, reproduce_cmd, paper_cmd,
                   lifetime_cmd, bench_cmd, web_cmd]


def build_parser() -> OneLineParser:
    p = OneLineParser(
        prog="crplan",
        description="Wear-aware motion planning for tendon-driven multi-section continuum "
        "robots: the paper's GA-AHP and A*-AHP, exact optimal and Pareto planners, a wear "
        "store, and the paper's experiments.")
    p.add_argument("--version", action="version", version=f"crplan {__version__}")
    sub = p.add_subparsers(dest="command", required=True, metavar="COMMAND",
                           parser_class=OneLineParser)
    for module in COMMAND_MODULES:
        module.register(sub)
    return p


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except CrplanError as exc:
        print(f"crplan: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("crplan: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
