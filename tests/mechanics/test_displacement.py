"""Displacement control: motor steps -> tendon displacements -> tensions -> shape."""

import math

import numpy as np
import pytest

from crplan.errors import ParameterError
from crplan.geometry.constant_curvature import tips
from crplan.geometry.section import SectionParameters
from crplan.mechanics.cc import ConstantCurvatureModel
from crplan.mechanics.cosserat import CosseratModel
from crplan.mechanics.displacement import solve_displacements, tendon_displacements_mm
from crplan.mechanics.model import Loads
from crplan.mechanics.robot import load_robot, parse_robot


@pytest.fixture(scope="module")
def prototype():
    return load_robot("prototype")


def test_steps_become_displacements_of_a_pulled_and_a_released_tendon(prototype):
    delta = tendon_displacements_mm(prototype, [100, 0, -50, 0])
    per_step = 12 * 4 / 7 * 2 * math.pi / 800
    np.testing.assert_allclose(delta, [100 * per_step, -100 * per_step, 0, 0,
                                       -50 * per_step, 50 * per_step, 0, 0], atol=1e-12)


@pytest.mark.parametrize("steps", [[351, 0, 0, 0], [0, 0, 0], [0, 0, 0, float("nan")]])
def test_bad_motor_steps_are_refused(prototype, steps):
    with pytest.raises(ParameterError, match="motor steps"):
        tendon_displacements_mm(prototype, steps)


def test_cc_under_motor_steps_is_spec_10s_arc(prototype):
    """Section 1 at (s1, s2), section 2 straight: the tip is SPEC §10's section tip plus
    140 mm along its tip tangent (geometry's arc formulas, not the mechanics')."""
    steps = np.array([140, -210])
    sol = ConstantCurvatureModel(prototype).solve_steps([*steps, 0, 0])
    section = SectionParameters()
    tip1 = tips(steps, section)
    from crplan.geometry.constant_curvature import bend, tip_frame

    theta, phi = bend(steps, section)
    expected = tip1 + tip_frame(theta, phi) @ np.array([0, 0, 140.0])
    np.testing.assert_allclose(sol.tip_mm, expected, atol=1e-9)


def test_350_steps_bend_a_cosserat_section_by_about_90_degrees(prototype):
    """The calibration (no gravity): one motor's 350 steps bend section 1 to within 1
    degree of 90 (the backbone's compression and the tendon's offset path make up the
    rest); the pulled tendon carries the load, the others (released, or held straight in
    section 2) none, to the outer solve's tolerance (1e-5 mm of length, about 1e-4 N)."""
    sol = CosseratModel(prototype).solve_steps([350, 0, 0, 0])
    assert sol.converged
    tangent = sol.tip_frame[:3, 2]  # section 2 is straight: its tangent is section 1's end's
    angle = math.degrees(math.acos(np.clip(tangent[2], -1, 1)))
    assert angle == pytest.approx(90.0, abs=1.0)
    assert tangent[0] > 0.99  # toward +x
    assert sol.tensions_n[0] > 100 and np.all(sol.tensions_n[1:] < 1e-3)


def test_slack_tendons_carry_nothing_and_taut_ones_match_their_displacement(prototype):
    model = CosseratModel(prototype)
    delta = tendon_displacements_mm(prototype, [210, -140, 70, 0])
    sol = model.solve_steps([210, -140, 70, 0], Loads.of(prototype, gravity=True))
    assert sol.converged and np.all(sol.tensions_n >= 0)
    rest = 140.0 - delta
    # the outer solve's tolerance is 1e-5 mm of length, about 1e-4 N of tension
    taut = sol.tensions_n > 1e-3
    assert taut.sum() >= 2
    np.testing.assert_allclose(sol.tendon_lengths_mm[taut], rest[taut], atol=1e-4)
    assert np.all(sol.tendon_lengths_mm[~taut] <= rest[~taut] + 1e-4)  # slack: shorter path


def test_elastic_tendons_bend_less():
    """A tendon stiffness lets the pulled tendon stretch: the same steps bend less."""
    def robot(stiffness):
        return parse_robot({
            "sections": [{"length_mm": 140, "disks": 7,
                          "tendons_mm": [[12, 0], [-12, 0]]}],
            "backbone": {"radius_mm": 1.5, "youngs_modulus_gpa": 54, "poisson_ratio": 0.3},
            "motors": {"shaft_radius_mm": 6.857, "steps_per_revolution": 800,
                       "max_steps": 350, "pairs": [[0, 1]],
                       "tendon_stiffness_n_per_mm": stiffness}})
    stiff = CosseratModel(robot(None)).solve_steps([200])
    elastic_robot = robot(50.0)
    elastic = CosseratModel(elastic_robot).solve_steps([200])
    assert stiff.converged and elastic.converged
    assert 0 < elastic.tip_mm[0] < stiff.tip_mm[0]
    # the taut tendon is stretched by tau / k beyond its displaced length
    delta = tendon_displacements_mm(elastic_robot, [200])[0]
    assert elastic.tendon_lengths_mm[0] == pytest.approx(
        140 - delta + elastic.tensions_n[0] / 50.0, abs=1e-4)


def test_given_displacements_directly(prototype):
    """solve_displacements takes displacements from any source (here: none at all)."""
    sol = solve_displacements(CosseratModel(prototype), np.zeros(8), Loads.of(prototype))
    assert sol.converged and np.all(sol.tensions_n == 0)
    np.testing.assert_allclose(sol.tip_mm, [0, 0, 280.0], atol=1e-9)


def test_a_solve_that_stalls_on_the_slack_side_converges_from_a_taut_start():
    """The prototype with gravity at motors (-140, 140): from the linear guess (and the
    straight rod) Newton stalled at a residual of 4.7e-4, section 2's tendons slack; they
    carry 0.14 N. The taut retry converges, to the same tensions from either side of the
    grid point's symmetric neighbours."""
    from crplan.mechanics.models import make_model
    from crplan.mechanics.robot import load_robot

    robot = load_robot("prototype")
    loads = Loads.of(robot, gravity=True, payload_g=0.0)
    sol = make_model("cosserat", robot).solve_steps(np.array([-140, 140, 0, 0]), loads)
    assert sol.converged and sol.residual < 1e-6
    tau = sol.tensions_n
    assert tau[1] == pytest.approx(tau[2], rel=1e-6) and tau[4] == pytest.approx(tau[7], rel=1e-6)
    assert tau[4] > 0.05  # section 2's tendons taut under gravity, as at the neighbours
