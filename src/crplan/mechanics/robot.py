"""Robot descriptions (SPEC §11): a tendon-driven robot's sections, tendons, backbone,
disks and motors, read from JSON and checked once, at the boundary.

A description's units are mm, N, GPa, g and m/s^2::

    {"sections": [{"length_mm": 140, "disks": 7, "tendons_mm": [[12, 0], [-12, 0]]}],
     "backbone": {"radius_mm": 1.5, "youngs_modulus_gpa": 54, "poisson_ratio": 0.3,
                  "density_kg_m3": 6450},
     "disk": {"mass_g": 0.9},
     "gravity_m_s2": [0, 0, -9.81],
     "motors": {"shaft_radius_mm": 6.857, "steps_per_revolution": 800, "max_steps": 350,
                "pairs": [[0, 1]], "tendon_stiffness_n_per_mm": null}}

A section of length ``L`` with ``n`` disks has them ``L / n`` apart, the last at its end
(the base disk, fixed, is not counted). Its tendons run parallel to the backbone at the
given positions of the disks' frames, from the robot's base through every disk up to
the section's last disk, and end there. Tendons are numbered in the order of the
sections and then of their tendons. A motor pair ``[a, b]``: positive steps shorten
tendon ``a`` and lengthen tendon ``b`` by ``shaft_radius * 2 pi * steps /
steps_per_revolution`` (the tendon pair wound on one shaft, paper Fig. 3).

Two descriptions ship with crplan (:data:`SHIPPED`): ``prototype`` (the paper's robot,
its assumptions stated in the file's ``"assumptions"``) and ``tdcr-example``
(tdcr-modeling's example robot, SPEC §11). Inside the models every length is in mm and
every force in N, so stiffnesses are in N (``E A``) and N mm^2 (``E I``).
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from crplan.errors import RobotDescriptionError

#: The descriptions shipped in ``crplan/data``, by the name ``--robot`` takes.
SHIPPED = {"prototype": "robot_prototype.json", "tdcr-example": "robot_tdcr_example.json"}
#: Bounds a description's numbers must keep (a typo's 1e6 mm robot is refused).
MAX_SECTIONS, MAX_DISKS, MAX_TENDONS = 20, 200, 16
MAX_LENGTH_MM, MAX_RADIUS_MM = 10_000.0, 500.0


@dataclass(frozen=True)
class Section:
    """One section: its length, its number of disks and its tendons' positions (mm)."""

    length_mm: float
    disks: int
    tendons_mm: tuple[tuple[float, float], ...]


@dataclass(frozen=True)
class Motors:
    """How motor steps become tendon displacements (displacement control)."""

    shaft_radius_mm: float
    steps_per_revolution: int
    max_steps: int
    pairs: tuple[tuple[int, int], ...]
    tendon_stiffness_n_per_mm: float | None = None


@dataclass(frozen=True)
class RobotDescription:
    """A checked robot description (make one with :func:`parse_robot` or
    :func:`load_robot`).

    Examples
    --------
    >>> robot = load_robot("tdcr-example")
    >>> robot.n_tendons, robot.total_length_mm, round(robot.bending_stiffness_nmm2)
    (6, 400.0, 10183)
    """

    name: str
    sections: tuple[Section, ...]
    radius_mm: float
    youngs_modulus_gpa: float
    poisson_ratio: float
    density_kg_m3: float = 0.0
    disk_mass_g: float = 0.0
    gravity_m_s2: tuple[float, float, float] = (0.0, 0.0, -9.81)
    motors: Motors | None = None

    # -- derived quantities, the one place they are computed --------------------------
    @property
    def n_tendons(self) -> int:
        return sum(len(s.tendons_mm) for s in self.sections)

    @property
    def total_length_mm(self) -> float:
        return float(sum(s.length_mm for s in self.sections))

    @property
    def area_mm2(self) -> float:
        return math.pi * self.radius_mm ** 2

    @property
    def bending_stiffness_nmm2(self) -> float:
        """``E I``, ``I = pi r^4 / 4`` (N mm^2; E in N/mm^2 = MPa)."""
        return self.youngs_modulus_gpa * 1e3 * math.pi * self.radius_mm ** 4 / 4.0

    def stiffness(self) -> np.ndarray:
        """The diagonal stiffnesses ``(G A, G A, E A, E I, E I, G J)``: shear, shear and
        extension (N), bending, bending and torsion (N mm^2), ``J = 2 I``."""
        e = self.youngs_modulus_gpa * 1e3
        g = e / (2.0 * (1.0 + self.poisson_ratio))
        a = self.area_mm2
        i = math.pi * self.radius_mm ** 4 / 4.0
        return np.array([g * a, g * a, e * a, e * i, e * i, 2.0 * g * i])

    def tendon_positions_mm(self) -> np.ndarray:
        """Every tendon's position in its disks' frames, shape (n, 3), z = 0."""
        out = [(x, y, 0.0) for s in self.sections for x, y in s.tendons_mm]
        return np.array(out, dtype=float).reshape(-1, 3)

    def tendon_section(self) -> np.ndarray:
        """The section (0-based) each tendon ends at, shape (n,)."""
        return np.array([k for k, s in enumerate(self.sections) for _ in s.tendons_mm],
                        dtype=np.int64)

    def gap_lengths_mm(self) -> np.ndarray:
        """The backbone between consecutive disks, base to tip, shape (total disks,)."""
        return np.concatenate([np.full(s.disks, s.length_mm / s.disks)
                               for s in self.sections])

    def section_last_gap(self) -> np.ndarray:
        """Index (into :meth:`gap_lengths_mm`) of each section's last gap."""
        return np.cumsum([s.disks for s in self.sections]) - 1

    def line_weight_n_per_mm(self, gravity: bool) -> np.ndarray:
        """The backbone's weight per mm (base frame), zero without ``gravity``."""
        if not gravity:
            return np.zeros(3)
        kg_per_mm = self.density_kg_m3 * self.area_mm2 * 1e-9
        return kg_per_mm * np.asarray(self.gravity_m_s2, dtype=float)

    def disk_weight_n(self, gravity: bool) -> np.ndarray:
        """Each disk's weight (base frame), shape (3,), zero without ``gravity``."""
        if not gravity:
            return np.zeros(3)
        return self.disk_mass_g * 1e-3 * np.asarray(self.gravity_m_s2, dtype=float)


