"""The pure-Python board: the firmware's behaviour in Python, a simulated machine under it
(``protocol.MOTORS`` = 8 steppers, AMT22 encoders, a UART with faults) and a ``sim://``
port onto it.

Everything runs in simulated time, in the caller's thread: the host's ``read(timeout)``
advances the board until bytes reach the host or the timeout passes, so a run is the same
run every time (faults drawn from a seeded generator), and nothing waits on a wall clock.

Two parts, kept apart as on the real board:

- :class:`Machine` (the harness: what is physically there) counts STEP pulses per motor,
  turns the shafts (less the pulses a ``lost-steps`` fault swallows), answers encoder
  reads with AMT22 words, carries bytes over the UART with faults, resets the board.
  Its counts are independent of the firmware's own.
- :class:`Firmware` (what the ATmega2560 runs; ``firmware/main.c`` is its C twin): the
  protocol's board side, the motion queue (one motor at a time) of moves to absolute
  targets, the +-350-step range, the encoder check after every activation with a latched
  alarm, stop, clear, homing.

Port URL: ``sim://[NAME][?state=FILE&seed=S&start=P0,P1,...&FAULT=VALUE...]`` (faults as
in :mod:`crplan.hardware.faults`, their K counted from this port's opening; ``start``: the
first sections' motor positions, 2, 4, 6 or 8 of them, the others at 0); with
``state`` the machine and the firmware live in FILE between connections, so a host that
dies finds the board where it left it:

- FILE is saved whenever the board has run (every ``read``, before its bytes reach the
  host: the host can never have seen a state the file lacks) and on close, atomically (a
  temporary file in the same folder, fsync, ``os.replace``): a SIGKILLed host leaves the
  last state the board reached while it ran;
- FILE must be a regular file or absent (a device, FIFO or directory is refused, nothing
  written); an empty, corrupt, foreign or other-version file is refused in one line;
- one host at a time: the port holds an exclusive lock on ``FILE.lock`` (kept beside it:
  FILE itself is replaced at every save) until it is closed.

FILE is JSON, never pickle (loading a pickle runs code)::

    {"format": "crplan-sim-board", "version": 2,    (version 1: a board of 4 motors)
     "machine": {"seed", "time", "shaft", "pulses", "activations", "total_activations",
                 "executions": {act: times started}, "boots", "frozen" (optional:
                 false), "misread_next", "adc",
                 "rng": numpy PCG64 state},
     "firmware": {"boot", "session", "pos", "homed", "alarm", "rehomed", "stopped",
                  "queue": [[act, motor, steps]...], "current": null or {"act", "motor",
                  "steps", "start", "done", "lost", "fault_at"}, "last_act", "manual",
                  "manual_steps", "last_poll",
                  "link": {"next_seq", "expected", "unacked": [[seq, frame hex, sent,
                           resent]...], "pending": [hex...], "last_progress", "timer",
                           "last_resend", "resends", "duplicates_dropped", "rto",
                           "srtt", "rttvar", "parser": {"buffer": hex, "synced"}}}}

Bytes on the wire are not kept (a host that dies loses them, as a cable would).
"""

from __future__ import annotations

import json
import math
import os
import signal
import stat
from collections import deque
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from crplan.hardware import amt22
from crplan.hardware import protocol as P
from crplan.hardware.errors import HardwareError, PortURLError
from crplan.hardware.faults import Faults
from crplan.hardware.ports import (
    file_kind,
    lock_exclusive,
    parse_board_url,
    start_positions,
)

#: 115200 baud, 8N1: ten bit times per byte.
BYTE_TIME_S = 10 / 115200
#: Step rate and acceleration of the activations (steps/s, steps/s^2).
MAX_RATE = 1000.0
ACCELERATION = 5000.0
#: Encoder and commanded position may differ by this many steps before the alarm.
TOLERANCE = P.POSITION_TOLERANCE_STEPS
QUEUE = 8
HALF_RANGE = P.HALF_RANGE
UNREADABLE = P.UNREADABLE
#: A ``reset`` or ``host-kill`` fault strikes after this many pulses of its activation
#: (or at its last pulse, if it is shorter): the same moment on both boards.
FAULT_AFTER_PULSES = 35
#: Joysticks: ADC counts (10 bits, centre 512) beyond which an axis is deflected, the
#: steps one manual activation makes, how often an idle board reads the joysticks (s).
DEADBAND = 100
MANUAL_CHUNK = 10
MANUAL_POLL_S = 0.01


