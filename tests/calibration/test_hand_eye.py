"""calibrate_hand_eye on simulated data: exact data recovers the hand-made mount, noisy data
lands within the covariance, outliers are flagged, both set-ups, the refusals of motions that
cannot determine the mount. Gripper poses of the simulation come from the oracle."""

from __future__ import annotations

import pickle
import warnings

import handeye_sim as sim
import numpy as np
import pytest
from scipy.stats import chi2

import kinechain as kc

ROBOT = kc.load("ur5")


def calibrate(data, **kw):
    return kc.calibrate_hand_eye(ROBOT, data.samples(), link=sim.LINK, setup=data.setup, **kw)


def test_exact_data_recovers_the_hand_made_mount():
    data = sim.simulate(8)
    result = calibrate(data)
    np.testing.assert_allclose(np.asarray(result.transform), sim.X_EYE_IN_HAND, atol=1e-9)
    np.testing.assert_allclose(np.asarray(result.target), data.Z, atol=1e-9)
    assert result.transform.to_frame == "tool0" and result.transform.from_frame == "camera"
    assert result.target.to_frame == "world" and result.target.from_frame == "board"
    assert not result.outliers.any()
    assert result.residuals.max() < 1e-9 and result.round_trip_error < 1e-12


def test_exact_eye_to_hand_recovers_the_camera_in_the_base_frame():
    data = sim.simulate(8, setup="eye_to_hand")
    result = calibrate(data)
    np.testing.assert_allclose(np.asarray(result.transform), sim.X_EYE_TO_HAND, atol=1e-9)
    np.testing.assert_allclose(np.asarray(result.target), data.Z, atol=1e-9)
    assert result.transform.name == "T_world_camera" and result.target.name == "T_tool0_board"


@pytest.mark.parametrize("setup", ["eye_in_hand", "eye_to_hand"])
def test_noisy_recovery_lies_within_the_covariance(setup):
    data = sim.simulate(15, setup=setup, noise=(np.radians(0.2), 2e-3), seed=3)
    result = calibrate(data)
    X_true = sim.X_EYE_IN_HAND if setup == "eye_in_hand" else sim.X_EYE_TO_HAND
    d = sim.mount_error(result, X_true)
    statistic = d @ np.linalg.solve(result.covariance, d)
    assert statistic < chi2.ppf(0.999, 6)
    # the covariance is not vacuous: 1-sigma of the order of the noise over sqrt(n)
    assert 1e-4 < result.sigma[3:].max() < 2e-3
    # the estimated deviations are the simulated ones (0.2 deg, 2 mm) to 30 %
    np.testing.assert_allclose(result.sigmas, [np.radians(0.2), 2e-3], rtol=0.3)


def test_outliers_are_flagged_and_left_out():
    data = sim.simulate(20, noise=(np.radians(0.1), 1e-3), seed=5)
    bad = [4, 11]
    for i in bad:  # a detection 10 degrees and 8 cm off
        data.M[i] = data.M[i] @ sim.pose([0.0, np.radians(10), 0.0], [0.08, 0.0, 0.0])
    result = calibrate(data)
    assert np.flatnonzero(result.outliers).tolist() == bad
    d = sim.mount_error(result, sim.X_EYE_IN_HAND)
    assert d @ np.linalg.solve(result.covariance, d) < chi2.ppf(0.999, 6)
    assert result.residuals[bad, 1].min() > 0.05  # their residuals are shown, in metres
    plain = calibrate(data, options=kc.CalibrationOptions(robust=False, outlier_ratio=1e9))
    e_plain = np.linalg.norm(sim.mount_error(plain, sim.X_EYE_IN_HAND)[3:])
    assert e_plain > 2 * np.linalg.norm(d[3:])  # without: pulled off by millimetres


def test_both_closed_form_starts_reach_the_same_answer():
    data = sim.simulate(10, noise=(np.radians(0.1), 1e-3), seed=7)
    a = calibrate(data, options=kc.CalibrationOptions(start="park"))
    b = calibrate(data, options=kc.CalibrationOptions(start="quaternion"))
    assert (a.start, b.start) == ("park", "quaternion")
    np.testing.assert_allclose(np.asarray(a.transform), np.asarray(b.transform), atol=1e-7)


def test_rotations_about_one_axis_are_refused_with_the_fix():
    Q = np.tile(sim.Q0, (8, 1))
    Q[:, 5] += np.linspace(-1.0, 1.0, 8)  # only the last wrist joint turns
    data = sim.simulate(Q=Q)
    with pytest.raises(kc.DegenerateMotionError, match="all about .nearly. one axis") as info:
        calibrate(data)
    assert "rotate the link about a second axis, not parallel to" in str(info.value)
    assert info.value.axis_ratio < 1e-6


