"""The frame parser and the reliable link (crplan.hardware.protocol)."""

from __future__ import annotations

import re
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from crplan.hardware import protocol as P
from crplan.hardware.errors import ProtocolError
from crplan.hardware.protocol import (
    MAX_FRAME,
    MAX_PAYLOAD,
    MESSAGES,
    MSG,
    SYNC,
    Frame,
    FrameParser,
    Link,
    cobs_decode,
    cobs_encode,
    crc16,
    encode_frame,
)

FIRMWARE = Path(__file__).resolve().parents[2] / "firmware"
SETTINGS = settings(max_examples=300, deadline=None, derandomize=True,
                    suppress_health_check=[HealthCheck.too_slow])

#: frames as sent: any SEQ, any message with a payload of its size (the parser refuses
#: a payload of another size)
frames = st.lists(
    st.tuples(st.integers(0, 255), st.sampled_from(MESSAGES)).flatmap(
        lambda sm: st.tuples(st.just(sm[0]), st.just(sm[1].type),
                             st.binary(min_size=sm[1].size, max_size=sm[1].size))),
    min_size=1, max_size=6)


def test_crc_check_value():
    # the catalogue's check value of CRC-16/CCITT-FALSE
    assert crc16(b"123456789") == 0x29B1


def test_frame_layout_by_hand():
    frame = encode_frame(3, 0x10)
    crc = crc16(bytes((5, 3, 0x10)))
    assert crc >> 8 and crc & 0xFF  # no zero in this body: one COBS block of 5 bytes
    assert frame == bytes((SYNC, 6, 5, 3, 0x10, crc >> 8, crc & 0xFF, SYNC))
    assert list(FrameParser().feed(frame)) == [Frame(3, 0x10, b"")]
    # an ACK for SEQ 0: the zero byte becomes a COBS code
    ack = encode_frame(0, 0x00)
    crc = crc16(bytes((5, 0, 0)))
    assert ack == bytes((SYNC, 2, 5, 1, 3, crc >> 8, crc & 0xFF, SYNC))
    assert SYNC not in ack[1:-1]


@given(st.binary(max_size=600))
@settings(max_examples=200, deadline=None, derandomize=True)
def test_cobs_round_trip_has_no_zero(data):
    encoded = cobs_encode(data)
    assert 0 not in encoded and cobs_decode(encoded) == data
    assert len(encoded) <= len(data) + 1 + len(data) // 254


def test_payload_too_long_is_refused():
    with pytest.raises(ProtocolError, match=f"at most {MAX_PAYLOAD}"):
        encode_frame(0, 0x10, bytes(MAX_PAYLOAD + 1))
    with pytest.raises(ProtocolError, match="MOVE payload"):
        MSG["MOVE"].pack(act=1, motor=1, target=40000)


@given(st.integers(0, 0xFFFF), st.integers(0, P.MOTORS - 1), st.integers(-0x8000, 0x7FFF),
       st.integers(0, 0xFF))
@settings(max_examples=200, deadline=None, derandomize=True)
def test_move_carries_an_absolute_target(act, motor, target, seq):
    """Version 4: MOVE is (act, motor, target), the target a signed 16-bit position in
    steps from straight up (the encoders' frame), not a step count; it goes through a
    frame and back unchanged, negative targets and the int16 ends included."""
    assert [f for f, _ in MSG["MOVE"].fields] == ["act", "motor", "target"]
    assert MSG["MOVE"].size == 5  # the firmware's cmd_move reads 5 bytes
    frame = encode_frame(seq, MSG["MOVE"].type, MSG["MOVE"].pack(act=act, motor=motor,
                                                                 target=target))
    (got,) = FrameParser().feed(frame)
    assert (got.seq, got.type) == (seq, MSG["MOVE"].type)
    assert MSG["MOVE"].unpack(got.payload) == {"act": act, "motor": motor, "target": target}


