"""Analytic Hierarchy Process (paper §4.1, SPEC §4): criteria weights from judgements.

Random index table (Saaty), n = 1..10: 0, 0, 0.58, 0.90, 1.12, 1.24, 1.32, 1.41, 1.45,
1.49. ``CR = CI / RI(n)`` with ``CI = (lambda_max - n) / (n - 1)``; ``CR > 0.1`` is an
error unless explicitly allowed.
"""

from __future__ import annotations

import csv
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from fractions import Fraction
from importlib import resources

import numpy as np

from crplan.decision.criteria import DEFAULT_CRITERIA
from crplan.errors import AHPError, InconsistentJudgements

#: The criteria judged by default: the registry's default set (Table 3's order).
CRITERIA = DEFAULT_CRITERIA

#: Saaty's random consistency index for n = 1..10.
RANDOM_INDEX = (0.0, 0.0, 0.58, 0.90, 1.12, 1.24, 1.32, 1.41, 1.45, 1.49)
CR_LIMIT = 0.1
SCALE_MIN, SCALE_MAX = 1.0 / 9.0, 9.0
_RECIPROCAL_TOLERANCE = 1e-2  # "1/3" is often written 0.33
METHODS = ("eigenvector", "geometric_mean")


@dataclass(frozen=True)
class AHPResult:
    """Weights of an AHP matrix with its consistency figures."""

    criteria: tuple[str, ...]
    matrix: np.ndarray
    weights: np.ndarray
    lambda_max: float
    ci: float
    cr: float

    @property
    def consistent(self) -> bool:
        return self.cr <= CR_LIMIT

    def as_dict(self) -> dict[str, object]:
        return {
            "criteria": list(self.criteria),
            "weights": [float(w) for w in self.weights],
            "lambda_max": float(self.lambda_max),
            "ci": float(self.ci),
            "cr": float(self.cr),
            "consistent": bool(self.consistent),
        }


def parse_matrix(text: str) -> np.ndarray:
    """Parse ``"1,3,5;1/3,1,9;1/5,1/9,1"`` (rows by ``;``, fractions allowed).

    Examples
    --------
    >>> parse_matrix("1,3;1/3,1").tolist()
    [[1.0, 3.0], [0.3333333333333333, 1.0]]
    """
    rows = [r for r in text.strip().split(";")]
    out: list[list[float]] = []
    for r in rows:
        row = []
        for cell in r.split(","):
            c = cell.strip()
            try:
                row.append(float(Fraction(c)) if "/" in c else float(c))
            except (ValueError, ZeroDivisionError):
                raise AHPError(
                    f"matrix entry {c!r}: expected a number or a fraction such as 1/3"
                ) from None
        out.append(row)
    widths = {len(r) for r in out}
    if len(widths) != 1:
        raise AHPError(
            f"matrix {text!r}: rows have {sorted(widths)} entries; expected a square matrix"
        )
    return np.array(out, dtype=float)


def validate_matrix(
    matrix: np.ndarray, criteria: Sequence[str], allow_outside_scale: bool = False
) -> np.ndarray:
    a = np.asarray(matrix, dtype=float)
    if a.ndim != 2 or a.shape[0] != a.shape[1]:
        raise AHPError(f"matrix of shape {a.shape}: expected a square n x n matrix")
    n = a.shape[0]
    if n < 2:
        raise AHPError(f"matrix of size {n}x{n}: expected at least 2 criteria to compare")
    if n > len(RANDOM_INDEX):
        raise AHPError(
            f"matrix of size {n}x{n}: at most {len(RANDOM_INDEX)} criteria are supported "
            f"(the random-index table ends there)"
        )
    if len(criteria) != n:
        raise AHPError(f"{len(criteria)} criteria names for a {n}x{n} matrix: expected {n}")
    if not np.all(np.isfinite(a)):
        i, j = np.argwhere(~np.isfinite(a))[0]
        raise AHPError(f"matrix entry [{i},{j}] = {a[i, j]}: expected a finite number")
    if np.any(a <= 0):
        i, j = np.argwhere(a <= 0)[0]
        raise AHPError(f"matrix entry [{i},{j}] = {a[i, j]:g}: expected a positive number")
    if not np.allclose(np.diag(a), 1.0):
        i = int(np.argmax(np.abs(np.diag(a) - 1)))
        raise AHPError(f"matrix diagonal [{i},{i}] = {a[i, i]:g}: expected 1")
    prod = a * a.T
    if np.any(np.abs(prod - 1.0) > _RECIPROCAL_TOLERANCE):
        i, j = np.argwhere(np.abs(prod - 1.0) > _RECIPROCAL_TOLERANCE)[0]
        raise AHPError(
            f"matrix entries [{i},{j}] = {a[i, j]:g} and [{j},{i}] = {a[j, i]:g} are not "
            f"reciprocal: expected [{j},{i}] = 1/{a[i, j]:g}"
        )
    if not allow_outside_scale:
        bad = (a < SCALE_MIN - 1e-9) | (a > SCALE_MAX + 1e-9)
        if np.any(bad):
            i, j = np.argwhere(bad)[0]
            raise AHPError(
                f"matrix entry [{i},{j}] = {a[i, j]:g} is outside Saaty's scale 1/9..9 "
                f"(allow it explicitly to use it)"
            )
    return a


