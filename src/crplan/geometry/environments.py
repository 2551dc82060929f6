"""The workspace registry: local environments of one section by kind (paper §3.2, SPEC §2).

Environment 1 ("two-stage", :mod:`crplan.geometry.two_stage`) and Environment 2
("diamond", :mod:`crplan.geometry.diamond`) implement the workspace protocol of
:mod:`crplan.geometry.workspace`. A point's index is its rank in the ``(y, x, z)`` order
of all distinct points, so the paper's published index coordinates mean the same points
here. The CLI's choices, the cache, the wear store and the web app take their kinds from
:data:`WORKSPACES`; a new workspace type is one module plus one :func:`register_workspace`
line below (or a call at run time, as the tests' square grid does).
"""

from __future__ import annotations

from crplan.errors import ParameterError
from crplan.geometry.constant_curvature import ConstantCurvatureEnvironment
from crplan.geometry.diamond import DiamondEnvironment
from crplan.geometry.section import SectionParameters
from crplan.geometry.two_stage import TwoStageEnvironment
from crplan.geometry.workspace import Environment

#: Workspace types by kind, in registration order.
WORKSPACES: dict[int | str, type[Environment]] = {}


def register_workspace(cls: type[Environment]) -> type[Environment]:
    """Add a workspace type under its ``kind``: it must have a ``kind``, a ``name`` and a
    ``build(section)``; a kind already taken by another type (``"1"`` and ``1`` are one
    kind) is refused."""
    kind = getattr(cls, "kind", None)
    if (not isinstance(kind, (int, str)) or not str(kind).strip()
            or not isinstance(getattr(cls, "name", None), str)
            or not callable(getattr(cls, "build", None))):
        raise ParameterError(f"workspace {cls!r}: expected a 'kind', a 'name' and a "
                             f"build(section)")
    for other_kind, other in WORKSPACES.items():
        if str(other_kind) == str(kind) and other is not cls:
            raise ParameterError(f"workspace kind {kind!r} is taken by {other.__name__}")
    WORKSPACES[kind] = cls
    return cls


register_workspace(TwoStageEnvironment)
register_workspace(DiamondEnvironment)
register_workspace(ConstantCurvatureEnvironment)


def workspace_kinds() -> tuple[int | str, ...]:
    """The registered workspace kinds, in registration order (e.g. ``(1, 2)``)."""
    return tuple(WORKSPACES)


def parse_kind(text: object) -> int | str:
    """A workspace kind from user input (``"1"``, ``2``, ``"cc"``), or a
    :class:`ParameterError` that names the registered kinds.

    Examples
    --------
    >>> parse_kind("2")
    2
    """
    for kind in WORKSPACES:
        if str(kind) == str(text).strip():
            return kind
    raise ParameterError(f"environment {text!r}: expected one of "
                         f"{', '.join(f'{k} ({workspace_name(k)})' for k in WORKSPACES)}")


def workspace_name(kind: int | str) -> str:
    """A kind's descriptive name (``two-stage``, ``diamond``)."""
    return WORKSPACES[parse_kind(kind)].name


def workspace_type(kind: int | str) -> type[Environment]:
    """The workspace type registered under ``kind``."""
    return WORKSPACES[parse_kind(kind)]


def build_environment(
    kind: int | str,
    section: SectionParameters | None = None,
) -> Environment:
    """Build the workspace of ``kind`` (a registered kind) of a section; the one entry
    point.

    Examples
    --------
    >>> build_environment(2).n_points
    61
    """
    return workspace_type(kind).build(section or SectionParameters())


__all__ = ["WORKSPACES", "Environment", "build_environment", "parse_kind",
           "register_workspace", "workspace_kinds", "workspace_name", "workspace_type"]
