"""Criteria profiles: which criteria, in which units, under which wear, by name.

``default`` is crplan's own criteria (SPEC §5): lengths at the prototype's R = 140 mm,
motor damage in motor steps weighted by wear factors, mechanical damage as wear factors
``(T_e + 1) / (T_mean + 1)``, no history unless a wear store gives one.

``paper`` is the criteria the paper's Table 4 was computed with, decoded from its own
numbers (issue 15; the evidence for each constant is in ``docs/decisions.md``, "The
paper's own numbers"):

- ``f_dist`` and ``f_acc``: millimetres at ``R = 350`` (the half motor range in steps,
  used as the radius by the paper's code) -- 2.5x crplan's lengths;
- ``f_mot``: one per move (activation), plus the motors' history, a robot-level
  constant of 6000 moves;
- ``f_mech``: the raw traversal count ``T_e`` of each segment crossed, from one table
  per environment that every section of the 2- and 4-section robots reads (the paper's
  database keyed by segment). The counts are not published: they are fitted to the
  published paths' F (:func:`paper_segment_traversals`), the only free constants.

A profile makes the environments (its radius), the criteria objects and the wear of a
section; :meth:`CriteriaProfile.robot_constant` is what it adds to a robot's F that no
plan can change.
"""

from __future__ import annotations

import csv
import json
from dataclasses import dataclass
from functools import lru_cache
from importlib import resources

import numpy as np

from crplan.decision.criteria import (
    Accuracy,
    Criterion,
    Distance,
    SectionWear,
    make_criteria,
)
from crplan.errors import ParameterError
from crplan.geometry.environments import Environment, build_environment
from crplan.geometry.section import DEFAULT_RADIUS, SectionParameters

#: The paper's radius in its code: half the motor range, 700 / 2 steps read as mm.
PAPER_RADIUS = 350.0
#: The motors' history in the paper's database, in moves, summed over the robot.
PAPER_MOTOR_HISTORY = 6000.0
#: Which published rows fix the paper's segment counts (both planners' valid paths).
PAPER_FIT_PLANNERS: tuple[str, ...] = ("astar", "ga")

START = (50, 47, 30, 30)
GOAL = (3, 14, 60, 29)


class MotorMoves:
    """The paper's ``f_mot`` per section: one per move (``edge_steps / m``), whatever
    the wear (its motors' history enters as a robot-level constant)."""

    name = "motor"

    def edge_costs(self, env: Environment, wear: SectionWear) -> np.ndarray:
        return env.edge_steps / float(env.section.steps_per_move)

    def edge_bound(self, env: Environment, wear: SectionWear) -> tuple[float, float]:
        return 0.0, 1.0 if env.n_edges else 0.0

    def terminal_costs(self, env: Environment, goal_point: np.ndarray,
                       nodes: np.ndarray | None) -> None:
        return None


class SegmentCounts:
    """The paper's ``f_mech``: the raw traversal count of each segment crossed (from
    ``wear.segment_traversals``; 0 without history)."""

    name = "mechanical"

    def edge_costs(self, env: Environment, wear: SectionWear) -> np.ndarray:
        if wear.segment_traversals is None:
            return np.zeros(env.n_edges)
        return np.asarray(wear.segment_traversals, dtype=float)

    def edge_bound(self, env: Environment, wear: SectionWear) -> tuple[float, float]:
        costs = self.edge_costs(env, wear)
        return 0.0, float(costs.min()) if costs.size else 0.0

    def terminal_costs(self, env: Environment, goal_point: np.ndarray,
                       nodes: np.ndarray | None) -> None:
        return None


@dataclass(frozen=True)
class CriteriaProfile:
    """A named set of criteria, units and wear.

    Examples
    --------
    >>> p = get_profile("paper")
    >>> p.radius, [c.name for c in p.criteria()]
    (350.0, ['distance', 'motor', 'mechanical', 'accuracy'])
    """

    name: str
    description: str
    radius: float
    #: Added to the motor criterion once per robot (moves already in the history).
    motor_history: float = 0.0
    #: ``"none"`` or ``"paper"`` (the fitted segment counts).
    segment_wear: str = "none"
    #: Planners whose published rows fix the fitted counts (``segment_wear="paper"``).
    fit_planners: tuple[str, ...] = PAPER_FIT_PLANNERS

    def section_parameters(self, steps_per_move: int = 70) -> SectionParameters:
        return SectionParameters(radius=self.radius, steps_per_move=steps_per_move)

    def environment(self, kind: int | str) -> Environment:
        """The section environment of ``kind`` at the profile's radius (m = 70)."""
        return build_environment(kind, self.section_parameters())

    def criteria(self) -> tuple[Criterion, ...]:
        """The four criteria in Table 3's order."""
        if self.name == "default":
            return make_criteria()
        return (Distance(), MotorMoves(), SegmentCounts(), Accuracy())

    def section_wear(self, env: Environment) -> SectionWear | None:
        """The wear every section of ``env``'s kind reads (``None``: no history)."""
        if self.segment_wear == "none":
            return None
        counts = paper_segment_traversals(env.kind, self.fit_planners)
        if counts.shape != (env.n_edges,):
            raise ParameterError(
                f"profile {self.name!r}: fitted counts cover {counts.size} edges, "
                f"Environment {env.kind} has {env.n_edges} (only m = 70 is fitted)")
        ones = np.ones(env.motors)
        return SectionWear(ones, np.ones(env.n_edges), counts, 1.0)

    def robot_constant(self, weights: np.ndarray | list[float]) -> float:
        """What the profile adds to a robot's F beyond its sections' sum."""
        return float(weights[1]) * self.motor_history


