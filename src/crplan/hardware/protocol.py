"""The host <-> board protocol: one module, used by the host driver and the Python board
(the C firmware's ``firmware/protocol.c`` implements the same, byte for byte).

Frame format (the one place it is written down)::

    offset  size  field
    0       1     SYNC = 0x7E
    1       1     LEN  = length of the whole frame in bytes, 6..MAX_FRAME
    2       1     SEQ  = sequence number (data frames) or next expected SEQ (ACK)
    3       1     TYPE = message type (MESSAGES below)
    4       LEN-6 PAYLOAD, little-endian fields as in MESSAGES
    LEN-2   2     CRC  = CRC-16/CCITT-FALSE (poly 0x1021, init 0xFFFF) of bytes 1..LEN-3,
                         big-endian

Reliability (Klipper's sequence numbers and CRC16; go-back-N with a window):

- Every frame except ``ACK``, ``CONNECT``, ``HELLO`` and ``NOSESSION`` is a *data frame*:
  it carries the sender's next sequence number (mod 256) and is delivered to the
  receiver's application exactly once, in order.
- The receiver answers every data frame with ``ACK(SEQ = next expected)``; a frame out of
  order (a gap, or a duplicate of one already delivered) is dropped and answered the same
  way, which tells the sender where to resume.
- A sender keeps at most ``WINDOW`` unacknowledged frames (sized to the board's receive
  buffer: ``WINDOW * MAX_FRAME`` bytes), resends them all from the oldest when an ACK
  does not advance or when its retransmission timeout passes without progress. The
  host's timeout adapts to the measured round trip as TCP's and Klipper's do (RFC 6298:
  ``srtt + 4 rttvar``, never below ``RESEND_TIMEOUT_S``, doubled after each timeout
  until the next ACK that advances, at most 1 s, round trips of resent frames not
  sampled); the board's is fixed.
- A frame with a bad CRC or length is never delivered: the parser drops its SYNC byte and
  looks for the next one (a frame starting inside a damaged one is still found).
- ``CONNECT(nonce)`` opens a session: the board resets its sequence numbers and answers
  ``HELLO(nonce, boot id)``. A board without a session (after power-up or a reset)
  answers any data frame with ``NOSESSION(boot id)``, so the host learns of a reset.

Examples
--------
>>> frame = encode_frame(5, MSG["MOVE"].type, MSG["MOVE"].pack(act=7, motor=1, steps=-70))
>>> frame.hex(" ")
'7e 0b 05 12 07 00 01 ba ff b0 20'
>>> parser = FrameParser()
>>> [(f.seq, MSG_BY_TYPE[f.type].name, MSG_BY_TYPE[f.type].unpack(f.payload))
...  for f in parser.feed(b"\\x00" + frame)]
[(5, 'MOVE', {'act': 7, 'motor': 1, 'steps': -70})]
"""

from __future__ import annotations

import struct
from collections import deque
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from typing import Any

from crplan.hardware.errors import ProtocolError

SYNC = 0x7E
HEADER = 4  # SYNC, LEN, SEQ, TYPE
MIN_FRAME = HEADER + 2
MAX_PAYLOAD = 32
MAX_FRAME = MIN_FRAME + MAX_PAYLOAD
#: Unacknowledged frames a sender may have in flight (the board buffers 4 frames).
WINDOW = 4
#: Without progress for this long, a sender resends its unacknowledged frames: the host
#: after 50 ms; the board waits longer (a host writing to its store may be slow to ACK).
RESEND_TIMEOUT_S = 0.05
BOARD_RESEND_TIMEOUT_S = 0.2
#: Motors on the board: section k's motor m is board motor 2 * (k - 1) + (m - 1).
MOTORS = 4
#: Steps an encoder may differ from the board's count at the end of an activation and it
#: still count as done (beyond: alarm ENCODER_DISAGREES): firmware/main.c's TOLERANCE.
POSITION_TOLERANCE_STEPS = 2
#: An encoder value that is a read error (the AMT22's check bits failed), not a position.
ENCODER_UNREADABLE = -32768


