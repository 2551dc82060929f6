"""Resilience over a robot's life (beyond the paper): simulate long use and measure time
to maintenance.

Random goal sequences as in SPEC §8 (each start the previous goal); every plan is
executed into a wear store and the wear feeds the next plan. Maintenance is due at the
first task after which the most-worn segment has ``segment_limit`` traversals or a
motor has made ``motor_limit`` steps.
"""

from __future__ import annotations

import time
from collections import defaultdict
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any, TypedDict, Unpack

import numpy as np
from scipy.sparse.csgraph import dijkstra

from crplan.decision.criteria import DEFAULT_CRITERIA
from crplan.decision.profiles import PROFILES, get_profile
from crplan.errors import ParameterError
from crplan.experiments.simulation import random_goals, run_task, twin_robot
from crplan.geometry.global_environment import GlobalEnvironment
from crplan.planners import make_planner
from crplan.robot import Robot
from crplan.wear.store import MEMORY


@dataclass(frozen=True)
class Setting:
    """One planner with its weights, parameters and criteria (registry names, one weight
    each), as compared in ``lifetime compare``; ``baseline`` marks the setting the others'
    time to maintenance is compared with."""

    planner: str
    weights: tuple[float, ...]
    label: str = ""
    params: dict[str, Any] = field(default_factory=dict)
    criteria: tuple[str, ...] = DEFAULT_CRITERIA
    baseline: bool = False

    @property
    def name(self) -> str:
        return self.label or f"{self.planner} {','.join(f'{w:g}' for w in self.weights)}"


def gini(values: np.ndarray) -> float:
    """Gini coefficient of non-negative values (0 = even, towards 1 = concentrated).

    Examples
    --------
    >>> gini(np.array([1, 1, 1, 1]))
    0.0
    >>> round(gini(np.array([0, 0, 0, 4])), 3)
    0.75
    """
    v = np.sort(np.asarray(values, dtype=float))
    n = v.size
    if n == 0 or v.sum() == 0:
        return 0.0
    ranks = np.arange(1, n + 1)
    return float((2 * ranks - n - 1) @ v / (n * v.sum()))


class LifetimeOptions(TypedDict, total=False):
    """:func:`simulate`'s options beyond its positional ones (keyword arguments; each
    left out keeps today's behaviour)."""

    #: Stop at the task after which maintenance is due (default ``False``: run all
    #: ``tasks``; the wear metrics are then of the tasks run, ``tasks_run``).
    stop_at_maintenance: bool
    #: Criteria profile (:mod:`crplan.decision.profiles`): ``"default"`` (crplan's
    #: criteria, the setting's own) or ``"paper"`` (the paper's decoded criteria at its
    #: R = 350 mm, f_mech the raw traversal counts of the robot's own store).
    profile: str
    #: The environment's resolution: motor steps per move (default 70, SPEC §1).
    steps_per_move: int
    #: Stop at the task after which every limit given (segment and motor) has been
    #: reached (default ``False``): each limit's own task is then known
    #: (``tasks_to_segment_limit``, ``tasks_to_motor_limit``), not only the first's.
    stop_at_every_limit: bool


#: :class:`LifetimeOptions`' defaults: today's behaviour.
LIFETIME_OPTION_DEFAULTS: dict[str, Any] = {
    "stop_at_maintenance": False, "profile": "default", "steps_per_move": 70,
    "stop_at_every_limit": False}