PROFILES: dict[str, CriteriaProfile] = {
    "default": CriteriaProfile(
        "default", "crplan's criteria (SPEC §5): R = 140 mm, motor steps and segment "
        "wear factors, no history", DEFAULT_RADIUS),
    "paper": CriteriaProfile(
        "paper", "the paper's Table 4 criteria as decoded: R = 350, one per move plus a "
        "6000-move motor history, raw segment counts fitted to the published paths",
        PAPER_RADIUS, PAPER_MOTOR_HISTORY, "paper"),
}


def get_profile(name: str) -> CriteriaProfile:
    """A profile by name.

    Examples
    --------
    >>> get_profile("default").radius
    140.0
    """
    if name not in PROFILES:
        raise ParameterError(f"profile {name!r}: expected one of {', '.join(PROFILES)}")
    return PROFILES[name]


# ---------------------------------------------------------------------------- the fit
def _paper_rows() -> list[tuple[int, int, int, str, float, list[list[int]], np.ndarray]]:
    """(environment, sections, combination, planner, F, paths, weights) per published
    row, from the package data."""
    data = resources.files("crplan.data")
    weights = {int(r["combination"]): np.array([float(r[k]) for k in
                                                ("distance", "motor", "mechanical",
                                                 "accuracy")])
               for r in csv.DictReader(data.joinpath("table3_weights.csv")
                                       .read_text().splitlines())}
    fitness = {}
    for r in csv.DictReader(data.joinpath("table4_fitness.csv").read_text().splitlines()):
        for e in (1, 2):
            for planner in ("ga", "astar"):
                fitness[(e, int(r["sections"]), int(r["combination"]), planner)] = float(
                    r[f"env{e}_{planner}"])
    records = json.loads(data.joinpath("appendix_paths.json").read_text())["records"]
    out = []
    for rec in records:
        planner = "astar" if rec["planner"] == "A*" else "ga"
        key = (rec["environment"], rec["sections"], rec["combination"], planner)
        out.append((*key, fitness[key], rec["paths"], weights[rec["combination"]]))
    return out


@dataclass(frozen=True)
class SegmentFit:
    """The fitted segment counts of one environment and how they were fixed."""

    counts: np.ndarray
    #: Uniform history the unidentified directions are pulled toward: sum(m) / moves.
    baseline: float
    #: Free constants the fit rows identify (the rank of their segment matrix).
    rank: int
    #: (environment, sections, combination, planner) of the rows that fixed the counts.
    used: tuple[tuple[int, int, int, str], ...]
    #: Rows left out: no non-negative counts fit them within the tolerance together
    #: with the others (each with its relative F error when fitted alone among them).
    excluded: tuple[tuple[tuple[int, int, int, str], float], ...]


@lru_cache(maxsize=8)
def paper_segment_fit(kind: int | str, planners: tuple[str, ...] = PAPER_FIT_PLANNERS,
                      tolerance: float = 0.01) -> SegmentFit:
    """The segment counts of Environment ``kind`` that reproduce the paper's F.

    For each valid published path of ``planners`` (both robots), the paper's F minus
    the decoded distance, motor and accuracy terms, divided by ``w_mech``, is the sum
    of the counts of the segments it crosses (one row of ``A T = m``). The counts are
    the least-squares solution with ``T >= 0`` nearest to a uniform history
    ``T0 = sum(m) / sum(moves)``: segments no published path crosses keep ``T0``. While
    a row's F is off by more than ``tolerance`` (relative), the worst row is left out
    and the rest fitted again. Only the sums along the published paths are identified
    (``rank`` of them).
    """
    keys, a, m, w_mech, fitness = _fit_system(kind, planners)
    keep = np.ones(len(keys), dtype=bool)
    excluded = []
    while True:
        counts, t0 = _nonnegative_fit(a[keep], m[keep], a.shape[1])
        rel = np.abs(a @ counts - m) * w_mech / np.abs(fitness)
        rel[~keep] = -1.0
        worst = int(np.argmax(rel))
        if rel[worst] <= tolerance or keep.sum() <= 1:
            break
        keep[worst] = False
        excluded.append((keys[worst], float(rel[worst])))
    counts.flags.writeable = False
    return SegmentFit(counts, t0, int(np.linalg.matrix_rank(a[keep])),
                      tuple(k for k, on in zip(keys, keep) if on), tuple(excluded))


