"""The ``crplan`` command. Every :class:`~crplan.errors.CrplanError` becomes one line on
stderr and exit code 2.

Each command module registers its parser from cheap names and imports what the command
needs when it runs, so that a call pays only for its own command.
"""

from __future__ import annotations

import os
import sys
from collections.abc import Sequence

from crplan import __version__
from crplan.cli import (
    ahp_cmd,
    bench_cmd,
    env_cmd,
    lifetime_cmd,
    model_cmd,
    paper_cmd,
    plan_cmd,
    reproduce_cmd,
    robot_cmd,
    study_cmd,
    wear_cmd,
    web_cmd,
)
from crplan.cli.common import OneLineParser
from crplan.errors import CrplanError

#: The commands, in the order ``crplan --help`` lists them.
COMMAND_MODULES = [env_cmd, ahp_cmd, plan_cmd, wear_cmd, reproduce_cmd, paper_cmd,
                   lifetime_cmd, study_cmd, bench_cmd, web_cmd, robot_cmd, model_cmd]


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
    """Run ``crplan`` on ``argv``: exit code 0 (done), 1 (a negative answer such as an
    invalid path, a refusal or an alarm of the robot's board, or a bug: "internal
    error"), 2 (bad input, one line on stderr, nothing written)."""
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # --help, --version (0) or a usage error (2, one line)
        return exc.code if isinstance(exc.code, int) else 2
    try:
        return int(args.func(args) or 0)
    except CrplanError as exc:  # bad input (2); a refusal of the board says 1 itself
        print(f"crplan: error: {_one_line(exc)}", file=sys.stderr)
        return int(getattr(exc, "exit_code", 2))
    except BrokenPipeError:  # the reader went away (crplan ... | head): not an error
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())  # nothing more to flush into the closed pipe
        return 0
    except OSError as exc:  # a file or folder the system refused: the user's to fix
        print(f"crplan: error: {_one_line(exc)}", file=sys.stderr)
        return 2
    except MemoryError:
        print("crplan: error: out of memory; ask for less (fewer sections, a coarser "
              "--steps-per-move)", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("crplan: interrupted", file=sys.stderr)
        return 130
    except Exception as exc:  # a bug: one line, and the traceback on request
        if os.environ.get("CRPLAN_DEBUG"):
            raise
        print(f"crplan: internal error: {type(exc).__name__}: {_one_line(exc)} (a bug; "
              f"CRPLAN_DEBUG=1 shows the traceback)", file=sys.stderr)
        return 1


def _one_line(exc: BaseException) -> str:
    """The message on one line, printable (no control characters), at most 500 chars."""
    text = " ".join(str(exc).split())
    text = "".join(c if c.isprintable() else repr(c)[1:-1] for c in text)
    return text if len(text) <= 500 else text[:497] + "..."


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
