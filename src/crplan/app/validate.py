"""User input checked once, for the CLI and the web server alike (issue 14).

One function per kind of value: whole numbers within bounds (:func:`check_count`),
seeds, spatial points, robot names (the wear store's rule), planner parameters (types
and bounds per planner, :data:`PLANNER_PARAMETERS`), files to read and files or folders
to write, memory of the exact nearest search. Each raises a
:class:`~crplan.errors.ParameterError` whose message names the value and what is
accepted; nothing here writes or creates a file. Callers check everything a command
takes *before* the command plans, executes or writes anything.
"""

from __future__ import annotations

import math
import os
import re
import stat
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from crplan.errors import ParameterError

if TYPE_CHECKING:
    from crplan.geometry.global_environment import GlobalEnvironment

#: Robot names users give (CLI, web app): a letter or digit, then letters, digits,
#: ``_``, ``-`` or ``.``; 1..64 characters (safe in file names, URLs, HTML and shells
#: without quoting).
ROBOT_NAME_PATTERN = r"[A-Za-z0-9][A-Za-z0-9_.-]{0,63}"
ROBOT_NAME_RULE = ("1..64 characters: a letter or digit, then letters, digits, '_', '-' "
                   "or '.'")
#: Seeds: numpy's generators take whole numbers >= 0; this bound keeps them in SQLite's
#: and JSON readers' integer range.
MAX_SEED = 2**63 - 1
#: Spatial coordinates (mm): beyond a kilometre squares overflow nothing, yet no robot
#: reaches there; the bound keeps every distance finite.
MAX_COORDINATE_MM = 1e6
#: How many nearest index coordinates ``env nearest --k`` lists.
MAX_NEIGHBOURS = 1000
#: Alternative goal points tried for a spatial goal (each is a full plan).
MAX_CANDIDATES = 100
#: Memory the exact nearest search may take (its two halves' enumerated sums).
NEAREST_MAX_BYTES = 2 * 2**30
#: Points of one section's path sent by a client (the longest simple path of a
#: workspace has at most its point count; this caps the request's size too).
MAX_PATH_POINTS = 100_000
#: GA work: population x (generations + 1) fitness evaluations at most.
MAX_GA_EVALUATIONS = 1_000_000
#: Figure formats matplotlib writes without extra packages.
FIGURE_EXTENSIONS = (".png", ".pdf", ".svg")
#: The most bytes of a plan file ``crplan view`` reads.
MAX_PLAN_FILE_BYTES = 16 * 2**20

__all__ = ["FIGURE_EXTENSIONS", "MAX_CANDIDATES", "MAX_COORDINATE_MM", "MAX_NEIGHBOURS",
           "MAX_PATH_POINTS", "MAX_SEED", "PLANNER_PARAMETERS", "ROBOT_NAME_RULE",
           "check_count", "check_input_file", "check_nearest", "check_output_file",
           "check_regular_or_absent", "path_kind",
           "check_output_folder", "check_planner_memory", "check_planner_params",
           "check_point", "check_robot_name",
           "check_seed", "parse_bool"]


def check_robot_name(name: object) -> str:
    """``name`` if it follows :data:`ROBOT_NAME_RULE`, else a :class:`ParameterError`.

    Examples
    --------
    >>> check_robot_name("arm-1")
    'arm-1'
    """
    if not isinstance(name, str) or re.fullmatch(ROBOT_NAME_PATTERN, name) is None:
        shown = name if not isinstance(name, str) or len(name) <= 80 else name[:80] + "..."
        raise ParameterError(f"robot name {shown!r}: expected {ROBOT_NAME_RULE}")
    return name


def check_count(label: str, value: object, low: int, high: int | None = None) -> int:
    """``value`` if it is a whole number in ``low..high``, else a :class:`ParameterError`.

    Examples
    --------
    >>> check_count("tasks", 10, 1, 1000)
    10
    """
    if not (isinstance(value, int) and not isinstance(value, bool) and value >= low and (
            high is None or value <= high)):
        accepted = f"{low}..{high}" if high is not None else f">= {low}"
        raise ParameterError(f"{label} {value!r}: expected a whole number {accepted}")
    return int(value)


