"""Faults a simulated board injects on request (``--fault SPEC``, repeatable).

======================================  =================================================
spec                                    effect
======================================  =================================================
``uart-corrupt=P``                      each byte, both directions, has one bit flipped
                                        with probability P
``uart-drop=P``                         each byte, both directions, is lost with
                                        probability P
``lost-steps=SECTION:MOTOR:K:N``        the first N STEP pulses of that motor's K-th
                                        activation (from 1) do not turn it
``reset=K``                             the board resets after 35 pulses of the K-th
                                        motor activation (all motors, from 1; at its
                                        last pulse if it is shorter)
``encoder-misread=SECTION:MOTOR:K``     the encoder read after that motor's K-th
                                        activation has a flipped bit (check bits fail)
``host-kill=K``                         the *host* process is killed (SIGKILL) after 35
                                        pulses of the K-th activation (ports with
                                        ``state=PATH``: the board lives on)
``freeze=K``                            the board hangs after 35 pulses of the K-th
                                        activation: no pulse, no byte, until it is
                                        power-cycled (``sim://`` only; with
                                        ``state=PATH`` the next opening powers it on)
======================================  =================================================

Counts (SECTION, MOTOR, K, N) are whole numbers 1..2147483647 (:data:`MAX_COUNT`: the
simavr harness holds them in a C ``int``; a larger one would make the two boards
disagree). ``lost-steps`` and ``encoder-misread`` repeat, each for another motor or
activation, and all act (the simavr board takes one of each); ``uart-corrupt``,
``uart-drop``, ``reset``, ``host-kill`` and ``freeze`` are given once: a second one is
refused, not combined (which value should act is the user's to say, not ours to guess).
An activation is a motion: a MOVE to where its motor is already (0 steps, no pulse) is
none, on both boards. K counts from the port's opening on ``sim://`` (each opening's own
faults, with ``state=`` too) and from the harness's start on ``simavr://`` (a detached
harness, ``state=``, keeps the faults it was started with): over one opening the two
boards agree; over several commands on one state file they need not.

>>> f = parse_faults(["uart-drop=0.02", "lost-steps=1:2:3:20"])
>>> f.uart_drop, f.lost_steps, f.specs()
(0.02, ((1, 3, 20),), ['uart-drop=0.02', 'lost-steps=1:2:3:20'])
"""

from __future__ import annotations

import re
from collections.abc import Iterable
from dataclasses import dataclass, replace

from crplan.hardware.errors import FaultSpecError
from crplan.hardware.protocol import MOTORS

FORMS = ("uart-corrupt=P", "uart-drop=P", "lost-steps=SECTION:MOTOR:K:N", "reset=K",
         "encoder-misread=SECTION:MOTOR:K", "host-kill=K", "freeze=K")
#: The fault names, as ``NAME=VALUE`` specs and port URL keys spell them.
NAMES = tuple(form.partition("=")[0] for form in FORMS)
#: Faults given at most once (the others repeat, one per motor and activation).
ONCE = ("uart-corrupt", "uart-drop", "reset", "host-kill", "freeze")
#: Sections on the board (``protocol.MOTORS`` = 8 motors, two per section).
SECTIONS = MOTORS // 2
#: The largest count a fault takes: the simavr harness's C ``int``.
MAX_COUNT = 2**31 - 1
_WHOLE = re.compile(r"[0-9]{1,12}")


@dataclass(frozen=True)
class Faults:
    uart_corrupt: float = 0.0
    uart_drop: float = 0.0
    lost_steps: tuple[tuple[int, int, int], ...] = ()  # (board motor, K, N)
    reset: int | None = None
    encoder_misread: tuple[tuple[int, int], ...] = ()  # (board motor, K)
    host_kill: int | None = None
    freeze: int | None = None

    def specs(self) -> list[str]:
        """The specs that give these faults back (``parse_faults(f.specs()) == f``)."""
        out = []
        if self.uart_corrupt:
            out.append(f"uart-corrupt={self.uart_corrupt}")
        if self.uart_drop:
            out.append(f"uart-drop={self.uart_drop}")
        out += [f"lost-steps={m // 2 + 1}:{m % 2 + 1}:{k}:{n}" for m, k, n in self.lost_steps]
        if self.reset is not None:
            out.append(f"reset={self.reset}")
        out += [f"encoder-misread={m // 2 + 1}:{m % 2 + 1}:{k}" for m, k in self.encoder_misread]
        if self.host_kill is not None:
            out.append(f"host-kill={self.host_kill}")
        if self.freeze is not None:
            out.append(f"freeze={self.freeze}")
        return out


