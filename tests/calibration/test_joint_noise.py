"""The joint readings' noise in pixel calibrations: each sample's motion moves by its joint
Jacobian (checked against the oracle's forward kinematics at perturbed joints), the noise's
level is estimated from the samples or taken as given, and fresh pixel samples are checked
with it. Pixels are made by OpenCV's projectPoints at the true joints; the calibration sees
noisy readings."""

from __future__ import annotations

import handeye_sim as sim
import numpy as np
import pytest
from scipy.spatial.transform import Rotation
from scipy.stats import chi2

import kinechain as kc
from kinechain.calibration.hand_eye import measurement_model
from kinechain.calibration.joints import jitter_basis

ROBOT = kc.load("ur5")
BOARD = sim.board()
JOINT_SIGMA = 1e-3  # [rad]
PIXEL_SIGMA = 0.3  # [px]


def noisy_samples(data, seed, joint_sigma=JOINT_SIGMA, pixel_sigma=PIXEL_SIGMA):
    """Pixels of the true configurations, readings off by ``joint_sigma`` per joint."""
    rng = np.random.default_rng(seed)
    uv = sim.project_cv2(data.M, BOARD) + rng.normal(size=(len(data.M), 48, 2)) * pixel_sigma
    with np.errstate(invalid="ignore"):
        inside = (uv > -0.5).all(axis=2) & (uv[..., 0] < 639.5) & (uv[..., 1] < 479.5)
    uv[~inside] = np.nan  # a corner pushed off the image is not found
    Qm = data.Q + rng.normal(size=data.Q.shape) * joint_sigma
    return kc.HandEyeSamples.from_pixels(Qm, uv, BOARD, sim.CAMERA)


def log_se3(T: np.ndarray) -> np.ndarray:
    """``(omega, v)`` of a small rigid motion, to first order."""
    return np.concatenate([Rotation.from_matrix(T[:3, :3]).as_rotvec(), T[:3, 3]])


@pytest.mark.parametrize("setup", ["eye_in_hand", "eye_to_hand"])
def test_a_reading_error_moves_the_motion_and_the_pixels_by_the_jacobian(setup):
    data = sim.simulate(3, setup=setup, spread=0.12, seed=1)
    samples = kc.HandEyeSamples.from_pixels(data.Q, sim.project_cv2(data.M, BOARD), BOARD,
                                            sim.CAMERA)  # fmt: skip
    G = sim.oracle_poses(data.Q)
    L, dev = jitter_basis(ROBOT, samples, sim.LINK, setup, G, 1.0, True)
    assert L.shape == (3, 6, 6) and dev.tolist() == [1.0] * 6
    dq = np.random.default_rng(2).normal(size=(3, 6)) * 1e-6
    G2 = sim.oracle_poses(data.Q + dq)
    A, A2 = (np.linalg.inv(G), np.linalg.inv(G2)) if setup == "eye_in_hand" else (G, G2)
    sign = -1.0 if setup == "eye_in_hand" else 1.0  # A(q + dq) = A(q) Exp(sign L dq)
    for i in range(3):
        e = log_se3(np.linalg.inv(A[i]) @ A2[i])
        np.testing.assert_allclose(e, sign * L[i] @ dq[i], rtol=1e-4, atol=1e-12)
    # the pixels at the perturbed joints move by U_i dq = J_Z Ad(Z^-1) L_i dq
    model = measurement_model(samples, A, (L, dev))
    moved = measurement_model(samples, A2, (L, dev))
    res, jac, _, jit = model.residuals(data.X, data.Z, True)
    res2 = moved.residuals(data.X, data.Z, True)[0]
    assert np.abs(res).max() < 1e-6  # exact pixels at the true joints
    for i in range(3):
        predicted = sign * jac[i][:, 6:] @ jit[i] @ dq[i]
        np.testing.assert_allclose(res2[i] - res[i], predicted, rtol=2e-3, atol=1e-9)


