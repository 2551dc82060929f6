"""A study's statistics: per group of cells (every grid value but the seed), the mean of
each metric over seeds with a bootstrap 95 % interval; paired comparisons between the
values of the compared key (the planner, when the grid has several) on the same seeds,
with a bootstrap interval of the mean difference and a Wilcoxon signed-rank p-value, of
tasks to maintenance (lifetime studies) or seconds per plan (plan studies).

A lifetime that never reached maintenance counts at its length (``tasks``): a lower
bound, said in the table by the ``censored`` count.
"""

from __future__ import annotations

import itertools
import json
import math
from collections import defaultdict
from pathlib import Path
from typing import Any

import numpy as np

from crplan.app.tables import finite_or_none
from crplan.errors import ParameterError
from crplan.experiments.study.store import StudyFolder

#: The metrics the report summarises per kind of study, in its column order.
METRICS = {
    "lifetime": ("tasks_to_maintenance", "mean_extra_distance", "segment_wear_gini",
                 "distinct_path_ratio", "max_segment_wear", "fitness_mean", "tasks_run",
                 "seconds_per_task"),
    "plan": ("plan_seconds_mean", "plan_seconds_median", "fitness_mean", "reached_share",
             "expansions_mean", "evaluations_mean", "n_points", "multi_path_share"),
}

#: The metric compared pair by pair, per kind of study.
PAIRED_METRIC = {"lifetime": "tasks_to_maintenance", "plan": "plan_seconds_mean"}

#: Bootstrap resamples (of seeds) per interval, drawn from a fixed seed: a report is
#: the same every time it is made.
RESAMPLES = 4000


def bootstrap_interval(values: np.ndarray, rng: np.random.Generator,
                       level: float = 0.95) -> tuple[float, float]:
    """Percentile bootstrap interval of the mean of ``values`` (resampled with
    replacement); a single value gives ``(value, value)``.

    Examples
    --------
    >>> low, high = bootstrap_interval(np.array([1.0, 2.0, 3.0, 4.0]),
    ...                                np.random.default_rng(0))
    >>> 1.0 <= low < 2.5 < high <= 4.0
    True
    """
    v = np.asarray(values, dtype=float)
    if v.size < 2:
        return (float(v[0]), float(v[0])) if v.size else (float("nan"), float("nan"))
    means = v[rng.integers(0, v.size, size=(RESAMPLES, v.size))].mean(axis=1)
    alpha = (1 - level) / 2
    return float(np.quantile(means, alpha)), float(np.quantile(means, 1 - alpha))


def paired_p_value(differences: np.ndarray) -> float:
    """Two-sided Wilcoxon signed-rank p-value of paired differences (1.0 when every
    difference is zero: no evidence of any)."""
    from scipy.stats import wilcoxon

    d = np.asarray(differences, dtype=float)
    if d.size == 0 or np.all(d == 0):
        return 1.0
    return float(wilcoxon(d, zero_method="wilcox", alternative="two-sided").pvalue)


def _value(row: dict[str, Any], key: str) -> Any:
    """A row's value of a grid key (``ga.population`` from its planner parameters)."""
    if "." in key:
        planner, param = key.split(".", 1)
        if row.get("planner") != planner:
            return None
        try:
            params = json.loads(row.get("planner_params") or "{}")
        except (TypeError, ValueError, RecursionError):
            return None
        return params.get(param) if isinstance(params, dict) else None
    return row.get(key)


def _metric(row: dict[str, Any], metric: str) -> float | None:
    """A row's metric as a finite number, else ``None`` (a cell written before the
    metric existed; a value that is not a finite number is not averaged)."""
    value = row.get(metric)
    if metric == "tasks_to_maintenance" and value is None:
        value = row.get("tasks")  # never due: censored at the run's length
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return None
    return float(value) if math.isfinite(value) else None


