"""Scene files (SPEC §10) and exact distances to obstacles."""

import json

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from crplan.geometry.scene import MAX_SCENE_BYTES, Scene, SceneError, scene_distance

SPHERE = {"type": "sphere", "center": [10, 20, 30], "radius": 5}
BOX = {"type": "box", "min": [0, 0, 0], "max": [10, 20, 30]}
CYL = {"type": "cylinder", "base": [0, 0, 0], "axis": [0, 0, 3], "radius": 10, "height": 50}


def one(ob):
    return Scene.from_dict({"obstacles": [ob]})


def test_hand_checked_distances():
    s = one(SPHERE)
    assert s.distance(np.array([[10, 20, 45], [10, 20, 30], [13, 24, 30]])).tolist() == [
        10.0, 0.0, 0.0]
    b = one(BOX)
    # face, edge (3-4-5), corner (sqrt(1 + 4 + 4) = 3), inside
    d = b.distance(np.array([[5, 10, 40], [-3, -4, 15], [-1, 22, 32], [5, 5, 5]]))
    assert np.allclose(d, [10, 5, 3, 0])
    c = one(CYL)
    # radial, above the cap, beyond the rim (3-4-5), below, inside
    d = c.distance(np.array([[25, 0, 20], [0, 5, 57], [0, 13, 54], [0, 0, -2], [3, 3, 3]]))
    assert np.allclose(d, [15, 7, 5, 2, 0])


def test_tilted_cylinder_axis_is_normalised_and_measured_along_it():
    c = one({"type": "cylinder", "base": [0, 0, 0], "axis": [1, 1, 0], "radius": 1,
             "height": np.sqrt(2) * 10})
    assert np.allclose(c.cylinders[0, 3:6], [2 ** -0.5, 2 ** -0.5, 0])
    # the far cap's centre is (10, 10, 0); 5 mm beyond it along the axis
    far = np.array([[10 + 5 / np.sqrt(2), 10 + 5 / np.sqrt(2), 0]])
    assert c.distance(far)[0] == pytest.approx(5)
    assert c.distance(np.array([[5, 5, 4]]))[0] == pytest.approx(3)


def test_empty_scene_is_infinitely_far_and_default_body_radius():
    s = Scene.from_dict({"obstacles": []})
    assert s.body_radius == 15
    assert np.isinf(s.distance(np.zeros((2, 3)))).all()


def _surface_samples(scene):
    """Dense points on every obstacle's surface and a few inside (independent of the
    closed forms: parametrisations of each surface)."""
    pts = []
    u = np.linspace(0, 1, 41)
    for x, y, z, r in scene.spheres:
        th, ph = np.meshgrid(np.pi * u, 2 * np.pi * u)
        pts.append(np.stack([x + r * np.sin(th) * np.cos(ph), y + r * np.sin(th) * np.sin(ph),
                             z + r * np.cos(th)], -1).reshape(-1, 3))
    for b in scene.boxes:
        g = np.stack(np.meshgrid(u, u, u), -1).reshape(-1, 3)
        g = g[(np.isclose(g, 0) | np.isclose(g, 1)).any(axis=1)]
        pts.append(b[:3] + g * (b[3:] - b[:3]))
    return np.concatenate(pts)


@settings(max_examples=60, deadline=None)
@given(st.lists(st.floats(-80, 80), min_size=3, max_size=3),
       st.floats(1, 30), st.lists(st.floats(-60, 60), min_size=3, max_size=3),
       st.lists(st.floats(1, 40), min_size=3, max_size=3),
       st.lists(st.floats(-150, 150), min_size=3, max_size=3))
def test_distance_matches_dense_surface_sampling(center, radius, lo, size, point):
    s = Scene.from_dict({"obstacles": [
        {"type": "sphere", "center": center, "radius": radius},
        {"type": "box", "min": lo, "max": list(np.add(lo, size))}]})
    p = np.array([point])
    exact = s.distance(p)[0]
    sampled = np.linalg.norm(_surface_samples(s) - p, axis=1).min()
    inside = exact == 0
    if not inside:
        # the nearest surface sample is no nearer than the surface and no farther than
        # the surface plus the sampling's resolution (a grid cell's diagonal)
        assert sampled >= exact - 1e-9
        assert sampled <= exact + np.sqrt(3) * max(size + [radius * np.pi]) / 40 + 1e-9
    assert scene_distance(p, *s.arrays)[0] == pytest.approx(exact, abs=1e-9)


