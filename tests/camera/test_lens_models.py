"""A camera model is one module plus its row in ``LENSES``: a lens defined here (the
one-parameter division model) and registered by its row alone projects, undistorts and
back-projects to the values computed by hand; the built-in rows are what ROS names."""

from __future__ import annotations

import math
from types import MappingProxyType

import numpy as np
import pytest

import kinechain.camera.lens_models as lens_models
from kinechain.camera.cameras import CameraIntrinsics
from kinechain.camera.lens import LensModel
from kinechain.camera.lens_brown_conrady import BrownConrady
from kinechain.camera.lens_equidistant import Equidistant
from kinechain.camera.undistort import UNDISTORT_TOLERANCE_PX
from kinechain.errors import SensorError


def division_map(x, y, c):
    """Fitzgibbon's division model, ``(xd, yd) = (x, y) / (1 + k r^2)``, with its Jacobian."""
    k = c[0]
    r2 = x * x + y * y
    s = 1.0 / (1.0 + k * r2)
    ds = -2.0 * k * s * s  # d s / d (r^2) * 2: ds/dx = ds * x
    j01 = ds * x * y
    return s * x, s * y, s + ds * x * x, j01, j01, s + ds * y * y


class Division(LensModel):
    """The division model: one coefficient ``k`` [dimensionless]."""

    formula = staticmethod(division_map)
    n_coefficients = 1
    sizes = (0, 1)

    def _fold_radius(self) -> float:
        # r_d = r / (1 + k r^2) folds where d r_d / dr = (1 - k r^2) / (1 + k r^2)^2 = 0
        (k,) = self.c
        return 1.0 / math.sqrt(k) if k > 0 else math.inf


@pytest.fixture
def with_division(monkeypatch):
    rows = dict(lens_models.LENSES)
    rows["division"] = lens_models.LensRow(Division, ("k",))
    monkeypatch.setattr(lens_models, "LENSES", MappingProxyType(rows))


K = 0.2
FX, FY, CX, CY, SKEW = 600.0, 580.0, 320.0, 240.0, 1.5


def test_the_built_in_rows_are_ros_names_in_opencv_order():
    assert dict(lens_models.DISTORTION_MODELS) == {
        "plumb_bob": ("k1", "k2", "p1", "p2", "k3"),
        "rational_polynomial": ("k1", "k2", "p1", "p2", "k3", "k4", "k5", "k6"),
        "equidistant": ("k1", "k2", "k3", "k4"),
    }
    assert dict(lens_models.LENS_MODELS) == {
        "plumb_bob": BrownConrady,
        "rational_polynomial": BrownConrady,
        "equidistant": Equidistant,
    }


def test_an_unregistered_model_is_refused_by_name():
    with pytest.raises(SensorError, match="division"):
        CameraIntrinsics(FX, FY, CX, CY, 640, 480, "division", (K,), SKEW)


def test_a_registered_model_projects_and_back_projects_as_by_hand(with_division):
    cam = CameraIntrinsics(FX, FY, CX, CY, 640, 480, "division", (K,), SKEW)
    assert "division" in lens_models.DISTORTION_MODELS
    P = np.array([[0.3, -0.2, 1.5], [-0.4, 0.25, 2.0], [0.0, 0.0, 1.0], [0.5, 0.4, 1.2]])
    x, y = P[:, 0] / P[:, 2], P[:, 1] / P[:, 2]
    s = 1.0 / (1.0 + K * (x * x + y * y))  # by hand
    want = np.stack([FX * s * x + SKEW * s * y + CX, FY * s * y + CY], axis=1)
    np.testing.assert_allclose(cam.project(P), want, rtol=0, atol=1e-9)
    und = cam.undistort(want)
    assert und.converged.all() and (und.residual_px <= UNDISTORT_TOLERANCE_PX).all()
    np.testing.assert_allclose(und.xy, np.stack([x, y], axis=1), rtol=0, atol=1e-10)
    back = cam.back_project(want, P[:, 2])
    np.testing.assert_allclose(back, P, rtol=0, atol=1e-9)
    # the field: beyond r = 1/sqrt(k) the map folds, and the camera says so
    assert cam.field_radius == pytest.approx(1.0 / math.sqrt(K), rel=1e-15)
