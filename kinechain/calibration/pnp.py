"""Each pixel sample's board pose ``T_camera_target``, for the closed-form start only.

The pixels are undistorted through the camera model (to normalised coordinates), a planar
board's pose is read from its homography (Zhang's decomposition) and a non-planar target's
from the direct linear transform of its 3x4 projection; each is then refined on the sample's
own reprojection error (:mod:`kinechain.calibration.refine` with the camera alone). The
refinement proper fits every sample at once; this only has to start it near the answer.
"""

from __future__ import annotations

import numpy as np

import kinechain.calibration.refine as refine
from kinechain.calibration.lie import inverse, project_so3
from kinechain.errors import CalibrationError

__all__ = ["PLANARITY_TOLERANCE_M", "MIN_POINTS", "board_poses", "linear_pose"]

#: A target whose points lie within this of their best-fit plane is planar [m].
PLANARITY_TOLERANCE_M = 1e-9

#: Fewest points found per sample (a planar target's homography takes four).
MIN_POINTS = 4

#: Levenberg-Marquardt iterations of each sample's own refinement.
PNP_ITERATIONS = 20


def board_poses(samples) -> np.ndarray:
    """``T_camera_target`` (N, 4, 4) [m] of each pixel sample."""
    uv, B, cam = samples.pixels, samples.board, samples.intrinsics
    out = np.empty((len(uv), 4, 4))
    for i, rows in enumerate(uv):
        seen = np.isfinite(rows).all(axis=1)
        if seen.sum() < MIN_POINTS:
            raise CalibrationError(
                f"sample {i}: {int(seen.sum())} board points found; a pixel sample needs at "
                f"least {MIN_POINTS} (drop the sample or detect more of the board)"
            )
        xy = np.array(cam.undistort(rows[seen]).xy)
        T = linear_pose(B[seen], xy)
        model = refine.Model(np.eye(4)[None], pixels=rows[None], board=B, camera=cam)
        sig = np.concatenate([[1.0], np.zeros(36)])  # one pixel deviation, no jitter
        try:
            fit = refine.fit(model, inverse(T), np.eye(4), sig, np.ones(1), PNP_ITERATIONS, True)
            T = inverse(fit.X)
        except CalibrationError:
            pass  # the linear pose stands: the joint refinement starts from it
        out[i] = T
    return out


def linear_pose(B: np.ndarray, xy: np.ndarray) -> np.ndarray:
    """``T_camera_target`` (4, 4) of points ``B`` (K, 3) seen at normalised ``xy`` (K, 2)."""
    c = B.mean(axis=0)
    _, s, Vt = np.linalg.svd(B - c)
    if s[-1] <= PLANARITY_TOLERANCE_M * max(1.0, np.sqrt(len(B))):
        return _planar(B, xy, c, Vt)
    if len(B) < 6:
        raise CalibrationError("a non-planar target needs at least 6 points per sample")
    rows = []
    for (X, Y, Z), (x, y) in zip(B, xy):
        p = [X, Y, Z, 1.0]
        rows.append([*p, 0, 0, 0, 0, *(-x * np.array(p))])
        rows.append([0, 0, 0, 0, *p, *(-y * np.array(p))])
    P = np.linalg.svd(np.array(rows))[2][-1].reshape(3, 4)
    scale = np.cbrt(np.linalg.det(P[:, :3]))
    P = P / scale
    T = np.eye(4)
    T[:3, :3] = project_so3(P[:, :3])
    T[:3, 3] = P[:, 3]
    return T


def _planar(B: np.ndarray, xy: np.ndarray, c: np.ndarray, Vt: np.ndarray) -> np.ndarray:
    """Zhang: the homography of the plane's coordinates to ``xy``, decomposed."""
    R_tp = Vt.T  # target <- plane: columns are the plane's axes, the third its normal
    if np.linalg.det(R_tp) < 0:
        R_tp[:, 2] *= -1.0
    uv = (B - c) @ R_tp[:, :2]
    rows = []
    for (u, v), (x, y) in zip(uv, xy):
        rows.append([u, v, 1, 0, 0, 0, -x * u, -x * v, -x])
        rows.append([0, 0, 0, u, v, 1, -y * u, -y * v, -y])
    H = np.linalg.svd(np.array(rows))[2][-1].reshape(3, 3)
    H /= np.linalg.norm(H[:, 0])
    if H[2, 2] < 0:  # the plane's origin in front of the camera
        H = -H
    r1, r2 = H[:, 0], H[:, 1] / np.linalg.norm(H[:, 1]) * 1.0
    R_cp = project_so3(np.column_stack([r1, r2, np.cross(r1, r2)]))
    t = H[:, 2] * 2.0 / (np.linalg.norm(H[:, 0]) + np.linalg.norm(H[:, 1]))
    T_cp = np.eye(4)
    T_cp[:3, :3], T_cp[:3, 3] = R_cp, t
    T_tp = np.eye(4)
    T_tp[:3, :3], T_tp[:3, 3] = R_tp, c
    return T_cp @ inverse(T_tp)
