"""The host's driver of a board: a session over the reliable link, commands and their
replies, completion reports, status. It trusts no byte it has not checked (the parser's
CRC) and no report it has not matched to a command or an activation it sent.

Examples
--------
>>> from crplan.hardware.ports import open_port
>>> board = BoardDriver(open_port("sim://", start=[0, 70, 0, -140]))
>>> board.connect().home()
>>> board.status()["encoders"]
[0, 70, 0, -140]
>>> board.close()
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from crplan.hardware import protocol as P
from crplan.hardware.errors import BoardReset, HardwareError, LinkTimeout
from crplan.hardware.ports import Port

#: How long (in the port's clock) a command may wait for its reply.
REPLY_TIMEOUT_S = 5.0
POLL_S = 0.02


class BoardDriver:
    """One board on one port."""

    def __init__(self, port: Port, reply_timeout: float = REPLY_TIMEOUT_S) -> None:
        self.port = port
        self.reply_timeout = reply_timeout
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
        """Read what arrives within ``timeout`` (the port's clock) and resend if due."""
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
                                  f"{self.reply_timeout} s")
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
        name, v = self.reply(self.send("STATUS"))
        if name != "STATE":
            raise HardwareError(f"board answered STATUS with {name}")
        return {
            "moving": bool(v["flags"] & P.F_MOVING), "alarm": P.ALARMS.get(v["alarm"], "?")
            if v["alarm"] else None, "homed": bool(v["flags"] & P.F_HOMED),
            "stopped": bool(v["flags"] & P.F_STOPPED), "queue_free": v["free"],
            "boot": v["boot"], "last_act": v["last_act"],
            "positions": [v[f"pos{i}"] for i in range(P.MOTORS)],
            "encoders": [v[f"enc{i}"] for i in range(P.MOTORS)],
            "board_resends": v["resends"],
        }

    def wait_idle(self, timeout: float = 60.0) -> dict[str, Any]:
        """Status, once the board has nothing left to move."""
        deadline = self.port.now() + timeout
        while True:
            st = self.status()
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
