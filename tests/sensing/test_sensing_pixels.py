"""Pixels through real lenses, end to end (issue 15): distorted pixels of known points seen by
a camera on Panda's hand resolve to those points in the base frame; the pixel round trip
joins the epsilon gate; ``project`` is its inverse. Expected values come from the oracle
(its own FK), a hand-written camera mount, and OpenCV's projection (an outside peer)."""

from __future__ import annotations

import math

import numpy as np
import pytest

import kinechain
from kinechain.camera.cameras import CameraIntrinsics
from kinechain.errors import SensorError, UntrustedTransformError
from kinechain.transform import Transform
from kinechain.verify import oracle

cv2 = pytest.importorskip("cv2")

JOINTS = {
    "panda_joint1": 0.3,
    "panda_joint2": -0.4,
    "panda_joint3": 0.2,
    "panda_joint4": -2.1,
    "panda_joint5": 0.1,
    "panda_joint6": 1.9,
    "panda_joint7": 0.6,
}
# fx != fy, off-centre principal point, the wide lens of the issue and two others
LENSES = {
    "plumb_bob": (600.0, 630.0, 331.7, 252.3, (-0.28, 0.07, 8e-4, -5e-4, -0.005)),
    "rational_polynomial": (
        600.0,
        630.0,
        331.7,
        252.3,
        (0.5, -0.1, 1e-3, -8e-4, 0.02, 0.8, -0.05, 0.01),
    ),
    "equidistant": (290.0, 305.0, 327.4, 246.1, (0.05, -0.01, 0.003, -0.0005)),
}
# the mount, by hand: xyz (0.05, 0, 0.04) on panda_hand, rotated -90 deg about z
T_HAND_CAM = np.array(
    [[0.0, 1.0, 0.0, 0.05], [-1.0, 0.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.04], [0.0, 0.0, 0.0, 1.0]]
)


def camera(model: str) -> CameraIntrinsics:
    fx, fy, cx, cy, d = LENSES[model]
    return CameraIntrinsics(fx, fy, cx, cy, 640, 480, model, d)


def attach(robot, model: str) -> str:
    T = Transform.from_rigid(T_HAND_CAM, "panda_hand", "cam", "m")
    robot.attach_sensor("cam", "panda_hand", T, intrinsics=camera(model))
    return "cam"


def oracle_T_base_cam(robot) -> np.ndarray:
    return oracle.forward_kinematics(robot.source.entry.urdf, JOINTS)["panda_hand"] @ T_HAND_CAM


def cv2_pixels(cam: CameraIntrinsics, P: np.ndarray) -> np.ndarray:
    K = np.array([[cam.fx, 0.0, cam.cx], [0.0, cam.fy, cam.cy], [0.0, 0.0, 1.0]])
    D, r0 = np.array(cam.distortion), np.zeros(3)
    if cam.distortion_model == "equidistant":
        return cv2.fisheye.projectPoints(P.reshape(-1, 1, 3), r0, r0, K, D)[0].reshape(-1, 2)
    return cv2.projectPoints(P, r0, r0, K, D)[0].reshape(-1, 2)


def scene(cam: CameraIntrinsics, n: int = 400, seed: int = 7) -> np.ndarray:
    """Optical-frame points (n, 3) [m] whose pixels lie inside the image, edges included."""
    rng = np.random.default_rng(seed)
    P = np.column_stack(
        [rng.uniform(-1.2, 1.2, 10 * n), rng.uniform(-0.9, 0.9, 10 * n), np.ones(10 * n)]
    )
    P *= rng.uniform(0.3, 2.5, 10 * n)[:, None]
    uv = cv2_pixels(cam, P)
    inside = (uv[:, 0] > 0) & (uv[:, 0] < 639) & (uv[:, 1] > 0) & (uv[:, 1] < 479)
    P = P[inside & cam.projectable(P)][:n]
    assert len(P) == n
    return P


