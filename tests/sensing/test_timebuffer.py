"""StateBuffer and stamped resolve(): expected values by hand or from the oracle.

Ground truth is the motion itself (a base moving at a known velocity, joints at
known rates) pushed through :mod:`kinechain.verify.oracle`, which shares no code with
the Pinocchio path or the vectorised chain under test.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import kinechain
from kinechain.errors import (
    ConfigurationError,
    ExtrapolationError,
    FrameMismatchError,
    FrameNotFoundError,
    ShapeError,
    TimestampError,
)
from kinechain.loading import load
from kinechain.robot.state import RobotState
from kinechain.sensing.timebuffer import DEFAULT_WINDOW_S, StateBuffer
from kinechain.transform import Transform
from kinechain.verify import oracle

# A small arm with every joint kind the buffer interpolates: a continuous joint, a
# prismatic joint, a revolute joint about an unaligned, unnormalised axis, and a
# revolute mimic joint about a negative axis.
TB_ARM = """<robot name="tb_arm">
  <link name="base"/><link name="l1"/><link name="l2"/><link name="l3"/><link name="mount"/>
  <joint name="spin" type="continuous"><parent link="base"/><child link="l1"/>
    <origin xyz="0 0 0.3" rpy="0 0 0"/><axis xyz="0 0 1"/></joint>
  <joint name="slide" type="prismatic"><parent link="l1"/><child link="l2"/>
    <origin xyz="0.1 0 0" rpy="0.1 0 0"/><axis xyz="1 0 0"/>
    <limit lower="-0.5" upper="0.5" effort="1" velocity="1"/></joint>
  <joint name="tilt" type="revolute"><parent link="l2"/><child link="l3"/>
    <origin xyz="0 0.2 0.05" rpy="0 0.3 0"/><axis xyz="0 3 4"/>
    <limit lower="-2" upper="2" effort="1" velocity="1"/></joint>
  <joint name="follow" type="revolute"><parent link="l3"/><child link="mount"/>
    <origin xyz="0.05 0 0.1" rpy="0 0 0.2"/><axis xyz="-1 0 0"/>
    <limit lower="-3" upper="3" effort="1" velocity="1"/>
    <mimic joint="tilt" multiplier="-0.5" offset="0.1"/></joint>
</robot>"""
#: the camera on tb_arm's mount: xyz (0.02, 0, 0.01), rpy (0.3, -0.2, 0.5)
CAM_XYZ, CAM_RPY = (0.02, 0.0, 0.01), (0.3, -0.2, 0.5)


def _tb_arm(floating_base: bool = False):
    robot = load(TB_ARM, floating_base=floating_base)
    T = Transform.from_xyz_rpy(CAM_XYZ, CAM_RPY, to_frame="mount", from_frame="cam")
    robot.attach_sensor("cam", "mount", T)
    return robot


def _rz(yaw: float) -> np.ndarray:
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _axis_angle(axis, angle: float) -> np.ndarray:
    """Rodrigues, written out: R = I + sin(a) K + (1 - cos(a)) K^2."""
    x, y, z = np.asarray(axis, float) / np.linalg.norm(axis)
    K = np.array([[0, -z, y], [z, 0, -x], [-y, x, 0]])
    return np.eye(3) + math.sin(angle) * K + (1 - math.cos(angle)) * K @ K


def _pose(R, t, to="odom", frm="base") -> Transform:
    return Transform(R, t, to_frame=to, from_frame=frm)


def _h(R, t) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3] = R
    T[:3, 3] = t
    return T


# --------------------------------------------------------- the 65 ms case
def test_stale_lookup_65_ms(arm):
    """The source document's case: base at 0.3 m/s, detection 65 ms before the latest state."""
    v = 0.3  # m/s along odom x
    buf = StateBuffer(arm)
    for k in range(101):  # 100 Hz states over [0, 1] s
        t = k / 100
        buf.add(t, {"wrist_joint": 0.0}, base_pose=_pose(np.eye(3), [v * t, 0, 0]))
    assert buf.latest == 1.0
    t_det = buf.latest - 0.065
    p_cam = [0.30, 0.10, 0.20]

    # ground truth: the oracle's T_base_camera (wrist_camera sits on camera with
    # identity placement) and the base where it really was at t_det
    T_base_cam = oracle.forward_kinematics(arm.source.entry.urdf, {"wrist_joint": 0.0})["camera"]
    truth = _h(np.eye(3), [v * t_det, 0, 0]) @ T_base_cam @ np.array([*p_cam, 1.0])
    np.testing.assert_allclose(truth[:3], [0.80 + 0.3 * t_det, 0.10, 1.45], atol=1e-15)

    at_stamp = kinechain.resolve(buf.at(t_det), p_cam, sensor="wrist_camera", target="odom")
    latest = kinechain.resolve(buf.at(buf.latest), p_cam, sensor="wrist_camera", target="odom")
    err_stamp = float(np.linalg.norm(at_stamp.points - truth[:3]))
    err_latest = float(np.linalg.norm(latest.points - truth[:3]))
    assert err_stamp < 1e-9
    assert abs(err_latest - 0.3 * 0.065) < 1e-9  # 0.0195 m: about 2 cm
    assert abs(err_latest - 0.0195) < 1e-9
    # both are perfectly rigid: epsilon cannot see staleness, the stamp does
    assert at_stamp.trusted and latest.trusted
    assert at_stamp.stamp == t_det and at_stamp.frame == "odom"
    assert at_stamp.gap_before == pytest.approx(0.005, abs=1e-12)
    assert at_stamp.gap_after == pytest.approx(0.005, abs=1e-12)
    assert latest.gap == 0.0


