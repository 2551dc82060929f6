"""The genetic operators that crplan's GAs share (SPEC §7): selection, crossover, mutation.

In pymoo's manner a GA is put together from small operator objects: each holds only its
configuration and is called with the plan's one ``numpy.random.Generator``. A chromosome
is a tuple of point indices.

A GA's result for a seed is fixed by the draws it takes from its generator, so every
operator's docstring lists its draws in order; an operator must keep them, or every
recorded result changes.

Examples
--------
>>> rng = np.random.default_rng(3)
>>> parents = [(0, 1, 2), (0, 4, 5), (0, 7)]
>>> picks = RouletteSelection()(np.array([1.0, 2.0, 4.0]), rng)
>>> children = mate([parents[i] for i in picks], SinglePointCrossover(), rng)
>>> len(children)
3
>>> OneGeneMutation(1.0, fixed=1)((0, 1, 2), RandomPoint(10), rng)[0]
0
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from crplan.errors import ParameterError
from crplan.planners.base import require_probability

Chromosome = tuple[int, ...]

#: F below this counts as this in roulette selection (1/F must stay finite)
FITNESS_FLOOR = 1e-12

#: Relative difference below which two chromosomes' F count as equal when a GA picks its
#: best (the first of equals in population order wins): the compiled and the plain GA add
#: a path's costs in different orders, so exact ties may differ in their last bits
TIE_TOLERANCE = 1e-9


class GeneSampler(Protocol):
    """A mutated gene's new value, given its old one."""

    def __call__(self, gene: int, rng: np.random.Generator, /) -> int: ...


class Crossover(Protocol):
    """Two children from two parents."""

    def __call__(self, a: Chromosome, b: Chromosome, rng: np.random.Generator, /
                 ) -> tuple[Chromosome, Chromosome]: ...