@pytest.mark.parametrize("model", sorted(LENSES))
@pytest.mark.parametrize("depth_kind", ["z", "range"])
def test_distorted_pixels_resolve_to_the_known_base_points(panda, model, depth_kind):
    sensor = attach(panda, model)
    cam = panda.sensors[sensor].intrinsics
    P_cam = scene(cam)
    T = oracle_T_base_cam(panda)
    P_base = P_cam @ T[:3, :3].T + T[:3, 3]  # the known points, base frame
    uv = cv2_pixels(cam, P_cam)  # what the camera sees, by OpenCV
    depth = P_cam[:, 2] if depth_kind == "z" else np.linalg.norm(P_cam, axis=1)
    res = kinechain.resolve(
        panda.at(JOINTS), kinechain.Pixels(uv, depth, depth_kind=depth_kind), sensor=sensor
    )
    assert res.frame == "panda_link0" and res.trusted
    assert np.abs(res.points - P_base).max() <= 1e-9  # [m]
    # the pixel round trip is reported and within the undistortion tolerance
    assert 0.0 <= res.pixel_round_trip_error <= 1e-9
    # the same pixels in millimetres of depth give the same metres
    mm = kinechain.resolve(
        panda.at(JOINTS),
        kinechain.Pixels(uv, depth * 1e3, depth_kind=depth_kind),
        sensor=sensor,
        unit="mm",
    )
    assert np.abs(mm.points - P_base).max() <= 1e-9


def test_the_pinhole_formula_would_be_far_off(panda):
    # the symptom: the wide lens's raw pixels taken as pinhole pixels misplace points
    sensor = attach(panda, "plumb_bob")
    cam = panda.sensors[sensor].intrinsics
    P_cam = scene(cam)
    uv = cv2_pixels(cam, P_cam)
    pin = CameraIntrinsics(cam.fx, cam.fy, cam.cx, cam.cy, 640, 480)
    err = np.linalg.norm(pin.back_project(uv, P_cam[:, 2]) - P_cam, axis=1)
    assert err.max() > 0.05  # [m]: what resolve_pixels returned before distortion was modelled


def strong_lens_robot(panda):
    # k1 = -0.4: the fold's image is 365 px around the principal point (test_cameras.py),
    # so the image corners lie beyond the lens's field
    cam = CameraIntrinsics(600.0, 600.0, 320.0, 240.0, 640, 480, "plumb_bob", (-0.4, 0, 0, 0, 0))
    T = Transform.from_rigid(T_HAND_CAM, "panda_hand", "cam", "m")
    panda.attach_sensor("cam", "panda_hand", T, intrinsics=cam)
    return panda


@pytest.mark.parametrize("bad_row", [0, 1, 2])
def test_a_pixel_that_does_not_converge_is_refused(panda, bad_row):
    robot = strong_lens_robot(panda)
    uv = np.array([[620.0, 240.0], [320.0, 440.0], [330.0, 250.0]])
    uv[bad_row] = (0.0, 0.0)  # an image corner, beyond the fold
    with pytest.raises(
        UntrustedTransformError, match=rf"row\(s\) \[{bad_row}\].*did not converge"
    ) as exc:
        kinechain.resolve(robot.at(JOINTS), kinechain.Pixels(uv, 1.0), sensor="cam")
    assert math.isnan(exc.value.epsilon) and exc.value.pixel_round_trip_error > 1.0
    # allowed: an untrusted result that says how far the pixel round trip is off
    res = kinechain.resolve(
        robot.at(JOINTS), kinechain.Pixels(uv, 1.0), sensor="cam", allow_untrusted=True
    )
    assert res.trusted is False and res.pixel_round_trip_error > 1.0
    assert res.round_trip_error <= 1e-12  # the chain itself is fine
    good = [k for k in range(3) if k != bad_row]
    ok = kinechain.resolve(robot.at(JOINTS), kinechain.Pixels(uv[good], 1.0), sensor="cam")
    np.testing.assert_array_equal(res.points[good], ok.points)
    # with noise, the refused row's covariance is NaN, the others are as without it
    noisy = kinechain.resolve(
        robot.at(JOINTS),
        kinechain.Pixels(uv, 1.0),
        sensor="cam",
        allow_untrusted=True,
        noise=kinechain.Noise(pixel_sigma=0.5),
    )
    assert np.isnan(noisy.covariance[bad_row]).all() and np.isfinite(noisy.covariance[good]).all()