def check_seed(seed: object) -> int | None:
    """A seed: ``None`` (fresh entropy) or a whole number ``0..MAX_SEED``.

    Examples
    --------
    >>> check_seed(7)
    7
    """
    if seed is None:
        return None
    return check_count("seed", seed, 0, MAX_SEED)


def check_point(point: object, label: str = "point") -> list[float]:
    """Three finite coordinates in mm, each within +-:data:`MAX_COORDINATE_MM`.

    Examples
    --------
    >>> check_point([100, 50, 150])
    [100.0, 50.0, 150.0]
    """
    try:
        out = [float(v) for v in point]  # type: ignore[attr-defined]
    except (TypeError, ValueError, OverflowError):
        out = []
    if len(out) != 3 or not all(math.isfinite(v) and abs(v) <= MAX_COORDINATE_MM
                                for v in out):
        raise ParameterError(f"{label} {point!r}: expected three finite numbers X,Y,Z in mm, "
                             f"each within +-{MAX_COORDINATE_MM:.0f}")
    return out


def parse_bool(label: str, value: object) -> bool:
    """``true``/``false`` (also ``1``/``0``, ``yes``/``no``); anything else is refused.

    Examples
    --------
    >>> parse_bool("repair_to_goal", "true"), parse_bool("compiled", False)
    (True, False)
    """
    if isinstance(value, bool):
        return value
    if isinstance(value, int) and value in (0, 1):
        return bool(value)
    if isinstance(value, str) and value.strip().lower() in ("true", "yes", "1", "false", "no", "0"):
        return value.strip().lower() in ("true", "yes", "1")
    raise ParameterError(f"{label} {value!r}: expected true or false")


@dataclass(frozen=True)
class Param:
    """A planner parameter's type (``int``, ``float`` or ``bool``) and bounds."""

    kind: str
    low: float = 0
    high: float = 0
    optional: bool = False

    def check(self, label: str, value: object) -> object:
        if value is None and self.optional:
            return None
        if self.kind == "bool":
            return parse_bool(label, value)
        if self.kind == "int":
            return check_count(label, value, int(self.low), int(self.high))
        if not (isinstance(value, (int, float)) and not isinstance(value, bool)
                and math.isfinite(value) and self.low <= value <= self.high):
            raise ParameterError(f"{label} {value!r}: expected a number "
                                 f"{self.low:g}..{self.high:g}"
                                 + (" or null" if self.optional else ""))
        return float(value)


_PROB = Param("float", 0.0, 1.0)
#: Each built-in planner's parameters with their types and bounds (also in ``--help``).
#: A planner registered at run time is not listed: its parameters are only checked to
#: be plain finite values, and by the planner itself.
PLANNER_PARAMETERS: dict[str, dict[str, Param]] = {
    "astar": {"compiled": Param("bool")},
    "optimal": {"compiled": Param("bool")},
    "optimal-relaxed": {"max_genes": Param("int", 1, 1000)},
    "pareto": {},
    "ga": {"population": Param("int", 2, 10_000), "generations": Param("int", 0, 10_000),
           "max_genes": Param("int", 1, 1000), "mutation_rate": _PROB,
           "crossover_rate": _PROB, "invalid_step_penalty": Param("float", 0.0, 1e12),
           "repair_to_goal": Param("bool"), "compiled": Param("bool")},
    "ga-waypoints": {"population": Param("int", 2, 1000), "generations": Param("int", 0, 1000),
                     "max_via": Param("int", 0, 50), "mutation_rate": _PROB,
                     "walk": Param("int", 1, 100_000), "slack": Param("float", 0.0, 10.0),
                     "max_legs": Param("int", 1, 1000)},
    "wear-spreading": {"strength": Param("float", 0.0, 1e6), "exponent": Param("float", 0.0, 64.0),
                       "max_detour": Param("float", 0.0, 1e12, optional=True)},
}


def describe_parameters() -> str:
    """The parameters and bounds of :data:`PLANNER_PARAMETERS`, for ``--help``."""
    parts = []
    for planner, params in PLANNER_PARAMETERS.items():
        if params:
            items = ", ".join(f"{k} {p.kind}" + ("" if p.kind == "bool" else
                                                   f" {p.low:g}..{p.high:g}")
                              for k, p in params.items())
            parts.append(f"{planner}: {items}")
    return ("; ".join(parts) + f"; GA population x (generations+1) <= "
            f"{MAX_GA_EVALUATIONS:,}").replace("%", "%%")


