"""Camera models: lens distortion, projection both ways, and ROS ``CameraInfo``.

One interface, :class:`CameraIntrinsics`, carries a camera's intrinsics (focal lengths,
principal point, skew, image size) and its lens (:class:`LensModel`). Everything
built on the lens is written once, here, in terms of a lens model's two operations
(``distort`` with its Jacobian, and the radius of its valid field), in the manner of
jaxlie's ``_base.py``: projection, its Jacobian, undistortion (damped Newton to
convergence), back-projection with ``z`` or ``range`` depth, the undistortion and
back-projection Jacobians, and the image border back-projected (frustums).

Conventions (OpenCV, ROS REP-103/104/118):

- Optical frame: z forward, x right, y down. A point ``(X, Y, Z)`` has normalised
  coordinates ``x = X / Z``, ``y = Y / Z`` (dimensionless); only ``Z > 0`` is seen.
- Pixels ``(u, v)`` [px]: u to the right, v down, pixel centres at integers, so the
  image covers ``[-0.5, width - 0.5] x [-0.5, height - 0.5]``.
- ``u = fx xd + skew yd + cx``, ``v = fy yd + cy`` with ``(xd, yd)`` the distorted
  normalised coordinates, i.e. ``K = [[fx, skew, cx], [0, fy, cy], [0, 0, 1]]``.
- Coefficient order as OpenCV and ROS: ``plumb_bob`` (k1, k2, p1, p2, k3),
  ``rational_polynomial`` (k1, k2, p1, p2, k3, k4, k5, k6), ``equidistant``
  (k1, k2, k3, k4, as ``cv2.fisheye``). All-zero coefficients are the ideal pinhole.
- The *field* of a lens is the disc of normalised radii ``r < field_radius`` on which
  its distortion map is one-to-one (before the first fold of the radial profile, a
  zero of its radial factor, or a pole of ``rational_polynomial``). Points beyond it
  project to NaN, pixels whose ray would lie beyond it do not converge (flagged).
"""

from __future__ import annotations

import abc
import math
import os
import threading
from collections.abc import Mapping
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path
from types import MappingProxyType
from typing import Any

import numpy as np
from numpy.polynomial import polynomial as npoly

from kinechain.constants import ORTHOGONALITY_TOLERANCE
from kinechain.errors import MissingDependencyError, SensorError, ShapeError, suggest

__all__ = [
    "CameraIntrinsics",
    "LensModel",
    "BrownConrady",
    "Equidistant",
    "Undistortion",
    "BackProjection",
    "DISTORTION_MODELS",
    "UNDISTORT_TOLERANCE_PX",
    "UNDISTORT_MAX_ITERATIONS",
    "UNDISTORT_MAX_HALVINGS",
    "CALIBRATION_MATRIX_TOLERANCE",
    "PIXEL_MARGIN_PX",
]

#: A pixel's undistortion has converged when its round trip (undistort, distort,
#: back to pixels) is within this of the input [px].
UNDISTORT_TOLERANCE_PX = 1e-9

#: Newton steps after which a pixel that has not converged is flagged [count].
UNDISTORT_MAX_ITERATIONS = 50

#: Step halvings of the line search in one Newton step before a pixel is flagged [count].
UNDISTORT_MAX_HALVINGS = 40

#: Structural zeros of K and P, ``K[2, 2] = 1``, and ``P[:3, :3] = K`` are checked to
#: this relative tolerance [dimensionless, relative to max(fx, fy) for pixel entries].
CALIBRATION_MATRIX_TOLERANCE = 1e-9

#: A pixel may lie this far outside the image's pixel centres [px].
PIXEL_MARGIN_PX = 0.5

#: Distortion models and their coefficient names, in ROS/OpenCV order.
DISTORTION_MODELS: MappingProxyType[str, tuple[str, ...]] = MappingProxyType(
    {
        "plumb_bob": ("k1", "k2", "p1", "p2", "k3"),
        "rational_polynomial": ("k1", "k2", "p1", "p2", "k3", "k4", "k5", "k6"),
        "equidistant": ("k1", "k2", "k3", "k4"),
    }
)

_IDENTITY9 = (1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0)


# ------------------------------------------------------------------ lens models
# The formulas are written once, with arithmetic and ufuncs only, so that the same
# function runs on numpy arrays (projection, Jacobians) and, compiled by numba, on
# scalars (the undistortion kernel). Each returns (xd, yd, dxd/dx, dxd/dy, dyd/dx, dyd/dy).


def _brown(x: Any, y: Any, c: Any) -> tuple[Any, ...]:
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


