"""The host <-> board protocol: one module, used by the host driver and the Python board
(the C firmware's ``firmware/protocol.c`` implements the same, byte for byte; its header
``firmware/protocol.h`` repeats the constants, and a test reads it to keep the two equal).

Frame format (the one place it is written down). A frame's *body*::

    offset  size  field
    0       1     LEN  = length of the body in bytes, MIN_BODY..MAX_BODY
    1       1     SEQ  = sequence number (data frames) or next expected SEQ (ACK)
    2       1     TYPE = message type (MESSAGES below)
    3       LEN-5 PAYLOAD, little-endian fields as in MESSAGES
    LEN-2   2     CRC  = CRC-16/CCITT-FALSE (poly 0x1021, init 0xFFFF) of bytes 0..LEN-3,
                         big-endian

goes on the wire COBS-encoded (Consistent Overhead Byte Stuffing, Cheshire and Baker
1999: no zero byte inside, one byte of overhead for bodies under 254 bytes) between two
``SYNC = 0x00`` delimiters::

    SYNC  COBS(body)  SYNC        (at most MAX_FRAME = 50 bytes)

SYNC never occurs inside a frame, so a frame ends where the next one begins: the parser
decodes only what lies between two delimiters. A frame cut short (its tail lost) ends at
the next frame's leading SYNC and is refused whole (its COBS blocks or its LEN do not
add up), the next frame is found intact, and no tail of one frame can form a frame with
the head of another (the old format resynchronised on any 0x7E, so they could).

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
- *Progress* (``Link.last_progress``) is the peer acknowledging a frame not acknowledged
  before; resending is not progress, so a peer that has stopped answering is seen as
  stalled (``Link.stalled_for``) however often its frames are resent.
- A frame with a bad COBS encoding, length, CRC, TYPE or payload size is never
  delivered (``FrameParser.rejected`` counts them).
- ``CONNECT(nonce)`` opens a session: the board resets its sequence numbers and answers
  ``HELLO(nonce, boot id)``. A board without a session (after power-up or a reset)
  answers any data frame with ``NOSESSION(boot id)``, so the host learns of a reset.

The board drives ``MOTORS`` = 8 motors (4 sections, two motors each); STATE, DONE and
MANUAL carry every motor's values, so their sizes, ``MAX_PAYLOAD`` with them, follow from
``MOTORS`` (protocol version 3; version 2 had 4 motors), and HELLO says how many motors
the board has, so a host built for another count refuses it in one line.

``MOVE(act, motor, target)`` carries the motor's absolute target, steps from straight up
(the encoders' frame; protocol version 4, a step count before): the board drives it from
where its last queued or running move of that motor ends, or, with none, from where the encoder put
it at the end of its last activation (or at HOME), so steps lost within the tolerance are
made up, and a MOVE sent twice cannot drive twice the distance. ``|target| >
HALF_RANGE`` is refused (``E_RANGE``); a target the motor is at already is an activation
of 0 steps, reported DONE at once.

Shared with the firmware: ``POSITION_TOLERANCE_STEPS`` (how far an encoder may be from
the commanded position before the board latches an alarm) and ``UNREADABLE`` (the
encoder value a board sends when an AMT22 word fails its check bits: an error, never a
position).

Examples
--------
>>> frame = encode_frame(5, MSG["MOVE"].type, MSG["MOVE"].pack(act=7, motor=1, target=-70))
>>> frame.hex(" ")
'00 05 0a 05 12 07 06 01 ba ff f7 f3 00'
>>> parser = FrameParser()
>>> [(f.seq, MSG_BY_TYPE[f.type].name, MSG_BY_TYPE[f.type].unpack(f.payload))
...  for f in parser.feed(b"\\x42" + frame)]
[(5, 'MOVE', {'act': 7, 'motor': 1, 'target': -70})]
"""

from __future__ import annotations

import struct
from collections import deque
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from typing import Any

from crplan.hardware.errors import ProtocolError

