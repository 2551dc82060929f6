"""Where a local cluster's worker runs its cells: in a child process of its own.

A Dask worker runs tasks in a thread beside its event loop's, and the two share the
GIL: a cell ran slower in that thread than in a plain loop, with or without a nanny and
whatever the worker's periodic work (measured: docs/decisions.md, "Studies on Dask"). In
a child process the cell has its interpreter to itself: :class:`ChildProcessCells`, a
worker plugin, swaps the worker's default executor for a
:class:`~concurrent.futures.ProcessPoolExecutor` of one process per worker thread
(spawned, so no lock or numba state is inherited half-way). Cells and their results are
small (parameters in, one row out) and cross the process boundary pickled. The child must
be allowed: the workers are started non-daemonic (:data:`WORKER_CONFIG`), which a worker
process needs in order to have children.
"""

from __future__ import annotations

import multiprocessing
from concurrent.futures import ProcessPoolExecutor
from typing import Any

from distributed import WorkerPlugin

#: Dask configuration of the local cluster's workers that the plugin needs.
WORKER_CONFIG = {"distributed.worker.daemon": False}


class ChildProcessCells(WorkerPlugin):
    """Run every task of the worker in a child process (one per worker thread)."""

    name = "crplan-child-process-cells"

    def setup(self, worker: Any) -> None:
        worker.executors["default"] = ProcessPoolExecutor(
            max_workers=worker.state.nthreads, mp_context=multiprocessing.get_context("spawn"))

    def teardown(self, worker: Any) -> None:
        executor = worker.executors.get("default")
        if isinstance(executor, ProcessPoolExecutor):
            executor.shutdown(wait=False, cancel_futures=True)


__all__ = ["WORKER_CONFIG", "ChildProcessCells"]