def check_planner_params(planner: str, params: Mapping[str, Any]) -> dict[str, Any]:
    """``params`` for ``planner`` with their types and bounds checked (unknown names and
    planners are left to the planner registry, which names the accepted ones).

    Examples
    --------
    >>> check_planner_params("ga", {"generations": 10, "repair_to_goal": "true"})
    {'generations': 10, 'repair_to_goal': True}
    """
    if not isinstance(planner, str) or not isinstance(params, Mapping):
        raise ParameterError(f"planner {planner!r} with parameters {params!r}: expected a "
                             f"planner name and a mapping of parameters")
    spec = PLANNER_PARAMETERS.get(planner)
    out: dict[str, Any] = {}
    for key, value in params.items():
        if not isinstance(key, str) or not key.isidentifier():
            raise ParameterError(f"planner parameter {key!r}: expected a name such as "
                                 f"population")
        label = f"{planner} parameter {key}"
        if spec is not None and key in spec:
            out[key] = spec[key].check(label, value)
        elif isinstance(value, float) and not math.isfinite(value):
            raise ParameterError(f"{label} {value!r}: expected a finite number")
        else:
            out[key] = value
    if planner in ("ga", "ga-waypoints"):
        defaults = {"ga": (50, 3), "ga-waypoints": (24, 4)}[planner]
        population = out.get("population", defaults[0])
        generations = out.get("generations", defaults[1])
        work = population * (generations + 1)
        if work > MAX_GA_EVALUATIONS:
            raise ParameterError(f"{planner} population {population} x (generations "
                                 f"{generations} + 1) = {work:,} evaluations: expected at "
                                 f"most {MAX_GA_EVALUATIONS:,}")
    return out


def check_nearest(genv: GlobalEnvironment, k: int, label: str = "k") -> None:
    """Refuse, before it starts, an exact nearest search that would not fit in
    :data:`NEAREST_MAX_BYTES` (estimated from the sizes it enumerates), and a ``k``
    outside ``1..MAX_NEIGHBOURS``."""
    check_count(label, k, 1, MAX_NEIGHBOURS)
    sizes = [env.n_points for env in genv.sections]
    s = len(sizes)
    if genv.composition == "rotate" or s == 1:
        return  # the brute-force search works in chunks and has its own limit
    half = s // 2
    a, b = math.prod(sizes[:half]), math.prod(sizes[half:])
    kk = min(k + 8, b)
    need = a * (8 * half + 48 + 16 * kk) + b * (8 * (s - half) + 56)
    if need > NEAREST_MAX_BYTES:
        raise ParameterError(
            f"nearest search over {s} sections of {'x'.join(map(str, sizes))} points: about "
            f"{need / 2**30:,.1f} GiB, more than the {NEAREST_MAX_BYTES / 2**30:.0f} GiB "
            f"allowed; use fewer sections or a coarser --steps-per-move")


def check_planner_memory(planner: str, params: Mapping[str, Any],
                         genv: GlobalEnvironment) -> None:
    """Refuse, before it starts, a plan whose working arrays would exceed
    :data:`NEAREST_MAX_BYTES`: ``optimal-relaxed`` keeps one parent array per gene
    (4 bytes a point) besides its distances."""
    if planner != "optimal-relaxed":
        return
    genes = params.get("max_genes", 13)
    points = max(env.n_points for env in genv.sections)
    need = points * (4 * (genes + 1) + 16)
    if need > NEAREST_MAX_BYTES:
        raise ParameterError(
            f"optimal-relaxed max_genes {genes} on {points:,} points: about "
            f"{need / 2**30:,.1f} GiB, more than the {NEAREST_MAX_BYTES / 2**30:.0f} GiB "
            f"allowed; use fewer genes or a coarser --steps-per-move")


