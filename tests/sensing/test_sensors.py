"""Sensors and resolve(): expected values by hand or from the independent oracle.

The oracle (:mod:`kinechain.verify.oracle`) reads the URDF itself and composes plain
numpy matrices; it shares no code with the Pinocchio path under test. Sensor
placements are written out by hand here, not read from ``robots/sensors.json``.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

import kinechain
from kinechain import R_BODY_OPTICAL, CameraIntrinsics, Resolution, Sensor
from kinechain.constants import ROUND_TRIP_TOLERANCE_M
from kinechain.errors import (
    FrameMismatchError,
    FrameNotFoundError,
    KinechainError,
    SensorError,
    ShapeError,
    UnitMismatchError,
    UntrustedTransformError,
)
from kinechain.loading import load
from kinechain.transform import Transform
from kinechain.verify import oracle

#: R_body_optical written out by hand: optical z (forward) = body x, optical x
#: (right) = -body y, optical y (down) = -body z. Columns are the optical axes in body.
R_BODY_OPTICAL_BY_HAND = np.array([[0.0, 0.0, 1.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0]])


def _oracle_T_world_optical(robot, joints):
    """T_world_wrist_camera from the oracle chain @ the hand-written optical mount."""
    links = oracle.forward_kinematics(robot.source.entry.urdf, joints)
    T_link_optical = np.eye(4)
    T_link_optical[:3, :3] = R_BODY_OPTICAL_BY_HAND  # sensors.json: xyz 0, rpy 0, optical
    return links["camera_link"] @ T_link_optical


# ------------------------------------------------------------ worked example
def test_worked_example_end_to_end(arm):
    # Source document: T_base_wrist = translate(0, 0, 1.00), T_wrist_camera =
    # translate(0.50, 0, 0.25), identity rotations; x = 0.30 + 0.50, y = 0.10,
    # z = 0.20 + 0.25 + 1.00.
    res = kinechain.resolve(arm.at(), [0.30, 0.10, 0.20], sensor="wrist_camera")
    assert isinstance(res, Resolution)
    np.testing.assert_allclose(res.points, [0.80, 0.10, 1.45], rtol=0, atol=1e-12)
    assert res.points.shape == (3,)
    assert res.round_trip_error < 1e-12
    assert res.trusted is True
    assert (res.frame, res.sensor, res.unit) == ("base", "wrist_camera", "m")
    assert res.transform.name == "T_base_wrist_camera"
    np.testing.assert_allclose(res.transform.translation, [0.50, 0.0, 1.25], atol=1e-15)
    assert res.stamp is None and res.gap is None
    assert res.worst_row == 0


def test_worked_example_step_one_into_the_wrist(arm):
    # Step 1 of the step-through: camera -> wrist gives (0.80, 0.10, 0.45).
    res = kinechain.resolve(arm.at(), [0.30, 0.10, 0.20], sensor="wrist_camera", target="wrist")
    np.testing.assert_allclose(res.points, [0.80, 0.10, 0.45], rtol=0, atol=1e-12)
    assert res.frame == "wrist"


def test_worked_example_in_millimetres_and_centimetres(arm):
    mm = kinechain.resolve(arm.at(), [300.0, 100.0, 200.0], sensor="wrist_camera", unit="mm")
    cm = kinechain.resolve(
        arm.at(), [30, 10, 20], sensor="wrist_camera", unit="cm"
    )  # integer dtype too
    for res in (mm, cm):
        np.testing.assert_allclose(res.points, [0.80, 0.10, 1.45], rtol=0, atol=1e-12)
        assert res.unit == "m"
        assert res.round_trip_error < 1e-12


def test_unknown_unit_lists_valid_units(arm):
    with pytest.raises(UnitMismatchError) as exc:
        kinechain.resolve(
            arm.at(), [300.0, 100.0, 200.0], sensor="wrist_camera", unit="millimetres"
        )
    msg = str(exc.value)
    assert "millimetres" in msg and "'cm'" in msg and "'m'" in msg and "'mm'" in msg
    assert msg.startswith("Unknown length unit 'millimetres'")
    assert "for detections; valid units: ['cm', 'm', 'mm']" in msg


def test_detection_declared_in_wrong_frame_raises(arm):
    with pytest.raises(FrameMismatchError, match='declared in frame "camera"'):
        kinechain.resolve(arm.at(), [0.30, 0.10, 0.20], sensor="wrist_camera", frame="camera")
    ok = kinechain.resolve(
        arm.at(), [0.30, 0.10, 0.20], sensor="wrist_camera", frame="wrist_camera"
    )
    np.testing.assert_allclose(ok.points, [0.80, 0.10, 1.45], atol=1e-12)


def test_joint_rotation_hand_computed(arm):
    # wrist_joint = +90 deg about base z: the wrist/camera offsets rotate with it.
    # p_wrist = (0.80, 0.10, 0.45); Rz(90) (x, y) = (-y, x) -> (-0.10, 0.80); z + 1.00.
    res = kinechain.resolve(
        arm.at({"wrist_joint": math.pi / 2}), [0.30, 0.10, 0.20], sensor="wrist_camera"
    )
    np.testing.assert_allclose(res.points, [-0.10, 0.80, 1.45], rtol=0, atol=1e-12)


def test_outer_base_pose_without_buffer(arm):
    # T_odom_base: yaw +90 deg, translation (1, 2, 0). p_base = (0.80, 0.10, 1.45)
    # -> Rz(90): (-0.10, 0.80, 1.45) -> + (1, 2, 0) = (0.90, 2.80, 1.45).
    T_odom_base = Transform(
        [[0, -1, 0], [1, 0, 0], [0, 0, 1]], [1, 2, 0], to_frame="odom", from_frame="base"
    )
    res = kinechain.resolve(
        arm.at(base_pose=T_odom_base), [0.30, 0.10, 0.20], sensor="wrist_camera", target="odom"
    )
    np.testing.assert_allclose(res.points, [0.90, 2.80, 1.45], rtol=0, atol=1e-12)
    assert res.transform.name == "T_odom_wrist_camera"
    # the base frame is still the default target; the outer pose does not move it
    res = kinechain.resolve(
        arm.at(base_pose=T_odom_base), [0.30, 0.10, 0.20], sensor="wrist_camera"
    )
    np.testing.assert_allclose(res.points, [0.80, 0.10, 1.45], atol=1e-12)
    # a base pose in millimetres is converted, not guessed
    res = kinechain.resolve(
        arm.at(base_pose=T_odom_base.to_unit("mm")),
        [0.30, 0.10, 0.20],
        sensor="wrist_camera",
        target="odom",
    )
    np.testing.assert_allclose(res.points, [0.90, 2.80, 1.45], atol=1e-12)


def test_base_pose_labels_and_outer_target_checked(arm):
    wrong = Transform.identity("odom")  # T_odom_odom: not from the base frame
    with pytest.raises(FrameMismatchError, match="T_<outer>_base"):
        kinechain.resolve(arm.at(base_pose=wrong), [0, 0, 0], sensor="wrist_camera")
    inner = Transform(np.eye(3), [0, 0, 0], to_frame="wrist", from_frame="base")
    with pytest.raises(FrameMismatchError, match="not an outer frame"):
        kinechain.resolve(arm.at(base_pose=inner), [0, 0, 0], sensor="wrist_camera")
    with pytest.raises(FrameNotFoundError, match="base_pose=T_odom_base"):
        kinechain.resolve(arm.at(), [0, 0, 0], sensor="wrist_camera", target="odom")
    with pytest.raises(FrameNotFoundError, match='did you mean "wrist"'):
        kinechain.resolve(arm.at(), [0, 0, 0], sensor="wrist_camera", target="wirst")


# --------------------------------------------------------------- validation
def test_unknown_sensor_suggests(arm):
    with pytest.raises(SensorError, match='did you mean "wrist_camera"'):
        kinechain.resolve(arm.at(), [0, 0, 0], sensor="wrist_cam")
    with pytest.raises(SensorError, match="not a sensor"):
        kinechain.resolve(arm.at(), [0, 0, 0], sensor="camera")  # a link, not a sensor


def test_bad_detections_raise_shape_errors(arm):
    with pytest.raises(ShapeError, match="shape"):
        kinechain.resolve(arm.at(), [0.3, 0.1], sensor="wrist_camera")
    with pytest.raises(ShapeError, match="shape"):
        kinechain.resolve(arm.at(), np.zeros((2, 2, 3)), sensor="wrist_camera")
    with pytest.raises(ShapeError, match="real numbers"):
        kinechain.resolve(arm.at(), ["a", "b", "c"], sensor="wrist_camera")
    pts = np.zeros((5, 3))
    pts[3, 1] = np.nan
    pts[4, 0] = np.inf
    with pytest.raises(ShapeError, match=r"row\(s\) \[3, 4\]") as exc:
        kinechain.resolve(arm.at(), pts, sensor="wrist_camera")
    assert "detections contain NaN or inf" in str(exc.value)


def test_a_stamp_alone_is_not_a_state(arm):
    with pytest.raises(
        kinechain.ConfigurationError, match=r"a state: robot.at\(joints, base_pose=...\)"
    ):
        kinechain.resolve(1.0, [0, 0, 0], sensor="wrist_camera")


def test_shapes_dtypes_and_readonly_result(arm):
    empty = kinechain.resolve(arm.at(), np.empty((0, 3)), sensor="wrist_camera")
    assert empty.points.shape == (0, 3) and empty.round_trip_error == 0.0 and empty.trusted
    pts32 = np.array([[0.30, 0.10, 0.20], [0.0, 0.0, 0.0]], np.float32)
    res = kinechain.resolve(arm.at(), pts32, sensor="wrist_camera")
    assert res.points.dtype == np.float64 and res.points.shape == (2, 3)
    np.testing.assert_allclose(res.points[1], [0.5, 0.0, 1.25], atol=1e-15)
    with pytest.raises(ValueError):
        res.points[0, 0] = 1.0
    with pytest.raises(dataclasses.FrozenInstanceError):
        res.trusted = False  # type: ignore[misc]
    assert "2 point(s) wrist_camera -> base" in repr(res)


# ----------------------------------------------------------- 1M vs the oracle
def test_one_million_points_against_the_oracle(ur5):
    rng = np.random.default_rng(7)
    joints = ur5.random_configuration(rng)
    p = rng.uniform(-3.0, 3.0, size=(1_000_000, 3))
    res = kinechain.resolve(ur5.at(joints), p, sensor="wrist_camera")
    assert res.points.shape == (1_000_000, 3) and res.frame == "world"
    assert res.trusted and res.round_trip_error < 1e-12
    T = _oracle_T_world_optical(ur5, joints)
    rows = rng.choice(len(p), size=300, replace=False)
    expected = p[rows] @ T[:3, :3].T + T[:3, 3]
    np.testing.assert_allclose(res.points[rows], expected, rtol=0, atol=1e-9)
    np.testing.assert_allclose(res.transform.matrix, T, rtol=0, atol=1e-12)


def test_one_million_points_in_millimetres(ur5):
    rng = np.random.default_rng(8)
    joints = ur5.random_configuration(rng)
    p_mm = rng.uniform(-3000.0, 3000.0, size=(1_000_000, 3)).astype(np.float32)
    res = kinechain.resolve(ur5.at(joints), p_mm, sensor="wrist_camera", unit="mm")
    T = _oracle_T_world_optical(ur5, joints)
    rows = rng.choice(len(p_mm), size=300, replace=False)
    p_m = p_mm[rows].astype(np.float64) / 1000.0
    np.testing.assert_allclose(res.points[rows], p_m @ T[:3, :3].T + T[:3, 3], rtol=0, atol=1e-9)
    assert res.trusted


# ----------------------------------------------------------------- trust
def test_untrusted_far_points(ur5):
    rng = np.random.default_rng(3)
    joints = ur5.random_configuration(rng)
    far = rng.uniform(-1.0, 1.0, size=(64, 3)) * 1e12  # ulp(1e12 m) ~ 1.2e-4 m
    far[5] = [0.3, 0.1, 0.2]  # one ordinary point among them
    with pytest.raises(UntrustedTransformError) as exc:
        kinechain.resolve(ur5.at(joints), far, sensor="wrist_camera")
    eps = exc.value.epsilon
    assert eps > ROUND_TRIP_TOLERANCE_M
    assert f"{eps:.3e}" in str(exc.value) and "allow_untrusted=True" in str(exc.value)

    res = kinechain.resolve(ur5.at(joints), far, sensor="wrist_camera", allow_untrusted=True)
    assert res.trusted is False
    assert res.round_trip_error == eps
    # the epsilon is real: recompute the round trip independently with the oracle's
    # transform and a general matrix inverse
    T = _oracle_T_world_optical(ur5, joints)
    fwd = far @ T[:3, :3].T + T[:3, 3]
    Ti = np.linalg.inv(T)
    back = fwd @ Ti[:3, :3].T + Ti[:3, 3]
    eps_independent = np.linalg.norm(back - far, axis=1).max()
    assert eps_independent > ROUND_TRIP_TOLERANCE_M
    assert 0.1 * eps_independent < eps < 10 * eps_independent
    assert res.worst_row != 5  # not the ordinary point
    # while points at robot scale round-trip to float64 precision
    near = kinechain.resolve(ur5.at(joints), far[:, :] * 1e-12, sensor="wrist_camera")
    assert near.trusted and near.round_trip_error < 1e-14


def test_overflow_is_untrusted_not_nan(arm):
    huge = np.array([[1e308, 1e308, 1e308]])
    with pytest.raises(UntrustedTransformError) as exc:
        kinechain.resolve(arm.at({"wrist_joint": 0.7}), huge, sensor="wrist_camera", unit="m")
    assert math.isinf(exc.value.epsilon)


# ---------------------------------------------------------------- pixels
def test_back_projection_hand_computed(ur5):
    # fx = fy = 615, cx = 320, cy = 240 (sensors.json). Pixel (443, 117), depth 1.23 m:
    # x = (443 - 320) * 1.23 / 615 = 123 * 1.23 / 615 = 0.2 * 1.23 = 0.246
    # y = (117 - 240) * 1.23 / 615 = -0.246,  z = 1.23
    intr = ur5.sensors["wrist_camera"].intrinsics
    assert (intr.fx, intr.fy, intr.cx, intr.cy) == (615.0, 615.0, 320.0, 240.0)
    np.testing.assert_allclose(
        intr.back_project([443, 117], 1.23), [0.246, -0.246, 1.23], atol=1e-15
    )
    # the principal point back-projects onto the optical axis
    np.testing.assert_allclose(intr.back_project([320, 240], 2.0), [0.0, 0.0, 2.0], atol=0)

    rng = np.random.default_rng(11)
    joints = ur5.random_configuration(rng)
    T = _oracle_T_world_optical(ur5, joints)
    expected = T[:3, :3] @ [0.246, -0.246, 1.23] + T[:3, 3]
    res = kinechain.resolve(
        ur5.at(joints), kinechain.Pixels([443, 117], 1.23), sensor="wrist_camera"
    )
    np.testing.assert_allclose(res.points, expected, rtol=0, atol=1e-12)
    assert res.points.shape == (3,) and res.trusted
    mm = kinechain.resolve(
        ur5.at(joints), kinechain.Pixels([[443, 117]], [1230.0]), sensor="wrist_camera", unit="mm"
    )
    np.testing.assert_allclose(mm.points, [expected], rtol=0, atol=1e-12)


def test_back_projection_many_pixels(ur5):
    # (N, 2) pixels with per-pixel depth, checked against the formula row by row
    intr = ur5.sensors["wrist_camera"].intrinsics
    uv = np.array([[0.0, 0.0], [639.0, 479.0], [320.0, 100.0]])
    z = np.array([0.5, 1.0, 4.0])
    pts = intr.back_project(uv, z)
    expected = [
        [(0 - 320) * 0.5 / 615, (0 - 240) * 0.5 / 615, 0.5],
        [(639 - 320) * 1.0 / 615, (479 - 240) * 1.0 / 615, 1.0],
        [0.0, (100 - 240) * 4.0 / 615, 4.0],
    ]
    np.testing.assert_allclose(pts, expected, rtol=0, atol=1e-15)


def test_pixel_errors(arm, ur5):
    with pytest.raises(SensorError, match="no camera intrinsics"):
        kinechain.resolve(arm.at(), kinechain.Pixels([1, 2], 1.0), sensor="wrist_camera")
    with pytest.raises(ShapeError, match=r"row\(s\) \[1\]"):
        kinechain.resolve(
            ur5.at(), kinechain.Pixels([[10, 10], [20, 20]], [1.0, 0.0]), sensor="wrist_camera"
        )
    with pytest.raises(ShapeError, match=r"row\(s\) \[0, 2\]"):
        kinechain.resolve(
            ur5.at(),
            kinechain.Pixels([[10, 10], [20, 20], [5, 5]], [-1.0, 1.0, np.nan]),
            sensor="wrist_camera",
        )
    with pytest.raises(ShapeError, match="outside the 640x480 image"):
        kinechain.resolve(
            ur5.at(), kinechain.Pixels([300, 600], 1.0), sensor="wrist_camera"
        )  # (v, u) swapped
    with pytest.raises(ShapeError, match=r"\(2,\) or \(N, 2\)"):
        kinechain.resolve(ur5.at(), kinechain.Pixels([1, 2, 3], 1.0), sensor="wrist_camera")
    with pytest.raises(ShapeError, match="depth must be"):
        kinechain.resolve(
            ur5.at(), kinechain.Pixels([[1, 2], [3, 4]], [1.0, 2.0, 3.0]), sensor="wrist_camera"
        )
    with pytest.raises(ShapeError, match="NaN or inf"):
        kinechain.resolve(ur5.at(), kinechain.Pixels([np.nan, 2], 1.0), sensor="wrist_camera")
    with pytest.raises(FrameMismatchError):
        kinechain.resolve(
            ur5.at(), kinechain.Pixels([1, 2], 1.0), sensor="wrist_camera", frame="camera_link"
        )
    with pytest.raises(UnitMismatchError):
        kinechain.resolve(
            ur5.at(), kinechain.Pixels([1, 2], 1.0), sensor="wrist_camera", unit="inch"
        )


def test_intrinsics_validation():
    with pytest.raises(SensorError, match="fx"):
        CameraIntrinsics(0.0, 600.0, 320.0, 240.0, 640, 480)
    with pytest.raises(SensorError, match="image size"):
        CameraIntrinsics(600.0, 600.0, 320.0, 240.0, 0, 480)


# ----------------------------------------------------------- attach_sensor
def test_attach_sensor_errors():
    robot = load("worked_example_arm")
    T = Transform.from_xyz_rpy([0, 0, 0.1], [0, 0, 0], to_frame="camra", from_frame="cam2")
    with pytest.raises(FrameNotFoundError, match='did you mean "camera"'):
        robot.attach_sensor("cam2", "camra", T)
    T = Transform.from_xyz_rpy([0, 0, 0.1], [0, 0, 0], to_frame="camera", from_frame="wrist")
    with pytest.raises(SensorError, match='"wrist" collides with an existing frame'):
        robot.attach_sensor("wrist", "camera", T)
    T = Transform.from_xyz_rpy([0, 0, 0.1], [0, 0, 0], to_frame="camera", from_frame="wrist_camera")
    with pytest.raises(SensorError, match="existing sensor"):
        robot.attach_sensor("wrist_camera", "camera", T)
    T = Transform.from_xyz_rpy([0, 0, 0.1], [0, 0, 0], to_frame="wrist", from_frame="cam2")
    with pytest.raises(FrameMismatchError, match="needs T_camera_cam2, got T_wrist_cam2"):
        robot.attach_sensor("cam2", "camera", T)
    T = Transform.from_xyz_rpy([0, 0, 0.1], [0, 0, 0], to_frame="camera", from_frame="cam3")
    with pytest.raises(FrameMismatchError, match="needs T_camera_cam2"):
        robot.attach_sensor("cam2", "camera", T)
    T = Transform.from_xyz_rpy(
        [0, 0, 100], [0, 0, 0], to_frame="camera", from_frame="cam2", unit="mm"
    )
    with pytest.raises(UnitMismatchError):
        robot.attach_sensor("cam2", "camera", T)
    assert "cam2" not in robot.sensors and "cam2" not in robot.frame_names


def test_attached_sensor_resolves():
    robot = load("worked_example_arm")
    # a sensor 0.1 m above the camera link, yawed +90 deg: (x, y) -> (-y, x)
    T = Transform.from_xyz_rpy(
        [0, 0, 0.1], [0, 0, math.pi / 2], to_frame="camera", from_frame="cam2"
    )
    s = robot.attach_sensor("cam2", "camera", T)
    assert isinstance(s, Sensor) and robot.sensors["cam2"] is s
    # p_camera = (-0.10, 0.30, 0.20 + 0.10); + (0.50, 0, 1.25) -> (0.40, 0.30, 1.55)
    res = kinechain.resolve(robot.at(), [0.30, 0.10, 0.20], sensor="cam2")
    np.testing.assert_allclose(res.points, [0.40, 0.30, 1.55], rtol=0, atol=1e-12)


# ---------------------------------------------------- optical convention
def test_optical_frame_convention(ur5):
    np.testing.assert_array_equal(R_BODY_OPTICAL, R_BODY_OPTICAL_BY_HAND)
    assert not R_BODY_OPTICAL.flags.writeable
    rng = np.random.default_rng(5)
    for _ in range(5):
        joints = ur5.random_configuration(rng)
        poses = ur5.fk(joints)
        R_opt = poses["wrist_camera"].rotation
        R_body = poses["camera_link"].rotation
        np.testing.assert_allclose(R_opt[:, 2], R_body[:, 0], atol=1e-12)  # z forward = x
        np.testing.assert_allclose(R_opt[:, 0], -R_body[:, 1], atol=1e-12)  # x right = -y
        np.testing.assert_allclose(R_opt[:, 1], -R_body[:, 2], atol=1e-12)  # y down = -z
        # and against the oracle's camera_link: the optical axis is its x axis
        links = oracle.forward_kinematics(ur5.source.entry.urdf, joints)
        np.testing.assert_allclose(R_opt[:, 2], links["camera_link"][:3, 0], atol=1e-12)
        # a point 1 m straight ahead of the camera lies 1 m along camera_link's x axis
        res = kinechain.resolve(ur5.at(joints), [0.0, 0.0, 1.0], sensor="wrist_camera")
        T = links["camera_link"]
        np.testing.assert_allclose(res.points, T[:3, 3] + T[:3, 0], atol=1e-12)


# --------------------------------------------------------------------- resolve_batch
def test_resolve_batch_each_detection_with_its_own_configuration():
    robot = load("ur5_camera")
    rng = np.random.default_rng(5)
    n = 500
    Q = robot.random_configuration(n, seed=rng)
    p = rng.uniform(-0.3, 0.3, (n, 3)) + [0, 0, 0.6]
    res = kinechain.resolve(kinechain.states(robot, Q), p, sensor="wrist_camera")
    assert res.points.shape == (n, 3) and res.trusted and res.round_trip_error < 1e-12
    for i in rng.integers(0, n, 25):  # each row equals a per-configuration resolve
        one = kinechain.resolve(robot.at(Q[i]), p[i], sensor="wrist_camera")
        np.testing.assert_allclose(res.points[i], one.points, atol=1e-12)
        np.testing.assert_allclose(
            res.transform_for(int(i)).matrix, one.transform.matrix, atol=1e-12
        )
    # into another robot frame, in mm
    res_mm = kinechain.resolve(
        kinechain.states(robot, Q),
        p * 1000,
        sensor="wrist_camera",
        unit="mm",
        target="forearm_link",
    )
    i = 7
    expected = robot.transform("forearm_link", "wrist_camera", Q[i]).apply(p[i])
    np.testing.assert_allclose(res_mm.points[i], expected, atol=1e-12)


def test_resolve_batch_errors():
    robot = load("ur5_camera")
    Q = np.zeros((3, robot.dof))
    with pytest.raises(ShapeError, match="one configuration per point"):
        kinechain.resolve(kinechain.states(robot, Q), np.zeros((2, 3)), sensor="wrist_camera")
    with pytest.raises(ShapeError, match=r"\(N, 3\)"):
        kinechain.resolve(kinechain.states(robot, Q[:1]), np.zeros(3), sensor="wrist_camera")
    with pytest.raises(SensorError):
        kinechain.resolve(kinechain.states(robot, Q), np.zeros((3, 3)), sensor="wrist_cam")
    Q[1, 2] = np.nan
    with pytest.raises(KinechainError, match="row 1"):
        kinechain.resolve(kinechain.states(robot, Q), np.zeros((3, 3)), sensor="wrist_camera")
