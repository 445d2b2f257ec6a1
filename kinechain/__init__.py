"""kinechain: frame-labelled SE(3) transform chains and forward kinematics on Pinocchio.

The public names load lazily, so ``import kinechain.verify.oracle`` (the independent
oracle) never pulls in Pinocchio. ``dir(kinechain)`` lists the public names (``__all__``)
and the module's dunders only: the helpers this module imports carry private aliases.
"""

import importlib as _importlib
from typing import TYPE_CHECKING as _TYPE_CHECKING

from kinechain.version import __version__

# public name -> module that defines it
_EXPORTS: dict[str, str] = {
    "Transform": "transform",
    "compose": "composition",
    "load": "loading",
    "Robot": "robot.model",
    "RobotLayout": "layout.robot_layout",
    "RobotState": "robot.state",
    "Jacobian": "robot.jacobian",
    "Twist": "robot.jacobian",
    "RobotEntry": "robot.registry",
    "registry": "robot.registry",
    "fk_batch": "batch.fk",
    "jacobian_batch": "batch.jacobian",
    "CameraIntrinsics": "camera.cameras",
    "Sensor": "camera.sensor",
    "R_BODY_OPTICAL": "camera.sensor",
    "resolve": "sensing.resolve",
    "Pixels": "sensing.resolve",
    "project": "sensing.project",
    "Projection": "sensing.project",
    "States": "sensing.states",
    "states": "sensing.states",
    "Resolution": "sensing.result",
    "Noise": "sensing.noise",
    "StateBuffer": "sensing.timebuffer",
    "check": "verify.check",
    "CheckReport": "verify.report",
    "snapshot": "snapshots.page",
    "Snapshot": "snapshots.page",
    "Meshes": "snapshots.page",
    "BasePoints": "snapshots.page",
    "wrong_order_ghost": "snapshots.ghost",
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
    "XacroError": "errors",
    "IKError": "errors",
    "NoSolutionError": "errors",
    "IKOptions": "ik.options",
    "IKSolution": "ik.results",
    "IKBatch": "ik.results",
    "MJCFError": "errors",
    "MJCFUnsupportedError": "errors",
    "KinechainWarning": "errors",
    "CalibrationError": "errors",
    "DegenerateMotionError": "errors",
    "calibrate_hand_eye": "calibration.hand_eye",
    "HandEyeSamples": "calibration.samples",
    "CalibrationOptions": "calibration.samples",
    "HandEyeCalibration": "calibration.result",
    "check_calibration": "calibration.check",
    "CalibrationCheck": "calibration.check",
    "diagnose_detections": "calibration.diagnosis",
    "DetectionDiagnosis": "calibration.diagnosis",
}

__all__ = sorted(_EXPORTS) + ["__version__"]

if _TYPE_CHECKING:  # pragma: no cover
    from kinechain.batch.fk import fk_batch  # noqa: F401
    from kinechain.batch.jacobian import jacobian_batch  # noqa: F401
    from kinechain.calibration.check import CalibrationCheck, check_calibration  # noqa: F401
    from kinechain.calibration.diagnosis import (  # noqa: F401
        DetectionDiagnosis,
        diagnose_detections,
    )
    from kinechain.calibration.hand_eye import calibrate_hand_eye  # noqa: F401
    from kinechain.calibration.result import HandEyeCalibration  # noqa: F401
    from kinechain.calibration.samples import CalibrationOptions, HandEyeSamples  # noqa: F401
    from kinechain.camera.cameras import CameraIntrinsics  # noqa: F401
    from kinechain.camera.sensor import R_BODY_OPTICAL, Sensor  # noqa: F401
    from kinechain.composition import compose  # noqa: F401
    from kinechain.errors import (  # noqa: F401
        CalibrationError,
        ConfigurationError,
        DegenerateMotionError,
        ExtrapolationError,
        FrameMismatchError,
        FrameNotFoundError,
        IKError,
        JointLimitError,
        JointNotFoundError,
        KinechainError,
        KinechainWarning,
        MeshNotFoundError,
        MissingDependencyError,
        MJCFError,
        MJCFUnsupportedError,
        NoSolutionError,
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
        XacroError,
    )
    from kinechain.ik.options import IKOptions  # noqa: F401
    from kinechain.ik.results import IKBatch, IKSolution  # noqa: F401
    from kinechain.layout.robot_layout import RobotLayout  # noqa: F401
    from kinechain.loading import load  # noqa: F401
    from kinechain.robot.jacobian import Jacobian, Twist  # noqa: F401
    from kinechain.robot.model import Robot  # noqa: F401
    from kinechain.robot.registry import RobotEntry, registry  # noqa: F401
    from kinechain.robot.state import RobotState  # noqa: F401
    from kinechain.sensing.noise import Noise  # noqa: F401
    from kinechain.sensing.project import Projection, project  # noqa: F401
    from kinechain.sensing.resolve import Pixels, resolve  # noqa: F401
    from kinechain.sensing.result import Resolution  # noqa: F401
    from kinechain.sensing.states import States, states  # noqa: F401
    from kinechain.sensing.timebuffer import StateBuffer  # noqa: F401
    from kinechain.snapshots.ghost import wrong_order_ghost  # noqa: F401
    from kinechain.snapshots.page import BasePoints, Meshes, Snapshot, snapshot  # noqa: F401
    from kinechain.transform import Transform  # noqa: F401
    from kinechain.verify.check import check  # noqa: F401
    from kinechain.verify.report import CheckReport  # noqa: F401


def __getattr__(name: str) -> object:
    """A public name, imported from its module on first use and kept here."""
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'kinechain' has no attribute {name!r}")
    value = getattr(_importlib.import_module(f".{module}", __name__), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    """The public names and the module's dunders (no submodule, no private helper)."""
    dunders = {n for n in globals() if n.startswith("__") and n.endswith("__")}
    return sorted(dunders | set(__all__))