#: The frame delimiter: never inside a frame (COBS), so frames cannot splice.
SYNC = 0x00
MIN_BODY = 5  # LEN, SEQ, TYPE, CRC
#: Motors on the board: section k's motor m is board motor 2 * (k - 1) + (m - 1). A robot
#: of n sections uses board motors 0..2n-1; the others stay where they were homed.
MOTORS = 8
#: The largest payload, a STATE's: 10 bytes and, per motor, its count and its encoder.
MAX_PAYLOAD = 10 + 4 * MOTORS
MAX_BODY = MIN_BODY + MAX_PAYLOAD
#: COBS(body) is one byte longer than the body (bodies under 254 bytes).
MAX_ENCODED = MAX_BODY + 1
#: A frame on the wire: SYNC, COBS(body), SYNC.
MAX_FRAME = MAX_ENCODED + 2
#: Unacknowledged frames a sender may have in flight (the board buffers 4 frames).
WINDOW = 4
#: Without progress for this long, a sender resends its unacknowledged frames: the host
#: after 50 ms; the board waits longer (a host writing to its store may be slow to ACK).
RESEND_TIMEOUT_S = 0.05
BOARD_RESEND_TIMEOUT_S = 0.2
#: An encoder may read this many steps from the commanded position (either way) before
#: the board latches ``A_ENCODER_DISAGREES``; lost steps within it are not an alarm, so
#: the host must take the encoders' reading, not the commanded one (the firmware's
#: ``POSITION_TOLERANCE_STEPS`` in ``firmware/protocol.h``: a test keeps them equal).
POSITION_TOLERANCE_STEPS = 2
#: The encoder value a board reports for an AMT22 word whose check bits fail (and for
#: the encoders of a cancelled activation): an error, never a position.
UNREADABLE = -32768
ENCODER_UNREADABLE = UNREADABLE  # the name the executor uses
#: Steps either side of straight up a motor may be driven to.
HALF_RANGE = 350

_CRC_TABLE = []
for _byte in range(256):
    _crc = _byte << 8
    for _ in range(8):
        _crc = ((_crc << 1) ^ 0x1021) if _crc & 0x8000 else _crc << 1
    _CRC_TABLE.append(_crc & 0xFFFF)
del _byte, _crc


def crc16(data: bytes | bytearray | memoryview, crc: int = 0xFFFF) -> int:
    """CRC-16/CCITT-FALSE (Klipper's and XMODEM's polynomial 0x1021, initial 0xFFFF).

    >>> hex(crc16(b"123456789"))
    '0x29b1'
    """
    table = _CRC_TABLE
    for byte in bytes(data):
        crc = ((crc << 8) & 0xFFFF) ^ table[(crc >> 8) ^ byte]
    return crc


def cobs_encode(data: bytes) -> bytes:
    """``data`` without zero bytes: each zero replaced by the distance to the next one,
    a leading code byte, a code of 0xFF for a block of 254 non-zero bytes.

    >>> cobs_encode(bytes([0x11, 0x00, 0x22])).hex(" ")
    '02 11 02 22'
    """
    out = bytearray(b"\x00")
    code_at, code = 0, 1
    for byte in data:
        if byte:
            out.append(byte)
            code += 1
        if not byte or code == 0xFF:
            out[code_at] = code
            code_at, code = len(out), 1
            out.append(0)
    out[code_at] = code
    return bytes(out)