def test_the_joint_noise_is_estimated_and_the_mount_lies_within_the_covariance():
    data = sim.simulate(25, spread=0.12, seed=7)
    result = kc.calibrate_hand_eye(ROBOT, noisy_samples(data, 3), link=sim.LINK)
    assert result.joint_noise_estimated
    assert result.sigmas[1] == pytest.approx(JOINT_SIGMA, rel=0.3)
    np.testing.assert_allclose(result.joint_sigmas, [result.sigmas[1]] * 6)
    assert result.sigmas[0] == pytest.approx(PIXEL_SIGMA, rel=0.1)
    d = sim.mount_error(result, sim.X_EYE_IN_HAND)
    assert d @ np.linalg.solve(result.covariance, d) < chi2.ppf(0.999, 6)
    # the covariance is mostly the joints' noise: far wider than pixel noise alone gives
    exact = kc.CalibrationOptions(joint_noise=0.0)
    alone = kc.calibrate_hand_eye(ROBOT, noisy_samples(data, 3), link=sim.LINK, options=exact)
    assert not alone.joint_noise_estimated and not alone.joint_sigmas.any()
    assert np.trace(result.covariance) > 10 * np.trace(alone.covariance)


def test_given_joint_noise_is_used_as_given():
    data = sim.simulate(12, spread=0.12, seed=15)
    per_joint = (1e-3, 1e-3, 1e-3, 2e-3, 2e-3, 2e-3)
    options = kc.CalibrationOptions(joint_noise=per_joint)
    samples = noisy_samples(data, 4)
    result = kc.calibrate_hand_eye(ROBOT, samples, link=sim.LINK, options=options)
    # the same readings as states: their robot gives the Jacobians
    states = [ROBOT.at(q) for q in samples.configurations]
    as_states = kc.HandEyeSamples.from_pixels(states, samples.pixels, BOARD, sim.CAMERA)
    same = kc.calibrate_hand_eye(None, as_states, link=sim.LINK, options=options)
    np.testing.assert_allclose(same.covariance, result.covariance, rtol=1e-9)
    assert not result.joint_noise_estimated
    np.testing.assert_array_equal(result.joint_sigmas, per_joint)
    assert result.sigmas[1] == pytest.approx(np.sqrt(np.mean(np.square(per_joint))))
    d = sim.mount_error(result, sim.X_EYE_IN_HAND)
    assert d @ np.linalg.solve(result.covariance, d) < chi2.ppf(0.999, 6)
    again = kc.HandEyeCalibration.from_json(result.to_json())
    np.testing.assert_array_equal(again.joint_sigmas, per_joint)
    assert again.joint_noise_estimated is False


def test_joint_noise_options_are_checked():
    with pytest.raises(kc.CalibrationError, match=r"joint_noise=-0.001\) must be None"):
        kc.CalibrationOptions(joint_noise=-1e-3)
    with pytest.raises(kc.CalibrationError, match=r"joint_noise=\(\)\) must be None"):
        kc.CalibrationOptions(joint_noise=())
    data = sim.simulate(6, spread=0.12, seed=9)
    options = kc.CalibrationOptions(joint_noise=(1e-3,) * 5)
    with pytest.raises(kc.CalibrationError, match="5 deviations for a robot of 6 joints"):
        kc.calibrate_hand_eye(ROBOT, noisy_samples(data, 5), link=sim.LINK, options=options)


def test_fresh_pixel_samples_are_checked_with_the_joint_noise():
    data = sim.simulate(20, spread=0.12, seed=10)
    result = kc.calibrate_hand_eye(ROBOT, noisy_samples(data, 6), link=sim.LINK)
    Q = sim.simulate(8, spread=0.12, seed=12).Q  # the board in view
    G = sim.oracle_poses(Q)
    for mount, consistent in ((sim.X_EYE_IN_HAND, True), (sim.X_EYE_IN_HAND @ sim.pose(
            [0.0, 0.0, 0.0], [0.01, 0.0, 0.0]), False)):  # fmt: skip
        M = np.linalg.inv(mount) @ np.linalg.inv(G) @ data.Z
        fresh = noisy_samples(sim.Sim(Q, mount, data.Z, M, "eye_in_hand"), 13)
        check = kc.check_calibration(result, fresh, robot=ROBOT)
        assert check.consistent is consistent
        assert check.dof == int(np.isfinite(fresh.pixels).all(axis=2).sum()) * 2
    assert check.offset_translation_m == pytest.approx(0.01, abs=3e-3)