def check_criteria_names(criteria: Sequence[str], known: Sequence[str] | None = None) -> None:
    if len(set(criteria)) != len(criteria):
        raise AHPError(f"criteria {list(criteria)}: names must be distinct")
    if known is not None:
        for c in criteria:
            if c not in known:
                raise AHPError(f"criterion {c!r}: expected one of {', '.join(known)}")


def matrix_from_judgements(
    judgements: Mapping[tuple[str, str], float] | Sequence[str],
    criteria: Sequence[str] = CRITERIA,
    fill_equal: bool = False,
) -> np.ndarray:
    """Build the reciprocal matrix from judgements ``A:B=V`` (A is V times as important).

    Examples
    --------
    >>> matrix_from_judgements(["distance:motor=3"], ("distance", "motor")).tolist()
    [[1.0, 3.0], [0.3333333333333333, 1.0]]
    """
    if not isinstance(judgements, Mapping):
        judgements = parse_judgements(judgements)
    crit = list(criteria)
    n = len(crit)
    a = np.full((n, n), np.nan)
    np.fill_diagonal(a, 1.0)
    for (x, y), v in judgements.items():
        for name in (x, y):
            if name not in crit:
                raise AHPError(f"judgement {x}:{y}: unknown criterion {name!r}; expected one of "
                               f"{', '.join(crit)}")
        if x == y:
            raise AHPError(f"judgement {x}:{y}={v:g}: a criterion is not compared with itself")
        i, j = crit.index(x), crit.index(y)
        if not math.isfinite(v) or v <= 0:
            raise AHPError(f"judgement {x}:{y}={v}: expected a positive number")
        if not np.isnan(a[i, j]):
            raise AHPError(f"judgement {x}:{y}={v:g}: this pair is judged twice")
        a[i, j], a[j, i] = v, 1.0 / v
    missing = [(crit[i], crit[j]) for i in range(n) for j in range(i + 1, n) if np.isnan(a[i, j])]
    if missing:
        if not fill_equal:
            names = ", ".join(f"{x}:{y}" for x, y in missing)
            raise AHPError(f"judgements missing for {names}: give them, or ask for unspecified "
                           f"pairs to count as equal (1)")
        a[np.isnan(a)] = 1.0
    return a


def parse_judgements(items: Sequence[str]) -> dict[tuple[str, str], float]:
    """Parse ``["distance:motor=3", "motor:accuracy=1/5"]``."""
    out: dict[tuple[str, str], float] = {}
    for item in items:
        try:
            pair, value = item.split("=")
            x, y = (s.strip() for s in pair.split(":"))
            v = float(Fraction(value.strip()))
        except (ValueError, ZeroDivisionError):
            raise AHPError(
                f"judgement {item!r}: expected A:B=V, e.g. distance:motor=3 or motor:accuracy=1/5"
            ) from None
        if (x, y) in out or (y, x) in out:
            raise AHPError(f"judgement {item!r}: the pair {x}:{y} is judged twice")
        out[(x, y)] = v
    return out


def ahp_weights(
    matrix: np.ndarray,
    criteria: Sequence[str] = CRITERIA,
    method: str = "eigenvector",
    allow_inconsistent: bool = False,
    allow_outside_scale: bool = False,
) -> AHPResult:
    """Weights, lambda_max, CI and CR of a pairwise comparison matrix.

    Examples
    --------
    >>> r = ahp_weights(parse_matrix("1,3,5;1/3,1,9;1/5,1/9,1"), ("a", "b", "c"),
    ...                 allow_inconsistent=True)
    >>> [round(float(w), 3) for w in r.weights], round(r.cr, 2)
    ([0.589, 0.344, 0.067], 0.28)
    """
    check_criteria_names(criteria)
    a = validate_matrix(matrix, criteria, allow_outside_scale)
    n = a.shape[0]
    if method not in METHODS:
        raise AHPError(f"method {method!r}: expected one of {', '.join(METHODS)}")
    vals, vecs = np.linalg.eig(a)
    k = int(np.argmax(vals.real))
    lam = float(vals[k].real)
    if method == "eigenvector":
        w = np.abs(vecs[:, k].real)
    else:
        w = np.exp(np.log(a).mean(axis=1))
    w = w / w.sum()
    ci = max(0.0, (lam - n) / (n - 1))
    ri = RANDOM_INDEX[n - 1]
    cr = ci / ri if ri > 0 else 0.0
    result = AHPResult(tuple(criteria), a, w, lam, ci, cr)
    if cr > CR_LIMIT and not allow_inconsistent:
        raise InconsistentJudgements(
            f"consistency ratio {cr:.3f} exceeds {CR_LIMIT}: "
            f"{_culprits_text(a, w, criteria)}; revise it or allow inconsistency explicitly"
        )
    return result


