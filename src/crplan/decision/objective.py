"""The multi-fitness function ``F = sum_i w_i f_i`` (paper Eq. 2-3, SPEC §5).

This module is the one place that evaluates F. GA scores chromosomes with
:meth:`MultiFitness.evaluate_batch`; A* and the exact planners use the same
:attr:`MultiFitness.edge_weight` and :meth:`MultiFitness.terminal` that those
evaluations sum, so all planners agree on every path's F.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from itertools import chain

import numpy as np

from crplan.decision.criteria import Criterion, SectionWear, paper_criteria
from crplan.errors import ParameterError
from crplan.geometry.environments import Environment
from crplan.geometry.workspace import per_environment

#: Criteria weights: a sequence or an array, one per criterion.
Weights = Sequence[float] | np.ndarray

#: Added to F for each step of a chromosome that joins non-neighbours (SPEC §7).
DEFAULT_INVALID_STEP_PENALTY = 10_000.0


@dataclass(frozen=True)
class Evaluation:
    """F of one path and each criterion's raw value."""

    criteria: dict[str, float]
    fitness: float
    invalid_steps: int
    last: int

    @property
    def valid(self) -> bool:
        return self.invalid_steps == 0


@dataclass(frozen=True)
class BatchEvaluation:
    criteria: np.ndarray  # (P, n_criteria) raw values
    fitness: np.ndarray  # (P,)
    invalid_steps: np.ndarray  # (P,)


