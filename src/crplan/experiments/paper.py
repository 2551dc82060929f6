"""The paper's experiments (§5, SPEC §8), side by side with the published numbers.

Work is split in units that run in parallel processes; every unit seeds its own
``numpy.random.Generator`` from (seed, unit), so the same seeds give the same tables
whatever ``--jobs`` is.
"""

from __future__ import annotations

import csv
import json
import statistics
import time
from dataclasses import dataclass
from importlib import resources
from typing import Any

import numpy as np

from crplan.decision.ahp import preset_weights
from crplan.errors import ParameterError
from crplan.geometry.environments import build_environment
from crplan.geometry.global_environment import GlobalEnvironment
from crplan.geometry.section import SectionParameters
from crplan.planners import make_planner
from crplan.planners.robot_plan import plan_robot

START = (50, 47, 30, 30)
GOAL = (3, 14, 60, 29)
ROBOTS = [(1, 2), (1, 4), (2, 2), (2, 4)]  # (environment, sections)
COMBINATIONS = tuple(range(1, 16))
TOL = 1e-9


@dataclass(frozen=True)
class Settings:
    seeds: tuple[int, ...] = (0, 1, 2, 3, 4)
    tasks: int = 100
    timing_runs: int = 100
    resolutions: tuple[int, ...] = (11, 21, 51, 101)
    resolution_pairs: int = 10
    #: Seeds of Figs. 19-20 under the ``paper`` profile (the first of ``seeds``; fewer, so
    #: that both profiles fit in ``make run``'s time).
    paper_task_seeds: int = 1
    #: Time to maintenance (:mod:`crplan.experiments.resilience`): lifetimes of
    #: ``lifetime compare``'s GA, A* and wear-spreading settings, seeds 0..n-1 (a paired
    #: test needs at least 6 to reach p < 0.05), in these environments, 2 sections,
    #: maintenance at this many traversals of a segment (half the question-1 study's 60,
    #: to fit ``make run``), each stopped there or after ``lifetime_tasks`` tasks.
    lifetime_seeds: int = 8
    lifetime_tasks: int = 2000
    lifetime_segment_limit: int = 30
    #: ... and, apart, at this many steps of the most-used motor (sized so that on
    #: Environment 2 it falls near the segment limit: neither limit always comes first).
    lifetime_motor_limit: int = 40_000
    lifetime_envs: tuple[int, ...] = (1, 2)
    #: The re-run on the constant-curvature workspace (issue 17): Table 4's GA seeds and
    #: Figs. 19-20's seeds (the first of ``seeds``), default profile.
    cc_seeds: int = 3
    #: The physical-model section (issue 27, :mod:`crplan.experiments.mechanics_report`):
    #: the model-error grid's steps per move, and whether the scenes' whole-body plans are
    #: re-checked on the Cosserat backbone.
    mechanics_steps_per_move: int = 70
    mechanics_scenes: bool = True

    @classmethod
    def quick(cls, seeds: int = 2) -> Settings:
        return cls(seeds=tuple(range(seeds)), tasks=10, timing_runs=3, resolutions=(11, 21),
                   resolution_pairs=2, paper_task_seeds=1, lifetime_seeds=2,
                   lifetime_tasks=60, lifetime_segment_limit=8,
                   lifetime_motor_limit=10_000, lifetime_envs=(2,),
                   cc_seeds=1, mechanics_steps_per_move=350, mechanics_scenes=False)


def _rng(seed: int, *key: int | str) -> np.random.Generator:
    """A generator seeded from ``(seed, *key)``; a workspace kind that is a name (``cc``)
    enters as its CRC-32, so integer keys seed exactly as before."""
    import zlib

    return np.random.default_rng([seed, *(k if isinstance(k, int) else
                                          zlib.crc32(str(k).encode()) for k in key)])


#: Workspaces with the paper's point indices (START and GOAL mean its points there).
RIGID_KINDS = (1, 2)


