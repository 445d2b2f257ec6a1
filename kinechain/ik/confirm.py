"""The independent check of every answer: the oracle's pose error of a solution.

The oracle (:mod:`kinechain.verify.oracle`) reads the URDF text itself and composes plain
4x4 matrices; it shares no code with the solver's chain. Here its reading of the URDF (joints
with their origins, axes and mimic relations), its joint values (mimic joints derived) and its
joint motions compose the chains of the target's frame and of the solved frame at the answer,
the joints between each and the root only (sensor frames: their parent's pose times their
``T_parent_sensor``), and ``T_ref_frame`` is compared with the target as given. Readings are
kept per thread, with each link's chain of origin matrices.
"""

from __future__ import annotations

import math
import threading
from collections.abc import Mapping
from typing import Any

import numpy as np

import kinechain.verify.oracle as oracle
from kinechain.layout.robot_layout import RobotLayout
from kinechain.verify.oracle_geometry import rotation_motion, unit_axis
from kinechain.verify.oracle_values import joint_values

__all__ = ["MAX_TREES", "oracle_error", "pose_difference"]

#: Parsed URDF texts kept per thread.
MAX_TREES = 8

_LOCAL = threading.local()


class _Reading:
    """The oracle's reading of one URDF text: its tree, joints by name and by child link,
    and each link's chain from the root, read once: the moving joints in order, each with
    the product of the origins ``T_parent_joint`` since the previous moving joint (fixed
    joints folded in) and its unit axis, and the fixed origins after the last one."""

    def __init__(self, text: str) -> None:
        self.tree = oracle.parse(text)
        self.by_name = {j.name: j for j in self.tree.joints}
        self.by_child = {j.child: j for j in self.tree.joints}
        self.chains: dict[str, tuple[list[tuple[Any, ...]], np.ndarray]] = {}
        self.needs: dict[tuple[str, ...], frozenset[str]] = {}

    def _chain(self, link: str) -> tuple[list[tuple[Any, ...]], np.ndarray]:
        chain = self.chains.get(link)
        if chain is None:
            joints, up = [], link
            while up in self.by_child:
                joints.append(self.by_child[up])
                up = joints[-1].parent
            steps: list[tuple[Any, ...]] = []
            pending = np.eye(4)
            for joint in reversed(joints):
                pending = pending @ oracle.origin_matrix(joint.xyz, joint.rpy)
                if joint.type == "fixed":
                    continue
                axis = unit_axis(joint.axis) if joint.type in ("revolute", "continuous") else None
                steps.append((joint, pending, axis))
                pending = np.eye(4)
            chain = self.chains[link] = (steps, pending)
        return chain

    def needed(self, frames: tuple[str, ...]) -> frozenset[str]:
        """The joints whose values move ``frames`` (links): their chains' moving joints and
        the leaders those mimic, transitively."""
        names = self.needs.get(frames)
        if names is None:
            todo = [j.name for f in frames for j, _, _ in self._chain(f)[0]]
            found: set[str] = set()
            while todo:
                name = todo.pop()
                if name not in found:
                    found.add(name)
                    mimic = self.by_name[name].mimic
                    todo += [] if mimic is None else [mimic.leader]
            names = self.needs[frames] = frozenset(found)
        return names

    def link_pose(
        self, values: Mapping[str, Any], link: str, base: np.ndarray | None
    ) -> np.ndarray:
        """``T_base_link`` (4, 4): the joints from the root to ``link``, composed."""
        steps, tail = self._chain(link)
        T = np.eye(4) if base is None else np.array(base, np.float64)
        for joint, origin, axis in steps:
            value = values.get(joint.name)
            if axis is not None:
                motion = rotation_motion(axis, 0.0 if value is None else float(value))
            else:
                motion = oracle.motion_matrix(joint.type, joint.axis, value)
            T = T @ origin @ motion
        return T @ tail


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


def _link_of(layout: RobotLayout, reading: _Reading, frame: str) -> str | None:
    """The link whose chain places ``frame`` (a sensor's parent link), or None for the
    floating base's frame ("world")."""
    while frame in layout.sensors:
        frame = layout.sensors[frame].parent
    return frame if frame in reading.by_child or frame == reading.tree.root else None


def _pose(layout: RobotLayout, reading: _Reading, values: Mapping[str, Any], frame: str,
          base: np.ndarray | None) -> np.ndarray | None:  # fmt: skip
    """``T_base_frame`` of a link or a sensor (its parent chain to a link) by the oracle;
    None for the identity: the floating base's frame, or the root without a base pose."""
    if frame in layout.sensors:
        sensor = layout.sensors[frame]
        parent = _pose(layout, reading, values, sensor.parent, base)
        T = np.asarray(sensor.T_parent_sensor.matrix)
        return np.array(T, np.float64) if parent is None else parent @ T
    if frame == reading.tree.root and base is None:
        return None
    if frame in reading.by_child or frame == reading.tree.root:
        return reading.link_pose(values, frame, base)
    return None  # the base frame of a floating base ("world")


def pose_difference(A: np.ndarray, B: np.ndarray) -> tuple[float, float]:
    """``(|t_A - t_B| [m], angle of R_A^T R_B [rad])`` of two 4x4 poses."""
    dx, dy, dz = (A[:3, 3] - B[:3, 3]).tolist()
    (r00, r01, r02), (r10, r11, r12), (r20, r21, r22) = (A[:3, :3].T @ B[:3, :3]).tolist()
    c = (r00 + r11 + r22 - 1.0) / 2.0
    s = 0.5 * math.sqrt((r21 - r12) ** 2 + (r02 - r20) ** 2 + (r10 - r01) ** 2)
    return math.sqrt(dx * dx + dy * dy + dz * dz), math.atan2(s, c)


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
    ref, frame = frames
    links = tuple(x for x in (_link_of(layout, reading, f) for f in frames) if x is not None)
    needed = reading.needed(links)
    given = {k: v for k, v in _oracle_values(layout, values).items() if k in needed}
    values_by_name = joint_values(tree.name, tree.joints, reading.by_name, given)
    T_base_frame = _pose(layout, reading, values_by_name, frame, base)
    T_base_ref = _pose(layout, reading, values_by_name, ref, base)
    T_ref_frame = np.eye(4) if T_base_frame is None else T_base_frame
    if T_base_ref is not None:
        T_ref_frame = np.linalg.solve(T_base_ref, T_ref_frame)
    return pose_difference(target, T_ref_frame)