def test_moving_joint_and_turning_base_match_ground_truth(arm):
    # wrist_joint = 0.4 t rad, base: x = 0.3 t m, yaw = 0.2 t rad: linear in time, so
    # linear / SLERP interpolation reproduces the motion exactly between samples
    buf = StateBuffer(arm)
    for k in range(31):  # 30 Hz
        t = k / 30
        buf.add(t, {"wrist_joint": 0.4 * t}, base_pose=_pose(_rz(0.2 * t), [0.3 * t, 0, 0]))
    tree = oracle.parse(arm.source.entry.urdf)
    for t_det in (0.0, 0.123, 0.5, 0.935, 1.0):
        T_b_c = tree.forward_kinematics({"wrist_joint": 0.4 * t_det})["camera"]
        truth = _h(_rz(0.2 * t_det), [0.3 * t_det, 0, 0]) @ T_b_c @ [0.3, 0.1, 0.2, 1.0]
        res = kinechain.resolve(
            buf.at(t_det), [0.3, 0.1, 0.2], sensor="wrist_camera", target="odom"
        )
        np.testing.assert_allclose(res.points, truth[:3], rtol=0, atol=1e-9)
        # into the robot's own base frame the base pose does not matter
        res = kinechain.resolve(buf.at(t_det), [0.3, 0.1, 0.2], sensor="wrist_camera")
        np.testing.assert_allclose(res.points, (T_b_c @ [0.3, 0.1, 0.2, 1.0])[:3], atol=1e-9)


# ---------------------------------------------------------- interpolation
def test_linear_interpolation_and_gaps(arm):
    buf = StateBuffer(arm)
    buf.add(10.0, {"wrist_joint": 0.0})
    buf.add(11.0, {"wrist_joint": 1.0})
    st = buf.at(10.25)
    assert isinstance(st, RobotState) and st.stamp == 10.25
    assert st.values[0] == pytest.approx(0.25, abs=1e-15)
    assert st.joints["wrist_joint"] == pytest.approx(0.25, abs=1e-15)
    assert (st.gap_before, st.gap_after) == pytest.approx((0.25, 0.75), abs=1e-12)
    assert st.base_pose is None
    on = buf.at(11.0)  # a stamp on a sample returns it exactly
    assert on.values[0] == 1.0 and on.gap_before == 0.0 == on.gap_after
    with pytest.raises(ValueError):
        on.values[0] = 2.0


