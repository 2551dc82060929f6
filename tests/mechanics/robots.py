"""Small robot descriptions for the mechanics tests, written out by hand."""

import math

from crplan.mechanics.robot import parse_robot

#: tdcr-modeling's example robot's numbers (SPEC §11), one section or two.
E_GPA, NU, RADIUS_MM = 54.0, 0.3, 0.7
EI_NMM2 = E_GPA * 1e3 * math.pi * RADIUS_MM ** 4 / 4  # N mm^2
EA_N = E_GPA * 1e3 * math.pi * RADIUS_MM ** 2


def one_section(length_mm=200.0, disks=10, tendons=((10.0, 0.0), (-10.0, 0.0)), **extra):
    """A one-section robot of the example robot's backbone."""
    return parse_robot({
        "sections": [{"length_mm": length_mm, "disks": disks,
                      "tendons_mm": [list(t) for t in tendons]}],
        "backbone": {"radius_mm": RADIUS_MM, "youngs_modulus_gpa": E_GPA,
                     "poisson_ratio": NU}, **extra})


def example_with_disks(disk_mass_g=2.0, sections=2):
    """The example robot (its first ``sections``) with heavy disks and no backbone
    density: every gravity load is a point load at a disk, so the whole robot's
    equilibrium can be summed exactly. Mounted on its side (gravity along -y): upright,
    40 g of disks would buckle its 0.7 mm backbone (several equilibria)."""
    c, s = math.cos(math.radians(-30)), math.sin(math.radians(-30))
    tendons = [[0.0, 10.0], [10 * c, 10 * s], [-10 * c, 10 * s]]
    return parse_robot({
        "sections": [{"length_mm": 200.0, "disks": 10, "tendons_mm": tendons}] * sections,
        "backbone": {"radius_mm": RADIUS_MM, "youngs_modulus_gpa": E_GPA,
                     "poisson_ratio": NU},
        "disk": {"mass_g": disk_mass_g}, "gravity_m_s2": [0.0, -9.81, 0.0]})
