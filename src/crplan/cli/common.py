"""Argument parsing helpers shared by the CLI's commands.

The parser is built from cheap names only (criteria, workspace kinds, planner names);
what a command needs beyond them is imported when it runs, through :mod:`crplan.app`.
"""

from __future__ import annotations

import argparse
import json
import math
import re
import sys
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any, NoReturn

from crplan.app.catalog import parse_criteria
from crplan.app.session import EnvironmentSpec
from crplan.app.tables import finite_or_none
from crplan.app.weights import resolve_weights
from crplan.decision.names import DEFAULT_CRITERIA
from crplan.errors import ParameterError
from crplan.geometry.environments import parse_kind, workspace_kinds, workspace_name
from crplan.geometry.section import SectionParameters

if TYPE_CHECKING:
    from crplan.geometry.environments import Environment
    from crplan.geometry.global_environment import GlobalEnvironment


#: What argparse takes for a value rather than an option: a negative number or a list of
#: numbers starting with one (``-140,0,0,0``, ``-50,20,230``, ``-1e3``). Motor positions
#: (+-350 steps) and coordinates are negative every day; argparse's own rule (``-1``,
#: ``-.5``) leaves lists out, and no option of crplan looks like a number.
NEGATIVE_NUMBERS = re.compile(r"^-(\d|\.\d)[\d.eE+-]*(,\s*[+-]?[\d.eE+-]*)*$")


