"""Sensing inputs no other test used: a skewed pinhole (no lens) and a camera on a ROS body
frame rotated by something other than R_BODY_OPTICAL (unequal binning: test_cameras.py).

Each expected value is computed independently: the pinhole's ray is ``K^-1 (u, v, 1)`` by
numpy's solver.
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
