"""A robot's board, for the callers that drive one: the port connected and an executor of
the robot on it (its sections' motor-state graphs); what the executor records of a plan
is the result's own ``recorded_plan()``.

Used by ``crplan robot``, ``crplan plan --execute --port`` and :func:`crplan.api.execute`.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from crplan.hardware.driver import BoardDriver
    from crplan.hardware.execution import Executor
    from crplan.wear.store import WearStore


def connect(url: str, store: WearStore, robot: str, start: Sequence[int] | None = None,
            driver: BoardDriver | None = None) -> tuple[BoardDriver, Executor]:
    """The board on ``url`` connected (or ``driver``, connected already), and an executor
    of ``robot`` on it; the robot's sections are checked against the board's motors
    before the board is touched; a port whose connect fails is closed (its lock too)."""
    from crplan.hardware.driver import BoardDriver
    from crplan.hardware.execution import Executor
    from crplan.hardware.ports import open_port
    from crplan.robot import Robot

    envs = Robot(store, robot).environment.sections
    Executor.check_sections(robot, len(envs))
    if driver is None:
        driver = BoardDriver(open_port(url, start))
        try:
            driver.connect()
        except BaseException:
            driver.close()
            raise
    return driver, Executor(driver, store, robot, envs)
