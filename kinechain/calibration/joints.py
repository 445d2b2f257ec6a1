"""The joint readings' noise seen by a hand-eye calibration: each sample's motion ``A_i``
comes from forward kinematics at measured joint values, so a reading's error moves the
motion by its joint Jacobian.

With ``T_<base>_<link> = G(q)`` and the body Jacobian ``J_b`` of ``link`` (rotation rows
first here, (6, dof)), ``G(q + dq) = G(q) Exp(J_b dq)``: the true motion is the measured
one times ``Exp(e)`` on the right, ``e = -J_b dq`` for eye-to-hand (``A = G``) and
``e = Ad(G) J_b dq`` for eye-in-hand (``A = G^-1``). :func:`jitter_basis` gives ``L_i``
(N, 6, dof) with ``cov(e_i) = L_i L_i^T`` for joint deviations ``sigma_q``.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from kinechain.calibration.lie import adjoint
from kinechain.errors import CalibrationError

__all__ = ["jitter_basis", "joint_deviations"]


def _joint_values(robot: Any, samples: Any) -> tuple[Any, np.ndarray]:
    conf = samples.configurations
    if isinstance(conf, np.ndarray):
        return robot, conf
    return (robot if robot is not None else conf[0].robot), np.array([s.values for s in conf])


def joint_deviations(joint_noise: Any, dof: int) -> np.ndarray:
    """The joints' deviations (dof,) [rad or m] of ``CalibrationOptions.joint_noise`` (one
    number for every joint, or one per joint)."""
    s = np.array(joint_noise, dtype=float).reshape(-1)
    if len(s) == 1:
        return np.full(dof, float(s[0]))
    if len(s) != dof:
        raise CalibrationError(
            f"CalibrationOptions(joint_noise=...) has {len(s)} deviations for a robot of "
            f"{dof} joints: give one number, or one per joint in robot.joint_names order"
        )
    return s


def jitter_basis(
    robot: Any, samples: Any, link: str, setup: str, G: np.ndarray, joint_noise: Any,
    check_limits: bool,
) -> tuple[np.ndarray | None, np.ndarray | None]:  # fmt: skip
    """``(L, deviations)``: ``L`` (N, 6, dof) the right perturbation of each sample's motion
    per unit joint noise, scaled by ``joint_noise`` (given deviations [rad or m]) or by 1
    (``joint_noise=None``: the scale is estimated); None where every deviation is 0."""
    robot, Q = _joint_values(robot, samples)
    J = np.array(robot.jacobian_batch(Q, link, expressed_in=link, check_limits=check_limits))
    J = np.concatenate([J[:, 3:], J[:, :3]], axis=1)  # (omega, v) rows, the body Jacobian
    if setup == "eye_in_hand":
        J = adjoint(G) @ J
    dev = np.ones(J.shape[2]) if joint_noise is None else joint_deviations(joint_noise, J.shape[2])
    if not dev.any():
        return None, dev
    return J * dev, dev
