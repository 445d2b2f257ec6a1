"""Sensing inputs no other test used: a skewed pinhole (no lens), unequal binning, and a
camera on a ROS body frame rotated by something other than R_BODY_OPTICAL.

Each expected value is computed independently: the pinhole's ray is ``K^-1 (u, v, 1)`` by
numpy's solver, binning follows REP-104 (row 0 of K divided by ``binning_x``, row 1 by
``binning_y``, the image ``width // binning_x`` x ``height // binning_y``) written out.
"""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest

from kinechain.camera.cameras import CameraIntrinsics
from kinechain.camera.optical import R_BODY_OPTICAL
from kinechain.errors import KinechainWarning
from kinechain.loading import load
from kinechain.transform import Transform

#: A 640x480 pinhole with skew: fx != fy, an off-centre principal point [px].
FX, FY, CX, CY, SKEW = 600.0, 630.0, 331.7, 252.3, 2.5


def test_a_skewed_pinhole_back_projects_through_the_inverse_of_k():
    """Without a lens the skew is the only term coupling v into x: rows far from cy make
    ``skew * y`` worth several pixels, so a back-projection that drops it is off."""
    cam = CameraIntrinsics(FX, FY, CX, CY, 640, 480, skew=SKEW)
    assert cam.distortion == (0.0,) * 5  # the pinhole
    u, v = np.meshgrid([5.0, 160.0, 331.7, 500.0, 635.0], [3.0, 120.0, 252.3, 400.0, 478.0])
    uv = np.stack([u.ravel(), v.ravel()], axis=1)
    depth = np.linspace(0.4, 3.0, len(uv))
    K = np.array([[FX, SKEW, CX], [0.0, FY, CY], [0.0, 0.0, 1.0]])
    rays = np.linalg.solve(K, np.column_stack([uv, np.ones(len(uv))]).T).T
    expected = rays * depth[:, None]  # depth along z: (x z, y z, z)
    got = cam.back_project(uv, depth)
    np.testing.assert_allclose(got, expected, rtol=0, atol=1e-12)
    # and back: K p / z is the pixel, by hand
    np.testing.assert_allclose(cam.project(expected), uv, rtol=0, atol=1e-9)
    # the skew matters here: ignoring it moves x by skew * y * z / fx
    y = (uv[:, 1] - CY) / FY
    assert np.abs(SKEW * y * depth / FX).max() > 1e-3


def _message(**over: object) -> dict:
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


def test_a_camera_turned_arbitrarily_from_a_body_frame_is_not_known_optical():
    """On ``camera_link`` (a body frame by its name) only the identity (its axes: refused)
    and exactly R_BODY_OPTICAL say which way the camera looks; a quarter turn about z says
    nothing, so the camera is taken as optical with the warning asking for convention=."""
    robot = load("ur5_camera")
    cam = CameraIntrinsics(600.0, 600.0, 320.0, 240.0, 640, 480)
    T = Transform.from_xyz_rpy(
        [0, 0, 0], [0, 0, math.pi / 2], to_frame="camera_link", from_frame="m"
    )
    assert np.linalg.norm(np.asarray(T.matrix)[:3, :3] - R_BODY_OPTICAL) > 1.0
    with pytest.warns(KinechainWarning, match='camera sensor "m" on "camera_link" is taken as'):
        s = robot.attach_sensor("m", "camera_link", T, intrinsics=cam)
    assert s.convention is None and s.T_parent_sensor == T
    turned = Transform.from_xyz_rpy(
        [0, 0, 0], [-math.pi / 2, 0, -math.pi / 2], to_frame="camera_link", from_frame="n"
    )
    with warnings.catch_warnings():
        warnings.simplefilter("error", KinechainWarning)
        assert robot.attach_sensor("n", "camera_link", turned, intrinsics=cam).convention == (
            "optical"
        )
