"""Criteria weights from what a user gives: a Table 3 preset, AHP judgements or a weight
vector. The one place that turns any of them into weights, for the CLI and the web app.

Judgements come in three shapes, all meaning "A is V times as important as B":
``["distance:motor=3", "motor:accuracy=1/5"]``, ``{"distance:motor": 3}`` and
``{("distance", "motor"): 3}``. Pairs not judged count as equal (1) unless asked
otherwise, and the AHP consistency check applies (CR > 0.1 is an error unless allowed).
Every judgement is a finite number > 0; weights are finite, in 0..:data:`MAX_WEIGHT`,
and not all zero.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from fractions import Fraction
from typing import TYPE_CHECKING

from crplan.decision.names import DEFAULT_CRITERIA, DISTANCE
from crplan.errors import AHPError, ParameterError

if TYPE_CHECKING:
    from crplan.decision.ahp import AHPResult

#: The largest weight accepted: F adds weighted criteria of up to about 1e6 (mm, steps),
#: so weights up to 1e9 keep every F far from overflowing a float.
MAX_WEIGHT = 1e9
#: The largest number of judgements or matrix rows read (the criteria registry is small).
MAX_JUDGEMENTS = 1000

#: Judgements in any of the three accepted shapes.
Judgements = Sequence[str] | Mapping[str, object] | Mapping[tuple[str, str], object]


def normalise_judgements(
    judgements: Judgements, criteria: Sequence[str] = DEFAULT_CRITERIA
) -> dict[tuple[str, str], float]:
    """Judgements as ``{(A, B): V}``, from any of the three accepted shapes.

    Examples
    --------
    >>> normalise_judgements({"distance:motor": "1/3"})
    {('distance', 'motor'): 0.3333333333333333}
    >>> normalise_judgements(["distance:motor=3"]) == normalise_judgements(
    ...     {("distance", "motor"): 3})
    True
    """
    if isinstance(judgements, str):
        judgements = [judgements]
    if not isinstance(judgements, (Mapping, list, tuple)):
        raise AHPError(f"judgements {judgements!r}: expected a list of A:B=V or a mapping "
                       f"of A:B to V")
    items = list(judgements.items()) if isinstance(judgements, Mapping) else [
        _split(item) for item in judgements]
    if len(items) > MAX_JUDGEMENTS:
        raise AHPError(f"{len(items)} judgements: expected at most {MAX_JUDGEMENTS}")
    out: dict[tuple[str, str], float] = {}
    for key, value in items:
        pair = _pair(key, criteria)
        if pair in out or pair[::-1] in out:
            raise AHPError(f"judgement {pair[0]}:{pair[1]}: this pair is judged twice")
        out[pair] = _value(pair, value)
    return out


def _split(item: object) -> tuple[str, str]:
    if not isinstance(item, str) or item.count("=") != 1:
        raise AHPError(f"judgement {item!r}: expected A:B=V, e.g. distance:motor=3 or "
                       f"motor:accuracy=1/5")
    key, value = item.split("=")
    return key, value


def parse_matrix(text: str) -> list[list[float]]:
    """A pairwise comparison matrix from ``"1,3,5;1/3,1,9;1/5,1/9,1"``: every entry a
    finite number > 0, rows of equal length (square and reciprocal: checked by AHP).

    Examples
    --------
    >>> parse_matrix("1,3;1/3,1")
    [[1.0, 3.0], [0.3333333333333333, 1.0]]
    """
    rows = text.strip().split(";")
    if len(rows) > MAX_JUDGEMENTS:
        raise AHPError(f"matrix with {len(rows)} rows: expected at most {MAX_JUDGEMENTS}")
    out = [[_number(f"matrix entry {c.strip()!r}", c) for c in r.split(",")] for r in rows]
    if len({len(r) for r in out}) != 1 or len(out[0]) != len(out):
        raise AHPError(f"matrix {text!r}: rows have {[len(r) for r in out]} entries; "
                       f"expected a square matrix")
    return out


def _number(label: str, value: object) -> float:
    """A finite number > 0 from a number or text such as ``3``, ``1/5``, ``0.5``."""
    try:
        if isinstance(value, bool):
            raise TypeError
        if isinstance(value, str):
            v = value.strip()
            out = float(Fraction(v)) if "/" in v else float(v)
        else:
            out = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError, ZeroDivisionError, OverflowError):
        out = math.nan
    if not (math.isfinite(out) and out > 0):
        raise AHPError(f"{label}: expected a positive number (finite, > 0), e.g. 3 or 1/5")
    return out


def _pair(key: object, criteria: Sequence[str]) -> tuple[str, str]:
    if isinstance(key, str) and key.count(":") == 1:
        a, b = key.split(":")
        return a.strip(), b.strip()
    if isinstance(key, tuple) and len(key) == 2 and all(isinstance(k, str) for k in key):
        return key[0].strip(), key[1].strip()
    raise AHPError(f"judgement {key!r}: expected A:B=V with A, B among {', '.join(criteria)}")


def _value(pair: tuple[str, str], value: object) -> float:
    return _number(f"judgement {pair[0]}:{pair[1]}={value!r}", value)


def ahp_from_judgements(
    judgements: Judgements,
    criteria: Sequence[str] = DEFAULT_CRITERIA,
    *,
    fill_equal: bool = True,
    allow_inconsistent: bool = False,
    method: str = "eigenvector",
    allow_outside_scale: bool = False,
) -> AHPResult:
    """AHP weights and consistency figures of judgements over ``criteria``.

    Examples
    --------
    >>> r = ahp_from_judgements({"distance:motor": 3})
    >>> [round(float(w), 3) for w in r.weights], r.consistent
    ([0.331, 0.188, 0.241, 0.241], True)
    """
    from crplan.decision.ahp import ahp_weights, matrix_from_judgements

    items = normalise_judgements(judgements, criteria)
    matrix = matrix_from_judgements(items, criteria, fill_equal=fill_equal)
    return ahp_weights(matrix, criteria, method=method, allow_inconsistent=allow_inconsistent,
                       allow_outside_scale=allow_outside_scale)


def check_weights(weights: Sequence[object], criteria: Sequence[str] = DEFAULT_CRITERIA
                  ) -> list[float]:
    """``weights`` as floats if there is one number in 0..:data:`MAX_WEIGHT` per
    criterion, not all zero (F would be 0 for every path), else a
    :class:`ParameterError` that names them and the criteria.

    Examples
    --------
    >>> check_weights([1, 0, 0, 2])
    [1.0, 0.0, 0.0, 2.0]
    """
    try:
        if isinstance(weights, (str, bytes)) or any(isinstance(w, bool) for w in weights):
            raise TypeError
        out = [float(w) for w in weights]  # type: ignore[arg-type]
    except (TypeError, ValueError, OverflowError):
        out = []
    if len(out) != len(criteria) or not all(math.isfinite(w) and 0 <= w <= MAX_WEIGHT
                                            for w in out):
        shown = (list(weights) if isinstance(weights, (list, tuple)) else repr(weights)[:80])
        raise ParameterError(f"weights {shown}: expected {len(criteria)} finite numbers >= 0 "
                             f"(at most {MAX_WEIGHT:g}), one per criterion "
                             f"({','.join(criteria)})")
    if not any(out):
        raise ParameterError(f"weights {out}: all zero (every path would score F = 0); "
                             f"give at least one weight > 0")
    return out


def resolve_weights(
    *,
    preset: int | None = None,
    judgements: Judgements | None = None,
    weights: Sequence[object] | None = None,
    criteria: Sequence[str] = DEFAULT_CRITERIA,
    allow_inconsistent: bool = False,
) -> list[float]:
    """Weights for ``criteria`` from at most one of a Table 3 ``preset`` (the default
    criteria only), ``judgements`` (unjudged pairs equal) or a ``weights`` vector; with
    none of them, every weight is 1 (for the default criteria: Table 3's combination 15).

    Examples
    --------
    >>> resolve_weights(preset=7)
    [0.45, 0.05, 0.05, 0.45]
    >>> [round(w, 3) for w in resolve_weights(judgements=[])]  # given, but empty: all equal
    [0.25, 0.25, 0.25, 0.25]
    """
    criteria = tuple(criteria)
    given = [k for k, v in (("preset", preset), ("judgements", judgements),
                            ("weights", weights)) if v is not None]
    if len(given) > 1:
        raise ParameterError(f"{' and '.join(given)}: give at most one way to set the weights")
    if weights is not None:
        return check_weights(weights, criteria)
    if judgements is not None:
        result = ahp_from_judgements(judgements, criteria, allow_inconsistent=allow_inconsistent)
        return [float(w) for w in result.weights]
    if preset is not None:
        from crplan.decision.ahp import preset_weights

        if isinstance(preset, bool) or not isinstance(preset, int):
            raise AHPError(f"preset {preset!r}: expected a Table 3 combination 1..15")
        if criteria != DEFAULT_CRITERIA:
            raise ParameterError(f"preset {preset!r}: Table 3's presets weight "
                                 f"{','.join(DEFAULT_CRITERIA)}, not {','.join(criteria)}; "
                                 f"give judgements or weights")
        return [float(w) for w in preset_weights(preset)]
    return [1.0] * len(criteria)


def distance_only_weights(criteria: Sequence[str] = DEFAULT_CRITERIA) -> tuple[float, ...]:
    """Weight 1 on the distance criterion, 0 on the others: planning the shortest path.

    Examples
    --------
    >>> distance_only_weights()
    (1.0, 0.0, 0.0, 0.0)
    """
    if DISTANCE not in criteria:
        raise ParameterError(f"criteria {list(criteria)}: no {DISTANCE!r} criterion to "
                             f"weight")
    return tuple(1.0 if c == DISTANCE else 0.0 for c in criteria)


def is_distance_only(weights: Sequence[float], criteria: Sequence[str] = DEFAULT_CRITERIA
                     ) -> bool:
    """Whether ``weights`` weight distance alone (any positive weight, the rest 0)."""
    if DISTANCE not in criteria or len(weights) != len(criteria):
        return False
    return all((w > 0) if c == DISTANCE else (w == 0) for c, w in zip(criteria, weights))
