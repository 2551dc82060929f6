"""The body between the disks and its clearance in a scene."""

import math

import numpy as np
import pytest

from crplan.geometry.constant_curvature import arc_point
from crplan.geometry.scene import Scene
from crplan.mechanics.body import backbone_samples, clearance_mm
from crplan.mechanics.cosserat import CosseratModel
from crplan.mechanics.models import make_model
from crplan.mechanics.robot import load_robot


def test_the_samples_follow_the_arc_between_the_disks():
    """Section 1 bent by 90 degrees toward +x (cc): every sample within 0.005 mm of the
    arc (SPEC §10's formula, computed here), 1 mm apart."""
    sol = make_model("cc", "prototype").solve_steps([350, 0, 0, 0])
    pts = backbone_samples(sol, 1.0)[:141]
    u = np.arange(141.0)
    exact = arc_point(math.pi / 2 * u / 140, np.zeros_like(u), u)
    assert np.abs(pts - exact).max() < 0.005
    assert np.all(np.linalg.norm(np.diff(pts, axis=0), axis=1) < 1.01)


def test_clearance_to_a_sphere_beside_the_straight_robot():
    """Straight up (no load): the backbone is the z axis up to 280 mm; a sphere of 10 mm
    centred 40 mm beside it at z = 100 leaves 40 - 10 - 15 (body radius) = 15 mm."""
    robot = load_robot("prototype")
    sol = CosseratModel(robot).solve_steps([0, 0, 0, 0])
    scene = Scene.from_dict({"obstacles": [{"type": "sphere", "center": [40, 0, 100],
                                            "radius": 10}], "body_radius": 15})
    assert clearance_mm(sol, scene) == pytest.approx(15.0, abs=1e-9)
    near = Scene.from_dict({"obstacles": [{"type": "sphere", "center": [20, 0, 100],
                                           "radius": 10}], "body_radius": 15})
    assert clearance_mm(sol, near) == pytest.approx(-5.0, abs=1e-9)  # a collision