def study_report(path: str | Path, compare: str | None = None) -> dict[str, Any]:
    """Groups and paired comparisons of a study's folder (see the module's docstring);
    ``compare``: the grid key whose values are paired (default: ``planner`` where the
    grid has it, else its first key), else a :class:`ParameterError` naming the keys.

    Returns ``{"study", "cells_done", "group_keys", "compared", "groups", "paired"}``;
    each group has its keys' values, ``seeds``, ``censored`` and per metric ``mean``,
    ``low``, ``high`` (``None`` where no cell of the group has the metric).
    """
    folder = StudyFolder.open(path)
    spec = folder.spec or {}
    kind = folder.kind
    grid_keys = [k for k in spec.get("grid", {}) if k != "seed"]
    if compare is not None and compare not in grid_keys:
        raise ParameterError(f"--compare {compare!r}: not a key to pair (pairs are made on "
                             f"the seed); expected one of this study's grid keys: "
                             f"{', '.join(grid_keys) or 'none'}")
    rows = folder.rows()
    rng = np.random.default_rng(0)
    groups: dict[tuple[Any, ...], list[dict[str, Any]]] = defaultdict(list)
    for row in rows:
        groups[tuple(_json_key(_value(row, k)) for k in grid_keys)].append(row)
    table = [_group_summary(dict(zip(grid_keys, key)), members, METRICS[kind], rng)
             for key, members in groups.items()]
    compared = compare or ("planner" if "planner" in grid_keys
                           else (grid_keys[0] if grid_keys else None))
    paired = (_paired(rows, grid_keys, compared, PAIRED_METRIC[kind], rng)
              if compared else [])
    return {"study": spec.get("name", ""), "kind": kind, "cells_done": len(rows),
            "group_keys": grid_keys, "compared": compared, "groups": table,
            "paired": paired}


def _json_key(value: Any) -> Any:
    """A grid value as a hashable key (lists as tuples; anything else unhashable as its
    JSON text)."""
    if isinstance(value, list):
        return tuple(_json_key(v) for v in value)
    if isinstance(value, (dict, set, bytearray)):
        return json.dumps(value, sort_keys=True, default=str)
    return value


def _group_summary(keys: dict[str, Any], members: list[dict[str, Any]],
                   metrics: tuple[str, ...], rng: np.random.Generator) -> dict[str, Any]:
    out: dict[str, Any] = {**keys, "seeds": len(members),
                           "censored": sum(r.get("tasks_to_maintenance", 0) is None
                                           for r in members)}
    for metric in metrics:
        values = np.array([v for r in members if (v := _metric(r, metric)) is not None])
        if values.size:
            low, high = bootstrap_interval(values, rng)
            out[metric] = {"mean": float(values.mean()), "low": low, "high": high}
        else:
            out[metric] = None
    return out


def _paired(rows: list[dict[str, Any]], grid_keys: list[str], compared: str,
            metric: str, rng: np.random.Generator) -> list[dict[str, Any]]:
    """Every pair of values of ``compared``, within each setting of the other grid keys,
    paired on the seed. Comparing planners, their own parameters (``ga.population``)
    are part of the compared value (``ga population=50``), not of the setting."""
    own = [k for k in grid_keys if compared == "planner" and "." in k]
    others = [k for k in grid_keys if k != compared and k not in own]
    by_setting: dict[tuple[Any, ...], dict[Any, dict[int, float]]] = defaultdict(
        lambda: defaultdict(dict))
    for row in rows:
        setting = tuple(_json_key(_value(row, k)) for k in others)
        value = _metric(row, metric)  # tasks_to_maintenance censored at the run's length
        if value is None or not isinstance(row.get("seed"), int):
            continue
        label = _json_key(_value(row, compared))
        params = [f"{k.split('.', 1)[1]}={_value(row, k)}" for k in own
                  if _value(row, k) is not None]
        if params:
            label = " ".join([str(label), *params])
        by_setting[setting][label][row["seed"]] = value
    out = []
    for setting, by_value in by_setting.items():
        for a, b in itertools.combinations(by_value, 2):
            seeds = sorted(set(by_value[a]) & set(by_value[b]))
            if not seeds:
                continue
            d = np.array([by_value[a][s] - by_value[b][s] for s in seeds])
            low, high = bootstrap_interval(d, rng)
            out.append({**dict(zip(others, setting)), "a": a, "b": b, "pairs": len(seeds),
                        "mean_difference": float(d.mean()), "low": low, "high": high,
                        "a_higher": int((d > 0).sum()), "b_higher": int((d < 0).sum()),
                        "p_value": paired_p_value(d)})
    return out


