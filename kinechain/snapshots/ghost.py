"""The source document's "wrong order" bug, computed: where detections land when the
base-from-sensor chain is composed wrongly (drawn by a snapshot as a red "ghost")."""

from __future__ import annotations

from typing import Any

import numpy as np

from kinechain.errors import KinechainError
from kinechain.snapshots.inputs import as_points, as_state

__all__ = ["GHOST_BUGS", "wrong_order_ghost", "chain_to"]

#: What ``wrong_order_ghost(bug=...)`` accepts.
GHOST_BUGS: tuple[str, ...] = ("reversed", "inverted")


def chain_to(robot: Any, frame: str, poses: Any) -> list[np.ndarray]:
    """The transforms ``T_base_l1, T_l1_l2, ..., T_ln_frame`` (each 4x4 [m]) along the
    tree from the base frame to ``frame``, at ``poses`` (the robot's :class:`RobotState`)."""
    robot.layout.index(frame)  # FrameNotFoundError with suggestions
    sensors = robot.sensors
    parent_of = {j.child: j.parent for j in robot.source.urdf.joints}
    names = [frame]
    node = sensors[frame].parent if frame in sensors else frame
    if frame in sensors:
        names.append(node)
    while node in parent_of:
        node = parent_of[node]
        names.append(node)
    if robot.base_frame != robot.source.urdf.root and frame != robot.base_frame:
        names.append(robot.base_frame)
    names.reverse()  # base first
    chain = []
    for a, b in zip(names, names[1:]):
        Ta, Tb = np.asarray(poses[a].matrix), np.asarray(poses[b].matrix)
        chain.append(np.linalg.solve(Ta, Tb))  # T_a_b = T_base_a^-1 T_base_b
    return chain


def wrong_order_ghost(
    state: Any,
    sensor: str,
    p_sensor: Any,
    *,
    bug: str = "reversed",
) -> np.ndarray:
    """Where detections land when the base-from-sensor chain is composed wrongly [m].

    The right answer is ``p_base = T_base_sensor p_sensor`` with
    ``T_base_sensor = T_base_l1 T_l1_l2 ... T_ln_sensor`` (each factor the pose
    of a link, or of the sensor, in its parent at ``state``).

    Args:
        state: the configuration: a :class:`~kinechain.robot.state.RobotState`
            (``robot.at(joints)``), or a Robot or a name/path for :func:`kinechain.load`,
            at its neutral configuration.
        sensor: the frame the detections are in (a sensor or any frame).
        p_sensor: points in that frame [m], shape (3,) or (N, 3).
        bug: ``"reversed"`` (default; the source document's "wrong order"):
            the same factors multiplied in reversed order,
            ``T_ln_sensor ... T_l1_l2 T_base_l1``; ``"inverted"``: the inverse
            ``T_sensor_base`` applied in place of ``T_base_sensor``.

    Returns:
        The wrong points in the base frame [m], the shape of ``p_sensor``.
        With every rotation the identity the ``"reversed"`` ghost coincides with
        the right answer (translations commute), as the document notes.
    """
    if bug not in GHOST_BUGS:
        raise KinechainError(
            f"wrong_order_ghost: bug must be one of {list(GHOST_BUGS)}, got {bug!r}"
        )
    p = np.array(p_sensor, dtype=float)
    single = p.shape == (3,)
    P = as_points(p, "p_sensor")
    poses = as_state(state)
    robot = poses.robot
    if bug == "reversed":
        M = np.eye(4)
        for T in reversed(chain_to(robot, sensor, poses)):
            M = M @ T
    else:
        robot.layout.index(sensor)
        M = np.linalg.inv(np.asarray(poses[sensor].matrix))
    out = P @ M[:3, :3].T + M[:3, 3]
    return out[0] if single else out
