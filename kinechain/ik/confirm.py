"""The independent check of every answer: the oracle's pose error of a solution.

The oracle (:mod:`kinechain.verify.oracle`) reads the URDF text itself and composes plain
4x4 matrices; it shares no code with the solver's chain. Here it evaluates the target's
frame and the solved frame at the answer (sensor frames: their parent's pose times their
``T_parent_sensor``) and compares ``T_ref_frame`` with the target as given. Parsed trees
are kept per thread (the oracle records its last drift on the tree).
"""

from __future__ import annotations

import threading
from collections.abc import Mapping
from typing import Any

import numpy as np

import kinechain.verify.oracle as oracle
from kinechain.layout.robot_layout import RobotLayout

__all__ = ["MAX_TREES", "oracle_error", "pose_difference"]

#: Parsed URDF texts kept per thread.
MAX_TREES = 8

_LOCAL = threading.local()


def _tree(text: str) -> oracle.OracleTree:
    trees: dict[str, oracle.OracleTree] = getattr(_LOCAL, "trees", None) or {}
    _LOCAL.trees = trees
    tree = trees.get(text)
    if tree is None:
        if len(trees) >= MAX_TREES:
            trees.clear()
        tree = trees[text] = oracle.parse(text)
    return tree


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


def _pose(layout: RobotLayout, links: Mapping[str, np.ndarray], frame: str) -> np.ndarray:
    """``T_base_frame`` of a link or a sensor (its parent chain to a link) from the
    oracle's link poses; the floating base's frame is the identity."""
    if frame in links:
        return links[frame]
    if frame in layout.sensors:
        sensor = layout.sensors[frame]
        return _pose(layout, links, sensor.parent) @ np.asarray(sensor.T_parent_sensor.matrix)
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
    links = _tree(text).forward_kinematics(_oracle_values(layout, values), root_pose=base)
    ref, frame = frames
    T_base_ref = _pose(layout, links, ref)
    T_base_frame = _pose(layout, links, frame)
    return pose_difference(target, np.linalg.solve(T_base_ref, T_base_frame))
