"""Ports by URL: ``sim://...`` (the Python board, :mod:`crplan.hardware.sim_board`),
``simavr://...`` (the firmware in simavr, :mod:`crplan.hardware.simavr_board`), anything
else a serial device or a pyserial URL (``/dev/ttyACM0``, ``COM3``, ``socket://host:port``, ``loop://``).

A port offers ``write(bytes)``, ``read(timeout) -> bytes`` (returns as soon as bytes
arrive), ``now()`` (its clock: simulated for ``sim://``), ``new_nonce()`` and ``close()``.
"""

from __future__ import annotations

import os
import time
from collections.abc import Sequence
from typing import Any, Protocol

from crplan.hardware.errors import HardwareError

BAUD = 115200


class Port(Protocol):
    url: str

    def write(self, data: bytes) -> None: ...
    def read(self, timeout: float) -> bytes: ...
    def now(self) -> float: ...
    def new_nonce(self) -> int: ...
    def close(self) -> None: ...


class SerialPort:
    """A serial device through pyserial, on the wall clock."""

    def __init__(self, url: str) -> None:
        try:
            import serial  # noqa: PLC0415 - pyserial only when a real port is opened
        except ImportError:  # pragma: no cover - pyserial is a dependency
            raise HardwareError("pyserial is not installed: pip install 'pyserial>=3.5'"
                                ) from None
        self.url = url
        try:
            self._serial: Any = serial.serial_for_url(url, baudrate=BAUD, timeout=0)
        except (serial.SerialException, ValueError) as exc:
            raise HardwareError(f"port {url!r} cannot be opened: {exc}") from None
        self._serial.reset_input_buffer()

    def write(self, data: bytes) -> None:
        self._serial.write(data)

    def read(self, timeout: float) -> bytes:
        self._serial.timeout = max(timeout, 0.0)
        first = self._serial.read(1)
        if not first:
            return b""
        self._serial.timeout = 0
        return bytes(first + self._serial.read(self._serial.in_waiting or 0))

    def now(self) -> float:
        return time.monotonic()

    def new_nonce(self) -> int:
        return int.from_bytes(os.urandom(2), "little") or 1

    def close(self) -> None:
        self._serial.close()


def open_port(url: str, start: Sequence[int] | None = None) -> Port:
    """The port ``url`` names; ``start``: where a new simulated board's motors are."""
    if url.startswith("sim:"):
        from crplan.hardware.sim_board import SimPort  # noqa: PLC0415

        return SimPort.open(url, start)
    if url.startswith("simavr:"):
        from crplan.hardware.simavr_board import SimavrPort  # noqa: PLC0415

        return SimavrPort(url, start)
    return SerialPort(url)