def test_continuous_joint_takes_the_short_arc():
    robot = _tb_arm()
    buf = StateBuffer(robot)
    buf.add(0.0, {"spin": 3.0, "tilt": 1.9})
    buf.add(1.0, {"spin": -3.0, "tilt": -1.9})
    # 3.0 -> -3.0 rad the short way passes through pi: the arc is 2 pi - 6 = 0.2832 rad
    arc = 2 * math.pi - 6.0
    for a in (0.25, 0.5, 0.75):
        v = buf.at(a).joints
        expected = 3.0 + a * arc
        assert math.cos(v["spin"]) == pytest.approx(math.cos(expected), abs=1e-12)
        assert math.sin(v["spin"]) == pytest.approx(math.sin(expected), abs=1e-12)
        # a revolute joint is linear, not wrapped: 1.9 -> -1.9 passes through 0
        assert v["tilt"] == pytest.approx(1.9 - 3.8 * a, abs=1e-12)
    half = buf.at(0.5).joints
    assert abs(half["spin"]) == pytest.approx(math.pi, abs=1e-12)
    # the resolved point at t = 0.5 is where spin = pi puts it (the long arc would give 0)
    tree = oracle.parse(TB_ARM)
    links = tree.forward_kinematics({"spin": math.pi, "tilt": 0.0})
    T = links["mount"] @ oracle.origin_matrix(CAM_XYZ, CAM_RPY)
    res = kinechain.resolve(buf.at(0.5), [0.1, 0.2, 0.3], sensor="cam")
    np.testing.assert_allclose(res.points, (T @ [0.1, 0.2, 0.3, 1.0])[:3], atol=1e-12)


def test_slerp_halfway_of_a_base_rotation(arm):
    buf = StateBuffer(arm)
    buf.add(0.0, base_pose=_pose(np.eye(3), [0, 0, 0]))
    buf.add(1.0, base_pose=_pose(_rz(math.pi / 2), [2.0, 0, 0]))
    half = buf.at(0.5).base_pose
    assert half.name == "T_odom_base"
    c = math.sqrt(0.5)  # yaw 45 deg by hand
    np.testing.assert_allclose(half.rotation, [[c, -c, 0], [c, c, 0], [0, 0, 1]], atol=1e-12)
    np.testing.assert_allclose(half.translation, [1.0, 0, 0], atol=1e-15)
    assert half.orthogonality_error() < 1e-12

    # the shorter way round: yaw 0 -> 270 deg is -90 deg, so halfway is -45 deg
    buf = StateBuffer(arm)
    buf.add(0.0, base_pose=_pose(np.eye(3), [0, 0, 0]))
    buf.add(1.0, base_pose=_pose(_rz(1.5 * math.pi), [0, 0, 0]))
    np.testing.assert_allclose(
        buf.at(0.5).base_pose.rotation, [[c, c, 0], [-c, c, 0], [0, 0, 1]], atol=1e-12
    )

    # an oblique axis and a large angle: 170 deg about (1, 2, 2) -> 42.5 deg at a quarter
    R0 = _rz(0.3)
    axis = (1.0, 2.0, 2.0)
    buf = StateBuffer(arm)
    buf.add(0.0, base_pose=_pose(R0, [0, 0, 0]))
    buf.add(1.0, base_pose=_pose(R0 @ _axis_angle(axis, math.radians(170)), [0, 0, 0]))
    q = buf.at(0.25).base_pose.rotation
    np.testing.assert_allclose(q, R0 @ _axis_angle(axis, math.radians(42.5)), atol=1e-12)


def test_out_of_order_inserts_are_sorted(arm):
    buf = StateBuffer(arm)
    assert buf.add(0.0, {"wrist_joint": 0.0})
    assert buf.add(2.0, {"wrist_joint": 2.0})
    assert buf.add(1.0, {"wrist_joint": 0.5})  # older than the latest: accepted, like tf2
    np.testing.assert_array_equal(buf.stamps, [0.0, 1.0, 2.0])
    assert buf.at(1.5).values[0] == pytest.approx(1.25, abs=1e-15)
    assert buf.at(0.5).values[0] == pytest.approx(0.25, abs=1e-15)


def test_repeated_stamps(arm):
    buf = StateBuffer(arm)
    assert buf.add(1.0, {"wrist_joint": 0.1}) is True
    assert buf.add(1.0, {"wrist_joint": 0.1}) is False  # identical repeat: ignored
    assert len(buf) == 1
    with pytest.raises(TimestampError, match="already in the buffer with a different state"):
        buf.add(1.0, {"wrist_joint": 0.2})
    assert len(buf) == 1 and buf.at(1.0).values[0] == 0.1


