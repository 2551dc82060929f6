"""The mechanics model registry (like :mod:`crplan.geometry.environments` for
workspaces): models by name. A new model is one module with a
:class:`~crplan.mechanics.model.MechanicsModel` subclass and one
:func:`register_model` line below.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from crplan.errors import ParameterError
from crplan.mechanics.cc import ConstantCurvatureModel
from crplan.mechanics.cosserat import CosseratModel
from crplan.mechanics.model import MechanicsModel
from crplan.mechanics.robot import RobotDescription, load_robot

#: Model types by name, in registration order.
MODELS: dict[str, type[MechanicsModel]] = {}


def register_model(cls: type[MechanicsModel]) -> type[MechanicsModel]:
    """Add a model type under its ``name`` (a name already taken by another is refused)."""
    name = getattr(cls, "name", "")
    if not isinstance(name, str) or not name.strip():
        raise ParameterError(f"model {cls!r}: expected a 'name'")
    if MODELS.get(name, cls) is not cls:
        raise ParameterError(f"model name {name!r} is taken by {MODELS[name].__name__}")
    MODELS[name] = cls
    return cls


register_model(CosseratModel)
register_model(ConstantCurvatureModel)


def model_names() -> tuple[str, ...]:
    return tuple(MODELS)


def check_model_names(names: Sequence[str], least: int = 1) -> list[str]:
    """The registered models named, each once in the given order; at least ``least``
    distinct, else a ParameterError naming the input."""
    out = list(dict.fromkeys(str(n).strip() for n in names))
    for name in out:
        if name not in MODELS:
            raise ParameterError(f"model {name!r}: expected one of {', '.join(MODELS)}")
    if len(out) < least:
        raise ParameterError(f"models {','.join(names)!r}: expected {least} or more distinct "
                             f"models to compare")
    return out


def make_model(name: str, robot: str | RobotDescription, **options: Any) -> MechanicsModel:
    """A model by name for a robot (a description, a shipped name or a file).

    Examples
    --------
    >>> make_model("cc", "prototype").name
    'cc'
    >>> make_model("fem", "prototype")
    Traceback (most recent call last):
    ...
    crplan.errors.ParameterError: model 'fem': expected one of cosserat, cc
    """
    cls = MODELS.get(str(name).strip())
    if cls is None:
        raise ParameterError(f"model {name!r}: expected one of {', '.join(MODELS)}")
    return cls(load_robot(robot), **options)