# ------------------------------------------------------------------ reading and checking
def _number(value: Any, where: str, low: float, high: float, *, low_open: bool = False) -> float:
    """A finite number in ``[low, high]`` (``(low, high]`` if ``low_open``)."""
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise RobotDescriptionError(f"{where} = {value!r}: expected a finite number")
    if value > high or value < low or (low_open and value == low):
        bracket = "(" if low_open else "["
        raise RobotDescriptionError(f"{where} = {value!r}: expected a number in "
                                    f"{bracket}{low:g}, {high:g}]")
    return float(value)


def _integer(value: Any, where: str, low: int, high: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or not low <= value <= high:
        raise RobotDescriptionError(f"{where} = {value!r}: expected a whole number in "
                                    f"[{low}, {high}]")
    return value


def _object(value: Any, where: str, keys: set[str], required: set[str]) -> dict[str, Any]:
    """A JSON object with only ``keys`` (a misspelt key is refused, not ignored)."""
    if not isinstance(value, dict):
        raise RobotDescriptionError(f"{where}: expected an object, got {type(value).__name__}")
    unknown = sorted(set(value) - keys - {"assumptions", "comment"})
    if unknown:
        raise RobotDescriptionError(f"{where}: unknown key {unknown[0]!r}; expected "
                                    f"{', '.join(sorted(keys))}")
    missing = sorted(required - set(value))
    if missing:
        raise RobotDescriptionError(f"{where}: missing {missing[0]!r}")
    return value


def _section(value: Any, k: int) -> Section:
    where = f"sections[{k}]"
    d = _object(value, where, {"length_mm", "disks", "tendons_mm"},
                {"length_mm", "disks", "tendons_mm"})
    length = _number(d["length_mm"], f"{where}.length_mm", 0.0, MAX_LENGTH_MM, low_open=True)
    disks = _integer(d["disks"], f"{where}.disks", 1, MAX_DISKS)
    tendons = d["tendons_mm"]
    if not isinstance(tendons, list) or not 1 <= len(tendons) <= MAX_TENDONS:
        raise RobotDescriptionError(f"{where}.tendons_mm = {tendons!r}: expected a list of "
                                    f"1 to {MAX_TENDONS} [x, y] positions")
    out = []
    for j, t in enumerate(tendons):
        if not isinstance(t, list) or len(t) != 2:
            raise RobotDescriptionError(f"{where}.tendons_mm[{j}] = {t!r}: expected [x, y]")
        x = _number(t[0], f"{where}.tendons_mm[{j}][0]", -MAX_RADIUS_MM, MAX_RADIUS_MM)
        y = _number(t[1], f"{where}.tendons_mm[{j}][1]", -MAX_RADIUS_MM, MAX_RADIUS_MM)
        if math.hypot(x, y) == 0.0:
            raise RobotDescriptionError(f"{where}.tendons_mm[{j}] = {t!r}: a tendon on the "
                                        f"backbone's axis bends nothing; expected an offset")
        out.append((x, y))
    return Section(length, disks, tuple(out))


def _motors(value: Any, n_tendons: int) -> Motors:
    d = _object(value, "motors", {"shaft_radius_mm", "steps_per_revolution", "max_steps",
                                  "pairs", "tendon_stiffness_n_per_mm"},
                {"shaft_radius_mm", "steps_per_revolution", "max_steps", "pairs"})
    shaft = _number(d["shaft_radius_mm"], "motors.shaft_radius_mm", 0.0, MAX_RADIUS_MM,
                    low_open=True)
    per_rev = _integer(d["steps_per_revolution"], "motors.steps_per_revolution", 1, 10**7)
    max_steps = _integer(d["max_steps"], "motors.max_steps", 1, 10**7)
    pairs = d["pairs"]
    if not isinstance(pairs, list) or not pairs:
        raise RobotDescriptionError(f"motors.pairs = {pairs!r}: expected a list of "
                                    f"[pulled, released] tendon numbers")
    out, used = [], set()
    for j, p in enumerate(pairs):
        if (not isinstance(p, list) or len(p) != 2
                or not all(isinstance(t, int) and not isinstance(t, bool) for t in p)):
            raise RobotDescriptionError(f"motors.pairs[{j}] = {p!r}: expected [a, b], two "
                                        f"tendon numbers")
        for t in p:
            if not 0 <= t < n_tendons or t in used:
                raise RobotDescriptionError(
                    f"motors.pairs[{j}] = {p!r}: tendon {t} is "
                    f"{'taken' if t in used else 'not one'}; expected each of 0..{n_tendons - 1}"
                    f" at most once")
            used.add(t)
        out.append((p[0], p[1]))
    stiffness = d.get("tendon_stiffness_n_per_mm")
    if stiffness is not None:
        stiffness = _number(stiffness, "motors.tendon_stiffness_n_per_mm", 0.0, 1e12,
                            low_open=True)
    return Motors(shaft, per_rev, max_steps, tuple(out), stiffness)


def parse_robot(data: Any, name: str = "robot") -> RobotDescription:
    """A :class:`RobotDescription` from a description's JSON value, or a
    :class:`~crplan.errors.RobotDescriptionError` naming the first bad value.

    Examples
    --------
    >>> parse_robot({"sections": [{"length_mm": 100, "disks": 5, "tendons_mm": [[5, 0]]}],
    ...              "backbone": {"radius_mm": 0.5, "youngs_modulus_gpa": 200,
    ...                           "poisson_ratio": 0.3}}).n_tendons
    1
    >>> parse_robot({"sections": [], "backbone": {}})
    Traceback (most recent call last):
    ...
    crplan.errors.RobotDescriptionError: sections = []: expected a list of 1 to 20 sections
    """
    d = _object(data, name, {"sections", "backbone", "disk", "gravity_m_s2", "motors", "name"},
                {"sections", "backbone"})
    sections = d["sections"]
    if not isinstance(sections, list) or not 1 <= len(sections) <= MAX_SECTIONS:
        raise RobotDescriptionError(f"sections = {sections!r}: expected a list of 1 to "
                                    f"{MAX_SECTIONS} sections")
    parsed = tuple(_section(s, k) for k, s in enumerate(sections))
    b = _object(d["backbone"], "backbone", {"radius_mm", "youngs_modulus_gpa",
                                            "poisson_ratio", "density_kg_m3"},
                {"radius_mm", "youngs_modulus_gpa", "poisson_ratio"})
    radius = _number(b["radius_mm"], "backbone.radius_mm", 0.0, MAX_RADIUS_MM, low_open=True)
    e = _number(b["youngs_modulus_gpa"], "backbone.youngs_modulus_gpa", 0.0, 1e4, low_open=True)
    nu = _number(b["poisson_ratio"], "backbone.poisson_ratio", -0.99, 0.5)
    rho = _number(b.get("density_kg_m3", 0.0), "backbone.density_kg_m3", 0.0, 1e5)
    disk = _object(d.get("disk", {}), "disk", {"mass_g"}, set())
    mass = _number(disk.get("mass_g", 0.0), "disk.mass_g", 0.0, 1e6)
    g = d.get("gravity_m_s2", [0.0, 0.0, -9.81])
    if not isinstance(g, list) or len(g) != 3:
        raise RobotDescriptionError(f"gravity_m_s2 = {g!r}: expected [gx, gy, gz]")
    gravity = tuple(_number(x, f"gravity_m_s2[{i}]", -1e3, 1e3) for i, x in enumerate(g))
    n = sum(len(s.tendons_mm) for s in parsed)
    motors = None if d.get("motors") is None else _motors(d["motors"], n)
    label = d.get("name", name)
    return RobotDescription(str(label)[:80], parsed, radius, e, nu, rho, mass,
                            (gravity[0], gravity[1], gravity[2]), motors)


def load_robot(robot: str | Path | RobotDescription) -> RobotDescription:
    """A robot by shipped name (:data:`SHIPPED`) or JSON file path, checked.

    Examples
    --------
    >>> load_robot("prototype").motors.pairs
    ((0, 1), (2, 3), (4, 5), (6, 7))
    """
    if isinstance(robot, RobotDescription):
        return robot
    text_name = str(robot)
    if text_name in SHIPPED:
        text = resources.files("crplan.data").joinpath(SHIPPED[text_name]).read_text()
        return parse_robot(json.loads(text), text_name)
    path = Path(text_name)
    if not path.is_file():
        raise RobotDescriptionError(f"robot {text_name!r}: expected a description's JSON "
                                    f"file or one of {', '.join(SHIPPED)}")
    if path.stat().st_size > 1 << 20:
        raise RobotDescriptionError(f"robot {text_name!r}: {path.stat().st_size} bytes; a "
                                    f"description is expected under 1 MiB")
    try:
        data = json.loads(path.read_text())
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise RobotDescriptionError(f"robot {text_name!r}: not JSON ({exc})") from None
    return parse_robot(data, path.stem)