def step_times(n: int, rate: float = MAX_RATE, accel: float = ACCELERATION) -> np.ndarray:
    """When each of ``n`` steps happens (s from the start): a trapezoidal velocity profile
    (a triangle when ``n`` is too short to reach ``rate``).

    >>> [round(float(t), 4) for t in step_times(4)]
    [0.02, 0.0283, 0.0366, 0.0566]
    """
    x = np.arange(1, n + 1, dtype=float)
    x_acc = min(rate * rate / (2 * accel), n / 2)
    v_peak = math.sqrt(2 * accel * x_acc) if x_acc > 0 else rate
    t_acc = v_peak / accel
    total = 2 * t_acc + (n - 2 * x_acc) / v_peak
    return np.where(
        x <= x_acc, np.sqrt(2 * x / accel),
        np.where(x <= n - x_acc, t_acc + (x - x_acc) / v_peak,
                 total - np.sqrt(np.maximum(2 * (n - x), 0.0) / accel)))


@dataclass
class Activation:
    act: int
    motor: int
    steps: int  # signed
    times: np.ndarray
    start: float
    done: int = 0
    lost: int = 0  # the first this many pulses do not turn the shaft
    fault_at: int = 0  # pulse count at which a reset or host kill happens (0: none)


@dataclass
class Firmware:
    """The board's program (its C twin: ``firmware/main.c``)."""

    machine: Machine
    boot: int
    link: P.Link = field(init=False)
    session: int | None = None
    pos: list[int] = field(default_factory=lambda: [0] * P.MOTORS)
    homed: bool = False
    alarm: int = P.A_NONE
    rehomed: bool = False
    stopped: bool = False
    queue: deque[tuple[int, int, int]] = field(default_factory=deque)
    current: Activation | None = None
    last_act: int = 0
    manual: bool = False
    manual_steps: list[int] = field(default_factory=lambda: [0] * P.MOTORS)
    last_poll: float = 0.0

    def __post_init__(self) -> None:
        self.link = P.Link(self.machine.to_host, self.machine.now, self.on_command,
                           self.on_control, resend_timeout=P.BOARD_RESEND_TIMEOUT_S)

    # ------------------------------------------------------------- link
    def on_control(self, frame: P.Frame) -> None:
        name, values = P.decode(frame)
        if name != "CONNECT":
            return
        if values["nonce"] != self.session:
            self.session = values["nonce"]
            self.link.reset(send_seq=0, expected=frame.seq)
        self.link.send_control("HELLO", 0, nonce=values["nonce"], boot=self.boot,
                               version=P.PROTOCOL_VERSION, window=P.WINDOW, queue=QUEUE,
                               motors=P.MOTORS)

    def receive(self, data: bytes) -> None:
        if self.session is None:
            for frame in self.link.parser.feed(data):
                if frame.type == P.MSG["CONNECT"].type:
                    self.on_control(frame)
                    if self.session is not None:  # the rest belongs to the session
                        rest = bytes(self.link.parser.buffer)
                        self.link.parser.buffer.clear()
                        self.link.receive(rest)
                        return
                elif P.MSG_BY_TYPE[frame.type].sequenced:
                    self.link.send_control("NOSESSION", 0, boot=self.boot)
            return
        self.link.receive(data)

    def on_command(self, frame: P.Frame) -> None:
        name, values = P.decode(frame)
        seq = frame.seq
        if name == "STATUS":
            self.send_state(seq)
            return
        handlers: dict[str, Callable[..., int]] = {
            "HOME": self.home, "MOVE": self.move, "STOP": self.stop, "CLEAR": self.clear,
            "MANUAL_MODE": self.manual_mode}
        handler = handlers.get(name)
        code = handler(**values) if handler else P.E_BAD
        self.link.send("REPLY", cmd=seq, code=code)
        self.start_next()

    def send_state(self, seq: int) -> None:
        enc = self.read_encoders()
        flags = ((P.F_MOVING if self.current or self.queue else 0)
                 | (P.F_ALARM if self.alarm else 0) | (P.F_HOMED if self.homed else 0)
                 | (P.F_STOPPED if self.stopped else 0) | (P.F_MANUAL if self.manual else 0))
        self.link.send("STATE", cmd=seq, flags=flags, alarm=self.alarm,
                       free=QUEUE - len(self.queue), boot=self.boot, last_act=self.last_act,
                       **{f"pos{i}": p for i, p in enumerate(self.pos)},
                       **{f"enc{i}": UNREADABLE if e is None else e
                          for i, e in enumerate(enc)}, resends=self.link.resends & 0xFFFF)

    # ------------------------------------------------------------- commands
    def read_encoders(self) -> list[int | None]:
        out: list[int | None] = []
        for m in range(P.MOTORS):
            counts = amt22.decode_word(self.machine.read_encoder(m))
            out.append(None if counts is None else amt22.steps_of_counts(counts))
        return out

    def home(self) -> int:
        """Absolute encoders: homing is reading them (no motion)."""
        if self.current or self.queue:
            return P.E_BAD
        enc = self.read_encoders()
        if any(e is None for e in enc):
            self.raise_alarm(P.A_CHECK_BITS)
            return P.E_ALARM
        self.pos = [int(e) for e in enc if e is not None]
        self.homed = True
        self.rehomed = bool(self.alarm)
        return P.OK

    def move(self, act: int, motor: int, target: int) -> int:
        """Queue an activation of ``motor`` to the absolute ``target`` (steps from straight
        up): its steps from where the motor will be (:meth:`projected`); one of 0 steps
        (at its target already) is reported done when it comes to run."""
        if not 0 <= motor < P.MOTORS or self.manual:
            return P.E_BAD
        refused = self._refusal()
        if refused:
            return refused
        if len(self.queue) >= QUEUE:
            return P.E_QUEUE_FULL
        if abs(target) > HALF_RANGE:
            return P.E_RANGE
        self.queue.append((act, motor, target - self.projected(motor)))
        return P.OK

    def projected(self, motor: int) -> int:
        """Where ``motor`` will be when the moves given so far are done: ``pos`` (its
        encoder's reading when it last stopped, plus the pulses since), what is left of
        its activation now running, its queued moves' steps."""
        base = self.pos[motor] + sum(s for _, m, s in self.queue if m == motor)
        if self.current and self.current.motor == motor:
            c = self.current
            base += c.steps - (c.done if c.steps > 0 else -c.done)
        return base

    def _refusal(self) -> int:
        """Why the board refuses to move now (an error code), or 0: a latched alarm, a
        stop, not homed -- in that order, as the firmware checks them."""
        if self.alarm:
            return P.E_ALARM
        if self.stopped:
            return P.E_STOPPED
        if not self.homed:
            return P.E_NOT_HOMED
        return 0

    def stop(self) -> int:
        """Emergency stop: the moving motor halts now, the queue is dropped."""
        if self.current:
            self.finish(P.DONE_STOPPED)
        self.flush_queue()
        self.stopped = True
        return P.OK

    def manual_mode(self, on: int) -> int:
        """Joystick mode: while an axis is deflected its motor moves (in activations of
        MANUAL_CHUNK steps, within the range); each manual move is reported (MANUAL)."""
        if not on:
            self.manual = False
            if self.current is None:
                self.report_manual()
            return P.OK
        refused = self._refusal()
        if refused:
            return refused
        if self.current or self.queue:
            return P.E_BAD
        self.manual, self.last_poll = True, self.machine.now()
        return P.OK

    def deflection(self, m: int) -> int:
        d = self.machine.adc[m] - 512
        return 0 if abs(d) <= DEADBAND else (1 if d > 0 else -1)

    def next_poll_time(self) -> float:
        return self.last_poll + MANUAL_POLL_S if self.manual and self.current is None \
            else math.inf

    def poll_joysticks(self) -> None:
        """Start a manual activation on the first deflected axis (one motor at a time);
        report the manual moves of the axes released."""
        self.last_poll = self.machine.now()
        self.report_manual()
        for m in range(P.MOTORS):
            d = self.deflection(m)
            if d and abs(self.pos[m] + d * MANUAL_CHUNK) <= HALF_RANGE:
                self.current = self.machine.begin_activation(0, m, d * MANUAL_CHUNK)
                return

    def report_manual(self) -> None:
        for m in range(P.MOTORS):
            if self.manual_steps[m] and not (self.manual and self.deflection(m)):
                enc = self.read_encoders()
                self.link.send("MANUAL", motor=m, steps=self.manual_steps[m],
                               **{f"enc{i}": UNREADABLE if e is None else e
                                  for i, e in enumerate(enc)})
                self.manual_steps[m] = 0

    def clear(self) -> int:
        if self.alarm and not self.rehomed:
            return P.E_NOT_HOMED
        self.alarm, self.stopped, self.rehomed = P.A_NONE, False, False
        return P.OK

    # ------------------------------------------------------------- motion
    def start_next(self) -> None:
        while not (self.current or not self.queue or self.alarm or self.stopped):
            act, motor, steps = self.queue.popleft()
            if steps:
                self.current = self.machine.begin_activation(act, motor, steps)
                return
            # at its target already: an activation of 0 steps, measured and reported now
            # (no pulse, and none for the machine to count), so every act gets its DONE
            self.current = Activation(act, motor, 0, step_times(0), self.machine.now())
            self.finish(P.DONE_OK)

    def next_step_time(self) -> float:
        c = self.current
        return math.inf if c is None else c.start + float(c.times[c.done])

    def step(self) -> None:
        c = self.current
        assert c is not None
        direction = 1 if c.steps > 0 else -1
        c.done += 1
        self.machine.pulse(c.motor, direction, turns=c.done > c.lost)
        self.pos[c.motor] += direction
        if c.done == c.fault_at:
            self.machine.fault_now()
            return
        if c.done == abs(c.steps):
            self.finish(P.DONE_OK)
            self.start_next()

    def finish(self, result: int) -> None:
        c = self.current
        assert c is not None
        self.current = None
        if c.act == 0:  # a manual activation: reported when its axis is released
            self.manual_steps[c.motor] += c.done if c.steps > 0 else -c.done
            enc = self.read_encoders()
            e = enc[c.motor]
            if e is None or abs(e - self.pos[c.motor]) > TOLERANCE:
                self.raise_alarm(P.A_CHECK_BITS if e is None else P.A_ENCODER_DISAGREES)
                self.manual = False
            else:
                self.pos[c.motor] = e  # as at the end of a queued activation
            if not self.manual or result != P.DONE_OK:
                self.manual = False
                self.report_manual()
            return
        self.last_act = c.act
        enc = self.read_encoders()
        if result == P.DONE_OK:
            if any(e is None for e in enc):
                result = P.DONE_ALARM
                self.raise_alarm(P.A_CHECK_BITS)
            elif abs(int(enc[c.motor] or 0) - self.pos[c.motor]) > TOLERANCE:
                result = P.DONE_ALARM
                self.raise_alarm(P.A_ENCODER_DISAGREES)
        e = enc[c.motor]
        if result != P.DONE_ALARM and e is not None:
            # where the motor is, for the next MOVE's steps and the next check: the
            # encoder, so steps lost within the tolerance are made up, never summed
            self.pos[c.motor] = e
        done = c.done if c.steps > 0 else -c.done
        self.link.send("DONE", act=c.act, result=result, steps=done,
                       **{f"enc{i}": UNREADABLE if e is None else e for i, e in enumerate(enc)})
        if result == P.DONE_ALARM:
            self.flush_queue()

    def raise_alarm(self, code: int) -> None:
        self.alarm, self.rehomed = code, False

    def flush_queue(self) -> None:
        enc = [UNREADABLE] * P.MOTORS
        while self.queue:
            act, _, _ = self.queue.popleft()
            self.link.send("DONE", act=act, result=P.DONE_CANCELLED, steps=0,
                           **{f"enc{i}": e for i, e in enumerate(enc)})