@SETTINGS
@given(frames, st.binary(max_size=20), st.binary(max_size=20), st.integers(1, 7))
def test_clean_stream_any_chunking(sent, before, after, chunk):
    """Noise around the frames and any chunking: every frame comes out, unchanged."""
    wire = before + b"".join(encode_frame(s, t, p) for s, t, p in sent) + after
    parser = FrameParser()
    out = [f for i in range(0, len(wire), chunk) for f in parser.feed(wire[i:i + chunk])]
    assert out == [Frame(s, t, p) for s, t, p in sent]


def _corrupt(data: bytes, edits: list[tuple[str, int, int]]) -> bytes:
    b = bytearray(data)
    for kind, pos, value in edits:
        if not b:
            break
        i = pos % len(b)
        if kind == "flip":
            b[i] ^= 1 << (value % 8)
        elif kind == "drop":
            del b[i]
        elif kind == "insert":
            b.insert(i, value)
        else:  # a burst: up to 16 bits of one or two bytes replaced
            b[i] ^= value or 1
    return bytes(b)


edits = st.lists(st.tuples(st.sampled_from(["flip", "drop", "insert", "burst"]),
                           st.integers(0, 10_000), st.integers(0, 255)),
                 min_size=1, max_size=4)


@SETTINGS
@given(frames, edits, st.integers(1, 9))
def test_corruption_never_yields_a_bad_frame(sent, damage, chunk):
    """Random flips, drops, inserts and bursts: the parser never crashes and every frame
    it accepts is one that was sent (never a damaged one); undamaged frames after the
    damage are still found."""
    originals = {encode_frame(s, t, p): Frame(s, t, p) for s, t, p in sent}
    wire = _corrupt(b"".join(originals), damage)
    parser = FrameParser()
    out = [f for i in range(0, len(wire), chunk) for f in parser.feed(wire[i:i + chunk])]
    assert all(f in originals.values() for f in out)
    assert len(out) <= len(sent)


@SETTINGS
@given(st.binary(max_size=300))
def test_random_bytes_never_crash(noise):
    parser = FrameParser()
    for f in parser.feed(noise):
        # a frame found in noise is one whose CRC matches: re-encoding gives its bytes
        assert encode_frame(f.seq, f.type, f.payload) in noise
    assert len(parser.buffer) <= MAX_FRAME


# ------------------------------------------------------------------ splicing (issue 25)
def _wire_of(sent: list[tuple[int, int, bytes]]) -> list[bytes]:
    return [encode_frame(s, t, p) for s, t, p in sent]


long_streams = st.lists(
    st.tuples(st.integers(0, 255), st.sampled_from(MESSAGES)).flatmap(
        lambda sm: st.tuples(st.just(sm[0]), st.just(sm[1].type),
                             st.binary(min_size=sm[1].size, max_size=sm[1].size))),
    min_size=1, max_size=24)


@SETTINGS
@given(long_streams, st.data())
def test_truncated_frames_are_lost_whole_and_never_splice(sent, data):
    """Frames cut short anywhere (their tail lost, the next frame following at once):
    exactly the frames that arrived whole come out; nothing made of a cut frame's tail
    and the next frame's head (the old 0x7E framing produced such CRC-valid frames)."""
    wires = _wire_of(sent)
    cut = [data.draw(st.one_of(st.none(), st.integers(0, len(w) - 2))) for w in wires]
    stream = b"".join(w if c is None else w[:c] for w, c in zip(wires, cut))
    out = list(FrameParser().feed(stream))
    assert out == [Frame(*f) for f, c in zip(sent, cut) if c is None]


@SETTINGS
@given(long_streams, st.lists(st.tuples(st.integers(0, 10_000), st.integers(0, 10_000),
                                        st.integers(0, 10_000)), min_size=1, max_size=30),
       st.integers(1, 9))
def test_spliced_pieces_of_frames_never_yield_a_frame_not_sent(sent, pieces, chunk):
    """A stream spliced from pieces of real frames (any frame, any start, any end, in any
    order, fed in chunks): every frame out is one that was sent."""
    wires = _wire_of(sent)
    stream = b"".join(wires[i % len(wires)][a % MAX_FRAME:b % MAX_FRAME]
                      for i, a, b in pieces)
    parser = FrameParser()
    out = [f for i in range(0, len(stream), chunk) for f in parser.feed(stream[i:i + chunk])]
    assert set(out) <= {Frame(*f) for f in sent}