@settings(max_examples=30, deadline=None)
@given(st.lists(st.lists(st.floats(-200, 200), min_size=3, max_size=3), min_size=1,
                max_size=20))
def test_compiled_twin_equals_numpy(points):
    s = Scene.from_dict({"obstacles": [SPHERE, BOX, CYL,
                                       {"type": "cylinder", "base": [50, 0, 0],
                                        "axis": [1, -2, 0.5], "radius": 4, "height": 30}]})
    p = np.array(points)
    assert np.allclose(scene_distance(p, *s.arrays), s.distance(p), atol=1e-9)


def test_round_trip_through_a_file(tmp_path):
    f = tmp_path / "s.json"
    f.write_text(json.dumps({"obstacles": [SPHERE, BOX, CYL], "body_radius": 12}))
    s = Scene.load(f)
    again = Scene.from_dict(s.as_dict())
    assert s.n_obstacles == 3 and again.body_radius == 12
    assert np.array_equal(again.cylinders, s.cylinders)


@pytest.mark.parametrize("data, names", [
    ([], "list"),
    ({"obstacles": [], "radius": 3}, "'radius'"),
    ({"obstacles": [], "body_radius": -1}, "-1"),
    ({"obstacles": [], "body_radius": float("nan")}, "nan"),
    ({"obstacles": {}}, "dict"),
    ({"obstacles": [{"type": "cone"}]}, "'cone'"),
    ({"obstacles": [{**SPHERE, "colour": "red"}]}, "'colour'"),
    ({"obstacles": [{"type": "sphere", "center": [0, 0, 0]}]}, "'radius'"),
    ({"obstacles": [{**SPHERE, "radius": -2}]}, "-2"),
    ({"obstacles": [{**SPHERE, "center": [0, 0]}]}, "[0, 0]"),
    ({"obstacles": [{**SPHERE, "center": [0, 0, float("inf")]}]}, "inf"),
    ({"obstacles": [{**SPHERE, "center": [0, True, 0]}]}, "True"),
    ({"obstacles": [{**BOX, "min": [0, 30, 0]}]}, "on y"),
    ({"obstacles": [{**CYL, "axis": [0, 0, 0]}]}, "[0, 0, 0]"),
    ({"obstacles": [{**CYL, "height": "tall"}]}, "'tall'"),
    # an int too large for a float, and finite numbers whose squares would overflow (a
    # sphere of radius 1e308 at x = 1e308 touches the origin; unchecked, its distance
    # came out as inf: "free")
    ({"obstacles": [{**SPHERE, "center": [10 ** 400, 0, 0]}]}, "1000000"),
    ({"obstacles": [{**SPHERE, "center": [1e308, 0, 0], "radius": 1e308}]}, "1e+308"),
    ({"obstacles": [], "body_radius": 10 ** 400}, "body_radius"),
    ({"obstacles": [{**CYL, "height": 2e6}]}, "2000000.0"),
])
def test_bad_scenes_are_refused_naming_the_value(data, names):
    with pytest.raises(SceneError) as err:
        Scene.from_dict(data)
    msg = str(err.value)
    assert "\n" not in msg and names in msg


def test_bad_files_are_refused(tmp_path):
    bad = tmp_path / "bad.json"
    bad.write_text("{obstacles")
    with pytest.raises(SceneError, match="not JSON"):
        Scene.load(bad)
    with pytest.raises(SceneError, match="cannot be read"):
        Scene.load(tmp_path / "missing.json")
    big = tmp_path / "big.json"
    big.write_text(" " * (MAX_SCENE_BYTES + 1) + "{}")
    with pytest.raises(SceneError, match="more than"):
        Scene.load(big)


def test_a_device_or_a_fifo_is_refused_without_reading_it(tmp_path):
    # a device reports size 0 and never ends; a FIFO blocks its reader (issue 29)
    with pytest.raises(SceneError, match="not a regular file"):
        Scene.load("/dev/zero")
    import os

    os.mkfifo(tmp_path / "fifo")
    with pytest.raises(SceneError, match="not a regular file"):
        Scene.load(tmp_path / "fifo")
    with pytest.raises(SceneError, match="not a regular file"):
        Scene.load(tmp_path)
