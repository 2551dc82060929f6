"""The compiled twin of the paper's GA (numba): :class:`~crplan.planners.ga.GeneticPlanner`
with ``compiled=True``.

One call plans one section: the random walks, the cache of unique chromosomes, roulette
selection with probability proportional to 1/F, single-point crossover, one-gene
mutation and the best valid chromosome, all in compiled code. It takes the very draws of
the plain GA from the same ``numpy.random.Generator`` (numba runs NumPy's own
algorithms for ``random`` and ``integers`` on the generator's state, and the roulette is
NumPy's ``choice``: the same pairwise sum, cumulative sum and ``searchsorted``), so a
seed gives the plain GA's result unless two chromosomes' F differ by a rounding: F is
summed here from the objective's :attr:`~crplan.decision.objective.MultiFitness.edge_weight`
and :meth:`~crplan.decision.objective.MultiFitness.terminal_all` (as the searches sum it;
with the paper's criteria the same terminal values computed here at the chromosomes'
ends, see :class:`Costs`), where ``evaluate_batch`` weights each criterion's sum
(docs/decisions.md, "The GA compiled").

A chromosome is a row of a fixed ``(rows, max_genes)`` array and its length; crossover
and mutation keep lengths, so no chromosome outgrows its row.
"""

from __future__ import annotations

import ctypes
from typing import NamedTuple

import numpy as np
from llvmlite import ir
from numba import njit, types
from numba.core import cgutils
from numba.extending import intrinsic, overload

from crplan.planners.operators import FITNESS_FLOOR, TIE_TOLERANCE

#: NumPy's pairwise summation block (``PW_BLOCKSIZE`` in its ``loops_utils``).
_PAIRWISE_BLOCK = 128
_EMPTY = -1


class Graph(NamedTuple):
    """A workspace's CSR adjacency: ``indptr`` (int64), neighbours ``nbr`` (int32, sorted
    per row), the edge id ``eid`` of each neighbour slot (int64), ``branching[n]``
    (whether ``n`` has more than one neighbour), the largest number of neighbours and
    the points (N, 3, float64)."""

    indptr: np.ndarray
    nbr: np.ndarray
    eid: np.ndarray
    branching: np.ndarray
    max_degree: int
    points: np.ndarray


class Costs(NamedTuple):
    """What F is made of: the weighted cost of each edge; the weighted terminal cost of
    each point (``terminal``), or, where that is ``terminal_scale`` times the point's
    distance to ``target`` (the paper's criteria:
    :meth:`~crplan.decision.objective.MultiFitness.terminal_distance_scale`), an empty
    ``terminal``, the kernel computing it at the chromosomes' last points as the
    criterion does (x, y, z summed in this order, the square root: the same value); and
    the penalty per step between non-neighbours."""

    edge_weight: np.ndarray
    terminal: np.ndarray
    invalid_step_penalty: float
    terminal_scale: float = 0.0
    target: tuple[float, float, float] = (0.0, 0.0, 0.0)


class Settings(NamedTuple):
    """The GA's parameters (see :class:`~crplan.planners.ga.GeneticPlanner`)."""

    population: int
    generations: int
    max_genes: int
    mutation_rate: float
    crossover_rate: float


class _Store(NamedTuple):
    """The unique chromosomes in the order first seen, each with its F and its number of
    invalid steps, and an open-addressing hash table of their rows (``-1``: free)."""

    genes: np.ndarray
    length: np.ndarray
    fitness: np.ndarray
    invalid: np.ndarray
    table: np.ndarray
    stored: np.ndarray  # one element: how many are stored


# ------------------------------------------------------------------ the generator
# Passing a ``numpy.random.Generator`` into numba costs about 20 us a call (numba reads its
# bit generator's ``ctypes`` interface in Python). The kernel takes instead the address
# of the bit generator's C struct (NumPy's public ``bitgen_t``: state, next_uint64,
# next_uint32, next_double, next_raw), from its capsule, and rebuilds numba's own
# Generator from it: the same state, functions and methods, so the very same draws
# (1.9 us a call). The layout is checked once per bit generator type against the ctypes
# interface; a type that does not match is passed as a Generator.
_GENERATOR = types.NumPyRandomGeneratorType("NumPyRandomGeneratorType")
_BIT_GENERATOR = types.NumPyRandomBitGeneratorType("bit_generator")
_capsule_pointer = ctypes.pythonapi.PyCapsule_GetPointer
_capsule_pointer.restype = ctypes.c_void_p
_capsule_pointer.argtypes = [ctypes.py_object, ctypes.c_char_p]
_CHECKED: dict[type, bool] = {}


