"""The ``mechanics`` bench suite: the Cosserat-rod model's solve times and the
prototype's model-error table (:func:`crplan.mechanics.model_error.prototype_model_error`).

Timings (median over ``repeats``, compiled first): tdcr-modeling's example robot under
SPEC §11's published load, from the straight rod and continuing from its own last
solution; the prototype under displacement control (motor 1 at 350 steps, with and
without gravity), from the straight rod. tdcr-modeling's own time on the same cases is
measured by ``benchmarks/mechanics_reference.py`` (it needs the C++ reference built).
"""

from __future__ import annotations

from typing import Any

from crplan.experiments.bench import median_time


def suite_mechanics(repeats: int = 20, steps_per_move: int = 70) -> list[dict[str, Any]]:
    """Timing rows (suite ``mechanics``) and the model-error rows (suite ``mechanics
    model error``, mm)."""
    from crplan.mechanics.cosserat import CosseratModel
    from crplan.mechanics.model import Loads
    from crplan.mechanics.model_error import prototype_model_error
    from crplan.mechanics.robot import load_robot

    example = load_robot("tdcr-example")
    model = CosseratModel(example)
    published = Loads.of(example, [4, 0, 0, 0, 2, 0])
    model.solve(published)  # compiled (or loaded from the cache) before timing

    def cold() -> None:
        model.reset()
        model.solve(published)

    rows = [{"suite": "mechanics", "case": "tdcr-example, 4 N + 2 N, from straight",
             "median_ms": 1e3 * median_time(cold, repeats)},
            {"suite": "mechanics", "case": "tdcr-example, 4 N + 2 N, continued",
             "median_ms": 1e3 * median_time(lambda: model.solve(published), repeats)}]
    prototype = load_robot("prototype")
    for gravity in (False, True):
        proto = CosseratModel(prototype)
        loads = Loads.of(prototype, gravity=gravity)

        def steps(proto: CosseratModel = proto, loads: Loads = loads) -> None:
            proto.reset()
            proto.solve_steps([350, 0, 0, 0], loads)

        rows.append({"suite": "mechanics",
                     "case": f"prototype, motor 1 at 350 steps{', gravity' if gravity else ''}"
                     f", from straight",
                     "median_ms": 1e3 * median_time(steps, max(3, repeats // 4))})
    table = prototype_model_error(steps_per_move=steps_per_move, use_cache=False)
    rows += [{"suite": "mechanics model error", **{k: v for k, v in r.items()
                                                   if k != "to_rigid_max_at_steps"}}
             for r in table["rows"]]
    return rows
