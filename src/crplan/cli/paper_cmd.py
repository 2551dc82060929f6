"""``crplan paper``: the paper's own numbers (``replay``: its published paths under a
criteria profile, beside its Table 4)."""

from __future__ import annotations

import argparse

from crplan.cli.common import emit, yes_no


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "paper", help="the paper's own numbers: replay its published paths",
        description="Work on the paper's published data (Table 4, the appendix's paths).")
    psub = p.add_subparsers(dest="paper_command", required=True, metavar="SUBCOMMAND")
    r = psub.add_parser(
        "replay", help="F of every published path under a criteria profile, beside Table 4",
        description="For every Table 4 row (environment, sections, combination, GA and "
        "A*), F of the appendix's published path under a criteria profile, the paper's F "
        "and the relative error. 'paper' is the paper's criteria as decoded (docs/"
        "decisions.md), 'default' crplan's own with no wear.")
    r.add_argument("--profile", default="paper", metavar="NAME",
                   help="criteria profile: paper (default) or default")
    r.add_argument("--json", action="store_true")
    r.set_defaults(func=cmd_replay)


def cmd_replay(args: argparse.Namespace) -> int:
    from crplan.app.tables import format_table
    from crplan.decision.profiles import get_profile
    from crplan.experiments.paper import replay_table4

    get_profile(args.profile)  # a bad name: one line, exit 2
    result = replay_table4(args.profile)
    s = result["summary"]
    tol = result["tolerance"]
    lines = [f"profile {result['profile']}: {result['description']}",
             f"A* rows within {tol:.0%}: {s['astar']['within']} of {s['astar']['rows']} "
             f"(worst {s['astar']['worst']:.4%})",
             f"GA rows with a valid path within {tol:.0%}: {s['ga_valid']['within']} of "
             f"{s['ga_valid']['rows']} (worst {s['ga_valid']['worst']:.4%})"]
    if "ga_tested" in s:
        lines.append(f"  of which tests of the fitted counts: {s['ga_tested']['within']} of "
                     f"{s['ga_tested']['rows']}; counts fitted on A* rows only: "
                     f"{s['ga_valid_held_out']['within']} of {s['ga_valid_held_out']['rows']}")
    lines.append(f"invalid published paths: {len(s['invalid_paths'])}")
    cols = ("environment", "sections", "combination", "planner", "paper_fitness",
            "replayed_fitness", "relative_error", "path_valid")
    lines += ["", format_table([{k: yes_no(row[k]) if isinstance(row[k], bool) else row[k]
                                 for k in cols} for row in result["rows"]])]
    emit(result, args.json, lines)
    return 0