@dataclass
class Machine:
    """The simulated machine under the firmware: shafts, STEP pulse counters, encoders, the
    UART with its faults, the reset line. Counts here are the harness's, not the
    firmware's."""

    faults: Faults = Faults()
    seed: int = 0
    shaft: list[int] = field(default_factory=lambda: [0] * P.MOTORS)
    time: float = 0.0
    pulses: list[int] = field(default_factory=lambda: [0] * P.MOTORS)
    activations: list[int] = field(default_factory=lambda: [0] * P.MOTORS)
    total_activations: int = 0
    #: activations (all, and per motor) before this port opened: a fault's K counts
    #: from there (not kept in the state file)
    fault_base: list[int] = field(default_factory=lambda: [0] * (P.MOTORS + 1))
    executions: dict[int, int] = field(default_factory=dict)  # act id -> times started
    boots: int = 0
    host_killed: bool = False
    frozen: bool = False  # the freeze fault: the board answers nothing until power-cycled
    misread_next: set[int] = field(default_factory=set)
    adc: list[int] = field(default_factory=lambda: [512] * P.MOTORS)
    to_board: deque[tuple[float, bytes]] = field(default_factory=deque)
    to_host_q: deque[tuple[float, bytes]] = field(default_factory=deque)
    rng: np.random.Generator = field(init=False)
    firmware: Firmware = field(init=False)

    def __post_init__(self) -> None:
        self.rng = np.random.default_rng(self.seed)
        self.power_on()

    def power_cycle(self) -> None:
        """Off and on again, as a lab user does to a hung board: what was on the wire is
        lost, the firmware starts afresh (not homed), the shafts stay where they are."""
        self.frozen = False
        self.to_board.clear()
        self.to_host_q.clear()
        self.power_on()

    def power_on(self) -> None:
        self.boots += 1
        self.firmware = Firmware(self, self.boots)
        self.to_host(P.encode_frame(0, P.MSG["NOSESSION"].type,
                                    P.MSG["NOSESSION"].pack(boot=self.boots)))

    def now(self) -> float:
        return self.time

    # ------------------------------------------------------------- the UART
    def _wire(self, data: bytes, queue: deque[tuple[float, bytes]]) -> None:
        out = bytearray()
        for byte in data:
            r = self.rng.random() if (self.faults.uart_drop or self.faults.uart_corrupt) else 1.0
            if r < self.faults.uart_drop:
                continue
            if r < self.faults.uart_drop + self.faults.uart_corrupt:
                byte ^= 1 << int(self.rng.integers(8))
            out.append(byte)
        last = queue[-1][0] if queue else self.time
        queue.append((max(last, self.time) + len(data) * BYTE_TIME_S, bytes(out)))

    def to_host(self, data: bytes) -> None:
        self._wire(data, self.to_host_q)

    def from_host(self, data: bytes) -> None:
        self._wire(data, self.to_board)

    # ------------------------------------------------------------- the motors
    def begin_activation(self, act: int, motor: int, steps: int) -> Activation:
        self.activations[motor] += 1
        self.total_activations += 1
        self.executions[act] = self.executions.get(act, 0) + 1
        n = abs(steps)
        a = Activation(act, motor, steps, step_times(n), self.time)
        kth = self.activations[motor] - self.fault_base[motor]
        for m, k, lost in self.faults.lost_steps:
            if m == motor and k == kth:
                a.lost = lost
        for m, k in self.faults.encoder_misread:
            if m == motor and k == kth:
                self.misread_next.add(motor)
        if self.total_activations - self.fault_base[P.MOTORS] in (
                self.faults.reset, self.faults.host_kill, self.faults.freeze):
            a.fault_at = min(FAULT_AFTER_PULSES, n)
        return a

    def pulse(self, motor: int, direction: int, turns: bool) -> None:
        self.pulses[motor] += 1
        if turns:
            self.shaft[motor] += direction

    def read_encoder(self, motor: int) -> int:
        word = amt22.encode_word(amt22.counts_of_steps(self.shaft[motor]))
        if motor in self.misread_next:
            self.misread_next.discard(motor)
            word ^= 1 << 7
        return word

    def fault_now(self) -> None:
        k = self.total_activations - self.fault_base[P.MOTORS]
        if k == self.faults.reset:
            self.power_on()  # the reset line: the firmware starts again, shafts stay
        elif k == self.faults.freeze:
            self.frozen = True
        else:
            self.host_killed = True

    # ------------------------------------------------------------- time
    def run_until_host_data(self, until: float) -> bytes:
        """Advance to the first bytes reaching the host (returned) or to ``until``."""
        while not self.host_killed and not self.frozen:
            fw = self.firmware
            t_host = self.to_host_q[0][0] if self.to_host_q else math.inf
            t_board = self.to_board[0][0] if self.to_board else math.inf
            t_step = fw.next_step_time()
            t_resend = fw.link.resend_due
            t_poll = fw.next_poll_time()
            t = min(t_host, t_board, t_step, t_resend, t_poll)
            if t > until:
                break
            self.time = max(self.time, t)
            if t == t_host:
                return self.to_host_q.popleft()[1]
            if t == t_board:
                fw.receive(self.to_board.popleft()[1])
            elif t == t_step:
                fw.step()
            elif t == t_poll:
                fw.poll_joysticks()
            else:
                fw.link.poll()
        if self.frozen:  # a hung board: what the host sends is lost, nothing comes back
            self.to_board.clear()
            self.to_host_q.clear()
        self.time = max(self.time, until)
        return b""


