"""The AMT22 absolute encoder's SPI word (CUI Devices AMT22 datasheet): a 14-bit field
(12-bit models: the position in its upper 12 bits, the lower two zero) under two check
bits, K1 (bit 15) odd parity of the odd bits 13..1 and K0 (bit 14) of the even bits 12..0.

The encoder sits on the motor shaft: 800 motor steps are one turn, 4096 counts (12 bits).

>>> word = encode_word(counts_of_steps(-70))
>>> decode_word(word) == counts_of_steps(-70), steps_of_counts(decode_word(word))
(True, -70)
>>> decode_word(word ^ 0x0010) is None   # one flipped bit: a check bit fails
True
"""

from __future__ import annotations

STEPS_PER_TURN = 800
COUNTS_PER_TURN = 4096


def _parity(word: int, start: int) -> int:
    p = 0
    for bit in range(start, 14, 2):
        p ^= (word >> bit) & 1
    return p


def encode_word(counts: int) -> int:
    """The 16-bit word an AMT22 (12-bit) sends for a position of ``counts``."""
    body = (counts % COUNTS_PER_TURN) << 2
    k1 = 1 ^ _parity(body, 1)
    k0 = 1 ^ _parity(body, 0)
    return (k1 << 15) | (k0 << 14) | body


def decode_word(word: int) -> int | None:
    """The position in counts, or ``None`` when a check bit fails."""
    body = word & 0x3FFF
    if ((word >> 15) & 1) != 1 ^ _parity(body, 1) or ((word >> 14) & 1) != 1 ^ _parity(body, 0):
        return None
    return body >> 2


def counts_of_steps(steps: int) -> int:
    return round(steps * COUNTS_PER_TURN / STEPS_PER_TURN) % COUNTS_PER_TURN


def steps_of_counts(counts: int) -> int:
    """Steps from straight up in -400..399 (the usable range is +-350)."""
    s = round(counts * STEPS_PER_TURN / COUNTS_PER_TURN) % STEPS_PER_TURN
    return s - STEPS_PER_TURN if s >= STEPS_PER_TURN // 2 else s