def path_kind(path: str | Path) -> str | None:
    """What is at ``path`` (symbolic links followed): ``None`` (nothing), ``"file"`` (a
    regular file), else ``"folder"``, ``"FIFO"``, ``"device"``, ``"socket"`` or
    ``"special file"``. Only ``stat``: nothing is opened, so a FIFO cannot block.

    Examples
    --------
    >>> path_kind("/dev/null"), path_kind("/nonexistent/x")
    ('device', None)
    """
    try:
        mode = os.stat(path).st_mode
    except (FileNotFoundError, NotADirectoryError):
        return None
    except (OSError, ValueError) as exc:  # a name too long, a NUL, no permission
        raise ParameterError(f"{str(path)[:200]!r}: cannot be examined "
                             f"({getattr(exc, 'strerror', None) or exc})") from None
    if stat.S_ISREG(mode):
        return "file"
    if stat.S_ISDIR(mode):
        return "folder"
    if stat.S_ISFIFO(mode):
        return "FIFO"
    if stat.S_ISCHR(mode) or stat.S_ISBLK(mode):
        return "device"
    return "socket" if stat.S_ISSOCK(mode) else "special file"


def check_regular_or_absent(path: str | Path, what: str) -> Path:
    """``path`` if nothing is there or a regular file; a folder, a device, a FIFO or a
    socket is a :class:`ParameterError` (crplan reads and writes only regular files:
    SQLite would leave a ``-journal`` beside a device, a FIFO would block the reader).

    Examples
    --------
    >>> check_regular_or_absent("/nonexistent/fleet.db", "--db").name
    'fleet.db'
    """
    if str(path) == "":
        raise ParameterError(f"{what} '': expected a file name")
    kind = path_kind(path)
    if kind not in (None, "file"):
        raise ParameterError(f"{what} {str(path)!r} is a {kind}: expected a regular file "
                             f"(or a name that does not exist yet)")
    return Path(path)


def check_input_file(path: str | Path, what: str, max_bytes: int = MAX_PLAN_FILE_BYTES
                     ) -> Path:
    """An existing regular file of at most ``max_bytes`` (a folder, a device or a FIFO
    is refused by what it is, without opening it)."""
    p = check_regular_or_absent(path, what)
    if not p.is_file():
        raise ParameterError(f"{what} {str(p)!r} does not exist: expected a file")
    size = p.stat().st_size
    if size > max_bytes:
        raise ParameterError(f"{what} {str(p)!r} has {size:,} bytes: expected at most "
                             f"{max_bytes:,}")
    return p


def _writable_ancestor(p: Path, what: str) -> None:
    """The nearest existing folder above ``p`` is a writable folder (it or the folders
    between it and ``p`` are created when written)."""
    parent = p.parent
    while not parent.exists() and parent != parent.parent:
        parent = parent.parent
    if not parent.is_dir():
        raise ParameterError(f"{what} {str(p)!r}: {str(parent)!r} is a file, not a folder")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise ParameterError(f"{what} {str(p)!r}: folder {str(parent)!r} is not writable")


def check_output_file(path: str | Path, what: str,
                      extensions: tuple[str, ...] = FIGURE_EXTENSIONS) -> Path:
    """A file to write: its extension among ``extensions``, not a folder, in a folder
    that exists or can be made. Checks only; creates nothing.

    Examples
    --------
    >>> check_output_file("plots/p.png", "plot").name
    'p.png'
    """
    p = Path(path)
    if str(path) == "" or p.suffix.lower() not in extensions:
        raise ParameterError(f"{what} {str(path)!r}: expected a file name ending in "
                             f"{', '.join(extensions)}")
    if p.is_dir():
        raise ParameterError(f"{what} {str(p)!r} is a folder: expected a file name")
    check_regular_or_absent(p, what)
    if p.exists() and not os.access(p, os.W_OK):
        raise ParameterError(f"{what} {str(p)!r} is not writable")
    _writable_ancestor(p, what)
    return p


def check_output_folder(path: str | Path, what: str) -> Path:
    """A folder to write into: an existing folder or one that can be made (not a file).
    Checks only; creates nothing."""
    p = Path(path)
    if str(path) == "":
        raise ParameterError(f"{what} '': expected a folder name")
    kind = path_kind(p)
    if kind not in (None, "folder"):
        raise ParameterError(f"{what} {str(p)!r} is a {kind}: expected a folder")
    if p.is_dir():
        if not os.access(p, os.W_OK | os.X_OK):
            raise ParameterError(f"{what} {str(p)!r} is not writable")
        return p
    _writable_ancestor(p, what)
    return p