STATE_FORMAT = "crplan-sim-board"
#: 2: every motor list has ``protocol.MOTORS`` = 8 entries (1: four).
STATE_VERSION = 2


def _hex(data: bytes | bytearray) -> str:
    return bytes(data).hex()


def state_of(machine: Machine) -> dict[str, Any]:
    """The machine and its firmware as the state file's JSON object (module docstring)."""
    fw, link = machine.firmware, machine.firmware.link
    c = fw.current
    return {
        "format": STATE_FORMAT, "version": STATE_VERSION,
        "machine": {
            "seed": machine.seed, "time": machine.time, "shaft": list(machine.shaft),
            "pulses": list(machine.pulses), "activations": list(machine.activations),
            "total_activations": machine.total_activations,
            "executions": {str(k): v for k, v in machine.executions.items()},
            "boots": machine.boots, "frozen": machine.frozen,
            "misread_next": sorted(machine.misread_next),
            "adc": list(machine.adc), "rng": machine.rng.bit_generator.state},
        "firmware": {
            "boot": fw.boot, "session": fw.session, "pos": list(fw.pos), "homed": fw.homed,
            "alarm": fw.alarm, "rehomed": fw.rehomed, "stopped": fw.stopped,
            "queue": [list(q) for q in fw.queue],
            "current": None if c is None else {
                "act": c.act, "motor": c.motor, "steps": c.steps, "start": c.start,
                "done": c.done, "lost": c.lost, "fault_at": c.fault_at},
            "last_act": fw.last_act, "manual": fw.manual,
            "manual_steps": list(fw.manual_steps), "last_poll": fw.last_poll,
            "link": {
                "next_seq": link.next_seq, "expected": link.expected,
                "unacked": [[q, _hex(f), t, r] for q, f, t, r in link.unacked],
                "pending": [_hex(b) for b in link.pending],
                "last_progress": link.last_progress, "timer": link.timer,
                "last_resend": link.last_resend, "resends": link.resends,
                "duplicates_dropped": link.duplicates_dropped, "rto": link.rto,
                "srtt": link.srtt, "rttvar": link.rttvar,
                "parser": {"buffer": _hex(link.parser.buffer),
                           "synced": link.parser.synced}}},
    }


