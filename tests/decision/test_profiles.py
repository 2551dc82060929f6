"""The criteria profiles, each constant of ``paper`` against the evidence that fixed it.

Evidence is read from the paper's tables as copied into tests/data (not the package
data), and recomputed here by least squares over groups of Table 3 combinations whose
published A* path is the same: within such a group F is linear in the weights, so its
four criterion values can be solved for.
"""

import csv
import json
from pathlib import Path

import numpy as np
import pytest

from crplan.decision.objective import MultiFitness
from crplan.decision.profiles import (
    PAPER_MOTOR_HISTORY,
    PAPER_RADIUS,
    PROFILES,
    get_profile,
    paper_row_is_test,
    paper_segment_fit,
)
from crplan.errors import ParameterError
from crplan.geometry.environments import build_environment

DATA = Path(__file__).resolve().parents[1] / "data"
GOAL = (3, 14, 60, 29)


def _weights():
    rows = csv.DictReader((DATA / "table3_weights.csv").read_text().splitlines())
    return {int(r["combination"]): np.array([float(r[k]) for k in
                                             ("distance", "motor", "mechanical", "accuracy")])
            for r in rows}


def _fitness():
    out = {}
    for r in csv.DictReader((DATA / "table4_fitness.csv").read_text().splitlines()):
        for e in (1, 2):
            out[(e, int(r["sections"]), int(r["combination"]))] = float(r[f"env{e}_astar"])
    return out


def _astar_groups(env_kind, sections):
    """{published A* path (as JSON): [combinations]}."""
    recs = json.loads((DATA / "appendix_paths.json").read_text())["records"]
    groups = {}
    for r in recs:
        if (r["environment"], r["sections"], r["planner"]) == (env_kind, sections, "A*"):
            groups.setdefault(json.dumps(r["paths"]), []).append(r["combination"])
    return {k: sorted(v) for k, v in groups.items()}


def _solve(env_kind, sections, combos):
    """Per-path (f_dist, f_mot, f_mech, f_acc) from the paper's F: least squares."""
    w, f = _weights(), _fitness()
    a = np.array([w[c] for c in combos])
    b = np.array([f[(env_kind, sections, c)] for c in combos])
    x, *_ = np.linalg.lstsq(a, b, rcond=None)
    return x, np.abs(a @ x - b).max()


def _length(env, paths):
    pts = env.points
    return sum(float(np.linalg.norm(np.diff(pts[p], axis=0), axis=1).sum()) for p in paths)


@pytest.mark.parametrize("env_kind,sections", [(1, 2), (1, 4)])
def test_radius_and_motor_history_from_environment1_groups(env_kind, sections):
    # the 9-combination group (2, 3, 6, 8, 10, 11, 13, 14, 15) identifies all four values
    groups = _astar_groups(env_kind, sections)
    paths_json, combos = max(groups.items(), key=lambda kv: len(kv[1]))
    assert len(combos) == 9
    paths = json.loads(paths_json)
    (f_dist, f_mot, f_mech, f_acc), residual = _solve(env_kind, sections, combos)
    assert residual < 0.01
    ours = _length(build_environment(env_kind), paths)
    assert f_dist == pytest.approx(ours * PAPER_RADIUS / 140.0, abs=0.1)  # R = 350
    assert f_dist == pytest.approx(_length(get_profile("paper").environment(env_kind),
                                           paths), abs=0.1)
    moves = sum(len(p) - 1 for p in paths)
    assert f_mot == pytest.approx(PAPER_MOTOR_HISTORY + moves, abs=0.05)
    assert f_acc == pytest.approx(0.0, abs=0.05)  # every section reached
    assert f_mech == pytest.approx(round(f_mech), abs=0.05)  # a sum of counts


def test_environment2_f_mech_equal_f_dist_is_a_least_squares_artifact():
    # the issue read f_mech = f_dist for this group; its weights never tell them apart
    w = _weights()
    for sections in (2, 4):
        groups = _astar_groups(2, sections)
        combos = next(c for c in groups.values() if 15 in c)
        assert combos == [2, 6, 11, 13, 15]
        assert all(w[c][0] == w[c][2] for c in combos)


@pytest.mark.parametrize("sections", [2, 4])
def test_environment2_distance_at_radius_350(sections):
    # group (1, 5, 7, 12) identifies f_dist when f_mot = 6000 + moves and f_acc = 0
    groups = _astar_groups(2, sections)
    paths_json, combos = next((k, v) for k, v in groups.items() if v == [1, 5, 7, 12])
    paths = json.loads(paths_json)
    w, f = _weights(), _fitness()
    moves = sum(len(p) - 1 for p in paths)
    a = np.array([[w[c][0], w[c][2]] for c in combos])
    b = np.array([f[(2, sections, c)] - w[c][1] * (PAPER_MOTOR_HISTORY + moves)
                  for c in combos])
    (f_dist, _), *_ = np.linalg.lstsq(a, b, rcond=None)
    paper_env = get_profile("paper").environment(2)
    assert f_dist == pytest.approx(_length(paper_env, paths), rel=2e-3)
    assert f_dist != pytest.approx(_length(build_environment(2), paths), rel=0.5)


