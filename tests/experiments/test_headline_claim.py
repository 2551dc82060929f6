"""The headline claim's verdict ("the GA's diversity lengthens the time to maintenance")
on small synthetic lifetimes whose answer is known by construction."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.stats import t as student

from crplan.experiments import resilience as R


def _unit(env, label, seed, first, segment, motor, tasks=100):
    return {"environment": env, "sections": 2, "setting": label, "seed": seed,
            "tasks": tasks, "tasks_to_maintenance": first,
            "tasks_to_segment_limit": segment, "tasks_to_motor_limit": motor,
            "mean_extra_distance": 0.0, "segment_wear_gini": 0.0}


def _lifetimes(env, c, ga, astar):
    """Units of the GA and A* under combination ``c``: ``ga``/``astar`` are per seed
    (segment limit task, motor limit task); the first is their minimum."""
    units = []
    for label, runs in ((f"ga, combination {c}", ga), (f"astar, combination {c}", astar)):
        for seed, (seg, mot) in enumerate(runs):
            first = min(x for x in (seg, mot) if x is not None) if (seg or mot) else None
            units.append(_unit(env, label, seed, first, seg, mot))
    return units


def _by(rows, env, c, measure):
    return next(r for r in rows if (r["environment"], r["combination"],
                                    r["maintenance by"]) == (env, c, measure))


def test_each_limit_apart_and_the_first_by_construction():
    # GA: segments last 20 tasks longer on every seed, but its motors wear out 30 sooner
    ga = [(70, 40), (82, 51), (64, 38), (90, 60)]
    astar = [(50, 70), (62, 81), (44, 68), (70, 90)]
    rows = R.headline_verdicts(_lifetimes(2, 3, ga, astar))
    seg = _by(rows, 2, 3, "segment traversals")
    mot = _by(rows, 2, 3, "motor steps")
    first = _by(rows, 2, 3, "first of both limits")
    assert (seg["mean_difference"], seg["verdict"]) == (20.0, "holds")
    assert (seg["seeds_ga_longer"], seg["seeds_ga_shorter"]) == (4, 0)
    assert (mot["mean_difference"], mot["verdict"]) == (-30.0, "does not hold")
    # first of both: GA min(seg, motor) = motor; A* min = segments: 40-50, 51-62, ...
    d = np.array([40 - 50, 51 - 62, 38 - 44, 60 - 70], dtype=float)
    assert first["mean_difference"] == pytest.approx(d.mean())
    half = student.ppf(0.975, 3) * d.std(ddof=1) / 2
    assert (first["t95_low"], first["t95_high"]) == pytest.approx(
        (d.mean() - half, d.mean() + half))
    assert first["verdict"] == "does not hold"
    claim = R.headline_claims(rows)
    assert len(claim) == 1 and claim[0]["claim"].startswith(R.HEADLINE)
    assert "Environment 2, combination 3" in claim[0]["claim"]
    assert claim[0]["verdict"] == ("does not hold (segment traversals: holds; "
                                   "motor steps: does not hold)")
    assert "paired t 95 % interval" in claim[0]["numbers"]


def test_a_difference_that_changes_sign_is_not_shown():
    ga = [(60, None), (40, None), (55, None)]
    astar = [(50, None), (50, None), (50, None)]
    rows = R.headline_verdicts(_lifetimes(1, 1, ga, astar))
    seg = _by(rows, 1, 1, "segment traversals")
    assert seg["t95_low"] < 0 < seg["t95_high"] and seg["verdict"] == "not shown"
    # no motor limit reached: every lifetime counts as its 100 tasks, no difference
    mot = _by(rows, 1, 1, "motor steps")
    assert (mot["mean_difference"], mot["not_due"], mot["verdict"]) == (0.0, 6, "not shown")


def test_one_seed_gives_no_interval_and_no_verdict():
    rows = R.headline_verdicts(_lifetimes(2, 1, [(90, 90)], [(10, 10)]))
    assert all(r["t95_low"] is None and r["verdict"] == "not shown" for r in rows)
    assert "no interval (one seed)" in R.headline_claims(rows)[0]["numbers"]


def test_rows_per_environment_and_combination_paired_on_common_seeds():
    units = (_lifetimes(1, 1, [(60, 60), (61, 61)], [(50, 50), (50, 50)])
             + _lifetimes(2, 3, [(30, 30), (31, 31), (99, 99)], [(50, 50), (52, 52)]))
    rows = R.headline_verdicts(units)
    assert sorted({(r["environment"], r["combination"]) for r in rows}) == [(1, 1), (2, 3)]
    e2 = _by(rows, 2, 3, "segment traversals")
    assert e2["seeds"] == 2 and e2["mean_difference"] == -20.5  # seed 2: no A* partner
    assert _by(rows, 1, 1, "segment traversals")["verdict"] == "holds"
    assert [c["claim"].split("(")[1] for c in R.headline_claims(rows)] == [
        "Environment 1, combination 1)", "Environment 2, combination 3)"]
