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

A simulated board's URL is read by one parser for both kinds, :func:`parse_board_url`,
before anything is created, written or spawned; a key or value it does not accept is one
line naming it and what is accepted (:class:`PortURLError`, exit code 2):

===================  ===========================================================
key                  accepted
===================  ===========================================================
``state=PATH``       a regular file or a path that does not exist yet, in a folder
                     that exists (``simavr://``: the prefix of ``PATH.pty``,
                     ``.lock``, ``.log``, ``.cmd``, ``.stats``)
``seed=S``           a whole number 0..2**63-1 (default 0)
``start=P0,P1,...``  2, 4, 6 or 8 whole numbers -350..350: the first sections' motor
                     positions in steps, the other motors at 0
                     (:func:`start_positions`)
``speed=X``          ``simavr://`` only: simulated seconds per wall-clock second,
                     0 (flat out while the firmware computes; its sleep, idle and
                     between STEP pulses, at 8x the wall clock) or 0.1..1e6 (default 1)
fault names          as in :mod:`crplan.hardware.faults` (``host-kill`` only with
                     ``state=``: it kills the host; ``simavr://``: at most one
                     ``lost-steps`` and one ``encoder-misread``)
===================  ===========================================================

Every key is given at most once (``lost-steps`` and ``encoder-misread`` excepted, one
per motor and activation); an empty value (``seed=``) is refused, never dropped.

>>> parse_board_url("sim://?seed=3&start=0,70,-140,350&uart-drop=0.02").start
(0, 70, -140, 350)
"""

from __future__ import annotations

import fcntl
import math
import os
import re
import stat
import time
from collections.abc import Sequence
from dataclasses import dataclass
from numbers import Integral
from pathlib import Path
from typing import Any, Protocol
from urllib.parse import unquote_plus, urlsplit

from crplan.hardware import protocol as P
from crplan.hardware.errors import FaultSpecError, HardwareError, PortBusy, PortURLError
from crplan.hardware.faults import NAMES as FAULT_NAMES
from crplan.hardware.faults import Faults, parse_faults

BAUD = 115200


#: The largest ``seed=`` (the simavr harness reads it as a 64-bit number).
MAX_SEED = 2**63 - 1
#: The slowest and the fastest ``speed=`` (besides 0: flat out while the firmware
#: computes, its sleep at 8x) a simavr board runs: at
#: 0.001 its HELLO takes longer than the host waits (10 s).
MIN_SPEED, MAX_SPEED = 0.1, 1e6
#: The keys of a simulated board's URL, besides the fault names.
KEYS = {"sim": ("state", "seed", "start"), "simavr": ("state", "seed", "start", "speed")}
#: A simavr board's files beside its ``state=`` prefix (``.cmd`` is its own FIFO).
SIMAVR_FILES = (".lock", ".log", ".pty", ".stats")
_INTEGER = re.compile(r"[+-]?[0-9]{1,20}")


@dataclass(frozen=True)
class BoardURL:
    """A simulated board's URL, every value checked (:func:`parse_board_url`)."""

    kind: str  # "sim" or "simavr"
    url: str
    state: Path | None = None
    seed: int = 0
    start: tuple[int, ...] | None = None
    speed: float = 1.0
    faults: Faults = Faults()


def simulated(url: str) -> bool:
    """Whether ``url`` names a simulated board (``sim:`` or ``simavr:``)."""
    return url.startswith(("sim:", "simavr:"))


