"""Ties between computed numbers, decided by a documented rule, never by rounding.

Two values computed along different routes (sums in another order, another library
build) can differ in their last bits where in exact arithmetic they are equal; a choice
or a message that takes "the smallest" must not depend on which way that noise fell.
Values within :data:`RELATIVE` of each other (or :data:`ABSOLUTE`, near zero) are ties;
among ties the first in the caller's order (its documented order: index, rank) wins.

>>> first_minimum([1.0 + 1e-15, 1.0, 2.0])  # equal to rounding: the first
0
>>> first_minimum([1.0, 0.5])
1
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

#: Values whose difference is at most this fraction of their size are equal.
RELATIVE = 1e-9
#: ... or at most this much in absolute terms (values near zero).
ABSOLUTE = 1e-12


def tolerance(value: float) -> float:
    """The largest difference from ``value`` that is a tie."""
    return max(ABSOLUTE, RELATIVE * abs(float(value)))


def first_minimum(values: Sequence[float] | np.ndarray) -> int:
    """The index of the first value within :func:`tolerance` of the smallest."""
    v = np.asarray(values, dtype=float)
    if v.size == 0:
        raise ValueError("first_minimum of no values")
    low = float(np.nanmin(v))
    return int(np.flatnonzero(v <= low + tolerance(low))[0])


def is_below(value: float, best: float) -> bool:
    """Whether ``value`` is smaller than ``best`` by more than a tie (so a later
    candidate replaces an earlier one only when it is really better)."""
    return value < best - tolerance(best)


def order(values: Sequence[float] | np.ndarray, then: np.ndarray) -> np.ndarray:
    """Indices sorting ``values`` ascending, where values within :func:`tolerance` of the
    first of their run are ties, ordered by ``then`` (one integer key per value, e.g. a
    rank of index coordinates).

    >>> order([2.0, 1.0 + 1e-15, 1.0], np.array([0, 2, 1])).tolist()
    [2, 1, 0]
    """
    v = np.asarray(values, dtype=float)
    by_value = np.lexsort((then, v))
    out: list[int] = []
    run: list[int] = []
    for i in by_value:
        if run and v[i] > v[run[0]] + tolerance(v[run[0]]):
            out += sorted(run, key=lambda j: then[j])
            run = []
        run.append(int(i))
    out += sorted(run, key=lambda j: then[j])
    return np.asarray(out, dtype=np.int64)