def _numbers(spec: str, text: str, count: int) -> list[int]:
    parts = text.split(":")
    values = [int(p) for p in parts if _WHOLE.fullmatch(p)]
    if len(parts) != count or len(values) != count or any(
            not 1 <= v <= MAX_COUNT for v in values):
        raise FaultSpecError(f"fault {spec!r}: expected {count} whole number"
                             f"{'s' if count > 1 else ''} 1..{MAX_COUNT}"
                             f"{' separated by :' if count > 1 else ''}; accepted forms: "
                             f"{', '.join(FORMS)}")
    return values


def _motor(spec: str, section: int, motor: int) -> int:
    if section > SECTIONS or motor > 2:
        raise FaultSpecError(f"fault {spec!r}: section {section}, motor {motor}: the board "
                             f"has sections 1..{SECTIONS} with motors 1..2")
    return 2 * (section - 1) + (motor - 1)


def parse_fault(spec: str, faults: Faults = Faults()) -> Faults:
    name, sep, value = spec.strip().partition("=")
    if not sep:
        raise FaultSpecError(f"fault {spec!r}: expected NAME=VALUE, one of {', '.join(FORMS)}")
    if name in ("uart-corrupt", "uart-drop"):
        try:
            p = float(value)
        except ValueError:
            p = -1.0
        if not 0.0 <= p < 1.0:
            raise FaultSpecError(f"fault {spec!r}: expected a probability 0 <= P < 1")
        if name == "uart-drop":
            return replace(faults, uart_drop=p)
        return replace(faults, uart_corrupt=p)
    if name == "lost-steps":
        s, m, k, n = _numbers(spec, value, 4)
        motor = _motor(spec, s, m)
        _once_per_activation(spec, [(a, b) for a, b, _ in faults.lost_steps], (motor, k))
        return replace(faults, lost_steps=(*faults.lost_steps, (motor, k, n)))
    if name == "encoder-misread":
        s, m, k = _numbers(spec, value, 3)
        motor = _motor(spec, s, m)
        _once_per_activation(spec, list(faults.encoder_misread), (motor, k))
        return replace(faults, encoder_misread=(*faults.encoder_misread, (motor, k)))
    if name in ("reset", "host-kill", "freeze"):
        (k,) = _numbers(spec, value, 1)
        return replace(faults, **{name.replace("-", "_"): k})
    raise FaultSpecError(f"fault {spec!r}: unknown fault {name!r}; accepted forms: "
                         f"{', '.join(FORMS)}")


def _once_per_activation(spec: str, given: list[tuple[int, int]],
                         key: tuple[int, int]) -> None:
    if key in given:
        raise FaultSpecError(f"fault {spec!r}: that motor's activation {key[1]} has this "
                             f"fault already; give one per motor and activation")


def parse_faults(specs: Iterable[str]) -> Faults:
    """The faults of ``specs`` together; a second ``uart-corrupt``, ``uart-drop``,
    ``reset``, ``host-kill`` or ``freeze`` is refused (:class:`FaultSpecError`), as is a second
    fault of one kind on one motor's activation."""
    faults = Faults()
    seen: dict[str, str] = {}
    for spec in specs:
        name = spec.strip().partition("=")[0]
        if name in ONCE and name in seen:
            raise FaultSpecError(f"fault {spec!r}: {name} is given once ({seen[name]!r} "
                                 f"already); lost-steps and encoder-misread may repeat")
        faults = parse_fault(spec, faults)
        seen[name] = spec
    return faults