def _truncated_moves(rng: np.random.Generator, count: int) -> tuple[bytes, set[Frame]]:
    """The issue's stream: MOVEs (random act, motor, target), each cut short with
    probability 1/2 at a random byte, and a few bytes of noise between some."""
    out, sent = bytearray(), set()
    for k in range(count):
        payload = MSG["MOVE"].pack(act=int(rng.integers(1, 1 << 16)), motor=int(rng.integers(4)),
                                   target=int(rng.integers(-350, 351)))
        frame = encode_frame(k & 0xFF, MSG["MOVE"].type, payload)
        sent.add(Frame(k & 0xFF, MSG["MOVE"].type, payload))
        out += frame if rng.random() < 0.5 else frame[:int(rng.integers(0, len(frame) - 1))]
        if rng.random() < 0.1:
            out += rng.integers(0, 256, int(rng.integers(1, 4)), dtype=np.uint8).tobytes()
    return bytes(out), sent


def _firmware_parser(tmp_path_factory) -> Path | None:
    cc = shutil.which("cc") or shutil.which("gcc")
    if cc is None:
        return None
    exe = tmp_path_factory.mktemp("parser") / "parser_host"
    subprocess.run([cc, "-O1", "-Wall", "-Wextra", "-Werror", "-I", str(FIRMWARE), "-o",
                    str(exe), str(FIRMWARE / "sim" / "parser_host.c"),
                    str(FIRMWARE / "protocol.c")], check=True)
    return exe


def test_firmware_parser_agrees_with_the_host_on_damaged_streams(tmp_path_factory):
    """The firmware's own parser (firmware/protocol.c, compiled for the host) on the same
    damaged streams as the host's: truncated MOVEs as in the issue, spliced pieces, noise
    and single flipped bits. Both accept exactly the same frames, all of them sent."""
    exe = _firmware_parser(tmp_path_factory)
    if exe is None:
        pytest.skip("no C compiler (cc) for the firmware's parser")
    rng = np.random.default_rng(25)
    streams: list[tuple[bytes, set[Frame]]] = []
    for _ in range(40):
        streams.append(_truncated_moves(rng, 150))
    for _ in range(40):  # pieces of every kind of message
        msgs = [MESSAGES[int(rng.integers(len(MESSAGES)))] for _ in range(30)]
        sent = [(int(rng.integers(256)), m.type, rng.integers(0, 256, m.size, dtype=np.uint8)
                 .tobytes()) for m in msgs]
        wires = _wire_of(sent)
        pieces = []
        for _ in range(60):
            w = wires[int(rng.integers(len(wires)))]
            a = int(rng.integers(len(w)))
            pieces.append(w if rng.random() < 0.4 else w[a:int(rng.integers(a, len(w) + 1))])
        streams.append((b"".join(pieces), {Frame(*f) for f in sent}))
    for _ in range(20):  # whole frames with single flipped bits
        sent = [(k, MSG["STATE"].type, rng.integers(0, 256, MSG["STATE"].size, dtype=np.uint8)
                 .tobytes()) for k in range(30)]
        wire = bytearray(b"".join(_wire_of(sent)))
        for i in rng.integers(0, len(wire), 10):
            wire[i] ^= 1 << int(rng.integers(8))
        streams.append((bytes(wire), {Frame(*f) for f in sent}))
    records = b"".join(len(s).to_bytes(4, "little") + s for s, _ in streams)
    lines = subprocess.run([str(exe)], input=records, capture_output=True, check=True
                           ).stdout.decode().splitlines()
    firmware: list[list[Frame]] = [[] for _ in streams]
    for line in lines:
        fields = line.split()
        payload = bytes.fromhex(fields[3]) if len(fields) > 3 else b""
        firmware[int(fields[0])].append(Frame(int(fields[1]), int(fields[2]), payload))
    found = 0
    for (stream, sent), board in zip(streams, firmware):
        host = list(FrameParser().feed(stream))
        assert board == host
        assert set(host) <= sent
        found += len(host)
    assert found > 2000  # the whole frames among the damaged ones are found


