"""The Cosserat-rod model against independent checks: the straight rod, symmetry, the
linear (beam-theory) limit, the beam-theory arc of a pure tip moment, refinement, and
the whole robot's static equilibrium under random loads (hypothesis)."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from crplan.mechanics.cosserat import CosseratModel
from crplan.mechanics.model import Loads
from crplan.mechanics.robot import load_robot
from tests.mechanics.robots import EA_N, EI_NMM2, example_with_disks, one_section


@pytest.fixture(scope="module")
def example():
    return load_robot("tdcr-example")


def test_zero_force_gives_the_straight_backbone(example):
    sol = CosseratModel(example).solve(Loads.of(example))
    assert sol.converged
    expected = np.array([[0.0, 0.0, 20.0 * k] for k in range(21)])  # the disks, 20 mm apart
    np.testing.assert_allclose(sol.backbone_mm, expected, atol=1e-9)
    expected_frame = np.eye(4)
    expected_frame[2, 3] = 400.0
    np.testing.assert_allclose(sol.tip_frame, expected_frame, atol=1e-9)


def test_equal_forces_on_symmetric_tendons_do_not_bend(example):
    """The example's three tendons a section are 120 degrees apart: equal tensions have
    no net moment, only compression (the backbone shortens by sum(tau) L / (E A))."""
    sol = CosseratModel(example).solve(Loads.of(example, [3, 3, 3, 2, 2, 2]))
    assert sol.converged
    np.testing.assert_allclose(sol.backbone_mm[:, :2], 0.0, atol=1e-9)
    # section 1 carries all six tendons' 15 N, section 2 its own 6 N
    shortening = 15.0 * 200.0 / EA_N + 6.0 * 200.0 / EA_N
    assert sol.tip_mm[2] == pytest.approx(400.0 - shortening, abs=1e-9)


def test_small_loads_agree_with_the_linear_limit_to_second_order():
    """One tendon at x = 10 mm pulling with tau: beam theory's first order is a bend
    toward +x of tip deflection tau r L^2 / (2 E I) and a shortening tau L / (E A); the
    model's difference from it shrinks as tau^2 (halving tau quarters it)."""
    robot = one_section()
    model = CosseratModel(robot)
    length, r = 200.0, 10.0

    def error(tau):
        tip = model.solve(Loads.of(robot, [tau, 0.0])).tip_mm
        linear = np.array([tau * r * length ** 2 / (2 * EI_NMM2), 0.0,
                           length - tau * length / EA_N])
        return np.linalg.norm(tip - linear), tip

    e1, tip = error(0.02)
    e2, _ = error(0.01)
    assert tip[0] > 0.3  # it bends, toward the pulled tendon
    assert e1 / e2 == pytest.approx(4.0, rel=0.05)
    theta = 0.02 * r * length / EI_NMM2  # the bend; the arc's z drops by L theta^2 / 6
    assert e1 < 0.5 * theta * tip[0]


def test_tendon_bends_a_section_into_the_arc_of_its_moment():
    """Straight routing: a tendon's pull is a pure moment tau r at the section's end, so
    the section is an arc of curvature tau r / (E I) (less the tiny compression)."""
    robot = one_section()
    tau, r, length = 2.0, 10.0, 200.0
    sol = CosseratModel(robot).solve(Loads.of(robot, [tau, 0.0]))
    kappa = tau * r / EI_NMM2
    theta = kappa * length
    arc = np.array([(1 - math.cos(theta)) / kappa, 0.0, math.sin(theta) / kappa])
    assert np.linalg.norm(sol.tip_mm - arc) < 2 * tau * length / EA_N + 1e-3


def test_pure_tip_moment_bends_one_section_into_the_beam_theory_arc():
    """A tip moment M about x: an arc of curvature M / (E I) in the y-z plane, bending
    toward -y; every disk on its circle."""
    robot = one_section(length_mm=150.0, disks=15)
    moment = 40.0  # N mm
    sol = CosseratModel(robot).solve(Loads.of(robot, tip_moment_nmm=[moment, 0, 0]))
    assert sol.converged
    kappa = moment / EI_NMM2
    theta = kappa * 150.0
    expected = np.array([0.0, -(1 - math.cos(theta)) / kappa, math.sin(theta) / kappa])
    np.testing.assert_allclose(sol.tip_mm, expected, atol=1e-5)
    centre = np.array([0.0, -1.0 / kappa, 0.0])
    np.testing.assert_allclose(np.linalg.norm(sol.backbone_mm - centre, axis=1), 1 / kappa,
                               atol=1e-5)
    # the tip's tangent turned by theta about x
    np.testing.assert_allclose(sol.tip_frame[:3, 2], [0, -math.sin(theta), math.cos(theta)],
                               atol=1e-8)


