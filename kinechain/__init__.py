"""kinechain: frame-labelled SE(3) transform chains and forward kinematics on Pinocchio.

The public names load lazily, so ``import kinechain.oracle`` (the independent
oracle) never pulls in Pinocchio.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

__version__ = "0.1.0"

# public name -> module that defines it
_EXPORTS: dict[str, str] = {
    "Transform": "transform",
    "compose": "transform",
    "KinechainError": "errors",
    "FrameMismatchError": "errors",
    "UnitMismatchError": "errors",
    "NotRigidError": "errors",
    "ShapeError": "errors",
    "URDFError": "errors",
    "RobotNotFoundError": "errors",
    "RobotLoadError": "errors",
    "JointNotFoundError": "errors",
    "ConfigurationError": "errors",
    "JointLimitError": "errors",
    "FrameNotFoundError": "errors",
    "SensorError": "errors",
    "UntrustedTransformError": "errors",
    "ExtrapolationError": "errors",
    "TimestampError": "errors",
    "MeshNotFoundError": "errors",
    "MissingDependencyError": "errors",
}

__all__ = sorted(_EXPORTS) + ["__version__"]

if TYPE_CHECKING:  # pragma: no cover
    from .errors import (  # noqa: F401
        ConfigurationError,
        ExtrapolationError,
        FrameMismatchError,
        FrameNotFoundError,
        JointLimitError,
        JointNotFoundError,
        KinechainError,
        MeshNotFoundError,
        MissingDependencyError,
        NotRigidError,
        RobotLoadError,
        RobotNotFoundError,
        SensorError,
        ShapeError,
        TimestampError,
        UnitMismatchError,
        UntrustedTransformError,
        URDFError,
    )
    from .transform import Transform, compose  # noqa: F401


def __getattr__(name: str) -> Any:
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'kinechain' has no attribute {name!r}")
    value = getattr(importlib.import_module(f".{module}", __name__), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
