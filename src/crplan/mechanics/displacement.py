"""Displacement control (what the prototype's motors do, paper Fig. 3): motor steps ->
each tendon's displacement -> the tensions that give those displacements -> the shape.

A motor pair ``[a, b]`` of the description turns ``s`` steps into a shortening
``delta = shaft_radius * 2 pi s / steps_per_revolution`` of tendon ``a`` and a
lengthening of tendon ``b`` by as much. A displacement is of the tendon's path over its
own section (the controller makes up for the lower sections' bending, so that sections
are independent as in the paper's models; docs/decisions.md).

The tensions solve a complementarity problem: tendon ``i`` of section ``k`` (length
``L_k``, compliance ``c`` = 1 / the description's ``tendon_stiffness_n_per_mm``, 0 if
none) has the slack ``g_i = (L_k - delta_i + c tau_i) - l_i(tau)`` between its own
length and the length ``l_i`` of its path in the model's shape; ``tau_i >= 0``, ``g_i >=
0`` and ``tau_i g_i = 0`` (a slack tendon carries no force, a taut one is exactly as long
as its path). Semismooth Newton on ``min(tau_i, w_i g_i) = 0`` (``w_i = E I / (|r_i|^2
L_k)``, the tendon's bending stiffness in N/mm), its Jacobian by finite differences of
the model's solves (each continues from the last), backtracking on the residual.
"""

from __future__ import annotations

import math
import time
from typing import TYPE_CHECKING, Any

import numpy as np

from crplan.errors import ParameterError
from crplan.mechanics.robot import RobotDescription

if TYPE_CHECKING:
    from crplan.mechanics.model import Loads, MechanicsModel, Solution

#: The outer solve stops when every tendon's complementarity error is below this (mm).
LENGTH_TOLERANCE_MM = 1e-5
MAX_OUTER_ITERATIONS = 30
#: Starts tried, each from the straight rod, when a solve stalls from the last solution
#: and from the straight rod with the linear guess: that guess with every tendon this
#: much taut (N), so that the active set also starts on the taut side. Found on the
#: prototype with gravity at motors (-140, 140): section 2's tendons the guess leaves
#: slack carry 0.14 N there, and Newton stalled at 4.7e-4 from the slack side.
RETRY_TAUT_N = (1.0, 0.01)


def check_motor_steps(robot: RobotDescription, motor_steps: Any) -> np.ndarray:
    """Motor positions (steps from straight up, one per motor pair), checked against the
    description: count and range."""
    if robot.motors is None:
        raise ParameterError(f"robot {robot.name!r} has no motors in its description; "
                             f"expected tendon forces (--tendon-forces) or a description "
                             f"with 'motors'")
    steps = np.asarray(motor_steps, dtype=float).ravel()
    n = len(robot.motors.pairs)
    if steps.shape != (n,) or not np.all(np.isfinite(steps)):
        raise ParameterError(f"motor steps = {np.ravel(motor_steps).tolist()!r}: expected {n} "
                             f"finite numbers, one per motor of robot {robot.name!r}")
    limit = robot.motors.max_steps
    if np.any(np.abs(steps) > limit):
        raise ParameterError(f"motor steps = {steps.tolist()!r}: expected each within "
                             f"+-{limit} (the motors' range)")
    return steps


def tendon_displacements_mm(robot: RobotDescription, motor_steps: Any) -> np.ndarray:
    """Each tendon's shortening (mm; negative: released) at motor positions
    ``motor_steps``.

    Examples
    --------
    >>> from crplan.mechanics.robot import load_robot
    >>> tendon_displacements_mm(load_robot("prototype"), [350, 0, 0, -175]).round(3).tolist()
    [18.85, -18.85, 0.0, 0.0, 0.0, 0.0, -9.425, 9.425]
    """
    steps = check_motor_steps(robot, motor_steps)
    motors = robot.motors
    assert motors is not None  # checked above
    per_step = motors.shaft_radius_mm * 2.0 * math.pi / motors.steps_per_revolution
    delta = np.zeros(robot.n_tendons)
    for (pulled, released), s in zip(motors.pairs, steps):
        delta[pulled] += per_step * s
        delta[released] -= per_step * s
    return delta + 0.0


def _initial_tensions(robot: RobotDescription, delta: np.ndarray, weight: np.ndarray
                      ) -> np.ndarray:
    """Linear beam theory's guess: a pulled tendon alone bends its section by
    ``delta / |r|``, which takes ``w delta`` of tension."""
    return np.maximum(delta, 0.0) * weight