@dataclass(eq=False)
class MultiFitness:
    """F for paths of one section toward one goal point.

    Parameters
    ----------
    env : Environment
    weights : sequence of float
        One weight per criterion (Table 3 order for the paper's criteria).
    goal_point : array (3,)
        The spatial goal of the section (its goal index's point, or a free point).
    wear : SectionWear, optional
        Wear factors; ``None`` means no history.
    criteria : sequence of Criterion, optional
        Defaults to the paper's four.
    reference : mapping name -> float, optional
        Divide each named criterion by its reference value before weighting
        (normalisation; off by default, as in the paper).
    invalid_step_penalty : float
        Added to F per step between non-neighbours.

    Examples
    --------
    >>> from crplan.geometry.environments import build_environment
    >>> env = build_environment(2)
    >>> f = MultiFitness(env, [1, 1, 1, 1], env.points[31])
    >>> e = f.evaluate([30, 31])
    >>> e.criteria["motor"], e.criteria["mechanical"], e.criteria["accuracy"]
    (70.0, 1.0, 0.0)
    """

    env: Environment
    weights: Weights
    goal_point: np.ndarray
    wear: SectionWear | None = None
    criteria: Sequence[Criterion] = field(default_factory=paper_criteria)
    reference: Mapping[str, float] | None = None
    invalid_step_penalty: float = DEFAULT_INVALID_STEP_PENALTY

    def __post_init__(self) -> None:
        w = np.asarray(self.weights, dtype=float)
        names = [c.name for c in self.criteria]
        if w.shape != (len(names),) or not np.all(np.isfinite(w)) or np.any(w < 0):
            raise ParameterError(
                f"weights {list(np.atleast_1d(w))}: expected {len(names)} finite numbers >= 0 "
                f"for {', '.join(names)}"
            )
        self.goal_point = _goal_point(self.goal_point)
        scale = np.ones(len(names))
        for name, ref in (self.reference or {}).items():
            if name not in names:
                raise ParameterError(f"reference for {name!r}: expected one of {names}")
            if not ref > 0:
                raise ParameterError(f"reference {name}={ref!r}: expected a number > 0")
            scale[names.index(name)] = 1.0 / ref
        self._effective = w * scale
        wear = self._wear = self.wear or SectionWear.none(self.env)
        if wear.segment_factor.shape != (self.env.n_edges,):
            raise ParameterError(
                f"segment wear of shape {wear.segment_factor.shape}: expected "
                f"({self.env.n_edges},)"
            )
        rows, self._edge_index = [], []
        for k, c in enumerate(self.criteria):
            costs = c.edge_costs(self.env, wear)
            if costs is not None:
                rows.append(np.asarray(costs, dtype=float).reshape(self.env.n_edges))
                self._edge_index.append(k)
        #: Each edge criterion's raw cost per edge (not copied: they may be the
        #: environment's or the wear's own, read-only arrays).
        self.edge_rows: tuple[np.ndarray, ...] = tuple(rows)
        self._terminal_index = _terminal_index(self.criteria, self.env, self.goal_point)
        #: Those of them whose terminal cost is the distance to the goal point, which
        #: :meth:`evaluate` computes itself at the one end point.
        self._goal_distance = [getattr(self.criteria[k], "terminal_is_goal_distance", False)
                               for k in self._terminal_index]
        #: Weighted additive cost of each edge: the g-part of F.
        self.edge_weight = self._weighted_edge_sum()
        self._edge_floor: np.ndarray | None = None
        self._terminal_all: np.ndarray | None = None
        self._terminal_memo: _TerminalMemo | None = None
        self._edge_criteria: np.ndarray | None = None
        if self.env.n_edges and self.edge_weight.min() < 0:
            raise ParameterError("edge costs must be >= 0 for planning; a criterion gave less")

    def _weighted_edge_sum(self) -> np.ndarray:
        """``sum_k w_k cost_k`` row by row, in criterion order: the same floating-point
        values as ``0 + w_1 c_1 + w_2 c_2 + ...`` (a zero weight adds +0, a unit weight
        multiplies exactly), with no more passes over a million edges than needed. Not a
        BLAS product: at that size BLAS starts threads that keep spinning on the other
        core afterwards, slowing the search."""
        total: np.ndarray | None = None
        scratch: np.ndarray | None = None
        for row, k in enumerate(self._edge_index):
            weight = float(self._effective[k])
            if weight == 0.0:
                continue
            costs = self.edge_rows[row]
            if total is None:
                total = costs * weight
            elif weight == 1.0:
                total += costs
            else:
                if scratch is None:
                    scratch = np.empty(self.env.n_edges)
                np.multiply(costs, weight, out=scratch)
                total += scratch
        return np.zeros(self.env.n_edges) if total is None else total

    @property
    def edge_criteria(self) -> np.ndarray:
        """The edge criteria's costs stacked, shape (n_edge_criteria, E) (made on first
        use: only the Pareto planner needs them side by side)."""
        if self._edge_criteria is None:
            self._edge_criteria = np.array(self.edge_rows).reshape(len(self.edge_rows),
                                                                   self.env.n_edges)
        return self._edge_criteria

    def with_goal(self, goal_point: np.ndarray) -> MultiFitness:
        """The same objective toward another goal point: F's edge costs (weights, wear,
        criteria) are shared, not built again -- many goals under the same wear, as in a
        planning session or between two updates of the wear, pay for one build."""
        other = object.__new__(type(self))  # copy.copy's shallow copy, without its
        other.__dict__.update(self.__dict__)  # dispatch (once per section and plan)
        other.goal_point = _goal_point(goal_point)
        other._terminal_all = None
        return other

    def keep_terminals(self, most: int) -> None:
        """Keep :meth:`terminal_all` for up to ``most`` goal points (fewer where they
        would pass 4 MB; none where one would), for this objective and those
        :meth:`with_goal` makes from it: for an objective kept between plans, whose
        criteria's terminal costs depend on the goal point alone (each caller still gets
        its own copy)."""
        fit = min(most, _TERMINAL_MEMO_BYTES // max(8 * self.env.n_points, 1))
        self._terminal_memo = _TerminalMemo(fit) if fit >= 1 else None

    @property
    def criterion_names(self) -> list[str]:
        return [c.name for c in self.criteria]

    # ------------------------------------------------------------------ terms
    def terminal_criteria(self, nodes: np.ndarray) -> np.ndarray:
        """Raw terminal cost of each criterion at ``nodes``, shape (n_criteria, len)."""
        nodes = np.asarray(nodes, dtype=np.int64)
        out = np.zeros((len(self.criteria), nodes.size))
        for k in self._terminal_index:
            out[k] = self.criteria[k].terminal_costs(self.env, self.goal_point, nodes.ravel())
        return out

    def terminal(self, nodes: np.ndarray | int | None) -> np.ndarray:
        """Weighted terminal cost (the end-point part of F) at ``nodes`` (None: all)."""
        arr = None if nodes is None else np.atleast_1d(np.asarray(nodes, dtype=np.int64))
        out = np.zeros(self.env.n_points if arr is None else arr.size)
        for k in self._terminal_index:  # only the criteria that have a terminal cost
            cost = self.criteria[k].terminal_costs(self.env, self.goal_point, arr)
            out += self._effective[k] * np.asarray(cost)
        return out

    def edge_bounds(self) -> tuple[float, float]:
        """``(b, c)`` with ``edge_weight[e] >= b * length(e) + c`` for every edge: the
        weighted sums of each criterion's ``edge_bound`` (``per_mm``, ``floor``; see
        :class:`~crplan.decision.criteria.Criterion`). A criterion without one gives its
        smallest cost, found by one pass over its costs on the first call, and kept."""
        if self._edge_floor is None:
            self._edge_floor = np.array([self._bound(row, k)
                                         for row, k in enumerate(self._edge_index)])
        b = c = 0.0
        for row, k in enumerate(self._edge_index):
            per_mm, floor = self._edge_floor[row]
            b += float(self._effective[k] * per_mm)
            c += float(self._effective[k] * floor)
        return b, c

    def _bound(self, row: int, k: int) -> tuple[float, float]:
        bound = getattr(self.criteria[k], "edge_bound", None)
        if bound is not None:
            if not self.env.n_edges:
                return 0.0, 0.0
            per_mm, floor = bound(self.env, self._wear)
            return float(per_mm), float(floor)
        return 0.0, float(self.edge_rows[row].min()) if self.env.n_edges else 0.0

    def terminal_distance_scale(self) -> float | None:
        """``a`` when the terminal cost is exactly ``a * |p - goal point|`` (one
        criterion with ``terminal_is_goal_distance`` and no other terminal cost), else
        ``None``."""
        if len(self._terminal_index) == 1:
            k = self._terminal_index[0]
            if getattr(self.criteria[k], "terminal_is_goal_distance", False):
                return float(self._effective[k])
        return None

    def terminal_all(self) -> np.ndarray:
        """:meth:`terminal` at every point (the heuristic array of the paper's A*)."""
        if self._terminal_all is None:
            memo = self._terminal_memo
            if memo is None:
                self._terminal_all = self.terminal(None)
            else:
                key = self.goal_point.tobytes()
                kept = memo.get(key)
                if kept is None:
                    kept = memo.put(key, self.terminal(None))
                self._terminal_all = kept.copy()
        return self._terminal_all

    # ------------------------------------------------------------------ evaluation
    def evaluate_batch(
        self, paths: Sequence[Sequence[int]], invalid_step_penalty: float | None = None
    ) -> BatchEvaluation:
        """Evaluate many paths at once (vectorised over all their steps).

        ``invalid_step_penalty`` overrides the objective's own for this call (the GA's
        penalty is one of its parameters).
        """
        n_paths = len(paths)
        n_crit = len(self.criteria)
        lengths = np.fromiter(map(len, paths), dtype=np.int64, count=n_paths)
        if n_paths and lengths.min() < 1:
            raise ParameterError("a path is empty: expected at least one point")
        flat = np.fromiter(chain.from_iterable(paths), dtype=np.int64, count=int(lengths.sum()))
        self._check_indices(flat)
        ends = np.cumsum(lengths)
        starts = ends - lengths
        is_step = np.ones(flat.size, dtype=bool)
        is_step[starts] = False  # a step ends at every point but a path's first
        step_to = np.flatnonzero(is_step)
        eid = self.env.edge_ids(flat[step_to - 1], flat[step_to])
        owner = np.repeat(np.arange(n_paths), lengths - 1)
        valid = eid >= 0
        crit = np.zeros((n_paths, n_crit))
        for row, k in enumerate(self._edge_index):
            np.add.at(crit[:, k], owner[valid], self.edge_rows[row][eid[valid]])
        invalid = np.bincount(owner[~valid], minlength=n_paths)
        crit += self.terminal_criteria(flat[ends - 1]).T
        penalty = (self.invalid_step_penalty if invalid_step_penalty is None
                   else invalid_step_penalty)
        fitness = crit @ self._effective + penalty * invalid
        return BatchEvaluation(crit, fitness, invalid)

    def evaluate(self, path: Sequence[int]) -> Evaluation:
        """Evaluate one path: the very values of ``evaluate_batch([path])`` (the same
        errors too), without its machinery for many paths (a plan evaluates one path a
        section).

        Each criterion's edge costs are added one by one from 0.0 in path order, as
        ``np.add.at`` adds them in the batch; the terminal costs are added after, at the
        last point only (a criterion's whose cost is the distance to the goal point,
        ``terminal_is_goal_distance``, computed here as the paper's criterion and the
        compiled A* compute it: x, y, z summed in this order, then the square root, the
        same floating-point value); F is the same (1, n_criteria) product with the
        weights.
        """
        n = len(path)
        if n < 1:
            raise ParameterError("a path is empty: expected at least one point")
        nodes = np.fromiter(path, dtype=np.int64, count=n).tolist()
        if min(nodes) < 0 or max(nodes) >= self.env.n_points:
            self._check_indices(np.array(nodes))
        valid = _step_edges(self.env).valid_steps(nodes)
        invalid = n - 1 - len(valid)
        sums = [0.0] * len(self.criteria)
        ids = np.array(valid, dtype=np.int64)
        for row, k in enumerate(self._edge_index):
            total = 0.0
            for cost in self.edge_rows[row][ids].tolist():
                total += cost
            sums[k] = total
        end = nodes[-1]
        for k, goal_distance in zip(self._terminal_index, self._goal_distance):
            if goal_distance:
                dx, dy, dz = (self.env.points[end] - self.goal_point).tolist()
                sums[k] += math.sqrt(dx * dx + dy * dy + dz * dz)
                continue
            end_cost = self.criteria[k].terminal_costs(self.env, self.goal_point,
                                                       np.array([end], dtype=np.int64))
            sums[k] += float(np.asarray(end_cost, dtype=float).reshape(-1)[0])
        fitness = float((np.array([sums]) @ self._effective)[0])
        return Evaluation(
            criteria=dict(zip(self.criterion_names, sums)),
            fitness=fitness + self.invalid_step_penalty * invalid,
            invalid_steps=invalid,
            last=int(path[-1]),
        )

    def _check_indices(self, flat: np.ndarray) -> None:
        """Refuse a path index outside the environment (the first one, in path order)."""
        if flat.size and (flat.min() < 0 or flat.max() >= self.env.n_points):
            bad = flat[(flat < 0) | (flat >= self.env.n_points)][0]
            raise ParameterError(
                f"path index {bad}: expected 0..{self.env.n_points - 1} in Environment "
                f"{self.env.kind}"
            )


#: The most bytes :meth:`MultiFitness.keep_terminals` keeps for one objective.
_TERMINAL_MEMO_BYTES = 4 * 2**20


class _TerminalMemo:
    """Terminal arrays by goal point (its bytes), at most ``most``, the oldest dropped
    first; shared by an objective and its :meth:`MultiFitness.with_goal` copies (no lock:
    each step is one dict operation, and the memo stays picklable)."""

    def __init__(self, most: int) -> None:
        self._most = most
        self._arrays: dict[bytes, np.ndarray] = {}

    def get(self, key: bytes) -> np.ndarray | None:
        return self._arrays.get(key)

    def put(self, key: bytes, values: np.ndarray) -> np.ndarray:
        values.flags.writeable = False
        while len(self._arrays) >= self._most:
            self._arrays.pop(next(iter(list(self._arrays)), key), None)
        self._arrays[key] = values
        return values


class _StepEdges:
    """The edge id of a step ``u -> v`` as :meth:`Environment.edge_ids` finds it (the
    first such edge in adjacency order; -1 between non-neighbours), one point's
    neighbours put in a dict when first stepped from, kept for the environment's
    lifetime (cheap at a million points: only the points that paths visit)."""

    def __init__(self, env: Environment) -> None:
        self._indptr, self._nbr, self._eid = env.adjacency
        self._rows: dict[int, dict[int, int]] = {}

    def valid_steps(self, nodes: list[int]) -> list[int]:
        """The edge ids of the steps of ``nodes`` between neighbours, in path order."""
        rows, out = self._rows, []
        for u, v in zip(nodes, nodes[1:]):
            row = rows.get(u)
            if row is None:
                row = self._row(u)
            e = row.get(v, -1)
            if e >= 0:
                out.append(e)
        return out

    def _row(self, u: int) -> dict[int, int]:
        lo, hi = int(self._indptr[u]), int(self._indptr[u + 1])
        row: dict[int, int] = {}
        for w, e in zip(self._nbr[lo:hi].tolist(), self._eid[lo:hi].tolist()):
            row.setdefault(w, e)
        self._rows[u] = row
        return row


#: The one per environment, kept while it lives.
_step_edges = per_environment(_StepEdges)


def _terminal_index(
    criteria: Sequence[Criterion], env: Environment, goal_point: np.ndarray
) -> list[int]:
    """The criteria that have a terminal cost: those that say so
    (``terminal_is_goal_distance``), else those whose cost at one point is not None."""
    probe = np.zeros(1, dtype=np.int64)
    return [k for k, c in enumerate(criteria)
            if getattr(c, "terminal_is_goal_distance", False)
            or c.terminal_costs(env, goal_point, probe) is not None]


def _goal_point(value: np.ndarray) -> np.ndarray:
    point = np.asarray(value, dtype=float)
    if point.shape != (3,):
        raise ParameterError(f"goal point {value!r}: expected x, y, z")
    return point


def auto_reference(env: Environment, wear: SectionWear | None = None) -> dict[str, float]:
    """Reference values for normalisation: each paper criterion's mean cost of one edge
    (accuracy: the mean edge length), so that equal weights mean equal per-move worth."""
    wear = wear or SectionWear.none(env)
    crit = paper_criteria()
    lengths = env.edge_lengths()
    out = {}
    for c in crit:
        costs = c.edge_costs(env, wear)
        out[c.name] = float(np.mean(costs)) if costs is not None else float(np.mean(lengths))
    return out