def _equidistant(x: Any, y: Any, c: Any) -> tuple[Any, ...]:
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

    A subclass names its formula (a function as :func:`_brown`, written with arithmetic
    and ufuncs only, so numba can compile it), the kernel id the undistortion kernel
    dispatches on, and :meth:`_fold_radius`; everything else (projection, undistortion,
    Jacobians) is built on :meth:`distort` once, by :class:`CameraIntrinsics`. Adding a
    model: a formula, a subclass, a branch in ``_distort_nb``, a ``DISTORTION_MODELS`` row.
    """

    formula: staticmethod
    kernel_id: int
    n_coefficients: int

    def __init__(self, coefficients: tuple[float, ...]) -> None:
        self.coefficients = tuple(float(c) for c in coefficients)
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
            if abs(z.imag) <= 1e-9 * max(1.0, abs(z)) and z.real > 0.0:
                best = min(best, float(z.real))
    return best


class BrownConrady(LensModel):
    """``plumb_bob`` and ``rational_polynomial`` (OpenCV's ``projectPoints`` model).

    ``xd = x R + 2 p1 x y + p2 (r^2 + 2 x^2)``, ``yd = y R + p1 (r^2 + 2 y^2) + 2 p2 x y``
    with ``R = (1 + k1 r^2 + k2 r^4 + k3 r^6) / (1 + k4 r^2 + k5 r^4 + k6 r^6)``.
    """

    formula = staticmethod(_brown)
    kernel_id = 0
    n_coefficients = 8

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

    formula = staticmethod(_equidistant)
    kernel_id = 1
    n_coefficients = 4

    @cached_property
    def theta_max(self) -> float:
        """Largest angle off the optical axis [rad] of the field: the fold or pi/2."""
        k1, k2, k3, k4 = self.c
        t = _smallest_positive_root(np.array([1.0, 3 * k1, 5 * k2, 7 * k3, 9 * k4]))
        return min(math.sqrt(t), math.pi / 2)

    def _fold_radius(self) -> float:
        return math.tan(self.theta_max) if self.theta_max < math.pi / 2 else math.inf


_LENS_CLASSES: dict[str, type[LensModel]] = {
    "plumb_bob": BrownConrady,
    "rational_polynomial": BrownConrady,
    "equidistant": Equidistant,
}


# ------------------------------------------------------------------ results
@dataclass(frozen=True, eq=False)
class Undistortion:
    """Pixels undistorted to normalised coordinates.

    Attributes:
        xy: normalised ``(x, y) = (X/Z, Y/Z)``, shape (N, 2) [dimensionless]; rows that
            did not converge hold the last iterate.
        converged: shape (N,) bool; False beyond the lens's field (the fold).
        residual_px: ``|project(ray) - uv|`` per pixel, shape (N,) [px].
        iterations: Newton steps taken per pixel, shape (N,) (0 for the pinhole).
    """

    xy: np.ndarray
    converged: np.ndarray
    residual_px: np.ndarray
    iterations: np.ndarray


@dataclass(frozen=True, eq=False)
class BackProjection:
    """Pixels back-projected: ``points`` (N, 3) or (3,) in the unit of the depth, and
    ``converged``, ``residual_px`` [px], ``iterations`` as :class:`Undistortion`."""

    points: np.ndarray
    converged: np.ndarray
    residual_px: np.ndarray
    iterations: np.ndarray


def _frozen(a: np.ndarray) -> np.ndarray:
    a = np.ascontiguousarray(a)
    a.flags.writeable = False
    return a


# ------------------------------------------------------------------ the interface
@dataclass(frozen=True)
class CameraIntrinsics:
    """A camera: pinhole intrinsics [px], image size [px] and lens distortion.

    Args:
        fx, fy: focal lengths [px], finite and > 0.
        cx, cy: principal point [px].
        width, height: image size [px], positive integers.
        distortion_model: ``"plumb_bob"`` (default), ``"rational_polynomial"`` or
            ``"equidistant"``.
        distortion: the model's coefficients in ROS/OpenCV order (5, 8 or 4 of them;
            ``()``, the default, is all zeros: the ideal pinhole).
        skew: ``K[0, 1]`` [px] (``cv2.fisheye``'s ``alpha * fx``).
        rectification: ROS ``R``, 9 numbers row-major, carried for
            :meth:`to_camera_info` (None: identity). It does not affect raw pixels.
        projection: ROS ``P``, 12 numbers row-major, likewise (None: ``[K | 0]``).

    Raises:
        SensorError: a non-finite or non-positive focal length, a non-finite principal
        point or skew, a non-positive or non-integer image size, an unknown model, a
        wrong number of coefficients, or a malformed ``rectification``/``projection``.
    """

    fx: float
    fy: float
    cx: float
    cy: float
    width: int
    height: int
    distortion_model: str = "plumb_bob"
    distortion: tuple[float, ...] = ()
    skew: float = 0.0
    rectification: tuple[float, ...] | None = None
    projection: tuple[float, ...] | None = None

    def __post_init__(self) -> None:
        for k in ("fx", "fy", "cx", "cy", "skew"):
            v = getattr(self, k)
            if not isinstance(v, (int, float, np.number)) or isinstance(v, bool):
                raise SensorError(f"camera intrinsics: {k} = {v!r} must be a number")
            if not math.isfinite(v) or (k in ("fx", "fy") and v <= 0):
                raise SensorError(
                    f"camera intrinsics: {k} = {v} must be finite (and > 0 for focal lengths)"
                )
            object.__setattr__(self, k, float(v))
        for k in ("width", "height"):
            object.__setattr__(self, k, _image_size(getattr(self, k), self))
        coeffs = _coefficients(self.distortion_model, self.distortion, "distortion")
        object.__setattr__(self, "distortion", coeffs)
        for k, n in (("rectification", 9), ("projection", 12)):
            m = getattr(self, k)
            if m is not None:
                object.__setattr__(self, k, _calibration_matrix(self, k, m, n))
        # the defaults given explicitly are the defaults: equal objects compare equal
        if self.rectification == _IDENTITY9:
            object.__setattr__(self, "rectification", None)
        default_p = (self.fx, self.skew, self.cx, 0.0, 0.0, self.fy, self.cy, 0.0, 0, 0, 1, 0)
        if self.projection == default_p:
            object.__setattr__(self, "projection", None)

    def __getstate__(self) -> dict[str, Any]:
        state = dict(self.__dict__)
        state.pop("lens", None)  # a cache, rebuilt on use
        return state

    # ------------------------------------------------------------ matrices
    @cached_property
    def lens(self) -> LensModel:
        """The lens model of ``distortion_model`` with ``distortion``."""
        return _LENS_CLASSES[self.distortion_model](self.distortion)

    @property
    def K(self) -> np.ndarray:
        """Camera matrix ``[[fx, skew, cx], [0, fy, cy], [0, 0, 1]]`` (3, 3), read-only."""
        return _frozen(
            np.array([[self.fx, self.skew, self.cx], [0, self.fy, self.cy], [0, 0, 1.0]])
        )

    @property
    def D(self) -> np.ndarray:
        """Distortion coefficients (5,), (8,) or (4,), read-only."""
        return _frozen(np.array(self.distortion))

    @property
    def R(self) -> np.ndarray:
        """Rectification matrix (3, 3), read-only (identity unless given)."""
        return _frozen(np.reshape(self.rectification or _IDENTITY9, (3, 3)))

    @property
    def P(self) -> np.ndarray:
        """Projection matrix (3, 4), read-only (``[K | 0]`` unless given)."""
        if self.projection is not None:
            return _frozen(np.reshape(self.projection, (3, 4)))
        return _frozen(np.hstack([self.K, np.zeros((3, 1))]))

    @property
    def field_radius(self) -> float:
        """Normalised radius ``tan(angle off axis)`` of the lens's valid field (inf: all)."""
        return self.lens.field_radius

    # ------------------------------------------------------------ projection
    def project(self, points: Any) -> np.ndarray:
        """Optical-frame points to distorted pixels.

        Args:
            points: shape (3,) or (N, 3), any length unit, in the optical frame.

        Returns:
            Pixels ``(u, v)`` [px], shape (2,) or (N, 2). Rows of points that are not
            :meth:`projectable` (``Z <= 0``: behind the camera or in its plane, or
            beyond the lens's field) are NaN. Pixels may lie outside the image.

        Raises:
            ShapeError: wrong shape, non-real or non-finite points (rows named).
        """
        P, single = _points(points)
        x, y, ok = self._normalise(P)
        xd, yd = self.lens.distort(x, y)[:2]
        uv = np.stack([self.fx * xd + self.skew * yd + self.cx, self.fy * yd + self.cy], axis=1)
        uv[~ok] = np.nan
        return uv[0] if single else uv

    def projectable(self, points: Any) -> np.ndarray:
        """Mask (N,) (or a bool for one point): ``Z > 0`` and within the lens's field."""
        P, single = _points(points)
        ok = self._normalise(P)[2]
        return bool(ok[0]) if single else ok

    def visible(self, points: Any) -> np.ndarray:
        """Mask (N,) (or a bool): :meth:`projectable` and projecting into the image."""
        uv = np.atleast_2d(self.project(points))
        with np.errstate(invalid="ignore"):
            ok = self._in_image(uv[:, 0], uv[:, 1])
        return bool(ok[0]) if np.ndim(points) == 1 else ok

    def project_jacobian(self, points: Any) -> np.ndarray:
        """``d(u, v) / d(X, Y, Z)`` [px per length unit], shape (N, 2, 3) or (2, 3); NaN
        rows where :meth:`project` is NaN."""
        P, single = _points(points)
        x, y, ok = self._normalise(P)
        M = self._pixel_jacobian(x, y)  # d(uv)/d(xy), (N, 2, 2)
        iz = 1.0 / np.where(ok, P[:, 2], np.nan)
        dn = np.zeros((len(P), 2, 3))
        dn[:, 0, 0] = dn[:, 1, 1] = iz
        dn[:, 0, 2] = -x * iz
        dn[:, 1, 2] = -y * iz
        J = M @ dn
        return J[0] if single else J

    # ------------------------------------------------------------ undistortion
    def undistort(self, uv: Any) -> Undistortion:
        """Distorted pixels [px] (2,) or (N, 2) to normalised coordinates ``(X/Z, Y/Z)``.

        Newton's method, iterated per pixel until the pixel round trip (distort, back to
        pixels, compare) is within ``UNDISTORT_TOLERANCE_PX``, at most
        ``UNDISTORT_MAX_ITERATIONS`` steps: damped Newton in ``(x, y)`` for plumb_bob and
        rational_polynomial, bracketed Newton in the angle off axis for equidistant (as
        ``cv2.fisheye``). Pixels beyond the lens's field (past the fold of a strong
        distortion) do not converge and are flagged ``converged = False``; the pinhole
        takes no step. Arrays are (N, ...) even for one pixel, read-only.

        Raises:
            ShapeError: as :meth:`back_project` (shape, NaN, a pixel outside the image).
        """
        a2, _ = self._pixels(uv)
        return self._undistort_rows(a2)

    def undistort_jacobian(self, uv: Any) -> np.ndarray:
        """``d(x, y) / d(u, v)`` [1/px] at the undistorted pixels, shape (N, 2, 2); NaN rows
        for pixels that did not converge. First order, for covariance."""
        und = self.undistort(uv)
        J = np.linalg.inv(self._pixel_jacobian(und.xy[:, 0], und.xy[:, 1]))
        J[~und.converged] = np.nan
        return J

    # ------------------------------------------------------------ back-projection
    def back_project(self, uv: Any, depth: Any, depth_kind: str = "z") -> np.ndarray:
        """Distorted pixels with depth to points in the optical frame, in the unit of depth.

        The pixels are undistorted (:meth:`undistort`) to the ray ``(x, y, 1)``; then
        ``depth_kind="z"`` (REP-118 depth images, the default) gives
        ``(x z, y z, z)`` with ``z = depth`` along the optical axis, and
        ``depth_kind="range"`` gives ``depth * (x, y, 1) / |(x, y, 1)|``, ``depth`` being
        the distance from the optical centre along the ray.

        Args:
            uv: pixels ``(u, v)`` [px], shape (2,) or (N, 2); u to the right, v down, pixel
                centres at integers (OpenCV).
            depth: scalar or shape (N,), > 0, in any length unit.
            depth_kind: ``"z"`` or ``"range"``.

        Returns:
            Points, shape (3,) for one pixel or (N, 3).

        Raises:
            ShapeError: wrong shapes, non-finite pixels, a pixel outside the image
                (``[-0.5, width - 0.5] x [-0.5, height - 0.5]``, which catches swapped
                ``(v, u)``), or a non-positive / NaN depth; the message names the rows.
            SensorError: a pixel beyond the lens's field (its undistortion does not
                converge); :meth:`back_project_report` returns the mask instead.
        """
        rep = self.back_project_report(uv, depth, depth_kind)
        bad = ~rep.converged
        if bad.any():
            a = np.atleast_2d(np.asarray(uv, float))
            k = int(np.flatnonzero(bad)[0])
            raise SensorError(
                f"pixel (u, v) = ({a[k, 0]:g}, {a[k, 1]:g}) lies beyond the field of the "
                f"{self.distortion_model} lens ({_rows(bad)}; round trip "
                f"{rep.residual_px[k]:.3g} px after {rep.iterations[k]} steps): no ray maps "
                "to it; use back_project_report(...) for a mask of the pixels that converge"
            )
        return np.array(rep.points)

    def back_project_report(self, uv: Any, depth: Any, depth_kind: str = "z") -> BackProjection:
        """As :meth:`back_project`, never raising for convergence: the points (rows that
        did not converge come from the last iterate) with ``converged``, ``residual_px``
        [px] and ``iterations``, all read-only."""
        a2, single, z = self._pixels_and_depth(uv, depth, depth_kind)
        und = self._undistort_rows(a2)
        pts = _rays_to_points(und.xy, z, depth_kind)
        return BackProjection(
            _frozen(pts[0] if single else pts), und.converged, und.residual_px, und.iterations
        )

    def back_project_jacobian(self, uv: Any, depth: Any, depth_kind: str = "z") -> np.ndarray:
        """``d(point) / d(u, v, depth)``, shape (N, 3, 3): columns per pixel u, v [length
        unit / px] and depth [dimensionless]; NaN rows for pixels that did not converge."""
        a2, _, z = self._pixels_and_depth(uv, depth, depth_kind)
        und = self._undistort_rows(a2)
        x, y = und.xy[:, 0], und.xy[:, 1]
        dxy = np.linalg.inv(self._pixel_jacobian(x, y))  # (N, 2, 2)
        J = np.zeros((len(a2), 3, 3))
        if depth_kind == "z":
            J[:, :2, :2] = z[:, None, None] * dxy
            J[:, 0, 2], J[:, 1, 2], J[:, 2, 2] = x, y, 1.0
        else:
            q = np.stack([x, y, np.ones_like(x)], axis=1)
            nq = np.linalg.norm(q, axis=1)
            n = q / nq[:, None]
            dp_dq = (np.eye(3) - n[:, :, None] * n[:, None, :]) * (z / nq)[:, None, None]
            J[:, :, :2] = dp_dq[:, :, :2] @ dxy
            J[:, :, 2] = n
        J[~und.converged] = np.nan
        return J

    def border(self, depth: float, n: int = 16, depth_kind: str = "z") -> np.ndarray:
        """The image border back-projected at ``depth``: shape (4 n, 3), ``n`` pixels per
        edge of ``[-0.5, width - 0.5] x [-0.5, height - 0.5]``, clockwise in the image from
        the top-left corner (top, right, bottom, left edge). Rows whose pixel lies beyond
        the lens's field are NaN."""
        if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 1:
            raise SensorError(f"border: n = {n!r} must be a positive integer (pixels per edge)")
        lo, w, h = -PIXEL_MARGIN_PX, self.width - PIXEL_MARGIN_PX, self.height - PIXEL_MARGIN_PX
        s = np.arange(n) / n
        uv = np.concatenate(
            [
                np.stack([lo + s * (w - lo), np.full(n, lo)], 1),
                np.stack([np.full(n, w), lo + s * (h - lo)], 1),
                np.stack([w - s * (w - lo), np.full(n, h)], 1),
                np.stack([np.full(n, lo), h - s * (h - lo)], 1),
            ]
        )
        rep = self.back_project_report(uv, depth, depth_kind)
        pts = np.array(rep.points)
        pts[~rep.converged] = np.nan
        return pts

    def frustum_corners(self, depth: float, depth_kind: str = "z") -> np.ndarray:
        """The four image corners back-projected at ``depth``, shape (4, 3): top-left,
        top-right, bottom-right, bottom-left (NaN rows beyond the lens's field)."""
        return self.border(depth, 1, depth_kind)

    # ------------------------------------------------------------ ROS / OpenCV
    @classmethod
    def from_camera_info(cls, info: Any) -> CameraIntrinsics:
        """Intrinsics of a ROS ``CameraInfo``, for the image it describes (binned, cropped).

        Args:
            info: a ``camera_info`` YAML file path (camera_calibration_parsers format);
                its parsed dict (``image_width``, ``image_height``, ``camera_matrix``,
                ``distortion_model``, ``distortion_coefficients``, ``rectification_matrix``,
                ``projection_matrix``, each matrix ``{rows, cols, data}``); or a
                ``sensor_msgs/CameraInfo`` as a dict or message object (``width``,
                ``height``, ``distortion_model``, ``d``, ``k``, ``r``, ``p``,
                ``binning_x``, ``binning_y``, ``roi``; ROS 1's ``D``/``K``/``R``/``P``
                too). Binning and ROI apply as REP-104 and image_geometry define them:
                ``cx -= roi.x_offset``, ``cy -= roi.y_offset``, then row 0 of K and P is
                divided by ``binning_x`` and row 1 by ``binning_y``; the image is
                ``roi.width // binning_x`` x ``roi.height // binning_y``. An empty ``D``
                is the pinhole; all-zero ``R`` or ``P`` are taken as not given.

        Raises:
            SensorError: naming the field: a missing field, a matrix of the wrong size, a
                ``D`` of the wrong length for its model, a non-upper-triangular K, an
                uncalibrated camera (``K[0] = 0``), a non-rotation R, a malformed P, a P
                that contradicts K (zero D and identity R: the raw image is the
                rectified one, so ``P[:3, :3]`` must equal K), binning or an ROI that does
                not fit the image; an unreadable file. MissingDependencyError: a path
                without PyYAML installed.
        """
        return cls(**_camera_info_fields(info))

    @classmethod
    def from_opencv(
        cls, K: Any, D: Any, width: int, height: int, model: str = "plumb_bob"
    ) -> CameraIntrinsics:
        """Intrinsics from OpenCV's camera matrix ``K`` (3, 3) and coefficients ``D``.

        ``model="plumb_bob"`` takes 4 (k1, k2, p1, p2; k3 = 0, OpenCV's shorter vector) or
        5 coefficients, ``"rational_polynomial"`` 8, ``"equidistant"`` (``cv2.fisheye``) 4;
        ``D`` of any shape holding them ((5,), (1, 5), (5, 1)) or empty for none.
        ``K[0, 1]`` is the skew. Raises :class:`SensorError` naming ``K`` or ``D``.
        """
        src = "from_opencv"
        _known_model(model, f"{src}: model")
        Km = _camera_matrix(_numbers(K, f"{src}: K"), f"{src}: K")
        d = _numbers(D, f"{src}: D")
        if model == "plumb_bob" and d.size == 4:
            d = np.append(d, 0.0)
        names = DISTORTION_MODELS[model]
        if d.size not in (0, len(names)):
            other = [m for m, c in DISTORTION_MODELS.items() if len(c) == d.size and m != model]
            hint = f" (for {d.size}, model={other[0]!r})" if other else ""
            raise SensorError(
                f"{src}: D has {d.size} coefficients; model {model!r} takes {len(names)} "
                f"({', '.join(names)}){hint}"
            )
        return cls(Km[0, 0], Km[1, 1], Km[0, 2], Km[1, 2], width, height, model, tuple(d), Km[0, 1])

    def to_opencv(self) -> tuple[np.ndarray, np.ndarray]:
        """``(K, D)`` as OpenCV takes them: (3, 3) and (n,) float arrays (new, writable)."""
        return np.array(self.K), np.array(self.D)

    def to_camera_info(self, camera_name: str = "camera") -> dict[str, Any]:
        """This camera as the dict of a ROS calibration YAML file (camera_calibration_parsers
        layout: ``image_width``, ``image_height``, ``camera_name``, ``camera_matrix``,
        ``distortion_model``, ``distortion_coefficients``, ``rectification_matrix``,
        ``projection_matrix``); ``yaml.safe_dump`` writes it. Plain ints and floats, so
        :meth:`from_camera_info` of it gives back an equal object."""

        def mat(a: np.ndarray) -> dict[str, Any]:
            a = np.atleast_2d(a)
            return {"rows": a.shape[0], "cols": a.shape[1], "data": [float(v) for v in a.flat]}

        return {
            "image_width": self.width,
            "image_height": self.height,
            "camera_name": str(camera_name),
            "camera_matrix": mat(self.K),
            "distortion_model": self.distortion_model,
            "distortion_coefficients": mat(self.D),
            "rectification_matrix": mat(self.R),
            "projection_matrix": mat(self.P),
        }

    # ------------------------------------------------------------ internals
    def _normalise(self, P: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        Z = P[:, 2]
        front = Z > 0.0
        Zs = np.where(front, Z, 1.0)
        x, y = P[:, 0] / Zs, P[:, 1] / Zs
        return x, y, front & (x * x + y * y < self.field_radius**2)

    def _pixel_jacobian(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """``d(u, v) / d(x, y)`` (N, 2, 2) = ``[[fx, skew], [0, fy]] @ d(xd, yd)/d(x, y)``."""
        j00, j01, j10, j11 = self.lens.distort(x, y)[2:]
        M = np.empty((len(x), 2, 2))
        M[:, 0, 0] = self.fx * j00 + self.skew * j10
        M[:, 0, 1] = self.fx * j01 + self.skew * j11
        M[:, 1, 0] = self.fy * j10
        M[:, 1, 1] = self.fy * j11
        return M

    def _in_image(self, u: np.ndarray, v: np.ndarray) -> np.ndarray:
        m = PIXEL_MARGIN_PX
        return (u >= -m) & (u <= self.width - m) & (v >= -m) & (v <= self.height - m)

    def _pixels(self, uv: Any) -> tuple[np.ndarray, bool]:
        a = np.asarray(uv)
        _check_real(a, "pixel coordinates uv")
        if a.shape[-1:] != (2,) or a.ndim not in (1, 2):
            raise ShapeError(f"pixel coordinates uv must have shape (2,) or (N, 2), got {a.shape}")
        a2 = np.atleast_2d(a).astype(np.float64, copy=False)
        bad = ~np.isfinite(a2).all(axis=1)
        if bad.any():
            raise ShapeError(f"pixel coordinates uv contain NaN or inf ({_rows(bad)})")
        self._check_in_image(a2)
        return a2, a.ndim == 1

    def _check_in_image(self, a2: np.ndarray) -> None:
        bad = ~self._in_image(a2[:, 0], a2[:, 1])
        if bad.any():
            k = int(np.flatnonzero(bad)[0])
            raise ShapeError(
                f"pixel (u, v) = ({a2[k, 0]:g}, {a2[k, 1]:g}) lies outside the "
                f"{self.width}x{self.height} image ({_rows(bad)}); u runs along the width, "
                "v along the height"
            )

    def _pixels_and_depth(
        self, uv: Any, depth: Any, depth_kind: str
    ) -> tuple[np.ndarray, bool, np.ndarray]:
        """Validated pixels (N, 2), whether one pixel was given, and depths (N,); the
        checks run in the order of the pinhole ``back_project`` they replace."""
        if depth_kind not in ("z", "range"):
            raise SensorError(f'depth_kind must be "z" or "range", got {depth_kind!r}')
        a = np.asarray(uv)
        _check_real(a, "pixel coordinates uv")
        if a.shape[-1:] != (2,) or a.ndim not in (1, 2):
            raise ShapeError(f"pixel coordinates uv must have shape (2,) or (N, 2), got {a.shape}")
        single, n = a.ndim == 1, len(np.atleast_2d(a))
        d = np.asarray(depth)
        _check_real(d, "depth")
        if d.ndim == 0:
            z = np.full(n, float(d))
        elif d.shape == (n,) and not single:
            z = d.astype(np.float64, copy=False)
        else:
            want = "a scalar" if single else f"a scalar or shape ({n},)"
            raise ShapeError(f"depth must be {want} for uv of shape {a.shape}, got {d.shape}")
        a2 = np.atleast_2d(a).astype(np.float64, copy=False)
        bad = ~np.isfinite(a2).all(axis=1)
        if bad.any():
            raise ShapeError(f"pixel coordinates uv contain NaN or inf ({_rows(bad)})")
        bad = ~(z > 0.0) | ~np.isfinite(z)
        if bad.any():
            k = int(np.flatnonzero(bad)[0])
            along = "the optical z axis" if depth_kind == "z" else "the ray (range)"
            raise ShapeError(
                f"depth must be finite and > 0 along {along} ({_rows(bad)}; first: {float(z[k])!r})"
            )
        self._check_in_image(a2)
        return a2, single, z

    def _undistort_rows(self, a2: np.ndarray) -> Undistortion:
        u, v = a2[:, 0].copy(), a2[:, 1].copy()  # contiguous, writable: one kernel signature
        lin = np.array([self.fx, self.skew, self.fy, self.cx, self.cy])
        if self.lens.is_identity:
            y = (v - self.cy) / self.fy
            x = (u - self.cx - self.skew * y) / self.fx
            its = np.zeros(len(a2), np.int64)
            res = np.hypot(self.fx * x + self.skew * y + self.cx - u, self.fy * y + self.cy - v)
            conv = res <= UNDISTORT_TOLERANCE_PX
        else:
            x, y, its, res, conv = _solve(self.lens, u, v, lin)
        xy = np.stack([x, y], axis=1)
        return Undistortion(_frozen(xy), _frozen(conv), _frozen(res), _frozen(its))


# ------------------------------------------------------------------ undistortion solver
# Damped Newton on project(x, y) = (u, v), per pixel, until the pixel residual is within
# UNDISTORT_TOLERANCE_PX. It starts from the pinhole inverse (pulled radially to half the
# field radius, or to the optical axis, when that start is outside the field); a step is
# halved until it stays inside the field, keeps the Jacobian's determinant positive and
# lowers the residual. A pixel whose step cannot do so, or that has not converged after
# UNDISTORT_MAX_ITERATIONS steps, lies beyond the field: it is flagged. The numba kernel
# and the numpy fallback take the same steps (tests check both).


def _solve(lens: LensModel, u: np.ndarray, v: np.ndarray, lin: np.ndarray):
    """Normalised ``x, y`` (N,), Newton steps (N,), the round trip ``|project(x, y) - uv|``
    [px] (N,) and whether it converged (N,), for pixels ``(u, v)``; ``lin`` is
    ``(fx, skew, fy, cx, cy)``."""
    kernel = _numba_kernel()
    n = len(u)
    theta_max = getattr(lens, "theta_max", 0.0)
    if kernel is None:
        solve = _theta_numpy if lens.kernel_id == 1 else _solve_numpy
        x, y, its = solve(lens, u, v, lin)
        E = _state_np(lens, x, y, u, v, lin)
        return x, y, its, np.hypot(E[_EU], E[_EV]), E[_RES] <= UNDISTORT_TOLERANCE_PX
    x, y, res = np.empty(n), np.empty(n), np.empty(n)
    its, conv = np.empty(n, np.int64), np.empty(n, np.bool_)
    r2max = lens.field_radius**2
    kernel(lens.kernel_id, lens.c, r2max, theta_max, u, v, lin, _SOLVER, x, y, its, res, conv)
    return x, y, its, res, conv


#: (tolerance [px], max steps, max halvings) as the kernel takes them.
_SOLVER = np.array([UNDISTORT_TOLERANCE_PX, UNDISTORT_MAX_ITERATIONS, UNDISTORT_MAX_HALVINGS])

_NUMBA: dict[str, Any] = {}
_NUMBA_LOCK = threading.Lock()
# Set by _numba_kernel: the compiled formulas and solver state the kernel calls.
_distort_nb: Any = None
_step_nb: Any = None
_newton_nb: Any = None
_theta_nb: Any = None


def _numba_kernel() -> Any:
    """The compiled solver (numba, cached on disk), or None when numba is unavailable."""
    global _distort_nb, _step_nb, _newton_nb, _theta_nb
    if "kernel" in _NUMBA:
        return _NUMBA["kernel"]
    with _NUMBA_LOCK:
        if "kernel" in _NUMBA:
            return _NUMBA["kernel"]
        try:
            import numba
        except ImportError:  # pragma: no cover - numba is a dependency
            _NUMBA["kernel"] = None
        else:
            # x / 0 is inf as in numpy; the GIL is released, so threads run side by side
            jit = numba.njit(cache=True, error_model="numpy", nogil=True)
            brown = jit(_brown)
            fisheye = jit(_equidistant)

            def dispatch(kind, x, y, c):
                return brown(x, y, c) if kind == 0 else fisheye(x, y, c)

            _distort_nb = jit(dispatch)
            _step_nb = jit(_state)
            _newton_nb = jit(_newton_pixel)
            _theta_nb = jit(_theta_pixel)
            _NUMBA["kernel"] = jit(_solve_kernel)
    return _NUMBA["kernel"]


def _state(kind, c, r2max, x, y, u, v, lin):
    """Scalar solver state at ``(x, y)``: residual [px] (inf outside the field), pixel
    error, and the pixel Jacobian ``d(u, v)/d(x, y)`` with its determinant."""
    fx, s, fy, cx, cy = lin[0], lin[1], lin[2], lin[3], lin[4]
    xd, yd, j00, j01, j10, j11 = _distort_nb(kind, x, y, c)
    eu, ev = fx * xd + s * yd + cx - u, fy * yd + cy - v
    m00, m01, m10, m11 = fx * j00 + s * j10, fx * j01 + s * j11, fy * j10, fy * j11
    det = m00 * m11 - m01 * m10
    res = math.hypot(eu, ev) if (x * x + y * y < r2max and det > 0.0) else math.inf
    return res, eu, ev, m00, m01, m10, m11, det


def _solve_kernel(
    kind, c, r2max, theta_max, u, v, lin, solver, X, Y, its, R, conv
):  # pragma: no cover
    tol, max_steps = solver[0], int(solver[1])
    fx, s, fy, cx, cy = lin[0], lin[1], lin[2], lin[3], lin[4]
    for i in range(len(u)):
        y = (v[i] - cy) / fy
        x = (u[i] - cx - s * y) / fx
        if kind == 1:
            x, y, n = _theta_nb(c, theta_max, x, y, lin, tol, max_steps)
            st = _step_nb(kind, c, r2max, x, y, u[i], v[i], lin)
        else:
            x, y, n, st = _newton_nb(kind, c, r2max, x, y, u[i], v[i], lin, solver)
        X[i], Y[i], its[i] = x, y, n
        R[i], conv[i] = math.hypot(st[1], st[2]), st[0] <= tol


def _newton_pixel(kind, c, r2max, x, y, u, v, lin, solver):  # pragma: no cover - numba
    """Damped Newton for one pixel from ``(x, y)``: ``(x, y, steps, state)``."""
    tol, max_steps, max_halvings = solver[0], int(solver[1]), int(solver[2])
    st = _step_nb(kind, c, r2max, x, y, u, v, lin)
    if st[0] == math.inf:
        f = min(1.0, 0.5 * math.sqrt(r2max) / max(math.hypot(x, y), 1e-300))
        x, y = x * f, y * f
        st = _step_nb(kind, c, r2max, x, y, u, v, lin)
        if st[0] == math.inf:
            x, y = 0.0, 0.0
            st = _step_nb(kind, c, r2max, x, y, u, v, lin)
    n = 0
    while st[0] > tol and n < max_steps:
        res, eu, ev, m00, m01, m10, m11, det = st
        sx, sy = (m11 * eu - m01 * ev) / det, (m00 * ev - m10 * eu) / det
        n += 1
        ok = False
        for _ in range(max_halvings + 1):
            cand = _step_nb(kind, c, r2max, x - sx, y - sy, u, v, lin)
            if cand[0] < res:
                ok = True
                break
            sx, sy = 0.5 * sx, 0.5 * sy
        if not ok:
            break
        x, y, st = x - sx, y - sy, cand
    return x, y, n, st


def _theta_pixel(c, theta_max, xt, yt, lin, tol, max_steps):  # pragma: no cover - numba
    """equidistant, one pixel: bracketed Newton on ``theta_d(theta) = |(xt, yt)|`` in
    ``[0, theta_max]`` until the pixel error is within ``tol``, then one more step;
    ``(x, y, steps)``."""
    k1, k2, k3, k4 = c[0], c[1], c[2], c[3]
    rd = math.hypot(xt, yt)
    if rd == 0.0:
        return 0.0, 0.0, 0
    g = math.hypot(lin[0] * xt + lin[1] * yt, lin[2] * yt) / rd  # px per unit of theta_d
    lo, hi = 0.0, theta_max
    th = rd if rd < theta_max else 0.5 * theta_max
    n = 0
    for _ in range(max_steps + 1):
        t = th * th
        f = th * (1.0 + t * (k1 + t * (k2 + t * (k3 + t * k4)))) - rd
        d = 1.0 + t * (3.0 * k1 + t * (5.0 * k2 + t * (7.0 * k3 + t * 9.0 * k4)))
        done = abs(f) * g <= tol
        if f < 0.0:
            lo = th
        else:
            hi = th
        nxt = th - f / d if d > 0.0 else -1.0  # d = 0 at the fold: bisect
        if done or n == max_steps:
            if done and lo <= nxt <= hi:
                th = nxt  # a last, polishing step
            break
        th = nxt if lo < nxt < hi else 0.5 * (lo + hi)
        n += 1
    r = math.tan(th)
    return xt * (r / rd), yt * (r / rd), n


# numpy fallback: the same algorithm on arrays, with converged pixels dropped as it goes.
_RES, _EU, _EV, _M00, _M01, _M10, _M11, _DET = range(8)


def _state_np(lens, x, y, u, v, lin) -> np.ndarray:
    fx, s, fy, cx, cy = lin
    xd, yd, j00, j01, j10, j11 = lens.distort(x, y)
    eu, ev = fx * xd + s * yd + cx - u, fy * yd + cy - v
    m00, m01, m10, m11 = fx * j00 + s * j10, fx * j01 + s * j11, fy * j10, fy * j11
    det = m00 * m11 - m01 * m10
    with np.errstate(invalid="ignore"):
        ok = (x * x + y * y < lens.field_radius**2) & (det > 0.0)
    res = np.where(ok, np.hypot(eu, ev), np.inf)
    return np.stack([res, eu, ev, m00, m01, m10, m11, det])


def _solve_numpy(lens, u, v, lin):
    fx, s, fy, cx, cy = lin
    y = (v - cy) / fy
    x = (u - cx - s * y) / fx
    E = _state_np(lens, x, y, u, v, lin)
    for pull in (True, False):
        bad = ~np.isfinite(E[_RES])
        if bad.any():
            f = np.minimum(1.0, 0.5 * lens.field_radius / np.maximum(np.hypot(x, y), 1e-300))
            x[bad], y[bad] = (x[bad] * f[bad], y[bad] * f[bad]) if pull else (0.0, 0.0)
            E[:, bad] = _state_np(lens, x[bad], y[bad], u[bad], v[bad], lin)
    n = len(u)
    X, Y, its = x.copy(), y.copy(), np.zeros(n, np.int64)
    idx = np.flatnonzero(E[_RES] > UNDISTORT_TOLERANCE_PX)
    x, y, u, v, E = x[idx], y[idx], u[idx], v[idx], E[:, idx]
    for step in range(1, UNDISTORT_MAX_ITERATIONS + 1):
        if not len(idx):
            break
        x, y, E, stuck = _damped_step_np(lens, x, y, u, v, E, lin)
        X[idx], Y[idx], its[idx] = x, y, step
        live = ~stuck & (E[_RES] > UNDISTORT_TOLERANCE_PX)
        idx, x, y, u, v, E = idx[live], x[live], y[live], u[live], v[live], E[:, live]
    return X, Y, its


def _theta_numpy(lens, u, v, lin):
    """The bracketed Newton of _theta_pixel on arrays."""
    fx, s, fy, cx, cy = lin
    k1, k2, k3, k4 = lens.c
    yt = (v - cy) / fy
    xt = (u - cx - s * yt) / fx
    rd = np.hypot(xt, yt)
    g = np.hypot(fx * xt + s * yt, fy * yt) / np.where(rd > 0, rd, 1.0)
    lo, hi = np.zeros_like(rd), np.full_like(rd, lens.theta_max)
    th = np.where(rd < lens.theta_max, rd, 0.5 * lens.theta_max)
    its = np.zeros(len(u), np.int64)
    live = rd > 0.0
    for step in range(UNDISTORT_MAX_ITERATIONS + 1):
        t = th * th
        f = th * (1.0 + t * (k1 + t * (k2 + t * (k3 + t * k4)))) - rd
        d = 1.0 + t * (3.0 * k1 + t * (5.0 * k2 + t * (7.0 * k3 + t * 9.0 * k4)))
        done = live & (np.abs(f) * g <= UNDISTORT_TOLERANCE_PX)
        lo, hi = np.where(live & (f < 0), th, lo), np.where(live & (f >= 0), th, hi)
        with np.errstate(divide="ignore", invalid="ignore"):
            nxt = np.where(d > 0.0, th - f / d, -1.0)
        polish = done & (lo <= nxt) & (nxt <= hi)
        th = np.where(polish, nxt, th)
        live &= ~done
        if step == UNDISTORT_MAX_ITERATIONS or not live.any():
            break
        th = np.where(live, np.where((lo < nxt) & (nxt < hi), nxt, 0.5 * (lo + hi)), th)
        its[live] += 1
    scale = np.tan(th) / np.where(rd > 0, rd, 1.0)
    return xt * scale, yt * scale, its


def _damped_step_np(lens, x, y, u, v, E, lin):
    sx = (E[_M11] * E[_EU] - E[_M01] * E[_EV]) / E[_DET]
    sy = (E[_M00] * E[_EV] - E[_M10] * E[_EU]) / E[_DET]
    xc, yc = x - sx, y - sy
    Ec = _state_np(lens, xc, yc, u, v, lin)
    bad = ~(Ec[_RES] < E[_RES])
    for _ in range(UNDISTORT_MAX_HALVINGS):
        if not bad.any():
            break
        sx[bad] *= 0.5
        sy[bad] *= 0.5
        xc[bad], yc[bad] = x[bad] - sx[bad], y[bad] - sy[bad]
        Eb = _state_np(lens, xc[bad], yc[bad], u[bad], v[bad], lin)
        Ec[:, bad] = Eb
        bad[bad] = ~(Eb[_RES] < E[_RES][bad])
    xc[bad], yc[bad], Ec[:, bad] = x[bad], y[bad], E[:, bad]
    return xc, yc, Ec, bad


def _rays_to_points(xy: np.ndarray, z: np.ndarray, depth_kind: str) -> np.ndarray:
    out = np.empty((len(xy), 3))
    if depth_kind == "z":
        out[:, :2] = xy * z[:, None]
        out[:, 2] = z
    else:
        scale = z / np.sqrt(1.0 + xy[:, 0] ** 2 + xy[:, 1] ** 2)
        out[:, :2] = xy * scale[:, None]
        out[:, 2] = scale
    return out


# ------------------------------------------------------------------ validation helpers
def _rows(bad: np.ndarray) -> str:
    rows = np.flatnonzero(bad)
    more = " ..." if len(rows) > 10 else ""
    return f"row(s) {rows[:10].tolist()}{more}"


def _check_real(a: np.ndarray, what: str) -> None:
    if a.dtype == object or not np.issubdtype(a.dtype, np.number) or np.iscomplexobj(a):
        raise ShapeError(f"{what} must be real numbers, got dtype {a.dtype}")


def _points(points: Any) -> tuple[np.ndarray, bool]:
    a = np.asarray(points)
    _check_real(a, "points")
    if a.shape[-1:] != (3,) or a.ndim not in (1, 2):
        raise ShapeError(f"points must have shape (3,) or (N, 3), got {a.shape}")
    a2 = np.atleast_2d(a).astype(np.float64, copy=False)
    bad = ~np.isfinite(a2).all(axis=1)
    if bad.any():
        raise ShapeError(f"points contain NaN or inf ({_rows(bad)})")
    return a2, a.ndim == 1


def _image_size(v: Any, cam: CameraIntrinsics) -> int:
    ok = isinstance(v, (int, np.integer)) and not isinstance(v, bool)
    ok = ok or (isinstance(v, float) and v.is_integer())
    if not ok or v <= 0:
        raise SensorError(
            f"camera intrinsics: image size {cam.width}x{cam.height} must be positive integers"
        )
    return int(v)


def _known_model(model: Any, where: str) -> None:
    if model not in DISTORTION_MODELS:
        close = suggest(str(model), DISTORTION_MODELS)
        hint = f'; did you mean "{close[0]}"?' if close else "."
        raise SensorError(
            f"{where}: unknown distortion model {model!r}{hint} "
            f"Valid models: {', '.join(DISTORTION_MODELS)}"
        )


def _coefficients(model: Any, coeffs: Any, where: str) -> tuple[float, ...]:
    _known_model(model, "camera intrinsics: distortion_model")
    names = DISTORTION_MODELS[model]
    c = _numbers(coeffs, f"camera intrinsics: {where}", finite_what="distortion coefficients")
    if c.size == 0:
        return (0.0,) * len(names)
    if c.size != len(names):
        raise SensorError(
            f"camera intrinsics: {where} has {c.size} coefficients; {model} takes "
            f"{len(names)} ({', '.join(names)}), or none for the pinhole"
        )
    return tuple(float(v) for v in c)


def _numbers(v: Any, where: str, finite_what: str = "entries") -> np.ndarray:
    try:
        a = np.asarray(v if v is not None else [], dtype=np.float64).ravel()
    except (TypeError, ValueError):
        raise SensorError(f"{where} must be a list of numbers, got {v!r}") from None
    if not np.isfinite(a).all():
        raise SensorError(f"{where}: {finite_what} must be finite, got {a.tolist()}")
    return a


def _camera_matrix(k: np.ndarray, where: str) -> np.ndarray:
    """K (3, 3) checked: upper triangular, ``K[2, 2] = 1``, calibrated (``K[0, 0] != 0``)."""
    if k.size != 9:
        raise SensorError(f"{where} must hold 9 numbers (3x3 row-major), got {k.size}")
    K = k.reshape(3, 3)
    if K[0, 0] == 0.0:
        raise SensorError(f"{where}: K[0] = 0 marks an uncalibrated camera; calibrate it first")
    tol = CALIBRATION_MATRIX_TOLERANCE
    scale = max(abs(K[0, 0]), abs(K[1, 1]), 1.0)
    if abs(K[1, 0]) > tol * scale or abs(K[2, 0]) > tol or abs(K[2, 1]) > tol:
        raise SensorError(
            f"{where} = {K.tolist()} is not upper triangular: K[1,0], K[2,0], K[2,1] must be 0 "
            "(a transposed or column-major K?)"
        )
    if abs(K[2, 2] - 1.0) > tol:
        raise SensorError(f"{where}: K[2,2] = {K[2, 2]:g} must be 1 (divide K by K[2,2])")
    return K


def _calibration_matrix(cam: CameraIntrinsics, what: str, m: Any, n: int) -> tuple[float, ...]:
    """``rectification`` (9) or ``projection`` (12) of ``cam`` checked, as a tuple."""
    where = f"camera intrinsics: {what}"
    a = _numbers(m, where)
    if a.size != n:
        raise SensorError(f"{where} must hold {n} numbers, got {a.size}")
    if n == 9:
        _check_rotation(a, where)
    else:
        K = np.array([[cam.fx, cam.skew, cam.cx], [0, cam.fy, cam.cy], [0, 0, 1.0]])
        _check_projection(a, K, cam.distortion, cam.rectification, where)
    return tuple(a.tolist())


def _check_rotation(r: np.ndarray, where: str) -> None:
    R = r.reshape(3, 3)
    err = float(np.linalg.norm(R.T @ R - np.eye(3)))
    if err > ORTHOGONALITY_TOLERANCE or np.linalg.det(R) <= 0:
        raise SensorError(
            f"{where} is not a rotation (||R^T R - I|| = {err:.3g}, det = {np.linalg.det(R):.3g})"
        )


def _check_projection(p: np.ndarray, K: np.ndarray, d: Any, r: Any, where: str) -> None:
    """P (12,) is ``[[fx', s', cx', Tx], [0, fy', cy', Ty], [0, 0, 1, 0]]``; with zero
    distortion and identity rectification its left 3x3 must equal K."""
    tol = CALIBRATION_MATRIX_TOLERANCE
    P = p.reshape(3, 4)
    scale = max(K[0, 0], K[1, 1], 1.0)
    structural = max(abs(P[1, 0]) / scale, abs(P[2, 0]), abs(P[2, 1]), abs(P[2, 3]))
    if structural > tol or abs(P[2, 2] - 1.0) > tol or P[0, 0] <= 0 or P[1, 1] <= 0:
        raise SensorError(
            f"{where} = {P.tolist()} must be [[fx', s', cx', Tx], [0, fy', cy', Ty], "
            "[0, 0, 1, 0]] with fx', fy' > 0"
        )
    r_is_identity = r is None or np.allclose(np.ravel(r), _IDENTITY9, rtol=0, atol=tol)
    if r_is_identity and not np.any(d) and np.abs(P[:, :3] - K).max() > tol * scale:
        raise SensorError(
            f"{where}: P[:3, :3] = {P[:, :3].tolist()} contradicts K = {K.tolist()}; with zero "
            "distortion and identity rectification the raw image is the rectified one, so "
            "they must be equal"
        )


# ------------------------------------------------------------------ camera_info
_YAML_KEYS = {
    "K": "camera_matrix",
    "D": "distortion_coefficients",
    "R": "rectification_matrix",
    "P": "projection_matrix",
}
_YAML_SHAPES = {"K": (3, 3), "R": (3, 3), "P": (3, 4)}


def _read_yaml(path: str | os.PathLike) -> dict[str, Any]:
    try:
        import yaml
    except ImportError:
        raise MissingDependencyError(
            f"reading camera_info file {path} needs PyYAML (pip install kinechain[yaml]); "
            "or pass the parsed dict"
        ) from None
    p = Path(path)
    if not p.is_file():
        raise SensorError(f"camera_info file {p} does not exist or is not a file")
    text = p.read_text(encoding="utf-8", errors="replace")
    if text.lstrip().startswith("%YAML:1.0"):
        raise SensorError(
            f"camera_info file {p} is an OpenCV FileStorage file, not ROS camera_info YAML; "
            "read it with cv2.FileStorage and use CameraIntrinsics.from_opencv(K, D, ...)"
        )
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" (line {mark.line + 1}, column {mark.column + 1})" if mark is not None else ""
        problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
        raise SensorError(f"camera_info file {p} is not valid YAML{where}: {problem}") from None
    if not isinstance(data, dict):
        raise SensorError(f"camera_info file {p} must hold a mapping, got {type(data).__name__}")
    return data


def _camera_info_fields(info: Any) -> dict[str, Any]:
    """Keyword arguments of :class:`CameraIntrinsics` for a camera_info in any form."""
    if isinstance(info, (str, os.PathLike)):
        data, src = _read_yaml(info), f"camera_info file {info}"
    elif isinstance(info, Mapping):
        data, src = dict(info), "camera_info"
    else:
        names = ("width", "height", "distortion_model", "d", "k", "r", "p", "D", "K", "R", "P")
        names += ("binning_x", "binning_y", "roi")
        data = {n: getattr(info, n) for n in names if hasattr(info, n)}
        src = f"camera_info {type(info).__name__}"
    if "camera_matrix" in data:
        f = _from_calibration_yaml(data, src)
    elif "k" in data or "K" in data:
        f = _from_message(data, src)
    else:
        raise SensorError(
            f"{src} has neither camera_matrix (calibration YAML) nor k (sensor_msgs/CameraInfo); "
            f"keys: {sorted(map(str, data))}"
        )
    return _apply_binning_roi(f, src)


def _field(data: Mapping[str, Any], key: str, src: str) -> Any:
    if key not in data:
        raise SensorError(f'{src}: missing field "{key}"')
    return data[key]


def _from_calibration_yaml(data: Mapping[str, Any], src: str) -> dict[str, Any]:
    f: dict[str, Any] = {
        "width": _field(data, "image_width", src),
        "height": _field(data, "image_height", src),
        "model": data.get("distortion_model") or "plumb_bob",
        "binning": (1, 1),
        "roi": None,
    }
    for m, key in _YAML_KEYS.items():
        if m in ("R", "P") and key not in data:
            f[m] = None
            continue
        entry = _field(data, key, src)
        if not isinstance(entry, Mapping) or not {"rows", "cols", "data"} <= set(entry):
            raise SensorError(f'{src}: field "{key}" must be a mapping of rows, cols and data')
        rows, cols, vals = entry["rows"], entry["cols"], _numbers(entry["data"], f"{src}: {key}")
        want = _YAML_SHAPES.get(m, (1, len(vals)))
        if m == "D" and rows == len(vals) and cols == 1:
            want = (len(vals), 1)
        if (rows, cols) != want or vals.size != rows * cols:
            raise SensorError(
                f'{src}: field "{key}" is {rows}x{cols} with {vals.size} numbers; '
                f"expected {want[0]}x{want[1]} with {want[0] * want[1]}"
            )
        f[m] = vals
    f["names"] = dict(_YAML_KEYS)
    return f


def _from_message(data: Mapping[str, Any], src: str) -> dict[str, Any]:
    def get(name: str) -> Any:
        for key in (name, name.upper()):
            if key in data:
                return data[key]
        return None

    f: dict[str, Any] = {
        "width": _field(data, "width", src),
        "height": _field(data, "height", src),
        "model": data.get("distortion_model") or "plumb_bob",
        "names": {m: m.lower() for m in "KDRP"},
    }
    for m in "KDRP":
        v = get(m.lower())
        f[m] = None if v is None else _numbers(v, f'{src}: field "{m.lower()}"')
    if f["K"] is None:
        raise SensorError(f'{src}: missing field "k"')
    f["binning"] = tuple(
        _count(data.get(b, 0), f'{src}: field "{b}"') for b in ("binning_x", "binning_y")
    )
    roi = data.get("roi")
    if roi is not None:
        keys = ("x_offset", "y_offset", "width", "height")
        get_roi = roi.get if isinstance(roi, Mapping) else lambda k, d=0: getattr(roi, k, d)
        f["roi"] = tuple(_count(get_roi(k, 0), f'{src}: field "roi.{k}"') for k in keys)
    else:
        f["roi"] = None
    return f


def _count(v: Any, where: str) -> int:
    if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < 0:
        raise SensorError(f"{where} = {v!r} must be a non-negative integer")
    return int(v)


def _apply_binning_roi(f: dict[str, Any], src: str) -> dict[str, Any]:
    names = f["names"]
    K = _camera_matrix(f["K"], f'{src}: field "{names["K"]}"')
    d = f["D"] if f["D"] is not None else np.zeros(0)
    model = f["model"]
    _known_model(model, f'{src}: field "distortion_model"')
    if d.size not in (0, len(DISTORTION_MODELS[model])):
        n = len(DISTORTION_MODELS[model])
        raise SensorError(
            f'{src}: field "{names["D"]}" has {d.size} coefficients; {model} takes {n} '
            f"({', '.join(DISTORTION_MODELS[model])})"
        )
    width = _count(f["width"], f"{src}: image width")
    height = _count(f["height"], f"{src}: image height")
    R = None if f["R"] is None or not f["R"].any() else f["R"]
    P = None if f["P"] is None or not f["P"].any() else f["P"]
    for m, a, n in (("R", R, 9), ("P", P, 12)):
        if a is not None and a.size != n:
            raise SensorError(f'{src}: field "{names[m]}" must hold {n} numbers, got {a.size}')
    if R is not None:
        _check_rotation(R, f'{src}: field "{names["R"]}"')
    if P is not None:
        _check_projection(P, K, d, R, f'{src}: field "{names["P"]}"')
    bx, by = (max(b, 1) for b in f.get("binning", (1, 1)))
    x0, y0, w, h = f.get("roi") or (0, 0, 0, 0)
    if (x0, y0, w, h) == (0, 0, 0, 0):
        w, h = width, height
    if w == 0 or h == 0 or x0 + w > width or y0 + h > height:
        raise SensorError(
            f"{src}: roi (x_offset {x0}, y_offset {y0}, width {w}, height {h}) does not fit "
            f"the calibrated {width}x{height} image (REP-104: the ROI is in full-resolution pixels)"
        )
    if w // bx == 0 or h // by == 0:
        raise SensorError(f"{src}: binning {bx}x{by} leaves no pixel of the {w}x{h} region")
    K = K.copy()
    K[0, 2] -= x0
    K[1, 2] -= y0
    K[0] /= bx
    K[1] /= by
    if P is not None:
        P = P.reshape(3, 4).copy()
        P[0, 2] -= x0
        P[1, 2] -= y0
        P[0] /= bx
        P[1] /= by
    return {
        "fx": K[0, 0],
        "fy": K[1, 1],
        "cx": K[0, 2],
        "cy": K[1, 2],
        "width": w // bx,
        "height": h // by,
        "distortion_model": model,
        "distortion": tuple(d.tolist()),
        "skew": K[0, 1],
        "rectification": None if R is None else tuple(R.tolist()),
        "projection": None if P is None else tuple(P.ravel().tolist()),
    }
