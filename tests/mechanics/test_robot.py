"""Robot descriptions (SPEC §11): the shipped ones, and every bad value refused with one
line that names it."""

import copy
import json
import math

import pytest

from crplan.errors import RobotDescriptionError
from crplan.mechanics.robot import load_robot, parse_robot

GOOD = {"sections": [{"length_mm": 100, "disks": 5, "tendons_mm": [[5, 0], [-5, 0]]}],
        "backbone": {"radius_mm": 0.5, "youngs_modulus_gpa": 200, "poisson_ratio": 0.3}}


def test_the_example_robot_is_spec_11s():
    robot = load_robot("tdcr-example")
    assert [s.length_mm for s in robot.sections] == [200.0, 200.0]
    assert [s.disks for s in robot.sections] == [10, 10]
    assert (robot.radius_mm, robot.youngs_modulus_gpa, robot.poisson_ratio) == (0.7, 54.0, 0.3)
    for section in robot.sections:
        for (x, y), degrees in zip(section.tendons_mm, (90, -30, 210)):
            assert (x, y) == pytest.approx((10 * math.cos(math.radians(degrees)),
                                            10 * math.sin(math.radians(degrees))), abs=1e-12)


def test_the_prototype_states_its_assumptions_and_its_calibration():
    robot = load_robot("prototype")
    assert [(s.length_mm, s.disks) for s in robot.sections] == [(140.0, 7), (140.0, 7)]
    assert robot.radius_mm == 1.5  # the 3 mm backbone
    # 350 steps of 800 a revolution pull a tendon at 12 mm by 12 * pi / 2: a 90-degree arc
    assert 2 * math.pi * 350 / 800 * robot.motors.shaft_radius_mm == pytest.approx(
        12 * math.pi / 2)
    from importlib import resources

    text = json.loads(resources.files("crplan.data").joinpath("robot_prototype.json")
                      .read_text())
    assumed = " ".join(text["assumptions"])
    for word in ("NiTi", "54 GPa", "0.85 g", "Shaft radius", "90 degrees"):
        assert word in assumed


def _with(path, value):
    data = copy.deepcopy(GOOD)
    node = data
    for key in path[:-1]:
        node = node[key]
    node[path[-1]] = value
    return data


@pytest.mark.parametrize("path,value,named", [
    (("sections",), [], "sections = []"),
    (("sections", 0, "length_mm"), -1, "sections[0].length_mm = -1"),
    (("sections", 0, "length_mm"), float("nan"), "sections[0].length_mm = nan"),
    (("sections", 0, "disks"), 2.5, "sections[0].disks = 2.5"),
    (("sections", 0, "tendons_mm"), [[0, 0]], "sections[0].tendons_mm[0] = [0, 0]"),
    (("sections", 0, "tendons_mm"), [[1, 2, 3]], "sections[0].tendons_mm[0] = [1, 2, 3]"),
    (("backbone", "radius_mm"), "thin", "backbone.radius_mm = 'thin'"),
    (("backbone", "poisson_ratio"), 0.7, "backbone.poisson_ratio = 0.7"),
    (("backbone", "youngs_modulus"), 54, "unknown key 'youngs_modulus'"),
    (("gravity_m_s2",), [0, 0], "gravity_m_s2 = [0, 0]"),
    (("motors",), {"shaft_radius_mm": 5, "steps_per_revolution": 800, "max_steps": 350,
                   "pairs": [[0, 2]]}, "tendon 2 is not one"),
    (("motors",), {"shaft_radius_mm": 5, "steps_per_revolution": 800, "max_steps": 350,
                   "pairs": [[0, 0]]}, "tendon 0 is taken"),
])
def test_a_bad_value_is_named_on_one_line(path, value, named):
    with pytest.raises(RobotDescriptionError) as info:
        parse_robot(_with(path, value))
    message = str(info.value)
    assert named in message and "\n" not in message


def test_a_missing_file_and_a_file_that_is_not_json(tmp_path):
    with pytest.raises(RobotDescriptionError, match="prototype, tdcr-example"):
        load_robot(tmp_path / "absent.json")
    bad = tmp_path / "bad.json"
    bad.write_text("{not json")
    with pytest.raises(RobotDescriptionError, match="not JSON"):
        load_robot(bad)
    good = tmp_path / "good.json"
    good.write_text(json.dumps(GOOD))
    assert load_robot(good).n_tendons == 2
