"""The Pinocchio reference path: every frame's pose and a frame's Jacobian at one ``q``.

The kernels (:mod:`kinechain.batch`) serve every query of a :class:`Robot`; Pinocchio stays
the reference they are checked against (``kinechain check`` compares both with the
independent oracle). Each function computes in the calling thread's own Pinocchio ``Data``
(:meth:`RobotLayout.pinocchio_data`), so any number of threads may share one layout, and
every array it returns is a copy (Pinocchio's ``SE3`` objects are references into mutable
data). ``q`` is Pinocchio's configuration vector, shape ``(model.nq,)``
(:meth:`Robot.q`); ``layout`` is a :class:`~kinechain.layout.robot_layout.RobotLayout`
(duck-typed: this module does not import it).
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pinocchio as pin

from kinechain.layout.planar import turn_planar_columns

__all__ = ["frame_jacobian", "frame_matrices", "joint_placements"]


def joint_placements(layout: Any, q: np.ndarray) -> np.ndarray:
    """``T_base_joint`` of every Pinocchio joint (universe first), shape (njoints, 4, 4) [m]."""
    data = layout.pinocchio_data()  # this thread's own data: Pinocchio writes into it
    pin.forwardKinematics(layout.model, data, q)
    # tolist() hands over every SE3 in one call; .homogeneous copies each one out
    return np.array([M.homogeneous for M in data.oMi.tolist()])


def frame_matrices(layout: Any, q: np.ndarray) -> np.ndarray:
    """``T_base_frame`` of every frame of ``layout`` (``frame_names`` order), a new
    array of shape (F, 4, 4) [m]."""
    data = layout.pinocchio_data()
    pin.framesForwardKinematics(layout.model, data, q)
    # no overflow check: URDF origins, joint values and base poses are bounded by
    # MAX_MAGNITUDE when they come in, so no pose can leave float64's range
    oMf = data.oMf.tolist()
    return np.array([oMf[i].homogeneous for i in layout.pin_frame_ids])


def frame_jacobian(
    layout: Any, q: np.ndarray, frame: str, expressed_in: str, include_base: bool
) -> tuple[np.ndarray, np.ndarray]:
    """``(J, poses)``: the geometric Jacobian of ``frame``'s origin, both halves in
    ``expressed_in``'s axes, shape (6, dof) (``include_base``: (6, 6 + dof), the floating
    base's six columns first), mimic joints folded into their leaders and planar columns
    made coordinate rates; and every frame's pose (F, 4, 4) [m] at ``q``."""
    k, ke = layout.index(frame), layout.index(expressed_in)
    model, data = layout.model, layout.pinocchio_data()
    # every frame's placement first (computeFrameJacobian moves only the frame's own
    # branch of the tree), then the Jacobian, which recomputes that branch identically
    poses = frame_matrices(layout, q)
    J = pin.computeFrameJacobian(model, data, q, layout.pin_frame_ids[k], pin.LOCAL)
    J = np.asarray(J).reshape(6, model.nv)  # Pinocchio gives (6,) when nv == 1
    folded = J @ layout.velocity_map
    if layout.planar_blocks:  # Pinocchio's planar (vx, vy) turn with yaw
        turn_planar_columns(folded, q, layout.planar_blocks)
    if include_base:
        folded = np.hstack((J[:, :6], folded))
    R = poses[ke, :3, :3].T @ poses[k, :3, :3]  # R_out_frame
    return np.vstack((R @ folded[:3], R @ folded[3:])), poses
