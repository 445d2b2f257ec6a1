"""Planar joints: where their plane lies, and the rate of their coordinates.

A URDF planar joint moves its child in the plane through the joint origin whose normal is
the joint's unit ``<axis>`` n (in the joint frame, after ``<origin>``; the URDF default
(1, 0, 0) when absent): two translations in the plane and a rotation about n. kinechain
gives it three values, in this order (:data:`~kinechain.layout.joint_types.PLANAR_COORDINATES`):

* ``NAME:x`` [m] and ``NAME:y`` [m]: the translation ``x u + y v`` along the plane's axes;
* ``NAME:yaw`` [rad]: the rotation about n (unlimited, and wrapping, like a continuous joint),

so ``T_joint_child = [R(n, yaw) | x u + y v]``. The coordinates are unlimited: a ``<limit>`` on
a planar joint is not read (one pair of bounds means nothing for three coordinates, and
Pinocchio's parser does not read it either). The URDF does not say which in-plane axes
``(u, v)`` to use; kinechain's (and its oracle's) are the images of x and y under the
shortest rotation ``R_n`` taking z onto n (:func:`plane_rotation`): for n = z they are x and
y, so the coordinates are Pinocchio's own ``(x, y, yaw)``; for n = -z, ``R_n`` is the half
turn about x (``u = x``, ``v = -y``).

Pinocchio's ``JointModelPlanar`` always moves in its own XY plane (its URDF parser drops the
axis). :func:`orient_planar_joints` therefore turns each planar joint's frame by ``R_n``
after Pinocchio built the model: the joint placement becomes ``M R_n`` and everything
attached to the joint (child joints, frames, the body inertia) is re-expressed by
``R_n^T``. The child link's pose is then ``M R_n [Rz(yaw) | (x, y, 0)] R_n^T = M [R(n, yaw) |
x u + y v]``: the URDF's motion. Pinocchio's ``q`` slice of the joint is ``(x, y, cos yaw,
sin yaw)``; its ``v`` slice ``(vx, vy, wz)`` is the velocity in the moving (turned) frame,
``(vx, vy) = Rz(yaw)^T (dx/dt, dy/dt)``: :func:`turn_planar_columns` maps Jacobian columns
from Pinocchio's ``v`` to the coordinates' rates.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from typing import Any

import numpy as np
import pinocchio as pin

from kinechain.layout.joint_types import PLANAR_COORDINATES, value_names

__all__ = ["plane_rotation", "orient_planar_joints", "planar_slot_fields", "turn_planar_columns"]


def plane_rotation(axis: Sequence[float]) -> np.ndarray:
    """``R_n`` (3, 3): the shortest rotation taking z onto the unit normal ``axis``; its
    columns are the plane's axes ``(u, v, n)`` in the joint frame (right-handed).

    Rodrigues' formula about ``k = z x n`` with ``cos = n_z`` and ``sin = |z x n|``; the
    ``1 - cos`` factor is taken as ``sin^2 / (1 + cos)`` where ``cos > 0`` (no cancellation
    near n = z). At n = -z (no unique shortest rotation) it is the half turn about x.
    """
    n = np.asarray(axis, dtype=float).reshape(3)
    n = n / np.linalg.norm(n)
    c, s = float(n[2]), math.hypot(float(n[0]), float(n[1]))
    if s == 0.0:
        return np.eye(3) if c > 0.0 else np.diag([1.0, -1.0, -1.0])
    kx, ky = -n[1] / s, n[0] / s  # z x n, normalised (its z component is 0)
    K = np.array([[0.0, 0.0, ky], [0.0, 0.0, -kx], [-ky, kx, 0.0]])
    one_minus_c = s * s / (1.0 + c) if c > 0.0 else 1.0 - c
    return np.eye(3) + s * K + one_minus_c * (K @ K)


def orient_planar_joints(model: pin.Model, planar: Iterable[tuple[str, Sequence[float]]]) -> None:
    """Turn the frame of each planar joint ``(name, unit axis)`` of ``model`` (built by
    Pinocchio's URDF parser, not yet shared) so that its plane has the URDF normal.

    Changes ``model`` in place: ``jointPlacements[j] <- jointPlacements[j] R_n``; every
    child joint's placement and every frame on joint ``j`` but the joint's own
    ``<- R_n^T ...``; the body inertia of joint ``j`` re-expressed in the turned frame.
    """
    for name, axis in planar:
        R = plane_rotation(axis)
        if np.array_equal(R, np.eye(3)):
            continue  # normal z: Pinocchio's plane already
        turn = pin.SE3(R, np.zeros(3))
        back = turn.inverse()
        j = model.getJointId(name)
        model.jointPlacements[j] = model.jointPlacements[j] * turn
        for k in range(j + 1, model.njoints):
            if model.parents[k] == j:
                model.jointPlacements[k] = back * model.jointPlacements[k]
        for f in range(model.nframes):
            frame = model.frames[f]
            if frame.parentJoint == j and frame.type != pin.FrameType.JOINT:
                frame.placement = back * frame.placement
                model.frames[f] = frame
        model.inertias[j] = model.inertias[j].se3Action(back)


def planar_slot_fields(name: str, jid: int, idx_q: int, idx_v: int) -> list[dict[str, Any]]:
    """The fields (but ``column``) of planar joint ``name``'s three layout slots: ``x``, ``y``
    (prismatic-like, Pinocchio's ``q[idx_q]``, ``q[idx_q + 1]``) and ``yaw`` (continuous-like,
    its ``(cos, sin)`` at ``q[idx_q + 2 : idx_q + 4]``), each unlimited, ``v`` in order."""
    names = value_names(name, "planar")
    return [
        dict(
            name=coordinate, type=like, pin_id=jid, idx_q=idx_q + k, idx_v=idx_v + k,
            multiplier=1.0, offset=0.0, lower=-math.inf, upper=math.inf, planar=name,
        )
        for k, (coordinate, (_, like)) in enumerate(zip(names, PLANAR_COORDINATES))
    ]  # fmt: skip


def turn_planar_columns(
    J: np.ndarray, q: np.ndarray, blocks: Sequence[tuple[int, int]]
) -> np.ndarray:
    """``J`` (6, dof) with each planar joint's ``x``, ``y`` columns made coordinate rates.

    ``J`` holds Pinocchio's columns for the joint's ``(vx, vy)`` at ``(column, column + 1)``
    (the layout's velocity map is the identity there); ``blocks`` gives each planar joint's
    ``(idx_q, column)``. With ``(vx, vy) = Rz(yaw)^T (dx, dy)``, the ``x`` column is
    ``cos J_vx - sin J_vy`` and the ``y`` column ``sin J_vx + cos J_vy``. Changes ``J`` in
    place and returns it.
    """
    for idx_q, col in blocks:
        c, s = float(q[idx_q + 2]), float(q[idx_q + 3])
        vx, vy = J[:, col].copy(), J[:, col + 1].copy()
        J[:, col] = c * vx - s * vy
        J[:, col + 1] = s * vx + c * vy
    return J