@dataclass(frozen=True)
class RouletteSelection:
    """Roulette-wheel selection for minimisation: chromosome i with probability
    proportional to 1/F_i.

    F is floored at :data:`FITNESS_FLOOR`, so F = 0 cannot divide by zero; a chromosome
    with a non-finite F (one that could not be evaluated) is never picked, and if no F is
    finite every chromosome is equally likely.

    Draws: one ``rng.choice`` of ``len(fitness)`` indices, with replacement.

    Examples
    --------
    >>> RouletteSelection().probabilities(np.array([1.0, 3.0, np.inf])).tolist()
    [0.75, 0.25, 0.0]
    """

    def probabilities(self, fitness: np.ndarray) -> np.ndarray:
        """Each chromosome's chance to be picked in one draw."""
        fitness = np.asarray(fitness, dtype=float)
        inverse = np.where(np.isfinite(fitness),
                           1.0 / np.maximum(fitness, FITNESS_FLOOR), 0.0)
        if inverse.sum() == 0:
            inverse = np.ones_like(inverse)
        return inverse / inverse.sum()

    def __call__(self, fitness: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        """Indices of ``len(fitness)`` parents."""
        return rng.choice(len(fitness), size=len(fitness), p=self.probabilities(fitness))


@dataclass(frozen=True)
class SinglePointCrossover:
    """With probability ``rate``, cut both parents after the same gene, within the shorter
    one, and swap the tails (the paper's crossover).

    The cut falls after gene 1 .. ``shorter - 1``, so the first genes (the start, in the
    paper's chromosomes) stay where they are and each child keeps a head and a tail.
    Parents with fewer than two genes are returned as they are.

    Draws: none if the shorter parent has fewer than two genes; else one ``rng.random()``
    (against ``rate``), then, if crossed, one ``rng.integers(1, shorter)`` (the cut).

    Examples
    --------
    >>> SinglePointCrossover()((0, 1, 2, 3), (0, 5, 6), np.random.default_rng(0))
    ((0, 1, 6), (0, 5, 2, 3))
    """

    rate: float = 1.0

    def __post_init__(self) -> None:
        require_probability("crossover rate", self.rate)

    def __call__(self, a: Chromosome, b: Chromosome, rng: np.random.Generator
                 ) -> tuple[Chromosome, Chromosome]:
        shorter = min(len(a), len(b))
        if shorter < 2 or rng.random() >= self.rate:
            return a, b
        cut = int(rng.integers(1, shorter))
        return a[:cut] + b[cut:], b[:cut] + a[cut:]


@dataclass(frozen=True)
class CutAndSpliceCrossover:
    """Cut each parent at its own random place (0 .. its length) and swap the tails; the
    children are cut to ``max_genes``.

    For chromosomes of varying length whose every gene may move (the waypoint GA's via
    points): a child may be shorter or longer than both parents, or empty.

    Draws: one ``rng.integers(len(a) + 1)``, then one ``rng.integers(len(b) + 1)``.

    Examples
    --------
    >>> CutAndSpliceCrossover(max_genes=3)((1, 2), (7, 8, 9), np.random.default_rng(0))
    ((1, 2, 9), (7, 8))
    """

    max_genes: int | None = None

    def __call__(self, a: Chromosome, b: Chromosome, rng: np.random.Generator
                 ) -> tuple[Chromosome, Chromosome]:
        cut_a, cut_b = int(rng.integers(len(a) + 1)), int(rng.integers(len(b) + 1))
        return ((a[:cut_a] + b[cut_b:])[: self.max_genes],
                (b[:cut_b] + a[cut_a:])[: self.max_genes])


@dataclass(frozen=True)
class OneGeneMutation:
    """With probability ``rate``, replace one gene, chosen uniformly after the first
    ``fixed`` genes, by ``new_gene(old gene, rng)``.

    ``fixed = 1`` keeps a path's start (the paper's GA); ``fixed = 0`` lets every gene move.
    A chromosome with no gene after the first ``fixed`` is returned as it is.

    Draws: none if there is no gene to change; else one ``rng.random()`` (against
    ``rate``), then, if mutated, one ``rng.integers(fixed, len(chromosome))`` (the
    position) and whatever ``new_gene`` draws.

    Examples
    --------
    >>> OneGeneMutation(1.0, fixed=1)((4, 5, 6), lambda gene, rng: gene + 10,
    ...                               np.random.default_rng(0))
    (4, 5, 16)
    """

    rate: float
    fixed: int = 0

    def __post_init__(self) -> None:
        require_probability("mutation rate", self.rate)
        if self.fixed < 0:
            raise ParameterError(f"fixed genes {self.fixed!r}: expected a whole number >= 0")

    def __call__(self, chromosome: Chromosome, new_gene: GeneSampler,
                 rng: np.random.Generator) -> Chromosome:
        if len(chromosome) <= self.fixed or rng.random() >= self.rate:
            return chromosome
        pos = int(rng.integers(self.fixed, len(chromosome)))
        gene = new_gene(chromosome[pos], rng)
        return chromosome[:pos] + (gene,) + chromosome[pos + 1 :]


@dataclass(frozen=True)
class RandomPoint:
    """A :class:`GeneSampler`: any of ``n_points`` indices, uniformly (the paper's random
    mutation; the old gene plays no part). Draws: one ``rng.integers(n_points)``."""

    n_points: int

    def __call__(self, gene: int, rng: np.random.Generator) -> int:
        return int(rng.integers(self.n_points))


def mate(parents: Sequence[Chromosome], crossover: Crossover, rng: np.random.Generator
         ) -> list[Chromosome]:
    """Children of parents 0 and 1, 2 and 3, ...; an odd parent out passes unchanged.

    Draws: the crossover's, pair by pair.

    Examples
    --------
    >>> mate([(0, 1), (0, 2), (0, 3)], SinglePointCrossover(rate=0.0),
    ...      np.random.default_rng(0))
    [(0, 1), (0, 2), (0, 3)]
    """
    children: list[Chromosome] = []
    for k in range(0, len(parents) - 1, 2):
        children.extend(crossover(parents[k], parents[k + 1], rng))
    if len(parents) % 2:
        children.append(parents[-1])
    return children
