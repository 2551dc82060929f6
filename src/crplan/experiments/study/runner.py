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


def run_cell(kind: str, cell_id: str, params: dict[str, Any], study: str = ""
             ) -> dict[str, Any]:
    """Run one cell of a study of ``kind`` and return its row (parameters, the package
    version and what it ran with (:func:`crplan.provenance.provenance`, one column
    each: :data:`~crplan.experiments.study.store.PROVENANCE_COLUMNS`), metrics, and how
    it ran).

    Runs wherever Dask puts it; depends on ``params`` alone (the seed is one of them).
    """
    t0 = time.perf_counter()
    row = (run_lifetime_cell if kind == "lifetime" else run_plan_cell)(params)
    return {"cell_id": cell_id, "study": study, "kind": kind, "env": str(params["env"]),
            **{k: v for k, v in params.items() if k not in ("env", "planner_params")},
            "planner_params": json.dumps(params["planner_params"], sort_keys=True),
            "crplan_version": _version(), **_provenance_columns(), **row,
            "cell_seconds": time.perf_counter() - t0, "worker": _worker_name(),
            "finished_at": datetime.now(UTC).isoformat(timespec="seconds")}


def _version() -> str:
    from crplan import __version__

    return __version__


def _provenance_columns() -> dict[str, Any]:
    from crplan.experiments.study.store import PROVENANCE_COLUMNS
    from crplan.provenance import provenance

    return {column: provenance()[key] for column, key in PROVENANCE_COLUMNS.items()}


#: A lifetime row's metrics from ``lifetime.simulate``'s result, by name.
LIFETIME_METRICS = ("tasks_run", "tasks_to_maintenance", "max_segment_wear",
                    "mean_segment_wear", "segment_wear_gini", "motor_balance",
                    "distinct_path_ratio", "mean_extra_distance", "fitness_mean",
                    "motor_steps", "traversals", "seconds_per_task")


def run_lifetime_cell(params: dict[str, Any]) -> dict[str, Any]:
    """A lifetime simulation's metrics (``lifetime.simulate``), each criterion's mean
    per plan as ``<criterion>_mean``."""
    from crplan.experiments.lifetime import Setting, simulate

    setting = Setting(params["planner"], tuple(params["weights"]),
                      params=dict(params["planner_params"]))
    result = simulate(params["env"], params["sections"], setting, params["tasks"],
                      seed=params["seed"], segment_limit=params["segment_limit"],
                      motor_limit=params["motor_limit"],
                      stop_at_maintenance=params["stop_at_maintenance"],
                      profile=params["profile"], steps_per_move=params["steps_per_move"])
    return {**{k: result[k] for k in LIFETIME_METRICS},
            **{f"{k}_mean": v for k, v in result["criteria_means"].items()}}


