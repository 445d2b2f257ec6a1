"""check_calibration: fresh samples of the same mount are explained; a mount shifted by a
few millimetres is not, and the offset it reports is the shift."""

from __future__ import annotations

import handeye_sim as sim
import numpy as np
import pytest

import kinechain as kc

ROBOT = kc.load("ur5")
NOISE = (np.radians(0.1), 1e-3)


def calibration():
    data = sim.simulate(15, noise=NOISE, seed=11)
    return kc.calibrate_hand_eye(ROBOT, data.samples(), link=sim.LINK), data


def fresh(data, mount, seed):
    """New samples with the board where it was, the camera on ``mount``."""
    rng = np.random.default_rng(seed)
    Q = sim.Q0 + rng.normal(size=(6, 6)) * 0.3
    G = sim.oracle_poses(Q)
    M = np.linalg.inv(mount) @ np.linalg.inv(G) @ data.Z
    M = np.array(
        [m @ sim.pose(rng.normal(size=3) * NOISE[0], rng.normal(size=3) * NOISE[1]) for m in M]
    )
    poses = [kc.Transform.from_matrix(m, to_frame="camera", from_frame="board") for m in M]
    return kc.HandEyeSamples.from_poses(Q, poses)


def test_the_same_mount_is_consistent():
    result, data = calibration()
    check = kc.check_calibration(result, fresh(data, sim.X_EYE_IN_HAND, 1), robot=ROBOT)
    assert check.consistent and check.p_value > 0.01
    assert check.dof == 36
    assert check.offset_translation_m < 3e-3


def test_a_shifted_mount_is_caught_and_its_offset_measured():
    result, data = calibration()
    shift = sim.pose([0.0, np.radians(1.0), 0.0], [0.006, 0.0, 0.0])  # 1 degree, 6 mm
    moved = sim.X_EYE_IN_HAND @ shift
    check = kc.check_calibration(result, fresh(data, moved, 2), robot=ROBOT)
    assert not check.consistent and check.p_value < 1e-6
    assert check.statistic > 10 * check.dof
    assert check.offset_rotation_deg == pytest.approx(1.0, abs=0.2)
    # the offset is T_camera_camera': stored mount @ offset = the moved mount
    implied = np.asarray(result.transform) @ np.asarray(check.offset)
    np.testing.assert_allclose(implied[:3, 3], moved[:3, 3], atol=2e-3)


def test_samples_of_another_camera_are_refused():
    result, data = calibration()
    poses = [kc.Transform.from_matrix(m, to_frame="cam2", from_frame="board") for m in data.M]
    with pytest.raises(kc.CalibrationError, match='calibration is of camera "camera"'):
        kc.check_calibration(result, kc.HandEyeSamples.from_poses(data.Q, poses), robot=ROBOT)