def test_window_eviction_and_too_old(arm):
    assert StateBuffer(arm).window == DEFAULT_WINDOW_S == 10.0
    buf = StateBuffer(arm, window=1.0)
    for t in (0.0, 0.5, 1.0, 1.75):
        buf.add(t, {"wrist_joint": t})
    # 1.75 - 1.0 = 0.75: samples older than 0.75 s are dropped
    np.testing.assert_array_equal(buf.stamps, [1.0, 1.75])
    assert buf.oldest == 1.0 and buf.latest == 1.75
    with pytest.raises(ExtrapolationError, match=r"450\.000 ms into the past"):
        buf.at(0.55)
    with pytest.raises(TimestampError, match="beyond the buffer window of 1 s"):
        buf.add(0.2, {"wrist_joint": 0.2})
    buf.add(0.75, {"wrist_joint": 0.75})  # exactly at the window edge: kept
    np.testing.assert_array_equal(buf.stamps, [0.75, 1.0, 1.75])
    for w in (0.0, -1.0, math.nan, math.inf, "ten", True):
        with pytest.raises(TimestampError, match="window"):
            StateBuffer(arm, window=w)


def test_extrapolation_past_and_future_in_milliseconds(arm):
    buf = StateBuffer(arm)
    with pytest.raises(ExtrapolationError, match="empty"):
        buf.at(0.0)
    buf.add(1.0, {"wrist_joint": 0.0})
    buf.add(2.0, {"wrist_joint": 1.0})
    with pytest.raises(ExtrapolationError, match=r"12\.000 ms into the past") as exc:
        buf.at(0.988)
    assert exc.value.direction == "past" and exc.value.offset_ms == pytest.approx(12.0)
    with pytest.raises(ExtrapolationError, match=r"0\.500 ms into the future") as exc:
        buf.at(2.0005)
    assert exc.value.direction == "future" and exc.value.offset_ms == pytest.approx(0.5)
    with pytest.raises(ExtrapolationError, match=r"65\.000 ms into the future"):
        kinechain.resolve(buf.at(2.065), [0, 0, 0], sensor="wrist_camera")
    with pytest.raises(ExtrapolationError, match=r"into the past.*1 of 3 stamps; worst row 2"):
        kinechain.resolve(buf.at([1.5, 2.0, 0.5]), np.zeros((3, 3)), sensor="wrist_camera")


def test_nan_and_bad_stamps(arm):
    buf = StateBuffer(arm)
    for bad in (math.nan, math.inf, -math.inf, "now", None, True):
        with pytest.raises(TimestampError):
            buf.add(bad, {"wrist_joint": 0.0})
    assert len(buf) == 0
    buf.add(0.0)
    buf.add(1.0)
    with pytest.raises(TimestampError, match="not finite"):
        buf.at(math.nan)
    with pytest.raises(TimestampError, match="not finite"):
        kinechain.resolve(buf.at(math.nan), [0, 0, 0], sensor="wrist_camera")
    with pytest.raises(TimestampError, match=r"row\(s\) \[1\]"):
        kinechain.resolve(buf.at([0.1, math.nan, 0.2]), np.zeros((3, 3)), sensor="wrist_camera")
    with pytest.raises(ShapeError, match="one stamp per point"):
        kinechain.resolve(buf.at([0.1, 0.2]), np.zeros((3, 3)), sensor="wrist_camera")


def test_a_state_from_the_buffer_is_one_object(arm):
    buf = StateBuffer(arm)
    buf.add(0.0)
    buf.add(1.0)
    # the configuration is one object: no stamp, buffer and joints to combine or leave out
    for not_a_state in (0.5, buf, {"wrist_joint": 0}, None):
        with pytest.raises(ConfigurationError, match="the configuration is a state"):
            kinechain.resolve(not_a_state, [0, 0, 0], sensor="wrist_camera")
    st = buf.at(0.5)
    assert st.robot is arm and st.stamp == 0.5 and st.gap_before == 0.5 == st.gap_after
    np.testing.assert_array_equal(st.values, arm.values())  # halfway between two neutral states
    with pytest.raises(FrameNotFoundError, match="outer frame"):
        kinechain.resolve(st, [0, 0, 0], sensor="wrist_camera", target="odom")


def test_base_pose_consistency(arm):
    buf = StateBuffer(arm)
    buf.add(0.0, base_pose=_pose(np.eye(3), [0, 0, 0]))
    assert buf.outer_frame == "odom" and buf.base_pose_kind == "outer"
    with pytest.raises(ConfigurationError, match="every sample needs one"):
        buf.add(1.0)
    with pytest.raises(FrameMismatchError, match="holds base poses T_odom_base, got T_map_base"):
        buf.add(1.0, base_pose=_pose(np.eye(3), [0, 0, 0], to="map"))
    plain = StateBuffer(arm)
    plain.add(0.0)
    with pytest.raises(ConfigurationError, match="carry no base pose"):
        plain.add(1.0, base_pose=_pose(np.eye(3), [0, 0, 0]))
    with pytest.raises(FrameMismatchError):
        StateBuffer(arm).add(0.0, base_pose=_pose(np.eye(3), [0, 0, 0], to="odom", frm="wrist"))
    with pytest.raises(ConfigurationError):
        StateBuffer(arm).add(0.0, base_pose=np.eye(4))
    assert len(buf) == 1 and len(plain) == 1