def crc16(data: bytes | bytearray | memoryview, crc: int = 0xFFFF) -> int:
    """CRC-16/CCITT-FALSE (Klipper's and XMODEM's polynomial 0x1021, initial 0xFFFF).

    >>> hex(crc16(b"123456789"))
    '0x29b1'
    """
    for byte in bytes(data):
        crc ^= byte << 8
        for _ in range(8):
            crc = ((crc << 1) ^ 0x1021) if crc & 0x8000 else crc << 1
            crc &= 0xFFFF
    return crc


@dataclass(frozen=True)
class Message:
    """One message type: its TYPE byte, name, payload fields and their struct codes."""

    type: int
    name: str
    fields: tuple[tuple[str, str], ...] = ()
    sequenced: bool = True

    @property
    def format(self) -> str:
        return "<" + "".join(code for _, code in self.fields)

    def pack(self, **values: int) -> bytes:
        try:
            return struct.pack(self.format, *(int(values[name]) for name, _ in self.fields))
        except (KeyError, struct.error) as exc:
            raise ProtocolError(f"{self.name} payload {values!r}: expected fields "
                                f"{[n for n, _ in self.fields]} in range ({exc})") from None

    def unpack(self, payload: bytes) -> dict[str, int]:
        if len(payload) != struct.calcsize(self.format):
            raise ProtocolError(f"{self.name} payload of {len(payload)} bytes: expected "
                                f"{struct.calcsize(self.format)}")
        values = struct.unpack(self.format, payload)
        return {name: v for (name, _), v in zip(self.fields, values)}


_POSITIONS = tuple((f"enc{i}", "h") for i in range(MOTORS))
_COMMANDED = tuple((f"pos{i}", "h") for i in range(MOTORS))

#: Every message; host -> board first, then board -> host. Motor positions in steps from
#: straight up (``enc*``: as the encoders read them; ``pos*``: the board's step counts).
MESSAGES: tuple[Message, ...] = (
    Message(0x00, "ACK", sequenced=False),
    Message(0x01, "CONNECT", (("nonce", "H"),), sequenced=False),
    Message(0x10, "STATUS"),
    Message(0x11, "HOME"),
    Message(0x12, "MOVE", (("act", "H"), ("motor", "B"), ("steps", "h"))),
    Message(0x13, "STOP"),
    Message(0x14, "CLEAR"),
    Message(0x15, "MANUAL_MODE", (("on", "B"),)),
    Message(0x02, "HELLO", (("nonce", "H"), ("boot", "H"), ("version", "B"),
                            ("window", "B"), ("queue", "B")), sequenced=False),
    Message(0x03, "NOSESSION", (("boot", "H"),), sequenced=False),
    Message(0x20, "REPLY", (("cmd", "B"), ("code", "B"))),
    Message(0x21, "STATE", (("cmd", "B"), ("flags", "B"), ("alarm", "B"), ("free", "B"),
                            ("boot", "H"), ("last_act", "H"), *_COMMANDED, *_POSITIONS,
                            ("resends", "H"))),
    Message(0x22, "DONE", (("act", "H"), ("result", "B"), ("steps", "h"), *_POSITIONS)),
    Message(0x23, "MANUAL", (("motor", "B"), ("steps", "h"), *_POSITIONS)),
)
MSG: dict[str, Message] = {m.name: m for m in MESSAGES}
MSG_BY_TYPE: dict[int, Message] = {m.type: m for m in MESSAGES}
PROTOCOL_VERSION = 1

# REPLY codes
OK, E_ALARM, E_RANGE, E_BAD, E_QUEUE_FULL, E_NOT_HOMED, E_STOPPED = range(7)
REPLY_CODES = {OK: "ok", E_ALARM: "alarm latched", E_RANGE: "beyond +-350 steps",
               E_BAD: "bad command", E_QUEUE_FULL: "queue full",
               E_NOT_HOMED: "not homed", E_STOPPED: "stopped"}
