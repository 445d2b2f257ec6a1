"""Rotation vectors and the right perturbation the calibration estimates in, vectorised.

A pose ``T = (R, t)`` is perturbed on the right by ``delta = (omega, v)`` (rotation vector
[rad], translation [m], both in the frame ``T`` maps from): ``T (+) delta = (R Exp(omega),
t + R v)``. Every covariance of :mod:`kinechain.calibration` is of ``delta`` in this order.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

__all__ = [
    "SMALL_ANGLE_RAD",
    "exp_so3",
    "log_so3",
    "hat",
    "right_jacobian_inverse",
    "perturb",
    "pose_difference",
    "inverse",
    "adjoint",
    "project_so3",
]

#: Below this angle the series forms of the rotation Jacobians are used [rad].
SMALL_ANGLE_RAD = 1e-6


def exp_so3(omega: np.ndarray) -> np.ndarray:
    """Rotation matrices (..., 3, 3) of rotation vectors (..., 3) [rad]."""
    w = np.asarray(omega, float)
    return Rotation.from_rotvec(w.reshape(-1, 3)).as_matrix().reshape(w.shape[:-1] + (3, 3))


def log_so3(R: np.ndarray) -> np.ndarray:
    """Rotation vectors (..., 3) [rad, angle in [0, pi]] of rotation matrices (..., 3, 3)."""
    M = np.asarray(R, float)
    return Rotation.from_matrix(M.reshape(-1, 3, 3)).as_rotvec().reshape(M.shape[:-2] + (3,))


def hat(w: np.ndarray) -> np.ndarray:
    """Skew matrices (..., 3, 3) with ``hat(w) @ p = w x p``."""
    w = np.asarray(w, float)
    H = np.zeros(w.shape[:-1] + (3, 3))
    H[..., 0, 1], H[..., 0, 2] = -w[..., 2], w[..., 1]
    H[..., 1, 0], H[..., 1, 2] = w[..., 2], -w[..., 0]
    H[..., 2, 0], H[..., 2, 1] = -w[..., 1], w[..., 0]
    return H


def right_jacobian_inverse(phi: np.ndarray) -> np.ndarray:
    """``J_r(phi)^-1`` (..., 3, 3): ``Log(Exp(phi) Exp(d)) = phi + J_r^-1 d`` to first order."""
    phi = np.asarray(phi, float)
    th = np.linalg.norm(phi, axis=-1)[..., None, None]
    H = hat(phi)
    small = th < SMALL_ANGLE_RAD
    ts = np.where(small, 1.0, th)
    c = np.where(small, 1.0 / 12.0, 1.0 / ts**2 - (1.0 + np.cos(ts)) / (2.0 * ts * np.sin(ts)))
    return np.eye(3) + 0.5 * H + c * (H @ H)


def perturb(T: np.ndarray, delta: np.ndarray) -> np.ndarray:
    """``T (+) delta`` (4, 4): ``(R Exp(omega), t + R v)`` for ``delta = (omega, v)``."""
    out = np.eye(4)
    out[:3, :3] = project_so3(T[:3, :3] @ exp_so3(delta[:3]))
    out[:3, 3] = T[:3, 3] + T[:3, :3] @ delta[3:]
    return out


def pose_difference(T_est: np.ndarray, T_true: np.ndarray) -> np.ndarray:
    """``delta`` (6,) with ``T_est (+) delta = T_true``: ``(Log(R_est^T R_true),
    R_est^T (t_true - t_est))`` [rad, m]."""
    R = T_est[:3, :3]
    return np.concatenate([log_so3(R.T @ T_true[:3, :3]), R.T @ (T_true[:3, 3] - T_est[:3, 3])])


def inverse(T: np.ndarray) -> np.ndarray:
    """Inverse of rigid transforms (..., 4, 4)."""
    R = np.swapaxes(T[..., :3, :3], -1, -2)
    out = np.zeros(T.shape)
    out[..., :3, :3] = R
    out[..., :3, 3] = -(R @ T[..., :3, 3, None])[..., 0]
    out[..., 3, 3] = 1.0
    return out


def adjoint(T: np.ndarray) -> np.ndarray:
    """``Ad_T`` (..., 6, 6) of rigid transforms (..., 4, 4) on ``(omega, v)``: a small motion
    ``delta`` on the right of ``T S`` is ``Ad_T delta`` on the left of ``T``'s
    ``(R, t)``-image: ``[[R, 0], [hat(t) R, R]]``."""
    R, t = T[..., :3, :3], T[..., :3, 3]
    out = np.zeros(T.shape[:-2] + (6, 6))
    out[..., :3, :3] = R
    out[..., 3:, 3:] = R
    out[..., 3:, :3] = hat(t) @ R
    return out


def project_so3(M: np.ndarray) -> np.ndarray:
    """The rotation nearest to ``M`` (3, 3) in the Frobenius norm (SVD, det +1)."""
    U, _, Vt = np.linalg.svd(M)
    D = np.diag([1.0, 1.0, np.sign(np.linalg.det(U @ Vt)) or 1.0])
    return U @ D @ Vt
