"""The report's physical-model section (issue 27): how far the paper's rigid-rod tip and
the constant-curvature arc lie from the Cosserat rod's (SPEC §11) on the prototype, with
and without gravity and a payload, over Environment 1's motor-position pairs.

Computed by :func:`crplan.mechanics.model_error.prototype_model_error` (kept on disk);
``reproduce --quick`` uses the coarse grid of 350 steps a move (9 grid points), the full
run the paper's 70 (121 grid points, 242 motor-position pairs).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

#: Steps per move of the model-error grid: the full run's and ``--quick``'s.
FULL_STEPS, QUICK_STEPS = 70, 350


def model_error(quick: bool) -> dict[str, Any]:
    """The prototype's model-error result (:func:`prototype_model_error`)."""
    from crplan.mechanics.model_error import prototype_model_error

    return prototype_model_error(steps_per_move=QUICK_STEPS if quick else FULL_STEPS)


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
