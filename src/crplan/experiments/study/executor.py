"""Where a local cluster's worker runs its cells: in a child process of its own.

A Dask worker runs tasks in a thread beside its event loop's, and the two share the
GIL: a cell ran slower in that thread than in a plain loop, with or without a nanny and
whatever the worker's periodic work (measured: docs/decisions.md, "Studies on Dask"). In
a child process the cell has its interpreter to itself: :class:`ChildProcessCells`, a
worker plugin, swaps the worker's default executor for a
:class:`~concurrent.futures.ProcessPoolExecutor` of one process per worker thread
(spawned, so no lock or numba state is inherited half-way). Cells and their results are
small (parameters in, one row out) and cross the process boundary pickled. The local
cluster's workers run in the client's process (``runner.dask_client``), which may have
children; a worker started by ``dask worker`` is a daemonic process, which may not, unless
started with ``DASK_DISTRIBUTED__WORKER__DAEMON=False`` (README).
"""

from __future__ import annotations

import multiprocessing
import multiprocessing.connection
import os
import threading
from concurrent.futures import ProcessPoolExecutor
from typing import Any

from distributed import WorkerPlugin


def exit_with_parent() -> None:
    """In a child process: end it when its parent ends, even by SIGKILL (a killed client
    would otherwise leave its cells' processes behind, idle, for good). A daemon thread
    waits on the parent's sentinel, which becomes ready when the parent dies."""
    parent = multiprocessing.parent_process()
    if parent is None:
        return

    def wait_then_exit() -> None:
        multiprocessing.connection.wait([parent.sentinel])
        os._exit(1)

    threading.Thread(target=wait_then_exit, name="crplan-exit-with-parent", daemon=True).start()


#: How long a terminated cell's process has to end before it is killed.
TERMINATE_SECONDS = 5.0


class ChildProcessCells(WorkerPlugin):
    """Run every task of the worker in a child process (one per worker thread)."""

    name = "crplan-child-process-cells"

    def setup(self, worker: Any) -> None:
        worker.executors["default"] = ProcessPoolExecutor(
            max_workers=worker.state.nthreads, mp_context=multiprocessing.get_context("spawn"),
            initializer=exit_with_parent)

    def teardown(self, worker: Any) -> None:
        executor = worker.executors.get("default")
        if not isinstance(executor, ProcessPoolExecutor):
            return
        if worker.state.executing_count:
            # a cell in flight: end it, its result has nowhere to go now and the
            # interpreter's exit would wait for it (Python >= 3.14 has a method for this;
            # before, the pool's processes are its private ``_processes``)
            terminate = getattr(executor, "terminate_workers", None)
            if terminate is not None:
                terminate()
                return
            for process in list((getattr(executor, "_processes", None) or {}).values()):
                process.terminate()
                process.join(TERMINATE_SECONDS)
                if process.is_alive():
                    process.kill()
        executor.shutdown(wait=True, cancel_futures=True)


__all__ = ["ChildProcessCells"]
