"""The hardware layer's errors, all in :mod:`crplan.errors`' tree (CrplanError).

They live here because this layer is new; each message names the value and what is
accepted, like the rest of the tree.
"""

from crplan.errors import CrplanError, ParameterError


class HardwareError(CrplanError):
    """The board did not do what was asked, or could not be reached (exit code 1: a
    refusal of the board, not bad input)."""

    exit_code = 1


class StateMismatch(HardwareError):
    """The encoders and the wear store disagree on the robot's motor positions."""


class ProtocolError(HardwareError):
    """A frame or payload that does not follow :mod:`crplan.hardware.protocol`."""


class LinkTimeout(HardwareError):
    """No answer from the board within the time allowed."""


class LinkStalled(LinkTimeout):
    """Frames in flight and nothing new acknowledged for too long: the board is frozen
    or gone (resending to it is not progress)."""


class PortBusy(HardwareError):
    """Another host holds the board's port (its device or its state file)."""


class EncoderError(HardwareError):
    """An encoder read failed (the AMT22's check bits): an error, never a position.

    ``motors``: the board motors that could not be read; ``status``: the rest of the
    reading, where there was one."""

    def __init__(self, message: str, motors: tuple[int, ...] = (),
                 status: dict | None = None) -> None:
        super().__init__(message)
        self.motors = motors
        self.status = status


class BoardReset(HardwareError):
    """The board restarted (power, watchdog or reset line) during a session."""


class FaultSpecError(ParameterError):
    """A ``--fault`` specification that is not one of the accepted forms."""


class PortURLError(ParameterError, HardwareError):
    """A ``sim://`` or ``simavr://`` URL with a key or value that is not accepted: bad
    input (exit code 2), refused before a board is created, a file written or a process
    spawned. Also a :class:`HardwareError`, so that a caller catching a port that cannot
    be opened catches this one too."""

    exit_code = 2