def generator_handle(rng: np.random.Generator) -> int | np.random.Generator:
    """What :func:`plan_section` takes for ``rng``: the address of its ``bitgen_t``, or
    ``rng`` itself if its layout is not the one expected. ``rng`` must stay alive (and
    unused elsewhere) while the kernel runs."""
    bit = rng.bit_generator
    try:
        address = _capsule_pointer(bit.capsule, b"BitGenerator")
    except (AttributeError, ValueError):
        return rng
    if type(bit) not in _CHECKED:
        view = bit.ctypes
        expected = [view.state_address] + [
            ctypes.cast(getattr(view, name), ctypes.c_void_p).value
            for name in ("next_uint64", "next_uint32", "next_double")]
        _CHECKED[type(bit)] = list((ctypes.c_void_p * 4).from_address(address)) == expected
    return address if _CHECKED[type(bit)] else rng


@intrinsic
def _generator_at(typingctx, address):  # type: ignore[no-untyped-def]
    """numba's Generator on the ``bitgen_t`` at ``address``."""
    sig = _GENERATOR(types.uintp)

    def codegen(context, builder, signature, args):  # type: ignore[no-untyped-def]
        word = context.get_value_type(types.uintp)
        base = builder.inttoptr(args[0], word.as_pointer())

        def field(k: int) -> ir.Value:
            return builder.load(builder.gep(base, [ir.Constant(ir.IntType(32), k)]))

        bit = cgutils.create_struct_proxy(_BIT_GENERATOR)(context, builder)  # zeroed
        bit.state_address = bit.state = field(0)
        bit.fnptr_next_uint64 = field(1)
        bit.fnptr_next_uint32 = field(2)
        bit.fnptr_next_double = field(3)
        bit.bit_generator = args[0]
        generator = cgutils.create_struct_proxy(signature.return_type)(context, builder)
        generator.bit_generator = bit._getvalue()  # no parent object, no meminfo
        return generator._getvalue()

    return sig, codegen


def _as_generator(rng):  # type: ignore[no-untyped-def]
    """A Generator from what :func:`generator_handle` gave (compiled code only)."""


@overload(_as_generator)
def _as_generator_impl(rng):  # type: ignore[no-untyped-def]
    if isinstance(rng, types.Integer):
        return lambda rng: _generator_at(types.uintp(rng))
    if isinstance(rng, types.NumPyRandomGeneratorType):
        return lambda rng: rng
    return None


# ------------------------------------------------------------------ random walks
@njit(cache=True, inline="always")
def _random_walk(indptr: np.ndarray, nbr: np.ndarray, branching: np.ndarray, start: int,
                 goal: int, draws: np.ndarray, out: np.ndarray, good: np.ndarray) -> int:
    """The plain GA's ``_random_walk`` into ``out``; returns its length. ``good`` is
    scratch of at least the largest degree. (The hot helpers take arrays, not the named
    tuples: passing a named tuple counts a reference to each of its arrays, which costs
    more than a lookup in the cache.) ``visited`` has bit ``p % 64`` set for each point
    ``p`` of the walk: a neighbour whose bit is clear is not in it, and only the others
    are looked for among the genes (the same walks, fewer scans of them)."""
    out[0] = start
    here, prev, n = start, -1, 1
    visited = np.uint64(1) << np.uint64(start & 63)
    while here != goal and n < out.size:
        lo, hi = indptr[here], indptr[here + 1]
        k = 0
        for j in range(lo, hi):
            o = nbr[j]
            if o == prev or not (o == goal or branching[o]):
                continue
            seen = False
            if visited & (np.uint64(1) << np.uint64(o & 63)):
                for i in range(n):
                    if out[i] == o:
                        seen = True
                        break
            if not seen:
                good[k] = o
                k += 1
        if k == 0:
            for j in range(lo, hi):
                if nbr[j] != prev:
                    good[k] = nbr[j]
                    k += 1
        if k == 0:
            for j in range(lo, hi):
                good[k] = nbr[j]
                k += 1
        if k == 0:  # an isolated point: no walk leaves it
            break
        nxt = good[int(draws[n] * k)]
        out[n] = nxt
        visited |= np.uint64(1) << np.uint64(nxt & 63)
        prev, here, n = here, nxt, n + 1
    return n


