import math

import networkx as nx
import numpy as np
import pytest

from crplan.errors import IndexOutOfRange, InvalidPath, ParameterError
from crplan.geometry.environments import build_environment
from crplan.geometry.section import SectionParameters, valid_steps_per_move
from crplan.geometry.two_stage import MOTOR1_FIRST, MOTOR2_FIRST, MULTI_PATH


def test_environment_1_default_counts(env1):
    info = env1.info()
    assert info["points"] == 165
    assert info["edges"] == 180
    assert info["multi_path"] == 37
    assert info["single_path"] == {"motor1_first": 64, "motor2_first": 64}
    assert info["straight_up"] == 82
    assert np.allclose(env1.points[82], [0, 0, 140])


def test_environment_2_default_counts(env2):
    assert env2.n_points == 61
    assert env2.straight_up == 30
    assert np.allclose(env2.points[30], [0, 0, 140])
    assert env2.class_counts() == {"multi_path": 61}
    assert env2.info()["single_path"] == {"motor1_first": 0, "motor2_first": 0}
    # rows of 1-3-5-7-9-11-9-7-5-3-1 points by motor 2 coordinate
    j = env2.grid_coordinates[:, 1]
    assert np.bincount(j + 5).tolist() == [1, 3, 5, 7, 9, 11, 9, 7, 5, 3, 1]


@pytest.mark.parametrize("m,k", [(35, 10), (7, 50), (175, 2), (350, 1)])
def test_counts_at_other_resolutions(m, k):
    section = SectionParameters(steps_per_move=m)
    assert section.activations_to_quarter == k
    e1 = build_environment(1, section)
    side = 2 * k + 1
    per_family = side * side - 2 * (side - 1)  # the +-90 degree arcs collapse to a point
    equator = 4 * (k - 1) if k > 1 else 0
    multi = (2 * side - 1) + equator
    assert e1.n_points == 2 * per_family - multi
    assert e1.class_counts()["multi_path"] == multi
    assert e1.class_counts()["motor1_first"] == e1.class_counts()["motor2_first"]
    assert e1.straight_up == e1.n_points // 2
    assert np.allclose(e1.points[e1.straight_up], [0, 0, 140])
    e2 = build_environment(2, section)
    assert e2.n_points == 2 * k * k + 2 * k + 1
    assert np.allclose(e2.points[e2.straight_up], [0, 0, 140])


def test_hardware_limit_counts():
    section = SectionParameters(steps_per_move=1)
    assert build_environment(1, section).n_points == 977_205
    assert build_environment(2, section).n_points == 245_701


def test_all_points_on_the_sphere(env1, env2):
    for env in (env1, env2):
        assert np.allclose(np.linalg.norm(env.points, axis=1), 140)
        assert env.points[:, 2].min() >= -1e-9


def test_index_order_is_y_x_z(env1):
    p = np.round(env1.points, 9)
    keys = list(zip(p[:, 1], p[:, 0], p[:, 2]))
    assert keys == sorted(keys)


def test_points_a_and_b_of_the_paper(env1):
    """SPEC §1: a activations of motor 1 then a of motor 2."""
    r = 140.0
    for a_steps in (1, 2, 3):
        a = a_steps * math.pi / 10
        A = np.array([r * math.sin(a), 0, r * math.cos(a)])
        B = np.array([r * math.sin(a), -r * math.cos(a) * math.sin(a), r * math.cos(a) ** 2])
        ia = int(np.argmin(np.linalg.norm(env1.points - A, axis=1)))
        ib = int(np.argmin(np.linalg.norm(env1.points - B, axis=1)))
        assert np.allclose(env1.points[ia], A)
        assert np.allclose(env1.points[ib], B)
        assert env1.motor_coordinates(ib)["motor1_first"] == [a_steps, a_steps]
        # from A, moving motor 2 step by step along the additional arc reaches B
        path = [ia]
        for _ in range(a_steps):
            nxt = [n for n in env1.neighbours(path[-1])
                   if env1.edge_motor[env1.edge_ids([path[-1]], [n])[0]] == 2
                   and env1.motor_coordinates(n)["motor1_first"] is not None
                   and env1.motor_coordinates(n)["motor1_first"][1]
                   == env1.motor_coordinates(path[-1])["motor1_first"][1] + 1]
            path.append(int(nxt[0]))
        assert path[-1] == ib


