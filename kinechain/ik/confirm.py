"""The independent check of every answer: the oracle's pose error of a solution.

The oracle (:mod:`kinechain.verify.oracle`) reads the URDF text itself and composes plain
4x4 matrices; it shares no code with the solver's chain. Here its reading of the URDF (joints
with their origins, axes and mimic relations), its joint values (mimic joints derived) and its
joint motions compose the chains of the target's frame and of the solved frame at the answer,
the joints between each and the root only (sensor frames: their parent's pose times their
``T_parent_sensor``), and ``T_ref_frame`` is compared with the target as given. Readings are
kept per thread, with each joint's origin matrix.
"""

from __future__ import annotations

import threading
from collections.abc import Mapping
from typing import Any

import numpy as np

import kinechain.verify.oracle as oracle
from kinechain.layout.robot_layout import RobotLayout
from kinechain.verify.oracle_values import joint_values

__all__ = ["MAX_TREES", "oracle_error", "pose_difference"]

#: Parsed URDF texts kept per thread.
MAX_TREES = 8

_LOCAL = threading.local()


class _Reading:
    """The oracle's reading of one URDF text: its tree, joints by name and by child link,
    and each joint's origin ``T_parent_joint`` (4, 4)."""

    def __init__(self, text: str) -> None:
        self.tree = oracle.parse(text)
        self.by_name = {j.name: j for j in self.tree.joints}
        self.by_child = {j.child: j for j in self.tree.joints}
        self.origins = {j.name: oracle.origin_matrix(j.xyz, j.rpy) for j in self.tree.joints}

    def link_pose(
        self, values: Mapping[str, Any], link: str, base: np.ndarray | None
    ) -> np.ndarray:
        """``T_base_link`` (4, 4): the joints from the root to ``link``, composed."""
        chain = []
        while link in self.by_child:
            joint = self.by_child[link]
            chain.append(joint)
            link = joint.parent
        T = np.eye(4) if base is None else np.array(base, np.float64)
        for joint in reversed(chain):
            motion = oracle.motion_matrix(joint.type, joint.axis, values.get(joint.name))
            T = T @ self.origins[joint.name] @ motion
        return T


def _reading(text: str) -> _Reading:
    readings: dict[str, _Reading] = getattr(_LOCAL, "readings", None) or {}
    _LOCAL.readings = readings
    reading = readings.get(text)
    if reading is None:
        if len(readings) >= MAX_TREES:
            readings.clear()
        reading = readings[text] = _Reading(text)
    return reading


def _oracle_values(layout: RobotLayout, values: np.ndarray) -> dict[str, Any]:
    """The oracle's joint values: independent joints by name, a planar joint's three
    coordinates as its ``(x, y, yaw)``."""
    out: dict[str, Any] = {}
    planar: dict[str, list[float]] = {}
    for name, x in zip(layout.joint_names, values.tolist()):
        slot = layout.joints[name]
        if slot.planar:
            planar.setdefault(slot.planar, [0.0, 0.0, 0.0])[
                ("x", "y", "yaw").index(name.rsplit(":", 1)[1])
            ] = x
        else:
            out[name] = x
    out.update({p: tuple(c) for p, c in planar.items()})
    return out


def _pose(layout: RobotLayout, reading: _Reading, values: Mapping[str, Any], frame: str,
          base: np.ndarray | None) -> np.ndarray:  # fmt: skip
    """``T_base_frame`` of a link or a sensor (its parent chain to a link) by the oracle;
    the floating base's frame is the identity."""
    if frame in layout.sensors:
        sensor = layout.sensors[frame]
        parent = _pose(layout, reading, values, sensor.parent, base)
        return parent @ np.asarray(sensor.T_parent_sensor.matrix)
    if frame in reading.by_child or frame == reading.tree.root:
        return reading.link_pose(values, frame, base)
    return np.eye(4)  # the base frame of a floating base ("world")


def pose_difference(A: np.ndarray, B: np.ndarray) -> tuple[float, float]:
    """``(|t_A - t_B| [m], angle of R_A^T R_B [rad])`` of two 4x4 poses."""
    dp = float(np.linalg.norm(A[:3, 3] - B[:3, 3]))
    c = (np.trace(A[:3, :3].T @ B[:3, :3]) - 1.0) / 2.0
    R = A[:3, :3].T @ B[:3, :3]
    s = 0.5 * np.linalg.norm([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
    return dp, float(np.arctan2(s, c))


def oracle_error(
    text: str,
    layout: RobotLayout,
    values: np.ndarray,
    base: np.ndarray | None,
    target: np.ndarray,
    frames: tuple[str, str],
) -> tuple[float, float]:
    """The oracle's ``(position [m], rotation [rad])`` error of values (dof,) [rad or m]:
    its ``T_ref_frame`` (``frames = (ref, frame)``) against ``target`` (4, 4) [m].
    ``text``: the robot's URDF; ``base``: a floating base's ``T_base_root`` or None."""
    reading = _reading(text)
    tree = reading.tree
    values_by_name = joint_values(tree.name, tree.joints, reading.by_name,
                                  _oracle_values(layout, values))  # fmt: skip
    ref, frame = frames
    T_base_ref = _pose(layout, reading, values_by_name, ref, base)
    T_base_frame = _pose(layout, reading, values_by_name, frame, base)
    return pose_difference(target, np.linalg.solve(T_base_ref, T_base_frame))
