"""Plans for a whole robot: the paper's Algorithm 1 and goals given as spatial points.

Each section is planned in its own local environment from its start index to its goal
index, and the sections' F values are added (SPEC §3). A spatial goal point becomes the
``k`` nearest index coordinates ("alternative goal points"); each is planned and the
weighted criteria, accuracy included, pick one. Criteria are given as objects or by
their registry names (default: the paper's four).
"""

from __future__ import annotations

import copy
import threading
import time
import weakref
from collections.abc import Sequence

import numpy as np

from crplan.decision import criteria as criteria_module
from crplan.decision.criteria import (
    CRITERION_TYPES,
    Accuracy,
    Criterion,
    SectionWear,
    make_criteria,
    paper_criteria,
)
from crplan.decision.objective import MultiFitness, Weights
from crplan.errors import ParameterError
from crplan.geometry.environments import Environment
from crplan.geometry.global_environment import GlobalEnvironment
from crplan.planners.base import Planner, PlanResult, SectionResult
from crplan.ties import is_below


def section_objectives(
    genv: GlobalEnvironment,
    goal: Sequence[int],
    weights: Weights,
    wear: Sequence[SectionWear] | None = None,
    criteria: Sequence[Criterion | str] | None = None,
    reference: dict[str, float] | None = None,
) -> list[MultiFitness]:
    """One objective per section, aimed at that section's goal point."""
    crit = criterion_objects(criteria)
    return [MultiFitness(env, weights, env.points[goal[k]],
                         wear=None if wear is None else wear[k], criteria=crit,
                         reference=reference)
            for k, env in enumerate(genv.sections)]


def criterion_objects(criteria: Sequence[Criterion | str] | None) -> tuple[Criterion, ...]:
    """Criteria as objects: registry names are made (:func:`make_criteria`), objects kept;
    ``None`` gives the paper's four.

    Examples
    --------
    >>> [c.name for c in criterion_objects(["accuracy", "distance"])]
    ['accuracy', 'distance']
    """
    if criteria is None:
        return paper_criteria()
    names = [c for c in criteria if isinstance(c, str)]
    made = iter(make_criteria(names))
    return tuple(next(made) if isinstance(c, str) else c for c in criteria)


def plan_robot(
    genv: GlobalEnvironment,
    planner: Planner,
    start: Sequence[int],
    goal: Sequence[int] | None,
    weights: Weights,
    *,
    goal_point: Sequence[float] | np.ndarray | None = None,
    wear: Sequence[SectionWear] | None = None,
    seed: int | None = None,
    rng: np.random.Generator | None = None,
    candidates: int = 5,
    criteria: Sequence[Criterion | str] | None = None,
    reference: dict[str, float] | None = None,
) -> PlanResult:
    """Plan every section of a robot (Algorithm 1) and add the sections' F.

    Give either ``goal`` (index coordinates) or ``goal_point`` (x, y, z in mm).
    ``criteria`` are objects or registry names, one weight each (default: the paper's
    four, Table 3's order).

    Examples
    --------
    >>> from crplan.geometry.environments import build_environment
    >>> from crplan.planners import make_planner
    >>> g = GlobalEnvironment.uniform(build_environment(1), 2)
    >>> r = plan_robot(g, make_planner("optimal"), [50, 47], [3, 14], [1, 1, 1, 1])
    >>> r.reached, [s.path[-1] for s in r.sections]
    (True, [3, 14])
    """
    t0 = time.perf_counter()
    start_t = genv.check_index_coordinates(start)
    if rng is None:
        rng = np.random.default_rng(seed)
    if (goal is None) == (goal_point is None):
        raise ParameterError("give exactly one of a goal (index coordinates) or a goal point")
    w = [float(x) for x in weights]
    objectives = _Objectives(genv, w, wear, criteria, reference)
    if goal is not None:
        goal_t = genv.check_index_coordinates(goal)
        sections = _plan_sections(planner, start_t, goal_t, objectives.toward(goal_t), rng)
        return PlanResult(
            planner=planner.name, params=planner.get_params(), environment=genv.sections[0].kind,
            weights=w, seed=seed, seconds=time.perf_counter() - t0,
            fitness=float(sum(s.fitness for s in sections)), sections=sections,
        )
    point = np.asarray(goal_point, dtype=float)
    best: tuple[float, list[SectionResult], float] | None = None
    acc_weight = _accuracy_weight(w, objectives.criteria, reference)
    for index, _tip, error in genv.nearest(point, k=candidates):
        secs = _plan_sections(planner, start_t, index, objectives.toward(index), rng)
        total = sum(s.fitness for s in secs) + acc_weight * error
        if best is None or is_below(total, best[0]):  # ties: the nearer candidate
            best = (total, secs, error)
    assert best is not None
    return PlanResult(
        planner=planner.name, params=planner.get_params(), environment=genv.sections[0].kind,
        weights=w, seed=seed, seconds=time.perf_counter() - t0, fitness=float(best[0]),
        sections=best[1], goal_point=[float(x) for x in point], tip_error=float(best[2]),
    )


def _accuracy_weight(
    w: list[float], criteria: Sequence[Criterion], reference: dict[str, float] | None
) -> float:
    """The weight of the tip's distance to a spatial goal: the accuracy criterion's
    (0 without one), divided by its reference value if normalised."""
    names = [c.name for c in criteria]
    if Accuracy.name not in names:
        return 0.0
    ref = (reference or {}).get(Accuracy.name, 1.0)
    return w[names.index(Accuracy.name)] / ref


