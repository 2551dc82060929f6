"""Running a study's cells on ``dask.distributed``: a local cluster by default, any
scheduler when given its address.

The client submits the cells not yet done, and writes each result as it arrives
(:class:`~crplan.experiments.study.store.StudyFolder`); the workers only compute, so a
cluster of other machines needs no shared disk: results come back over Dask's
connection. A killed client loses only the cells in flight.
"""

from __future__ import annotations

import json
import logging
import os
import time
from collections.abc import Iterator
from contextlib import contextmanager
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from crplan.errors import ParameterError
from crplan.experiments.study.spec import StudySpec
from crplan.experiments.study.store import StudyFolder


def run_cell(cell_id: str, params: dict[str, Any], study: str = "") -> dict[str, Any]:
    """Simulate one lifetime cell and return its row (parameters, version, metrics).

    Runs wherever Dask puts it; depends on ``params`` alone (the seed is one of them).
    """
    from crplan import __version__
    from crplan.experiments.lifetime import Setting, simulate

    t0 = time.perf_counter()
    setting = Setting(params["planner"], tuple(params["weights"]),
                      params=dict(params["planner_params"]))
    result = simulate(params["env"], params["sections"], setting, params["tasks"],
                      seed=params["seed"], segment_limit=params["segment_limit"],
                      motor_limit=params["motor_limit"])
    row = {
        "cell_id": cell_id, "study": study, "kind": "lifetime", "env": str(params["env"]),
        **{k: params[k] for k in ("sections", "planner", "combination", "weights", "seed",
                                  "tasks", "segment_limit", "motor_limit")},
        "planner_params": json.dumps(params["planner_params"], sort_keys=True),
        "crplan_version": __version__,
        **{k: result[k] for k in ("tasks_to_maintenance", "max_segment_wear",
                                  "mean_segment_wear", "segment_wear_gini", "motor_balance",
                                  "distinct_path_ratio", "mean_extra_distance", "motor_steps",
                                  "traversals", "seconds_per_task")},
        "cell_seconds": time.perf_counter() - t0,
        "worker": _worker_name(),
        "finished_at": datetime.now(UTC).isoformat(timespec="seconds"),
    }
    return row


def _worker_name() -> str:
    try:
        from distributed import get_worker

        return str(get_worker().address)
    except (ImportError, ValueError):
        return f"pid {os.getpid()}"


@contextmanager
def dask_client(workers: int | None = None, scheduler: str | None = None
                ) -> Iterator[Any]:
    """A client of the scheduler at ``scheduler``, else of a new ``LocalCluster`` of
    ``workers`` single-threaded processes on loopback (default: the machine's cores)."""
    from distributed import Client, LocalCluster

    if scheduler is not None and workers is not None:
        raise ParameterError("--workers and --scheduler: give one (a cluster's workers are "
                             "started with 'dask worker')")
    if workers is not None and workers < 1:
        raise ParameterError(f"workers {workers}: expected a whole number >= 1")
    if scheduler is not None:
        try:
            client = Client(scheduler, timeout=30)
        except (OSError, TimeoutError) as exc:
            raise ParameterError(f"scheduler {scheduler!r}: cannot connect ({exc})") from None
        with client:
            yield client
        return
    n = workers or os.cpu_count() or 1
    with LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                      host="127.0.0.1", dashboard_address=":0",
                      silence_logs=logging.ERROR) as cluster, Client(cluster) as client:
        yield client


def run_study(spec: StudySpec, out: str | Path, workers: int | None = None,
              scheduler: str | None = None, progress: bool = True) -> dict[str, Any]:
    """Run the cells of ``spec`` not yet in ``out``; returns the folder's status with
    ``cells_run`` (this call's), ``cells_failed`` and ``failures`` (id: message).

    Examples
    --------
    ``run_study(load_spec("studies/ga_diversity.toml"), "out/ga", workers=2)``; kill it
    and call it again: the finished cells are kept, the others run.
    """
    from tqdm import tqdm

    folder = StudyFolder.create_or_resume(out, spec)
    done = folder.done_ids()
    todo = [c for c in folder.cells if c["cell_id"] not in done]
    failures: dict[str, str] = {}
    if todo:
        from distributed import as_completed

        with dask_client(workers, scheduler) as client:
            futures = [client.submit(run_cell, c["cell_id"], c["params"], spec.name,
                                     key=f"crplan-study-cell-{c['cell_id']}", pure=False)
                       for c in todo]
            bar = tqdm(total=len(folder.cells), initial=len(folder.cells) - len(todo),
                       desc=spec.name, unit="cell", disable=not progress)
            for future in as_completed(futures):
                if future.status == "error":
                    exc = future.exception()
                    failures[future.key.rsplit("-", 1)[-1]] = f"{type(exc).__name__}: {exc}"
                else:
                    folder.write(future.result())
                future.release()
                bar.update(1)
            bar.close()
    status = folder.status()
    return {**status, "cells_run": len(todo) - len(failures), "cells_failed": len(failures),
            "failures": failures, "out": str(folder.path)}
