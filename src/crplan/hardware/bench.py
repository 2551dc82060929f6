"""Hardware benchmarks (``make bench-hardware``; timings live here, never in tests):

- a command's round trip (STATUS -> STATE): median and p99, on each board (the Python
  board in its simulated time and on the wall clock; the firmware in simavr over the
  pseudo-terminal on the wall clock);
- the simulated firmware's speed relative to real time at ``speed=0``, idle and while a
  motor steps (the firmware sleeps between interrupts, and at speed 0 the harness lets
  its sleep pass at 8x the wall clock: this shows that pacing, not simavr's throughput);
- from a plan to the first step: planning (A*, Environment 1, two sections) plus the
  first activation's command until the harness counts its first STEP pulse.

Results: printed and written to ``results/bench/hardware.json``.
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from crplan.hardware.driver import BoardDriver
from crplan.hardware.ports import open_port
from crplan.hardware.simavr_board import unavailable

START = [-210, 140, -140, 140]


def _round_trips(driver: BoardDriver, n: int) -> dict[str, float]:
    wall, port_clock = [], []
    for _ in range(n):
        t, c = time.perf_counter(), driver.port.now()
        driver.status()
        wall.append(time.perf_counter() - t)
        port_clock.append(driver.port.now() - c)
    w, c_ = np.array(wall) * 1e3, np.array(port_clock) * 1e3
    return {"n": n, "wall_median_ms": float(np.median(w)),
            "wall_p99_ms": float(np.quantile(w, 0.99)),
            "port_clock_median_ms": float(np.median(c_)),
            "port_clock_p99_ms": float(np.quantile(c_, 0.99))}


def _first_step(driver: BoardDriver) -> float:
    """Seconds (wall) from sending a MOVE to the harness's first counted pulse."""
    port: Any = driver.port
    before = sum(port.harness_counts()["pulses"])
    t = time.perf_counter()
    driver.send("MOVE", act=1, motor=0, target=START[0] + 70)
    while sum(port.harness_counts()["pulses"]) == before:
        driver.pump(0.0005)
    return time.perf_counter() - t


def _plan_seconds() -> float:
    from crplan.geometry.cache import load_environment
    from crplan.geometry.global_environment import GlobalEnvironment
    from crplan.planners import make_planner
    from crplan.planners.robot_plan import plan_robot

    genv = GlobalEnvironment.uniform(load_environment(1), 2, "translate")
    plan_robot(genv, make_planner("astar"), (50, 47), (3, 14), [1, 1, 1, 1])  # warm up
    t = time.perf_counter()
    plan_robot(genv, make_planner("astar"), (50, 47), (3, 14), [0.25] * 4)
    return time.perf_counter() - t


def _speed(url: str, seconds: float, moving: bool) -> float:
    port: Any = open_port(url, start=START)
    driver = BoardDriver(port).connect()
    driver.home()
    if moving:
        for act in range(1, 5):
            driver.send("MOVE", act=act, motor=0, target=START[0] + (300 if act % 2 else 0))
    c0, t0 = port.harness_counts()["seconds"], time.perf_counter()
    while time.perf_counter() - t0 < seconds:
        driver.pump(0.01)
    ratio = (port.harness_counts()["seconds"] - c0) / (time.perf_counter() - t0)
    driver.close()
    return float(ratio)


def run(n: int = 200) -> dict[str, Any]:
    out: dict[str, Any] = {"plan_seconds": _plan_seconds()}
    boards = {"python": "sim://?seed=1"}
    why = unavailable()
    if why is None:
        boards["firmware"] = "simavr://?seed=1"
    else:
        out["firmware_skipped"] = why
    for name, url in boards.items():
        driver = BoardDriver(open_port(url, start=START)).connect()
        driver.home()
        out[name] = {"round_trip": _round_trips(driver, n), "command_to_first_step_s":
                     _first_step(driver)}
        out[name]["plan_to_first_step_s"] = (out["plan_seconds"]
                                             + out[name]["command_to_first_step_s"])
        driver.close()
    if why is None:
        out["firmware"]["speed_vs_real_time"] = {
            "idle": _speed("simavr://?speed=0", 2.0, moving=False),
            "stepping": _speed("simavr://?speed=0", 2.0, moving=True)}
    return out


def main() -> int:
    result = run()
    path = Path("results/bench/hardware.json")
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(result, indent=2))
    print(json.dumps(result, indent=2))
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