def run_plan_cell(params: dict[str, Any]) -> dict[str, Any]:
    """Plan ``queries`` random start-goal pairs (index coordinates, drawn from
    ``[seed, 13]``) without wear on a robot of ``sections`` sections; the environment's
    size and share of multi-path points, and per plan: seconds (the first apart: it
    pays the one-off set-up), F, whether the goal was reached, evaluations (GA) and
    expansions (searches)."""
    import numpy as np

    from crplan.geometry.cache import load_environment
    from crplan.geometry.global_environment import GlobalEnvironment
    from crplan.geometry.section import SectionParameters
    from crplan.planners import make_planner
    from crplan.planners.robot_plan import plan_robot

    env = load_environment(params["env"],
                           SectionParameters(steps_per_move=params["steps_per_move"]))
    genv = GlobalEnvironment.uniform(env, params["sections"])
    planner = make_planner(params["planner"], **params["planner_params"])
    rng = np.random.default_rng([params["seed"], 13])
    seconds, fitness, reached, evaluations, expansions = [], [], [], [], []
    for _ in range(params["queries"] + 1):  # the first plan is the warm-up
        start = [int(rng.integers(env.n_points)) for _ in range(params["sections"])]
        goal = [int(rng.integers(env.n_points)) for _ in range(params["sections"])]
        t0 = time.perf_counter()
        result = plan_robot(genv, planner, start, goal, params["weights"], rng=rng)
        seconds.append(time.perf_counter() - t0)
        fitness.append(result.fitness)
        reached.append(result.reached)
        evaluations.append(result.evaluations)
        expansions.append(sum(s.expansions for s in result.sections))
    counts = env.class_counts()
    return {"n_points": int(env.n_points), "n_edges": int(env.n_edges),
            "multi_path_share": counts.get("multi_path", 0) / env.n_points,
            "first_plan_seconds": seconds[0],
            "plan_seconds_mean": float(np.mean(seconds[1:])),
            "plan_seconds_median": float(np.median(seconds[1:])),
            "fitness_mean": float(np.mean(fitness[1:])),
            "reached_share": float(np.mean(reached[1:])),
            "evaluations_mean": float(np.mean(evaluations[1:])),
            "expansions_mean": float(np.mean(expansions[1:]))}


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
    ``workers`` single-threaded workers (default: the machine's cores), each running its
    cells in a child process of its own (:mod:`~crplan.experiments.study.executor`).

    The local cluster's scheduler and workers run in this process and talk over Dask's
    in-process transport (their HTTP status pages listen on loopback only): the cells'
    processes are the children, so a worker process of its own (and its nanny) would
    only add a process to start, stop and talk through.
    """
    from distributed import Client, LocalCluster

    if scheduler is not None and workers is not None:
        raise ParameterError("--workers and --scheduler: give one (a cluster's workers are "
                             "started with 'dask worker')")
    if workers is not None and workers < 1:
        raise ParameterError(f"workers {workers}: expected a whole number >= 1")
    if scheduler is not None:
        check_scheduler(scheduler)
        try:
            client = Client(scheduler, timeout=10)
        except (OSError, TimeoutError, ValueError, TypeError) as exc:
            raise ParameterError(f"scheduler {scheduler!r}: cannot connect ({exc})") from None
        with client:
            yield client
        return
    import dask

    from crplan.experiments.study.executor import ChildProcessCells

    n = workers or os.cpu_count() or 1
    # no statistical profiler: it samples the workers' threads (the cells run in their
    # children) for a dashboard that nobody is shown, on the client's cores; the HTTP
    # pages on loopback (where bokeh is installed, the workers' dashboards too)
    with dask.config.set({"distributed.worker.profile.enabled": False}), LocalCluster(
            n_workers=n, threads_per_worker=1, processes=False,
            dashboard_address="127.0.0.1:0", worker_dashboard_address="127.0.0.1:0",
            silence_logs=logging.ERROR) as cluster, Client(cluster) as client:
        # each worker runs its cells in a child process (executor.py says why)
        client.register_plugin(ChildProcessCells())
        yield client


#: Dask's transports: what a scheduler's address may start with.
SCHEDULER_SCHEMES = ("tcp", "tls", "inproc", "ucx", "ws", "wss")


def check_scheduler(address: object) -> str:
    """A scheduler's address, ``[SCHEME://]HOST[:PORT]`` (schemes:
    :data:`SCHEDULER_SCHEMES`), else a :class:`ParameterError`; checked before anything
    runs or is written (an empty address would start a cluster of its own).

    Examples
    --------
    >>> check_scheduler("tcp://10.0.0.5:8786")
    'tcp://10.0.0.5:8786'
    """
    import re

    text = address if isinstance(address, str) else ""
    scheme, sep, rest = text.partition("://")
    if not sep:
        scheme, rest = "tcp", text
    ok = scheme in SCHEDULER_SCHEMES and re.fullmatch(
        r"(\[[0-9A-Fa-f:.]+\]|[A-Za-z0-9._-]+)(:\d{1,5})?(/[A-Za-z0-9._/-]*)?", rest)
    port = re.search(r":(\d{1,5})(/|$)", rest) if ok and not rest.startswith("[") else None
    if not ok or (port and not 0 < int(port.group(1)) < 65536):
        raise ParameterError(f"scheduler {str(address)[:200]!r}: expected an address "
                             f"[SCHEME://]HOST[:PORT], e.g. tcp://10.0.0.5:8786 (schemes "
                             f"{', '.join(SCHEDULER_SCHEMES)})")
    return text


def worker_ready() -> str:
    """Run where the cells run, before any cell (:func:`warm_executors`): imports what a
    cell needs and loads the compiled kernels (two tasks of each lifetime planner in
    Environment 2: their first call loads numba's cache), so that this
    counts as start-up, not as the first cell's time; returns the worker's crplan
    version."""
    from crplan.experiments.lifetime import Setting, simulate

    for planner in ("ga", "astar", "wear-spreading"):
        simulate(2, 1, Setting(planner, (1.0, 0.0, 0.0, 0.0)), 2)
    return _version()


def worker_version() -> dict[str, Any]:
    """What crplan computes with where this runs (a worker's own process:
    :func:`check_workers`): :func:`crplan.provenance.provenance` (the kernels are loaded
    where the cells run, by :func:`warm_executors`)."""
    from crplan.provenance import provenance

    return provenance()


def check_workers(client: Any) -> int:
    """Every worker of ``client`` runs crplan as this client does: the same version and
    source (and git commit, where both are in a checkout), the same Python and library
    versions (:func:`crplan.provenance.differences`); else a :class:`ParameterError`,
    one line naming the first worker that differs and what differs (before any cell is
    sent). Returns the number of workers.

    A worker whose crplan predates 0.2.0 answers only its version string (so every such
    worker is refused by its version).
    """
    from crplan.provenance import differences

    answers = client.run(worker_version, on_error="return")
    mine = worker_version()
    for address, answer in sorted(answers.items()):
        if isinstance(answer, BaseException):
            raise ParameterError(f"worker {address}: cannot import crplan "
                                 f"({type(answer).__name__}: {answer}); install crplan "
                                 f"{mine['crplan']} on every worker")
        version = answer.get("crplan") if isinstance(answer, dict) else answer
        if version != mine["crplan"]:
            raise ParameterError(f"worker {address} runs crplan {version}, this client "
                                 f"{mine['crplan']}: install the same version on every "
                                 f"worker")
        differ = differences(answer, mine) if isinstance(answer, dict) else []
        if differ:
            raise ParameterError(f"worker {address} differs from this client (worker != "
                                 f"client): {'; '.join(differ)}; install the same crplan "
                                 f"commit and libraries on every worker (make lock's "
                                 f"requirements.lock)")
    return len(answers)


def warm_executors(client: Any) -> None:
    """Run :func:`worker_ready` once as a task on each worker, so that where the cells run
    (a worker's child process on a local cluster: :mod:`~crplan.experiments.study.
    executor`) has imported crplan and loaded its kernels before the first cell."""
    workers = list(client.scheduler_info()["workers"])
    client.gather([client.submit(worker_ready, workers=[w], allow_other_workers=False,
                                 pure=False, key=f"crplan-warm-{w}") for w in workers])


def run_study(spec: StudySpec, out: str | Path, workers: int | None = None,
              scheduler: str | None = None, progress: bool = True) -> dict[str, Any]:
    """Run the cells of ``spec`` not yet in ``out``; returns the folder's status with
    ``cells_run`` (this call's), ``cells_failed``, ``failures`` (id: message), ``out``,
    ``seconds`` (wall, the cluster's start and stop included) and ``startup_seconds``
    (from the call to the workers ready: the cluster started or reached, crplan
    imported and its version checked on each; 0 when no cell was left to run).

    Examples
    --------
    ``run_study(load_spec("studies/ga_diversity.toml"), "out/ga", workers=2)``; kill it
    and call it again: the finished cells are kept, the others run.
    """
    from tqdm import tqdm

    from crplan.app.validate import check_output_folder

    t0 = time.perf_counter()
    if scheduler is not None:
        check_scheduler(scheduler)
    folder = StudyFolder.for_spec(check_output_folder(out, "--out"), spec)
    folder.check_cell_paths()
    done = folder.done_ids()
    todo = [c for c in folder.cells if c["cell_id"] not in done]
    failures: dict[str, str] = {}
    startup = 0.0
    if not todo:
        folder.materialise(spec)
    else:
        from distributed import as_completed

        with dask_client(workers, scheduler) as client:  # a bad address: nothing written
            check_workers(client)
            warm_executors(client)
            startup = time.perf_counter() - t0
            folder.materialise(spec)
            futures = [client.submit(run_cell, spec.kind, c["cell_id"], c["params"],
                                     spec.name,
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
            "failures": failures, "out": str(folder.path),
            "seconds": round(time.perf_counter() - t0, 2),
            "startup_seconds": round(startup, 2)}