class OneLineParser(argparse.ArgumentParser):
    """argparse whose errors are one line on stderr and exit code 2, and which takes a
    value that starts with a negative number (:data:`NEGATIVE_NUMBERS`) as a value."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self._negative_number_matcher = NEGATIVE_NUMBERS

    def error(self, message: str) -> NoReturn:
        text = " ".join(message.split())
        text = "".join(c if c.isprintable() else repr(c)[1:-1] for c in text)
        sys.stderr.write(f"{self.prog}: error: {text[:500]}\n")
        sys.exit(2)


#: The most items a comma-separated list on the command line may hold.
MAX_LIST_ITEMS = 100_000


def _items(text: str, example: str) -> list[str]:
    items = [x.strip() for x in text.split(",")]
    if len(items) > MAX_LIST_ITEMS:
        raise argparse.ArgumentTypeError(f"{len(items)} items: expected at most "
                                         f"{MAX_LIST_ITEMS}")
    if any(x == "" for x in items):
        raise argparse.ArgumentTypeError(
            f"{text[:80]!r}: an empty item; expected comma-separated values, e.g. {example}")
    return items


def int_list(text: str) -> list[int]:
    """Whole numbers separated by commas (``50,47``); an empty item is an error."""
    if text.strip() == "":
        raise argparse.ArgumentTypeError(f"{text!r}: expected at least one index")
    try:
        out = [int(x) for x in _items(text, "50,47") if len(x) <= 30]
    except ValueError:
        out = []
    if len(out) != len(text.split(",")):
        raise argparse.ArgumentTypeError(
            f"{text[:80]!r}: expected comma-separated whole numbers, e.g. 50,47")
    return out


def float_list(text: str) -> list[float]:
    """Finite numbers separated by commas (``0.45,0.05,0.05,0.45``)."""
    try:
        out = [float(x) for x in _items(text, "100,50,150")]
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"{text[:80]!r}: expected comma-separated numbers, e.g. 100,50,150") from None
    if not all(math.isfinite(x) for x in out):
        raise argparse.ArgumentTypeError(f"{text[:80]!r}: expected finite numbers")
    return out


def point3(text: str) -> list[float]:
    """A spatial point ``X,Y,Z`` in mm (finite, within +-1e6 mm)."""
    from crplan.app.validate import check_point

    out = float_list(text)
    try:
        return check_point(out)
    except ParameterError as exc:
        raise argparse.ArgumentTypeError(f"{text[:80]!r}: {exc}") from None


def bounded_int(low: int, high: int | None = None) -> Any:
    """An argparse type: a whole number in ``low..high`` (the bounds named in errors)."""
    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text[:80]!r}: expected a whole number") from None
        if value < low or (high is not None and value > high):
            accepted = f"{low}..{high}" if high is not None else f">= {low}"
            raise argparse.ArgumentTypeError(f"{value}: expected a whole number {accepted}")
        return value

    parse.__name__ = "whole number"
    return parse


def port_url(text: str) -> str:
    """An argparse type for a board's port: a simulated board's URL (``sim://``,
    ``simavr://``) checked whole here, before anything is opened or written
    (:func:`crplan.hardware.ports.parse_board_url`); a device or a pyserial URL is left
    to the port's opening."""
    from crplan.hardware.ports import parse_board_url, simulated

    if simulated(text):
        try:
            parse_board_url(text)
        except ParameterError as exc:
            raise argparse.ArgumentTypeError(str(exc)) from None
    return text


def seconds_up_to(high: float) -> Any:
    """An argparse type: a number of seconds, more than 0 and at most ``high`` (NaN and
    infinities refused: a loop on the clock would never end)."""
    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            value = math.nan
        if not 0.0 < value <= high:  # NaN fails here too
            raise argparse.ArgumentTypeError(f"{text[:80]!r}: expected seconds, more than 0 "
                                             f"and at most {high:g}")
        return value

    parse.__name__ = "seconds"
    return parse


def robot_name(text: str) -> str:
    """An argparse type for a robot's name (:data:`crplan.app.validate.ROBOT_NAME_RULE`)."""
    from crplan.app.validate import check_robot_name

    try:
        return check_robot_name(text)
    except ParameterError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def workspace_kind(text: str) -> int | str:
    """An ``--env`` value: a registered workspace kind (see :func:`parse_kind`)."""
    try:
        return parse_kind(text)
    except ParameterError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def criteria_names(text: str) -> tuple[str, ...]:
    """A ``--criteria`` value: registry names separated by commas."""
    try:
        return parse_criteria(text)
    except ParameterError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def kinds_help() -> str:
    return ", ".join(f"{k} = {workspace_name(k)}" for k in workspace_kinds())


def add_environment_args(p: argparse.ArgumentParser, sections: bool = False,
                         default_kind: int | str = 1) -> None:
    p.add_argument("--env", type=workspace_kind, default=default_kind,
                   help=f"local environment: {kinds_help()} (default {default_kind})")
    p.add_argument("--steps-per-move", type=int, default=70,
                   help="motor steps per activation; motor-range/(2*m) must be whole and "
                   "motor-range/m at most 700 (default 70)")
    p.add_argument("--motor-range", type=int, default=700,
                   help="steps to pass a half-circle arc (default 700)")
    p.add_argument("--radius", type=float, default=140.0,
                   help="section length R in mm, 0 < R <= 1e5 (default 140)")
    if sections:
        p.add_argument("--sections", type=int, default=2,
                       help="number of sections, 1..16 (default 2)")
        p.add_argument("--composition", default=None,
                       help="how the paper's sections stack (Environments 1 and 2): translate "
                       "(the paper's, default) or rotate; cc composes by its tip frames")


def environment_spec(args: argparse.Namespace) -> EnvironmentSpec:
    """The environment the arguments of :func:`add_environment_args` describe."""
    return EnvironmentSpec(
        kind=args.env, sections=getattr(args, "sections", 1),
        composition=getattr(args, "composition", None),
        section=SectionParameters(args.radius, args.motor_range, args.steps_per_move))


def environment_from(args: argparse.Namespace) -> Environment:
    return environment_spec(args).local()


def global_environment_from(args: argparse.Namespace) -> GlobalEnvironment:
    return environment_spec(args).build()


def add_weight_args(p: argparse.ArgumentParser, required: bool = False) -> None:
    g = p.add_mutually_exclusive_group(required=required)
    g.add_argument("--preset", type=int, help="Table 3 combination 1..15")
    g.add_argument("--weights", type=float_list,
                   help=f"one weight per criterion, e.g. for the default criteria "
                   f"{len(DEFAULT_CRITERIA)} weights: {','.join(DEFAULT_CRITERIA)}")
    g.add_argument("--judgement", action="append", metavar="A:B=V",
                   help="AHP judgement, repeatable (unspecified pairs count as equal)")
    p.add_argument("--allow-inconsistent", action="store_true",
                   help="accept judgements whose consistency ratio exceeds 0.1")


def weights_from(args: argparse.Namespace,
                 criteria: Sequence[str] = DEFAULT_CRITERIA) -> list[float]:
    """The weights the arguments of :func:`add_weight_args` give (every weight 1 when
    none is given: for the default criteria, Table 3's combination 15)."""
    return resolve_weights(preset=getattr(args, "preset", None),
                           judgements=getattr(args, "judgement", None),
                           weights=getattr(args, "weights", None), criteria=criteria,
                           allow_inconsistent=getattr(args, "allow_inconsistent", False))


def emit(data: Any, as_json: bool, text: str | Sequence[str] | None = None) -> None:
    """Print ``data`` as JSON (strict: a number that is not finite is written null) or
    ``text``."""
    if as_json or text is None:
        print(json.dumps(_finite(data), indent=2, default=_jsonable, allow_nan=False))
    else:
        print(text if isinstance(text, str) else "\n".join(text))


_finite = finite_or_none  # crplan.app.tables: one rule for JSON output


def _jsonable(o: Any) -> Any:
    import numpy as np

    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, (np.integer,)):
        return int(o)
    if isinstance(o, (np.floating,)):
        return float(o) if np.isfinite(o) else None
    raise TypeError(f"not JSON serialisable: {type(o).__name__}")