# ------------------------------------------------------------------ F and the cache
@njit(cache=True, inline="always")
def _hash(genes: np.ndarray, length: int) -> np.int64:
    """FNV-1a over the genes, then mixed so that the low bits (the table's slot) depend
    on every bit; in int64, whose products wrap around, as they may."""
    h = np.int64(-3750763034362895579) ^ np.int64(length)
    for i in range(length):
        h = (h ^ np.int64(genes[i])) * np.int64(1099511628211)
    h ^= h >> 29
    h *= np.int64(-4658895280553007687)
    return h ^ (h >> 32)


@njit(cache=True, inline="always")
def _slot(table: np.ndarray, stored_genes: np.ndarray, stored_length: np.ndarray,
          genes: np.ndarray, length: int) -> np.int64:
    """The table slot holding this chromosome's row, or the free slot where it goes."""
    mask = table.size - 1
    slot = _hash(genes, length) & mask
    while True:
        row = table[slot]
        if row == _EMPTY:
            return slot
        if stored_length[row] == length:
            same = True
            for i in range(length):
                if stored_genes[row, i] != genes[i]:
                    same = False
                    break
            if same:
                return slot
        slot = (slot + 1) & mask


@njit(cache=True, inline="always")
def _terminal(costs: Costs, points: np.ndarray, last: int) -> float:
    """The weighted terminal cost of ending at ``last`` (see :class:`Costs`)."""
    if costs.terminal.size:
        return costs.terminal[last]
    dx = points[last, 0] - costs.target[0]
    dy = points[last, 1] - costs.target[1]
    dz = points[last, 2] - costs.target[2]
    return costs.terminal_scale * np.sqrt(dx * dx + dy * dy + dz * dz)


@njit(cache=True)
def _evaluate(store: _Store, graph: Graph, costs: Costs, pop: np.ndarray,
              length: np.ndarray, rows: np.ndarray) -> None:
    """``rows[i]``: the stored row of chromosome ``i``, evaluated and stored first if it
    is new, in population order (the plain GA's cache). F: the chromosome's edge weights
    in step order, its last point's terminal cost, the penalty per step between
    non-neighbours."""
    table, stored_genes, stored_length = store.table, store.genes, store.length
    indptr, nbr, eid, weight = graph.indptr, graph.nbr, graph.eid, costs.edge_weight
    for k in range(pop.shape[0]):
        genes, n = pop[k], length[k]
        slot = _slot(table, stored_genes, stored_length, genes, n)
        row = table[slot]
        if row == _EMPTY:
            row = table[slot] = store.stored[0]
            store.stored[0] = row + 1
            stored_genes[row, :n] = genes[:n]
            stored_length[row] = n
            total, invalid = 0.0, 0
            for i in range(1, n):
                u, v = genes[i - 1], genes[i]
                edge = -1
                for j in range(indptr[u], indptr[u + 1]):
                    if nbr[j] == v:
                        edge = eid[j]
                        break
                if edge >= 0:
                    total += weight[edge]
                else:
                    invalid += 1
            store.fitness[row] = (total + _terminal(costs, graph.points, genes[n - 1])
                                  + costs.invalid_step_penalty * invalid)
            store.invalid[row] = invalid
        rows[k] = row


@njit(cache=True)
def _new_store(rows: int, max_genes: int) -> _Store:
    table = 1
    while table < 2 * rows:
        table *= 2
    return _Store(np.zeros((rows, max_genes), dtype=np.int64), np.zeros(rows, dtype=np.int64),
                  np.zeros(rows), np.zeros(rows, dtype=np.int64),
                  np.full(table, _EMPTY, dtype=np.int64), np.zeros(1, dtype=np.int64))


