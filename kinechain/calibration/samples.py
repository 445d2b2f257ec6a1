"""What a hand-eye calibration is given: :class:`HandEyeSamples` (one robot configuration per
sample, and per sample either the camera's measured pose of the target or the target's
detected pixels) and :class:`CalibrationOptions`.

The gripper poses come from the robot's forward kinematics at each sample's configuration
(``robot.fk_batch``, or the poses a ``RobotState`` holds), never typed in.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from kinechain.camera.arrays import readonly
from kinechain.camera.cameras import CameraIntrinsics
from kinechain.errors import CalibrationError
from kinechain.transform import Transform

__all__ = [
    "SETUPS",
    "HandEyeSamples",
    "CalibrationOptions",
    "gripper_poses",
    "pose_matrices",
]

#: The two set-ups: the camera on ``link`` with the target fixed in the base frame, or the
#: camera fixed in the base frame with the target carried by ``link``.
SETUPS = ("eye_in_hand", "eye_to_hand")


@dataclass(frozen=True, eq=False)
class HandEyeSamples:
    """N calibration samples (immutable; arrays read-only copies).

    Attributes:
        configurations: the robot's joint values per sample, (N, dof) in
            ``robot.joint_names`` order [rad or m], or a sequence of N ``RobotState``
            (``robot.at(q)``, ``buffer.at(stamp)``).
        T_camera_target: per sample the camera's measured pose of the target (as from
            ``cv2.solvePnP``), N Transforms labelled ``T_<camera>_<target>`` [m]; or None.
        pixels: per sample the target's detected points [px], (N, K, 2), a NaN row for a
            point not found; or None.
        board: the target's points in its own frame [m], (K, 3) (with ``pixels``).
        intrinsics: the camera's :class:`CameraIntrinsics` (with ``pixels``).
        camera, target: the frame names of the camera (its optical frame) and of the target
            (taken from the Transforms' labels when poses are given).

    Use :meth:`from_poses` or :meth:`from_pixels`.
    """

    configurations: Any
    T_camera_target: tuple[Transform, ...] | None = None
    pixels: np.ndarray | None = None
    board: np.ndarray | None = None
    intrinsics: CameraIntrinsics | None = None
    camera: str = "camera"
    target: str = "target"

    @classmethod
    def from_poses(
        cls, configurations: Any, T_camera_target: Sequence[Transform]
    ) -> HandEyeSamples:
        """Samples of measured target poses, one ``T_<camera>_<target>`` per configuration."""
        poses = tuple(T_camera_target)
        if not poses or not all(isinstance(T, Transform) for T in poses):
            raise CalibrationError(
                "T_camera_target must be a non-empty sequence of Transforms labelled "
                "T_<camera>_<target> (e.g. Transform.from_matrix(M, to_frame='camera', "
                "from_frame='target'))"
            )
        labels = {(T.to_frame, T.from_frame) for T in poses}
        if len(labels) != 1:
            raise CalibrationError(
                f"T_camera_target: every sample must carry the same labels, got {sorted(labels)}"
            )
        camera, target = labels.pop()
        conf = _configurations(configurations, len(poses))
        return cls(conf, tuple(T.to_unit("m") for T in poses), camera=camera, target=target)

    @classmethod
    def from_pixels(
        cls,
        configurations: Any,
        pixels: Any,
        board: Any,
        intrinsics: CameraIntrinsics,
        names: tuple[str, str] = ("camera", "target"),
    ) -> HandEyeSamples:
        """Samples of detected pixels: ``pixels`` (N, K, 2) [px] of the ``board`` points
        (K, 3) [m], NaN rows for points not found; ``names``: (camera, target) frame names."""
        if not isinstance(intrinsics, CameraIntrinsics):
            raise CalibrationError("from_pixels needs intrinsics=CameraIntrinsics(...)")
        B = np.array(board, dtype=float)
        if B.ndim != 2 or B.shape[1] != 3 or len(B) < 4 or not np.isfinite(B).all():
            raise CalibrationError(
                f"board must be the target's points [m], finite, shape (K, 3) with K >= 4, "
                f"got shape {B.shape}"
            )
        P = np.array(pixels, dtype=float)
        if P.ndim != 3 or P.shape[1:] != (len(B), 2):
            raise CalibrationError(
                f"pixels must have shape (N, {len(B)}, 2) (one row per board point, NaN where "
                f"not found), got {P.shape}"
            )
        _check_in_image(P, intrinsics)
        conf = _configurations(configurations, len(P))
        camera, target = names
        return cls(conf, None, readonly(P), readonly(B), intrinsics, camera, target)

    def __len__(self) -> int:
        return len(self.pixels) if self.T_camera_target is None else len(self.T_camera_target)

    @property
    def kind(self) -> str:
        """``"pose"`` (measured target poses) or ``"pixels"``."""
        return "pose" if self.T_camera_target is not None else "pixels"


def _check_in_image(P: np.ndarray, camera: CameraIntrinsics) -> None:
    """Every pixel found lies in the image (``[-0.5, width - 0.5] x [-0.5, height - 0.5]``)."""
    found = np.isfinite(P).all(axis=2)
    with np.errstate(invalid="ignore"):
        inside = (P > -0.5).all(axis=2) & (P[..., 0] < camera.width - 0.5)
        inside &= P[..., 1] < camera.height - 0.5
    bad = found & ~inside
    if bad.any():
        i, k = np.argwhere(bad)[0]
        raise CalibrationError(
            f"sample {i}: pixel (u, v) = ({P[i, k, 0]:g}, {P[i, k, 1]:g}) lies outside the "
            f"{camera.width}x{camera.height} image (board point {k}); u runs along the width, "
            "v along the height (give NaN for a point not found)"
        )
    partial = np.isfinite(P).any(axis=2) & ~found
    if partial.any():
        i, k = np.argwhere(partial)[0]
        raise CalibrationError(
            f"sample {i}: board point {k} has one NaN coordinate; give both or neither"
        )


def _configurations(conf: Any, n: int) -> Any:
    """Joint values (N, dof) as a read-only copy, or a tuple of states; N must be ``n``."""
    if isinstance(conf, (list, tuple)) and conf and all(hasattr(c, "matrices") for c in conf):
        out: Any = tuple(conf)
    else:
        try:
            out = readonly(np.array(conf, dtype=float))
        except (TypeError, ValueError):
            raise CalibrationError(
                "configurations must be joint values (N, dof) in robot.joint_names order or "
                "a sequence of RobotStates (robot.at(q))"
            ) from None
        if out.ndim != 2:
            raise CalibrationError(
                f"configurations must have shape (N, dof), one row per sample, got {out.shape}"
            )
    if len(out) != n:
        raise CalibrationError(f"{len(out)} configurations for {n} samples: give one per sample")
    return out


def pose_matrices(poses: Sequence[Transform]) -> np.ndarray:
    """(N, 4, 4) matrices of Transforms [m]."""
    return np.array([np.asarray(T.to_unit("m")) for T in poses])


def gripper_poses(robot: Any, samples: HandEyeSamples, link: str, check_limits: bool) -> np.ndarray:
    """``T_<base>_<link>`` (N, 4, 4) [m] at each sample's configuration, by forward kinematics."""
    conf = samples.configurations
    if isinstance(conf, np.ndarray):
        if robot is None:
            raise CalibrationError(
                "samples given as joint values need the robot: pass robot=... (or give "
                "RobotStates, robot.at(q))"
            )
        return np.array(robot.fk_batch(conf, frames=[link], check_limits=check_limits)[:, 0])
    return np.array([np.asarray(state[link]) for state in conf])


@dataclass(frozen=True)
class CalibrationOptions:
    """How :func:`~kinechain.calibration.hand_eye.calibrate_hand_eye` solves.

    Attributes:
        start: the closed-form start: ``"auto"`` (every method of ``CLOSED_FORMS``, the one
            with the smaller measurement error), or one of its names (``"park"``,
            ``"quaternion"``).
        robust: down-weight samples whose residual is large (Huber, per sample) before
            outliers are flagged; False: plain least squares on every sample.
        outlier_ratio: a sample whose RMS normalised residual exceeds this many times the
            median sample's is flagged an outlier and left out of the final fit
            [dimensionless].
        max_iterations: Levenberg-Marquardt iterations per fit.
        check_limits: check the configurations against the URDF limits.
        min_axis_ratio: refuse motions whose stacked relative rotation vectors have a
            smallest/largest singular value ratio below this [dimensionless].
        warn_axis_ratio: warn below this ratio [dimensionless].
        min_rotation_deg: refuse motions whose largest relative rotation is below this [deg].
        joint_noise: pixel samples: the standard deviation of each joint reading [rad for
            revolute joints, m for prismatic ones]: one number for every joint, or one per
            joint in ``robot.joint_names`` order. A sample's gripper pose comes from forward
            kinematics at its readings, so all its pixels move together: that noise is
            carried through the sample's joint Jacobian into its pixel covariance. None
            (the default): one deviation, the same for every joint, estimated from the
            samples (a variance component beside the pixel noise; the result says so in
            ``joint_noise_estimated``); 0: the readings taken as exact. Pose samples'
            deviations absorb it (unused there).
    """

    start: str = "auto"
    robust: bool = True
    outlier_ratio: float = 3.0
    max_iterations: int = 50
    check_limits: bool = True
    min_axis_ratio: float = 0.02
    warn_axis_ratio: float = 0.1
    min_rotation_deg: float = 5.0
    joint_noise: float | tuple[float, ...] | None = None

    def __post_init__(self) -> None:
        if self.joint_noise is not None:
            _check_joint_noise(self.joint_noise)
        for name in ("outlier_ratio", "min_axis_ratio", "warn_axis_ratio", "min_rotation_deg"):
            v = getattr(self, name)
            if (
                isinstance(v, bool)
                or not isinstance(v, (int, float))
                or not math.isfinite(v)
                or v < 0
            ):
                raise CalibrationError(
                    f"CalibrationOptions({name}={v!r}) must be a finite number >= 0"
                )
        if not isinstance(self.max_iterations, int) or not 1 <= self.max_iterations <= 10_000:
            raise CalibrationError(
                f"CalibrationOptions(max_iterations={self.max_iterations!r}) must be an int "
                "from 1 to 10000"
            )


def _check_joint_noise(value: Any) -> None:
    """``joint_noise``: a finite number >= 0, or a non-empty sequence of them."""
    items = list(value) if isinstance(value, (list, tuple)) else [value]
    good = bool(items) and all(
        not isinstance(v, bool) and isinstance(v, (int, float)) and math.isfinite(v) and v >= 0
        for v in items
    )
    if not good:
        raise CalibrationError(
            f"CalibrationOptions(joint_noise={value!r}) must be None (estimated), a finite "
            "number >= 0 [rad or m], or a tuple of them, one per joint"
        )