def test_joint_limits_checked_on_add(arm):
    from kinechain.errors import JointLimitError

    with pytest.raises(JointLimitError):
        StateBuffer(arm).add(0.0, {"wrist_joint": 4.0})
    StateBuffer(arm, check_limits=False).add(0.0, {"wrist_joint": 4.0})


# ------------------------------------------------------- per-point stamps
def test_per_point_stamps_ur5_against_the_oracle(ur5):
    """N detections with N stamps in one call: arm joints and a mobile base all moving."""
    rng = np.random.default_rng(21)
    q0 = ur5.values(ur5.random_configuration(rng))
    w = rng.uniform(-0.5, 0.5, size=ur5.dof)  # rad/s
    lo, hi = ur5.layout.sampling_bounds()
    q0 = np.clip(q0, lo + 1.0, hi - 1.0)
    buf = StateBuffer(ur5)
    for k in range(51):  # 50 Hz over [0, 1] s
        t = k / 50
        buf.add(t, q0 + w * t, base_pose=_pose(_rz(0.25 * t), [0.3 * t, -0.1 * t, 0], frm="world"))
    n = 5000
    stamps = rng.uniform(0.2, 1.0, size=n)
    stamps[:50] = stamps[50]  # repeated stamps share a transform
    p = rng.uniform(-1.0, 1.0, size=(n, 3))
    res = kinechain.resolve(buf.at(stamps), p, sensor="wrist_camera", target="odom")
    assert res.points.shape == (n, 3) and res.trusted and res.transform is None
    assert res.transforms.shape[0] == n - 50  # rows 0..50 share one stamp
    tree = oracle.parse(ur5.source.entry.urdf)
    T_link_opt = np.eye(4)
    T_link_opt[:3, :3] = [[0, 0, 1], [-1, 0, 0], [0, -1, 0]]  # optical mount, by hand
    for i in rng.choice(n, size=200, replace=False):
        t = stamps[i]
        joints = dict(zip(ur5.joint_names, q0 + w * t))
        T = (
            _h(_rz(0.25 * t), [0.3 * t, -0.1 * t, 0])
            @ tree.forward_kinematics(joints)["camera_link"]
        )
        expected = (T @ T_link_opt @ [*p[i], 1.0])[:3]
        np.testing.assert_allclose(res.points[i], expected, rtol=0, atol=1e-9)
        np.testing.assert_allclose(res.transform_for(i).matrix, T @ T_link_opt, atol=1e-12)
    # the same rows one stamp at a time (the Pinocchio path) agree to float64 precision
    for i in (0, 1, 77, n - 1):
        one = kinechain.resolve(buf.at(stamps[i]), p[i], sensor="wrist_camera", target="odom")
        np.testing.assert_allclose(res.points[i], one.points, rtol=0, atol=1e-12)
        assert res.gap_before[i] == pytest.approx(one.gap_before, abs=1e-15)
        assert res.gap_after[i] == pytest.approx(one.gap_after, abs=1e-15)
    # into a robot frame, the vectorised chain composes T_target^-1 T_sensor
    res_w = kinechain.resolve(
        buf.at(stamps[:300]), p[:300], sensor="wrist_camera", target="wrist_1_link"
    )
    for i in (0, 60, 299):
        one = kinechain.resolve(
            buf.at(stamps[i]), p[i], sensor="wrist_camera", target="wrist_1_link"
        )
        np.testing.assert_allclose(res_w.points[i], one.points, rtol=0, atol=1e-12)