def paper_segment_traversals(kind: int | str, planners: tuple[str, ...] = PAPER_FIT_PLANNERS
                             ) -> np.ndarray:
    """The fitted counts (:func:`paper_segment_fit`) of Environment ``kind``."""
    return paper_segment_fit(kind, planners).counts


def _nonnegative_fit(a: np.ndarray, m: np.ndarray, n: int) -> tuple[np.ndarray, float]:
    from scipy.optimize import lsq_linear

    t0 = float(m.sum() / a.sum())
    reg = 1e-3  # pulls unidentified directions toward T0, negligible on the data
    big_a = np.vstack([a, reg * np.eye(n)])
    big_b = np.concatenate([m - a @ np.full(n, t0), np.zeros(n)])
    sol = lsq_linear(big_a, big_b, bounds=(-t0, np.inf), method="bvls")
    return t0 + sol.x, t0


@lru_cache(maxsize=8)
def _fit_system(kind: int | str, planners: tuple[str, ...]) -> tuple[
        list[tuple[int, int, int, str]], np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Per usable row: its key, its segment counts, the f_mech its F implies, its
    ``w_mech`` and its F."""
    from crplan.decision.objective import MultiFitness

    profile = PROFILES["paper"]
    env = profile.environment(kind)
    no_counts = SectionWear(np.ones(env.motors), np.ones(env.n_edges),
                            np.zeros(env.n_edges), 1.0)
    keys, rows, targets, w_mech, fitness = [], [], [], [], []
    for e, sections, c, planner, fit, paths, w in _paper_rows():
        if e != kind or planner not in planners or not w[2] > 0:
            continue
        row = np.zeros(env.n_edges)
        rest = profile.robot_constant(w)
        valid = True
        for k, path in enumerate(paths):
            ev = MultiFitness(env, w, env.points[GOAL[k]], wear=no_counts,
                              criteria=profile.criteria()).evaluate(path)
            valid &= ev.valid
            rest += ev.fitness
            ids = env.edge_ids(np.array(path[:-1]), np.array(path[1:]))
            np.add.at(row, ids[ids >= 0], 1.0)
        if valid:
            keys.append((e, sections, c, planner))
            rows.append(row)
            targets.append((fit - rest) / w[2])
            w_mech.append(w[2])
            fitness.append(fit)
    return keys, np.array(rows), np.array(targets), np.array(w_mech), np.array(fitness)


def paper_fit_rank(kind: int | str, planners: tuple[str, ...] = PAPER_FIT_PLANNERS
                   ) -> tuple[int, int]:
    """(free constants the fit rows identify, rows used) for ``kind``."""
    fit = paper_segment_fit(kind, planners)
    return fit.rank, len(fit.used)


def paper_row_is_test(kind: int | str, key: tuple[int, int, int, str]) -> bool:
    """Whether the published row ``key`` (environment, sections, combination, planner)
    tests the fit rather than fixes it: the segment sums along its path are already
    fixed by the other rows of the fit (same paths under other weights, or sums of
    them). ``False`` for a row whose own F alone fixed its path's counts, and for rows
    outside the fit."""
    fit = paper_segment_fit(kind)
    keys, a, _, _, _ = _fit_system(kind, PAPER_FIT_PLANNERS)
    if key not in keys:
        return False
    used = set(fit.used) - {key}
    others = a[[i for i, k in enumerate(keys) if k in used]]
    row = a[keys.index(key)][None, :]
    if others.size == 0:
        return False
    rank = np.linalg.matrix_rank(others)
    return bool(np.linalg.matrix_rank(np.vstack([others, row])) == rank)


def paper_sum_identified(kind: int | str, paths: list[list[int]]) -> bool:
    """Whether the paper's rows identify the sum of the fitted counts along ``paths``
    (one path per section, valid steps only): its segment incidence lies in the span of
    the rows that fixed the counts, so every count table fitting them gives the path
    the same f_mech. ``False``: the path's f_mech under the ``paper`` profile is the
    fit's choice (pulled toward the uniform history), not the paper's data."""
    env = PROFILES["paper"].environment(kind)
    fit = paper_segment_fit(kind)
    keys, a, _, _, _ = _fit_system(kind, PAPER_FIT_PLANNERS)
    used = a[[i for i, k in enumerate(keys) if k in set(fit.used)]]
    row = np.zeros(env.n_edges)
    for path in paths:
        p = np.asarray(path, dtype=np.int64)
        ids = env.edge_ids(p[:-1], p[1:])
        np.add.at(row, ids[ids >= 0], 1.0)
    rank = np.linalg.matrix_rank(used)
    return bool(np.linalg.matrix_rank(np.vstack([used, row[None, :]])) == rank)