def task_endpoints(env_kind: int | str) -> tuple[tuple[int, ...], tuple[int, ...]]:
    """The Table 4 task's start and goal indices (four sections) in ``env_kind``.

    Environments 1 and 2: the paper's :data:`START` and :data:`GOAL`. Any other workspace
    (the constant-curvature ``cc``): its points at the same motor positions as the
    paper's start and goal points of Environment 1 (the first motor-position pair
    Environment 1 lists for each), so the motors are commanded to the same steps.

    Examples
    --------
    >>> task_endpoints(1) == (START, GOAL)
    True
    """
    if env_kind in RIGID_KINDS:
        return START, GOAL
    rigid = build_environment(1)
    target = build_environment(env_kind)
    steps, points = rigid.motor_pairs()
    own_steps, _ = target.motor_pairs()

    def same_motors(index: int) -> int:
        pair = steps[np.flatnonzero(np.all(points == rigid.points[index], axis=1))[0]]
        match = np.flatnonzero(np.all(own_steps == pair, axis=1))
        if match.size == 0:
            raise ParameterError(f"Environment {env_kind} has no point at motor steps "
                                 f"{pair.tolist()}")
        return int(match[0])

    return (tuple(same_motors(i) for i in START), tuple(same_motors(i) for i in GOAL))


def fitness_parts(result: Any, weights: np.ndarray, constant: float,
                  env: Any) -> dict[str, float]:
    """F of a robot's plan broken down by criterion: each criterion's weighted value
    (its weight times the raw values :class:`~crplan.decision.objective.MultiFitness`
    gave every section), the profile's robot constant, the penalty for steps between
    non-neighbours, and ``F`` itself as the planner reported it (the parts sum to it)."""
    from crplan.decision.objective import DEFAULT_INVALID_STEP_PENALTY

    names = list(result.sections[0].criteria)
    parts = {name: float(weights[k]) * sum(sec.criteria[name] for sec in result.sections)
             for k, name in enumerate(names)}
    invalid = 0
    for sec in result.sections:
        p = np.asarray(sec.path, dtype=np.int64)
        invalid += int((env.edge_ids(p[:-1], p[1:]) < 0).sum()) if p.size > 1 else 0
    parts["robot constant"] = float(constant)
    parts["invalid-step penalty"] = DEFAULT_INVALID_STEP_PENALTY * invalid
    parts["F"] = float(result.fitness) + float(constant)
    return parts


# ---------------------------------------------------------------------------- paper data
def paper_table4() -> dict[tuple[int, int, int], dict[str, float]]:
    text = resources.files("crplan.data").joinpath("table4_fitness.csv").read_text()
    out = {}
    for r in csv.DictReader(text.splitlines()):
        for env in (1, 2):
            out[(env, int(r["sections"]), int(r["combination"]))] = {
                "ga": float(r[f"env{env}_ga"]), "astar": float(r[f"env{env}_astar"])}
    return out


def paper_paths() -> dict[tuple[int, int, int, str], list[list[int]]]:
    d = json.loads(resources.files("crplan.data").joinpath("appendix_paths.json").read_text())
    return {(r["environment"], r["sections"], r["combination"],
             "astar" if r["planner"] == "A*" else "ga"): r["paths"] for r in d["records"]}


def _table5_rows() -> list[tuple[int, int, str, dict[str, str]]]:
    text = resources.files("crplan.data").joinpath("table5_seconds.csv").read_text()
    return [(int(r["environment"]), int(r["sections"]),
             "astar" if r["planner"] == "A*" else "ga", r)
            for r in csv.DictReader(text.splitlines())]


def paper_table5() -> dict[tuple[int, int, str, int], float]:
    """The paper's Table 5 seconds per (environment, sections, planner, combination)."""
    return {(e, s, name, c): float(r[f"c{c}"])
            for e, s, name, r in _table5_rows() for c in COMBINATIONS}


def paper_table5_average() -> dict[tuple[int, int, str], float]:
    """The paper's Table 5 average column per (environment, sections, planner)."""
    return {(e, s, name): float(r["average"]) for e, s, name, r in _table5_rows()}


