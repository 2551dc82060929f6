"""Argument parsing helpers shared by the CLI's commands."""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from typing import Any, NoReturn

import numpy as np

from crplan.decision.ahp import CRITERIA, ahp_weights, matrix_from_judgements, preset_weights
from crplan.errors import ParameterError
from crplan.geometry.environments import Environment
from crplan.geometry.global_environment import COMPOSITIONS, GlobalEnvironment
from crplan.geometry.section import SectionParameters


class OneLineParser(argparse.ArgumentParser):
    """argparse whose errors are one line on stderr and exit code 2."""

    def error(self, message: str) -> NoReturn:
        sys.stderr.write(f"{self.prog}: error: {message}\n")
        sys.exit(2)


def int_list(text: str) -> list[int]:
    try:
        out = [int(x) for x in text.split(",") if x.strip() != ""]
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"{text!r}: expected comma-separated whole numbers, e.g. 50,47") from None
    if not out:
        raise argparse.ArgumentTypeError(f"{text!r}: expected at least one index")
    return out


def float_list(text: str) -> list[float]:
    try:
        out = [float(x) for x in text.split(",")]
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"{text!r}: expected comma-separated numbers, e.g. 100,50,150") from None
    if not all(np.isfinite(out)):
        raise argparse.ArgumentTypeError(f"{text!r}: expected finite numbers")
    return out


def point3(text: str) -> list[float]:
    out = float_list(text)
    if len(out) != 3:
        raise argparse.ArgumentTypeError(f"{text!r}: expected three numbers X,Y,Z in mm")
    return out


def add_environment_args(p: argparse.ArgumentParser, sections: bool = False) -> None:
    p.add_argument("--env", type=int, choices=(1, 2), default=1,
                   help="local environment: 1 = two-stage, 2 = diamond (default 1)")
    p.add_argument("--steps-per-move", type=int, default=70,
                   help="motor steps per activation; motor-range/(2*m) must be whole (default 70)")
    p.add_argument("--motor-range", type=int, default=700,
                   help="steps to pass a half-circle arc (default 700)")
    p.add_argument("--radius", type=float, default=140.0, help="section length R in mm")
    if sections:
        p.add_argument("--sections", type=int, default=2, help="number of sections (default 2)")
        p.add_argument("--composition", choices=COMPOSITIONS, default="translate",
                       help="how sections stack: translate (paper) or rotate")


def environment_from(args: argparse.Namespace) -> Environment:
    from crplan.geometry.cache import load_environment

    return load_environment(
        args.env, SectionParameters(args.radius, args.motor_range, args.steps_per_move))


def global_environment_from(args: argparse.Namespace) -> GlobalEnvironment:
    return GlobalEnvironment.uniform(environment_from(args), args.sections, args.composition)


def add_weight_args(p: argparse.ArgumentParser, required: bool = False) -> None:
    g = p.add_mutually_exclusive_group(required=required)
    g.add_argument("--preset", type=int, help="Table 3 combination 1..15")
    g.add_argument("--weights", type=float_list,
                   help="four weights: distance,motor,mechanical,accuracy")
    g.add_argument("--judgement", action="append", metavar="A:B=V",
                   help="AHP judgement, repeatable (unspecified pairs count as equal)")
    p.add_argument("--allow-inconsistent", action="store_true",
                   help="accept judgements whose consistency ratio exceeds 0.1")


def weights_from(args: argparse.Namespace, default_preset: int = 15) -> list[float]:
    if getattr(args, "weights", None) is not None:
        if len(args.weights) != len(CRITERIA):
            raise ParameterError(f"weights {args.weights}: expected {len(CRITERIA)} numbers for "
                                 f"{','.join(CRITERIA)}")
        if any(w < 0 for w in args.weights):
            raise ParameterError(f"weights {args.weights}: expected numbers >= 0")
        return list(args.weights)
    if getattr(args, "judgement", None):
        m = matrix_from_judgements(args.judgement, CRITERIA, fill_equal=True)
        return [float(w) for w in ahp_weights(
            m, CRITERIA, allow_inconsistent=args.allow_inconsistent).weights]
    preset = args.preset if getattr(args, "preset", None) is not None else default_preset
    return [float(w) for w in preset_weights(preset)]


def emit(data: Any, as_json: bool, text: str | Sequence[str] | None = None) -> None:
    if as_json:
        print(json.dumps(data, indent=2, default=_jsonable))
    elif text is not None:
        print(text if isinstance(text, str) else "\n".join(text))
    else:
        print(json.dumps(data, indent=2, default=_jsonable))


def _jsonable(o: Any) -> Any:
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, (np.integer,)):
        return int(o)
    if isinstance(o, (np.floating,)):
        return float(o)
    raise TypeError(f"not JSON serialisable: {type(o).__name__}")
