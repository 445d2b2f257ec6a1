"""End to end: images of a checkerboard rendered through a distorted camera model at
configurations of the registry UR5, corners found by OpenCV (findChessboardCorners and
cornerSubPix), calibrated; the recovered mount lies within what the covariance predicts.

Each image is rendered by mapping every pixel back through kinechain's camera model
(undistortion to the ray) onto the board's plane, at the pose the oracle's forward
kinematics and the true mount give."""

from __future__ import annotations

import handeye_sim as sim
import numpy as np
import pytest
from scipy.stats import chi2

import kinechain as kc

cv2 = pytest.importorskip("cv2")

ROBOT = kc.load("ur5")
ROWS, COLS, SQUARE = 6, 8, 0.03  # inner corners, square side [m]
BOARD = sim.board(ROWS, COLS, SQUARE)
CAMERA = sim.CAMERA


def render(T_camera_board: np.ndarray, rng) -> np.ndarray:
    """An 8-bit grey image of the board (white margin of one square) seen at the pose."""
    h, w = CAMERA.height, CAMERA.width
    u, v = np.meshgrid(np.arange(w, dtype=float), np.arange(h, dtype=float))
    xy = np.asarray(CAMERA.undistort(np.stack([u.ravel(), v.ravel()], 1)).xy)
    rays = np.column_stack([xy, np.ones(len(xy))])
    R, t = T_camera_board[:3, :3], T_camera_board[:3, 3]
    n, d = R[:, 2], R[:, 2] @ t  # the board plane z = 0 in the camera frame: n . p = d
    s = d / (rays @ n)
    p = (rays * s[:, None] - t) @ R  # board coordinates [m]
    i = np.floor((p[:, 0] - BOARD[0, 0]) / SQUARE).astype(int)
    j = np.floor((p[:, 1] - BOARD[0, 1]) / SQUARE).astype(int)
    inside = (i >= -1) & (i < COLS) & (j >= -1) & (j < ROWS)
    margin = (i >= -2) & (i <= COLS) & (j >= -2) & (j <= ROWS)
    grey = np.full(len(p), 90.0)
    grey[margin] = 255.0
    grey[inside & ((i + j) % 2 == 0)] = 0.0
    grey[s <= 0] = 90.0
    img = cv2.GaussianBlur(grey.reshape(h, w), (5, 5), 1.0) + rng.normal(size=(h, w)) * 2.0
    return np.clip(img, 0, 255).astype(np.uint8)


def corners(img: np.ndarray, expected: np.ndarray) -> np.ndarray:
    found, c = cv2.findChessboardCorners(img, (COLS, ROWS))
    assert found
    c = cv2.cornerSubPix(
        img, c, (5, 5), (-1, -1), (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_MAX_ITER, 50, 1e-3)
    ).reshape(-1, 2)
    # OpenCV may list the corners from either end: keep the order nearest the truth
    flipped = c[::-1]
    return c if np.abs(c - expected).sum() < np.abs(flipped - expected).sum() else flipped


def test_rendered_board_images_calibrate_within_the_covariance():
    data = sim.simulate(20, seed=21, spread=0.1)
    expected = sim.project_cv2(data.M, BOARD)
    seen = np.flatnonzero(~np.isnan(expected).any(axis=(1, 2)))[:8]  # poses seeing the board
    assert len(seen) == 8
    rng = np.random.default_rng(0)
    uv = [corners(render(data.M[i], rng), expected[i]) for i in seen]
    samples = kc.HandEyeSamples.from_pixels(data.Q[seen], np.array(uv), BOARD, CAMERA)
    result = kc.calibrate_hand_eye(ROBOT, samples, link=sim.LINK)
    d = sim.mount_error(result, sim.X_EYE_IN_HAND)
    assert d @ np.linalg.solve(result.covariance, d) < chi2.ppf(0.999, 6)
    assert result.sigmas[0] < 0.3  # sub-pixel corners
    assert np.linalg.norm(d[3:]) < 2e-3 and np.degrees(np.linalg.norm(d[:3])) < 0.2
    assert not result.outliers.any()