# ---------------------------------------------------------------------------- units
def unit_table4(env_kind: int, sections: int, seeds: tuple[int, ...],
                profile: str = "default") -> list[dict[str, Any]]:
    """Algorithm 1 for every combination: GA per seed, A*, optimal, relaxed optimal,
    under a criteria profile (``paper``: the paper's decoded criteria and fitted wear,
    F including the profile's robot constant), on the task of :func:`task_endpoints`;
    with A*'s and each GA run's F by criterion (:func:`fitness_parts`)."""
    from crplan.decision.profiles import get_profile

    prof = get_profile(profile)
    env = prof.environment(env_kind)
    g = GlobalEnvironment.uniform(env, sections)
    wear = prof.section_wear(env)
    kw: dict[str, Any] = {"criteria": prof.criteria(),
                          "wear": None if wear is None else [wear] * sections}
    start, goal = (t[:sections] for t in task_endpoints(env_kind))
    rows = []
    for c in COMBINATIONS:
        w = preset_weights(c)
        extra = prof.robot_constant(w)
        det = {name: plan_robot(g, make_planner(name), start, goal, w, seed=0, **kw)
               for name in ("astar", "optimal", "optimal-relaxed")}
        ga = [plan_robot(g, make_planner("ga"), start, goal, w, rng=_rng(s, env_kind,
                                                                         sections, c),
                         seed=s, **kw)
              for s in seeds]
        rows.append({
            "environment": env_kind, "sections": sections, "combination": c,
            "profile": profile,
            "ga": [r.fitness + extra for r in ga], "ga_reached": [r.reached for r in ga],
            "ga_paths": [[sec.path for sec in r.sections] for r in ga],
            "astar": det["astar"].fitness + extra,
            "astar_reached": det["astar"].reached,
            "astar_paths": [sec.path for sec in det["astar"].sections],
            "optimal": det["optimal"].fitness + extra,
            "optimal_relaxed": det["optimal-relaxed"].fitness + extra,
            "astar_parts": fitness_parts(det["astar"], w, extra, env),
            "ga_parts": [fitness_parts(r, w, extra, env) for r in ga],
        })
    return rows


def unit_tasks(env_kind: int, sections: int, combination: int, seed: int, tasks: int,
               profile: str = "default") -> dict[str, Any]:
    """Figs. 19-20: twin robots (GA, A*), same random goal sequence, own wear stores,
    under a criteria profile (``paper``: the decoded criteria at R = 350, f_mech the raw
    counts of each twin's own store, from an empty history; the robot constant is the
    same for both twins and left out). Counts of the outcomes over all tasks, and
    (``*_reached``) over the tasks where both plans reached the goal."""
    from crplan.decision.profiles import get_profile
    from crplan.experiments.simulation import random_goals, run_task, twin_robot

    prof = get_profile(profile)
    w = preset_weights(combination)
    if prof.name == "default":
        twins = {name: twin_robot(env_kind, sections) for name in ("ga", "astar")}
        criteria = None
    else:
        twins = {name: _profile_twin(prof, env_kind, sections) for name in ("ga", "astar")}
        criteria = prof.criteria()
    goals = random_goals(twins["ga"].environment, tasks, _rng(seed, env_kind, sections, 99))
    rng = _rng(seed, env_kind, sections, combination)
    counts = {k + tail: 0 for tail in ("", "_reached")
              for k in ("astar_better", "equal", "ga_better")}
    for goal in goals:
        plans = {name: run_task(robot, make_planner(name), goal, w, rng,
                                criteria=criteria).planned
                 for name, robot in twins.items()}
        d = plans["astar"].fitness - plans["ga"].fitness
        if abs(d) <= TOL * max(1.0, abs(plans["ga"].fitness)):
            outcome = "equal"
        else:
            outcome = "astar_better" if d < 0 else "ga_better"
        counts[outcome] += 1
        if plans["astar"].reached and plans["ga"].reached:
            counts[outcome + "_reached"] += 1
    for robot in twins.values():
        robot.store.close()
    return {"environment": env_kind, "sections": sections, "combination": combination,
            "seed": seed, "profile": profile, **counts}


def _profile_twin(profile: Any, env_kind: int, sections: int) -> Any:
    """A fresh robot of the profile's geometry with its own in-memory wear store."""
    from crplan.robot import Robot
    from crplan.wear.store import MEMORY, WearStore

    store = WearStore.create(MEMORY)
    store.add_robot("robot", profile.environment(env_kind), sections)
    return Robot(store, "robot", motor_states=False)  # the paper's graph, as published