def cobs_decode(data: bytes) -> bytes | None:
    """The bytes ``cobs_encode`` made ``data`` of, or ``None`` where ``data`` is not a
    whole COBS encoding (a zero inside, a block running past its end).

    >>> cobs_decode(bytes([0x02, 0x11, 0x02, 0x22])).hex(" ")
    '11 00 22'
    >>> cobs_decode(bytes([0x02, 0x11, 0x03, 0x22])) is None   # cut short
    True
    """
    out = bytearray()
    i, n = 0, len(data)
    while i < n:
        code = data[i]
        if code == 0 or i + code > n or 0 in data[i + 1:i + code]:
            return None
        out += data[i + 1:i + code]
        i += code
        if code < 0xFF and i < n:
            out.append(0)
    return bytes(out)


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

    @property
    def size(self) -> int:
        """Payload bytes (every message has a fixed size)."""
        return struct.calcsize(self.format)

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
#: straight up (``enc*``: as the encoders read them; ``pos*``: the board's counts, its
#: encoder's at HOME and at the end of its last activation, plus the steps sent since).
MESSAGES: tuple[Message, ...] = (
    Message(0x00, "ACK", sequenced=False),
    Message(0x01, "CONNECT", (("nonce", "H"),), sequenced=False),
    Message(0x10, "STATUS"),
    Message(0x11, "HOME"),
    Message(0x12, "MOVE", (("act", "H"), ("motor", "B"), ("target", "h"))),
    Message(0x13, "STOP"),
    Message(0x14, "CLEAR"),
    Message(0x15, "MANUAL_MODE", (("on", "B"),)),
    Message(0x02, "HELLO", (("nonce", "H"), ("boot", "H"), ("version", "B"),
                            ("window", "B"), ("queue", "B"), ("motors", "B")),
            sequenced=False),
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
#: 4: MOVE carries the motor's absolute target (3: its steps; 8 motors, HELLO saying how
#: many since 3; 2: 4 motors; COBS framing between 0x00 delimiters since 2; 1: frames
#: started by 0x7E).
PROTOCOL_VERSION = 4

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
    """The bytes of one frame on the wire (see the module docstring)."""
    if len(payload) > MAX_PAYLOAD:
        raise ProtocolError(f"payload of {len(payload)} bytes: at most {MAX_PAYLOAD}")
    body = bytes((MIN_BODY + len(payload), seq & 0xFF, type_ & 0xFF)) + payload
    body += crc16(body).to_bytes(2, "big")
    return bytes((SYNC,)) + cobs_encode(body) + bytes((SYNC,))


@dataclass(frozen=True)
class Frame:
    seq: int
    type: int
    payload: bytes

    @property
    def message(self) -> Message | None:
        return MSG_BY_TYPE.get(self.type)


def decode_body(encoded: bytes) -> Frame | None:
    """The frame whose COBS encoding lies between two delimiters, or ``None`` if it is
    not one: not COBS, LEN not its length, CRC, TYPE or payload size wrong."""
    if not MIN_BODY < len(encoded) <= MAX_ENCODED:
        return None
    body = cobs_decode(encoded)
    if body is None or len(body) < MIN_BODY or body[0] != len(body):
        return None
    if crc16(body[:-2]) != int.from_bytes(body[-2:], "big"):
        return None
    msg = MSG_BY_TYPE.get(body[2])
    if msg is None or len(body) - MIN_BODY != msg.size:
        return None
    return Frame(body[1], body[2], body[3:-2])


@dataclass
class FrameParser:
    """Bytes in, checked frames out. Only what lies between two SYNC bytes is decoded (the
    bytes before the first SYNC seen may be a frame's tail, and are dropped); a frame is
    returned only if :func:`decode_body` accepts it. After a frame is yielded, ``buffer``
    holds exactly the bytes not yet parsed."""

    buffer: bytearray = field(default_factory=bytearray)
    rejected: int = 0  # stretches between delimiters that were not a good frame
    synced: bool = False  # a SYNC seen: ``buffer`` starts after a delimiter

    def feed(self, data: bytes) -> Iterator[Frame]:
        self.buffer += data
        buf = self.buffer
        while True:
            end = buf.find(SYNC)
            if end < 0:
                if not self.synced:
                    buf.clear()
                elif len(buf) > MAX_ENCODED:  # no frame is this long: wait for a SYNC
                    self.rejected += 1
                    self.synced = False
                    buf.clear()
                return
            chunk = bytes(buf[:end])
            del buf[:end + 1]
            was_synced, self.synced = self.synced, True
            if not was_synced or not chunk:
                continue
            frame = decode_body(chunk)
            if frame is None:
                self.rejected += 1
                continue
            yield frame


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
    #: when the peer last acknowledged a frame not acknowledged before (or the link began
    #: to wait: a session started, a frame sent with nothing in flight); resends never
    #: move it, so ``stalled_for`` grows while a frozen peer is resent to
    last_progress: float = 0.0
    #: when the retransmission timer was last started (progress, or a resend)
    timer: float = 0.0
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
        self.last_progress = self.timer = self.clock()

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
                self.last_progress = self.timer = now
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
            self.last_progress = self.timer = now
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
        return self.timer + self.rto if self.unacked else float("inf")

    def stalled_for(self) -> float:
        """How long frames have been in flight without any progress (0 when none are):
        what a stall detector reads."""
        return self.clock() - self.last_progress if self.unacked else 0.0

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
        self.last_resend = self.timer = now  # not progress: nothing new got through
        for i, (seq, frame, sent, _) in enumerate(self.unacked):
            self.unacked[i] = (seq, frame, sent, True)
            self.resends += 1
            self.write(frame)


def decode(frame: Frame) -> tuple[str, dict[str, Any]]:
    """A checked frame's message name and fields."""
    msg = MSG_BY_TYPE[frame.type]
    return msg.name, msg.unpack(frame.payload)
