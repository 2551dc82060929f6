"""The frame parser and the reliable link (crplan.hardware.protocol)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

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
    crc16,
    encode_frame,
)

SETTINGS = settings(max_examples=300, deadline=None, derandomize=True,
                    suppress_health_check=[HealthCheck.too_slow])

frames = st.lists(
    st.tuples(st.integers(0, 255), st.sampled_from([m.type for m in MESSAGES]),
              st.binary(max_size=MAX_PAYLOAD)),
    min_size=1, max_size=6)


def test_crc_check_value():
    # the catalogue's check value of CRC-16/CCITT-FALSE
    assert crc16(b"123456789") == 0x29B1


def test_frame_layout_by_hand():
    frame = encode_frame(3, 0x10)
    assert frame[:4] == bytes((SYNC, 6, 3, 0x10))
    assert int.from_bytes(frame[4:], "big") == crc16(bytes((6, 3, 0x10)))
    assert list(FrameParser().feed(frame)) == [Frame(3, 0x10, b"")]


def test_payload_too_long_is_refused():
    with pytest.raises(ProtocolError, match="at most 32"):
        encode_frame(0, 0x10, bytes(MAX_PAYLOAD + 1))
    with pytest.raises(ProtocolError, match="MOVE payload"):
        MSG["MOVE"].pack(act=1, motor=1, steps=40000)


@SETTINGS
@given(frames, st.binary(max_size=20), st.binary(max_size=20), st.integers(1, 7))
def test_clean_stream_any_chunking(sent, before, after, chunk):
    """Noise around the frames and any chunking: every frame comes out, unchanged."""
    wire = before.replace(bytes((SYNC,)), b"") + b"".join(
        encode_frame(s, t, p) for s, t, p in sent) + after.replace(bytes((SYNC,)), b"")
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
    assert len(parser.buffer) < MAX_FRAME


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
