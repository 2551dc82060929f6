"""Time to maintenance in the reproduction report: the paper's central resilience claim
(does the GA's diversity lengthen the time to maintenance?) answered with
``crplan lifetime compare``'s settings through :mod:`crplan.experiments.lifetime`'s
public functions, over a few seeds, with bootstrap intervals and paired tests.

Each unit is one lifetime (environment, sections, setting, seed); every setting of a
seed walks the same goal sequence (``simulate`` draws it from the seed), so the seeds
pair the settings. Maintenance is measured three ways (:data:`MEASURES`): when the
most-worn segment reaches its traversal limit, when the most-used motor reaches its step
limit, and whichever of the two comes first; each lifetime runs until both are reached
(or its tasks end).

The headline claim's verdict (:func:`headline_verdicts`, :func:`headline_claims`): per
environment and weight combination, the GA's tasks to maintenance against A*'s under
the same weights, paired on seeds, with the paired t 95 % interval of the mean
difference; "holds" where the interval lies above 0, "does not hold" where below.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from crplan.experiments import paper as P

#: The planners of ``lifetime compare``'s default settings that the claim is about.
LIFETIME_PLANNERS = ("ga", "astar", "wear-spreading")
#: How maintenance is measured: (unit field, name in the tables).
MEASURES = (("tasks_to_maintenance", "first of both limits"),
            ("tasks_to_segment_limit", "segment traversals"),
            ("tasks_to_motor_limit", "motor steps"))
#: The comparisons, as (setting label, other setting label).
COMPARISONS = (
    ("ga, combination 1", "astar, combination 1"),
    ("ga, combination 3", "astar, combination 3"),
    ("ga, combination 1", "wear-spreading"),
    ("ga, combination 3", "wear-spreading"),
)


def lifetime_settings() -> list[Any]:
    """``lifetime compare``'s default settings of the GA, A* and wear-spreading."""
    from crplan.experiments.lifetime import default_compare_settings

    return [s for s in default_compare_settings() if s.planner in LIFETIME_PLANNERS]


def unit_lifetime(env_kind: int, sections: int, label: str, tasks: int, seed: int,
                  segment_limit: int, motor_limit: int | None = None) -> dict[str, Any]:
    """One lifetime of the setting named ``label``, run until both limits are reached
    (or ``tasks`` end): the task of each limit and of the first (``None`` if not
    reached within ``tasks``) and the wear metrics of the tasks run, without the
    traversal tables."""
    from crplan.experiments.lifetime import simulate

    setting = next(s for s in lifetime_settings() if s.name == label)
    r = simulate(env_kind, sections, setting, tasks, seed=seed, segment_limit=segment_limit,
                 motor_limit=motor_limit, stop_at_every_limit=True)
    keep = ("setting", "planner", "environment", "sections", "seed", "tasks",
            "segment_limit", "motor_limit", "tasks_run", "tasks_to_maintenance",
            "tasks_to_segment_limit", "tasks_to_motor_limit", "max_segment_wear",
            "segment_wear_gini", "mean_extra_distance", "distinct_path_ratio",
            "seconds_per_task")
    return {**{k: r[k] for k in keep},
            "max_motor_steps": int(np.max(r["motor_steps"]))}


def lifetime_jobs(envs: tuple[int, ...], sections: int, seeds: tuple[int, ...], tasks: int,
                  segment_limit: int, motor_limit: int | None = None
                  ) -> list[tuple[Any, tuple[Any, ...]]]:
    """The units of the lifetime block, as ``(function, arguments)`` jobs."""
    return [(unit_lifetime, (e, sections, s.name, tasks, seed, segment_limit, motor_limit))
            for e in envs for s in lifetime_settings() for seed in seeds]


def _due(unit: dict[str, Any], measure: str = "tasks_to_maintenance") -> int:
    """Tasks to maintenance by ``measure`` (a field of :data:`MEASURES`); a lifetime not
    due within its tasks counts as its tasks (a lower bound: the comparison is then
    conservative for the longer-lived)."""
    due = unit.get(measure)
    return unit["tasks"] if due is None else int(due)