class _Reader:
    """Typed reads from a decoded state file; any bad value is a ``ValueError`` naming
    its key."""

    def __init__(self, data: Any, where: str) -> None:
        if not isinstance(data, dict):
            raise ValueError(f"{where or 'the top level'} is not an object")
        self.data, self.where = data, where

    def _get(self, key: str) -> Any:
        if key not in self.data:
            raise ValueError(f"{self.where}{key} is missing")
        return self.data[key]

    def whole(self, key: str, lo: float = -math.inf, hi: float = math.inf) -> int:
        v = self._get(key)
        if isinstance(v, bool) or not isinstance(v, int) or not lo <= v <= hi:
            raise ValueError(f"{self.where}{key} = {v!r} is not a whole number in {lo}..{hi}")
        return v

    def number(self, key: str) -> float:
        v = self._get(key)
        if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
            raise ValueError(f"{self.where}{key} = {v!r} is not a finite number")
        return float(v)

    def flag(self, key: str) -> bool:
        v = self._get(key)
        if not isinstance(v, bool):
            raise ValueError(f"{self.where}{key} = {v!r} is not true or false")
        return v

    def ints(self, key: str, n: int | None = P.MOTORS) -> list[int]:
        v = self._get(key)
        if (not isinstance(v, list) or (n is not None and len(v) != n)
                or any(isinstance(x, bool) or not isinstance(x, int) for x in v)):
            raise ValueError(f"{self.where}{key} = {v!r} is not a list of "
                             f"{n if n is not None else 'any number of'} whole numbers")
        return list(v)

    def hex_bytes(self, value: Any, key: str) -> bytes:
        try:
            return bytes.fromhex(value)
        except (TypeError, ValueError):
            raise ValueError(f"{self.where}{key} = {value!r} is not hexadecimal") from None

    def sub(self, key: str) -> _Reader:
        return _Reader(self._get(key), f"{self.where}{key}.")

    def array(self, key: str) -> list[Any]:
        v = self._get(key)
        if not isinstance(v, list):
            raise ValueError(f"{self.where}{key} = {v!r} is not a list")
        return v