# DONE results
DONE_OK, DONE_ALARM, DONE_STOPPED, DONE_CANCELLED, DONE_RANGE = range(5)
DONE_RESULTS = {DONE_OK: "done", DONE_ALARM: "alarm", DONE_STOPPED: "stopped",
                DONE_CANCELLED: "cancelled", DONE_RANGE: "refused (range)"}
# STATE flags
F_MOVING, F_ALARM, F_HOMED, F_STOPPED, F_MANUAL = 1, 2, 4, 8, 16
# alarm codes
A_NONE, A_ENCODER_DISAGREES, A_CHECK_BITS = 0, 1, 2
ALARMS = {A_NONE: "none", A_ENCODER_DISAGREES: "encoder disagrees with commanded position",
          A_CHECK_BITS: "encoder check bits failed"}


def encode_frame(seq: int, type_: int, payload: bytes = b"") -> bytes:
    """The bytes of one frame (see the module docstring)."""
    if len(payload) > MAX_PAYLOAD:
        raise ProtocolError(f"payload of {len(payload)} bytes: at most {MAX_PAYLOAD}")
    body = bytes((MIN_FRAME + len(payload), seq & 0xFF, type_ & 0xFF)) + payload
    return bytes((SYNC,)) + body + crc16(body).to_bytes(2, "big")


@dataclass(frozen=True)
class Frame:
    seq: int
    type: int
    payload: bytes

    @property
    def message(self) -> Message | None:
        return MSG_BY_TYPE.get(self.type)


@dataclass
class FrameParser:
    """Bytes in, checked frames out. A frame is returned only if its length is in range,
    its CRC matches and its TYPE is known; anything else is skipped byte by byte."""

    buffer: bytearray = field(default_factory=bytearray)
    rejected: int = 0  # SYNC bytes that did not start a good frame

    def feed(self, data: bytes) -> Iterator[Frame]:
        self.buffer += data
        buf = self.buffer
        while True:
            start = buf.find(SYNC)
            if start < 0:
                buf.clear()
                return
            del buf[:start]
            if len(buf) < 2:
                return
            length = buf[1]
            if not MIN_FRAME <= length <= MAX_FRAME:
                self._skip()
                continue
            if len(buf) < length:
                return
            frame = bytes(buf[:length])
            if (crc16(frame[1:-2]) != int.from_bytes(frame[-2:], "big")
                    or frame[3] not in MSG_BY_TYPE):
                self._skip()
                continue
            del buf[:length]
            yield Frame(frame[2], frame[3], frame[4:-2])

    def _skip(self) -> None:
        self.rejected += 1
        del self.buffer[:1]


def seq_before(a: int, b: int) -> bool:
    """Whether sequence number ``a`` comes before ``b`` (mod 256, window < 128)."""
    return 0 < ((b - a) & 0xFF) < 128


