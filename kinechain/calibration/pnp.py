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
from kinechain.calibration.lie import exp_so3, inverse, project_so3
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
        out[i] = linear_pose(B[seen], np.array(cam.undistort(rows[seen]).xy))
    return _refined(out, uv, B, cam)


def _refined(T: np.ndarray, uv: np.ndarray, B: np.ndarray, cam) -> np.ndarray:
    """Each sample's pose refined on its own reprojection error, all samples at once
    (Levenberg-Marquardt per sample, a step kept only where it lowers that sample's error;
    a sample that cannot start keeps its linear pose)."""
    ones = np.eye(4)
    model = refine.Model(T, pixels=uv, board=B, camera=cam)
    sig = np.array([1.0, 0.0])  # one pixel deviation, no jitter
    lam = np.full(len(T), 1e-6)

    def terms(model):
        with np.errstate(invalid="ignore"):
            H, g, c = refine.sample_terms(model, model.residuals(ones, ones, True), sig)
        ok = np.isfinite(c) & np.isfinite(H).all(axis=(1, 2)) & np.isfinite(g).all(axis=1)
        H = np.where(ok[:, None, None], H[:, 6:, 6:], np.eye(6))
        return H, np.where(ok[:, None], g[:, 6:], 0.0), np.where(ok, c, np.inf)

    H, g, cost = terms(model)
    for _ in range(PNP_ITERATIONS):
        D = lam[:, None, None] * (np.eye(6) * np.maximum(np.diagonal(H, 0, 1, 2), 1e-12)[:, None])
        d = -np.linalg.solve(H + D, g[..., None])[..., 0]
        if (-np.einsum("ni,ni->n", g, d) < refine.DECREASE_TOLERANCE).all():
            break
        moved = T.copy()
        moved[:, :3, :3] = T[:, :3, :3] @ exp_so3(d[:, :3])
        moved[:, :3, 3] += np.einsum("nij,nj->ni", T[:, :3, :3], d[:, 3:])
        trial = refine.Model(moved, pixels=uv, board=B, camera=cam)
        Hn, gn, cn = terms(trial)
        better = cn <= cost
        T = np.where(better[:, None, None], moved, T)
        H = np.where(better[:, None, None], Hn, H)
        g = np.where(better[:, None], gn, g)
        cost = np.where(better, cn, cost)
        lam = np.clip(np.where(better, lam / 10.0, lam * 10.0), 1e-12, 1e12)
    T[:, :3, :3] = [project_so3(R) for R in T[:, :3, :3]]
    return T


def linear_pose(B: np.ndarray, xy: np.ndarray) -> np.ndarray:
    """``T_camera_target`` (4, 4) of points ``B`` (K, 3) seen at normalised ``xy`` (K, 2)."""
    c = B.mean(axis=0)
    _, s, Vt = np.linalg.svd(B - c, full_matrices=False)
    if s[-1] <= PLANARITY_TOLERANCE_M * max(1.0, np.sqrt(len(B))):
        return _planar(B, xy, c, Vt)
    if len(B) < 6:
        raise CalibrationError("a non-planar target needs at least 6 points per sample")
    rows = []
    for (X, Y, Z), (x, y) in zip(B, xy):
        p = [X, Y, Z, 1.0]
        rows.append([*p, 0, 0, 0, 0, *(-x * np.array(p))])
        rows.append([0, 0, 0, 0, *p, *(-y * np.array(p))])
    P = _null_vector(np.array(rows)).reshape(3, 4)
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
    H = _null_vector(np.array(rows)).reshape(3, 3)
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


def _null_vector(rows: np.ndarray) -> np.ndarray:
    """The right singular vector of the smallest singular value (zero rows added to a wide
    system, which leave its null space as it is)."""
    pad = max(rows.shape[1] - rows.shape[0], 0)
    M = np.vstack([rows, np.zeros((pad, rows.shape[1]))]) if pad else rows
    return np.linalg.svd(M, full_matrices=False)[2][-1]