def simulate(env_kind: int, sections: int, setting: Setting, tasks: int, seed: int = 1,
             segment_limit: int | None = 500, motor_limit: int | None = None,
             db: str = MEMORY, goals: Sequence[tuple[int, ...]] | None = None,
             history_every: int = 0, progress: bool = False,
             **options: Unpack[LifetimeOptions]) -> dict[str, Any]:
    """Run ``tasks`` sequential tasks; returns the metrics (and optionally wear history).

    The robot's wear store is the one record of the run: every metric is read from it
    (motor steps, segment traversals and the executed moves), none is kept on the side.
    ``options`` (:class:`LifetimeOptions`) are checked before anything runs. Among the
    metrics, ``fitness_mean`` is the mean F of the plans (as planned, under the
    setting's weights and the profile's criteria; the paper profile's robot constant
    left out) and ``criteria_means`` each criterion's mean per plan.
    ``tasks_to_maintenance`` is the first task after which a limit is reached (``None``
    if none within the tasks run: ``maintenance_note`` then says how near each limit
    came); ``tasks_to_segment_limit`` and ``tasks_to_motor_limit`` each limit's own.

    Examples
    --------
    >>> r = simulate(2, 1, Setting("optimal", (1, 0, 0, 0)), 50, segment_limit=3,
    ...              stop_at_maintenance=True)
    >>> r["tasks"], r["tasks_run"] == r["tasks_to_maintenance"]
    (50, True)
    """
    from tqdm import tqdm

    opts = check_lifetime_options(dict(options), setting)
    robot = _robot(env_kind, sections, setting, db, opts)
    criteria = (setting.criteria if opts["profile"] == "default"
                else get_profile(opts["profile"]).criteria())
    genv = robot.environment
    if goals is None:
        goals = random_goals(genv, tasks, np.random.default_rng([seed, 7]))
    goals = list(goals)[:tasks]
    rng = np.random.default_rng([seed, 11])
    planner = make_planner(setting.planner, **setting.params)
    plan_seconds = 0.0
    due: dict[str, int | None] = {"segment": None, "motor": None}
    limits = {"segment": segment_limit, "motor": motor_limit}
    history: list[dict[str, Any]] = []
    t = 0
    for t, goal in enumerate(tqdm(goals, disable=not progress, desc=setting.name,
                                  leave=False), start=1):
        t0 = time.perf_counter()
        run_task(robot, planner, goal, setting.weights, rng, criteria=criteria)
        plan_seconds += time.perf_counter() - t0
        for kind, reached in _limits_reached(robot, segment_limit, motor_limit).items():
            if due[kind] is None and reached:
                due[kind] = t
        given = [due[k] for k in limits if limits[k] is not None]
        stop = ((opts["stop_at_maintenance"] and any(d is not None for d in given))
                or (opts["stop_at_every_limit"] and bool(given)
                    and all(d is not None for d in given)))
        if history_every and (t % history_every == 0 or t == len(goals) or stop):
            history.append({"task": t, **_wear_summary(robot)})
        if stop:
            break
    result = {
        "setting": setting.name, "planner": setting.planner, "weights": list(setting.weights),
        "environment": env_kind, "sections": sections, "seed": seed,
        "tasks": len(goals), "segment_limit": segment_limit, "motor_limit": motor_limit,
        **opts, "tasks_run": t, "tasks_to_maintenance": _first(due.values()),
        "tasks_to_segment_limit": due["segment"], "tasks_to_motor_limit": due["motor"],
        "maintenance_note": _maintenance_note(robot, limits, due, t),
        **_store_metrics(robot), "seconds_per_task": plan_seconds / max(1, t),
    }
    if history_every:
        result["history"] = history
    return result