def test_tiny_rotations_and_too_few_samples_are_refused():
    Q = sim.Q0 + np.random.default_rng(2).normal(size=(6, 6)) * 0.005
    with pytest.raises(
        kc.DegenerateMotionError, match=r"at most 1\.[0-9]+ degrees \(below min_rotation_deg = 5\)"
    ):
        calibrate(sim.simulate(Q=Q))
    with pytest.raises(kc.DegenerateMotionError, match="at least 3 samples"):
        calibrate(sim.simulate(2))


def test_a_weak_motion_set_warns():
    Q = np.tile(sim.Q0, (8, 1))
    Q[:, 5] += np.linspace(-1.0, 1.0, 8)
    Q[:, 4] += 0.1 * np.array([0, 1, 0, -1, 0, 1, 0, -1])  # a little of a second axis
    with pytest.warns(kc.KinechainWarning, match="weak motion set: axis ratio"):
        result = calibrate(sim.simulate(Q=Q))
    assert 0.02 <= result.axis_ratio < 0.1 and result.warnings


def test_the_result_pickles_and_round_trips_through_json():
    result = calibrate(sim.simulate(8, noise=(1e-3, 1e-3)))
    back = pickle.loads(pickle.dumps(result))
    again = kc.HandEyeCalibration.from_json(result.to_json())
    for other in (back, again):
        assert other.transform == result.transform and other.target == result.target
        np.testing.assert_array_equal(other.covariance, result.covariance)
        np.testing.assert_array_equal(other.outliers, result.outliers)
        assert other.sigmas == result.sigmas and other.joint_sigmas is None
        assert other.joint_noise_estimated is False
    assert not result.covariance.flags.writeable
    assert len(pickle.dumps(result)) < 10_000
    with pytest.raises(kc.CalibrationError, match="not a kinechain hand-eye calibration"):
        kc.HandEyeCalibration.from_json('{"format": "other"}')


def test_the_result_attaches_as_a_sensor_and_writes_a_urdf_joint():
    result = calibrate(sim.simulate(8))
    robot = kc.load("ur5")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        robot.attach_sensor(result.sensor("cam"))
    T = robot.transform("tool0", "cam", sim.Q0)
    np.testing.assert_allclose(np.asarray(T), sim.X_EYE_IN_HAND, atol=1e-9)
    snippet = result.to_urdf_joint()
    assert '<parent link="tool0"/>' in snippet and '<child link="camera"/>' in snippet
    xyz = [float(v) for v in snippet.split('xyz="')[1].split('"')[0].split()]
    rpy = [float(v) for v in snippet.split('rpy="')[1].split('"')[0].split()]
    again = kc.Transform.from_xyz_rpy(xyz, rpy, to_frame="tool0", from_frame="camera")
    np.testing.assert_allclose(np.asarray(again), sim.X_EYE_IN_HAND, atol=1e-8)


def test_the_inputs_are_checked():
    data = sim.simulate(5)
    with pytest.raises(kc.CalibrationError, match="choose one of"):
        kc.calibrate_hand_eye(ROBOT, data.samples(), link=sim.LINK, setup="eye_on_hand")
    with pytest.raises(kc.CalibrationError, match="4 configurations for 5 samples"):
        kc.HandEyeSamples.from_poses(data.Q[:4], data.poses())
    mixed = data.poses()[:4] + [
        kc.Transform.from_matrix(data.M[4], to_frame="cam2", from_frame="board")
    ]
    with pytest.raises(kc.CalibrationError, match="the same labels"):
        kc.HandEyeSamples.from_poses(data.Q, mixed)
    with pytest.raises(kc.FrameNotFoundError):
        kc.calibrate_hand_eye(ROBOT, data.samples(), link="tool9")
    with pytest.raises(kc.CalibrationError, match=r"start='tsai'\): choose 'auto' or one of"):
        calibrate(data, options=kc.CalibrationOptions(start="tsai"))
    with pytest.raises(kc.CalibrationError, match="must be a finite number >= 0"):
        kc.CalibrationOptions(outlier_ratio=-1.0)


def test_states_give_the_same_answer_as_joint_values():
    data = sim.simulate(8, noise=(1e-3, 1e-3))
    states = [ROBOT.at(q) for q in data.Q]
    by_states = kc.calibrate_hand_eye(
        None, kc.HandEyeSamples.from_poses(states, data.poses()), link=sim.LINK
    )
    np.testing.assert_allclose(
        np.asarray(by_states.transform), np.asarray(calibrate(data).transform), atol=1e-12
    )