def solve_displacements(model: MechanicsModel, delta_mm: np.ndarray, loads: Loads,
                        tensions_guess: np.ndarray | None = None) -> Solution:
    """The shape of ``model``'s robot when its tendons are displaced by ``delta_mm``
    (module docstring). ``converged`` is the inner and the outer solve's; ``residual``
    the larger of the inner one and the outer one (mm) over the robot's length. A solve
    that stalls from the model's last solution is tried again from its straight rod
    (``model.reset()``), then from the straight rod with every tendon a little taut
    (``RETRY_TAUT_N``).
    """
    sol = _solve_displacements(model, delta_mm, loads, tensions_guess)
    starts = [tensions_guess] + [_initial_tensions(model.robot, delta_mm, _weights(
        model.robot)) + taut for taut in RETRY_TAUT_N]
    for guess in starts:
        if sol.converged:
            break
        model.reset()
        again = _solve_displacements(model, delta_mm, loads, guess)
        again.seconds += sol.seconds
        again.iterations += sol.iterations
        sol = again
    return sol


def _weights(robot: RobotDescription) -> np.ndarray:
    """Each tendon's bending stiffness ``w_i`` (N/mm; module docstring)."""
    r = robot.tendon_positions_mm()
    lengths = np.array([robot.sections[k].length_mm for k in robot.tendon_section()])
    return robot.bending_stiffness_nmm2 / (np.sum(r * r, axis=1) * lengths)


def _solve_displacements(model: MechanicsModel, delta_mm: np.ndarray, loads: Loads,
                         tensions_guess: np.ndarray | None) -> Solution:
    """One semismooth Newton solve (:func:`solve_displacements`).

    Why this long: one semismooth Newton loop (residual, Jacobian by columns, step,
    backtracking) reads best whole.
    """
    start = time.perf_counter()
    robot = model.robot
    lengths = np.array([robot.sections[k].length_mm for k in robot.tendon_section()])
    weight = _weights(robot)
    stiffness = robot.motors.tendon_stiffness_n_per_mm if robot.motors else None
    compliance = 0.0 if stiffness is None else 1.0 / stiffness
    rest = lengths - np.asarray(delta_mm, dtype=float)

    def residual(tau: np.ndarray) -> tuple[np.ndarray, Solution]:
        sol = model.solve(loads.with_tensions(tau))
        gap = rest + compliance * tau - sol.tendon_lengths_mm
        return np.minimum(tau, weight * gap), sol

    tau = (_initial_tensions(robot, delta_mm, weight) if tensions_guess is None
           else np.maximum(np.asarray(tensions_guess, dtype=float), 0.0))
    phi, sol = residual(tau)
    norm = float(np.max(np.abs(phi) / weight))
    merit = float(np.sum((phi / weight) ** 2))  # smooth where the max-norm has kinks
    iterations = 0
    n = len(tau)
    while (norm > LENGTH_TOLERANCE_MM or not sol.converged) and iterations < MAX_OUTER_ITERATIONS:
        iterations += 1
        h = 1e-4 * max(1.0, float(tau.max()))
        jac = np.zeros((n, n))
        on_tension = tau <= weight * (rest + compliance * tau - sol.tendon_lengths_mm)
        jac[on_tension, on_tension] = 1.0
        if not on_tension.all():
            for j in range(n):
                bumped = tau.copy()
                bumped[j] += h
                g_bumped = (rest + compliance * bumped
                            - model.solve(loads.with_tensions(bumped)).tendon_lengths_mm)
                g_here = rest + compliance * tau - sol.tendon_lengths_mm
                jac[~on_tension, j] = (weight * (g_bumped - g_here) / h)[~on_tension]
        try:
            step = np.linalg.solve(jac, -phi)
        except np.linalg.LinAlgError:
            step = np.linalg.lstsq(jac, -phi, rcond=None)[0]
        lam, accepted = 1.0, False
        for _ in range(20):
            trial = np.maximum(tau + lam * step, 0.0)
            phi_t, sol_t = residual(trial)
            norm_t = float(np.max(np.abs(phi_t) / weight))
            merit_t = float(np.sum((phi_t / weight) ** 2))
            if sol_t.converged and merit_t < merit:
                accepted = True
                break
            lam *= 0.5
        if not accepted:
            sol = model.solve(loads.with_tensions(tau))
            break
        tau, phi, sol, norm, merit = trial, phi_t, sol_t, norm_t, merit_t
    sol.tensions_n = tau.copy()
    sol.converged = bool(sol.converged and norm <= LENGTH_TOLERANCE_MM)
    sol.residual = max(float(sol.residual), norm / robot.total_length_mm)
    sol.iterations = iterations
    sol.seconds = time.perf_counter() - start
    return sol