#: Objectives without wear on crplan's criteria, kept between plans by environment:
#: nothing they hold can change (the environment's arrays, ``SectionWear.none``, the
#: built-in criteria's costs), and a study plans thousands of times with one weight
#: vector. Kept without their environment (``env`` None; a value holding its key would
#: keep the environment alive for ever), which each use puts back.
_BASES: weakref.WeakKeyDictionary[Environment, dict[bytes | tuple, MultiFitness]] = (
    weakref.WeakKeyDictionary())
_BASES_LOCK = threading.Lock()
_BASES_PER_ENVIRONMENT = 16  # with their terminal arrays, at most 64 MB
#: Goal points whose terminal arrays a kept objective keeps (a study's goals are grid
#: points, a few hundred at the paper's resolution).
_TERMINALS_PER_BASE = 512


class _Objectives:
    """Each section's objective toward a goal: its goal-independent part (weights, wear,
    criteria, the weighted edge costs) built once per plan, or taken from :data:`_BASES`,
    and aimed at each goal by :meth:`MultiFitness.with_goal` -- the same F as an objective
    built for that goal."""

    def __init__(self, genv: GlobalEnvironment, weights: list[float],
                 wear: Sequence[SectionWear] | None,
                 criteria: Sequence[Criterion | str] | None,
                 reference: dict[str, float] | None) -> None:
        self._genv, self._weights, self._wear = genv, weights, wear
        self._reference = reference
        self._key = None if wear is not None else _cache_key(weights, criteria, reference)
        self._given = criteria
        # made when first needed (a plan whose objectives are all kept needs none), but
        # at once where they might be refused: criteria that cannot be kept
        self._criteria = criterion_objects(criteria) if self._key is None else None
        self._bases: list[MultiFitness | None] = [None] * len(genv.sections)

    @property
    def criteria(self) -> tuple[Criterion, ...]:
        """The criteria as objects (:func:`criterion_objects`)."""
        if self._criteria is None:
            self._criteria = criterion_objects(self._given)
        return self._criteria

    def toward(self, goal: Sequence[int]) -> list[MultiFitness]:
        out = []
        for k, env in enumerate(self._genv.sections):
            point = env.points[goal[k]]
            base = self._bases[k]
            if base is None:
                base = self._bases[k] = self._base(k, env, point)
            objective = base.with_goal(point)
            objective.env = env  # a kept base is stored without it
            out.append(objective)
        return out

    def _base(self, k: int, env: Environment, point: np.ndarray) -> MultiFitness:
        def build() -> MultiFitness:
            return MultiFitness(env, self._weights, point,
                                wear=None if self._wear is None else self._wear[k],
                                criteria=self.criteria, reference=self._reference)

        if self._key is None:
            return build()
        with _BASES_LOCK:
            kept = _BASES.get(env)  # no setdefault: it makes a weak reference each call
            if kept is None:
                kept = _BASES.setdefault(env, {})
            stored = kept.get(self._key)
        if stored is None:
            built = build()
            built.keep_terminals(_TERMINALS_PER_BASE)
            stored = copy.copy(built)
            stored.env = None  # type: ignore[assignment]
            with _BASES_LOCK:
                if len(kept) >= _BASES_PER_ENVIRONMENT:
                    kept.clear()
                kept[self._key] = stored
            return built
        return stored


def _cache_key(weights: list[float], criteria: Sequence[Criterion | str] | None,
               reference: dict[str, float] | None) -> tuple | None:
    """What an objective without wear depends on beyond its environment and goal, or
    ``None`` where it may depend on more (criterion objects, criteria registered from
    outside crplan, an unhashable reference)."""
    if criteria is None:
        names: tuple[str, ...] = ("",)  # the paper's four
    elif all(isinstance(c, str) and c in CRITERION_TYPES
             and CRITERION_TYPES[c].__module__ == criteria_module.__name__ for c in criteria):
        names = tuple(str(c) for c in criteria)
        if len(set(names)) != len(names):
            return None  # refused by make_criteria, as the objectives are built
    else:
        return None
    try:
        # the weights' bits: -0.0 == 0.0, but F's sign may differ
        key = (np.array(weights, dtype=float).tobytes(), names,
               tuple(sorted((reference or {}).items())))
        hash(key)
    except TypeError:
        return None
    return key


def _plan_sections(
    planner: Planner,
    start: Sequence[int],
    goal: Sequence[int],
    objectives: list[MultiFitness],
    rng: np.random.Generator,
) -> list[SectionResult]:
    out = []
    for k, obj in enumerate(objectives):
        s, g = int(start[k]), int(goal[k])
        search = planner.plan_section(obj, s, g, rng)
        ev = obj.evaluate(search.path)
        alternatives = []
        if search.alternatives:
            batch = obj.evaluate_batch(search.alternatives)
            alternatives = [
                {"path": p, "criteria": dict(zip(obj.criterion_names, map(float, c))),
                 "fitness": float(f)}
                for p, c, f in zip(search.alternatives, batch.criteria, batch.fitness)
            ]
        out.append(SectionResult(
            start=s, goal=g, path=[int(x) for x in search.path], reached=search.path[-1] == g,
            valid=ev.valid and search.path[0] == s, criteria=ev.criteria, fitness=ev.fitness,
            evaluations=search.evaluations, expansions=search.expansions,
            alternatives=alternatives,
        ))
    return out