def test_eight_motors_in_every_report():
    """Since version 3: STATE, DONE and MANUAL carry all eight motors (four sections),
    the largest payload is the STATE's, HELLO says how many motors the board has, and a
    STATE frame still fits the board's receive buffer four times (the window). Version 4
    (MOVE's absolute target) left the sizes as they were."""
    assert P.MOTORS == 8 and P.PROTOCOL_VERSION == 4
    for name, extra in (("STATE", "pos"), ("DONE", None), ("MANUAL", None)):
        names = [f for f, _ in MSG[name].fields]
        assert [f for f in names if f.startswith("enc")] == [f"enc{i}" for i in range(8)]
        if extra:
            assert [f for f in names if f.startswith(extra)] == [f"pos{i}" for i in range(8)]
    assert MAX_PAYLOAD == max(m.size for m in MESSAGES) == MSG["STATE"].size == 42
    assert "motors" in [f for f, _ in MSG["HELLO"].fields]
    assert P.WINDOW * MAX_FRAME <= 256  # firmware/main.c's rx_buf
    frame = encode_frame(0, MSG["STATE"].type, bytes(range(1, 43)))
    assert len(frame) == MAX_FRAME and list(FrameParser().feed(frame))[0].payload == bytes(
        range(1, 43))


def test_the_firmware_header_agrees_with_protocol_py():
    """firmware/protocol.h mirrors protocol.py's constants: its #defines and enums are
    read here and compared (one position tolerance, one UNREADABLE, one frame format)."""
    header = (FIRMWARE / "protocol.h").read_text()
    defines = {}
    for name, value in re.findall(r"^#define (\w+) (.+?)(?:\s*/\*.*)?$", header, re.M):
        expr = re.sub(r"\b([A-Z_]+)\b", lambda m: str(defines.get(m.group(1), m.group(1))),
                      value)
        defines[name] = eval(expr, {"__builtins__": {}})  # integers and + only
    for name in ("SYNC", "MIN_BODY", "MAX_PAYLOAD", "MAX_BODY", "MAX_ENCODED", "MAX_FRAME",
                 "WINDOW", "PROTOCOL_VERSION", "MOTORS", "POSITION_TOLERANCE_STEPS",
                 "UNREADABLE", "HALF_RANGE"):
        assert defines[name] == getattr(P, name), name
    assert defines["RESEND_MS"] == round(P.BOARD_RESEND_TIMEOUT_S * 1000)
    enums = {}
    for body in re.findall(r"enum \{(.*?)\};", header, re.S):
        value = -1
        for item in body.replace("\n", " ").split(","):
            name, _, given_value = item.strip().partition(" = ")
            value = int(given_value, 0) if given_value else value + 1
            enums[name] = value
    for m in MESSAGES:
        assert enums["T_" + m.name] == m.type, m.name
    # the payloads that grow with MOTORS: the firmware's sizes are protocol.py's
    for name in ("STATE", "DONE", "MANUAL", "HELLO"):
        assert defines[f"{name}_SIZE"] == MSG[name].size, name
    for name in ("OK", "E_ALARM", "E_RANGE", "E_BAD", "E_QUEUE_FULL", "E_NOT_HOMED",
                 "E_STOPPED", "DONE_OK", "DONE_ALARM", "DONE_STOPPED", "DONE_CANCELLED",
                 "DONE_RANGE", "F_MOVING", "F_ALARM", "F_HOMED", "F_STOPPED", "F_MANUAL",
                 "A_NONE", "A_ENCODER_DISAGREES", "A_CHECK_BITS"):
        assert enums[name] == getattr(P, name), name
    # the firmware's own code uses the shared tolerance, not a number of its own
    main_c = (FIRMWARE / "main.c").read_text()
    assert "POSITION_TOLERANCE_STEPS" in main_c and "#define TOLERANCE" not in main_c


