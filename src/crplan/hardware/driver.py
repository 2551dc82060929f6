"""The host's driver of a board: a session over the reliable link, commands and their
replies, completion reports, status. It trusts no byte it has not checked (the parser's
CRC) and no report it has not matched to a command or an activation it sent.

Every wait ends: a command's reply within ``reply_timeout``, and any wait (a reply, an
acknowledgement, the execution loop's pumping) with :class:`LinkStalled` once frames have
been in flight for ``stall_timeout`` without the board acknowledging anything new (a
frozen or vanished board; resending is not progress). An encoder the board could not
read (``UNREADABLE``) is an :class:`EncoderError`, never a position.

Examples
--------
>>> from crplan.hardware.ports import open_port
>>> board = BoardDriver(open_port("sim://", start=[0, 70, 0, -140]))
>>> board.connect().home()
>>> board.status()["encoders"]   # the motors not given start at 0
[0, 70, 0, -140, 0, 0, 0, 0]
>>> board.close()
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from crplan.hardware import protocol as P
from crplan.hardware.errors import (
    BoardReset,
    EncoderError,
    HardwareError,
    LinkStalled,
    LinkTimeout,
)
from crplan.hardware.ports import Port

#: How long (in the port's clock) a command may wait for its reply. On a line losing or
#: damaging 6 % of its bytes (the conformance tests' worst) replies took up to 5.8 s
#: (36 seeded runs of the Python board); a live line answers within milliseconds.
REPLY_TIMEOUT_S = 10.0
#: How long (the port's clock) frames may be in flight with nothing new acknowledged
#: before the board is taken for frozen or gone (on that 6 % line: up to 6.7 s).
STALL_TIMEOUT_S = 10.0
POLL_S = 0.02


def encoder_positions(values: dict[str, int], motors: int = P.MOTORS) -> list[int]:
    """The ``enc0``.. fields of a STATE, DONE or MANUAL report as positions (steps), or an
    :class:`EncoderError` naming every encoder the board could not read.

    >>> report = {f"enc{i}": e for i, e in enumerate([70, -3, 0, 350, 0, 0, -70, 140])}
    >>> encoder_positions(report)
    [70, -3, 0, 350, 0, 0, -70, 140]
    >>> encoder_positions({**report, "enc6": -32768})  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    crplan.hardware.errors.EncoderError: encoder of section 4 motor 1 (board motor 6) ...
    """
    out = [int(values[f"enc{i}"]) for i in range(motors)]
    bad = tuple(i for i, e in enumerate(out) if e == P.UNREADABLE)
    if bad:
        names = ", ".join(f"section {m // 2 + 1} motor {m % 2 + 1} (board motor {m})"
                          for m in bad)
        raise EncoderError(f"encoder{'s' if len(bad) > 1 else ''} of {names} unreadable "
                           f"(AMT22 check bits failed): {P.UNREADABLE} is an error, not a "
                           f"position", motors=bad)
    return out


class BoardDriver:
    """One board on one port."""

    def __init__(self, port: Port, reply_timeout: float = REPLY_TIMEOUT_S,
                 stall_timeout: float = STALL_TIMEOUT_S) -> None:
        self.port = port
        self.reply_timeout = reply_timeout
        self.stall_timeout = stall_timeout
        self.link = P.Link(port.write, port.now, self._deliver, self._control, adaptive=True)
        self.nonce: int | None = None
        self.boot: int | None = None
        self.queue_depth = 8
        self.in_session = False
        self.board_reset = False
        self.replies: dict[int, tuple[str, dict[str, int]]] = {}
        self.done: dict[int, dict[str, int]] = {}
        self.duplicates = 0
        self.manual: list[dict[str, int]] = []

    # ------------------------------------------------------------- link
    def _control(self, frame: P.Frame) -> None:
        name, values = P.decode(frame)
        if name == "HELLO" and values["nonce"] == self.nonce and not self.in_session:
            if values["version"] != P.PROTOCOL_VERSION or values["motors"] != P.MOTORS:
                raise HardwareError(f"board on {self.port.url!r} speaks protocol version "
                                    f"{values['version']} with {values['motors']} motors, "
                                    f"this host {P.PROTOCOL_VERSION} with {P.MOTORS}: flash "
                                    f"firmware/build/crplan.hex ('make firmware')")
            self.in_session = True
            self.boot = values["boot"]
            self.queue_depth = values["queue"]
            self.link.reset(send_seq=0, expected=frame.seq)
        elif name == "NOSESSION" and self.in_session:
            self.board_reset = True

    def _deliver(self, frame: P.Frame) -> None:
        name, values = P.decode(frame)
        if name in ("REPLY", "STATE"):
            self.replies[values["cmd"]] = (name, values)
        elif name == "DONE":
            if values["act"] in self.done:
                self.duplicates += 1
            self.done[values["act"]] = values
        elif name == "MANUAL":
            self.manual.append(values)

    def pump(self, timeout: float = POLL_S) -> None:
        """Read what arrives within ``timeout`` (the port's clock) and resend if due;
        :class:`LinkStalled` once the board has acknowledged nothing new for
        ``stall_timeout`` while frames are in flight."""
        data = self.port.read(timeout)
        if self.in_session:
            self.link.receive(data)
        else:
            for frame in self.link.parser.feed(data):
                if not P.MSG_BY_TYPE[frame.type].sequenced and frame.type != P.MSG["ACK"].type:
                    self._control(frame)
                    if self.in_session:  # what follows HELLO belongs to the session
                        rest = bytes(self.link.parser.buffer)
                        self.link.parser.buffer.clear()
                        self.link.receive(rest)
                        break
        self.link.poll()
        self.check_stall()

    def check_stall(self) -> None:
        """:class:`LinkStalled` if frames have waited ``stall_timeout`` for progress."""
        stalled = self.link.stalled_for() if self.in_session else 0.0
        if stalled > self.stall_timeout:
            raise LinkStalled(
                f"board on {self.port.url!r} acknowledged nothing for {stalled:.1f} s "
                f"({len(self.link.unacked)} frames in flight, {self.link.resends} resends "
                f"in all; at most {self.stall_timeout} s): it is frozen or gone")

    def wait_for(self, condition: Callable[[], bool], what: str,
                 timeout: float | None = None) -> None:
        deadline = self.port.now() + (self.reply_timeout if timeout is None else timeout)
        while not condition():
            if self.board_reset:
                raise BoardReset(f"board on {self.port.url!r} reset (boot {self.boot}) "
                                 f"while waiting for {what}")
            if self.port.now() > deadline:
                raise LinkTimeout(f"no {what} from the board on {self.port.url!r} within "
                                  f"{self.reply_timeout} s")
            self.pump()

    def connect(self) -> BoardDriver:
        """Open a session (resending CONNECT until the board's HELLO answers it)."""
        self.nonce = self.port.new_nonce()
        self.in_session = self.board_reset = False
        self.replies.clear()
        deadline = self.port.now() + self.reply_timeout
        while not self.in_session:
            if self.port.now() > deadline:
                raise LinkTimeout(f"no HELLO from the board on {self.port.url!r} within "
                                  f"{self.reply_timeout} s (a board flashed before protocol "
                                  f"version {P.PROTOCOL_VERSION} sends a HELLO this host "
                                  f"does not read: flash firmware/build/crplan.hex)")
            self.link.send_control("CONNECT", 0, nonce=self.nonce)
            sent = self.port.now()
            while not self.in_session and self.port.now() - sent < 4 * P.RESEND_TIMEOUT_S:
                self.pump()
        return self

    # ------------------------------------------------------------- commands
    def send(self, name: str, **values: int) -> int:
        """Queue a command; returns the sequence number its reply will carry."""
        seq = (self.link.next_seq + len(self.link.pending)) & 0xFF
        self.replies.pop(seq, None)
        self.link.send(name, **values)
        return seq

    def reply(self, seq: int) -> tuple[str, dict[str, int]]:
        self.wait_for(lambda: seq in self.replies, f"reply to command {seq}")
        return self.replies.pop(seq)

    def command(self, name: str, **values: int) -> int:
        """Send a command and wait for its REPLY; returns the reply code."""
        return self.reply(self.send(name, **values))[1]["code"]

    def checked(self, name: str, **values: int) -> None:
        code = self.command(name, **values)
        if code != P.OK:
            raise HardwareError(f"board refused {name} {values or ''}: "
                                f"{P.REPLY_CODES.get(code, code)}")

    def home(self) -> None:
        """Read the absolute encoders into the board's step counts."""
        self.checked("HOME")

    def stop(self) -> None:
        self.checked("STOP")

    def clear(self) -> None:
        """Clear a latched alarm (after :meth:`home`) or a stop."""
        self.checked("CLEAR")

    def status(self) -> dict[str, Any]:
        """The board's STATE; an :class:`EncoderError` (with the rest of the reading in its
        ``status``) if an encoder could not be read."""
        name, v = self.reply(self.send("STATUS"))
        if name != "STATE":
            raise HardwareError(f"board answered STATUS with {name}")
        status = {
            "moving": bool(v["flags"] & P.F_MOVING), "alarm": P.ALARMS.get(v["alarm"], "?")
            if v["alarm"] else None, "homed": bool(v["flags"] & P.F_HOMED),
            "stopped": bool(v["flags"] & P.F_STOPPED), "queue_free": v["free"],
            "boot": v["boot"], "last_act": v["last_act"],
            "positions": [v[f"pos{i}"] for i in range(P.MOTORS)],
            "encoders": [v[f"enc{i}"] for i in range(P.MOTORS)],
            "board_resends": v["resends"],
        }
        try:
            encoder_positions(v)
        except EncoderError as exc:
            exc.status = status
            raise
        return status

    def wait_idle(self, timeout: float = 60.0) -> dict[str, Any]:
        """Status, once the board has nothing left to move (an encoder unreadable while
        the board moves is read again; once it has stopped, an :class:`EncoderError`)."""
        deadline = self.port.now() + timeout
        while True:
            try:
                st = self.status()
            except EncoderError as exc:
                if not (exc.status and exc.status["moving"]) or self.port.now() > deadline:
                    raise
                st = exc.status
            if not st["moving"]:
                return st
            if self.port.now() > deadline:
                raise LinkTimeout(f"board on {self.port.url!r} still moving after {timeout} s")
            self.pump(0.05)

    def flush(self) -> None:
        """Wait until every frame sent has been acknowledged."""
        self.wait_for(lambda: self.link.idle, "acknowledgements")

    def close(self) -> None:
        self.port.close()
