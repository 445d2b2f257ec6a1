"""kinechain: frame-labelled SE(3) transform chains and forward kinematics on Pinocchio.

The public names load lazily, so ``import kinechain.verify.oracle`` (the independent
oracle) never pulls in Pinocchio.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

__version__ = "0.1.0"

# public name -> module that defines it
_EXPORTS: dict[str, str] = {
    "Transform": "transform",
    "load": "robot.model",
    "Robot": "robot.model",
    "Poses": "robot.chain",
    "check": "verify.check",
    "CheckReport": "verify.check",
    "RobotEntry": "robot.registry",
    "registry": "robot.registry",
    "Sensor": "sensing.sensors",
    "CameraIntrinsics": "sensing.sensors",
    "Resolution": "sensing.sensors",
    "R_BODY_OPTICAL": "sensing.sensors",
    "StateBuffer": "sensing.timebuffer",
    "fk_batch": "batch.fk",
    "snapshot": "snapshots.page",
    "Snapshot": "snapshots.page",
    "wrong_order_ghost": "snapshots.page",
    "compose": "composition",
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
    from kinechain.batch.fk import fk_batch  # noqa: F401
    from kinechain.composition import compose  # noqa: F401
    from kinechain.errors import (  # noqa: F401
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
    from kinechain.robot.chain import Poses  # noqa: F401
    from kinechain.robot.model import Robot, load  # noqa: F401
    from kinechain.robot.registry import RobotEntry, registry  # noqa: F401
    from kinechain.sensing.sensors import R_BODY_OPTICAL, CameraIntrinsics, Resolution, Sensor  # noqa: F401
    from kinechain.sensing.timebuffer import StateBuffer  # noqa: F401
    from kinechain.snapshots.page import Snapshot, snapshot, wrong_order_ghost  # noqa: F401
    from kinechain.transform import Transform  # noqa: F401
    from kinechain.verify.check import CheckReport, check  # noqa: F401


def __getattr__(name: str) -> Any:
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'kinechain' has no attribute {name!r}")
    value = getattr(importlib.import_module(f".{module}", __name__), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
