"""Camera cases the lens tests do not reach, computed by hand: a skewed ideal pinhole (no
distortion: the closed-form path, not Newton's) and unequal CameraInfo binning."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np

from kinechain.camera.cameras import CameraIntrinsics

FX, FY, CX, CY, SKEW = 600.0, 640.0, 330.0, 250.0, 3.7  # [px]
UV = np.array([[320.0, 240.0], [10.0, 470.0], [630.0, 5.0], [0.0, 0.0]])  # [px]
DEPTH = np.array([1.0, 0.5, 2.0, 3.0])  # [m] along the optical axis


def test_skewed_pinhole_back_projection_and_projection_by_hand():
    """K = [[fx, s, cx], [0, fy, cy], [0, 0, 1]] without distortion: y = (v - cy) / fy,
    x = (u - cx - s y) / fx, the point (x z, y z, z); forward u = fx x + s y + cx."""
    cam = CameraIntrinsics(FX, FY, CX, CY, 640, 480, skew=SKEW)
    assert cam.lens.is_identity and cam.K[0, 1] == SKEW
    y = (UV[:, 1] - CY) / FY
    x = (UV[:, 0] - CX - SKEW * y) / FX
    by_hand = np.stack([x * DEPTH, y * DEPTH, DEPTH], axis=1)
    np.testing.assert_allclose(cam.back_project(UV, DEPTH), by_hand, rtol=0, atol=1e-15)
    # the skew moves the corner pixel's ray by s (v - cy) / (fx fy) = 0.0024 in x: far
    # beyond the tolerance above
    assert abs(x[3] - (UV[3, 0] - CX) / FX) > 2e-3
    und = cam.undistort(UV)
    np.testing.assert_allclose(und.xy, np.stack([x, y], axis=1), rtol=0, atol=1e-15)
    assert und.converged.all()
    # forward, by hand, from known points
    P = np.array([[0.1, -0.2, 1.0], [-0.3, 0.25, 2.0]])
    u = FX * P[:, 0] / P[:, 2] + SKEW * P[:, 1] / P[:, 2] + CX
    v = FY * P[:, 1] / P[:, 2] + CY
    np.testing.assert_allclose(cam.project(P), np.stack([u, v], axis=1), rtol=0, atol=1e-12)
    # d(x, y)/d(u, v) = K2^-1 = [[1/fx, -s/(fx fy)], [0, 1/fy]], scaled by the depth
    J = cam.back_project_jacobian(UV[:1], DEPTH[:1])[0]
    want = np.array([[1 / FX, -SKEW / (FX * FY)], [0.0, 1 / FY]]) * DEPTH[0]
    np.testing.assert_allclose(J[:2, :2], want, rtol=1e-12, atol=0)
    np.testing.assert_allclose(J[:, 2], [x[0], y[0], 1.0], rtol=0, atol=1e-15)


def _info(**over):
    msg = {
        "width": 752,
        "height": 480,
        "distortion_model": "plumb_bob",
        "d": [-0.28, 0.07, 8e-4, -5e-4, 0.0],
        "k": [600.0, 1.2, 380.0, 0.0, 630.0, 250.0, 0.0, 0.0, 1.0],
        "r": [1.0, 0, 0, 0, 1.0, 0, 0, 0, 1.0],
        "p": [590.0, 0, 378.0, 0, 0, 620.0, 248.0, 0, 0, 0, 1.0, 0],
        "binning_x": 2,
        "binning_y": 4,
        "roi": {"x_offset": 0, "y_offset": 0, "height": 0, "width": 0, "do_rectify": False},
    }
    msg.update(over)
    return msg


def test_unequal_binning_by_hand():
    """sensor_msgs/CameraInfo: binning_x = 2 divides row 0 of K and P (and the width) by 2,
    binning_y = 4 row 1 (and the height) by 4 (image_geometry's PinholeCameraModel)."""
    for info in (_info(), SimpleNamespace(**_info())):
        cam = CameraIntrinsics.from_camera_info(info)
        assert (cam.fx, cam.skew, cam.cx) == (300.0, 0.6, 190.0)
        assert (cam.fy, cam.cy) == (157.5, 62.5)
        assert (cam.width, cam.height) == (376, 120)
        np.testing.assert_array_equal(
            cam.P, [[295.0, 0, 189.0, 0], [0, 155.0, 62.0, 0], [0, 0, 1.0, 0]]
        )
    # a point at (u, v) in the full image is at (u / 2, v / 4) in the binned one
    full = CameraIntrinsics.from_camera_info(_info(binning_x=0, binning_y=0))
    P = np.array([[0.05, 0.02, 1.0], [-0.1, 0.05, 2.0]])
    np.testing.assert_allclose(cam.project(P), full.project(P) / [2.0, 4.0], rtol=0, atol=1e-12)