#: The report's columns per kind: (header, metric, scale, digits).
COLUMNS = {
    "lifetime": (("tasks to maintenance", "tasks_to_maintenance", 1, 1),
                 ("extra distance", "mean_extra_distance", 1, 3),
                 ("wear gini", "segment_wear_gini", 1, 3),
                 ("distinct paths", "distinct_path_ratio", 1, 3),
                 ("F per plan", "fitness_mean", 1, 2),
                 ("ms per task", "seconds_per_task", 1000, 2)),
    "plan": (("ms per plan", "plan_seconds_mean", 1000, 3),
             ("median ms", "plan_seconds_median", 1000, 3),
             ("F", "fitness_mean", 1, 2), ("reached", "reached_share", 1, 2),
             ("expansions", "expansions_mean", 1, 0), ("points", "n_points", 1, 0),
             ("multi-path share", "multi_path_share", 1, 3)),
}


def report_lines(report: dict[str, Any]) -> list[str]:
    """The report as text: a table of groups (mean [low, high]) and one of pairs."""
    from crplan.app.tables import format_table

    def cell(m: dict[str, Any] | None, scale: float, digits: int) -> str:
        return "-" if m is None else (f"{m['mean'] * scale:.{digits}f} "
                                      f"[{m['low'] * scale:.{digits}f}, "
                                      f"{m['high'] * scale:.{digits}f}]")

    columns = COLUMNS[report["kind"]]
    groups = [{**{k: g[k] for k in report["group_keys"]}, "seeds": g["seeds"],
               **({"censored": g["censored"]} if report["kind"] == "lifetime" else {}),
               **{head: cell(g[metric], scale, digits)
                  for head, metric, scale, digits in columns}}
              for g in report["groups"]]
    lines = [f"study {report['study']}: {report['cells_done']} cells; mean over seeds "
             f"[bootstrap 95 % interval]", format_table(groups) if groups else "(no cells)"]
    if report["paired"]:
        head, _, scale, digits = next(c for c in columns
                                      if c[1] == PAIRED_METRIC[report["kind"]])
        pairs = [{**{k: v for k, v in p.items() if k not in (
                      "low", "high", "mean_difference", "a_higher", "b_higher", "p_value")},
                  f"a - b {head}": cell({"mean": p["mean_difference"], "low": p["low"],
                                         "high": p["high"]}, scale, digits),
                  "a higher": p["a_higher"], "b higher": p["b_higher"],
                  "p": f"{p['p_value']:.3g}"} for p in report["paired"]]
        lines += ["", f"paired on seeds, by {report['compared']} (Wilcoxon signed-rank)",
                  format_table(pairs)]
    return lines


_finite = finite_or_none  # crplan.app.tables: one rule for JSON output


def _scaled(m: dict[str, Any] | None, factor: float) -> dict[str, Any] | None:
    return None if m is None else {k: v * factor for k, v in m.items()}


def write_report(report: dict[str, Any], out: str | Path) -> list[Path]:
    """``report.md``, ``report.json`` and a figure of the paired metric
    (``tasks_to_maintenance.png`` or ``plan_seconds_mean.png``) into ``out``."""
    o = Path(out)
    o.mkdir(parents=True, exist_ok=True)
    (o / "report.json").write_text(json.dumps(_finite(report), indent=1, default=str,
                                              allow_nan=False))
    (o / "report.md").write_text("```\n" + "\n".join(report_lines(report)) + "\n```\n")
    written = [o / "report.json", o / "report.md"]
    if report["groups"]:
        metric = PAIRED_METRIC[report["kind"]]
        written.append(_plot(report, metric, o / f"{metric}.png"))
    return written


def _plot(report: dict[str, Any], metric: str, out: Path) -> Path:
    """``metric`` per group with its interval (the study's one figure, drawn
    here rather than in :mod:`crplan.plots` to keep it beside the numbers it shows)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    groups = [g for g in report["groups"] if g[metric] is not None]
    labels = [" ".join(f"{k}={g[k]}" for k in report["group_keys"]) for g in groups]
    means = [g[metric]["mean"] for g in groups]
    err = [[m - g[metric]["low"] for m, g in zip(means, groups)],
           [g[metric]["high"] - m for m, g in zip(means, groups)]]
    fig, ax = plt.subplots(figsize=(8, 0.35 * len(groups) + 1.5))
    ax.barh(range(len(groups)), means, xerr=err, color="#4c78a8", capsize=3)
    ax.set_yticks(range(len(groups)), labels, fontsize=8)
    ax.invert_yaxis()
    ax.set_xlabel(f"{metric} (mean over seeds, bootstrap 95 % interval)")
    ax.set_title(f"study {report['study']}")
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out
