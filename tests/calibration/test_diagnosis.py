"""diagnose_detections on two simulated logs of a static object seen by a UR5's wrist camera
while the arm moves: one resolved with a lookup 65 ms late (a stale lookup), one with the
right stamps but the camera's mount shifted by 8 mm (a drifted calibration). The detections
are made with the oracle's forward kinematics and the true mount."""

from __future__ import annotations

import numpy as np
import pytest

import kinechain as kc
from kinechain.verify import oracle

ROBOT = kc.load("ur5_camera")
TREE = oracle.parse(str(kc.registry()["ur5_camera"].urdf))
#: The static object, in the base frame [m].
OBJECT = np.array([0.45, 0.15, 0.05])
STATE_RATE_HZ = 200.0
GAP_S = 0.065


def trajectory(t):
    """Joint values (len(t), 6) of a slow sweep [rad]."""
    q0 = np.array([0.3, -1.4, 1.6, -1.8, -1.57, 0.0])
    w = np.array([1.1, 0.8, 0.9, 1.4, 1.2, 1.5])
    return q0 + 0.25 * np.sin(np.outer(t, w) + np.arange(6))


def simulated_log(mount_shift, gap, seed):
    """(buffer, points, stamps, lookup stamps) for a camera mount of ``mount_shift`` off the
    robot's and the system's lookups ``gap`` seconds late."""
    t_states = np.arange(0.0, 12.0, 1.0 / STATE_RATE_HZ)
    Q = trajectory(t_states)
    buffer = kc.StateBuffer(ROBOT, window=20.0)
    for t, q in zip(t_states, Q):
        buffer.add(float(t), q)
    stamps = t_states[100:2200:40]  # 5 Hz detections, on state stamps
    T_link_cam = np.asarray(ROBOT.sensors["wrist_camera"].T_parent_sensor) @ mount_shift
    rng = np.random.default_rng(seed)
    points = []
    for q in trajectory(stamps):
        fk = TREE.forward_kinematics(dict(zip(ROBOT.joint_names, q)))
        T_base_cam = np.linalg.inv(fk["world"]) @ fk["camera_link"] @ T_link_cam
        p = np.linalg.inv(T_base_cam) @ np.append(OBJECT, 1.0)
        points.append(p[:3] + rng.normal(size=3) * 5e-4)
    return buffer, np.array(points), stamps, stamps + gap


def shift(rotvec, xyz):
    from scipy.spatial.transform import Rotation

    T = np.eye(4)
    T[:3, :3] = Rotation.from_rotvec(rotvec).as_matrix()
    T[:3, 3] = xyz
    return T


def diagnose(log, **kw):
    buffer, points, stamps, lookups = log
    return kc.diagnose_detections(
        buffer, points, sensor="wrist_camera", stamps=stamps, lookup_stamps=lookups, **kw
    )


def test_a_stale_lookup_is_named():
    log = simulated_log(np.eye(4), GAP_S, seed=1)
    found = diagnose(log)
    assert found.verdict == "stale_lookup"
    assert found.fits["stale_lookup"].values["k"] == pytest.approx(1.0, abs=0.05)
    assert found.fits["stale_lookup"].rms_m < 1e-3 < found.fits["drifted_calibration"].rms_m
    np.testing.assert_allclose(found.gaps, GAP_S, atol=1e-12)
    assert "do not recalibrate" in found.explanation


def test_a_shifted_mount_is_named():
    moved = shift([0.0, 0.0, 0.0], [0.008, -0.003, 0.0])
    log = simulated_log(moved, 0.0, seed=2)
    found = diagnose(log)
    assert found.verdict == "drifted_calibration"
    np.testing.assert_allclose(
        found.fits["drifted_calibration"].values["b"], [0.008, -0.003, 0.0], atol=1.5e-3
    )
    assert "recalibrate the mount" in found.explanation


def test_nothing_wrong_is_consistent_and_a_known_position_is_used():
    log = simulated_log(np.eye(4), 0.0, seed=3)
    found = diagnose(log, reference=OBJECT)
    assert found.verdict == "consistent"
    assert found.fits["consistent"].values["o"] == tuple(OBJECT)
    assert np.abs(found.errors).max() < 3e-3


def test_too_few_detections_are_refused():
    buffer, points, stamps, lookups = simulated_log(np.eye(4), GAP_S, seed=4)
    with pytest.raises(kc.CalibrationError, match="at least 6 detections"):
        kc.diagnose_detections(
            buffer, points[:5], sensor="wrist_camera", stamps=stamps[:5], lookup_stamps=lookups[:5]
        )
    with pytest.raises(kc.ShapeError, match="one per point"):
        kc.diagnose_detections(
            buffer, points, sensor="wrist_camera", stamps=stamps[:5], lookup_stamps=lookups
        )
