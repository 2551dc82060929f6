"""F broken down by criterion (the paper's own extension 3) for Table 4's rows: each
criterion's weighted contribution, from the raw values the planners' objective gave
(:func:`crplan.experiments.paper.fitness_parts`), per profile, robot, combination and
planner (A*; the GA as the mean over seeds)."""

from __future__ import annotations

from typing import Any

import numpy as np

#: The parts of F beyond the criteria, in the order the table shows them.
EXTRA_PARTS = ("robot constant", "invalid-step penalty")


def breakdown_rows(raw: list[dict[str, Any]], profile: str) -> list[dict[str, Any]]:
    """One row per Table 4 row and planner: every part of F and F itself (the GA's
    parts and F are means over its seeds, so they still sum to its mean F)."""
    rows = []
    for r in raw:
        key = {"profile": profile, "environment": r["environment"],
               "sections": r["sections"], "combination": r["combination"]}
        for planner, parts in (("astar", [r["astar_parts"]]), ("ga", r["ga_parts"])):
            names = list(parts[0])
            rows.append({**key, "planner": planner,
                         **{n: float(np.mean([p[n] for p in parts])) for n in names}})
    return rows


def criterion_names(rows: list[dict[str, Any]]) -> list[str]:
    """The criteria of a breakdown table, in F's order (the columns before the extras)."""
    fixed = {"profile", "environment", "sections", "combination", "planner", "F",
             *EXTRA_PARTS}
    return [k for k in rows[0] if k not in fixed] if rows else []


def breakdown_summary(rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Per profile, robot and planner: each part's mean share of F (per cent)."""
    out = []
    names = criterion_names(rows) + list(EXTRA_PARTS)
    groups = sorted({(r["profile"], r["environment"], r["sections"], r["planner"])
                     for r in rows}, key=str)
    for prof, e, s, planner in groups:
        sel = [r for r in rows if (r["profile"], r["environment"], r["sections"],
                                   r["planner"]) == (prof, e, s, planner)]
        out.append({"profile": prof, "environment": e, "sections": s, "planner": planner,
                    **{f"{n} %": 100.0 * float(np.mean([r[n] / r["F"] for r in sel
                                                         if r["F"] > 0]))
                       for n in names}})
    return out
