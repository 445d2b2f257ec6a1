"""calibrate_hand_eye from detected pixels of a board through a distorted camera (pixels made
by OpenCV's projectPoints, an outside peer of kinechain's camera model)."""

from __future__ import annotations

import handeye_sim as sim
import numpy as np
import pytest
from scipy.stats import chi2

import kinechain as kc

ROBOT = kc.load("ur5")
BOARD = sim.board()


def pixel_samples(data, noise_px=0.0, seed=0):
    rng = np.random.default_rng(seed)
    uv = sim.project_cv2(data.M, BOARD) + rng.normal(size=(len(data.M), len(BOARD), 2)) * noise_px
    return kc.HandEyeSamples.from_pixels(data.Q, uv, BOARD, sim.CAMERA)


def test_exact_pixels_recover_the_mount():
    data = sim.simulate(8, spread=0.12)
    result = kc.calibrate_hand_eye(ROBOT, pixel_samples(data), link=sim.LINK)
    np.testing.assert_allclose(np.asarray(result.transform), sim.X_EYE_IN_HAND, atol=1e-9)
    np.testing.assert_allclose(np.asarray(result.target), data.Z, atol=1e-9)
    assert result.residual_kind == "pixels" and result.residuals.max() < 1e-6


@pytest.mark.parametrize("setup", ["eye_in_hand", "eye_to_hand"])
def test_noisy_pixels_land_within_the_covariance(setup):
    data = sim.simulate(10, setup=setup, seed=4, spread=0.12)
    result = kc.calibrate_hand_eye(ROBOT, pixel_samples(data, 0.5, 1), link=sim.LINK, setup=setup)
    X_true = sim.X_EYE_IN_HAND if setup == "eye_in_hand" else sim.X_EYE_TO_HAND
    d = sim.mount_error(result, X_true)
    assert d @ np.linalg.solve(result.covariance, d) < chi2.ppf(0.999, 6)
    assert result.sigmas[0] == pytest.approx(0.5, rel=0.1)  # the pixel noise, estimated
    assert result.residuals[:, 0].max() < 1.0  # RMS px per sample
    again = kc.HandEyeCalibration.from_json(result.to_json())
    np.testing.assert_array_equal(again.joint_sigmas, result.joint_sigmas)
    assert again.joint_noise_estimated and result.joint_noise_estimated
    assert result.joint_sigmas.shape == (6,) and len(result.sigmas) == 2


def test_missing_corners_and_a_bad_detection():
    data = sim.simulate(12, seed=6, spread=0.12)
    uv = sim.project_cv2(data.M, BOARD) + np.random.default_rng(2).normal(size=(12, 48, 2)) * 0.3
    uv[3, :10] = np.nan  # ten corners not found
    uv[7] += [25.0, -10.0]  # a detection of another board, 27 px off
    samples = kc.HandEyeSamples.from_pixels(data.Q, uv, BOARD, sim.CAMERA)
    result = kc.calibrate_hand_eye(ROBOT, samples, link=sim.LINK)
    assert np.flatnonzero(result.outliers).tolist() == [7]
    d = sim.mount_error(result, sim.X_EYE_IN_HAND)
    assert d @ np.linalg.solve(result.covariance, d) < chi2.ppf(0.999, 6)


def test_pixel_inputs_are_checked():
    data = sim.simulate(4, spread=0.12)
    with pytest.raises(kc.CalibrationError, match=r"pixels must have shape \(N, 48, 2\)"):
        kc.HandEyeSamples.from_pixels(data.Q, np.zeros((4, 47, 2)), BOARD, sim.CAMERA)
    with pytest.raises(kc.CalibrationError, match=r"board must be the target's points"):
        kc.HandEyeSamples.from_pixels(data.Q, np.zeros((4, 3, 2)), BOARD[:3], sim.CAMERA)
    outside = sim.project_cv2(data.M, BOARD)
    outside[1, 5] = [700.0, 10.0]
    with pytest.raises(
        kc.CalibrationError,
        match=r"sample 1: pixel \(u, v\) = \(700, 10\) lies outside the 640x480 image",
    ):
        kc.HandEyeSamples.from_pixels(data.Q, outside, BOARD, sim.CAMERA)
    uv = sim.project_cv2(data.M, BOARD)
    uv[2, 3:] = np.nan
    with pytest.raises(kc.CalibrationError, match="sample 2: 3 board points found"):
        kc.calibrate_hand_eye(
            ROBOT, kc.HandEyeSamples.from_pixels(data.Q, uv, BOARD, sim.CAMERA), link=sim.LINK
        )
