"""Every figure crplan draws, rendered on small inputs and checked for what a test can
see: legend entries unique, axis labels on every axes that has ticks, numbers in bars at
8 pt or more, equal aspect (mm alike on every axis) in 3-D views, titles that name one
seed as one seed, and the compare-models figure's list equal to the text's."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

from crplan.experiments import paper as P  # noqa: E402
from crplan.geometry.environments import build_environment  # noqa: E402
from crplan.geometry.global_environment import GlobalEnvironment  # noqa: E402
from crplan.plots import environment as E  # noqa: E402
from crplan.plots import experiments as F  # noqa: E402
from crplan.plots import models as M  # noqa: E402

ROBOTS = [(1, 2), (1, 4), (2, 2), (2, 4)]


@pytest.fixture()
def figures(monkeypatch):
    """The figures a plot function made, kept open (its ``plt.close`` is a no-op
    here) for the test to read; closed at the end."""
    real_close = plt.close
    monkeypatch.setattr(plt, "close", lambda *a, **k: None)
    before = set(plt.get_fignums())

    def made() -> list[plt.Figure]:
        return [plt.figure(n) for n in plt.get_fignums() if n not in before]

    yield made
    for n in set(plt.get_fignums()) - before:
        real_close(n)


def _legend_texts(fig: plt.Figure) -> list[list[str]]:
    legends = [ax.get_legend() for ax in fig.axes] + list(fig.legends)
    return [[t.get_text() for t in leg.get_texts()] for leg in legends if leg is not None]


def check_figure(fig: plt.Figure) -> None:
    """What every figure must show: each legend's entries once; labels on every axes
    with ticks; bar numbers >= 8 pt; 3-D axes in equal aspect."""
    for texts in _legend_texts(fig):
        assert len(texts) == len(set(texts)), f"a legend lists an entry twice: {texts}"
    for ax in fig.axes:
        if ax.get_label() == "<colorbar>" or not ax.get_visible():
            continue
        if hasattr(ax, "get_zlim"):
            ranges = np.array([np.ptp(ax.get_xlim()), np.ptp(ax.get_ylim()),
                               np.ptp(ax.get_zlim())])
            box = np.asarray(ax.get_box_aspect())
            assert np.allclose(box / box[0], ranges / ranges[0], rtol=0.02), (
                f"3-D axes not in equal aspect: box {box}, data ranges {ranges}")
            assert ax.get_xlabel() and ax.get_ylabel()
            continue
        for t in ax.texts:
            if t.get_text():
                    assert t.get_fontsize() >= 8, f"text {t.get_text()!r} at {t.get_fontsize()} pt"
        if len(ax.get_xticks()) == 0 and len(ax.get_yticks()) == 0:
            continue  # a picture without scales (Figs. A1-A2's panels)
        assert ax.get_xlabel(), f"axes {ax.get_title()!r} without an x label"
        assert any(a.get_ylabel() for a in ax.get_shared_y_axes().get_siblings(ax)), (
            f"axes {ax.get_title()!r} without a y label")


def _table4_rows() -> list[dict]:
    rows = []
    for e, s in ROBOTS:
        for c in P.COMBINATIONS:
            rows.append({"environment": e, "sections": s, "combination": c,
                         "ga_mean": 50.0 + c, "astar": 40.0 + c, "optimal": 39.0 + c,
                         "paper_ga": 600.0 + c, "paper_astar": 500.0 + c,
                         "ga_reached_share": 0.0 if c % 2 else 1.0,
                         "ga_over_astar": 1.2, "paper_ga_over_astar": 1.1})
    return rows


def test_table4_puts_crplans_f_and_the_papers_on_axes_of_their_own(tmp_path, figures):
    F.plot_table4(_table4_rows(), tmp_path / "t4.png", seeds=1)
    (fig,) = figures()
    check_figure(fig)
    labels = [ax.get_ylabel() for ax in fig.axes]
    assert sum("default profile" in y for y in labels) == 4
    assert sum("the paper's" in y for y in labels) == 4
    ours = next(ax for ax in fig.axes if "default profile" in ax.get_ylabel())
    theirs = next(ax for ax in fig.axes if "the paper's" in ax.get_ylabel())
    assert max(b.get_height() for b in ours.patches) < 100 < min(
        b.get_height() for b in theirs.patches if b.get_height() > 0)
    # the GA's bars hatched where it did not reach the goal (odd combinations), and keyed
    ga = [b for b in ours.patches if b.get_facecolor()[:3] == pytest.approx(
        matplotlib.colors.to_rgb("#1f77b4"))]
    assert sum(bool(b.get_hatch()) for b in ga) >= 8
    legend = _legend_texts(fig)
    assert any("did not reach the goal" in t for texts in legend for t in texts)
    assert any("GA (one seed)" in t for texts in legend for t in texts)


def _task_rows(seeds: int) -> list[dict]:
    rows = []
    for s in (2, 4):
        for c in P.COMBINATIONS:
            rows.append({"environment": 1, "sections": s, "combination": c, "seeds": seeds,
                         "astar_better_mean": 5.0, "equal_mean": 3.0, "ga_better_mean": 2.0})
    return rows


def test_task_counts_name_one_seed_as_one_and_write_legible_numbers(tmp_path, figures):
    F.plot_task_counts(_task_rows(1), 1, tmp_path / "f19.png", "0-0")
    (fig,) = figures()
    check_figure(fig)
    assert "seed 0)" in fig._suptitle.get_text() and "0-0" not in fig._suptitle.get_text()
    assert "mean over seeds" not in fig.axes[0].get_ylabel()
    numbers = [t for ax in fig.axes for t in ax.texts if t.get_text()]
    assert numbers and min(t.get_fontsize() for t in numbers) >= 8
    F.plot_task_counts(_task_rows(3), 1, tmp_path / "f19b.png", "0-2")
    fig3 = figures()[-1]
    assert "seeds 0-2" in fig3._suptitle.get_text()
    assert "mean over seeds" in fig3.axes[0].get_ylabel()


def test_appendix_paths_have_a_key_for_the_sections(tmp_path, figures):
    start, goal = P.START, P.GOAL
    rows = [{"environment": 1, "sections": 2, "combination": c,
             "ga_paths": [[[start[0]], [start[1]]]], "astar_paths": [[start[0]], [goal[1]]]}
            for c in P.COMBINATIONS]
    F.plot_appendix_paths(rows, 1, tmp_path / "a1.png", start, goal, 2)
    (fig,) = figures()
    check_figure(fig)
    (key,) = _legend_texts(fig)
    assert key[:2] == ["section 1", "section 2"] and "goal" in key


def test_environment_views_are_in_equal_aspect(tmp_path, figures):
    env = build_environment(1)
    E.plot_environment(env, tmp_path / "e.png")
    genv = GlobalEnvironment([env, env])
    E.plot_global_environment(genv, 48, tmp_path / "g.png")
    E.plot_paths(genv, [("astar", [[50, 51], [47, 48]])], tmp_path / "p.png", goals=[3, 14])
    made = figures()
    assert len(made) == 3
    for fig in made:
        check_figure(fig)
    paths = made[2]
    expected = [{"astar start 50", "astar end 51", "section 1 goal 3"},
                {"astar start 47", "astar end 48", "section 2 goal 14"}]
    for want, texts in zip(expected, _legend_texts(paths), strict=True):  # every panel
        assert want <= set(texts)


def test_compare_models_figure_lists_what_the_text_lists(tmp_path, figures):
    from crplan.geometry.constant_curvature import compare_models

    env = build_environment(1)
    M.plot_model_comparison(env, tmp_path / "m.png")
    (fig,) = figures()
    check_figure(fig)
    box = next(t.get_text() for ax in fig.axes for t in ax.texts
               if t.get_text().startswith("largest differences"))
    listed = box.splitlines()[1:]
    text = [f"{k}: motors ({r['motor_steps'][0]}, {r['motor_steps'][1]}) steps, "
            f"{r['distance_mm']:.1f} mm" for k, r in enumerate(compare_models(env)["largest"], 1)]
    assert listed == text
    assert len({tuple(r["motor_steps"]) for r in compare_models(env)["largest"]}) == 5


def test_the_other_report_figures(tmp_path, figures):
    t5 = [{"environment": e, "sections": s, "planner": n, "seconds": 1e-3,
           "paper_seconds": 0.5} for e, s in ROBOTS for n in ("ga", "astar", "optimal")]
    F.plot_table5(t5, tmp_path / "t5.png")
    res = [{"environment": e, "planner": n, "points_per_arc": a, "points": 10 * a,
            "seconds": 1e-4 * a} for e in (1, 2) for n in ("ga", "astar") for a in (11, 21)]
    F.plot_resolution(res, tmp_path / "r.png")
    F.plot_table4_ratio(_table4_rows(), tmp_path / "t4r.png", seeds=3)
    parts = ["distance", "motor", "robot constant"]
    breakdown = [{"profile": "default", "environment": e, "sections": s, "planner": n,
                  "combination": c, "F": 3.0, "distance": 1.0, "motor": 1.5,
                  "robot constant": 0.5}
                 for e, s in ROBOTS for n in ("astar", "ga") for c in P.COMBINATIONS]
    F.plot_breakdown(breakdown, parts, tmp_path / "b.png")
    env = build_environment(2)
    lifetimes = [{"setting": name, "history": [{"task": t, "max_segment_wear": t}
                                               for t in (1, 5, 9)],
                  "traversals": [list(range(env.n_edges)), list(range(env.n_edges))],
                  "motor_steps": [[10, 20], [30, 40]]} for name in ("ga", "astar")]
    F.plot_wear_over_time(lifetimes, 8, tmp_path / "w.png")
    F.plot_wear_maps(lifetimes, 2, tmp_path / "m.png")
    F.plot_motor_usage(lifetimes, tmp_path / "u.png")
    made = figures()
    maps = made[-2]  # every section of every setting: 2 x 2 panels
    assert [ax.get_title() for ax in maps.axes if ax.get_label() != "<colorbar>"] == [
        f"{name}\nsection {k}: max {env.n_edges - 1}" for name in ("ga", "astar")
        for k in (1, 2)]
    assert len(made) == 7
    for fig in made:
        check_figure(fig)


def test_figures_are_written(tmp_path):
    out = F.plot_table4(_table4_rows(), tmp_path / "sub" / "t4.png", seeds=2)
    assert Path(out).stat().st_size > 10_000


def test_a_plan_to_a_goal_point_draws_the_tip_error_the_text_gives(tmp_path, figures, capsys):
    from crplan.cli.main import main

    out = tmp_path / "gp.png"
    assert main(["plan", "--env", "2", "--goal-point", "100,50,150", "--weights",
                 "0.45,0.05,0.05,0.45", "--planner", "optimal", "--plot", str(out)]) == 0
    text = capsys.readouterr().out
    error = float(text.split("tip error ")[1].split(" mm")[0])
    (fig,) = figures()
    check_figure(fig)
    tip_panel = _legend_texts(fig)[-1]
    assert f"tip error {error:.1f} mm" in tip_panel
    assert "goal point (100, 50, 150) mm" in tip_panel


def test_a_whole_body_plan_draws_the_obstacles_and_the_body_in_equal_aspect(tmp_path, figures):
    from crplan.geometry.body import Body
    from crplan.geometry.scene import Scene
    from crplan.geometry.section import SectionParameters
    from crplan.plots.whole_body import plot_whole_body

    env = build_environment("cc", SectionParameters(steps_per_move=175))
    scene = Scene.from_dict({"obstacles": [
        {"type": "sphere", "center": [60, 0, 250], "radius": 25},
        {"type": "box", "min": [-100, -100, 0], "max": [-80, -80, 40]},
        {"type": "cylinder", "base": [80, 80, 0], "axis": [0, 0, 1], "radius": 10,
         "height": 60}], "body_radius": 15})
    body = Body(env, 2, scene)
    up = env.straight_up
    plot_whole_body(body, [[up, up], [up, 0]], tmp_path / "wb.png")
    (fig,) = figures()
    check_figure(fig)
    (legend,) = _legend_texts(fig)
    assert {"section 1 at the start", "section 2 at the end", "end tip's path"} <= set(legend)
    assert "among 3 obstacle(s); body radius 15 mm" in fig.axes[0].get_title()
