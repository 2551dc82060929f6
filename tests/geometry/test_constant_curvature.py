"""The constant-curvature workspace (SPEC §10) against independent computations."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.sparse.csgraph import dijkstra

from crplan.decision.objective import MultiFitness
from crplan.geometry.constant_curvature import (
    ConstantCurvatureEnvironment,
    arc_point,
    bend,
    compare_models,
    tip_frame,
    tips,
)
from crplan.geometry.environments import build_environment
from crplan.geometry.global_environment import GlobalEnvironment
from crplan.geometry.section import SectionParameters
from crplan.planners import PLANNERS, make_planner
from tests.conftest import validate_path

SEC = SectionParameters()
L = SEC.radius


def test_tip_at_hand_checked_motor_positions():
    q = L / (np.pi / 2)  # one motor at 350 steps: a quarter circle of radius 2L/pi
    assert np.allclose(tips(np.array([0, 0]), SEC), [0, 0, L])
    assert np.allclose(tips(np.array([350, 0]), SEC), [q, 0, q])  # motor 1 toward +x
    assert np.allclose(tips(np.array([0, 350]), SEC), [0, -q, q])  # motor 2 toward -y
    assert np.allclose(tips(np.array([-350, 0]), SEC), [-q, 0, q])
    # both motors: the hypotenuse of the two bends, in the plane between them
    theta, phi = bend(np.array([175, 175]), SEC)
    assert theta == pytest.approx(np.hypot(np.pi / 4, np.pi / 4))
    assert phi == pytest.approx(np.pi / 4)


def _integrated_tip(theta, phi, length, n=20_000):
    """The backbone integrated: the tangent at arc length u is the base z axis turned by
    theta u / L about (sin phi, cos phi, 0); midpoint rule."""
    u = (np.arange(n) + 0.5) / n * length
    frames = tip_frame(theta * u / length, np.full(n, phi))
    return (frames[:, :, 2] * (length / n)).sum(axis=0)


@settings(max_examples=40, deadline=None)
@given(s1=st.integers(-350, 350), s2=st.integers(-350, 350))
def test_tip_equals_the_integrated_backbone(s1, s2):
    theta, phi = bend(np.array([s1, s2]), SEC)
    assert np.allclose(arc_point(theta, phi, L), _integrated_tip(theta, phi, L), atol=1e-6)
    # a backbone point at arc length u: the same with u and theta u / L
    assert np.allclose(arc_point(theta * 0.3, phi, 0.3 * L),
                       _integrated_tip(theta * 0.3, phi, 0.3 * L), atol=1e-6)


@settings(max_examples=40, deadline=None)
@given(s1=st.integers(-350, 350), s2=st.integers(-350, 350))
def test_tip_frame_is_a_rotation_onto_the_tangent(s1, s2):
    theta, phi = bend(np.array([s1, s2]), SEC)
    r = tip_frame(theta, phi)
    assert np.allclose(r @ r.T, np.eye(3), atol=1e-12)
    assert np.linalg.det(r) == pytest.approx(1.0)
    h = 1e-6  # the tangent: d tip / d u at u = L
    ahead = arc_point(theta * (1 + h), phi, L * (1 + h))
    behind = arc_point(theta * (1 - h), phi, L * (1 - h))
    tangent = (ahead - behind) / np.linalg.norm(ahead - behind)
    assert np.allclose(r @ [0, 0, 1], tangent, atol=1e-6)


def test_sections_compose_as_a_chain_of_homogeneous_transforms():
    env = build_environment("cc", SectionParameters(steps_per_move=35))
    g = GlobalEnvironment.uniform(env, 3, "rotate")
    rng = np.random.default_rng(4)
    for _ in range(20):
        idx = [int(x) for x in rng.integers(env.n_points, size=3)]
        t = np.eye(4)
        for i in idx:
            theta, phi = bend(env.grid_coordinates[i] * 35, env.section)
            step = np.eye(4)
            step[:3, :3] = tip_frame(theta, phi)
            step[:3, 3] = arc_point(theta, phi, L)
            t = t @ step
        assert np.allclose(g.tip(idx), t[:3, 3], atol=1e-9)


def test_workspace_is_the_full_motor_grid_one_motor_per_edge():
    for m, side in ((70, 11), (35, 21)):
        env = ConstantCurvatureEnvironment.build(SectionParameters(steps_per_move=m))
        assert env.n_points == side * side
        assert env.n_edges == 2 * side * (side - 1)
        steps = env.motor_position_tables()[0]
        d = np.abs(steps[env.edges[:, 0]] - steps[env.edges[:, 1]])
        moved = np.where(d[:, 0] > 0, 1, 2)
        assert np.array_equal(moved, env.edge_motor)  # one motor moves, by m steps
        assert np.all(d.sum(axis=1) == m)
        assert np.allclose(env.points, tips(steps, env.section))  # index order: (y, x, z)
        r = np.round(env.points, 9) + 0.0  # the index order's rounding (1e-9 mm)
        order = np.lexsort((r[:, 2], r[:, 0], r[:, 1]))
        assert np.array_equal(order, np.arange(env.n_points))


def test_rigid_rod_against_constant_curvature_as_spec_measured():
    one = compare_models(build_environment(1))
    assert one["pairs"] == 242
    assert round(one["mean_mm"], 1) == 79.2 and round(one["max_mm"], 1) == 111.0
    two = compare_models(build_environment(2))
    assert two["pairs"] == 61
    assert round(two["mean_mm"], 1) == 77.4 and round(two["max_mm"], 1) == 131.5
    # one motor alone: the same bend angle, so the tips differ only by the rod's chord
    steps, rod = build_environment(1).motor_pairs()
    alone = (steps == 0).any(axis=1)
    assert np.allclose(np.linalg.norm(rod[alone], axis=1), L)


@pytest.mark.parametrize("name", sorted(PLANNERS))
def test_every_planner_plans_on_it(name):
    env = build_environment("cc")
    obj = MultiFitness(env, [1, 1, 1, 1], env.points[0])
    found = make_planner(name).plan_section(obj, env.straight_up, 0, np.random.default_rng(1))
    validate_path(env, found.path, env.straight_up)
    if name == "optimal":
        best = dijkstra(env.to_scipy(obj.edge_weight), indices=env.straight_up)[0]
        assert obj.evaluate(found.path).fitness == pytest.approx(best, rel=1e-12)


def test_cli_knows_the_workspace_and_compares_the_models(capsys):
    import json

    from crplan.cli.main import main

    assert main(["env", "info", "--env", "cc", "--json"]) == 0
    info = json.loads(capsys.readouterr().out)
    assert info["environment"] == "cc" and info["points"] == 121
    assert main(["env", "info", "--env", "cc"]) == 0
    assert "121 points, 220 edges" in capsys.readouterr().out
    assert main(["env", "compare-models", "--env", "1", "--json"]) == 0
    result = json.loads(capsys.readouterr().out)
    assert result["pairs"] == 242 and round(result["max_mm"], 1) == 111.0
    assert main(["plan", "--env", "cc", "--sections", "2", "--start", "60,60",
                 "--goal", "0,120", "--planner", "optimal", "--json"]) == 0
    plan = json.loads(capsys.readouterr().out)
    assert plan["environment"] == "cc" and plan["reached"]