def test_per_point_stamps_every_joint_kind():
    robot = _tb_arm()
    buf = StateBuffer(robot)
    buf.add(0.0, {"spin": 3.0, "slide": -0.4, "tilt": -1.5})
    buf.add(1.0, {"spin": -3.0, "slide": 0.4, "tilt": 1.5})
    buf.add(2.0, {"spin": -2.0, "slide": 0.0, "tilt": 0.5})
    stamps = np.array([0.0, 0.25, 0.5, 1.0, 1.3, 2.0, 0.5])
    p = np.array([[0.1, 0.2, 0.3]] * len(stamps)) + np.arange(len(stamps))[:, None] * 0.01
    res = kinechain.resolve(buf.at(stamps), p, sensor="cam", target="base")
    tree = oracle.parse(TB_ARM)
    arc = 2 * math.pi - 6.0
    for i, t in enumerate(stamps):
        if t <= 1.0:  # spin on the short arc, slide and tilt linear
            v = {"spin": 3.0 + t * arc, "slide": -0.4 + 0.8 * t, "tilt": -1.5 + 3.0 * t}
        else:
            a = t - 1.0
            v = {"spin": -3.0 + a, "slide": 0.4 - 0.4 * a, "tilt": 1.5 - a}
        T = tree.forward_kinematics(v)["mount"] @ oracle.origin_matrix(CAM_XYZ, CAM_RPY)
        np.testing.assert_allclose(res.points[i], (T @ [*p[i], 1.0])[:3], rtol=0, atol=1e-9)
        one = kinechain.resolve(buf.at(t), p[i], sensor="cam", target="base")
        np.testing.assert_allclose(res.points[i], one.points, rtol=0, atol=1e-12)
    np.testing.assert_allclose(res.gap, [0, 0.25, 0.5, 0, 0.3, 0, 0.5], atol=1e-12)


def test_floating_base_buffer_against_the_oracle():
    robot = _tb_arm(floating_base=True)
    assert robot.base_frame == "world"
    buf = StateBuffer(robot)

    def root_pose(t):
        # a constant-rate turn about a body-fixed axis, R(t) = R_c exp(t w): SLERP between
        # any two samples reproduces it exactly, as linear interpolation does the translation
        return _h(_rz(0.2) @ _axis_angle((1, 2, 3), 0.8 * t), [0.3 * t, 0.2, 0.1 * t])

    for k in range(21):
        t = k / 20
        T = root_pose(t)
        buf.add(
            t,
            {"tilt": 0.5 * t},
            base_pose=Transform.from_matrix(T, to_frame="world", from_frame="base"),
        )
    assert buf.base_pose_kind == "floating" and buf.outer_frame is None
    stamps = np.array([0.11, 0.5, 0.77, 0.999])
    p = np.array([[0.1, -0.2, 0.3]] * 4)
    res = kinechain.resolve(buf.at(stamps), p, sensor="cam")
    assert res.frame == "world"
    tree = oracle.parse(TB_ARM)
    for i, t in enumerate(stamps):
        links = tree.forward_kinematics({"tilt": 0.5 * t}, root_pose=root_pose(t))
        T = links["mount"] @ oracle.origin_matrix(CAM_XYZ, CAM_RPY)
        np.testing.assert_allclose(res.points[i], (T @ [*p[i], 1.0])[:3], rtol=0, atol=1e-9)
        one = kinechain.resolve(buf.at(t), p[i], sensor="cam")
        np.testing.assert_allclose(res.points[i], one.points, rtol=0, atol=1e-12)
    # a fixed-base robot's base frame cannot take a free-flyer pose
    with pytest.raises(FrameMismatchError):
        StateBuffer(_tb_arm()).add(0.0, base_pose=_pose(np.eye(3), [0, 0, 0], to="world", frm="l1"))


def test_per_point_stamps_many_detections_one_call(arm):
    # 200 000 detections with 200 000 distinct stamps: one call, no per-point chain loop
    buf = StateBuffer(arm)
    for k in range(101):
        t = k / 100
        buf.add(t, {"wrist_joint": 0.4 * t}, base_pose=_pose(np.eye(3), [0.3 * t, 0, 0]))
    rng = np.random.default_rng(0)
    n = 200_000
    stamps = rng.uniform(0.0, 1.0, size=n)
    p = np.tile([0.3, 0.1, 0.2], (n, 1))
    res = kinechain.resolve(buf.at(stamps), p, sensor="wrist_camera", target="odom")
    # by hand: wrist rotated by th = 0.4 t about z: p_wrist (0.8, 0.1) -> rotated, + x 0.3 t
    th = 0.4 * stamps
    x = 0.8 * np.cos(th) - 0.1 * np.sin(th) + 0.3 * stamps
    y = 0.8 * np.sin(th) + 0.1 * np.cos(th)
    # the joint and the base move linearly in time, so interpolation is exact
    np.testing.assert_allclose(res.points[:, 0], x, rtol=0, atol=1e-12)
    np.testing.assert_allclose(res.points[:, 1], y, rtol=0, atol=1e-12)
    np.testing.assert_allclose(res.points[:, 2], 1.45, rtol=0, atol=1e-12)
    assert res.trusted and res.stamp.shape == (n,)