@dataclass
class Link:
    """One side of the reliable link: a sender with a window and a receiver in order.

    ``write`` sends bytes; ``clock`` tells the time in seconds (the port's: real, or the
    simulation's). Delivered data frames go to ``deliver``; unsequenced frames (HELLO,
    NOSESSION, CONNECT) to ``control``.
    """

    write: Callable[[bytes], None]
    clock: Callable[[], float]
    deliver: Callable[[Frame], None]
    control: Callable[[Frame], None]
    window: int = WINDOW
    resend_timeout: float = RESEND_TIMEOUT_S
    adaptive: bool = False
    next_seq: int = 0
    expected: int = 0
    # (seq, frame, first sent, resent since)
    unacked: deque[tuple[int, bytes, float, bool]] = field(default_factory=deque)
    pending: deque[bytes] = field(default_factory=deque)  # waiting for room in the window
    last_progress: float = 0.0
    last_resend: float = -1.0
    resends: int = 0
    duplicates_dropped: int = 0
    rto: float = RESEND_TIMEOUT_S
    srtt: float | None = None
    rttvar: float = 0.0
    parser: FrameParser = field(default_factory=FrameParser)

    def __post_init__(self) -> None:
        self.rto = self.resend_timeout

    def reset(self, send_seq: int = 0, expected: int = 0) -> None:
        """Start a session: sequence numbers as given, nothing in flight."""
        self.next_seq, self.expected = send_seq & 0xFF, expected & 0xFF
        self.unacked.clear()
        self.pending.clear()
        self.last_progress = self.clock()

    def send(self, name: str, **values: int) -> None:
        """Queue a data frame; it goes out when the window has room."""
        msg = MSG[name]
        if not msg.sequenced:
            raise ProtocolError(f"{name} is not a data frame: use send_control")
        self.pending.append(bytes((msg.type,)) + msg.pack(**values))
        self._fill()

    def send_control(self, name: str, seq: int = 0, **values: int) -> None:
        msg = MSG[name]
        self.write(encode_frame(seq, msg.type, msg.pack(**values)))

    def _fill(self) -> None:
        while self.pending and len(self.unacked) < self.window:
            body = self.pending.popleft()
            frame = encode_frame(self.next_seq, body[0], body[1:])
            now = self.clock()
            if not self.unacked:
                self.last_progress = now
            self.unacked.append((self.next_seq, frame, now, False))
            self.next_seq = (self.next_seq + 1) & 0xFF
            self.write(frame)

    @property
    def idle(self) -> bool:
        """Nothing waiting and nothing unacknowledged."""
        return not self.unacked and not self.pending

    def receive(self, data: bytes) -> None:
        for frame in self.parser.feed(data):
            self._on_frame(frame)

    def _on_frame(self, frame: Frame) -> None:
        msg = MSG_BY_TYPE[frame.type]
        if msg.name == "ACK":
            self._on_ack(frame.seq)
        elif not msg.sequenced:
            self.control(frame)
        elif frame.seq == self.expected:
            self.expected = (self.expected + 1) & 0xFF
            self.send_control("ACK", self.expected)
            self.deliver(frame)
        else:
            self.duplicates_dropped += 1
            self.send_control("ACK", self.expected)

    def _on_ack(self, ack: int) -> None:
        advanced = False
        now = self.clock()
        while self.unacked and seq_before(self.unacked[0][0], ack):
            _, _, sent, resent = self.unacked.popleft()
            advanced = True
            if self.adaptive and not resent:
                self._sample(now - sent)
        if advanced:
            self.last_progress = now
            if self.adaptive:  # progress ends the back-off
                self.rto = self._base_rto()
            self._fill()
        elif self.unacked and ack == self.unacked[0][0]:
            self._resend(rate_limited=True)  # the receiver asks for this frame again

    def _sample(self, rtt: float) -> None:
        """One round trip measured (RFC 6298's smoothing)."""
        if self.srtt is None:
            self.srtt, self.rttvar = rtt, rtt / 2
        else:
            self.rttvar = 0.75 * self.rttvar + 0.25 * abs(self.srtt - rtt)
            self.srtt = 0.875 * self.srtt + 0.125 * rtt
        self.rto = self._base_rto()

    def _base_rto(self) -> float:
        if self.srtt is None:
            return self.resend_timeout
        return min(max(self.resend_timeout, self.srtt + 4 * self.rttvar), 1.0)

    @property
    def resend_due(self) -> float:
        """When the unacknowledged frames will be resent if nothing arrives."""
        return self.last_progress + self.rto if self.unacked else float("inf")

    def poll(self) -> None:
        """Resend what has waited too long; call whenever time has passed."""
        if self.unacked and self.clock() >= self.resend_due:
            self._resend(rate_limited=False)

    def _resend(self, rate_limited: bool) -> None:
        now = self.clock()
        if rate_limited and now - self.last_resend < self.rto / 4:
            return
        if self.adaptive and not rate_limited:
            self.rto = min(self.rto * 2, 1.0)  # back off until an ACK gets through
        self.last_resend = self.last_progress = now
        for i, (seq, frame, sent, _) in enumerate(self.unacked):
            self.unacked[i] = (seq, frame, sent, True)
            self.resends += 1
            self.write(frame)


def decode(frame: Frame) -> tuple[str, dict[str, Any]]:
    """A checked frame's message name and fields."""
    msg = MSG_BY_TYPE[frame.type]
    return msg.name, msg.unpack(frame.payload)
