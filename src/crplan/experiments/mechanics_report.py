"""The report's physical-model section (issue 27): how far the paper's rigid-rod tip and
the constant-curvature arc lie from the Cosserat rod's (SPEC §11) on the prototype, with
and without gravity and a payload, over Environment 1's motor-position pairs.

Computed by :func:`crplan.mechanics.model_error.prototype_model_error` (kept on disk);
``reproduce --quick`` uses the coarse grid of 350 steps a move (9 grid points,
``Settings.mechanics_steps_per_move``), the full run the paper's 70 (121 grid points,
242 motor-position pairs).

The full run also re-checks the whole-body plans of ``scenes/`` on the Cosserat backbone
(:func:`crplan.experiments.mechanics_scenes.plans_on_cosserat`, gravity on), planned with
the scenes' body radius and with each margin of ``SCENE_MARGINS_MM`` added to it;
``--quick`` leaves it out (``Settings.mechanics_scenes``): it plans the five scenes at 70
steps a move at each margin, 10 plans.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

#: Steps per move of the model-error grid (the paper's) and of the scenes' plans.
FULL_STEPS = 70
#: Body-radius margins (mm) the scenes' plans are re-planned with: none, and the
#: smallest that docs/decisions.md measured to clear every plan on the Cosserat backbone.
SCENE_MARGINS_MM = (0.0, 1.0)


def model_error(steps_per_move: int = FULL_STEPS) -> dict[str, Any]:
    """The prototype's model-error result (:func:`prototype_model_error`)."""
    from crplan.mechanics.model_error import prototype_model_error

    return prototype_model_error(steps_per_move=steps_per_move)


def rows(result: dict[str, Any]) -> list[dict[str, Any]]:
    """The table's rows (mm), one per model variant."""
    keep = ("model", "gravity", "payload_g", "to_rigid_mean_mm", "to_rigid_max_mm",
            "to_rigid_max_at_steps", "to_arc_mean_mm", "to_arc_max_mm",
            "robot_tip_drop_mean_mm", "robot_tip_drop_max_mm", "not_converged")
    return [{k: r[k] for k in keep if k in r} for r in result["rows"]]


def write(out: Path, result: dict[str, Any]) -> list[tuple[str, ...]]:
    """``model_error.csv`` and ``model_error.png`` into ``out``; the report's blocks."""
    import csv

    from crplan.plots.mechanics import plot_model_error

    table = rows(result)
    with open(out / "model_error.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(table[0]))
        w.writeheader()
        w.writerows(table)
    plot_model_error(result, out / "model_error.png")
    cosserat = [r for r in table if str(r["model"]).startswith("cosserat")]
    worst = max(cosserat, key=lambda r: float(r["to_arc_max_mm"]))
    rigid = table[0]
    closer = ("the arc, not the rigid rod," if all(
        float(r["to_arc_mean_mm"]) < float(r["to_rigid_mean_mm"]) for r in cosserat)
        else "not always the arc")
    base = float(cosserat[0]["to_arc_mean_mm"])
    shift = max(abs(float(r["to_arc_mean_mm"]) - base) for r in cosserat)
    return [
        ("h2", "The physical model: the Cosserat rod against the paper's geometry (issue 27)"),
        ("p", f"The prototype's description (crplan --robot prototype; its assumed "
              f"backbone material, disk mass and shaft radius are stated in it and in "
              f"docs/decisions.md) under the Cosserat-rod model of Rucker and Webster, "
              f"displacement-controlled as the motors are, against the paper's rigid rod "
              f"and the constant-curvature arc, over {result['rigid_pairs']} motor-"
              f"position pairs of section 1 (steps per move {result['steps_per_move']}). "
              f"The rigid rod's tip is {rigid['to_rigid_mean_mm']:.1f} mm from the arc's "
              f"on average ({rigid['to_rigid_max_mm']:.1f} mm at most); the Cosserat "
              f"rod's is within {float(worst['to_arc_max_mm']):.2f} mm of the arc's in "
              f"every variant ({worst['model']} the farthest), so {closer} is the model "
              f"nearest the rod under these assumptions; gravity and the payloads change "
              f"its mean distance to the arc by at most {shift:.2f} mm (the tendons, taken "
              f"inextensible, hold each section's bend). Solves that did not converge: "
              f"{sum(int(r['not_converged']) for r in table)}."),
        ("table", table),
        ("img", str(out / "model_error.png"), "The tip under each model"),
    ]


def scenes_on_cosserat() -> list[dict[str, Any]]:
    """Every scene's plan re-checked on the Cosserat backbone, with gravity, at each
    margin of ``SCENE_MARGINS_MM`` (rows of :func:`plans_on_cosserat`)."""
    from crplan.experiments.mechanics_scenes import plans_on_cosserat

    return [row for margin in SCENE_MARGINS_MM
            for row in plans_on_cosserat(steps_per_move=FULL_STEPS, gravity=True,
                                         margin_mm=margin)]


def _margin_verdict(rows: list[dict[str, Any]]) -> str:
    """Which scenes collide on the Cosserat backbone at each margin, and the smallest
    margin (of those tried) at which none does."""
    parts, clear_at = [], None
    for margin in sorted({float(r["margin_mm"]) for r in rows}):
        at = [r for r in rows if float(r["margin_mm"]) == margin]
        hit = [str(r["scene"]).removesuffix(".json") for r in at
               if r["no_path"] or not r["collision_free_on_cosserat"]]
        parts.append(f"with a {margin:g} mm margin "
                     + (f"{len(hit)} of {len(at)} plans collide or find no path "
                        f"({', '.join(hit)})" if hit else f"all {len(at)} plans stay clear"))
        if not hit and clear_at is None:
            clear_at = margin
    tail = (f"every plan is collision-free under the Cosserat rod from a {clear_at:g} mm "
            f"margin on (of the margins tried)" if clear_at is not None else
            "no margin tried makes every plan collision-free under the Cosserat rod")
    return "; ".join(parts) + f": {tail}."


def write_scenes(out: Path, rows: list[dict[str, Any]]) -> list[tuple[str, ...]]:
    """``cosserat_scenes.csv`` into ``out``; the report's blocks (verdict from the rows)."""
    import csv

    cols: list[str] = []
    for r in rows:
        cols += [k for k in r if k not in cols]
    with open(out / "cosserat_scenes.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=cols)
        w.writeheader()
        w.writerows(rows)
    planned = [r for r in rows if not r["no_path"]]
    deviation = max((float(r["largest_backbone_deviation_mm"]) for r in planned), default=0.0)
    failed = sum(int(r["not_converged"]) for r in planned)
    keep = ("scene", "margin_mm", "plan_clearance_mm", "arc_clearance_mm",
            "cosserat_clearance_mm", "largest_backbone_deviation_mm",
            "collision_free_on_cosserat", "no_path")
    return [
        ("h3", "Whole-body plans among the scenes, re-checked on the Cosserat backbone"),
        ("p", f"Each problem of scenes/problems.json planned by optimal on the arcs "
              f"({FULL_STEPS} steps a move), then every stop and the middle of every move "
              f"solved under the Cosserat rod (prototype, gravity) and its clearance measured "
              f"with the scene's body radius (mm): {_margin_verdict(rows)} The two backbones "
              f"lie at most {deviation:.2f} mm apart at the same arc length over these plans. "
              f"Solves that did not converge: {failed}."),
        ("table", [{k: r.get(k) for k in keep} for r in rows]),
    ]