def machine_of(data: Any, faults: Faults) -> Machine:
    """The machine a state file's JSON describes (``ValueError`` naming the first bad
    value); ``faults``: this opening's."""
    top = _Reader(data, "")
    if top._get("format") != STATE_FORMAT:
        raise ValueError(f"format = {top.data.get('format')!r}, not {STATE_FORMAT!r}")
    if top._get("version") != STATE_VERSION:
        raise ValueError(f"version {top.data.get('version')!r}: this crplan reads version "
                         f"{STATE_VERSION}")
    m, f = top.sub("machine"), top.sub("firmware")
    machine = Machine(faults=faults, seed=m.whole("seed", 0))
    machine.time = m.number("time")
    machine.shaft = m.ints("shaft")
    machine.pulses = m.ints("pulses")
    machine.activations = m.ints("activations")
    machine.total_activations = m.whole("total_activations", 0)
    executions = m.sub("executions")
    for k in executions.data:
        if not k.isdigit():
            raise ValueError(f"machine.executions key {k!r} is not an activation id")
        machine.executions[int(k)] = executions.whole(k, 0)
    machine.boots = m.whole("boots", 1)
    # hung when its last host left: this opening finds it power-cycled (a state file
    # written before the freeze fault existed has no "frozen": never frozen)
    frozen = "frozen" in m.data and m.flag("frozen")
    machine.misread_next = {x for x in m.ints("misread_next", None) if 0 <= x < P.MOTORS}
    machine.adc = m.ints("adc")
    try:
        machine.rng.bit_generator.state = m._get("rng")
    except (TypeError, ValueError, KeyError) as exc:
        raise ValueError(f"machine.rng is not a PCG64 state ({exc})") from None
    fw = Firmware(machine, f.whole("boot", 0, 0xFFFF))
    session = f._get("session")
    fw.session = None if session is None else f.whole("session", 0, 0xFFFF)
    fw.pos = f.ints("pos")
    fw.homed, fw.rehomed = f.flag("homed"), f.flag("rehomed")
    fw.alarm = f.whole("alarm", 0, 255)
    fw.stopped, fw.manual = f.flag("stopped"), f.flag("manual")
    for item in f.array("queue"):
        q = _Reader({"item": item}, "firmware.queue.").ints("item", 3)
        fw.queue.append((q[0], q[1], q[2]))
    if f._get("current") is not None:
        c = f.sub("current")
        steps = c.whole("steps", -0xFFFF, 0xFFFF)
        fw.current = Activation(c.whole("act", 0, 0xFFFF), c.whole("motor", 0, P.MOTORS - 1),
                                steps, step_times(abs(steps)), c.number("start"),
                                c.whole("done", 0, abs(steps)), c.whole("lost", 0),
                                c.whole("fault_at", 0))
    fw.last_act = f.whole("last_act", 0, 0xFFFF)
    fw.manual_steps = f.ints("manual_steps")
    fw.last_poll = f.number("last_poll")
    link = f.sub("link")
    fw.link.next_seq, fw.link.expected = link.whole("next_seq", 0, 255), link.whole("expected",
                                                                                0, 255)
    for item in link.array("unacked"):
        if not isinstance(item, list) or len(item) != 4:
            raise ValueError(f"firmware.link.unacked item {item!r} is not [seq, hex, t, r]")
        u = _Reader(dict(zip(("seq", "frame", "sent", "resent"), item)),
                    "firmware.link.unacked.")
        fw.link.unacked.append((u.whole("seq", 0, 255), u.hex_bytes(item[1], "frame"),
                                u.number("sent"), u.flag("resent")))
    fw.link.pending.extend(link.hex_bytes(b, "pending") for b in link.array("pending"))
    fw.link.last_progress, fw.link.timer = link.number("last_progress"), link.number("timer")
    fw.link.last_resend = link.number("last_resend")
    fw.link.resends = link.whole("resends", 0)
    fw.link.duplicates_dropped = link.whole("duplicates_dropped", 0)
    fw.link.rto = link.number("rto")
    srtt = link._get("srtt")
    fw.link.srtt = None if srtt is None else link.number("srtt")
    fw.link.rttvar = link.number("rttvar")
    parser = link.sub("parser")
    fw.link.parser.buffer = bytearray(parser.hex_bytes(parser._get("buffer"), "buffer"))
    fw.link.parser.synced = parser.flag("synced")
    machine.firmware = fw
    machine.to_board.clear()
    machine.to_host_q.clear()
    if frozen:
        machine.power_cycle()
    return machine