def test_example_script_prints_both_errors(capsys):
    import re
    import runpy
    from pathlib import Path

    script = Path(__file__).resolve().parents[2] / "examples" / "stale_lookup.py"
    runpy.run_path(str(script), run_name="__main__")
    out = capsys.readouterr().out
    stale = float(re.search(r"error with the latest state\s*:\s*(\S+) m", out).group(1))
    fixed = float(re.search(r"error at the detection stamp\s*:\s*(\S+) m", out).group(1))
    assert abs(stale - 0.0195) < 1e-6 and fixed < 1e-9


# ------------------------------------------------------- threads, copies, stamps
def test_one_writer_many_readers_are_exact():
    """A writer adds states at increasing stamps while readers query stamps already
    added; every answer equals the interpolation of the known trajectory, bit for bit.

    Stamps t_k = k / 4 s (exact in binary); a query on a sample must return it, a query
    halfway (alpha = 0.5 exactly) must return 0.5 v_k + 0.5 v_(k+1). A query may find
    its sample already dropped by the window only if the writer has moved past it.
    """
    import sys
    import threading

    robot = load("panda")
    K, window, readers, queries = 20_000, 4.0, 4, 400
    V = robot.random_configuration(K, seed=np.random.default_rng(21))
    buf = StateBuffer(robot, window=window)
    added = [0]
    for k in range(12):
        buf.add(k / 4, V[k])
        added[0] = k + 1
    stop = threading.Event()
    bad: list[str] = []
    counts = [0] * readers

    def writer() -> None:
        for k in range(12, K):
            if stop.is_set():
                return
            buf.add(k / 4, V[k])
            added[0] = k + 1

    def reader(r: int) -> None:
        rng = np.random.default_rng(100 + r)
        while counts[r] < queries and not bad:
            n = added[0]
            k = int(rng.integers(max(0, n - 12), n - 1))
            half = bool(rng.integers(2))
            s = k / 4 + (0.125 if half else 0.0)
            want = 0.5 * V[k] + 0.5 * V[k + 1] if half else V[k]
            try:
                st = buf.at(s)
            except ExtrapolationError as exc:
                if not (exc.direction == "past" and s < (added[0] - 1) / 4 - window):
                    bad.append(f"{s}: {exc}")
                continue
            except Exception as exc:  # noqa: BLE001 - a bare ValueError is a failure
                bad.append(f"{s}: {type(exc).__name__}: {exc}")
                continue
            gaps = (0.125, 0.125) if half else (0.0, 0.0)
            if not np.array_equal(st.values, want) or (st.gap_before, st.gap_after) != gaps:
                bad.append(f"{s}: got {st.values[:3]}, want {want[:3]}")
            counts[r] += 1

    old = sys.getswitchinterval()
    sys.setswitchinterval(1e-6)
    try:
        threads = [threading.Thread(target=reader, args=(r,)) for r in range(readers)]
        w = threading.Thread(target=writer)
        w.start()
        for t in threads:
            t.start()
        for t in threads:
            t.join()
        stop.set()
        w.join()
    finally:
        sys.setswitchinterval(old)
    assert not bad, bad[:5]
    assert counts == [queries] * readers
    assert len(buf) == int(window * 4) + 1  # the window trimmed as the writer went


def test_add_copies_the_callers_array(arm):
    robot = load("panda")
    buf = StateBuffer(robot)
    q = robot.random_configuration(1, seed=np.random.default_rng(3))[0]
    kept = q.copy()
    buf.add(1.0, q)
    assert q.flags.writeable  # the caller's array and its flags are untouched
    q[:] = 0.0  # a later write by the caller does not reach the stored sample
    np.testing.assert_array_equal(buf.at(1.0).values, kept)
    assert not buf.at(1.0).values.flags.writeable


