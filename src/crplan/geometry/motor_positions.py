"""A section's motor positions (steps) at its stops, and its stops at motor positions.

Plain numpy over the workspace's :meth:`~crplan.geometry.workspace.Environment.
motor_position_tables`, apart from :mod:`crplan.geometry.body` (the whole body among
obstacles, compiled with numba at import): a plan's ``motor_steps`` and ``--start-steps``
need these, and a plan without a scene must not pay for numba's import.

Examples
--------
>>> from crplan.geometry.environments import build_environment
>>> env = build_environment(2)
>>> path_motor_steps(env, [30, 31])
[[0, 0], [70, 0]]
>>> [int(i) for i in stops_of_steps(env, [[70, 0]])]
[31]
"""

from __future__ import annotations

from typing import Any

import numpy as np

from crplan.errors import ParameterError
from crplan.geometry.workspace import NO_POSITION, Environment


def stops_of_steps(env: Environment, steps: Any) -> np.ndarray:
    """The stops of ``env`` at motor positions ``steps`` (S, 2), one per section, which
    must be on the workspace's grid; a :class:`ParameterError` names the first that is
    not. Where a workspace reaches different points at the same motor positions by
    different motor orders (Environment 1's two families), the first table's point is
    taken: give such configurations as indices."""
    s = np.asarray(steps, dtype=float).reshape(-1, 2)
    out = np.empty(len(s), dtype=np.int64)
    tables = env.motor_position_tables()
    for k in range(len(s)):
        hit = -1
        for table in tables:
            found = np.flatnonzero((table == s[k]).all(axis=1))
            if found.size:
                hit = int(found[0])
                break
        if hit < 0:
            m = env.section.steps_per_move
            raise ParameterError(
                f"section {k + 1} motor steps {[float(v) for v in s[k]]}: not a stop of "
                f"Environment {env.kind} at steps_per_move {m} (accepted: multiples of {m} "
                f"within +-{env.section.motor_range // 2} that the workspace reaches)")
        out[k] = hit
    return out


def path_motor_steps(env: Environment, path: Any) -> list[list[int]]:
    """Motor positions (steps) ``[s1, s2]`` at each point of a section's ``path``: where
    a point has several (Environment 1's two families), the one nearest (fewest steps)
    to the previous point's, so that each move turns one motor."""
    tables = env.motor_position_tables()
    out: list[list[int]] = []
    prev: np.ndarray | None = None
    for i in path:
        cands = [t[int(i)] for t in tables if (t[int(i)] != NO_POSITION).all()]
        if not cands:
            out.append([])
            continue
        pick = cands[0] if prev is None else min(
            cands, key=lambda c: int(np.abs(c.astype(np.int64) - prev).sum()))
        prev = pick.astype(np.int64)
        out.append([int(v) for v in pick])
    return out


def stop_steps(env: Environment) -> np.ndarray:
    """Every stop's motor positions (steps) from the first table that has it (NaN where
    none does)."""
    out = np.full((env.n_points, 2), np.nan)
    for table in reversed(env.motor_position_tables()):
        present = (table != NO_POSITION).all(axis=1)
        out[present] = table[present]
    return out


__all__ = ["path_motor_steps", "stop_steps", "stops_of_steps"]