def parse_board_url(url: str) -> BoardURL:
    """The checked parts of a ``sim://`` or ``simavr://`` URL (see the module's table),
    or :class:`PortURLError` naming the first bad key or value; nothing is touched but
    a ``stat`` of the ``state=`` paths.

    >>> parse_board_url("simavr://?speed=0&lost-steps=1:2:3:20").faults.lost_steps
    ((1, 3, 20),)
    """
    parts = urlsplit(url)
    kind = parts.scheme
    if kind not in KEYS:
        raise PortURLError(f"port {url!r}: expected sim://... or simavr://...")
    accepted = (*KEYS[kind], *FAULT_NAMES)
    values: dict[str, str] = {}
    fault_specs: list[str] = []
    for item in parts.query.split("&"):
        if not item:
            continue  # "sim://?seed=3&": a trailing '&' is no key
        key, sep, value = (unquote_plus(x) for x in item.partition("="))
        if key == "speed" and kind == "sim":
            raise PortURLError(f"port {url!r}: speed= is for simavr:// boards; a sim:// "
                               f"board runs on a simulated clock, as fast as it can")
        if key not in accepted:
            raise PortURLError(f"port {url!r}: unknown key {key[:40]!r}; accepted: "
                               f"{', '.join(accepted)}")
        if not sep or not value.strip():
            raise PortURLError(f"port {url!r}: {key}= has no value; {_what(key)}")
        if key in FAULT_NAMES:
            fault_specs.append(f"{key}={value}")
        elif key in values:
            raise PortURLError(f"port {url!r}: {key}= is given twice ({values[key][:40]!r} "
                               f"and {value[:40]!r}); give it once")
        else:
            values[key] = value
    try:
        faults = parse_faults(fault_specs)
    except FaultSpecError as exc:
        raise PortURLError(f"port {url!r}: {exc}") from None
    state = Path(values["state"]) if "state" in values else None
    board = BoardURL(kind, url, state, _seed(url, values.get("seed", "0")),
                     _start(url, values["start"]) if "start" in values else None,
                     _speed(url, values.get("speed", "1")), faults)
    if faults.host_kill is not None and state is None:
        raise PortURLError(f"port {url!r}: host-kill={faults.host_kill} kills this process "
                           f"(the host): only a board that outlives it, with state=PATH, "
                           f"takes it")
    if kind == "simavr":
        _check_simavr_faults(board)
    if state is not None:
        _check_state(board)
    return board


def _what(key: str) -> str:
    """What ``key`` accepts (for a message)."""
    return {"state": "expected a file path (a regular file, or one not there yet)",
            "seed": f"expected a whole number 0..{MAX_SEED}",
            "start": f"{START_RULE}, separated by ','",
            "speed": f"expected simulated seconds per wall-clock second, 0 (as fast as "
                     f"it runs) or {MIN_SPEED:g}..{MAX_SPEED:g}"}.get(
        key, "expected a value as in the fault's form (crplan robot demo --help)")


def _seed(url: str, text: str) -> int:
    if _INTEGER.fullmatch(text.strip()) and 0 <= int(text) <= MAX_SEED:
        return int(text)
    raise PortURLError(f"port {url!r}: seed={text[:40]!r}: {_what('seed')}")


def _start(url: str, text: str) -> tuple[int, ...]:
    items = text.split(",")
    if all(_INTEGER.fullmatch(x.strip()) for x in items):
        start = tuple(int(x) for x in items)
        if _whole_sections(start):
            return start
    raise PortURLError(f"port {url!r}: start={text[:60]!r}: {_what('start')}")


def _speed(url: str, text: str) -> float:
    try:
        speed = float(text)
    except ValueError:
        speed = math.nan
    if speed == 0.0 or MIN_SPEED <= speed <= MAX_SPEED:  # NaN fails here too
        return speed
    raise PortURLError(f"port {url!r}: speed={text[:40]!r}: {_what('speed')}")


def _check_simavr_faults(board: BoardURL) -> None:
    """The harness has one lost-steps and one encoder-misread slot, and no freeze."""
    f = board.faults
    if len(f.lost_steps) > 1 or len(f.encoder_misread) > 1:
        raise PortURLError(f"port {board.url!r}: the simavr board takes at most one "
                           f"lost-steps and one encoder-misread fault")
    if f.freeze is not None:
        raise PortURLError(f"port {board.url!r}: the simavr board has no freeze fault (its "
                           f"harness cannot hang the AVR); use sim://")


