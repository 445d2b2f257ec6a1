"""Camera models against OpenCV, by hand, and ROS camera_info files.

OpenCV is the outside peer: ``cv2.projectPoints`` (plumb_bob, rational_polynomial) and
``cv2.fisheye.projectPoints`` (equidistant) project; our ``back_project`` must invert
them, and our ``project`` must equal them. Neither of them reads K[0, 1]: skew is checked
by hand and against ``cv2.fisheye``'s ``alpha``.
"""

from __future__ import annotations

import math
import pickle
import sys
from types import SimpleNamespace

import numpy as np
import pytest

from kinechain.camera import undistort
from kinechain.camera.cameras import (
    UNDISTORT_MAX_ITERATIONS,
    UNDISTORT_TOLERANCE_PX,
    CameraIntrinsics,
)
from kinechain.errors import MissingDependencyError, SensorError, ShapeError

cv2 = pytest.importorskip("cv2")
yaml = pytest.importorskip("yaml")

# fx != fy, an off-centre principal point, realistic lenses for a 640x480 image.
MODELS = {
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


def camera(model: str, skew: float = 0.0) -> CameraIntrinsics:
    fx, fy, cx, cy, d = MODELS[model]
    return CameraIntrinsics(fx, fy, cx, cy, 640, 480, model, d, skew)


def cv2_project(cam: CameraIntrinsics, P: np.ndarray) -> np.ndarray:
    """OpenCV's projection of optical-frame points (N, 3); skew through fisheye's alpha."""
    K = np.array([[cam.fx, 0.0, cam.cx], [0.0, cam.fy, cam.cy], [0.0, 0.0, 1.0]])
    D = np.array(cam.distortion)
    r0 = np.zeros(3)
    if cam.distortion_model == "equidistant":
        out = cv2.fisheye.projectPoints(P.reshape(-1, 1, 3), r0, r0, K, D, alpha=cam.skew / cam.fx)
    else:
        assert cam.skew == 0.0, "cv2.projectPoints ignores K[0, 1]"
        out = cv2.projectPoints(P, r0, r0, K, D)
    return out[0].reshape(-1, 2)


def image_grid(cam: CameraIntrinsics, nu: int = 65, nv: int = 49) -> np.ndarray:
    """Pixels across the whole image, its border and corners included (N, 2)."""
    u = np.linspace(-0.5, cam.width - 0.5, nu)
    v = np.linspace(-0.5, cam.height - 0.5, nv)
    uu, vv = np.meshgrid(u, v)
    return np.stack([uu.ravel(), vv.ravel()], axis=1)


def field_points(cam: CameraIntrinsics, n: int = 61) -> np.ndarray:
    """Optical-frame points on a grid of rays covering the camera's image (and beyond it,
    up to the corners' angle), at depths 0.3 to 7 (N, 3)."""
    reach = 1.05 * np.abs(cam.undistort(image_grid(cam, 9, 9)).xy).max()
    g = np.linspace(-reach, reach, n)
    x, y = (a.ravel() for a in np.meshgrid(g, g))
    keep = np.hypot(x, y) < 0.97 * cam.field_radius
    x, y = x[keep], y[keep]
    z = np.geomspace(0.3, 7.0, len(x))
    return np.stack([x * z, y * z, z], axis=1)


# ------------------------------------------------------------------ OpenCV agreement
@pytest.mark.parametrize("model", list(MODELS))
def test_project_equals_opencv(model):
    cam = camera(model)
    P = field_points(cam)
    uv = cam.project(P)
    ref = cv2_project(cam, P)
    assert np.isfinite(uv).all()
    np.testing.assert_allclose(uv, ref, rtol=0, atol=1e-9)
    # the grid reaches past every image corner: the whole distorted field is covered
    assert (ref[:, 0].min() < 0) and (ref[:, 0].max() > 640) and (ref[:, 1].max() > 480)


@pytest.mark.parametrize("model", list(MODELS))
@pytest.mark.parametrize("depth_kind", ["z", "range"])
def test_back_project_inverts_opencv(model, depth_kind):
    cam = camera(model)
    P = field_points(cam)
    uv = cv2_project(cam, P)
    inside = (uv[:, 0] >= -0.5) & (uv[:, 0] <= 639.5) & (uv[:, 1] >= -0.5) & (uv[:, 1] <= 479.5)
    assert inside.sum() > 500
    P, uv = P[inside], uv[inside]
    depth = P[:, 2] if depth_kind == "z" else np.linalg.norm(P, axis=1)
    got = cam.back_project(uv, depth, depth_kind=depth_kind)
    rel = np.linalg.norm(got - P, axis=1) / np.linalg.norm(P, axis=1)
    assert rel.max() <= 1e-9, rel.max()


@pytest.mark.parametrize("model", list(MODELS))
def test_every_image_pixel_round_trips_through_opencv(model):
    # every pixel of the image, corners included, back-projects onto a ray that OpenCV
    # projects back onto that pixel
    cam = camera(model)
    uv = image_grid(cam)
    rep = cam.back_project_report(uv, 2.5)
    assert rep.converged.all()
    assert rep.residual_px.max() <= UNDISTORT_TOLERANCE_PX
    # within the tolerance, plus the rounding by which OpenCV's arithmetic differs (1e-13 px)
    tol = UNDISTORT_TOLERANCE_PX + 1e-12
    np.testing.assert_allclose(cv2_project(cam, np.array(rep.points)), uv, rtol=0, atol=tol)
    # Newton converges quadratically: a handful of steps, far below the cap
    assert 1 <= rep.iterations.max() <= 8 < UNDISTORT_MAX_ITERATIONS


@pytest.mark.parametrize("model", ["plumb_bob", "rational_polynomial"])
def test_undistort_agrees_with_opencv_undistort_points(model):
    cam = camera(model)
    uv = image_grid(cam, 17, 13)
    K, D = cam.to_opencv()
    crit = (cv2.TERM_CRITERIA_COUNT | cv2.TERM_CRITERIA_EPS, 1000, 1e-12)
    ref = cv2.undistortPoints(uv.reshape(-1, 1, 2), K, D, criteria=crit).reshape(-1, 2)
    np.testing.assert_allclose(cam.undistort(uv).xy, ref, rtol=0, atol=1e-11)


def test_skew_against_fisheye_alpha():
    cam = camera("equidistant", skew=4.35)  # alpha = skew / fx = 0.015
    P = field_points(cam, 31)
    np.testing.assert_allclose(cam.project(P), cv2_project(cam, P), rtol=0, atol=1e-9)
    uv = cv2_project(cam, P)
    inside = (uv[:, 0] >= -0.5) & (uv[:, 0] <= 639.5) & (uv[:, 1] >= -0.5) & (uv[:, 1] <= 479.5)
    got = cam.back_project(uv[inside], P[inside, 2])
    rel = np.linalg.norm(got - P[inside], axis=1) / np.linalg.norm(P[inside], axis=1)
    assert rel.max() <= 1e-9
    assert cam.K[0, 1] == 4.35


@pytest.mark.parametrize("model", ["plumb_bob", "rational_polynomial"])
def test_skew_by_hand(model):
    # cv2.projectPoints with K = I gives the distorted normalised (xd, yd); then by hand
    # u = fx xd + skew yd + cx, v = fy yd + cy
    cam = camera(model, skew=2.5)
    P = field_points(cam, 21)
    r0 = np.zeros(3)
    xd = cv2.projectPoints(P, r0, r0, np.eye(3), np.array(cam.distortion))[0].reshape(-1, 2)
    by_hand = np.stack(
        [cam.fx * xd[:, 0] + 2.5 * xd[:, 1] + cam.cx, cam.fy * xd[:, 1] + cam.cy], axis=1
    )
    np.testing.assert_allclose(cam.project(P), by_hand, rtol=0, atol=1e-9)
    inside = cam.visible(P)
    assert inside.sum() > 100
    got = cam.back_project(by_hand[inside], P[inside, 2])
    rel = np.linalg.norm(got - P[inside], axis=1) / np.linalg.norm(P[inside], axis=1)
    assert rel.max() <= 1e-9


# ------------------------------------------------------------------ Jacobians
def _fd(f, x, h):
    """Central differences of f (N, m) at x (N, k), step h per column: (N, m, k)."""
    cols = []
    for j in range(x.shape[1]):
        e = np.zeros(x.shape[1])
        e[j] = h[j]
        cols.append((f(x + e) - f(x - e)) / (2 * h[j]))
    return np.stack(cols, axis=-1)


@pytest.mark.parametrize("model", list(MODELS))
def test_project_jacobian_central_differences(model):
    cam = camera(model, skew=1.5 if model == "equidistant" else 0.0)
    P = field_points(cam, 9)
    J = cam.project_jacobian(P)
    fd = _fd(cam.project, P, [1e-6] * 3)
    assert J.shape == (len(P), 2, 3)
    np.testing.assert_allclose(J, fd, rtol=1e-6, atol=1e-6 * np.abs(J).max())


@pytest.mark.parametrize("model", list(MODELS))
def test_undistort_jacobian_central_differences(model):
    cam = camera(model, skew=1.5)
    uv = image_grid(cam, 9, 7)
    uv = np.clip(uv, 0.0, [639.0, 479.0])  # room for the differences inside the image
    J = cam.undistort_jacobian(uv)
    fd = _fd(lambda a: np.array(cam.undistort(a).xy), uv, [1e-2, 1e-2])
    np.testing.assert_allclose(J, fd, rtol=1e-6, atol=1e-7 * np.abs(J).max())
    # and it inverts the projection Jacobian at the undistorted ray
    xy = np.array(cam.undistort(uv).xy)
    Jp = cam.project_jacobian(np.column_stack([xy, np.ones(len(xy))]))[:, :, :2]
    np.testing.assert_allclose(J @ Jp, np.broadcast_to(np.eye(2), J.shape), atol=1e-12)


@pytest.mark.parametrize("model", list(MODELS))
@pytest.mark.parametrize("depth_kind", ["z", "range"])
def test_back_project_jacobian_central_differences(model, depth_kind):
    cam = camera(model)
    uv = np.clip(image_grid(cam, 7, 5), 0.0, [639.0, 479.0])
    d = np.linspace(0.4, 3.0, len(uv))
    ud = np.column_stack([uv, d])
    J = cam.back_project_jacobian(uv, d, depth_kind)
    fd = _fd(lambda a: cam.back_project(a[:, :2], a[:, 2], depth_kind), ud, [1e-2, 1e-2, 1e-6])
    np.testing.assert_allclose(J, fd, rtol=1e-6, atol=1e-7 * np.abs(J).max())


def test_pinhole_jacobians_by_hand():
    # p = ((u - cx) z / fx, (v - cy) z / fy, z): the formula covariance uses today
    cam = CameraIntrinsics(615.0, 600.0, 320.0, 240.0, 640, 480)
    J = cam.back_project_jacobian([[443.0, 117.0]], [1.23])[0]
    expected = [[1.23 / 615, 0, 123 / 615], [0, 1.23 / 600, -123 / 600], [0, 0, 1]]
    np.testing.assert_allclose(J, expected, rtol=1e-15, atol=1e-17)


# ------------------------------------------------------------------ the field and its fold
def test_fold_radius_by_hand():
    # plumb_bob k1 = -0.4: r_d = r - 0.4 r^3 folds at r^2 = 1 / 1.2
    strong = CameraIntrinsics(600.0, 600.0, 320.0, 240.0, 640, 480, "plumb_bob", (-0.4, 0, 0, 0, 0))
    assert strong.field_radius == pytest.approx(math.sqrt(1 / 1.2), rel=1e-12)
    # equidistant k1 = -0.5: theta_d' = 1 - 1.5 theta^2 = 0 at theta = sqrt(2/3)
    fish = CameraIntrinsics(300.0, 300.0, 320.0, 240.0, 640, 480, "equidistant", (-0.5, 0, 0, 0))
    assert fish.field_radius == pytest.approx(math.tan(math.sqrt(2 / 3)), rel=1e-12)
    # rational_polynomial with a pole: 1 + k4 r^2 = 0 at r^2 = 1 / 0.8 before any fold
    pole = CameraIntrinsics(
        600.0, 600.0, 320.0, 240.0, 640, 480, "rational_polynomial", (0, 0, 0, 0, 0, -0.8, 0, 0)
    )
    assert pole.field_radius == pytest.approx(math.sqrt(1 / 0.8), rel=1e-12)
    # the pinhole and the test lenses have no fold
    assert CameraIntrinsics(600.0, 600.0, 320.0, 240.0, 640, 480).field_radius == math.inf
    assert camera("rational_polynomial").field_radius == math.inf


def test_pixels_beyond_the_fold_are_flagged():
    # k1 = -0.4: the fold's image is the circle r_d = 0.913 (1 - 0.4 / 1.2) = 0.6086, i.e.
    # 365 px around the principal point; the image corners (400 px away) lie beyond it
    cam = CameraIntrinsics(600.0, 600.0, 320.0, 240.0, 640, 480, "plumb_bob", (-0.4, 0, 0, 0, 0))
    uv = np.array([[0.0, 0.0], [639.0, 479.0], [320.0 + 300.0, 240.0], [320.0, 240.0 + 200.0]])
    und = cam.undistort(uv)
    assert und.converged.tolist() == [False, False, True, True]
    assert (und.residual_px[:2] > 1.0).all() and (und.residual_px[2:] <= 1e-9).all()
    with pytest.raises(
        SensorError, match=r"beyond the field of the plumb_bob lens \(row\(s\) \[0, 1\]"
    ):
        cam.back_project(uv, 1.0)
    rep = cam.back_project_report(uv, 1.0)
    assert rep.converged.tolist() == [False, False, True, True]
    # the converged ones are right: x = 300 / 600 = r - 0.4 r^3 -> r by hand (Cardano)
    r = np.roots([-0.4, 0.0, 1.0, -0.5])
    r = float(min(z.real for z in r if abs(z.imag) < 1e-12 and 0 < z.real < 0.913))
    np.testing.assert_allclose(rep.points[2], [r, 0.0, 1.0], rtol=0, atol=1e-12)
    # points beyond the field do not project; frustum corners beyond it are NaN
    beyond = np.array([[1.0, 0.0, 1.0], [0.5, 0.0, 1.0], [0.0, 0.0, -1.0]])
    assert cam.projectable(beyond).tolist() == [False, True, False]
    assert np.isnan(cam.project(beyond)[[0, 2]]).all() and np.isfinite(cam.project(beyond)[1]).all()
    assert np.isnan(cam.frustum_corners(1.0)).all()


def test_fisheye_pixels_beyond_the_fold_are_flagged():
    # k1 = -0.5: theta_d = theta - 0.5 theta^3 peaks at theta = sqrt(2/3), theta_d = 0.5443,
    # i.e. 163.3 px from the principal point at f = 300
    cam = CameraIntrinsics(300.0, 300.0, 320.0, 240.0, 640, 480, "equidistant", (-0.5, 0, 0, 0))
    und = cam.undistort([[320.0 + 250.0, 240.0], [320.0, 240.0 - 90.0], [320.0, 240.0]])
    assert und.converged.tolist() == [False, True, True]
    # theta - 0.5 theta^3 = 90 / 300 by hand, then y = -tan(theta)
    th = min(z.real for z in np.roots([-0.5, 0, 1, -0.3]) if abs(z.imag) < 1e-12 and z.real > 0)
    np.testing.assert_allclose(und.xy[1], [0.0, -math.tan(th)], rtol=0, atol=1e-13)
    np.testing.assert_array_equal(und.xy[2], [0.0, 0.0])
    assert und.iterations[2] == 0


def test_newton_numpy_fallback_takes_the_same_steps(monkeypatch):
    # the numba kernel and the numpy fallback run the same algorithm
    strong = CameraIntrinsics(600.0, 610.0, 321.0, 243.0, 640, 480, "plumb_bob", (-0.4, 0, 0, 0, 0))
    fold = CameraIntrinsics(300.0, 310.0, 321.0, 243.0, 640, 480, "equidistant", (-0.5, 0, 0, 0))
    results = []
    for kernel in ("numba", None):
        if kernel is None:
            monkeypatch.setitem(undistort._NUMBA, "kernel", None)
        for cam in (*(camera(m, 1.0) for m in MODELS), fold, strong):
            results.append(cam.undistort(image_grid(cam, 33, 25)))
    half = len(results) // 2
    for a, b in zip(results[:half], results[half:]):
        np.testing.assert_allclose(a.xy, b.xy, rtol=0, atol=1e-14)
        assert (a.converged == b.converged).all() and (a.iterations == b.iterations).all()
    assert not results[half - 1].converged.all()  # the strong lens flags its corners


# ------------------------------------------------------------------ pinhole (the default)
def test_pinhole_default_by_hand():
    cam = CameraIntrinsics(615.0, 615.0, 320.0, 240.0, 640, 480)
    assert cam.distortion_model == "plumb_bob" and cam.distortion == (0.0,) * 5
    assert cam.skew == 0.0 and cam.field_radius == math.inf
    np.testing.assert_allclose(
        cam.back_project([443, 117], 1.23), [0.246, -0.246, 1.23], atol=1e-15
    )
    np.testing.assert_allclose(cam.back_project([320, 240], 2.0), [0.0, 0.0, 2.0], atol=0)
    np.testing.assert_allclose(cam.project([0.246, -0.246, 1.23]), [443.0, 117.0], atol=1e-12)
    assert cam.undistort([[443, 117]]).iterations.tolist() == [0]
    # range depth: the pixel's ray has length sqrt(0.2^2 + 0.2^2 + 1) per unit z
    n = math.sqrt(1.08)
    np.testing.assert_allclose(
        cam.back_project([443, 117], 1.23 * n, "range"), [0.246, -0.246, 1.23], rtol=1e-15
    )


def test_pixel_and_depth_validation_messages():
    cam = camera("plumb_bob")
    with pytest.raises(ShapeError, match="outside the 640x480 image"):
        cam.back_project([300, 600], 1.0)  # (v, u) swapped
    with pytest.raises(ShapeError, match=r"\(2,\) or \(N, 2\)"):
        cam.back_project([1, 2, 3], 1.0)
    with pytest.raises(ShapeError, match=r"row\(s\) \[0, 2\]"):
        cam.back_project([[10, 10], [20, 20], [5, 5]], [-1.0, 1.0, np.nan])
    with pytest.raises(ShapeError, match=r"along the ray \(range\)"):
        cam.back_project([10, 10], 0.0, depth_kind="range")
    with pytest.raises(ShapeError, match="NaN or inf"):
        cam.undistort([np.nan, 2])
    with pytest.raises(ShapeError, match="depth must be a scalar or shape"):
        cam.back_project([[1, 2], [3, 4]], [1.0, 2.0, 3.0])
    with pytest.raises(ShapeError, match="points contain NaN"):
        cam.project([[0.0, 0.0, 1.0], [np.inf, 0.0, 1.0]])
    with pytest.raises(ShapeError, match=r"\(3,\) or \(N, 3\)"):
        cam.project([1.0, 2.0])
    with pytest.raises(SensorError, match='depth_kind must be "z" or "range"'):
        cam.back_project([10, 10], 1.0, depth_kind="depth")
    with pytest.raises(SensorError, match="n = 0 must be a positive integer"):
        cam.border(1.0, 0)


def test_constructor_validation():
    with pytest.raises(SensorError, match="fx"):
        CameraIntrinsics(0.0, 600.0, 320.0, 240.0, 640, 480)
    with pytest.raises(SensorError, match="image size"):
        CameraIntrinsics(600.0, 600.0, 320.0, 240.0, 0, 480)
    with pytest.raises(SensorError, match="image size 640.5x480 must be positive integers"):
        CameraIntrinsics(600.0, 600.0, 320.0, 240.0, 640.5, 480)
    with pytest.raises(SensorError, match=r"has 4 coefficients; plumb_bob takes 5 \(k1, k2, p1"):
        CameraIntrinsics(600.0, 600.0, 320.0, 240.0, 640, 480, "plumb_bob", (0.1, 0, 0, 0))
    with pytest.raises(
        SensorError,
        match=r"unknown distortion model 'fisheye'\. Valid models: plumb_bob, rational_polynomial, equidistant",
    ):
        CameraIntrinsics(600.0, 600.0, 320.0, 240.0, 640, 480, "fisheye", (0.1, 0, 0, 0))
    with pytest.raises(SensorError, match="distortion coefficients must be finite"):
        CameraIntrinsics(600.0, 600.0, 320.0, 240.0, 640, 480, "equidistant", (np.nan, 0, 0, 0))
    with pytest.raises(SensorError, match="skew = inf must be finite"):
        CameraIntrinsics(600.0, 600.0, 320.0, 240.0, 640, 480, skew=math.inf)
    with pytest.raises(SensorError, match="rectification is not a rotation"):
        CameraIntrinsics(
            600.0, 600.0, 320.0, 240.0, 640, 480, rectification=(2, 0, 0, 0, 1, 0, 0, 0, 1)
        )


def test_values_are_immutable_and_pickle():
    cam = camera("rational_polynomial", 1.0)
    cam.project([0.1, 0.1, 1.0])  # fills the lens cache
    back = pickle.loads(pickle.dumps(cam))
    assert back == cam and hash(back) == hash(cam)
    np.testing.assert_array_equal(back.project([0.1, 0.1, 1.0]), cam.project([0.1, 0.1, 1.0]))
    with pytest.raises(AttributeError):
        cam.fx = 1.0  # type: ignore[misc]
    assert not cam.K.flags.writeable
    uv = np.array([[100.0, 100.0], [200.0, 50.0]])
    before = uv.copy()
    rep = cam.back_project_report(uv, 1.0)
    assert not rep.points.flags.writeable and not rep.converged.flags.writeable
    np.testing.assert_array_equal(uv, before)


def test_border_and_frustum_corners():
    cam = CameraIntrinsics(500.0, 500.0, 319.5, 239.5, 640, 480)
    c = cam.frustum_corners(2.0)
    # pinhole corners at pixel edges (-0.5, -0.5) ... (639.5, 479.5): x = +-320 * 2 / 500
    np.testing.assert_allclose(
        c, [[-1.28, -0.96, 2], [1.28, -0.96, 2], [1.28, 0.96, 2], [-1.28, 0.96, 2]], atol=1e-15
    )
    lens = camera("plumb_bob")
    b = lens.border(1.0, 8)
    assert b.shape == (32, 3) and np.isfinite(b).all()
    # the border's points project onto the image border (OpenCV as the peer)
    uv = cv2_project(lens, b)
    on_edge = np.minimum.reduce(
        [
            np.abs(uv[:, 0] + 0.5),
            np.abs(uv[:, 0] - 639.5),
            np.abs(uv[:, 1] + 0.5),
            np.abs(uv[:, 1] - 479.5),
        ]
    )
    assert on_edge.max() <= 1e-9


# ------------------------------------------------------------------ OpenCV and ROS I/O
def test_from_opencv_and_back():
    K = np.array([[600.0, 0.5, 331.7], [0.0, 630.0, 252.3], [0.0, 0.0, 1.0]])
    cam = CameraIntrinsics.from_opencv(K, np.array([[-0.28, 0.07, 8e-4, -5e-4]]), 640, 480)
    assert cam.distortion == (-0.28, 0.07, 8e-4, -5e-4, 0.0) and cam.skew == 0.5
    K2, D2 = cam.to_opencv()
    np.testing.assert_array_equal(K2, K)
    np.testing.assert_array_equal(D2, [-0.28, 0.07, 8e-4, -5e-4, 0.0])
    fish = CameraIntrinsics.from_opencv(
        K, [0.05, -0.01, 0.003, -0.0005], 640, 480, model="equidistant"
    )
    assert fish.distortion_model == "equidistant"
    with pytest.raises(
        SensorError,
        match=r"D has 8 coefficients; model 'plumb_bob' takes 5 .* model='rational_polynomial'",
    ):
        CameraIntrinsics.from_opencv(K, np.zeros(8), 640, 480)
    with pytest.raises(SensorError, match="not upper triangular"):
        CameraIntrinsics.from_opencv(K.T, np.zeros(5), 640, 480)
    with pytest.raises(SensorError, match=r"K\[2,2\] = 2 must be 1"):
        CameraIntrinsics.from_opencv(2 * K, np.zeros(5), 640, 480)
    with pytest.raises(SensorError, match="K must hold 9 numbers"):
        CameraIntrinsics.from_opencv(K[:2], np.zeros(5), 640, 480)


# The file exactly as camera_calibration_parsers' writeCalibrationYml emits it (ROS 2).
CALIBRATION_YAML = """\
image_width: 640
image_height: 480
camera_name: narrow_stereo
camera_matrix:
  rows: 3
  cols: 3
  data: [600.5, 0, 331.7, 0, 630.25, 252.3, 0, 0, 1]
distortion_model: plumb_bob
distortion_coefficients:
  rows: 1
  cols: 5
  data: [-0.28, 0.07, 0.0008, -0.0005, 0]
rectification_matrix:
  rows: 3
  cols: 3
  data: [1, 0, 0, 0, 1, 0, 0, 0, 1]
projection_matrix:
  rows: 3
  cols: 4
  data: [590.125, 0, 329.25, 0, 0, 621.75, 250.875, 0, 0, 0, 1, 0]
"""


def test_camera_info_yaml_round_trip(tmp_path):
    path = tmp_path / "narrow_stereo.yaml"
    path.write_text(CALIBRATION_YAML)
    cam = CameraIntrinsics.from_camera_info(path)
    assert (cam.fx, cam.fy, cam.cx, cam.cy, cam.width, cam.height) == (
        600.5,
        630.25,
        331.7,
        252.3,
        640,
        480,
    )
    assert cam.distortion == (-0.28, 0.07, 0.0008, -0.0005, 0.0)
    assert cam.P[0, 0] == 590.125 and cam.P[1, 2] == 250.875
    # the dict it writes is the file's content, and the file it writes reads back equal
    assert cam.to_camera_info("narrow_stereo") == yaml.safe_load(CALIBRATION_YAML)
    again = tmp_path / "again.yaml"
    again.write_text(yaml.safe_dump(cam.to_camera_info("narrow_stereo"), sort_keys=False))
    assert CameraIntrinsics.from_camera_info(str(again)) == cam
    for model in MODELS:
        c = camera(model, 0.75)
        assert CameraIntrinsics.from_camera_info(c.to_camera_info()) == c


def _message(**over):
    msg = {
        "width": 752,
        "height": 480,
        "distortion_model": "plumb_bob",
        "d": [-0.28, 0.07, 8e-4, -5e-4, 0.0],
        "k": [600.0, 0.0, 380.0, 0.0, 630.0, 250.0, 0.0, 0.0, 1.0],
        "r": [1.0, 0, 0, 0, 1.0, 0, 0, 0, 1.0],
        "p": [590.0, 0, 378.0, 0, 0, 620.0, 248.0, 0, 0, 0, 1.0, 0],
        "binning_x": 0,
        "binning_y": 0,
        "roi": {"x_offset": 0, "y_offset": 0, "height": 0, "width": 0, "do_rectify": False},
    }
    msg.update(over)
    return msg


def test_unequal_binning_divides_each_row_by_its_own_factor():
    """binning_x = 4, binning_y = 1 (a horizontally binned sensor): u and the first row of
    K shrink by 4, v and the second row stay, as REP-104 defines them."""
    full = CameraIntrinsics.from_camera_info(_message())
    cam = CameraIntrinsics.from_camera_info(_message(binning_x=4, binning_y=1))
    assert (cam.fx, cam.cx, cam.fy, cam.cy) == (600.0 / 4, 380.0 / 4, 630.0, 250.0)
    assert (cam.width, cam.height) == (752 // 4, 480)
    np.testing.assert_allclose(cam.P[:2], [[590.0 / 4, 0, 378.0 / 4, 0], [0, 620.0, 248.0, 0]])
    tall = CameraIntrinsics.from_camera_info(_message(binning_x=1, binning_y=3))
    assert (tall.fx, tall.cx, tall.fy, tall.cy) == (600.0, 380.0, 630.0 / 3, 250.0 / 3)
    assert (tall.width, tall.height) == (752, 480 // 3)
    # a point seen at (u, v) in the full image appears at (u / 4, v) and at (u, v / 3)
    P = np.array([[0.05, 0.02, 1.0], [-0.1, 0.05, 2.0], [0.2, -0.1, 1.5]])
    np.testing.assert_allclose(cam.project(P), full.project(P) / [4.0, 1.0], rtol=0, atol=1e-12)
    np.testing.assert_allclose(tall.project(P), full.project(P) / [1.0, 3.0], rtol=0, atol=1e-12)


def test_camera_info_message_binning_and_roi_by_hand():
    full = CameraIntrinsics.from_camera_info(_message())
    assert (full.fx, full.cx, full.width, full.height) == (600.0, 380.0, 752, 480)
    # REP-104 use case 6: 2x2 binning, ROI 200x300 at (106, 70) in full-resolution pixels
    roi = {"x_offset": 106, "y_offset": 70, "height": 300, "width": 200, "do_rectify": True}
    cam = CameraIntrinsics.from_camera_info(_message(binning_x=2, binning_y=2, roi=roi))
    assert (cam.fx, cam.fy, cam.cx, cam.cy) == (300.0, 315.0, (380.0 - 106) / 2, (250.0 - 70) / 2)
    assert (cam.width, cam.height) == (100, 150)
    assert cam.distortion == full.distortion  # binning leaves normalised coordinates alone
    np.testing.assert_allclose(cam.P[:2], [[295.0, 0, 136.0, 0], [0, 310.0, 89.0, 0]])
    # a point seen at (u, v) in the full image appears at ((u - 106) / 2, (v - 70) / 2)
    P = np.array([[0.05, 0.02, 1.0], [-0.1, 0.05, 2.0]])
    np.testing.assert_allclose(
        cam.project(P), (full.project(P) - [106.0, 70.0]) / 2.0, rtol=0, atol=1e-12
    )
    # ROS 1 field names and message objects
    ros1 = _message()
    for k in "kdrp":
        ros1[k.upper()] = ros1.pop(k)
    assert CameraIntrinsics.from_camera_info(ros1) == full
    obj = SimpleNamespace(**_message(roi=SimpleNamespace(**roi), binning_x=2, binning_y=2))
    assert CameraIntrinsics.from_camera_info(obj) == cam
    # empty D: the pinhole; all-zero P and R: not given
    bare = CameraIntrinsics.from_camera_info(
        _message(d=[], distortion_model="", p=[0] * 12, r=[0] * 9)
    )
    assert bare.distortion == (0.0,) * 5 and bare.projection is None and bare.rectification is None


@pytest.mark.parametrize(
    ("over", "match"),
    [
        ({"d": [0.1, 0.0, 0.0, 0.0]}, r'field "d" has 4 coefficients; plumb_bob takes 5'),
        ({"distortion_model": "equidistant"}, r'field "d" has 5 coefficients; equidistant takes 4'),
        (
            {"distortion_model": "plumb-bob"},
            r'unknown distortion model .plumb-bob.; did you mean "plumb_bob"',
        ),
        ({"k": [600.0, 0, 380, 1.0, 630, 250, 0, 0, 1]}, r'field "k" = .* is not upper triangular'),
        ({"k": [0.0] * 9}, r'field "k": K\[0\] = 0 marks an uncalibrated camera'),
        ({"k": [600.0, 0, 380, 0, 630, 250]}, r'field "k" must hold 9 numbers'),
        (
            {"d": [0.0] * 5, "p": [590.0, 0, 378.0, 0, 0, 620.0, 248.0, 0, 0, 0, 1.0, 0]},
            r'field "p": P\[:3, :3\] = .* contradicts K',
        ),
        ({"p": [590.0, 0, 378.0, 0, 0, 620.0, 248.0, 0, 0, 0, 2.0, 0]}, r'field "p" = .* must be'),
        ({"r": [0.0, 1, 0, 1, 0, 0, 0, 0, 1]}, r'field "r" is not a rotation .*det = -1'),
        (
            {"roi": {"x_offset": 600, "y_offset": 0, "width": 200, "height": 100}},
            "roi .* does not fit",
        ),
        ({"binning_x": 1000}, "binning 1000x1 leaves no pixel"),
        ({"binning_x": -2}, r'field "binning_x" = -2 must be a non-negative integer'),
        ({"width": 752.0}, "image width = 752.0 must be a non-negative integer"),
        ({"d": ["a"]}, r'field "d" must be a list of numbers'),
    ],
)
def test_camera_info_errors_name_the_field(over, match):
    with pytest.raises(SensorError, match=match):
        CameraIntrinsics.from_camera_info(_message(**over))


def test_camera_info_file_errors(tmp_path, monkeypatch):
    with pytest.raises(SensorError, match="does not exist"):
        CameraIntrinsics.from_camera_info(tmp_path / "nope.yaml")
    bad = tmp_path / "bad.yaml"
    bad.write_text("image_width: 640\ncamera_matrix: [1, 2\n")
    with pytest.raises(SensorError, match=r"not valid YAML \(line \d+, column \d+\): expected"):
        CameraIntrinsics.from_camera_info(bad)
    cvfs = tmp_path / "opencv.yaml"
    cvfs.write_text("%YAML:1.0\n---\ncamera_matrix: !!opencv-matrix\n  rows: 3\n")
    with pytest.raises(SensorError, match="OpenCV FileStorage file.*from_opencv"):
        CameraIntrinsics.from_camera_info(cvfs)
    wrong = tmp_path / "wrong.yaml"
    wrong.write_text(CALIBRATION_YAML.replace("  rows: 3\n  cols: 4", "  rows: 4\n  cols: 3"))
    with pytest.raises(
        SensorError, match=r'field "projection_matrix" is 4x3 with 12 numbers; expected 3x4'
    ):
        CameraIntrinsics.from_camera_info(wrong)
    missing = tmp_path / "missing.yaml"
    missing.write_text(CALIBRATION_YAML.replace("image_height: 480\n", ""))
    with pytest.raises(SensorError, match='missing field "image_height"'):
        CameraIntrinsics.from_camera_info(missing)
    with pytest.raises(SensorError, match="neither camera_matrix .* nor k"):
        CameraIntrinsics.from_camera_info({"width": 640})
    good = tmp_path / "good.yaml"
    good.write_text(CALIBRATION_YAML)
    monkeypatch.setitem(sys.modules, "yaml", None)  # PyYAML not installed
    with pytest.raises(
        MissingDependencyError,
        match=r'needs PyYAML, which is not installed; pip install "kinechain\[yaml\]" '
        r'\(from a clone: pip install "\.\[yaml\]"\); or pass the parsed dict',
    ):
        CameraIntrinsics.from_camera_info(good)
