"""Ports by URL: ``sim://...`` (the Python board, :mod:`crplan.hardware.sim_board`),
``simavr://...`` (the firmware in simavr, :mod:`crplan.hardware.simavr_board`), anything
else a serial device or a pyserial URL (``/dev/ttyACM0``, ``COM3``, ``socket://host:port``, ``loop://``).

A port offers ``write(bytes)``, ``read(timeout) -> bytes`` (returns as soon as bytes
arrive), ``now()`` (its clock: simulated for ``sim://``), ``new_nonce()`` and ``close()``.

One host per board: a port holds an exclusive lock (``flock``, not waited for) on its
serial device (``simavr://``: the harness's pseudo-terminal) or, for ``sim://?state=FILE``,
on ``FILE.lock``, from before it reads or sends anything until it is closed (or its
process dies); a second host is refused with :class:`PortBusy`, having changed nothing.
``socket://`` and ``loop://`` URLs have no device to lock.
"""

from __future__ import annotations

import fcntl
import os
import time
from collections.abc import Sequence
from typing import Any, Protocol

from crplan.hardware import protocol as P
from crplan.hardware.errors import HardwareError, PortBusy

BAUD = 115200


class Port(Protocol):
    url: str

    def write(self, data: bytes) -> None: ...
    def read(self, timeout: float) -> bytes: ...
    def now(self) -> float: ...
    def new_nonce(self) -> int: ...
    def close(self) -> None: ...


def lock_exclusive(fd: int, url: str, what: str) -> None:
    """Take the one-host lock on ``fd`` (``what`` names it in the message), or
    :class:`PortBusy` if another host holds it."""
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        raise PortBusy(f"port {url!r} is in use by another host ({what} is locked): one "
                       f"host per board; close the other first") from None
    except OSError as exc:
        raise HardwareError(f"port {url!r}: cannot lock {what} ({exc.strerror})") from None


def start_positions(start: Sequence[int]) -> list[int]:
    """A simulated board's shaft positions from ``start`` (a ``start=`` URL value or
    ``open_port``'s argument): 1 to ``MOTORS`` positions in steps, the first motors'
    (a robot of n sections gives its 2n), the others at 0; anything else refused.

    >>> start_positions([0, 70, -140, 350])
    [0, 70, -140, 350, 0, 0, 0, 0]
    """
    values = list(start)
    if (not 1 <= len(values) <= P.MOTORS or any(isinstance(s, bool) or int(s) != s
                                                or abs(s) > P.HALF_RANGE for s in values)):
        raise HardwareError(f"start {values}: expected 1..{P.MOTORS} positions (the "
                            f"first motors'; the others start at 0) in "
                            f"-{P.HALF_RANGE}..{P.HALF_RANGE} steps")
    return [int(s) for s in values] + [0] * (P.MOTORS - len(values))


class SerialPort:
    """A serial device through pyserial, on the wall clock."""

    def __init__(self, url: str, name: str | None = None) -> None:
        """``url``: a device path or a pyserial URL; ``name``: the port's URL in messages
        (default ``url``)."""
        try:
            import serial  # noqa: PLC0415 - pyserial only when a real port is opened
        except ImportError:  # pragma: no cover - pyserial is a dependency
            raise HardwareError("pyserial is not installed: pip install 'pyserial>=3.5'"
                                ) from None
        self.url = name = name or url
        # the lock comes first: opening with pyserial already flushes the device's input
        self._lock: int | None = None
        if os.path.exists(url):  # a device, not a pyserial URL
            try:
                self._lock = os.open(url, os.O_RDWR | os.O_NOCTTY | os.O_NONBLOCK)
            except OSError as exc:
                raise HardwareError(f"port {name!r} cannot be opened: {exc.strerror}"
                                    ) from None
            try:
                lock_exclusive(self._lock, name, f"device {url}")
            except HardwareError:
                os.close(self._lock)
                raise
        try:
            self._serial: Any = serial.serial_for_url(url, baudrate=BAUD, timeout=0)
        except (serial.SerialException, ValueError) as exc:
            self._unlock()
            raise HardwareError(f"port {name!r} cannot be opened: {exc}") from None
        self._serial.reset_input_buffer()

    def _unlock(self) -> None:
        if self._lock is not None:
            os.close(self._lock)
            self._lock = None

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
        try:
            self._serial.close()
        finally:
            self._unlock()


def open_port(url: str, start: Sequence[int] | None = None) -> Port:
    """The port ``url`` names; ``start``: where a new simulated board's motors are."""
    if url.startswith("sim:"):
        from crplan.hardware.sim_board import SimPort  # noqa: PLC0415

        return SimPort.open(url, start)
    if url.startswith("simavr:"):
        from crplan.hardware.simavr_board import SimavrPort  # noqa: PLC0415

        return SimavrPort(url, start)
    return SerialPort(url)
