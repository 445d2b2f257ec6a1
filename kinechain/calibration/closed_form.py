"""Closed-form starts of the hand-eye problem, one table of methods (:data:`CLOSED_FORMS`).

Both set-ups are written as one measurement model: sample ``i`` measures
``M_i = X^-1 A_i Z`` (``T_camera_target``), with

- eye-in-hand: ``X = T_link_camera``, ``A_i = T_base_link(q_i)^-1``, ``Z = T_base_target``;
- eye-to-hand: ``X = T_base_camera``, ``A_i = T_base_link(q_i)``, ``Z = T_link_target``.

Eliminating ``Z`` between samples ``i`` and ``j`` gives the relative-motion equation
``alpha X = X beta`` with ``alpha = A_j A_i^-1`` and ``beta = M_j M_i^-1`` (every pair
``i < j``). A method solves it for the rotation of ``X`` (Park and Martin: the rotation
vectors, ``log alpha = R_X log beta``, fitted in the least-squares sense by SVD; quaternion:
``q_alpha q_X = q_X q_beta`` as one homogeneous linear system, as Horaud and Dornaika), then
the translation of ``X`` by linear least squares on ``(R_alpha - I) t_X = R_X t_beta -
t_alpha``, then ``Z`` as the mean of ``A_i^-1 X M_i``. A new method is one function of
``(alpha, beta)`` returning ``R_X`` plus its row in :data:`CLOSED_FORMS`.
"""

from __future__ import annotations

from collections.abc import Callable
from types import MappingProxyType

import numpy as np
from scipy.spatial.transform import Rotation

from kinechain.calibration.lie import inverse, log_so3, project_so3

__all__ = ["CLOSED_FORMS", "relative_motions", "solve", "target_pose"]


def relative_motions(A: np.ndarray, M: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(alpha, beta)`` (P, 4, 4) for every pair ``i < j`` of the N samples."""
    i, j = np.triu_indices(len(A), k=1)
    return A[j] @ inverse(A[i]), M[j] @ inverse(M[i])


def park_rotation(alpha: np.ndarray, beta: np.ndarray) -> np.ndarray:
    """Park and Martin: ``R_X`` minimising ``sum |log alpha - R_X log beta|^2`` (SVD)."""
    a, b = log_so3(alpha[:, :3, :3]), log_so3(beta[:, :3, :3])
    U, _, Vt = np.linalg.svd(b.T @ a)
    D = np.diag([1.0, 1.0, np.sign(np.linalg.det(Vt.T @ U.T)) or 1.0])
    return Vt.T @ D @ U.T


def quaternion_rotation(alpha: np.ndarray, beta: np.ndarray) -> np.ndarray:
    """``q_alpha q_X = q_X q_beta``, stacked and solved by the smallest singular vector."""
    qa = Rotation.from_matrix(alpha[:, :3, :3]).as_quat()  # x, y, z, w
    qb = Rotation.from_matrix(beta[:, :3, :3]).as_quat()
    qa *= np.where(qa[:, 3:] < 0, -1.0, 1.0)
    qb *= np.where(qb[:, 3:] < 0, -1.0, 1.0)
    rows = []
    for p, q in zip(qa, qb):
        rows.append(_left(p) - _right(q))
    _, _, Vt = np.linalg.svd(np.concatenate(rows), full_matrices=False)
    return project_so3(Rotation.from_quat(Vt[-1]).as_matrix())


def _left(q: np.ndarray) -> np.ndarray:
    """``L(q)`` with ``q p = L(q) p`` (xyzw order)."""
    x, y, z, w = q
    return np.array([[w, -z, y, x], [z, w, -x, y], [-y, x, w, z], [-x, -y, -z, w]])


def _right(q: np.ndarray) -> np.ndarray:
    """``R(q)`` with ``p q = R(q) p`` (xyzw order)."""
    x, y, z, w = q
    return np.array([[w, z, -y, x], [-z, w, x, y], [y, -x, w, z], [-x, -y, -z, w]])


#: The closed-form rotation solvers by name: ``(alpha, beta) -> R_X``.
CLOSED_FORMS: MappingProxyType[str, Callable[[np.ndarray, np.ndarray], np.ndarray]] = (
    MappingProxyType({"park": park_rotation, "quaternion": quaternion_rotation})
)


def translation(alpha: np.ndarray, beta: np.ndarray, R_X: np.ndarray) -> np.ndarray:
    """``t_X`` by least squares on ``(R_alpha - I) t_X = R_X t_beta - t_alpha``."""
    C = (alpha[:, :3, :3] - np.eye(3)).reshape(-1, 3)
    d = (beta[:, :3, 3] @ R_X.T - alpha[:, :3, 3]).reshape(-1)
    return np.linalg.lstsq(C, d, rcond=None)[0]


def target_pose(A: np.ndarray, M: np.ndarray, X: np.ndarray) -> np.ndarray:
    """``Z`` as the mean of ``A_i^-1 X M_i`` (rotations averaged and projected on SO(3))."""
    Zs = inverse(A) @ X @ M
    Z = np.eye(4)
    Z[:3, :3] = project_so3(Zs[:, :3, :3].sum(axis=0))
    Z[:3, 3] = Zs[:, :3, 3].mean(axis=0)
    return Z


def solve(method: str, A: np.ndarray, M: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(X, Z)`` (4, 4) of the closed-form ``method`` on ``M_i = X^-1 A_i Z``."""
    alpha, beta = relative_motions(A, M)
    X = np.eye(4)
    X[:3, :3] = CLOSED_FORMS[method](alpha, beta)
    X[:3, 3] = translation(alpha, beta, X[:3, :3])
    return X, target_pose(A, M, X)
