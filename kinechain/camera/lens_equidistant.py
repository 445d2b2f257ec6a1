"""The equidistant (fisheye) lens: ROS's ``equidistant`` (k1, k2, k3, k4), as
``cv2.fisheye``."""

from __future__ import annotations

import math
from functools import cached_property
from typing import Any

import numpy as np

from kinechain.camera.lens import LensModel, smallest_positive_root

__all__ = ["Equidistant", "equidistant_map"]

# The formula is written once, with arithmetic and ufuncs only, so that the same function
# runs on numpy arrays (projection, Jacobians) and, compiled by numba, on scalars (the
# undistortion kernel). It returns (xd, yd, dxd/dx, dxd/dy, dyd/dx, dyd/dy).


def equidistant_map(x: Any, y: Any, c: Any) -> tuple[Any, ...]:
    """cv2.fisheye: ``c`` = k1, k2, k3, k4."""
    k1, k2, k3, k4 = c[0], c[1], c[2], c[3]
    r2 = x * x + y * y
    r = np.sqrt(r2)
    th = np.arctan(r)
    t = th * th
    thd = th * (1.0 + t * (k1 + t * (k2 + t * (k3 + t * k4))))
    axis = r == 0.0  # theta_d / r -> 1 on the optical axis
    s = (thd + axis) / (r + axis)
    dthd = 1.0 + t * (3.0 * k1 + t * (5.0 * k2 + t * (7.0 * k3 + t * 9.0 * k4)))
    small = r2 < 1e-14  # (ds/dr) / r -> 2 (k1 - 1/3) near the axis
    q = (dthd / (1.0 + r2) - s) / (r2 + small) * (1 - small) + small * (2.0 * (k1 - 1.0 / 3.0))
    j01 = q * x * y
    return s * x, s * y, s + q * x * x, j01, j01, s + q * y * y


class Equidistant(LensModel):
    """``equidistant`` (``cv2.fisheye``): ``theta = atan(r)``,
    ``theta_d = theta (1 + k1 theta^2 + k2 theta^4 + k3 theta^6 + k4 theta^8)``,
    ``(xd, yd) = (theta_d / r) (x, y)``. Folds where ``d theta_d / d theta = 0``."""

    formula = staticmethod(equidistant_map)
    kernel_id = 1
    angle_solver = True
    n_coefficients = 4
    sizes = (0, 4)

    @cached_property
    def theta_max(self) -> float:
        """Largest angle off the optical axis [rad] of the field: the fold or pi/2."""
        k1, k2, k3, k4 = self.c
        t = smallest_positive_root(np.array([1.0, 3 * k1, 5 * k2, 7 * k3, 9 * k4]))
        return min(math.sqrt(t), math.pi / 2)

    def _fold_radius(self) -> float:
        return math.tan(self.theta_max) if self.theta_max < math.pi / 2 else math.inf