@njit(cache=True)
def _room_for(store: _Store, more: int) -> _Store:
    """``store``, or a copy twice as large (rows and table) if ``more`` new rows would
    not fit: a long run holds the unique chromosomes it has made, not room for as many
    as it could make."""
    stored = store.stored[0]
    if stored + more <= store.length.size:
        return store
    grown = _new_store(2 * (stored + more), store.genes.shape[1])
    grown.genes[:stored] = store.genes[:stored]
    grown.length[:stored] = store.length[:stored]
    grown.fitness[:stored] = store.fitness[:stored]
    grown.invalid[:stored] = store.invalid[:stored]
    grown.stored[0] = stored
    mask = grown.table.size - 1
    for row in range(stored):
        slot = _hash(grown.genes[row], grown.length[row]) & mask
        while grown.table[slot] != _EMPTY:
            slot = (slot + 1) & mask
        grown.table[slot] = row
    return grown


# ------------------------------------------------------------------ selection
@njit(cache=True, inline="always")
def _block_sum(a: np.ndarray, lo: int, n: int) -> float:
    """NumPy's pairwise summation of at most one block (``n <= 128``)."""
    if n < 8:
        res = 0.0
        for i in range(lo, lo + n):
            res += a[i]
        return res
    r = a[lo : lo + 8].copy()
    i = 8
    while i < n - (n % 8):
        for j in range(8):
            r[j] += a[lo + i + j]
        i += 8
    res = ((r[0] + r[1]) + (r[2] + r[3])) + ((r[4] + r[5]) + (r[6] + r[7]))
    while i < n:
        res += a[lo + i]
        i += 1
    return res


@njit(cache=True)
def _pairwise_sum(a: np.ndarray) -> float:
    """NumPy's ``a.sum()`` to the last bit: blocks of at most 128 summed as
    :func:`_block_sum`, halves (cut at a multiple of 8) added pairwise. NumPy recurses;
    this walks the same tree with a stack, since numba cannot cache a recursive
    function (a cached one crashes when loaded)."""
    todo = np.empty((128, 3), dtype=np.int64)  # (first, count, 1: add the last two sums)
    sums = np.empty(128)
    todo[0, 0], todo[0, 1], todo[0, 2] = 0, a.size, 0
    tasks, done = 1, 0
    while tasks:
        tasks -= 1
        lo, n, combine = todo[tasks, 0], todo[tasks, 1], todo[tasks, 2]
        if combine:
            done -= 1
            sums[done - 1] += sums[done]
        elif n <= _PAIRWISE_BLOCK:
            sums[done] = _block_sum(a, lo, n)
            done += 1
        else:
            half = n // 2
            half -= half % 8
            todo[tasks, 0], todo[tasks, 1], todo[tasks, 2] = 0, 0, 1
            todo[tasks + 1, 0], todo[tasks + 1, 1], todo[tasks + 1, 2] = lo + half, n - half, 0
            todo[tasks + 2, 0], todo[tasks + 2, 1], todo[tasks + 2, 2] = lo, half, 0
            tasks += 3
    return sums[0]


