"""``crplan ahp``: criteria weights from pairwise judgements."""

from __future__ import annotations

import argparse

from crplan.cli.common import emit
from crplan.decision.names import DEFAULT_CRITERIA as CRITERIA


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "ahp", help="AHP weights, lambda_max, CI and CR",
        description="Weights by the Analytic Hierarchy Process. Saaty's random index "
        "0, 0, 0.58, 0.90, 1.12, 1.24, 1.32, 1.41, 1.45, 1.49 (n = 1..10); CR > 0.1 is an "
        "error unless --allow-inconsistent.")
    g = p.add_mutually_exclusive_group(required=True)
    g.add_argument("--matrix", help='rows separated by ";", e.g. "1,3,5;1/3,1,9;1/5,1/9,1"')
    g.add_argument("--judgement", action="append", metavar="A:B=V",
                   help="A is V times as important as B; repeatable")
    g.add_argument("--preset", type=int, help="Table 3 combination 1..15")
    p.add_argument("--criteria", help=f"criteria names (default {','.join(CRITERIA)}; "
                   "for --matrix, default c1..cn)")
    p.add_argument("--fill-equal", action="store_true",
                   help="with --judgement: pairs not given count as equal (1)")
    p.add_argument("--method", choices=("eigenvector", "geometric_mean"), default="eigenvector")
    p.add_argument("--allow-inconsistent", action="store_true",
                   help="report an inconsistent matrix instead of failing")
    p.add_argument("--allow-outside-scale", action="store_true",
                   help="accept entries outside Saaty's 1/9..9")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=cmd_ahp)


def cmd_ahp(args: argparse.Namespace) -> int:
    import numpy as np

    from crplan.app.weights import ahp_from_judgements, parse_matrix
    from crplan.decision.ahp import ahp_weights, check_criteria_names, preset_weights
    from crplan.errors import AHPError

    if args.preset is not None:
        w = preset_weights(args.preset)
        data = {"criteria": list(CRITERIA), "weights": [float(x) for x in w],
                "lambda_max": None, "ci": None, "cr": None, "consistent": True,
                "preset": args.preset}
        emit(data, args.json, ", ".join(f"{c} {x:.3f}" for c, x in zip(CRITERIA, w)))
        return 0
    options = {"method": args.method, "allow_inconsistent": args.allow_inconsistent,
               "allow_outside_scale": args.allow_outside_scale}
    if args.matrix is not None:
        a = np.array(parse_matrix(args.matrix), dtype=float)
        crit = ([c.strip() for c in args.criteria.split(",")] if args.criteria else (
            list(CRITERIA) if a.shape[0] == len(CRITERIA)
            else [f"c{i + 1}" for i in range(a.shape[0])]))
        if len(crit) != a.shape[0] or len(set(crit)) != len(crit) or not all(crit):
            raise AHPError(f"criteria {crit}: expected {a.shape[0]} distinct names, one per "
                           f"matrix row")
        r = ahp_weights(a, crit, **options)
    else:
        crit = args.criteria.split(",") if args.criteria else list(CRITERIA)
        check_criteria_names(crit, CRITERIA if not args.criteria else None)
        r = ahp_from_judgements(args.judgement, crit, fill_equal=args.fill_equal, **options)
    text = [", ".join(f"{c} {w:.3f}" for c, w in zip(r.criteria, r.weights)),
            f"lambda_max {r.lambda_max:.4f}, CI {r.ci:.4f}, CR {r.cr:.4f} "
            f"({'consistent' if r.consistent else 'INCONSISTENT'})"]
    emit(r.as_dict(), args.json, text)
    return 0
