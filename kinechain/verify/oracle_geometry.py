"""The oracle's own geometry: URDF rotations, joint motions and the rotation re-projection.

Part of the independent forward-kinematics oracle (:mod:`kinechain.verify.oracle`). It imports
nothing of kinechain but the constants and errors, and on purpose shares no code with the
library's :mod:`kinechain.rotation` or :mod:`kinechain.layout.joint_types`: a bug there cannot
hide here. ``T_A_B`` (4, 4) maps a point given in frame B into frame A; lengths in metres
[m], angles in radians [rad].
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from kinechain.constants import REPROJECT_THRESHOLD
from kinechain.errors import ConfigurationError, ShapeError

__all__ = [
    "AXIS_JOINT_TYPES",
    "DEFAULT_AXIS",
    "JOINT_TYPES",
    "SCALAR_JOINT_TYPES",
    "ZERO_AXIS_NORM",
    "JointValue",
    "Vector3",
    "drift_guard",
    "homogeneous",
    "motion_matrix",
    "origin_matrix",
    "planar_basis",
    "reproject_rotation",
    "rotation_axis_angle",
    "rotation_drift",
    "rotation_motion",
    "rotation_rpy",
    "skew",
    "three_floats",
    "unit_axis",
]

#: Every URDF joint type the oracle knows.
JOINT_TYPES = ("fixed", "revolute", "continuous", "prismatic", "floating", "planar")
#: Joint types whose value is one number (and which may mimic or be mimicked).
SCALAR_JOINT_TYPES = ("revolute", "continuous", "prismatic")
#: Joint types that read ``<axis>``.
AXIS_JOINT_TYPES = ("revolute", "continuous", "prismatic", "planar")
#: The URDF default axis when ``<axis>`` is absent.
DEFAULT_AXIS = (1.0, 0.0, 0.0)
#: An axis shorter than this counts as zero [dimensionless].
ZERO_AXIS_NORM = 1e-12

Vector3 = tuple[float, float, float]
#: A checked joint value: float [rad or m], planar (x [m], y [m], yaw [rad]), floating (4, 4).
JointValue = float | Vector3 | np.ndarray


def three_floats(values: Sequence[float], what: str) -> Vector3:
    """Three real numbers as floats; a ShapeError naming ``what`` for anything else (a
    string is never parsed, nor read character by character; no bool, no complex)."""
    bad = (str, bytes, bool, np.bool_, complex, np.complexfloating)
    try:
        if isinstance(values, bad) or any(isinstance(c, bad) for c in values):
            raise TypeError
        x, y, z = (float(c) for c in values)
    except (TypeError, ValueError):
        raise ShapeError(f"{what} must be three real numbers, got {values!r}") from None
    return (x, y, z)


def rotation_rpy(rpy: Sequence[float]) -> np.ndarray:
    """URDF fixed-axis rotation ``R = Rz(yaw) @ Ry(pitch) @ Rx(roll)``, shape (3, 3).

    ``rpy`` = (roll, pitch, yaw) [rad]: first roll about x, then pitch about the *fixed* y,
    then yaw about the *fixed* z.
    """
    roll, pitch, yaw = three_floats(rpy, "rpy")
    cr, sr = math.cos(roll), math.sin(roll)
    cp, sp = math.cos(pitch), math.sin(pitch)
    cy, sy = math.cos(yaw), math.sin(yaw)
    R_x = np.array([[1.0, 0.0, 0.0], [0.0, cr, -sr], [0.0, sr, cr]])
    R_y = np.array([[cp, 0.0, sp], [0.0, 1.0, 0.0], [-sp, 0.0, cp]])
    R_z = np.array([[cy, -sy, 0.0], [sy, cy, 0.0], [0.0, 0.0, 1.0]])
    return R_z @ R_y @ R_x


def skew(v: Sequence[float]) -> np.ndarray:
    """The cross-product matrix ``[v]x`` with ``[v]x @ w == v x w``, shape (3, 3)."""
    x, y, z = three_floats(v, "v")
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


def rotation_axis_angle(axis: Sequence[float], angle: float) -> np.ndarray:
    """Rotation by ``angle`` [rad] about ``axis`` (normalised here), shape (3, 3).

    Rodrigues: ``R = cos(a) I + sin(a) [k]x + (1 - cos(a)) k k^T`` for the unit axis k,
    written out entry by entry (one array built, not five).
    """
    return np.array(_axis_angle_rows(axis, angle))


def _axis_angle_rows(axis: Sequence[float], angle: float) -> list[list[float]]:
    """The rows of :func:`rotation_axis_angle` as plain floats."""
    x, y, z = unit_axis(axis)
    return _unit_axis_rows(x, y, z, angle)


def unit_axis(axis: Sequence[float]) -> Vector3:
    """``axis`` normalised to length 1; a ShapeError for no direction or not three reals."""
    x, y, z = three_floats(axis, "rotation axis")
    norm = math.sqrt(x * x + y * y + z * z)
    if not norm > ZERO_AXIS_NORM:
        raise ShapeError(f"rotation axis {(x, y, z)} has no direction")
    return (x / norm, y / norm, z / norm)


def _unit_axis_rows(x: float, y: float, z: float, angle: float) -> list[list[float]]:
    c, s = math.cos(angle), math.sin(angle)
    t = 1.0 - c
    return [
        [c + t * x * x, t * x * y - s * z, t * x * z + s * y],
        [t * y * x + s * z, c + t * y * y, t * y * z - s * x],
        [t * z * x - s * y, t * z * y + s * x, c + t * z * z],
    ]


def rotation_motion(k: Vector3, angle: float) -> np.ndarray:
    """The 4x4 rotation by ``angle`` [rad] about the unit axis ``k`` (as :func:`unit_axis`
    returns it: not checked again), shape (4, 4); Rodrigues, as :func:`rotation_axis_angle`."""
    r0, r1, r2 = _unit_axis_rows(k[0], k[1], k[2], angle)
    return np.array([r0 + [0.0], r1 + [0.0], r2 + [0.0], [0.0, 0.0, 0.0, 1.0]])


def homogeneous(R: np.ndarray, p: Sequence[float]) -> np.ndarray:
    """The 4x4 ``[[R, p], [0, 0, 0, 1]]`` from a rotation (3, 3) and a translation (3,) [m]."""
    T = np.eye(4)
    T[:3, :3] = R
    T[:3, 3] = np.asarray(p, dtype=float).reshape(3)
    return T


def origin_matrix(xyz: Sequence[float], rpy: Sequence[float]) -> np.ndarray:
    """``T_parent_joint`` of a URDF ``<origin xyz rpy>``, shape (4, 4); xyz [m], rpy [rad]."""
    return homogeneous(rotation_rpy(rpy), xyz)


def planar_basis(axis: Sequence[float]) -> tuple[np.ndarray, np.ndarray]:
    """The in-plane basis ``(u, v)`` of a planar joint with normal ``axis``, each shape (3,).

    ``u, v`` are the images of x, y under the shortest rotation taking z onto the unit axis
    n: the rotation by ``atan2(|z x n|, z.n)`` about ``z x n``. For n = z that is the identity,
    so (u, v) = (x, y) exactly; for n = -z (no unique shortest rotation) it is the half-turn
    about x: (x, -y). ``(u, v, n)`` is right-handed.
    """
    n = np.asarray(axis, dtype=float).reshape(3)
    n = n / np.linalg.norm(n)
    sin_angle = math.hypot(n[0], n[1])  # |z x n|, accurate also near n = -z
    if sin_angle == 0.0:
        turn_axis = np.array([1.0, 0.0, 0.0])
    else:
        turn_axis = np.array([-n[1], n[0], 0.0]) / sin_angle  # z x n, normalised
    R_z_to_n = rotation_axis_angle(turn_axis, math.atan2(sin_angle, n[2]))
    return R_z_to_n[:, 0], R_z_to_n[:, 1]


def motion_matrix(
    joint_type: str, axis: Sequence[float], value: JointValue | None = None
) -> np.ndarray:
    """``T_joint_child``: the motion of a joint of ``joint_type`` at ``value``, shape (4, 4).

    ``axis`` is the unit joint axis in the joint frame. ``value``: revolute/continuous
    angle [rad]; prismatic distance [m]; floating 4x4 pose; planar (x [m], y [m], yaw [rad]);
    fixed ignores it. ``None`` means the zero configuration.
    """
    if joint_type == "fixed":
        return np.eye(4)
    if joint_type in ("revolute", "continuous"):
        return rotation_motion(unit_axis(axis), 0.0 if value is None else float(value))
    if joint_type == "prismatic":
        distance = 0.0 if value is None else float(value)
        return homogeneous(np.eye(3), distance * np.asarray(axis, dtype=float))
    if joint_type == "floating":
        return np.eye(4) if value is None else np.array(value, dtype=float).reshape(4, 4)
    if joint_type == "planar":
        x, y, yaw = (0.0, 0.0, 0.0) if value is None else (float(c) for c in value)
        u, v = planar_basis(axis)
        return homogeneous(rotation_axis_angle(axis, yaw), x * u + y * v)
    raise ConfigurationError(
        f'unknown joint type "{joint_type}"; valid types: {", ".join(JOINT_TYPES)}'
    )


def rotation_drift(R: np.ndarray) -> float:
    """``||R^T R - I||_F`` of a rotation block (3, 3) [dimensionless]; 0 for a true rotation."""
    return float(np.linalg.norm(R.T @ R - np.eye(3)))


def reproject_rotation(R: np.ndarray) -> np.ndarray:
    """The rotation in SO(3) closest to ``R`` (3, 3): ``U @ diag(1, 1, det(U V^T)) @ V^T``."""
    U, _, Vt = np.linalg.svd(R)
    d = float(np.linalg.det(U @ Vt))
    return U @ np.diag([1.0, 1.0, d]) @ Vt


def drift_guard(T: np.ndarray) -> tuple[np.ndarray, float]:
    """``(T, drift)``: the rotation drift ``||R^T R - I||_F`` of a pose (4, 4), and the pose
    with its rotation re-projected onto SO(3) when the drift exceeds ``REPROJECT_THRESHOLD``
    (a copy; below the threshold ``T`` itself)."""
    drift = rotation_drift(T[:3, :3])
    if drift > REPROJECT_THRESHOLD:
        T = T.copy()
        T[:3, :3] = reproject_rotation(T[:3, :3])
    return T, drift
