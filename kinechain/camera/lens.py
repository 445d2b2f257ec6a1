"""Lens models: the distortion maps of ROS ``CameraInfo`` and OpenCV, and their fields.

A lens maps normalised image coordinates ``(x, y) = (X/Z, Y/Z)`` (optical frame: z forward,
x right, y down) to distorted ones ``(xd, yd)`` [dimensionless]. Coefficient order as OpenCV
and ROS: ``plumb_bob`` (k1, k2, p1, p2, k3), ``rational_polynomial`` (k1, k2, p1, p2, k3,
k4, k5, k6), ``equidistant`` (k1, k2, k3, k4, as ``cv2.fisheye``). All-zero coefficients
are the ideal pinhole.

The *field* of a lens is the disc of normalised radii ``r < field_radius`` on which its
distortion map is one-to-one (before the first fold of the radial profile, a zero of its
radial factor, or a pole of ``rational_polynomial``).

Adding a model: a formula (arithmetic and ufuncs only, so numba compiles it), a
:class:`LensModel` subclass, a branch in :mod:`kinechain.camera.undistort`'s dispatch,
a :data:`DISTORTION_MODELS` row and a :data:`LENS_MODELS` entry.
"""

from __future__ import annotations

import abc
import math
from functools import cached_property
from types import MappingProxyType
from typing import Any

import numpy as np
from numpy.polynomial import polynomial as npoly

from kinechain.camera.pixels import real_list
from kinechain.constants import MAX_MAGNITUDE
from kinechain.errors import SensorError

__all__ = [
    "DISTORTION_MODELS",
    "LENS_MODELS",
    "LensModel",
    "BrownConrady",
    "Equidistant",
    "brown_conrady_map",
    "equidistant_map",
]

#: Distortion models and their coefficient names, in ROS/OpenCV order.
DISTORTION_MODELS: MappingProxyType[str, tuple[str, ...]] = MappingProxyType(
    {
        "plumb_bob": ("k1", "k2", "p1", "p2", "k3"),
        "rational_polynomial": ("k1", "k2", "p1", "p2", "k3", "k4", "k5", "k6"),
        "equidistant": ("k1", "k2", "k3", "k4"),
    }
)

#: A root of the fold polynomials counts as real when its imaginary part is within this
#: of its magnitude [dimensionless, relative].
REAL_ROOT_TOLERANCE = 1e-9

# The formulas are written once, with arithmetic and ufuncs only, so that the same
# function runs on numpy arrays (projection, Jacobians) and, compiled by numba, on
# scalars (the undistortion kernel). Each returns (xd, yd, dxd/dx, dxd/dy, dyd/dx, dyd/dy).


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


class LensModel(abc.ABC):
    """A distortion map of normalised image coordinates, ``(x, y) -> (xd, yd)``.

    A subclass names its formula (a function as :func:`brown_conrady_map`, written with
    arithmetic and ufuncs only, so numba can compile it), the kernel id the undistortion
    kernel dispatches on, and :meth:`_fold_radius`; everything else (projection,
    undistortion, Jacobians) is built on :meth:`distort` once, by
    :class:`~kinechain.camera.cameras.CameraIntrinsics`. Adding a model: see the module
    docstring.
    """

    formula: staticmethod
    kernel_id: int
    n_coefficients: int
    #: How many coefficients the model takes (0: the pinhole).
    sizes: tuple[int, ...]

    def __init__(self, coefficients: Any) -> None:
        """``coefficients`` in ROS/OpenCV order, real and finite, of magnitude at most
        ``MAX_MAGNITUDE``, as many as :attr:`sizes` allows; else a :class:`SensorError`."""
        name = type(self).__name__
        c = real_list(coefficients, f"{name} coefficients")
        if c.size not in self.sizes:
            *most, last = self.sizes[1:]
            counts = f"{', '.join(map(str, most))} or {last}" if most else str(last)
            raise SensorError(
                f"{name} takes {counts} coefficients, got {c.size} (none: the ideal pinhole)"
            )
        if not np.isfinite(c).all() or (c.size and np.abs(c).max() > MAX_MAGNITUDE):
            raise SensorError(
                f"{name} coefficients must be finite and at most MAX_MAGNITUDE = "
                f"{MAX_MAGNITUDE:g} in magnitude, got {c.tolist()}"
            )
        self.coefficients = tuple(c.tolist())
        self.is_identity = not any(self.coefficients)
        c = self.coefficients + (0.0,) * (self.n_coefficients - len(self.coefficients))
        self.c = np.array(c)
        self.c.flags.writeable = False

    def distort(self, x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, ...]:
        """``(xd, yd, dxd/dx, dxd/dy, dyd/dx, dyd/dy)`` at normalised ``(x, y)``, arrays (N,)
        [dimensionless]."""
        return type(self).formula(x, y, self.c)

    @abc.abstractmethod
    def _fold_radius(self) -> float:
        """Smallest normalised radius > 0 where the map stops being one-to-one (inf: never)."""

    @cached_property
    def field_radius(self) -> float:
        """Normalised radius ``r = tan(angle off axis)`` bounding the valid field (inf: none)."""
        return math.inf if self.is_identity else self._fold_radius()


def _smallest_positive_root(*polys: np.ndarray) -> float:
    """Smallest real root > 0 of any of the polynomials (ascending coefficients), or inf."""
    best = math.inf
    for c in polys:
        c = npoly.polytrim(np.asarray(c, float), tol=0.0)
        if len(c) < 2:
            continue
        for z in npoly.polyroots(c):
            if abs(z.imag) <= REAL_ROOT_TOLERANCE * max(1.0, abs(z)) and z.real > 0.0:
                best = min(best, float(z.real))
    return best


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
        return math.sqrt(_smallest_positive_root(slope, a, b))


class Equidistant(LensModel):
    """``equidistant`` (``cv2.fisheye``): ``theta = atan(r)``,
    ``theta_d = theta (1 + k1 theta^2 + k2 theta^4 + k3 theta^6 + k4 theta^8)``,
    ``(xd, yd) = (theta_d / r) (x, y)``. Folds where ``d theta_d / d theta = 0``."""

    formula = staticmethod(equidistant_map)
    kernel_id = 1
    n_coefficients = 4
    sizes = (0, 4)

    @cached_property
    def theta_max(self) -> float:
        """Largest angle off the optical axis [rad] of the field: the fold or pi/2."""
        k1, k2, k3, k4 = self.c
        t = _smallest_positive_root(np.array([1.0, 3 * k1, 5 * k2, 7 * k3, 9 * k4]))
        return min(math.sqrt(t), math.pi / 2)

    def _fold_radius(self) -> float:
        return math.tan(self.theta_max) if self.theta_max < math.pi / 2 else math.inf


#: The lens class of each distortion model.
LENS_MODELS: MappingProxyType[str, type[LensModel]] = MappingProxyType(
    {
        "plumb_bob": BrownConrady,
        "rational_polynomial": BrownConrady,
        "equidistant": Equidistant,
    }
)
