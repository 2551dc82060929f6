"""Time to maintenance in the reproduction report: the paper's central resilience claim
(does the GA's diversity lengthen the time to maintenance?) answered with
``crplan lifetime compare``'s settings through :mod:`crplan.experiments.lifetime`'s
public functions, over a few seeds, with bootstrap intervals and paired tests.

Each unit is one lifetime (environment, sections, setting, seed); every setting of a
seed walks the same goal sequence (``simulate`` draws it from the seed), so the seeds
pair the settings.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from crplan.experiments import paper as P

#: The planners of ``lifetime compare``'s default settings that the claim is about.
LIFETIME_PLANNERS = ("ga", "astar", "wear-spreading")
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
                  segment_limit: int) -> dict[str, Any]:
    """One lifetime of the setting named ``label``, stopped when maintenance is due:
    tasks to maintenance (``None`` if not due within ``tasks``) and the wear metrics of
    the tasks run, without the traversal tables."""
    from crplan.experiments.lifetime import simulate

    setting = next(s for s in lifetime_settings() if s.name == label)
    r = simulate(env_kind, sections, setting, tasks, seed=seed, segment_limit=segment_limit,
                 stop_at_maintenance=True)
    keep = ("setting", "planner", "environment", "sections", "seed", "tasks",
            "segment_limit", "tasks_to_maintenance", "max_segment_wear", "segment_wear_gini",
            "mean_extra_distance", "distinct_path_ratio", "seconds_per_task")
    return {k: r[k] for k in keep}


def lifetime_jobs(envs: tuple[int, ...], sections: int, seeds: tuple[int, ...], tasks: int,
                  segment_limit: int) -> list[tuple[Any, tuple[Any, ...]]]:
    """The units of the lifetime block, as ``(function, arguments)`` jobs."""
    return [(unit_lifetime, (e, sections, s.name, tasks, seed, segment_limit))
            for e in envs for s in lifetime_settings() for seed in seeds]


def _due(unit: dict[str, Any]) -> int:
    """Tasks to maintenance; a lifetime not due within its tasks counts as its tasks
    (a lower bound: the comparison is then conservative for the longer-lived)."""
    due = unit["tasks_to_maintenance"]
    return unit["tasks"] if due is None else int(due)


def lifetime_tables(units: list[dict[str, Any]]) -> tuple[list[dict[str, Any]],
                                                           list[dict[str, Any]]]:
    """Per environment and setting: tasks to maintenance over seeds (mean, bootstrap 95 %
    interval, min, max, how many not due); and the paired comparisons of
    :data:`COMPARISONS` (per-seed differences, Wilcoxon signed-rank and sign test,
    bootstrap interval of the mean difference, a verdict)."""
    rows, tests = [], []
    for e in sorted({u["environment"] for u in units}):
        by_label: dict[str, dict[int, dict[str, Any]]] = {}
        for u in units:
            if u["environment"] == e:
                by_label.setdefault(u["setting"], {})[u["seed"]] = u
        for label, seeds in by_label.items():
            due = [_due(seeds[s]) for s in sorted(seeds)]
            lo, hi = P.bootstrap_interval(due, P._rng(5, e, len(rows)))
            rows.append({
                "environment": e, "sections": next(iter(seeds.values()))["sections"],
                "setting": label, "seeds": len(due),
                "tasks_to_maintenance_mean": float(np.mean(due)),
                "ci95_low": lo, "ci95_high": hi, "min": min(due), "max": max(due),
                "not_due": sum(seeds[s]["tasks_to_maintenance"] is None for s in seeds),
                "mean_extra_distance": float(np.mean([seeds[s]["mean_extra_distance"]
                                                      for s in seeds])),
                "segment_wear_gini": float(np.mean([seeds[s]["segment_wear_gini"]
                                                    for s in seeds]))})
        for a, b in COMPARISONS:
            if a in by_label and b in by_label:
                tests.append({"environment": e, **paired_comparison(
                    a, b, by_label[a], by_label[b], P._rng(6, e, len(tests)))})
    return rows, tests


def paired_comparison(a: str, b: str, units_a: dict[int, dict[str, Any]],
                      units_b: dict[int, dict[str, Any]], rng: np.random.Generator
                      ) -> dict[str, Any]:
    """``a``'s tasks to maintenance against ``b``'s on the seeds both ran: mean
    difference (a - b) with its bootstrap 95 % interval, seeds where a lasts longer /
    shorter, the two-sided Wilcoxon signed-rank p (exact for few seeds; scipy) and the
    sign test's p, and a verdict at p < 0.05."""
    from scipy.stats import wilcoxon

    seeds = sorted(set(units_a) & set(units_b))
    d = np.array([_due(units_a[s]) - _due(units_b[s]) for s in seeds], dtype=float)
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
