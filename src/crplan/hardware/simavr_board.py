"""The firmware's own ``.elf`` in simavr's ATmega2560 (``simavr://`` ports).

``firmware/build/harness`` (``make firmware``) runs the firmware with the machine around
it -- STEP pulses counted from the pins, AMT22 answers on SPI, the UART on a
pseudo-terminal with faults, resets -- and this port talks to it through that terminal
with pyserial, on the wall clock, as to a real board. URL:
``simavr://[?seed=S&speed=X&start=P0,P1,...&state=PATH&FAULT=VALUE...]`` (faults as in
:mod:`crplan.hardware.faults`; ``speed``: simulated seconds per wall-clock second, 1 by
default, 0 flat out while the firmware computes, its sleep at 8x), read by
:func:`crplan.hardware.ports.parse_board_url`,
the ``sim://`` board's parser: every value is checked before a harness is spawned.
With ``state=PATH`` the simulated board outlives the command that started it (a
detached harness, found again through ``PATH.pty``; stop it with
:meth:`SimavrPort.shutdown`), so a killed host finds it where it was; ``host-kill``
needs it. Faults are the ones the board was started with.
"""

from __future__ import annotations

import json
import os
import subprocess
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from crplan.hardware.errors import HardwareError, PortURLError
from crplan.hardware.ports import (
    BoardURL,
    SerialPort,
    lock_exclusive,
    parse_board_url,
    start_positions,
)


def firmware_dir() -> Path:
    """Where the firmware was built: ``$CRPLAN_FIRMWARE_DIR`` or the checkout's."""
    env = os.environ.get("CRPLAN_FIRMWARE_DIR")
    return Path(env) if env else Path(__file__).resolve().parents[3] / "firmware"


def unavailable() -> str | None:
    """Why the simavr board cannot run here (``None``: it can)."""
    build = firmware_dir() / "build"
    for name in ("harness", "crplan.elf"):
        if not (build / name).exists():
            return (f"{build / name} is missing: run 'make firmware' (needs gcc-avr, avr-libc, "
                    f"simavr, libsimavr-dev)")
    return None


