"""The robot's body in a scene: backbones, their composition, clearance, moves."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import quad_vec
from scipy.spatial.transform import Rotation

from crplan.errors import ParameterError
from crplan.geometry.body import Body, section_bound_distance
from crplan.geometry.constant_curvature import arc_point, bend
from crplan.geometry.environments import build_environment
from crplan.geometry.global_environment import GlobalEnvironment
from crplan.geometry.scene import Scene
from crplan.geometry.section import SectionParameters

CC = build_environment("cc")
L = 140.0
EMPTY = Scene.from_dict({"obstacles": []})
# |s| < 1e-9 steps as 0: SPEC §10's closed form (arc_point, the tests' reference) divides
# by theta, which overflows for subnormal angles; body.arc_pose uses a series there
steps = st.floats(-350, 350, allow_nan=False).map(lambda v: 0.0 if abs(v) < 1e-9 else v)
config2 = st.lists(st.lists(steps, min_size=2, max_size=2), min_size=2, max_size=2)


def section_rotation(s1, s2, u=L):
    """The frame at arc length u, independently: a rotation vector (SPEC §10: the axis
    (sin phi, cos phi, 0), the angle theta u / L) -- scipy's, not crplan's Rodrigues."""
    theta, phi = bend(np.array([s1, s2]), SectionParameters())
    return Rotation.from_rotvec(float(theta) * u / L * np.array(
        [np.sin(phi), np.cos(phi), 0.0])).as_matrix()


def integrated_point(s1, s2, u):
    """The backbone point at arc length u by integrating the tangent R(v) e_z."""
    value, _ = quad_vec(lambda v: section_rotation(s1, s2, v)[:, 2], 0.0, u, epsabs=1e-11)
    return value


def homogeneous(s1, s2, u=L):
    t = np.eye(4)
    t[:3, :3] = section_rotation(s1, s2, u)
    t[:3, 3] = integrated_point(s1, s2, u)
    return t


def test_tip_at_hand_checked_points():
    body = Body(CC, 1, EMPTY)
    q = 2 * L / np.pi  # a quarter circle of radius 2 L / pi
    assert np.allclose(body.backbone([[0, 0]])[-1], [0, 0, L])
    assert np.allclose(body.backbone([[350, 0]])[-1], [q, 0, q])
    assert np.allclose(body.backbone([[0, 350]])[-1], [0, -q, q])
    assert np.allclose(body.backbone([[-350, 0]])[-1], [-q, 0, q])
    # 175 steps: 45 degrees; radius 4 L / pi = 178.254 mm: (0.29289 r, 0, 0.70711 r)
    assert np.allclose(body.backbone([[175, 0]])[-1], [52.209, 0, 126.044], atol=2e-3)
    # two sections straight up then the upper one bent a quarter toward +x
    two = Body(CC, 2, EMPTY)
    assert np.allclose(two.backbone([[0, 0], [350, 0]])[-1], [q, 0, L + q])


@settings(max_examples=25, deadline=None)
@given(config2, st.floats(0.05, 1.0))
def test_composition_matches_a_chain_of_homogeneous_transforms(cfg, frac):
    body = Body(CC, 2, EMPTY)
    pts = body.backbone(cfg)
    n = body.n_samples
    lower = homogeneous(*cfg[0])
    # a point of the upper section at arc length frac L: T_1 [p(u); 1]
    k = max(1, int(round(frac * n)))
    u = L * k / n
    expected = lower @ np.append(integrated_point(*cfg[1], u), 1.0)
    assert np.allclose(pts[n + k, :], expected[:3], atol=1e-6)
    # the lower section's samples are its own arc (numerical integration)
    assert np.allclose(pts[k], integrated_point(*cfg[0], u), atol=1e-6)
    # and the closed form of SPEC §10 agrees
    theta, phi = bend(np.array(cfg[0]), SectionParameters())
    assert np.allclose(pts[k], arc_point(theta * u / L, phi, u), atol=1e-9)


def test_tiny_bends_follow_the_series_without_overflow():
    body = Body(CC, 1, EMPTY)
    for s in (1e-320, 1e-200, 1e-7, 1e-3):
        tip = body.backbone([[s, 0]])[-1]
        theta = s * np.pi / 700
        assert np.all(np.isfinite(tip))
        assert np.allclose(tip, [L * theta / 2, 0, L * (1 - theta ** 2 / 6)], rtol=1e-12,
                           atol=1e-12)


def test_samples_at_most_two_mm_apart_along_the_arc():
    body = Body(CC, 3, EMPTY)
    assert L / body.n_samples <= 2.0
    pts = body.backbone([[350, -350], [-210, 70], [0, 350]])
    assert np.linalg.norm(np.diff(pts, axis=0), axis=1).max() <= 2.0 + 1e-9


def test_rigid_rods_compose_like_the_rotating_global_environment():
    for kind in (1, 2):
        env = build_environment(kind)
        body = Body(env, 2, EMPTY)
        g = GlobalEnvironment.uniform(env, 2, "rotate")
        rng = np.random.default_rng(kind)
        for idx in rng.integers(0, env.n_points, size=(10, 2)):
            pts = body.backbone_of_indices(idx)
            ends = g.section_points(idx)
            assert np.allclose(pts[body.n_samples], ends[1])
            assert np.allclose(pts[-1], ends[2])
            if kind == 2:  # one point per motor-position pair (Environment 1 has two
                # families that reach different points at the same motor positions)
                assert np.allclose(body.backbone(body.stop_steps[idx]), pts)


def dense_clearance(cfg, scene, per_section=2800):
    """Clearance by brute force: the chain of homogeneous transforms, 0.05 mm apart."""
    pts = [np.zeros(3)]
    frame = np.eye(4)
    for s1, s2 in cfg:
        theta, phi = bend(np.array([s1, s2]), SectionParameters())
        u = np.linspace(0, L, per_section + 1)[1:]
        local = arc_point(theta * u / L, np.full_like(u, phi), u)
        pts.append(local @ frame[:3, :3].T + frame[:3, 3])
        frame = frame @ homogeneous(s1, s2)
    return float(scene.distance(np.vstack(pts)).min() - scene.body_radius)


scenes = st.lists(st.tuples(st.floats(-250, 250), st.floats(-250, 250), st.floats(0, 300),
                            st.floats(5, 60)), min_size=1, max_size=3)


@settings(max_examples=30, deadline=None)
@given(config2, scenes)
def test_clearance_against_brute_force_dense_sampling(cfg, spheres):
    scene = Scene.from_dict({"obstacles": [
        {"type": "sphere", "center": [x, y, z], "radius": r} for x, y, z, r in spheres]})
    body = Body(CC, 2, scene)
    dense = dense_clearance(cfg, scene)
    got = body.clearance(cfg)
    # the samples are among the dense points; between samples the body is within half
    # a spacing of one
    assert dense - 1e-6 <= got <= dense + body.spacing / 2 + 1e-6


@settings(max_examples=40, deadline=None)
@given(st.integers(0, CC.n_points - 1), st.integers(0, CC.n_points - 1), scenes,
       st.floats(0.0, 120.0))
def test_chunk_bound_is_exact_below_enough_and_a_lower_bound_above(lower, upper, spheres,
                                                                   enough):
    """The planner's quick clearance (chunks of samples skipped behind a ball around
    their middle sample) against every sample measured."""
    scene = Scene.from_dict({"obstacles": [
        {"type": "sphere", "center": [x, y, z], "radius": r} for x, y, z, r in spheres]})
    body = Body(CC, 2, scene)
    # the upper section's base frame: the lower section's tip frame
    frames = np.stack([np.eye(3), body.rotations[lower]])
    bases = np.stack([np.zeros(3), body.tips[lower]])
    spheres_a, boxes, cylinders = scene.arrays
    got = section_bound_distance(frames, bases, 1, body.samples, upper, body.chunk_radii,
                                 spheres_a, boxes, cylinders, enough)
    points = bases[1] + body.samples[upper] @ frames[1].T
    exact = scene.distance(points).min()
    if exact < enough:
        assert got == pytest.approx(exact, abs=1e-9)
    else:
        assert enough - 1e-9 <= got <= exact + 1e-9


@settings(max_examples=40, deadline=None)
@given(config2, st.integers(0, 1), st.integers(0, 1), st.floats(-20, 20))
def test_step_bound_holds_for_every_sample(cfg, section, motor, delta):
    body = Body(CC, 2, EMPTY)
    moved = np.array(cfg)
    moved[section, motor] = np.clip(moved[section, motor] + delta, -350, 350)
    actual = abs(moved[section, motor] - cfg[section][motor])
    shift = np.linalg.norm(body.backbone(moved) - body.backbone(cfg), axis=1).max()
    assert shift <= body.step_bound(section) * actual + 1e-9
    # and the bound is not loose by much: the tip moves nearly that far at times
    assert body.step_bound(0) == pytest.approx(np.pi / 700 * L * 1.5)


def test_move_clearance_is_the_minimum_over_every_intermediate_step():
    scene = Scene.from_dict({"obstacles": [
        {"type": "box", "min": [60, -40, 160], "max": [120, 40, 220]}]})
    body = Body(CC, 2, scene)
    a = int(np.flatnonzero((CC.grid_coordinates == [0, 0]).all(axis=1))[0])
    b = int(np.flatnonzero((CC.grid_coordinates == [1, 0]).all(axis=1))[0])
    got = body.move_clearance([a, a], 0, b)
    brute = min(body.clearance([[s, 0], [0, 0]]) for s in range(0, 71))
    assert got == pytest.approx(brute, abs=1e-9)
    ends = min(body.clearance_of_indices([a, a]), body.clearance_of_indices([b, a]))
    assert got <= ends


def test_rod_moves_turn_between_the_stops():
    env = build_environment(2)
    scene = Scene.from_dict({"obstacles": [
        {"type": "sphere", "center": [0, 0, 300], "radius": 30}]})
    body = Body(env, 2, scene)
    u = env.straight_up
    v = int(env.neighbours(u)[0])
    got = body.move_clearance([u, u], 1, v)
    assert got <= min(body.clearance_of_indices([u, u]), body.clearance_of_indices([u, v]))


def test_bad_configurations_are_refused():
    body = Body(CC, 2, EMPTY)
    with pytest.raises(ParameterError, match="expected 2 pairs"):
        body.clearance([[0, 0]])
    with pytest.raises(ParameterError, match="350"):
        body.clearance([[0, 400], [0, 0]])
    with pytest.raises(ParameterError, match="not a stop"):
        body.indices_of_steps([[35, 0], [0, 0]])
    with pytest.raises(ParameterError, match="not a move"):
        body.move_clearance([0, 0], 0, 100)


@pytest.mark.parametrize("kind,m,n_sections", [("cc", 70, 2), ("cc", 70, 3), (2, None, 2)])
def test_end_tip_travel_bounds_every_move_and_is_attained_below_the_top(kind, m, n_sections):
    """The bound of each section's move on the end tip's travel: never more than the end
    tip really moves, whatever the other sections' stops; for the top section its chord
    exactly, for the one below it the least over the top section's stops (attained)."""
    env = (build_environment(kind, SectionParameters(steps_per_move=m)) if m
           else build_environment(kind))
    body = Body(env, n_sections, Scene.from_dict({"obstacles": []}))
    bound = body.end_tip_travel
    assert bound.shape == (n_sections, env.n_edges)
    rng = np.random.default_rng(7)
    end = lambda idx: body.backbone_of_indices(idx)[-1]  # noqa: E731
    top, below = n_sections - 1, n_sections - 2
    for e in rng.choice(env.n_edges, 12, replace=False):
        a, b = (int(v) for v in env.edges[e])
        rest = [int(v) for v in rng.integers(0, env.n_points, n_sections)]
        for k in range(n_sections):
            x, y = list(rest), list(rest)
            x[k], y[k] = a, b
            assert np.linalg.norm(end(y) - end(x)) >= bound[k, e] - 1e-9
        x, y = list(rest), list(rest)
        x[top], y[top] = a, b
        assert np.linalg.norm(end(y) - end(x)) == pytest.approx(bound[top, e], abs=1e-9)
        moved = []
        for q in range(env.n_points):
            x, y = list(rest), list(rest)
            x[below], y[below], x[top], y[top] = a, b, q, q
            moved.append(np.linalg.norm(end(y) - end(x)))
        assert min(moved) == pytest.approx(bound[below, e], abs=1e-9)
    assert not bound[:below].any()  # lower sections: no bound
