"""The one exception tree of crplan.

Every message names the offending value and what would have been accepted. The CLI
turns any :class:`CrplanError` into one line on stderr and exit code 2.
"""


class CrplanError(Exception):
    """Base class of every error crplan raises on purpose."""


class ParameterError(CrplanError, ValueError):
    """A parameter (section, planner, experiment) is out of its accepted range."""


class IndexOutOfRange(CrplanError, IndexError):
    """A point index is not in the environment."""


class InvalidPath(CrplanError, ValueError):
    """A path is empty or joins points that are not neighbours."""


class NoPath(CrplanError):
    """No path exists between two points."""


class AHPError(CrplanError, ValueError):
    """A pairwise comparison matrix or judgement is malformed."""


class InconsistentJudgements(AHPError):
    """The consistency ratio of a pairwise comparison matrix exceeds the limit."""


class WearStoreError(CrplanError):
    """The wear store is not a crplan database, has a newer schema, or lacks a robot."""


class MotorRangeError(CrplanError):
    """A move would drive a motor beyond its range."""


class RobotDescriptionError(ParameterError):
    """A robot description (SPEC §11) is malformed or names an impossible robot."""