def check_lifetime_options(options: dict[str, Any], setting: Setting | None = None
                           ) -> dict[str, Any]:
    """:func:`simulate`'s options with their defaults, each checked: an unknown name or
    an impossible value is a :class:`~crplan.errors.ParameterError` naming it.

    Examples
    --------
    >>> check_lifetime_options({"profile": "paper"})["profile"]
    'paper'
    >>> check_lifetime_options({"steps_per_move": 0})
    Traceback (most recent call last):
    ...
    crplan.errors.ParameterError: steps_per_move 0: expected a whole number of steps > 0
    """
    from crplan.geometry.section import SectionParameters

    unknown = sorted(set(options) - set(LIFETIME_OPTION_DEFAULTS))
    if unknown:
        raise ParameterError(f"lifetime option {unknown[0]!r}: expected one of "
                             f"{', '.join(LIFETIME_OPTION_DEFAULTS)}")
    opts = {**LIFETIME_OPTION_DEFAULTS, **options}
    for flag in ("stop_at_maintenance", "stop_at_every_limit"):
        if not isinstance(opts[flag], bool):
            raise ParameterError(f"{flag} {opts[flag]!r}: expected true or false")
    if not isinstance(opts["profile"], str):
        raise ParameterError(f"profile {opts['profile']!r}: expected one of "
                             f"{', '.join(PROFILES)}")
    get_profile(opts["profile"])
    SectionParameters(steps_per_move=opts["steps_per_move"])  # its own one-line errors
    if (setting is not None and opts["profile"] != "default"
            and tuple(setting.criteria) != DEFAULT_CRITERIA):
        raise ParameterError(f"profile {opts['profile']!r} with criteria "
                             f"{','.join(setting.criteria)}: a profile brings its own four "
                             f"criteria; give one or the other")
    return opts


def _robot(env_kind: int, sections: int, setting: Setting, db: str,
           opts: dict[str, Any]) -> Robot:
    """A fresh robot of the profile's geometry at the options' resolution."""
    radius = get_profile(opts["profile"]).radius
    return twin_robot(env_kind, sections, steps_per_move=opts["steps_per_move"], db=db,
                      name=f"lifetime-{setting.name}", radius=radius)


def _store_metrics(robot: Robot) -> dict[str, Any]:
    """The wear and path metrics of a finished run, read from the robot's store (which
    is closed here)."""
    store = robot.store
    motor = store.motor_steps(robot.name)
    traversals = _traversals(robot)
    moves = store.moves(robot.name)
    distinct_path_ratio, mean_extra_distance = _path_metrics(robot.environment, moves)
    store.close()
    allt = np.concatenate(traversals)
    names = list(dict.fromkeys(k for m in moves for k in m["criteria"]))  # Table 3's order
    return {
        "max_segment_wear": int(allt.max()),
        "mean_segment_wear": float(allt.mean()),
        "segment_wear_gini": gini(allt),
        "motor_steps": motor.tolist(),
        "motor_balance": float(motor.max() / motor.min()) if motor.min() > 0 else None,
        "distinct_path_ratio": distinct_path_ratio,
        "mean_extra_distance": mean_extra_distance,
        "fitness_mean": float(np.mean([m["fitness"] for m in moves])) if moves else None,
        "criteria_means": {k: float(np.mean([m["criteria"].get(k, 0.0) for m in moves]))
                           for k in names},
        "traversals": [tr.tolist() for tr in traversals],
    }


def _traversals(robot: Robot) -> list[np.ndarray]:
    """Each section's segment traversal counts, read from the robot's wear store."""
    return [robot.store.segment_traversals(robot.name, k, env)
            for k, env in enumerate(robot.environment.sections)]


def _max_traversals(robot: Robot) -> int:
    """Traversals of the robot's most-worn segment, any section.

    Asked of the store as its top segment, one row, not as every section's counts: this
    is read after every task.
    """
    top = robot.store.top_segments(robot.name, limit=1)
    return int(top[0]["traversals"]) if top else 0


def _limits_reached(robot: Robot, segment_limit: int | None, motor_limit: int | None
                    ) -> dict[str, bool]:
    """Whether the most-worn segment and the most-used motor have reached their limits
    (``None``: no limit, never reached)."""
    return {"segment": segment_limit is not None and _max_traversals(robot) >= segment_limit,
            "motor": (motor_limit is not None
                      and int(robot.store.motor_steps(robot.name).max()) >= motor_limit)}