# ------------------------------------------------------------------ text a person reads
#: The unit of each built-in criterion's value in text output (a criterion not listed
#: is printed without one): path length, motor steps turned (weighted by the motors'
#: wear), segment traversals (weighted by the segments' wear), the tip's distance to
#: its goal.
CRITERION_UNITS = {"distance": "mm", "motor": "steps", "mechanical": "traversals",
                   "accuracy": "mm"}
#: Paths longer than this are summarised in text (``--json`` has them whole).
PATH_TEXT_POINTS = 20


def criteria_text(criteria: dict[str, float]) -> str:
    """``distance 374.46 mm, motor 770 steps, ...``: each criterion with its unit.

    Examples
    --------
    >>> criteria_text({"distance": 374.456, "motor": 770.0, "wear_spreading": 0.5})
    'distance 374.46 mm, motor 770.00 steps, wear_spreading 0.50'
    """
    return ", ".join(f"{n} {v:.2f}" + (f" {CRITERION_UNITS[n]}" if n in CRITERION_UNITS
                                        else "") for n, v in criteria.items())


def path_text(path: Sequence[int], limit: int = PATH_TEXT_POINTS) -> str:
    """A path's indices, or, beyond ``limit`` points, its first and last five and the
    count (the whole path is in ``--json``).

    Examples
    --------
    >>> path_text([50, 72, 79])
    '50 72 79 (3 points)'
    >>> path_text(list(range(30)))
    '0 1 2 3 4 ... 25 26 27 28 29 (30 points; all of them with --json)'
    """
    if len(path) <= limit:
        return f"{' '.join(map(str, path))} ({len(path)} points)"
    return (f"{' '.join(map(str, path[:5]))} ... {' '.join(map(str, path[-5:]))} "
            f"({len(path)} points; all of them with --json)")


def milliseconds(seconds: float) -> str:
    """A duration for text: ``0.52 ms``, ``1182 ms``, ``12.3 s``.

    Examples
    --------
    >>> milliseconds(0.000524), milliseconds(1.18256), milliseconds(12.34)
    ('0.52 ms', '1183 ms', '12.3 s')
    """
    if seconds >= 10:
        return f"{seconds:.1f} s"
    return f"{seconds * 1000:.0f} ms" if seconds >= 0.1 else f"{seconds * 1000:.2f} ms"


def yes_no(flag: object) -> str:
    """``yes`` / ``no`` for a flag in text (not Python's ``True`` / ``None``)."""
    return "yes" if flag else "no"


def text_value(value: Any) -> str:
    """A value in text: ``yes``/``no`` for flags, ``none`` for a missing one, lists as
    their items, dicts as ``key value`` pairs (no Python reprs).

    Examples
    --------
    >>> text_value({"aborted": False, "reason": None, "steps": [[1, 2]]})
    'aborted no; reason none; steps [[1, 2]]'
    """
    if isinstance(value, bool):
        return yes_no(value)
    if value is None:
        return "none"
    if isinstance(value, dict):
        return "; ".join(f"{k} {text_value(v)}" for k, v in value.items()) or "none"
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(text_value(v) for v in value) + "]"
    return str(value)