def test_edges_move_one_motor_by_one_activation(env1, env2):
    for env in (env1, env2):
        assert set(np.unique(env.edge_motor)) == {1, 2}
        assert np.all(env.edge_steps == 70)
        assert np.all(env.edges[:, 0] < env.edges[:, 1])


def test_env1_edges_are_arcs_of_one_activation(env1):
    # an 18 degree turn on an arc of radius at most R: chords at most 2 R sin(9 deg)
    assert env1.edge_lengths().max() == pytest.approx(2 * 140 * math.sin(math.radians(9)))


def test_point_classes_of_env1(env1):
    # the main arcs are multi-path; a point off both main arcs and off the equator is not
    for i in range(-5, 6):
        up = [k for k in range(env1.n_points)
              if env1.motor_coordinates(k)["motor1_first"] == [i, 0]]
        assert env1.point_class[up[0]] == MULTI_PATH
    k = [k for k in range(env1.n_points) if env1.motor_coordinates(k)["motor1_first"] == [2, 2]]
    assert env1.point_class[k[0]] == MOTOR1_FIRST
    k = [k for k in range(env1.n_points) if env1.motor_coordinates(k)["motor2_first"] == [2, 2]]
    assert env1.point_class[k[0]] == MOTOR2_FIRST


def test_published_paths_valid_except_the_three_listed(env1, env2, appendix_paths):
    invalid = []
    for rec in appendix_paths["records"]:
        env = env1 if rec["environment"] == 1 else env2
        for k, path in enumerate(rec["paths"]):
            bad = env.first_invalid_step(path)
            if bad:
                invalid.append((rec["environment"], rec["sections"], rec["combination"],
                                rec["planner"], k + 1, bad))
    assert sorted(invalid) == sorted([
        (2, 2, 15, "GA", 1, (22, 41)),
        (2, 4, 3, "GA", 1, (41, 15)),
        (2, 4, 5, "GA", 3, (55, 38)),
    ])
    total = sum(len(r["paths"]) for r in appendix_paths["records"])
    assert total == 360


def test_path_validation_errors(env1):
    with pytest.raises(InvalidPath, match="empty"):
        env1.first_invalid_step([])
    with pytest.raises(IndexOutOfRange, match="165"):
        env1.first_invalid_step([50, 165])
    with pytest.raises(IndexOutOfRange):
        env1.check_index(-1)
    with pytest.raises(IndexOutOfRange):
        env1.check_index(2.5)
    assert env1.is_valid_path([50])
    assert env1.first_invalid_step([50, 72, 3]) == (72, 3)


@pytest.mark.parametrize("kwargs,match", [
    ({"steps_per_move": 33}, "not a whole number"),
    ({"steps_per_move": 0}, "steps_per_move 0"),
    ({"steps_per_move": -70}, "steps_per_move -70"),
    ({"radius": 0}, "radius 0"),
    ({"radius": -1.0}, "radius -1.0"),
    ({"radius": float("nan")}, "radius nan"),
    ({"motor_range": 0}, "motor_range 0"),
])
def test_invalid_section_parameters(kwargs, match):
    with pytest.raises(ParameterError, match=match):
        SectionParameters(**kwargs)


def test_valid_steps_per_move():
    v = valid_steps_per_move(700)
    assert 70 in v and 1 in v and 350 in v and 33 not in v
    for m in v:
        SectionParameters(steps_per_move=m)


def test_unknown_environment():
    with pytest.raises(ParameterError, match="environment 3"):
        build_environment(3)


def test_exports_agree(env1):
    g = env1.to_networkx()
    assert g.number_of_nodes() == 165 and g.number_of_edges() == 180
    a = env1.to_scipy()
    assert a.nnz == 360
    from scipy.sparse.csgraph import dijkstra

    d = dijkstra(a, indices=50)
    assert d[3] == pytest.approx(nx.dijkstra_path_length(g, 50, 3))


def test_edge_ids_lookup(env2):
    u, v = env2.edges[:, 0], env2.edges[:, 1]
    assert np.array_equal(env2.edge_ids(u, v), np.arange(env2.n_edges))
    assert np.array_equal(env2.edge_ids(v, u), np.arange(env2.n_edges))
    assert env2.edge_ids([0], [60])[0] == -1