def _implied_mech(env_kind, sections, combos, paths):
    """f_mech each combination's F implies, given the decoded f_dist, f_mot, f_acc = 0."""
    w, f = _weights(), _fitness()
    length = _length(get_profile("paper").environment(env_kind), paths)
    moves = sum(len(p) - 1 for p in paths)
    return [(f[(env_kind, sections, c)] - w[c][0] * length
             - w[c][1] * (PAPER_MOTOR_HISTORY + moves)) / w[c][2] for c in combos]


def test_one_count_table_for_both_robots():
    # Environment 1: sections 1-2 of the 4-section robot take the 2-section robot's
    # paths in A* groups 1 and 2 (sections 3-4 equal): the f_mech differences agree,
    # and every implied f_mech is a whole number (a sum of counts)
    mech = {}
    for s in (2, 4):
        for paths, combos in _astar_groups(1, s).items():
            values = _implied_mech(1, s, combos, json.loads(paths))
            assert max(values) - min(values) < 0.3  # one value per path
            assert np.mean(values) == pytest.approx(round(np.mean(values)), abs=0.1)
            mech[(s, combos[0])] = np.mean(values)
    assert mech[(2, 1)] - mech[(2, 2)] == pytest.approx(186.0, abs=0.1)
    assert mech[(4, 1)] - mech[(4, 2)] == pytest.approx(186.0, abs=0.1)


def test_fitted_counts():
    for kind in (1, 2):
        fit = paper_segment_fit(kind)
        env = get_profile("paper").environment(kind)
        assert fit.counts.shape == (env.n_edges,)
        assert fit.counts.min() >= 0
        assert fit.rank <= len(fit.used)
    assert paper_segment_fit(1).excluded == ()
    # the one row no non-negative table fits (its F is below its path's other terms)
    assert [k for k, _ in paper_segment_fit(2).excluded] == [(2, 2, 6, "ga")]
    assert paper_row_is_test(1, (1, 2, 15, "astar"))
    assert not paper_row_is_test(1, (1, 2, 6, "ga"))  # a path only this row took


def test_paper_profile_evaluates_the_decoded_formulas():
    p = get_profile("paper")
    env = p.environment(1)
    path = [50, 72, 79, 80, 81, 82, 57, 36, 19, 6, 5, 4, 3]
    wear = p.section_wear(env)
    ev = MultiFitness(env, [1, 1, 1, 1], env.points[GOAL[0]], wear=wear,
                      criteria=p.criteria()).evaluate(path)
    assert ev.criteria["motor"] == len(path) - 1  # one per move
    ids = env.edge_ids(np.array(path[:-1]), np.array(path[1:]))
    assert ev.criteria["mechanical"] == pytest.approx(wear.segment_traversals[ids].sum())
    assert ev.criteria["distance"] == pytest.approx(_length(env, [path]))
    assert p.robot_constant([0.1, 0.5, 0.2, 0.2]) == pytest.approx(0.5 * 6000)


def test_default_profile_is_crplan_criteria():
    p = get_profile("default")
    assert p.radius == 140.0
    assert p.section_wear(build_environment(1)) is None
    assert p.robot_constant([1, 1, 1, 1]) == 0.0
    assert [c.name for c in p.criteria()] == ["distance", "motor", "mechanical", "accuracy"]
    assert set(PROFILES) == {"default", "paper"}
    with pytest.raises(ParameterError, match="'nope'"):
        get_profile("nope")


@pytest.mark.parametrize("kind", [1, 2])
def test_paper_sum_identified_along_the_fitting_rows_only(kind):
    """Every path that fixed the counts has an identified sum; a single segment, which
    no published row prices alone, has not; and another count table that fits the same
    rows exactly gives a fitting path the same sum."""
    from crplan.decision.profiles import (
        PAPER_FIT_PLANNERS,
        _fit_system,
        paper_segment_fit,
        paper_sum_identified,
    )
    from crplan.experiments.paper import paper_paths

    fit = paper_segment_fit(kind)
    paths = paper_paths()
    assert all(paper_sum_identified(kind, paths[k]) for k in fit.used)
    env = get_profile("paper").environment(kind)
    a, b = (int(x) for x in env.edges[0])
    assert not paper_sum_identified(kind, [[a, b]])
    keys, rows, _, _, _ = _fit_system(kind, PAPER_FIT_PLANNERS)
    used = rows[[i for i, k in enumerate(keys) if k in set(fit.used)]]
    null = np.linalg.svd(used)[2][np.linalg.matrix_rank(used):]  # counts the rows ignore
    other = fit.counts + null[0]
    assert np.allclose(used @ other, used @ fit.counts)
    k = fit.used[0]
    inc = np.zeros(env.n_edges)
    for path in paths[k]:
        ids = env.edge_ids(np.array(path[:-1]), np.array(path[1:]))
        np.add.at(inc, ids[ids >= 0], 1.0)
    assert inc @ other == pytest.approx(inc @ fit.counts)