def test_pixels_outside_the_image_are_refused_as_before(panda):
    robot = strong_lens_robot(panda)
    from kinechain.errors import ShapeError

    with pytest.raises(ShapeError, match=r"lies outside the 640x480 image"):
        kinechain.resolve(robot.at(JOINTS), kinechain.Pixels([700.0, 10.0], 1.0), sensor="cam")


def test_a_sensor_without_intrinsics_cannot_project(panda):
    T = Transform.from_rigid(np.eye(4), "panda_hand", "imu", "m")
    panda.attach_sensor("imu", "panda_hand", T)
    with pytest.raises(SensorError, match=r'sensor "imu" of panda has no camera intrinsics'):
        kinechain.project(panda.at(JOINTS), [0.5, 0.0, 0.5], sensor="imu")


@pytest.mark.parametrize("model", sorted(LENSES))
def test_project_is_the_inverse_of_resolve_pixels(panda, model):
    sensor = attach(panda, model)
    cam = panda.sensors[sensor].intrinsics
    P_cam = scene(cam, n=50)
    T = oracle_T_base_cam(panda)
    P_base = P_cam @ T[:3, :3].T + T[:3, 3]
    behind = T[:3, :3] @ np.array([0.1, 0.0, -1.0]) + T[:3, 3]  # 1 m behind the camera
    pts = np.vstack([P_base, behind])
    proj = kinechain.project(panda.at(JOINTS), pts, sensor=sensor)
    uv, visible = proj
    np.testing.assert_allclose(uv[:-1], cv2_pixels(cam, P_cam), rtol=0, atol=1e-9)
    assert visible[:-1].all() and not visible[-1] and not proj.in_front[-1]
    assert np.isnan(uv[-1]).all()  # documented: NaN rows for points the camera cannot see
    np.testing.assert_allclose(proj.points_sensor[:-1], P_cam, rtol=0, atol=1e-12)
    # one point: (2,) and a bool
    one = kinechain.project(panda.at(JOINTS), P_base[0], sensor=sensor)
    assert one.pixels.shape == (2,) and one.visible is True


def test_project_into_an_outer_frame_and_outside_the_image(panda):
    sensor = attach(panda, "plumb_bob")
    T_odom_base = Transform.from_xyz_rpy(
        (1.0, -2.0, 0.0), (0.0, 0.0, 0.7), to_frame="odom", from_frame="panda_link0"
    )
    T = oracle_T_base_cam(panda)
    p_cam = np.array([[0.1, -0.05, 0.8], [0.9, 0.0, 1.0]])  # the second projects off the image
    p_base = p_cam @ T[:3, :3].T + T[:3, 3]
    p_odom = p_base @ np.asarray(T_odom_base.rotation).T + np.asarray(T_odom_base.translation)
    proj = kinechain.project(
        panda.at(JOINTS, base_pose=T_odom_base), p_odom, sensor=sensor, frame="odom"
    )
    cam = panda.sensors[sensor].intrinsics
    np.testing.assert_allclose(proj.pixels, cv2_pixels(cam, p_cam), rtol=0, atol=1e-9)
    assert proj.in_front.tolist() == [True, True] and proj.visible.tolist() == [True, False]
    assert proj.transform.to_frame == sensor and proj.transform.from_frame == "odom"


def test_the_declared_panda_hand_camera_is_distorted(panda):
    cam = panda.sensors["hand_camera"].intrinsics
    assert cam.distortion_model == "plumb_bob" and cam.distortion[0] == -0.28
    # a pixel resolved and projected back lands on itself
    res = kinechain.resolve(
        panda.at(JOINTS), kinechain.Pixels([[600.0, 40.0]], [1.3]), sensor="hand_camera"
    )
    back = kinechain.project(panda.at(JOINTS), res.points, sensor="hand_camera")
    np.testing.assert_allclose(back.pixels, [[600.0, 40.0]], rtol=0, atol=1e-8)
