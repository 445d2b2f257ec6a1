"""Rotation matrices: the library's one re-projection onto SO(3), and the URDF and quaternion
conventions, each written once.

Conventions:

- ``rpy`` is URDF's fixed-axis roll, pitch, yaw: ``R = Rz(yaw) @ Ry(pitch) @ Rx(roll)`` [rad].
- Quaternions are ``(x, y, z, w)`` (scipy, Pinocchio, ROS); :func:`quaternion_wxyz` gives the
  ``(w, x, y, z)`` order of pytransform3d and MuJoCo.

The independent oracle (:mod:`kinechain.verify.oracle`) keeps its own copies on purpose.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from kinechain.errors import NotRigidError, ShapeError

__all__ = [
    "GIMBAL_LOCK_TOLERANCE",
    "orthogonality_error",
    "quaternion_wxyz",
    "quaternion_xyzw",
    "reproject_rotation",
    "rotation_from_quaternion",
    "rotation_from_rpy",
    "rpy_from_rotation",
]

_EYE3 = np.eye(3)

#: Below this |cos(pitch)| the roll and yaw of an rpy triple share one axis (gimbal lock);
#: :func:`rpy_from_rotation` then puts the whole angle into yaw [dimensionless].
GIMBAL_LOCK_TOLERANCE = 1e-12

#: Quaternions shorter than this have no direction [dimensionless].
_MIN_QUATERNION_NORM = 1e-12


def reproject_rotation(R: Any) -> np.ndarray:
    """Nearest proper rotation to ``R`` in the Frobenius norm (SVD), same dtype.

    ``R`` shape (3, 3) or (..., 3, 3). Returns ``U diag(1, 1, det(U V^T)) V^T``
    (Higham, "Matrix nearness problems", 1989).
    """
    U, _, Vt = np.linalg.svd(R)
    U[..., :, 2] *= np.sign(np.linalg.det(U @ Vt))[..., None]
    return (U @ Vt).astype(np.asarray(R).dtype, copy=False)


def orthogonality_error(R: np.ndarray) -> float:
    """``||R^T R - I||_F`` of one (3, 3) rotation block [dimensionless]."""
    return float(np.linalg.norm(R.T @ R - _EYE3))


def rotation_from_rpy(rpy: Any) -> np.ndarray:
    """``R = Rz(yaw) Ry(pitch) Rx(roll)`` from URDF's ``rpy`` [rad], shape (3,) -> (3, 3)."""
    r = np.asarray(rpy, dtype=float)
    if r.shape != (3,):
        raise ShapeError(f"rpy must have shape (3,), got {r.shape}")
    cr, cp, cy = np.cos(r)
    sr, sp, sy = np.sin(r)
    return np.array(
        [
            [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
            [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
            [-sp, cp * sr, cp * cr],
        ]
    )


def rpy_from_rotation(R: np.ndarray) -> tuple[float, float, float]:
    """``(roll, pitch, yaw)`` [rad] with ``R = Rz(yaw) Ry(pitch) Rx(roll)``, the inverse of
    :func:`rotation_from_rpy`; pitch in [-pi/2, pi/2], roll and yaw in (-pi, pi].

    At gimbal lock (``|cos pitch| < GIMBAL_LOCK_TOLERANCE``) roll is 0 and yaw carries the angle.
    """
    pitch = math.atan2(-R[2, 0], math.hypot(R[0, 0], R[1, 0]))
    if math.hypot(R[0, 0], R[1, 0]) < GIMBAL_LOCK_TOLERANCE:
        # with roll = 0: R[0, 1] = -sin(yaw), R[1, 1] = cos(yaw)
        return 0.0, pitch, math.atan2(-R[0, 1], R[1, 1])
    return math.atan2(R[2, 1], R[2, 2]), pitch, math.atan2(R[1, 0], R[0, 0])


def rotation_from_quaternion(quat_xyzw: Any, what: str = "quaternion") -> np.ndarray:
    """The rotation of a quaternion ``(x, y, z, w)`` (normalised here; must be nonzero)."""
    q = np.asarray(quat_xyzw, dtype=float)
    if q.shape != (4,):
        raise ShapeError(f"quat_xyzw must have shape (4,), got {q.shape}")
    n = float(np.linalg.norm(q))
    if not np.isfinite(n) or n < _MIN_QUATERNION_NORM:
        raise NotRigidError(f"{what} {q.tolist()} has no rotation")
    x, y, z, w = q / n
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def quaternion_xyzw(R: np.ndarray) -> np.ndarray:
    """Unit quaternion ``(x, y, z, w)`` of a rotation, ``w >= 0``; shape (4,)."""
    from scipy.spatial.transform import Rotation

    q = Rotation.from_matrix(R).as_quat()
    return -q if q[3] < 0 else q


def quaternion_wxyz(R: np.ndarray) -> np.ndarray:
    """Unit quaternion ``(w, x, y, z)`` of a rotation (pytransform3d's, MuJoCo's order)."""
    x, y, z, w = quaternion_xyzw(R)
    return np.array([w, x, y, z])