def unit_timing(env_kind: int, sections: int, runs: int) -> list[dict[str, Any]]:
    """Table 5: planning time of ``runs`` plans per planner and combination, after one
    untimed warm-up plan of each (the first call pays for compiled kernels and caches:
    timed, it made one cell 10x the others). Mean, median and the 10th-90th percentile
    spread."""
    g = GlobalEnvironment.uniform(build_environment(env_kind), sections)
    start, goal = START[:sections], GOAL[:sections]
    rows = []
    for name in ("ga", "astar", "optimal"):
        planner = make_planner(name)
        for c in COMBINATIONS:
            w = preset_weights(c)
            plan_robot(g, planner, start, goal, w, seed=runs)  # warm-up, not timed
            times = []
            for k in range(runs):
                t = time.perf_counter()
                plan_robot(g, planner, start, goal, w, seed=k)
                times.append(time.perf_counter() - t)
            p10, p90 = np.percentile(times, [10, 90])
            rows.append({"environment": env_kind, "sections": sections, "planner": name,
                         "combination": c, "seconds": statistics.mean(times),
                         "median_seconds": statistics.median(times),
                         "p10_seconds": float(p10), "p90_seconds": float(p90)})
    return rows


def unit_resolution(env_kind: int, points_per_arc: int, pairs: int) -> list[dict[str, Any]]:
    """Claim (3) beyond the paper's sizes: GA and A* time per section plan."""
    env = build_environment(env_kind, SectionParameters(steps_per_move=700 // (points_per_arc - 1)))
    g = GlobalEnvironment.uniform(env, 1)
    rng = _rng(points_per_arc, env_kind)
    pts = [(int(rng.integers(env.n_points)), int(rng.integers(env.n_points)))
           for _ in range(pairs)]
    rows = []
    for name in ("ga", "astar", "optimal"):
        planner = make_planner(name)
        times = []
        for k, (s, gl) in enumerate(pts):
            t = time.perf_counter()
            plan_robot(g, planner, [s], [gl], preset_weights(15), seed=k)
            times.append(time.perf_counter() - t)
        rows.append({"environment": env_kind, "points_per_arc": points_per_arc,
                     "points": env.n_points, "planner": name,
                     "seconds": statistics.median(times)})
    return rows


# ---------------------------------------------------------------------------- replay
#: A replayed F within this relative error of the paper's counts as reproduced.
REPLAY_TOLERANCE = 0.01


def replay_table4(profile_name: str = "paper") -> dict[str, Any]:
    """F of every published path (Table 4 row) under a criteria profile, beside the
    paper's F.

    Each row: environment, sections, combination, planner (``ga``/``astar``), the
    paper's F, the replayed F (the sum of the sections' F by
    :class:`~crplan.decision.objective.MultiFitness` plus the profile's robot
    constant), the relative error, whether the published path is valid step by step
    and reaches every section's goal. Under ``paper`` also ``held_out_fitness``: F with
    the segment counts fitted on the A* rows only, so that a GA row's value there is a
    prediction, not a fit; and ``tested``: whether the row's F tests the fitted
    segment counts (its path's sums are fixed by other rows) rather than fixing them.

    Examples
    --------
    >>> r = replay_table4("paper")
    >>> r["summary"]["astar"]["within"], r["summary"]["astar"]["rows"]
    (60, 60)
    """
    from dataclasses import replace

    from crplan.decision.profiles import get_profile, paper_row_is_test

    profile = get_profile(profile_name)
    variants = {"replayed_fitness": profile}
    if profile.segment_wear != "none":
        variants["held_out_fitness"] = replace(profile, fit_planners=("astar",))
    weights = {c: preset_weights(c) for c in COMBINATIONS}
    paper4 = paper_table4()
    rows = []
    for (e, s, c, planner), paths in sorted(paper_paths().items()):
        w = weights[c]
        row: dict[str, Any] = {"environment": e, "sections": s, "combination": c,
                               "planner": planner,
                               "paper_fitness": paper4[(e, s, c)][planner]}
        for field, prof in variants.items():
            f, valid = _replay_path(prof, e, paths, w)
            row[field] = f
            row["path_valid"] = valid
        row["relative_error"] = abs(row["replayed_fitness"] - row["paper_fitness"]) / abs(
            row["paper_fitness"])
        if "held_out_fitness" in row:
            row["held_out_relative_error"] = abs(
                row["held_out_fitness"] - row["paper_fitness"]) / abs(row["paper_fitness"])
        row["reached"] = all(p[-1] == GOAL[k] for k, p in enumerate(paths))
        if profile.segment_wear != "none":
            row["tested"] = paper_row_is_test(e, (e, s, c, planner))
        rows.append(row)
    return {"profile": profile.name, "description": profile.description,
            "tolerance": REPLAY_TOLERANCE, "rows": rows, "summary": replay_summary(rows)}


def _replay_path(profile: Any, env_kind: int, paths: list[list[int]], w: np.ndarray
                 ) -> tuple[float, bool]:
    from crplan.decision.objective import MultiFitness

    env = profile.environment(env_kind)
    wear = profile.section_wear(env)
    total, valid = profile.robot_constant(w), True
    for k, path in enumerate(paths):
        ev = MultiFitness(env, w, env.points[GOAL[k]], wear=wear,
                          criteria=profile.criteria()).evaluate(path)
        total += ev.fitness
        valid &= ev.valid
    return float(total), bool(valid)


def replay_summary(rows: list[dict[str, Any]]) -> dict[str, Any]:
    """Rows within :data:`REPLAY_TOLERANCE` per planner (GA: valid paths only) and per
    environment, sections and planner; the worst errors."""
    def count(sel: list[dict[str, Any]], key: str = "relative_error") -> dict[str, Any]:
        errs = [r[key] for r in sel if key in r]
        return {"rows": len(sel), "within": sum(x <= REPLAY_TOLERANCE for x in errs),
                "worst": max(errs) if errs else None}

    valid = [r for r in rows if r["path_valid"]]
    out: dict[str, Any] = {
        "astar": count([r for r in valid if r["planner"] == "astar"]),
        "ga_valid": count([r for r in valid if r["planner"] == "ga"]),
        "invalid_paths": [{k: r[k] for k in ("environment", "sections", "combination",
                                              "planner")} for r in rows
                          if not r["path_valid"]],
        "by_group": [],
    }
    if any("tested" in r for r in rows):
        for planner in ("astar", "ga"):
            out[f"{planner}_tested"] = count([r for r in valid if r["planner"] == planner
                                              and r["tested"]])
    if any("held_out_relative_error" in r for r in rows):
        out["ga_valid_held_out"] = count([r for r in valid if r["planner"] == "ga"],
                                         "held_out_relative_error")
    for e, s in ROBOTS:
        for planner in ("astar", "ga"):
            sel = [r for r in valid if (r["environment"], r["sections"], r["planner"])
                   == (e, s, planner)]
            out["by_group"].append({"environment": e, "sections": s, "planner": planner,
                                    **count(sel)})
    worst = sorted(valid, key=lambda r: -r["relative_error"])[:5]
    out["worst"] = [{k: r[k] for k in ("environment", "sections", "combination", "planner",
                                        "paper_fitness", "replayed_fitness",
                                        "relative_error")} for r in worst]
    return out


# ---------------------------------------------------------------------------- statistics
def sign_test(wins: int, losses: int) -> float:
    """Two-sided exact sign test: the p-value of ``wins`` against ``losses`` (ties
    dropped) under "either is equally likely" (a binomial test at 1/2).

    Examples
    --------
    >>> round(sign_test(9, 1), 4)
    0.0215
    """
    import math

    n = wins + losses
    if n == 0:
        return 1.0
    k = min(wins, losses)
    tail = sum(math.comb(n, i) for i in range(k + 1))
    # integer true division: exact and correctly rounded for any n (2.0 ** n overflows)
    return min(1.0, (2 * tail) / (1 << n)) if wins != losses else 1.0


def bootstrap_interval(values: list[float] | np.ndarray, rng: np.random.Generator,
                       resamples: int = 2000, level: float = 0.95) -> tuple[float, float]:
    """Percentile bootstrap interval of the mean of ``values`` (e.g. over seeds).

    Examples
    --------
    >>> lo, hi = bootstrap_interval([1.0, 2.0, 3.0, 4.0], np.random.default_rng(0))
    >>> 1.0 <= lo <= 2.5 <= hi <= 4.0
    True
    """
    x = np.asarray(values, dtype=float)
    if x.size < 2 or np.all(x == x[0]):
        return float(x.mean()), float(x.mean())
    means = x[rng.integers(0, x.size, size=(resamples, x.size))].mean(axis=1)
    alpha = (1.0 - level) / 2.0
    lo, hi = np.quantile(means, [alpha, 1.0 - alpha])
    return float(lo), float(hi)
