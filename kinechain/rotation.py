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

from kinechain.checks import real_floats
from kinechain.errors import NotRigidError, ShapeError

__all__ = [
    "GIMBAL_LOCK_TOLERANCE",
    "QUATERNION_ORTHOGONALITY_TOLERANCE",
    "RPY_RECONSTRUCTION_TOLERANCE",
    "orthogonality_error",
    "quaternion_from_entries",
    "quaternion_wxyz",
    "quaternion_xyzw",
    "reproject_rotation",
    "rotation_from_quaternion",
    "rotation_from_rpy",
    "rpy_from_rotation",
]

_EYE3 = np.eye(3)

#: Below this |cos(pitch)| the roll and yaw of an rpy triple share one axis (gimbal lock);
#: :func:`rpy_from_rotation` then puts the whole angle into yaw. Small enough that the
#: roll this drops moves no entry of the rotation by more than ``2 * GIMBAL_LOCK_TOLERANCE``
#: [dimensionless].
GIMBAL_LOCK_TOLERANCE = 1e-15

#: :func:`rpy_from_rotation`'s angles rebuild an orthonormal rotation to this, in every
#: entry of ``rotation_from_rpy(rpy) - R`` [dimensionless].
RPY_RECONSTRUCTION_TOLERANCE = 1e-12

#: Quaternions shorter than this have no direction [dimensionless].
_MIN_QUATERNION_NORM = 1e-12

#: :func:`quaternion_xyzw` re-projects a rotation whose ``R R^T`` entries are off the
#: identity by more than this (SciPy's threshold) [dimensionless].
QUATERNION_ORTHOGONALITY_TOLERANCE = 1e-12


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
    r = real_floats(rpy, "rpy")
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

    The angles rebuild an orthonormal ``R`` (3, 3) to :data:`RPY_RECONSTRUCTION_TOLERANCE`
    in every entry, gimbal lock included. Each angle comes from entries that stay well
    conditioned: pitch from ``atan2(-r20, hypot(r00, r10))``; yaw from ``(r10, r00) =
    cos(pitch) (sin yaw, cos yaw)``; roll from the 2x2 block ``r01, r02, r11, r12``, which
    gives ``yaw - roll`` scaled by ``1 + sin(pitch)`` and ``yaw + roll`` scaled by
    ``1 - sin(pitch)``, whichever factor is >= 1. Near gimbal lock yaw's own error grows
    as ``eps / cos(pitch)`` but the rotation depends on it only through ``cos(pitch)``
    terms, so the product stays at rounding level; ``atan2(r21, r22)`` for roll would not.
    At gimbal lock (``cos pitch < GIMBAL_LOCK_TOLERANCE``) roll is 0 and yaw carries the angle.
    """
    r00, r01, r02 = float(R[0, 0]), float(R[0, 1]), float(R[0, 2])
    r10, r11, r12 = float(R[1, 0]), float(R[1, 1]), float(R[1, 2])
    cos_pitch = math.hypot(r00, r10)
    pitch = math.atan2(-float(R[2, 0]), cos_pitch)
    up = pitch >= 0.0
    # yaw - roll when sin(pitch) >= 0 (factor 1 + sin), else yaw + roll (factor 1 - sin)
    combined = math.atan2(r12 - r01, r02 + r11) if up else math.atan2(-(r12 + r01), r11 - r02)
    if cos_pitch < GIMBAL_LOCK_TOLERANCE:
        return 0.0, pitch, _half_open(combined)
    yaw = math.atan2(r10, r00)
    roll = yaw - combined if up else combined - yaw
    return _half_open(roll), pitch, _half_open(yaw)


def _half_open(angle: float) -> float:
    """``angle`` [rad] wrapped into (-pi, pi] (``atan2`` gives -pi for a ``-0.0`` sine)."""
    wrapped = math.remainder(angle, 2.0 * math.pi)
    return wrapped + 2.0 * math.pi if wrapped <= -math.pi else wrapped


def rotation_from_quaternion(quat_xyzw: Any, what: str = "quaternion") -> np.ndarray:
    """The rotation of a quaternion ``(x, y, z, w)`` (normalised here; must be nonzero)."""
    q = real_floats(quat_xyzw, "quat_xyzw")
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
    """Unit quaternion ``(x, y, z, w)`` of a rotation, ``w >= 0``; shape (4,).

    ``R`` (3, 3) is first re-projected onto SO(3) (:func:`reproject_rotation`) when
    ``R R^T`` is off the identity by more than :data:`QUATERNION_ORTHOGONALITY_TOLERANCE`
    in any entry (SciPy's rule), then converted by :func:`quaternion_from_entries`.
    """
    m = np.asarray(R, dtype=np.float64)
    if np.abs(m @ m.T - _EYE3).max() > QUATERNION_ORTHOGONALITY_TOLERANCE:
        m = reproject_rotation(m)
    r0, r1, r2 = m.tolist()
    return np.array(quaternion_from_entries(tuple(r0), tuple(r1), tuple(r2)))


def quaternion_from_entries(
    row0: tuple[float, float, float],
    row1: tuple[float, float, float],
    row2: tuple[float, float, float],
) -> tuple[float, float, float, float]:
    """``(x, y, z, w)``, ``w >= 0``, of the rotation whose rows are ``row0, row1, row2``.

    Each row is three floats ``(m_r0, m_r1, m_r2)`` (row r, column c = ``m_rc``).

    Markley's method ("Unit quaternion from rotation matrix", J. Guidance, Control, and
    Dynamics 31(2), 2008; SciPy's ``from_matrix``): the branch is chosen by the first
    largest of ``m00, m11, m22`` and the trace, so no division is by a small number.
    Scalar float arithmetic only: the batch kernels compile this same function with numba
    (:mod:`kinechain.batch.pose_rows`), so both give bit-identical quaternions.
    """
    m00, m01, m02 = row0
    m10, m11, m12 = row1
    m20, m21, m22 = row2
    tr = m00 + m11 + m22
    c, best = 0, m00
    if m11 > best:
        c, best = 1, m11
    if m22 > best:
        c, best = 2, m22
    if tr > best:
        c = 3
    if c == 0:
        x, y, z, w = 1.0 - tr + 2.0 * m00, m10 + m01, m20 + m02, m21 - m12
    elif c == 1:
        x, y, z, w = m01 + m10, 1.0 - tr + 2.0 * m11, m21 + m12, m02 - m20
    elif c == 2:
        x, y, z, w = m02 + m20, m12 + m21, 1.0 - tr + 2.0 * m22, m10 - m01
    else:
        x, y, z, w = m21 - m12, m02 - m20, m10 - m01, 1.0 + tr
    n = math.sqrt(x * x + y * y + z * z + w * w)
    if w < 0.0:
        n = -n
    return x / n, y / n, z / n, w / n


def quaternion_wxyz(R: np.ndarray) -> np.ndarray:
    """Unit quaternion ``(w, x, y, z)`` of a rotation (pytransform3d's, MuJoCo's order)."""
    x, y, z, w = quaternion_xyzw(R)
    return np.array([w, x, y, z])
