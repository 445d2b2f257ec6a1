"""The Brown-Conrady lens: ROS's ``plumb_bob`` (k1, k2, p1, p2, k3) and
``rational_polynomial`` (k1, k2, p1, p2, k3, k4, k5, k6), OpenCV's ``projectPoints`` model,
coefficients in OpenCV/ROS order."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.polynomial import polynomial as npoly

from kinechain.camera.lens import LensModel, smallest_positive_root

__all__ = ["BrownConrady", "brown_conrady_map"]

# The formula is written once, with arithmetic and ufuncs only, so that the same function
# runs on numpy arrays (projection, Jacobians) and, compiled by numba, on scalars (the
# undistortion kernel). It returns (xd, yd, dxd/dx, dxd/dy, dyd/dx, dyd/dy).


def brown_conrady_map(x: Any, y: Any, c: Any) -> tuple[Any, ...]:
    """OpenCV's rational model (plumb_bob: k4 = k5 = k6 = 0): ``c`` = k1, k2, p1, p2, k3,
    k4, k5, k6."""
    k1, k2, p1, p2, k3, k4, k5, k6 = c[0], c[1], c[2], c[3], c[4], c[5], c[6], c[7]
    r2 = x * x + y * y
    num = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3))
    den = 1.0 + r2 * (k4 + r2 * (k5 + r2 * k6))
    rad = num / den
    xy = x * y
    xd = x * rad + 2.0 * p1 * xy + p2 * (r2 + 2.0 * x * x)
    yd = y * rad + p1 * (r2 + 2.0 * y * y) + 2.0 * p2 * xy
    drad = (
        k1 + r2 * (2.0 * k2 + 3.0 * k3 * r2) - rad * (k4 + r2 * (2.0 * k5 + 3.0 * k6 * r2))
    ) / den
    j01 = 2.0 * drad * xy + 2.0 * (p1 * x + p2 * y)
    j00 = rad + 2.0 * drad * x * x + 2.0 * p1 * y + 6.0 * p2 * x
    j11 = rad + 2.0 * drad * y * y + 6.0 * p1 * y + 2.0 * p2 * x
    return xd, yd, j00, j01, j01, j11


class BrownConrady(LensModel):
    """``plumb_bob`` and ``rational_polynomial`` (OpenCV's ``projectPoints`` model).

    ``xd = x R + 2 p1 x y + p2 (r^2 + 2 x^2)``, ``yd = y R + p1 (r^2 + 2 y^2) + 2 p2 x y``
    with ``R = (1 + k1 r^2 + k2 r^4 + k3 r^6) / (1 + k4 r^2 + k5 r^4 + k6 r^6)``.
    """

    formula = staticmethod(brown_conrady_map)
    kernel_id = 0
    n_coefficients = 8
    sizes = (0, 4, 5, 8)

    def _fold_radius(self) -> float:
        # r_d(r) = r a(s) / b(s), s = r^2, folds where d r_d / dr = 0, i.e. where
        # a b + 2 s (a' b - a b') = 0; the radial factor dies where a = 0 or b = 0.
        k1, k2, _, _, k3, k4, k5, k6 = self.c
        a, b = np.array([1.0, k1, k2, k3]), np.array([1.0, k4, k5, k6])
        cross = npoly.polysub(
            npoly.polymul(npoly.polyder(a), b), npoly.polymul(a, npoly.polyder(b))
        )
        slope = npoly.polyadd(npoly.polymul(a, b), npoly.polymul([0.0, 2.0], cross))
        return math.sqrt(smallest_positive_root(slope, a, b))
