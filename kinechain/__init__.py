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
    "load": "model",
    "Robot": "model",
    "Poses": "chain",
    "check": "check",
    "CheckReport": "check",
    "RobotEntry": "robots",
    "registry": "robots",
    "Sensor": "sensors",
    "CameraIntrinsics": "sensors",
    "Resolution": "sensors",
    "R_BODY_OPTICAL": "sensors",
    "StateBuffer": "timebuffer",
    "fk_batch": "batch",
    "snapshot": "snapshots",
    "Snapshot": "snapshots",
    "wrong_order_ghost": "snapshots",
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
    "OutputPathError": "errors",
    "UnsafeMeshError": "errors",
}

__all__ = sorted(_EXPORTS) + ["__version__"]

if TYPE_CHECKING:  # pragma: no cover
    from .batch import fk_batch  # noqa: F401
    from .chain import Poses  # noqa: F401
    from .check import CheckReport, check  # noqa: F401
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
        OutputPathError,
        RobotLoadError,
        RobotNotFoundError,
        SensorError,
        ShapeError,
        TimestampError,
        UnitMismatchError,
        UnsafeMeshError,
        UntrustedTransformError,
        URDFError,
    )
    from .model import Robot, load  # noqa: F401
    from .robots import RobotEntry, registry  # noqa: F401
    from .sensors import R_BODY_OPTICAL, CameraIntrinsics, Resolution, Sensor  # noqa: F401
    from .snapshots import Snapshot, snapshot, wrong_order_ghost  # noqa: F401
    from .timebuffer import StateBuffer  # noqa: F401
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