def lifetime_tables(units: list[dict[str, Any]]) -> tuple[list[dict[str, Any]],
                                                           list[dict[str, Any]]]:
    """Per environment, setting and measure of maintenance (:data:`MEASURES`): tasks to
    maintenance over seeds (mean, bootstrap 95 % interval, min, max, how many not due);
    and the paired comparisons of :data:`COMPARISONS` by each measure (per-seed
    differences, Wilcoxon signed-rank and sign test, bootstrap interval of the mean
    difference, a verdict)."""
    rows, tests = [], []
    for e in sorted({u["environment"] for u in units}):
        by_label = _by_label(units, e)
        for label, seeds in by_label.items():
            for measure, name in MEASURES:
                due = [_due(seeds[s], measure) for s in sorted(seeds)]
                lo, hi = P.bootstrap_interval(due, P._rng(5, e, len(rows)))
                rows.append({
                    "environment": e, "sections": next(iter(seeds.values()))["sections"],
                    "setting": label, "maintenance by": name, "seeds": len(due),
                    "tasks_to_maintenance_mean": float(np.mean(due)),
                    "ci95_low": lo, "ci95_high": hi, "min": min(due), "max": max(due),
                    "not_due": sum(seeds[s].get(measure) is None for s in seeds),
                    "mean_extra_distance": float(np.mean([seeds[s]["mean_extra_distance"]
                                                          for s in seeds])),
                    "segment_wear_gini": float(np.mean([seeds[s]["segment_wear_gini"]
                                                        for s in seeds]))})
        for a, b in COMPARISONS:
            if a in by_label and b in by_label:
                for measure, name in MEASURES:
                    tests.append({"environment": e, "maintenance by": name,
                                  **paired_comparison(a, b, by_label[a], by_label[b],
                                                      P._rng(6, e, len(tests)), measure)})
    return rows, tests


def _by_label(units: list[dict[str, Any]], env: int | str
              ) -> dict[str, dict[int, dict[str, Any]]]:
    """The units of environment ``env`` by setting label, then seed."""
    by_label: dict[str, dict[int, dict[str, Any]]] = {}
    for u in units:
        if u["environment"] == env:
            by_label.setdefault(u["setting"], {})[u["seed"]] = u
    return by_label


def paired_comparison(a: str, b: str, units_a: dict[int, dict[str, Any]],
                      units_b: dict[int, dict[str, Any]], rng: np.random.Generator,
                      measure: str = "tasks_to_maintenance") -> dict[str, Any]:
    """``a``'s tasks to maintenance (by ``measure``) against ``b``'s on the seeds both
    ran: mean difference (a - b) with its bootstrap 95 % interval, seeds where a lasts
    longer / shorter, the two-sided Wilcoxon signed-rank p (exact for few seeds; scipy)
    and the sign test's p, and a verdict at p < 0.05."""
    from scipy.stats import wilcoxon

    seeds = sorted(set(units_a) & set(units_b))
    d = np.array([_due(units_a[s], measure) - _due(units_b[s], measure) for s in seeds],
                 dtype=float)
    longer, shorter = int((d > 0).sum()), int((d < 0).sum())
    p = float(wilcoxon(d).pvalue) if np.any(d != 0) else 1.0
    lo, hi = P.bootstrap_interval(d, rng)
    if p < 0.05:
        verdict = f"{a} lasts longer" if d.mean() > 0 else f"{b} lasts longer"
    else:
        verdict = "no difference shown (p >= 0.05)"
    return {"setting": a, "against": b, "seeds": len(seeds),
            "mean_difference_tasks": float(d.mean()), "ci95_low": lo, "ci95_high": hi,
            "seeds_longer": longer, "seeds_shorter": shorter, "wilcoxon_p": p,
            "sign_test_p": P.sign_test(longer, shorter), "verdict": verdict}


def t_interval(values: list[float] | np.ndarray, level: float = 0.95
               ) -> tuple[float, float] | None:
    """The Student t interval of the mean of ``values`` (paired differences over seeds);
    ``None`` for fewer than two values (no spread to estimate).

    Examples
    --------
    >>> lo, hi = t_interval([1.0, 2.0, 3.0])
    >>> round(lo, 3), round(hi, 3)
    (-0.484, 4.484)
    >>> t_interval([5.0]) is None
    True
    """
    from scipy.stats import t as student

    x = np.asarray(values, dtype=float)
    if x.size < 2:
        return None
    half = float(student.ppf(0.5 + level / 2, x.size - 1) * x.std(ddof=1) / np.sqrt(x.size))
    return float(x.mean()) - half, float(x.mean()) + half


