"""The oracle's own geometric Jacobian: each column from its joint's axis and frame.

Part of the independent forward-kinematics oracle (:mod:`kinechain.verify.oracle`, whose
:meth:`~kinechain.verify.oracle.OracleTree.jacobian` is the entry point). The columns are
assembled from each joint's own axis and frame (the geometric formula), never by
differentiating FK, so that finite differences of the FK are an independent check of them;
nothing is shared with Pinocchio or :mod:`kinechain.robot`.

Every vector here is in the base frame (the root link, or the world of a ``base_pose``);
rows of a column are ``(vx, vy, vz, wx, wy, wz)``: the velocity [m/s] of a point and the
angular velocity [rad/s], per unit joint rate ([rad/s] or [m/s]).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from kinechain.verify.oracle_geometry import planar_basis
from kinechain.verify.oracle_xml import OracleJoint

__all__ = [
    "JACOBIAN_WIDTH",
    "TWIST_LABELS",
    "column_labels",
    "column_slices",
    "cross",
    "geometric_jacobian",
    "joint_columns",
    "revolute_column",
    "twist_columns",
]

#: Row labels of a twist: linear velocity, then angular velocity.
TWIST_LABELS = ("vx", "vy", "vz", "wx", "wy", "wz")
#: Jacobian columns of the joint types that have more than one (the others have one).
JACOBIAN_WIDTH = {"planar": 3, "floating": 6}


def column_labels(joints: Sequence[OracleJoint], *, include_base: bool = False) -> tuple[str, ...]:
    """A label for each Jacobian column of the independent ``joints`` (in order).

    A revolute, continuous or prismatic joint is its name; a planar joint gives ``name:x``,
    ``name:y``, ``name:yaw``; a floating joint ``name:vx`` ... ``name:wz``;
    ``include_base=True`` puts ``base:vx, base:vy, base:vz, base:wx, base:wy, base:wz`` first.
    """
    labels = [f"base:{c}" for c in TWIST_LABELS] if include_base else []
    for joint in joints:
        if joint.type == "planar":
            labels += [f"{joint.name}:{c}" for c in ("x", "y", "yaw")]
        elif joint.type == "floating":
            labels += [f"{joint.name}:{c}" for c in TWIST_LABELS]
        else:
            labels.append(joint.name)
    return tuple(labels)


def column_slices(independent: Sequence[OracleJoint]) -> dict[str, slice]:
    """``{joint: its columns}`` in a Jacobian of the ``independent`` joints (in order)."""
    slices, start = {}, 0
    for joint in independent:
        width = JACOBIAN_WIDTH.get(joint.type, 1)
        slices[joint.name] = slice(start, start + width)
        start += width
    return slices


def geometric_jacobian(
    frame: str,
    moving: Sequence[tuple[OracleJoint, OracleJoint, float]],
    columns: Mapping[str, slice],
    poses: Mapping[str, np.ndarray],
    joint_frames: Mapping[str, np.ndarray],
    *,
    root: str,
    include_base: bool = False,
    expressed_in: str | None = None,
) -> np.ndarray:
    """The Jacobian (6, n) of the origin of link ``frame``, a fresh float64 array.

    ``moving``: ``(joint, leader, multiplier)`` for each non-fixed joint between the root
    and ``frame``, with the independent joint that drives it and d(joint) / d(leader).
    ``columns``: each independent joint's columns (:func:`column_slices`). ``poses``:
    ``{link: T_base_link}``; ``joint_frames``: ``{joint: T_base_joint}`` (before the joint's
    motion). ``include_base`` adds the six columns of the root link's body twist first;
    ``expressed_in`` (a link) rotates both halves by ``R_link_base``.
    """
    point = poses[frame][:3, 3]
    base = 6 if include_base else 0
    width = max((s.stop for s in columns.values()), default=0)
    J = np.zeros((6, base + width))
    for joint, leader, multiplier in moving:
        own = joint_columns(joint, joint_frames[joint.name], poses[joint.child], point)
        where = columns[leader.name]
        J[:, base + where.start : base + where.stop] += multiplier * own
    if include_base:
        T_base = poses[root]
        J[:, :6] = twist_columns(T_base[:3, :3], T_base[:3, 3], point)
    if expressed_in is not None:
        R_link_base = poses[expressed_in][:3, :3].T
        J = np.vstack((R_link_base @ J[:3], R_link_base @ J[3:]))
    return J


def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``a x b`` of two vectors (3,), written out (numpy's ``cross`` is general and slow)."""
    return np.array(
        (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])
    )


def revolute_column(axis: np.ndarray, on_axis: np.ndarray, point: np.ndarray) -> np.ndarray:
    """``(w x (p - p_j), w)``, shape (6,): rotation about the unit ``axis`` through
    ``on_axis``, seen at ``point`` (all in the base frame)."""
    return np.concatenate((cross(axis, point - on_axis), axis))


def twist_columns(R: np.ndarray, origin: np.ndarray, point: np.ndarray) -> np.ndarray:
    """Six columns (6, 6) for a body twist of a frame (rotation ``R``, ``origin``) given in
    that frame, linear then angular, as it moves ``point``."""
    linear = [np.concatenate((R[:, k], np.zeros(3))) for k in range(3)]
    angular = [revolute_column(R[:, k], origin, point) for k in range(3)]
    return np.column_stack(linear + angular)


def joint_columns(
    joint: OracleJoint, T_base_joint: np.ndarray, T_base_child: np.ndarray, point: np.ndarray
) -> np.ndarray:
    """The joint's own columns (6, k) at ``point``, from its axis and frames (base frame)."""
    R_base_joint = T_base_joint[:3, :3]
    axis = R_base_joint @ np.asarray(joint.axis, dtype=float)
    if joint.type in ("revolute", "continuous"):
        return revolute_column(axis, T_base_joint[:3, 3], point)[:, None]
    if joint.type == "prismatic":
        return np.concatenate((axis, np.zeros(3)))[:, None]
    if joint.type == "planar":
        u, v = (R_base_joint @ b for b in planar_basis(joint.axis))
        yaw = revolute_column(axis, T_base_child[:3, 3], point)
        return np.column_stack(
            (np.concatenate((u, np.zeros(3))), np.concatenate((v, np.zeros(3))), yaw)
        )
    if joint.type == "floating":
        return twist_columns(T_base_child[:3, :3], T_base_child[:3, 3], point)
    raise ValueError(f'joint "{joint.name}" of type {joint.type} has no Jacobian column')
