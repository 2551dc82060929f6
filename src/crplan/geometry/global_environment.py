"""Global environments of multi-section robots (paper §3.3, SPEC §3).

A configuration is given by index coordinates ``(n_1, ..., n_S)``, one local index per
section. The ``N^S`` configurations are never enumerated for ``S > 2``: nearest
configurations to a spatial point use a meet-in-the-middle search over KD-trees.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from crplan import ties
from crplan.errors import ParameterError
from crplan.geometry.environments import Environment
from crplan.geometry.workspace import rotation_z_to  # noqa: F401 -- kept where it was

COMPOSITIONS = ("translate", "rotate")

#: Above this many configurations the rotating composition's exact nearest search,
#: which cannot be split, refuses instead of running for minutes.
ROTATE_BRUTE_FORCE_LIMIT = 30_000_000


@dataclass(frozen=True)
class GlobalEnvironment:
    """A robot's sections, each with its local environment, stacked base to tip.

    Examples
    --------
    >>> from crplan.geometry.environments import build_environment
    >>> g = GlobalEnvironment.uniform(build_environment(1), 2)
    >>> [round(float(v), 6) for v in g.tip([82, 82])]
    [0.0, 0.0, 280.0]
    """

    sections: tuple[Environment, ...]
    composition: str = "translate"

    def __post_init__(self) -> None:
        if len(self.sections) < 1:
            raise ParameterError("sections: expected at least one section")
        if self.composition not in COMPOSITIONS:
            raise ParameterError(
                f"composition {self.composition!r}: expected one of {', '.join(COMPOSITIONS)}"
            )

    @classmethod
    def uniform(
        cls, env: Environment, n_sections: int, composition: str | None = None
    ) -> GlobalEnvironment:
        """``n_sections`` sections of ``env``, composed as its model says
        (:attr:`Environment.composition`: the arc model by its tip frames), else as
        ``composition`` says (default translation, the paper's). A composition stored
        with a robot of a model that decides is read as the model's."""
        if not isinstance(n_sections, int) or n_sections < 1:
            raise ParameterError(f"sections {n_sections!r}: expected a whole number >= 1")
        return cls(tuple([env] * n_sections), env.composition or composition or "translate")

    @property
    def n_sections(self) -> int:
        return len(self.sections)

    def check_index_coordinates(self, index: Sequence[int]) -> tuple[int, ...]:
        if len(index) != self.n_sections:
            raise ParameterError(
                f"index coordinates {list(index)}: expected {self.n_sections} indices, "
                f"one per section"
            )
        return tuple(
            env.check_index(i, f"section {k + 1} index") for k, (env, i) in
            enumerate(zip(self.sections, index))
        )

    def section_points(self, index_coordinates: np.ndarray) -> np.ndarray:
        """Base and tip of every section in world coordinates, shape (..., S + 1, 3)."""
        idx = np.asarray(index_coordinates, dtype=np.int64)
        flat = idx.reshape(-1, self.n_sections)
        out = np.zeros((flat.shape[0], self.n_sections + 1, 3))
        frame = np.broadcast_to(np.eye(3), (flat.shape[0], 3, 3)).copy()
        for k, env in enumerate(self.sections):
            local = env.points[flat[:, k]]
            out[:, k + 1] = out[:, k] + np.einsum("nij,nj->ni", frame, local)
            if self.composition == "rotate" and k + 1 < self.n_sections:
                frame = frame @ env.tip_rotations(flat[:, k])
        return out.reshape(idx.shape[:-1] + (self.n_sections + 1, 3))

    def tip(self, index_coordinates: Sequence[int]) -> np.ndarray:
        """Spatial position (mm) of the robot's tip at ``index_coordinates``."""
        idx = self.check_index_coordinates(index_coordinates)
        return self.section_points(np.array(idx))[-1]

    def tips(self, index_coordinates: np.ndarray) -> np.ndarray:
        """Vectorised tip of many configurations, shape (n, S) -> (n, 3)."""
        return self.section_points(index_coordinates)[..., -1, :]

    # --------------------------------------------------------------- nearest
    def nearest(
        self, point: Sequence[float] | np.ndarray, k: int = 5
    ) -> list[tuple[tuple[int, ...], np.ndarray, float]]:
        """The ``k`` index coordinates whose tips lie nearest to ``point``, exactly.

        Returns a list of ``(index_coordinates, tip, error_mm)`` sorted by error (ties by
        index coordinates).
        """
        target = np.asarray(point, dtype=float)
        if target.shape != (3,) or not np.all(np.isfinite(target)):
            raise ParameterError(f"point {list(np.ravel(point))}: expected three finite "
                                 "numbers x,y,z")
        if not isinstance(k, int) or k < 1:
            raise ParameterError(f"k {k!r}: expected a whole number >= 1")
        if self.composition == "rotate" or self.n_sections == 1:
            idx = self._nearest_brute(target, k)
        else:
            idx = self._nearest_meet_in_middle(target, k)
        tips = self.tips(idx)
        err = np.linalg.norm(tips - target, axis=1)
        # errors equal to rounding are ties, broken by the index coordinates
        rank = np.empty(len(idx), dtype=np.int64)
        rank[np.lexsort(tuple(idx[:, c] for c in reversed(range(idx.shape[1]))))] = \
            np.arange(len(idx))
        order = ties.order(err, rank)
        return [
            (tuple(int(v) for v in idx[o]), tips[o], float(err[o])) for o in order[:k]
        ]

    def _nearest_brute(self, target: np.ndarray, k: int) -> np.ndarray:
        sizes = [env.n_points for env in self.sections]
        total = int(np.prod(sizes, dtype=object))
        if total > ROTATE_BRUTE_FORCE_LIMIT:
            raise ParameterError(
                f"{total} configurations: the exact nearest search for the rotating "
                f"composition enumerates them and accepts at most {ROTATE_BRUTE_FORCE_LIMIT}"
            )
        best_idx = np.empty((0, self.n_sections), dtype=np.int64)
        best_err = np.empty(0)
        chunk = 1_000_000
        for start in range(0, total, chunk):
            flat = np.arange(start, min(total, start + chunk))
            idx = np.stack(np.unravel_index(flat, sizes), axis=1)
            err = np.linalg.norm(self.tips(idx) - target, axis=1)
            best_idx = np.concatenate([best_idx, idx])
            best_err = np.concatenate([best_err, err])
            keep = np.argsort(best_err, kind="stable")[: k + 8]
            best_idx, best_err = best_idx[keep], best_err[keep]
        return best_idx

    def _nearest_meet_in_middle(self, target: np.ndarray, k: int) -> np.ndarray:
        """Translation: tip = sum of local points. Split sections in a lower half A and
        an upper half B; for every partial sum a of A, the k nearest sums of B to
        ``target - a`` hold the answer. ``k + slack`` candidates are kept so ties at the
        k-th error are resolved by index order."""
        from scipy.spatial import cKDTree  # only nearest() needs it: imported when used

        s = self.n_sections
        half = s // 2
        a_idx, a_sum = _enumerate_sums(self.sections[:half])
        b_idx, b_sum = _enumerate_sums(self.sections[half:])
        kk = min(k + 8, len(b_sum))
        # every local point lies on a sphere of radius R, so for single-section B the
        # error is at least | |target - a| - R |: prune the a's that cannot be in the top k.
        resid = target - a_sum
        if len(a_sum) > 4096 and half == s - 1:
            radius = self.sections[-1].section.radius
            lower = np.abs(np.linalg.norm(resid, axis=1) - radius)
            probe = np.argsort(lower)[: max(64, kk)]
            tree = cKDTree(b_sum)
            d_probe, _ = tree.query(resid[probe], k=kk)
            bound = np.sort(np.asarray(d_probe).ravel())[kk - 1] + 1e-9
            keep = np.flatnonzero(lower <= bound)
            a_idx, resid = a_idx[keep], resid[keep]
        else:
            tree = cKDTree(b_sum)
        d, j = tree.query(resid, k=kk, workers=-1)
        d = np.asarray(d).reshape(len(resid), kk)
        j = np.asarray(j).reshape(len(resid), kk)
        flat = np.argsort(d.ravel(), kind="stable")[: kk + 8]
        ai, bj = np.unravel_index(flat, d.shape)
        return np.concatenate([a_idx[ai], b_idx[j[ai, bj]]], axis=1)


def _enumerate_sums(sections: Sequence[Environment]) -> tuple[np.ndarray, np.ndarray]:
    """All index coordinates of a (small) stack of sections and their translated tips."""
    idx = np.zeros((1, 0), dtype=np.int64)
    sums = np.zeros((1, 3))
    for env in sections:
        n = env.n_points
        idx = np.concatenate(
            [np.repeat(idx, n, axis=0), np.tile(np.arange(n), len(idx))[:, None]], axis=1
        )
        sums = (sums[:, None, :] + env.points[None, :, :]).reshape(-1, 3)
    return idx, sums