def test_refining_the_integration_converges(example):
    """Halving the step shrinks the tip's change about 16 times (Runge-Kutta 4)."""
    loads = Loads.of(example, [4, 0, 0, 0, 2, 0], [0.05, 0, -0.1])
    tips = [CosseratModel(example, max_step_mm=h).solve(loads).tip_mm for h in (20, 10, 5)]
    d1, d2 = np.linalg.norm(tips[0] - tips[1]), np.linalg.norm(tips[1] - tips[2])
    assert d2 < d1 / 8
    assert d2 < 1e-4


def test_the_published_tip(example):
    """SPEC §11: 4 N on section 1's first tendon, 2 N on section 2's second: tdcr-modeling's
    Cosserat tip (127.6, 143.5, 336.4) mm."""
    sol = CosseratModel(example).solve(Loads.of(example, [4, 0, 0, 0, 2, 0]))
    np.testing.assert_allclose(sol.tip_mm, [127.6, 143.5, 336.4], atol=0.05)


def _base_wrench_expected(robot, sol, loads):
    """The wrench the base must hold (internal force and moment at s = 0, base frame),
    from the whole robot's equilibrium above the base: tip loads, the disks' weights, and
    the tendons' pull where they leave the base (tangent at s = 0 from the base strains)."""
    v, u = sol.base_strains[:3], sol.base_strains[3:]
    force = loads.tip_load_n(robot).copy()
    moment = loads.tip_moment_nmm + np.cross(sol.tip_mm, force)
    weight = robot.disk_weight_n(loads.gravity)
    for p in sol.backbone_mm[1:]:
        force += weight
        moment += np.cross(p, weight)
    for r, tau in zip(robot.tendon_positions_mm(), loads.tendon_forces_n):
        t = np.cross(u, r) + v
        pull = -tau * t / np.linalg.norm(t)
        force += pull
        moment += np.cross(r, pull)
    return force, moment


@settings(max_examples=25)
@given(tau=st.lists(st.floats(0.0, 3.0), min_size=6, max_size=6),
       tip_force=st.lists(st.floats(-0.05, 0.05), min_size=3, max_size=3),
       tip_moment=st.lists(st.floats(-5.0, 5.0), min_size=3, max_size=3),
       gravity=st.booleans())
def test_random_loads_satisfy_the_whole_robots_equilibrium(tau, tip_force, tip_moment,
                                                           gravity):
    """Two sections, heavy disks' weight on or off: the internal wrench at the base
    balances every load above it (where a point load makes the strains jump, the
    tendons passing on push on the disk: the model must include that to balance). The
    loads stay below the backbone's buckling load (about 0.16 N at the tip), where the
    equilibrium is unique; each example starts from the straight rod."""
    robot = _HEAVY
    loads = Loads.of(robot, tau, tip_force, tip_moment, gravity)
    sol = CosseratModel(robot).solve(loads)
    assert sol.converged and sol.residual <= 1e-8
    force, moment = _base_wrench_expected(robot, sol, loads)
    k = robot.stiffness()
    v, u = sol.base_strains[:3], sol.base_strains[3:]
    np.testing.assert_allclose(k[:3] * (v - [0, 0, 1]), force, rtol=1e-5, atol=1e-6)
    np.testing.assert_allclose(k[3:] * u, moment, rtol=1e-5, atol=1e-4)


_HEAVY = example_with_disks()


def test_a_solve_that_cannot_converge_says_so(example):
    """Two Newton iterations from the straight rod cannot reach a strong bend: the
    solution says converged False and its residual, above the tolerance."""
    model = CosseratModel(example, max_iterations=1)
    sol = model.solve(Loads.of(example, [8, 0, 0, 0, 6, 0]))
    assert not sol.converged
    assert sol.residual > model.tolerance