def _check_state_path(path: Path, url: str) -> bool:
    """Whether ``path`` exists (a regular file); refuses anything else but absence."""
    try:
        mode = os.stat(path).st_mode
    except FileNotFoundError:
        return False
    except OSError as exc:
        raise HardwareError(f"port {url!r}: state file {path}: {exc.strerror}") from None
    if not stat.S_ISREG(mode):
        raise HardwareError(f"port {url!r}: state file {path} is {file_kind(mode)}: expected "
                            f"a regular file or a path that does not exist yet")
    return True


def load_state(path: Path, url: str, faults: Faults) -> Machine:
    """The machine in the state file ``path`` (a regular file), or one line saying why
    it is not a Python board's state."""
    try:
        with open(path, "rb") as f:
            raw = f.read(4 << 20)
        data = json.loads(raw.decode("utf-8"))
        return machine_of(data, faults)
    except OSError as exc:
        raise HardwareError(f"port {url!r}: state file {path}: {exc.strerror}") from None
    except (UnicodeDecodeError, json.JSONDecodeError):
        why = "empty" if not raw else "not JSON (truncated, or not a crplan board's state)"
    except (ValueError, TypeError, KeyError, OverflowError) as exc:
        why = str(exc)
    raise HardwareError(f"port {url!r}: state file {path} is not a Python board's state: "
                        f"{why}; expected JSON with format {STATE_FORMAT!r}, version "
                        f"{STATE_VERSION} (crplan.hardware.sim_board)")