def file_kind(mode: int) -> str:
    """What a file of ``st_mode`` ``mode`` is, for a message ("a FIFO")."""
    return ("a directory" if stat.S_ISDIR(mode) else "a FIFO" if stat.S_ISFIFO(mode)
            else "a device" if stat.S_ISCHR(mode) or stat.S_ISBLK(mode)
            else "a socket" if stat.S_ISSOCK(mode) else "not a regular file")


def _check_state(board: BoardURL) -> None:
    """``state=``: a regular file or absent (with its lock file, and a simavr board's
    other files), in a folder that exists."""
    assert board.state is not None
    state = board.state
    folder = state.parent
    if not folder.is_dir():
        raise PortURLError(f"port {board.url!r}: state={str(state)[:80]!r}: the folder "
                           f"{str(folder)[:80]!r} does not exist (or is not a folder)")
    names = [""] + (list(SIMAVR_FILES) if board.kind == "simavr" else [".lock"])
    for suffix in names:
        path = Path(f"{state}{suffix}")
        try:
            mode = os.stat(path).st_mode
        except FileNotFoundError:
            continue
        except OSError as exc:
            raise PortURLError(f"port {board.url!r}: state file {path}: {exc.strerror}"
                               ) from None
        if not stat.S_ISREG(mode):
            what = "state file" if not suffix else "the board's file"
            raise PortURLError(f"port {board.url!r}: {what} {path} is {file_kind(mode)}: "
                               f"expected a regular file or a path that does not exist yet")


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


#: What a simulated board's ``start`` is (``start=`` in a URL, ``open_port``'s argument).
START_RULE = (f"expected {', '.join(map(str, range(2, P.MOTORS, 2)))} or {P.MOTORS} whole "
              f"numbers -{P.HALF_RANGE}..{P.HALF_RANGE} (two per section: the first "
              f"sections' motor positions in steps; the other motors start at 0)")


def _whole_sections(values: Sequence[object]) -> bool:
    """Whether ``values`` are whole sections' motor positions (two each, at most
    ``MOTORS``), whole numbers within the range."""
    return (0 < len(values) <= P.MOTORS and len(values) % 2 == 0
            and all(isinstance(s, Integral) and not isinstance(s, bool)
                    and abs(int(s)) <= P.HALF_RANGE for s in values))


def start_positions(start: Sequence[int]) -> list[int]:
    """A simulated board's shaft positions from ``start`` (:data:`START_RULE`: a robot
    of n sections gives its 2n motors' positions; the other motors start at 0).

    >>> start_positions([0, 70, -140, 350])
    [0, 70, -140, 350, 0, 0, 0, 0]
    """
    values = list(start)
    if not _whole_sections(values):
        raise HardwareError(f"start {values}: {START_RULE}")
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


def check_port_url(url: str) -> None:
    """``url`` checked without opening it: a simulated board's URL parsed
    (:func:`parse_board_url`), a device path that exists (a pyserial URL, with ``://``,
    is left to pyserial); :class:`PortURLError` otherwise."""
    if simulated(url):
        parse_board_url(url)
    elif not url.strip():
        raise PortURLError("port '': expected a device (/dev/ttyACM0), a pyserial URL "
                           "(socket://host:port) or sim://... / simavr://...")
    elif "://" not in url and not os.path.exists(url):
        raise PortURLError(f"port {url!r}: no such device; expected a device "
                           f"(/dev/ttyACM0), a pyserial URL (socket://host:port) or "
                           f"sim://... / simavr://...")


def open_port(url: str, start: Sequence[int] | None = None) -> Port:
    """The port ``url`` names; ``start``: where a new simulated board's motors are. A
    simulated board's URL is checked whole (:func:`parse_board_url`) before anything is
    created."""
    if url.startswith("sim:"):
        from crplan.hardware.sim_board import SimPort  # noqa: PLC0415

        return SimPort.open(url, start)
    if url.startswith("simavr:"):
        from crplan.hardware.simavr_board import SimavrPort  # noqa: PLC0415

        return SimavrPort(url, start)
    return SerialPort(url)