def interval_verdict(interval: tuple[float, float] | None) -> str:
    """The claim's verdict from the interval of the mean difference GA - A* (tasks):
    "holds" above 0, "does not hold" below, "not shown" where it spans 0 or is absent.

    Examples
    --------
    >>> interval_verdict((2.0, 9.0)), interval_verdict((-9.0, -2.0))
    ('holds', 'does not hold')
    >>> interval_verdict((-1.0, 3.0)), interval_verdict(None)
    ('not shown', 'not shown')
    """
    if interval is None:
        return "not shown"
    lo, hi = interval
    if lo > 0:
        return "holds"
    if hi < 0:
        return "does not hold"
    return "not shown"


def _headline_pairs(labels: Any) -> list[tuple[int, str, str]]:
    """(combination, GA label, A* label) for each combination both planners ran."""
    out = []
    for label in sorted(labels):
        if label.startswith("ga, combination "):
            c = int(label.rsplit(" ", 1)[1])
            if f"astar, combination {c}" in labels:
                out.append((c, label, f"astar, combination {c}"))
    return sorted(out)


def headline_verdicts(units: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """The headline claim ("the GA's diversity lengthens the time to maintenance") per
    environment, weight combination and measure of maintenance (:data:`MEASURES`): the
    GA's and A*'s mean tasks to maintenance, the mean paired difference GA - A* over the
    seeds both ran with its paired t 95 % interval (:func:`t_interval`), the seeds where
    the GA lasts longer / shorter, how many lifetimes were not due (counted as their
    tasks: a lower bound) and the verdict (:func:`interval_verdict`)."""
    out = []
    for e in sorted({u["environment"] for u in units}, key=str):
        by_label = _by_label(units, e)
        for c, ga, astar in _headline_pairs(by_label):
            seeds = sorted(set(by_label[ga]) & set(by_label[astar]))
            for measure, name in MEASURES:
                g = np.array([_due(by_label[ga][s], measure) for s in seeds], dtype=float)
                a = np.array([_due(by_label[astar][s], measure) for s in seeds], dtype=float)
                d = g - a
                ci = t_interval(d)
                out.append({
                    "environment": e, "combination": c, "maintenance by": name,
                    "seeds": len(seeds), "ga_mean": float(g.mean()),
                    "astar_mean": float(a.mean()), "mean_difference": float(d.mean()),
                    "t95_low": None if ci is None else ci[0],
                    "t95_high": None if ci is None else ci[1],
                    "seeds_ga_longer": int((d > 0).sum()),
                    "seeds_ga_shorter": int((d < 0).sum()),
                    "not_due": sum(by_label[x][s].get(measure) is None
                                   for x in (ga, astar) for s in seeds),
                    "verdict": interval_verdict(ci)})
    return out


#: The headline claim as the claims table names it.
HEADLINE = "4: the GA's diversity lengthens the time to maintenance"


def headline_claims(verdicts: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """The claims table's rows of the headline claim, one per environment and weight
    combination: the verdict by whichever limit comes first, then by each limit apart,
    with their numbers (:func:`headline_verdicts`' rows)."""
    rows = []
    keys = list(dict.fromkeys((v["environment"], v["combination"]) for v in verdicts))
    for e, c in keys:
        by = {v["maintenance by"]: v for v in verdicts
              if (v["environment"], v["combination"]) == (e, c)}
        first = by[MEASURES[0][1]]
        apart = "; ".join(f"{name}: {by[name]['verdict']}" for _, name in MEASURES[1:])
        rows.append({
            "claim": f"{HEADLINE} (Environment {e}, combination {c})",
            "verdict": f"{first['verdict']} ({apart})",
            "numbers": "; ".join(_headline_numbers(by[name]) for _, name in MEASURES)})
    return rows


def _headline_numbers(v: dict[str, Any]) -> str:
    """One measure's numbers as the claims table writes them."""
    if v["t95_low"] is None:
        interval = "no interval (one seed)"
    else:
        interval = f"paired t 95 % interval {v['t95_low']:.1f} to {v['t95_high']:.1f}"
    not_due = f", {v['not_due']} lifetimes not due (counted as their tasks)" if v[
        "not_due"] else ""
    return (f"by {v['maintenance by']}: GA {v['ga_mean']:.1f} vs A* {v['astar_mean']:.1f} "
            f"tasks (mean over {v['seeds']} seeds), GA - A* {v['mean_difference']:+.1f} "
            f"tasks, {interval}, GA longer on {v['seeds_ga_longer']}, shorter on "
            f"{v['seeds_ga_shorter']} seeds{not_due}")