def save_state(machine: Machine, path: Path, state: dict[str, Any] | None = None) -> None:
    """Write ``machine`` (``state``: its :func:`state_of`, if made already) to ``path``
    atomically: a temporary file in the same folder, fsync, ``os.replace``, fsync of the
    folder."""
    text = json.dumps(state_of(machine) if state is None else state, separators=(",", ":"))
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o644)
    try:
        with os.fdopen(fd, "w") as f:
            f.write(text)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    folder = os.open(path.parent, os.O_RDONLY)
    try:
        os.fsync(folder)
    finally:
        os.close(folder)


class SimPort:
    """A ``sim://`` port: the host's end of the simulated UART."""

    def __init__(self, machine: Machine, state: Path | None = None,
                 lock: int | None = None) -> None:
        self.machine = machine
        self.state = state
        self.lock = lock
        self.url = "sim://"
        self._saved: dict[str, Any] | None = None  # what the state file holds, less the clock

    @classmethod
    def open(cls, url: str, start: Sequence[int] | None = None) -> SimPort:
        """A port onto the machine ``url`` names (see the module docstring); ``start``:
        where the shafts are on a new machine (steps from straight up: the first motors'
        positions, the others at 0; :func:`~crplan.hardware.ports.start_positions`)."""
        board = parse_board_url(url)  # every value checked before anything is made
        if board.kind != "sim":
            raise PortURLError(f"port {url!r}: expected sim://...")
        state, seed, faults = board.state, board.seed, board.faults
        if board.start is not None:
            start = list(board.start)
        if start is not None:
            start = start_positions(start)
        lock = None
        if state is not None:
            if _check_state_path(state, url):
                load_state(state, url, faults)  # refused before the lock file is made
            lock = cls._lock(state, url)
        try:
            if state is not None and _check_state_path(state, url):
                machine = load_state(state, url, faults)  # again: now no one else writes it
            else:
                machine = Machine(faults=faults, seed=seed)
                if start is not None:
                    machine.shaft = list(start)
            machine.fault_base = [*machine.activations, machine.total_activations]
            port = cls(machine, state, lock)
            port.url = url
            port.save()  # a new board exists from now on; an unwritable folder fails here
        except BaseException:
            if lock is not None:
                os.close(lock)
            raise
        return port

    @staticmethod
    def _lock(state: Path, url: str) -> int:
        path = state.with_name(state.name + ".lock")
        try:
            fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
        except OSError as exc:
            raise HardwareError(f"port {url!r}: cannot create the lock file {path} "
                                f"({exc.strerror})") from None
        try:
            lock_exclusive(fd, url, f"state file {state}")
        except HardwareError:
            os.close(fd)
            raise
        return fd

    def write(self, data: bytes) -> None:
        self.machine.from_host(data)

    def read(self, timeout: float) -> bytes:
        data = self.machine.run_until_host_data(self.machine.time + timeout)
        if data or self.machine.host_killed:
            self.save()  # before the host can see (or miss, dying) what the board did
        if self.machine.host_killed:
            self.kill_host()
        return data

    def now(self) -> float:
        return self.machine.time

    def new_nonce(self) -> int:
        """Deterministic (a run is the same run every time), never the last session's."""
        last = self.machine.firmware.session or 0
        return (last * 31 + 7) % 0xFFFF + 1

    def harness_counts(self) -> dict[str, Any]:
        """STEP pulses, shafts, activations started per act id (the machine's own)."""
        m = self.machine
        return {"pulses": list(m.pulses), "shaft": list(m.shaft), "boots": m.boots,
                "activations": list(m.activations), "executions": dict(m.executions),
                "seconds": m.time}

    def joystick(self, axis: int, counts: int) -> None:
        """Hold joystick axis ``axis`` (0..7: board motor) at ``counts`` of the ADC
        (0..1023, 512 centred)."""
        self.machine.adc[axis] = int(counts)
        self.save()

    def kill_host(self) -> None:
        """The ``host-kill`` fault: this process dies as a SIGKILLed host would."""
        os.kill(os.getpid(), signal.SIGKILL)

    def save(self) -> None:
        """The board's state into its state file (atomically), if it has one and the
        board has changed since the last save (the clock alone is no change)."""
        if self.state is not None and self.lock is not None:
            state = state_of(self.machine)
            clock = state["machine"].pop("time")
            if state == self._saved:
                return
            self._saved = state
            try:
                save_state(self.machine, self.state, {**state, "machine": {
                    **state["machine"], "time": clock}})
            except OSError as exc:
                raise HardwareError(f"port {self.url!r}: cannot save the board's state to "
                                    f"{self.state} ({exc.strerror})") from None

    def close(self) -> None:
        try:
            self.save()
        finally:
            if self.lock is not None:
                os.close(self.lock)
                self.lock = None
