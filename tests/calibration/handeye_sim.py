"""Simulated hand-eye data for the calibration tests: a UR5 (registry ``ur5``) whose gripper
poses come from the independent oracle (never from kinechain's forward kinematics), a true
mount chosen by hand, and the camera's measurements computed from them."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

import kinechain as kc
from kinechain.verify import oracle

LINK = "tool0"
#: A configuration with the tool looking down at the table, from which samples are drawn.
Q0 = np.array([0.0, -1.2, 1.5, -1.8, -1.57, 0.0])


def pose(rotvec, xyz) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3] = Rotation.from_rotvec(rotvec).as_matrix()
    T[:3, 3] = xyz
    return T


#: The true eye-in-hand mount T_tool0_camera: 90 degrees about z, 5 cm out, 8 cm forward.
X_EYE_IN_HAND = pose([0.0, 0.0, np.pi / 2], [0.05, -0.02, 0.08])
#: Where the camera sees the board at Q0: 0.5 m along its optical axis, slightly tilted.
T_CAMERA_BOARD_0 = pose([0.1, -0.1, 0.0], [0.0, 0.0, 0.5])
#: The board carried 5 cm beyond the tool (eye-to-hand).
T_TOOL_BOARD = pose([0.0, 0.0, 0.0], [0.0, 0.0, 0.05])


@dataclass
class Sim:
    """One simulated data set: configurations, the true mount ``X`` and target ``Z``, the
    measured ``T_camera_target`` (noisy) and the motions ``A`` (oracle)."""

    Q: np.ndarray
    X: np.ndarray
    Z: np.ndarray
    M: np.ndarray
    setup: str

    def poses(self) -> list:
        return [kc.Transform.from_matrix(m, to_frame="camera", from_frame="board") for m in self.M]

    def samples(self) -> kc.HandEyeSamples:
        return kc.HandEyeSamples.from_poses(self.Q, self.poses())


_TREE = oracle.parse(str(kc.registry()["ur5"].urdf))
_NAMES = ("shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint", "wrist_1_joint",
          "wrist_2_joint", "wrist_3_joint")  # fmt: skip


def oracle_poses(Q: np.ndarray) -> np.ndarray:
    """``T_world_tool0`` (N, 4, 4) by the oracle."""
    return np.array([_TREE.forward_kinematics(dict(zip(_NAMES, q)))[LINK] for q in Q])


G_0 = oracle_poses(Q0[None])[0]
#: The true eye-to-hand mount T_world_camera: looking at the carried board from 0.5 m at Q0.
X_EYE_TO_HAND = G_0 @ T_TOOL_BOARD @ np.linalg.inv(T_CAMERA_BOARD_0)


def simulate(n=12, setup="eye_in_hand", noise=(0.0, 0.0), seed=0, spread=0.35, Q=None) -> Sim:
    """``n`` samples about ``Q0``; ``noise`` = (rotation rad, translation m) of the
    measurements (right perturbation, per axis)."""
    rng = np.random.default_rng(seed)
    Q = Q0 + rng.normal(size=(n, 6)) * spread if Q is None else np.asarray(Q)
    G = oracle_poses(Q)
    if setup == "eye_in_hand":
        X = X_EYE_IN_HAND
        Z = G_0 @ X @ T_CAMERA_BOARD_0  # the board 0.5 m ahead of the camera at Q0
        A = np.linalg.inv(G)
    else:
        X, Z = X_EYE_TO_HAND, T_TOOL_BOARD
        A = G
    M = np.linalg.inv(X) @ A @ Z
    noisy = np.array(
        [m @ pose(rng.normal(size=3) * noise[0], rng.normal(size=3) * noise[1]) for m in M]
    )
    return Sim(Q, X, Z, noisy, setup)


def mount_error(result, X_true) -> np.ndarray:
    """``delta`` (6,) with the estimate (+) delta = truth, the covariance's parameters."""
    T = np.asarray(result.transform)
    R = T[:3, :3]
    omega = Rotation.from_matrix(R.T @ X_true[:3, :3]).as_rotvec()
    return np.concatenate([omega, R.T @ (X_true[:3, 3] - T[:3, 3])])


#: A distorted camera (plumb_bob), 640 x 480.
CAMERA = kc.CameraIntrinsics(
    fx=600.0, fy=605.0, cx=322.0, cy=238.0, width=640, height=480,
    distortion=(-0.12, 0.05, 0.001, -0.0008, 0.0),
)  # fmt: skip


def board(rows=6, cols=8, square=0.03) -> np.ndarray:
    """A checkerboard's inner corners (rows x cols, K, 3) [m], z = 0, centred."""
    u, v = np.meshgrid(np.arange(cols) * square, np.arange(rows) * square)
    B = np.stack([u.ravel(), v.ravel(), np.zeros(u.size)], axis=1)
    return B - [B[:, 0].mean(), B[:, 1].mean(), 0.0]


def project_cv2(M: np.ndarray, B: np.ndarray, camera=CAMERA) -> np.ndarray:
    """Pixels (N, K, 2) of the board at poses ``M`` (N, 4, 4), by OpenCV's projectPoints."""
    import cv2

    K, D = camera.to_opencv()
    out = []
    for m in M:
        rvec = Rotation.from_matrix(m[:3, :3]).as_rotvec()
        uv, _ = cv2.projectPoints(B, rvec, m[:3, 3], K, D)
        out.append(uv.reshape(-1, 2))
    uv = np.array(out)
    inside = (
        (uv > -0.5).all(axis=2)
        & (uv[..., 0] < camera.width - 0.5)
        & (uv[..., 1] < camera.height - 0.5)
    )
    uv[~inside] = np.nan  # corners outside the image are not found
    return uv