class SimavrPort(SerialPort):
    """The harness's pseudo-terminal, and the harness's own counts."""

    def __init__(self, url: str, start: Sequence[int] | None = None) -> None:
        board = parse_board_url(url)  # every value checked before anything is spawned
        if board.kind != "simavr":
            raise PortURLError(f"port {url!r}: expected simavr://...")
        why = unavailable()
        if why:
            raise HardwareError(f"port {url!r}: {why}")
        self.control = board.state
        self.process: subprocess.Popen[str] | None = None
        self._control_lock: int | None = None
        if self.control is not None:  # one host finds or starts the detached harness
            self._control_lock = os.open(f"{self.control}.lock", os.O_RDWR | os.O_CREAT, 0o644)
            try:
                lock_exclusive(self._control_lock, url, f"state {self.control}.lock")
            except HardwareError:
                os.close(self._control_lock)
                raise
        try:
            self._open(board, start)
        except BaseException:
            self._release_control()
            raise

    def _release_control(self) -> None:
        if self._control_lock is not None:
            os.close(self._control_lock)
            self._control_lock = None

    def _open(self, board: BoardURL, start: Sequence[int] | None) -> None:
        url = board.url
        running = self._running()
        if running is not None:
            super().__init__(running, url)
            return
        args = ["--seed", str(board.seed), "--speed", repr(board.speed)]
        if board.start is not None:
            start = board.start
        if start is not None:
            args += ["--start", ",".join(str(s) for s in start_positions(start))]
        faults = board.faults
        if faults.host_kill is not None:
            args += ["--host-kill", str(faults.host_kill), "--host-pid", str(os.getpid())]
        if faults.uart_corrupt:
            args += ["--uart-corrupt", str(faults.uart_corrupt)]
        if faults.uart_drop:
            args += ["--uart-drop", str(faults.uart_drop)]
        for m, k, n in faults.lost_steps:
            args += ["--lost-steps", f"{m}:{k}:{n}"]
        for m, k in faults.encoder_misread:
            args += ["--encoder-misread", f"{m}:{k}"]
        if faults.reset is not None:
            args += ["--reset", str(faults.reset)]
        build = firmware_dir() / "build"
        command = [str(build / "harness"), str(build / "crplan.elf"), *args]
        if self.control is not None:
            # not our child to wait for: it outlives us (its own session, its log for its
            # output); spawned without a Popen object, which would warn when collected
            log = f"{self.control}.log"
            os.posix_spawn(command[0], [*command, "--control", str(self.control)],
                           os.environ, setsid=True, file_actions=[
                               (os.POSIX_SPAWN_OPEN, 0, os.devnull, os.O_RDONLY, 0),
                               (os.POSIX_SPAWN_OPEN, 1, log,
                                os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o644),
                               (os.POSIX_SPAWN_DUP2, 1, 2)])
            deadline = time.monotonic() + 10
            while (running := self._running()) is None:
                if time.monotonic() > deadline:
                    raise HardwareError(f"port {url!r}: the simavr harness did not start")
                time.sleep(0.01)
            super().__init__(running, url)
            return
        self.process = subprocess.Popen(command, stdin=subprocess.PIPE,
                                        stdout=subprocess.PIPE, text=True)
        assert self.process.stdout is not None
        line = self.process.stdout.readline()
        while line and not line.startswith("pty "):
            line = self.process.stdout.readline()  # simavr's own "Loaded ..." lines
        if not line:
            raise HardwareError(f"port {url!r}: the simavr harness did not start "
                                f"(exit {self.process.wait()})")
        super().__init__(line.split()[1], url)

    def _running(self) -> str | None:
        """The pty of a detached harness of ``state`` that is still running."""
        if self.control is None:
            return None
        try:
            pty, pid = Path(f"{self.control}.pty").read_text().split()
            os.kill(int(pid), 0)
        except (OSError, ValueError):
            return None
        return pty

    def _command(self, line: str) -> None:
        if self.process is None:
            with open(f"{self.control}.cmd", "w") as fifo:
                fifo.write(line + "\n")
        else:
            assert self.process.stdin is not None
            self.process.stdin.write(line + "\n")
            self.process.stdin.flush()

    def harness_counts(self) -> dict[str, Any]:
        """STEP pulses, shafts, activations, boots, simulated seconds (the harness's)."""
        if self.process is None:
            stats = Path(f"{self.control}.stats")
            before = json.loads(stats.read_text())["n"] if stats.exists() else 0
            self._command("stats")
            deadline = time.monotonic() + 10
            while True:  # the harness answers by replacing the file, numbered
                try:
                    data = json.loads(stats.read_text())
                except (OSError, ValueError):
                    data = {"n": before}
                if data["n"] > before:
                    return dict(data)
                if time.monotonic() > deadline:
                    raise HardwareError(f"port {self.url!r}: the simavr harness did not "
                                        f"answer 'stats' within 10 s")
                time.sleep(0.001)
        assert self.process.stdin is not None and self.process.stdout is not None
        self.process.stdin.write("stats\n")
        self.process.stdin.flush()
        line = self.process.stdout.readline()
        while line and not line.startswith("{"):
            line = self.process.stdout.readline()
        return dict(json.loads(line))

    def joystick(self, axis: int, counts: int) -> None:
        """Hold joystick axis ``axis`` (0..7: board motor) at ``counts`` of the ADC
        (0..1023, 512 centred)."""
        self._command(f"adc {int(axis)} {int(counts)}")

    def shutdown(self) -> None:
        """Stop a detached harness (``state=PATH``)."""
        if self.process is None and self._running():
            self._command("quit")

    def close(self) -> None:
        try:
            super().close()
        finally:
            self._release_control()
        if self.process is not None and self.process.poll() is None:
            assert self.process.stdin is not None
            self.process.stdin.write("quit\n")
            self.process.stdin.close()
            try:
                self.process.wait(5)
            except subprocess.TimeoutExpired:  # pragma: no cover
                self.process.kill()
                self.process.wait()
        if self.process is not None and self.process.stdout is not None:
            self.process.stdout.close()
