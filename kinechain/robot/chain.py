"""Pinocchio's forward kinematics at one ``q``: one frame relative to another (the reference
path, which ``StateBuffer`` lookups use on a stored ``q``).

Pinocchio computes the frame placements ``oMf`` (``T_base_frame``): each frame ``f`` is
rigidly attached to a joint ``j`` with a fixed placement ``T_joint_frame``, so
``T_base_frame = T_base_joint @ T_joint_frame``. Every pose leaving this module is a copy
(Pinocchio's ``SE3`` objects are references into mutable data).

Each call reads the robot's :class:`~kinechain.layout.robot_layout.RobotLayout` once (names,
Pinocchio frame ids and the model that belong together, even while a sensor is being
attached) and computes in the calling thread's own Pinocchio ``Data``
(:meth:`RobotLayout.pinocchio_data`), so any number of threads may share one robot.

The robot is a duck-typed argument (this module does not import the Robot class): it
needs ``robot.layout``. Every frame's pose is :func:`kinechain.layout.reference.frame_matrices`.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pinocchio as pin

from kinechain.layout.reference import frame_matrices, joint_placements
from kinechain.transform import Transform

__all__ = ["frame_matrices", "joint_placements", "relative_transform"]


def relative_transform(robot: Any, target: str, source: str, q: np.ndarray) -> Transform:
    """``T_target_source = T_base_target^-1 @ T_base_source`` at Pinocchio configuration ``q``."""
    layout = robot.layout
    ids = layout.frame_ids
    try:
        ft, fs = ids[target], ids[source]
    except (KeyError, TypeError):
        layout.index(target)  # FrameNotFoundError with the nearest names
        layout.index(source)
        raise  # pragma: no cover - index raised
    model = layout.model
    data = layout.pinocchio_data()
    pin.forwardKinematics(model, data, q)
    fixed = layout.identity_frames  # T_base_frame = I: one placement update, no product
    if source in fixed:
        T = pin.updateFramePlacement(model, data, ft).inverse()
    elif target in fixed:
        T = pin.updateFramePlacement(model, data, fs)
    else:
        T_b_t = pin.updateFramePlacement(model, data, ft)
        T = T_b_t.actInv(pin.updateFramePlacement(model, data, fs))
    # .homogeneous is a new array (a copy out of this thread's data)
    return Transform.from_rigid(T.homogeneous, target, source, "m")