@njit(cache=True)
def _roulette(fitness: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """``RouletteSelection()(fitness, rng)``: the same probabilities and NumPy's
    ``rng.choice(n, size=n, p=p)`` (cumulative sum, one ``random`` per pick,
    ``searchsorted(side="right")``)."""
    n = fitness.size
    inverse = np.zeros(n)
    for i in range(n):
        if np.isfinite(fitness[i]):
            inverse[i] = 1.0 / max(fitness[i], FITNESS_FLOOR)
    total = _pairwise_sum(inverse)
    if total == 0:
        inverse[:] = 1.0
        total = _pairwise_sum(inverse)
    cdf = np.cumsum(inverse / total)
    cdf /= cdf[-1]
    picks = np.empty(n, dtype=np.int64)
    for i in range(n):
        u = rng.random()
        lo, hi = 0, n  # searchsorted(side="right"): the first cdf > u
        while lo < hi:
            mid = (lo + hi) // 2
            if cdf[mid] <= u:
                lo = mid + 1
            else:
                hi = mid
        picks[i] = lo
    return picks


# ------------------------------------------------------------------ one generation
@njit(cache=True, inline="always")
def _copy_genes(to: np.ndarray, source: np.ndarray, first: int, end: int) -> None:
    for i in range(first, end):
        to[i] = source[i]


@njit(cache=True)
def _offspring(pop: np.ndarray, length: np.ndarray, picks: np.ndarray, settings: Settings,
               n_points: int, rng: np.random.Generator, child: np.ndarray,
               child_length: np.ndarray) -> None:
    """``mate`` with single-point crossover, then one-gene mutation of each child (never
    the start), into ``child``, taking the operators' draws in their order."""
    n = picks.size
    for k in range(0, n - 1, 2):
        a, b = picks[k], picks[k + 1]
        la, lb = length[a], length[b]
        shorter = min(la, lb)
        if shorter >= 2 and rng.random() < settings.crossover_rate:
            cut = rng.integers(1, shorter)
            _copy_genes(child[k], pop[a], 0, cut)  # a[:cut] + b[cut:]
            _copy_genes(child[k], pop[b], cut, lb)
            _copy_genes(child[k + 1], pop[b], 0, cut)  # b[:cut] + a[cut:]
            _copy_genes(child[k + 1], pop[a], cut, la)
            child_length[k], child_length[k + 1] = lb, la
        else:
            _copy_genes(child[k], pop[a], 0, la)
            _copy_genes(child[k + 1], pop[b], 0, lb)
            child_length[k], child_length[k + 1] = la, lb
    if n % 2:
        last = picks[n - 1]
        _copy_genes(child[n - 1], pop[last], 0, length[last])
        child_length[n - 1] = length[last]
    for k in range(n):
        if child_length[k] <= 1 or rng.random() >= settings.mutation_rate:
            continue
        pos = rng.integers(1, child_length[k])
        child[k, pos] = rng.integers(0, n_points)


@njit(cache=True)
def plan_section(graph: Graph, costs: Costs, settings: Settings, start: int, goal: int,
                 generator: int | np.random.Generator) -> tuple[np.ndarray, int]:
    """The GA on one section: ``(best valid chromosome, unique chromosomes evaluated)``;
    an empty chromosome if none is valid (the plain GA's ``assert``). ``generator``: what
    :func:`generator_handle` gives for the plan's generator. ``graph``, ``costs`` and
    ``settings`` may also be plain tuples of their fields, as the planner passes them:
    numba finds the type of a plain tuple in C, of a named one in Python, a cost paid
    on every section of every plan."""
    graph, costs, settings = Graph(*graph), Costs(*costs), Settings(*settings)
    rng = _as_generator(generator)
    p, g = settings.population, settings.max_genes
    draws = rng.random((p, g))
    good = np.empty(max(graph.max_degree, 1), dtype=np.int64)
    pop = np.zeros((p, g), dtype=np.int64)
    length = np.empty(p, dtype=np.int64)
    for i in range(p):
        length[i] = _random_walk(graph.indptr, graph.nbr, graph.branching, start, goal,
                                 draws[i], pop[i], good)
    store = _new_store(p * min(settings.generations + 1, 4), g)
    rows = np.empty(p, dtype=np.int64)
    child, child_length = np.zeros_like(pop), np.empty_like(length)
    for generation in range(settings.generations + 1):
        if generation > 0:
            _offspring(pop, length, _roulette(store.fitness[rows], rng), settings,
                       graph.indptr.size - 1, rng, child, child_length)
            pop, child, length, child_length = child, pop, child_length, length
        store = _room_for(store, p)
        _evaluate(store, graph, costs, pop, length, rows)
    best = _best_valid(store, rows)
    if best < 0:
        best = _best_valid(store, np.arange(store.stored[0]))
    if best < 0:
        return np.zeros(0, dtype=np.int64), store.stored[0]
    return store.genes[best, : store.length[best]].copy(), store.stored[0]


@njit(cache=True, inline="always")
def _best_valid(store: _Store, rows: np.ndarray) -> int:
    """The row of least F among ``rows`` with no invalid step, the first of those equal
    to it up to ``TIE_TOLERANCE`` (as the plain engine's); ``-1`` if none."""
    least = np.inf
    for row in rows:
        if store.invalid[row] == 0 and store.fitness[row] < least:
            least = store.fitness[row]
    if least == np.inf:
        return -1
    for row in rows:
        if store.invalid[row] == 0 and store.fitness[row] <= least + TIE_TOLERANCE * abs(least):
            return row
    return -1