@pytest.mark.parametrize(
    "stamp, fragment",
    [
        ("9.5", r"real number of seconds .*'9.5' \(str\)"),
        (True, r"got True \(bool\)"),
        (np.bool_(False), r"bool"),
        (1e300, r"1e\+300 s is beyond MAX_STAMP_S"),
        (-2e10, r"beyond MAX_STAMP_S"),
        (10**400, r"beyond MAX_STAMP_S"),
        (1 + 0j, r"\(complex\)"),
        (np.complex128(2.0), r"complex128"),
        (b"1.0", r"bytes"),
    ],
    ids=["str", "bool", "np_bool", "1e300", "-2e10", "huge_int", "complex", "np_complex", "bytes"],
)
def test_stamp_validation(arm, stamp, fragment):
    buf = StateBuffer(arm)
    with pytest.raises(TimestampError, match=fragment):
        buf.add(stamp, {"wrist_joint": 0.0})
    assert len(buf) == 0
    buf.add(0.0)
    buf.add(1.0)
    with pytest.raises(TimestampError, match=fragment):
        buf.at(stamp)


def test_stamp_arrays_validated(arm):
    buf = StateBuffer(arm)
    buf.add(0.0)
    buf.add(1.0)
    with pytest.raises(TimestampError, match=r"MAX_STAMP_S.*row\(s\) \[1\]"):
        kinechain.resolve(buf.at([0.5, 1e300]), np.zeros((2, 3)), sensor="wrist_camera")
    for bad in (["0.5", "0.6"], [True, False], [0.5 + 0j, 0.6]):
        with pytest.raises(TimestampError, match="real numbers of seconds"):
            kinechain.resolve(buf.at(bad), np.zeros((2, 3)), sensor="wrist_camera")
    # real stamps of other types are accepted: numpy scalars, 0-d arrays, ints
    for ok in (np.float32(0.5), np.array(0.5), np.int64(1), 0):
        assert buf.at(ok).stamp == float(ok)


def test_joint_values_must_be_real(arm):
    robot = load("panda")
    buf = StateBuffer(robot)
    q = robot.random_configuration(1, seed=np.random.default_rng(4))[0]
    with pytest.raises(ConfigurationError, match="complex"):
        buf.add(0.0, q + 0.5j)
    with pytest.raises(ConfigurationError, match="booleans"):
        buf.add(0.0, np.ones(robot.dof, bool))
    with pytest.raises(ConfigurationError, match="strings"):
        buf.add(0.0, q.astype(str))
    with pytest.raises(ConfigurationError, match=r'joint "panda_joint2" is the boolean True'):
        buf.add(0.0, [0.0, True] + [0.0] * (robot.dof - 2))
    assert len(buf) == 0


def test_state_buffer_pickles_and_deep_copies():
    """A pickled or deep-copied buffer (with its robot) answers exactly as the original."""
    import copy
    import pickle

    buf = StateBuffer(_tb_arm(), window=5.0)
    rng = np.random.default_rng(6)
    for k in range(8):
        pose = _pose(_rz(0.1 * k), [0.2 * k, 0.0, 0.0], frm=buf.robot.base_frame)
        buf.add(0.5 * k, buf.robot.random_configuration(1, seed=rng)[0], base_pose=pose)
    stamps = [0.0, 0.3, 1.75, 3.5]
    want = [buf.at(s) for s in stamps]
    p = np.array([[0.1, 0.2, 0.3]] * len(stamps))
    res = kinechain.resolve(buf.at(stamps), p, sensor="cam", target="odom")
    for other in (pickle.loads(pickle.dumps(buf)), copy.deepcopy(buf)):
        assert len(other) == len(buf) and other.window == 5.0
        assert other.outer_frame == "odom" and other.base_pose_kind == buf.base_pose_kind
        for s, st in zip(stamps, want):
            got = other.at(s)
            np.testing.assert_array_equal(got.values, st.values)
            np.testing.assert_array_equal(got.base_pose.matrix, st.base_pose.matrix)
            assert not got.values.flags.writeable
        r2 = kinechain.resolve(other.at(stamps), p, sensor="cam", target="odom")
        np.testing.assert_array_equal(r2.points, res.points)
        other.add(
            4.0,
            other.robot.random_configuration(1, seed=rng)[0],
            base_pose=_pose(np.eye(3), [0, 0, 0]),
        )
        assert len(buf) == 8  # the copy is independent
    st = want[1]
    for back in (pickle.loads(pickle.dumps(st)), copy.deepcopy(st)):
        np.testing.assert_array_equal(back.values, st.values)
        assert dict(back.joints) == dict(st.joints) and back.gap_after == st.gap_after
        assert not back.values.flags.writeable
