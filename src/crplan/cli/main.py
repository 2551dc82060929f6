"""The ``crplan`` command. Every :class:`~crplan.errors.CrplanError` becomes one line on
stderr and exit code 2."""

from __future__ import annotations

import sys
from collections.abc import Sequence

from crplan import __version__
from crplan.cli import ahp_cmd, env_cmd, plan_cmd, wear_cmd
from crplan.cli.common import OneLineParser
from crplan.errors import CrplanError

COMMAND_MODULES = [env_cmd, ahp_cmd, plan_cmd, wear_cmd]


def build_parser() -> OneLineParser:
    p = OneLineParser(
        prog="crplan",
        description="Wear-aware motion planning for tendon-driven multi-section continuum "
        "robots: the paper's GA-AHP and A*-AHP, exact optimal and Pareto planners, a wear "
        "store, and the paper's experiments.")
    p.add_argument("--version", action="version", version=f"crplan {__version__}")
    sub = p.add_subparsers(dest="command", required=True, metavar="COMMAND",
                           parser_class=OneLineParser)
    for module in COMMAND_MODULES + _optional_modules():
        module.register(sub)
    return p


def _optional_modules() -> list:
    mods = []
    for name in ("reproduce_cmd", "lifetime_cmd", "bench_cmd", "web_cmd"):
        try:
            mods.append(__import__(f"crplan.cli.{name}", fromlist=["register"]))
        except ModuleNotFoundError as exc:
            if exc.name != f"crplan.cli.{name}":
                raise
    return mods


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
