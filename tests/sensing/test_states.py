"""The configuration is one object: a state from ``robot.at`` (with an outer or floating base
pose), from ``StateBuffer.at`` (one stamp, or one per detection), or per-row ``kc.states``;
every sensing function takes it whole, and gives what the state's own poses give."""

from __future__ import annotations

import pickle

import numpy as np
import pytest

import kinechain as kc

S = "wrist_camera"


@pytest.fixture(scope="module")
def ur5():
    return kc.load("ur5_camera")


def _odom(robot, xyz=(1.0, 2.0, 0.0), yaw=0.7):
    return kc.Transform.from_xyz_rpy(xyz, (0, 0, yaw), to_frame="odom", from_frame=robot.base_frame)


def test_an_outer_base_pose_is_part_of_the_state(ur5):
    q = ur5.random_configuration(seed=4)
    T = _odom(ur5)
    state = ur5.at(q, base_pose=T)
    assert state.outer_frame == "odom" and state.base_pose == T and state.robot is ur5
    # the poses stay in the base frame: the outer pose is kept, not folded in
    np.testing.assert_array_equal(state.matrices, ur5.at(q).matrices)
    p = np.array([[0.1, -0.2, 0.9], [0.0, 0.0, 0.4]])
    want = (T @ ur5.transform(ur5.base_frame, S, q)).apply(p)  # composed by hand
    res = kc.resolve(state, p, sensor=S, target="odom")
    np.testing.assert_allclose(res.points, want, rtol=0, atol=1e-12)
    assert res.frame == "odom" and res.transform.name == f"T_odom_{S}"
    # project from the outer frame lands on the pixels of the same points in the base frame
    cam = ur5.sensors[S]
    assert cam.intrinsics is not None
    a = kc.project(state, want, sensor=S, frame="odom")
    b = kc.project(state, T.inverse().apply(want), sensor=S)
    np.testing.assert_allclose(a.pixels, b.pixels, rtol=0, atol=1e-9)
    np.testing.assert_allclose(a.points_sensor, p, rtol=0, atol=1e-12)


def test_per_row_states_equal_one_state_per_row(ur5):
    Q = ur5.random_configuration(4, seed=5)
    p = np.array([[0.1, 0, 1.0], [0, 0.1, 1.0], [0.2, 0.2, 0.5], [0, 0, 2.0]])
    res = kc.resolve(kc.states(ur5, Q), p, sensor=S, target="tool0")
    for i in range(4):
        one = kc.resolve(ur5.at(Q[i]), p[i], sensor=S, target="tool0")
        np.testing.assert_allclose(res.points[i], one.points, rtol=0, atol=1e-12)
    assert res.transform is None and res.transforms.shape == (4, 4, 4)
    noisy = kc.resolve(kc.states(ur5, Q), p, sensor=S, noise=kc.Noise(joint_sigma=0.01))
    for i in range(4):
        one = kc.resolve(ur5.at(Q[i]), p[i], sensor=S, noise=kc.Noise(joint_sigma=0.01))
        np.testing.assert_allclose(noisy.covariance[i], one.covariance, rtol=0, atol=1e-15)


def test_a_buffer_gives_a_state_per_stamp(ur5):
    buf = kc.StateBuffer(ur5)
    T = _odom(ur5)
    for k, t in enumerate((0.0, 0.1, 0.2)):
        buf.add(t, ur5.random_configuration(seed=20 + k), base_pose=_odom(ur5, (k, 0, 0), 0.1 * k))
    stamps = np.array([0.05, 0.2, 0.05, 0.13])
    uv = np.array([[320.0, 240.0], [100.0, 80.0], [500.0, 300.0], [250.0, 260.0]])
    depth = np.array([0.5, 1.0, 1.5, 2.0])
    many = kc.resolve(buf.at(stamps), kc.Pixels(uv, depth), sensor=S, target="odom")
    for i, t in enumerate(stamps):
        st = buf.at(float(t))
        assert st.stamp == t and st.outer_frame == "odom"
        one = kc.resolve(st, kc.Pixels(uv[i], depth[i]), sensor=S, target="odom")
        np.testing.assert_allclose(many.points[i], one.points, rtol=0, atol=1e-12)
        assert many.gap_before[i] == st.gap_before and many.gap_after[i] == st.gap_after
    assert T.to_frame == "odom"
    with pytest.raises(kc.ShapeError, match="one stamp per point"):
        kc.resolve(buf.at(stamps.reshape(2, 2)), np.zeros((4, 3)), sensor=S)


def test_a_stamped_state_pickles_with_its_robot_stamp_and_base_pose(ur5):
    buf = kc.StateBuffer(ur5)
    buf.add(0.0, base_pose=_odom(ur5))
    buf.add(1.0, base_pose=_odom(ur5, (2.0, 2.0, 0.0)))
    st = buf.at(0.25)
    copy = pickle.loads(pickle.dumps(st))
    assert (copy.stamp, copy.gap_before, copy.gap_after) == (0.25, 0.25, 0.75)
    assert copy.outer_frame == "odom" and copy.robot.name == ur5.name
    np.testing.assert_allclose(copy.base_pose.translation, [1.25, 2.0, 0.0], atol=1e-15)
    np.testing.assert_array_equal(copy.matrices, st.matrices)
    p = [0.0, 0.1, 0.7]
    a = kc.resolve(st, p, sensor=S, target="odom").points
    np.testing.assert_allclose(kc.resolve(copy, p, sensor=S, target="odom").points, a, atol=1e-15)


def test_a_sensor_record_is_attached_whole(ur5):
    robot = kc.load("ur5_camera")
    T = kc.Transform.from_xyz_rpy((0, 0, 0.1), (0, 0, 0), to_frame="tool0", from_frame="lidar")
    rec = kc.Sensor("lidar", "tool0", T, max_range=30.0)
    with pytest.raises(kc.SensorError, match="takes a Sensor record alone"):
        robot.attach_sensor(rec, "tool0")
    assert robot.attach_sensor(rec) is rec and robot.sensors["lidar"] is rec
    want = robot.fk()["tool0"] @ T  # the frame sits where its record says
    np.testing.assert_allclose(robot.fk()["lidar"].matrix, want.matrix, atol=1e-12)
    assert "lidar" not in ur5.sensors