def _first(tasks: Any) -> int | None:
    """The earliest of tasks that may be ``None`` (not reached); ``None`` if all are."""
    reached = [t for t in tasks if t is not None]
    return min(reached) if reached else None


def _maintenance_note(robot: Robot, limits: dict[str, int | None],
                      due: dict[str, int | None], tasks_run: int) -> str | None:
    """Why ``tasks_to_maintenance`` is ``None``: no limit given, or how near each limit
    came in the tasks run; ``None`` where maintenance was due."""
    if _first(due.values()) is not None:
        return None
    if all(v is None for v in limits.values()):
        return "no limit given (segment_limit and motor_limit are both None)"
    parts = []
    if limits["segment"] is not None:
        parts.append(f"most-worn segment {_max_traversals(robot)} of {limits['segment']} "
                     "traversals")
    if limits["motor"] is not None:
        parts.append(f"most-used motor {int(robot.store.motor_steps(robot.name).max())} of "
                     f"{limits['motor']} steps")
    return f"not due within the {tasks_run} tasks run: " + ", ".join(parts)


def _wear_summary(robot: Robot) -> dict[str, Any]:
    """The wear now: most-worn segment, mean traversals over all segments, motor steps."""
    traversals = _traversals(robot)
    return {"max_segment_wear": max(int(tr.max()) for tr in traversals),
            "mean_segment_wear": float(np.mean(np.concatenate(traversals))),
            "motor_steps": robot.store.motor_steps(robot.name).tolist()}


def _path_metrics(genv: GlobalEnvironment, moves: list[dict[str, Any]]
                  ) -> tuple[float | None, float]:
    """From the recorded moves: the ratio of distinct paths among repeated tasks (same
    section, start and goal; ``None`` if none repeats) and the mean distance walked beyond
    the shortest (0 where the environments are too large for a table of shortest paths).
    """
    lengths = [env.edge_lengths() for env in genv.sections]
    shortest = [dijkstra(env.to_scipy(lengths[k])) if env.n_points <= 5000 else None
                for k, env in enumerate(genv.sections)]
    pairs: dict[tuple[int, int, int], set[tuple[int, ...]]] = defaultdict(set)
    occurrences: dict[tuple[int, int, int], int] = defaultdict(int)
    extra: list[float] = []
    for move in moves:
        walked, best = 0.0, 0.0
        for k, (env, path) in enumerate(zip(genv.sections, move["paths"])):
            key = (k, path[0], path[-1])  # an executed path ends at its task's goal
            occurrences[key] += 1
            pairs[key].add(tuple(path))
            if len(path) > 1:
                p = np.asarray(path)
                walked += float(lengths[k][env.edge_ids(p[:-1], p[1:])].sum())
            table = shortest[k]
            if table is not None:
                best += float(table[path[0], path[-1]])
        if best > 0:
            extra.append(walked / best - 1.0)
    repeated = [k for k, n in occurrences.items() if n > 1]
    ratio = (sum(len(pairs[k]) for k in repeated) /
             sum(occurrences[k] for k in repeated)) if repeated else None
    return ratio, max(0.0, float(np.mean(extra))) if extra else 0.0


def default_compare_settings() -> list[Setting]:
    from crplan.decision.ahp import preset_weights

    w1 = tuple(float(x) for x in preset_weights(1))
    w3 = tuple(float(x) for x in preset_weights(3))
    return [
        Setting("optimal", (1.0, 0.0, 0.0, 0.0), "shortest (distance only)", baseline=True),
        Setting("ga", w1, "ga, combination 1"),
        Setting("ga", w3, "ga, combination 3"),
        Setting("astar", w1, "astar, combination 1"),
        Setting("astar", w3, "astar, combination 3"),
        Setting("optimal", w1, "optimal, combination 1"),
        Setting("optimal", w3, "optimal, combination 3"),
        Setting("wear-spreading", (1.0, 0.0, 0.0, 0.0), "wear-spreading"),
    ]
