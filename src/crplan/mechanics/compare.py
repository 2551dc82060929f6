"""Mechanics models against each other over a section's motor grid (``crplan model
compare``): at every motor-position pair of one section (the others straight), each
model's tip, and the distance of each model's tip from the first model's.

The grid is every motor position from ``-max_steps`` to ``+max_steps`` in
``steps_per_move`` steps for each of the section's motors (11 x 11 for the prototype at
the default 70), visited row by row in a serpentine, so that each solve continues from
its neighbour's solution. Loads (gravity, payload) go to the models that carry them;
``cc`` carries none (its arcs are the loads' absence).
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from crplan.errors import ParameterError
from crplan.mechanics.cache import cached_result
from crplan.mechanics.model import Loads
from crplan.mechanics.models import check_model_names, make_model
from crplan.mechanics.robot import RobotDescription, load_robot


def section_motors(robot: RobotDescription, section: int) -> list[int]:
    """The motors (indices into the description's pairs) whose pulled tendon ends at
    section ``section`` (0-based)."""
    if robot.motors is None:
        raise ParameterError(f"robot {robot.name!r} has no motors: a motor grid needs "
                             f"'motors' in its description")
    if not 0 <= section < len(robot.sections):
        raise ParameterError(f"section {section + 1}: expected 1 to {len(robot.sections)}")
    of = robot.tendon_section()
    return [m for m, (pulled, _) in enumerate(robot.motors.pairs) if of[pulled] == section]


def motor_grid(robot: RobotDescription, section: int = 0, steps_per_move: int = 70
               ) -> np.ndarray:
    """Every motor-position pair of ``section``'s motors, shape (P, motors), serpentine
    (consecutive rows differ by one move of one motor).

    Examples
    --------
    >>> g = motor_grid(load_robot("prototype"))
    >>> g.shape, g[:3, :2].tolist()
    ((121, 4), [[-350, -350], [-350, -280], [-350, -210]])
    """
    motors = section_motors(robot, section)
    assert robot.motors is not None  # section_motors checked
    limit = robot.motors.max_steps
    if steps_per_move < 1 or limit % steps_per_move:
        raise ParameterError(f"steps per move {steps_per_move}: expected a divisor of the "
                             f"motors' range {limit}")
    values = np.arange(-limit, limit + 1, steps_per_move)
    rows: list[list[int]] = [[]]
    for _ in motors:  # serpentine product: the inner motor reverses on every other row
        rows = [r + [int(v)] for k, r in enumerate(rows)
                for v in (values if k % 2 == 0 else values[::-1])]
    out = np.zeros((len(rows), len(robot.motors.pairs)), dtype=np.int64)
    out[:, motors] = np.array(rows, dtype=np.int64).reshape(len(rows), len(motors))
    return out


def compare_models(robot: str | RobotDescription, models: Sequence[str] = ("cosserat", "cc"),
                   gravity: bool = False, payload_g: float = 0.0, section: int = 0,
                   steps_per_move: int = 70, progress: Callable[[int], None] | None = None,
                   use_cache: bool = True) -> dict[str, Any]:
    """Tip distances (mm) of ``models[1:]`` from ``models[0]`` over the motor grid.

    ``progress(1)`` is called after every grid point computed. The result's ``mean_mm``,
    ``max_mm`` and ``where`` (the motor positions of the largest distance) are of the
    second model against the first; ``comparisons`` has every model's. Results are kept
    on disk (:mod:`crplan.mechanics.cache`) unless ``use_cache`` is False.
    """
    robot = load_robot(robot)
    names = check_model_names(models, least=2)
    key = {"robot": dataclasses.asdict(robot), "models": names,
           "params": [make_model(n, robot).get_params() for n in names], "gravity": gravity,
           "payload_g": payload_g, "section": section, "steps_per_move": steps_per_move}
    return cached_result("compare", key, lambda: _compare(robot, names, gravity, payload_g,
                                                          section, steps_per_move, progress),
                         use_cache)


def _compare(robot: RobotDescription, names: list[str], gravity: bool, payload_g: float,
             section: int, steps_per_move: int, progress: Callable[[int], None] | None
             ) -> dict[str, Any]:
    """:func:`compare_models`, computed."""
    solvers = [make_model(name, robot) for name in names]
    loads = Loads.of(robot, gravity=gravity, payload_g=payload_g)
    grid = motor_grid(robot, section, steps_per_move)
    tips = np.zeros((len(names), len(grid), 3))
    converged = np.ones((len(names), len(grid)), dtype=bool)
    seconds = np.zeros(len(names))
    for p, steps in enumerate(grid):
        for k, solver in enumerate(solvers):
            start = time.perf_counter()
            sol = solver.solve_steps(steps, loads if solver.name != "cc" else None)
            seconds[k] += time.perf_counter() - start
            tips[k, p], converged[k, p] = sol.tip_mm, sol.converged
        if progress is not None:
            progress(1)
    comparisons = {}
    for k in range(1, len(names)):
        d = np.linalg.norm(tips[k] - tips[0], axis=1)
        worst = int(np.argmax(d))
        comparisons[names[k]] = {
            "mean_mm": float(d.mean()), "max_mm": float(d.max()),
            "median_mm": float(np.median(d)),
            "where": {"motor_steps": grid[worst].tolist(),
                      f"{names[0]}_tip_mm": tips[0, worst].tolist(),
                      f"{names[k]}_tip_mm": tips[k, worst].tolist()},
            "distances_mm": d.tolist()}
    first = comparisons[names[1]]
    return {"robot": robot.name, "models": names, "against": names[0], "gravity": gravity,
            "payload_g": payload_g, "section": section + 1, "steps_per_move": steps_per_move,
            "pairs": len(grid), "mean_mm": first["mean_mm"], "max_mm": first["max_mm"],
            "where": first["where"], "comparisons": comparisons,
            "not_converged": {n: int((~converged[k]).sum()) for k, n in enumerate(names)},
            "seconds": {n: float(seconds[k]) for k, n in enumerate(names)},
            "motor_steps": grid.tolist(),
            "tips_mm": {n: tips[k].tolist() for k, n in enumerate(names)}}