#: Deviations within this fraction of the largest count as equally large: for 3 x 3
#: matrices all three are equal in exact arithmetic and differ only in their last bits.
TIE_RELATIVE_TOLERANCE = 1e-9


def inconsistent_judgements(a: np.ndarray, w: np.ndarray) -> list[tuple[int, int, float]]:
    """Every judgement ``(i, j, implied)`` whose departure from ``w_i / w_j`` is the
    largest, within :data:`TIE_RELATIVE_TOLERANCE` of it (so rounding never picks one of
    equal candidates). Rule for the order: upper-triangle order of the matrix (row, then
    column); each named the way a user writes it, the larger side first.

    >>> a = np.array([[1, 3, 5], [1/3, 1, 9], [1/5, 1/9, 1]])
    >>> r = ahp_weights(a, ("a", "b", "c"), allow_inconsistent=True)
    >>> [(i, j) for i, j, _ in inconsistent_judgements(a, r.weights)]
    [(0, 1), (0, 2), (1, 2)]
    """
    implied = w[:, None] / w[None, :]
    dev = np.triu(np.abs(np.log(a / implied)), k=1)
    top = float(dev.max())
    out = []
    for i, j in zip(*np.nonzero(dev >= top * (1 - TIE_RELATIVE_TOLERANCE))):
        if a[i, j] < 1:  # the larger side first
            i, j = j, i
        out.append((int(i), int(j), float(implied[i, j])))
    return out


def most_inconsistent_judgement(a: np.ndarray, w: np.ndarray) -> tuple[int, int, float]:
    """The first of :func:`inconsistent_judgements` (a unique culprit where there is one)."""
    return inconsistent_judgements(a, w)[0]


def _culprits_text(a: np.ndarray, w: np.ndarray, criteria: Sequence[str]) -> str:
    culprits = inconsistent_judgements(a, w)
    named = [f"{criteria[i]}:{criteria[j]}={_fmt(a[i, j])} (the weights imply about "
             f"{_fmt(implied)})" for i, j, implied in culprits]
    if len(culprits) == 1:
        return f"the most inconsistent judgement is {named[0]}"
    why = (" (with three criteria the inconsistency cannot be located: every judgement "
           "departs equally)" if a.shape[0] == 3 else "")
    return f"{len(culprits)} judgements are equally inconsistent{why}: {', '.join(named)}"


def _fmt(v: float) -> str:
    if v >= 1:
        return f"{v:g}" if abs(v - round(v)) > 1e-9 else str(int(round(v)))
    inv = 1 / v
    return f"1/{int(round(inv))}" if abs(inv - round(inv)) < 1e-9 else f"{v:.3g}"


# ------------------------------------------------------------------ Table 3 presets
def table3_presets() -> dict[int, np.ndarray]:
    """Table 3's 15 weight combinations (paper), combination 15 kept as 1, 1, 1, 1."""
    text = resources.files("crplan.data").joinpath("table3_weights.csv").read_text()
    rows = list(csv.DictReader(text.splitlines()))
    return {int(r["combination"]): np.array([float(r[c]) for c in CRITERIA]) for r in rows}


def preset_weights(combination: int) -> np.ndarray:
    presets = table3_presets()
    if combination not in presets:
        raise AHPError(f"preset {combination!r}: expected a Table 3 combination 1..{len(presets)}")
    return presets[combination]


def prioritised_criteria(combination: int) -> tuple[str, ...]:
    """The criteria Table 3 prioritises in a combination (all four for combination 15)."""
    w = preset_weights(combination)
    return tuple(c for c, v in zip(CRITERIA, w) if v >= w.max() - 1e-9)


def judgements_for_priorities(prioritised: Sequence[str]) -> dict[tuple[str, str], float]:
    """Judgement 9 for each prioritised criterion over each other one (SPEC §4)."""
    return {(p, o): 9.0 for p in prioritised for o in CRITERIA if o not in prioritised}