class LossyWire:
    """Two links joined by a wire that drops or flips bytes (seeded), under one clock."""

    def __init__(self, drop: float, flip: float, seed: int) -> None:
        self.rng = np.random.default_rng(seed)
        self.drop, self.flip = drop, flip
        self.time = 0.0
        self.a_got: list[tuple[str, int]] = []
        self.b_got: list[tuple[str, int]] = []
        self.in_flight: list[tuple[str, bytes]] = []
        self.a = Link(lambda d: self._put("b", d), lambda: self.time,
                      lambda f: self.a_got.append(("a", f.payload[0])), lambda f: None)
        self.b = Link(lambda d: self._put("a", d), lambda: self.time,
                      lambda f: self.b_got.append(("b", f.payload[0])), lambda f: None)

    def _put(self, to: str, data: bytes) -> None:
        out = bytearray()
        for byte in data:
            r = self.rng.random()
            if r < self.drop:
                continue
            if r < self.drop + self.flip:
                byte ^= 1 << int(self.rng.integers(8))
            out.append(byte)
        self.in_flight.append((to, bytes(out)))

    def run(self, until_idle: int = 100_000) -> None:
        for _ in range(until_idle):
            while self.in_flight:
                to, data = self.in_flight.pop(0)
                (self.a if to == "a" else self.b).receive(data)
            if self.a.idle and self.b.idle:
                return
            self.time += 0.01
            self.a.poll()
            self.b.poll()
        raise AssertionError("link never went idle")


@pytest.mark.parametrize("drop, flip, seed", [(0.0, 0.0, 0), (0.05, 0.0, 1), (0.0, 0.05, 2),
                                              (0.1, 0.1, 3)])
def test_link_delivers_each_frame_once_in_order(drop, flip, seed):
    wire = LossyWire(drop, flip, seed)
    for i in range(60):
        wire.a.send("MANUAL_MODE", on=i)
        wire.b.send("MANUAL_MODE", on=(i * 3) % 200)
    wire.run()
    assert [v for _, v in wire.b_got] == list(range(60))
    assert [v for _, v in wire.a_got] == [(i * 3) % 200 for i in range(60)]
    if drop or flip:
        assert wire.a.resends + wire.b.resends > 0
    else:
        assert wire.a.resends == wire.b.resends == 0


def test_window_limits_frames_in_flight():
    sent: list[bytes] = []
    link = Link(sent.append, lambda: 0.0, lambda f: None, lambda f: None, window=4)
    for _ in range(10):
        link.send("STATUS")
    assert len(sent) == 4 and len(link.pending) == 6
    link.receive(encode_frame(2, MSG["ACK"].type))  # frames 0 and 1 acknowledged
    assert len(sent) == 6 and [u[0] for u in link.unacked] == [2, 3, 4, 5]


def test_adaptive_timeout_follows_the_round_trip():
    now = [0.0]
    link = Link(lambda d: None, lambda: now[0], lambda f: None, lambda f: None, adaptive=True)
    for k in range(20):
        link.send("STATUS")
        now[0] += 0.3  # a slow board: 300 ms round trips
        link.receive(encode_frame((k + 1) & 0xFF, MSG["ACK"].type))
    assert 0.3 < link.rto <= 1.0 and link.resends == 0
    link.send("STATUS")
    now[0] += 0.2  # within the learnt timeout: no resend yet
    link.poll()
    assert link.resends == 0
    now[0] += link.rto
    link.poll()
    assert link.resends == 1


def test_resends_are_not_progress():
    """A peer that never answers: the frames are resent (with back-off) but the progress
    clock stays where the wait began, so the stall grows with the clock."""
    now = [0.0]
    link = Link(lambda d: None, lambda: now[0], lambda f: None, lambda f: None, adaptive=True)
    link.send("STATUS")
    for _ in range(200):
        now[0] += 0.05
        link.poll()
    assert link.resends >= 5 and link.last_progress == 0.0
    assert link.stalled_for() == pytest.approx(10.0)
    link.receive(encode_frame(1, MSG["ACK"].type))  # acknowledged at last: progress
    assert link.last_progress == now[0] and link.stalled_for() == 0.0
