"""The one camera interface: :class:`CameraIntrinsics`, with lens distortion, projection both
ways, their Jacobians and the image border; and its result types.

A camera carries its intrinsics (focal lengths, principal point, skew, image size) and its
lens (:class:`~kinechain.camera.lens.LensModel`). Everything built on the lens is written
once, here, in terms of a lens model's two operations (``distort`` with its Jacobian, and the
radius of its valid field), in the manner of jaxlie's ``_base.py``: projection, its Jacobian,
undistortion (:mod:`kinechain.camera.undistort`, to convergence), back-projection with ``z``
or ``range`` depth, the undistortion and back-projection Jacobians, and the image border
back-projected (frustums). ROS/OpenCV I/O is in :mod:`kinechain.camera.camera_info`.

Conventions (OpenCV, ROS REP-103/104/118):

- Optical frame: z forward, x right, y down. A point ``(X, Y, Z)`` has normalised
  coordinates ``x = X / Z``, ``y = Y / Z`` (dimensionless); only ``Z > 0`` is seen.
- Pixels ``(u, v)`` [px]: u to the right, v down, pixel centres at integers, so the
  image covers ``[-0.5, width - 0.5] x [-0.5, height - 0.5]``.
- ``u = fx xd + skew yd + cx``, ``v = fy yd + cy`` with ``(xd, yd)`` the distorted
  normalised coordinates, i.e. ``K = [[fx, skew, cx], [0, fy, cy], [0, 0, 1]]``.
- Coefficients in OpenCV/ROS order (:data:`~kinechain.camera.lens_models.DISTORTION_MODELS`);
  all zero: the ideal pinhole. Points beyond the lens's field project to NaN; pixels whose
  ray would lie beyond it do not converge (flagged).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from typing import Any

import numpy as np

from kinechain.camera.arrays import frozen, quiet
from kinechain.camera.calibration import (
    CALIBRATION_MATRIX_TOLERANCE,
    IDENTITY9,
    normalised_intrinsics,
)
from kinechain.camera.camera_info import camera_info_dict, camera_info_fields, opencv_fields
from kinechain.camera.camera_results import (
    BackProjection,
    Undistortion,
    point_rows,
    rays_to_points,
    refuse_unconverged,
)
from kinechain.camera.lens import LensModel
from kinechain.camera.lens_brown_conrady import BrownConrady
from kinechain.camera.lens_equidistant import Equidistant
from kinechain.camera.lens_models import DISTORTION_MODELS, LENS_MODELS
from kinechain.camera.pixels import (
    PIXEL_MARGIN_PX,
    border_pixels,
    in_image,
    pixel_rows,
    pixels_and_depth,
    real_number,
)
from kinechain.camera.undistort import (
    UNDISTORT_MAX_HALVINGS,
    UNDISTORT_MAX_ITERATIONS,
    UNDISTORT_TOLERANCE_PX,
    pixel_jacobian,
    undistort_rows,
)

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


# ------------------------------------------------------------------ the interface
@dataclass(frozen=True)
class CameraIntrinsics:
    """A camera: pinhole intrinsics [px], image size [px] and lens distortion.

    Args:
        fx, fy: focal lengths [px], from MIN_FOCAL_PX to MAX_INTRINSIC_PX.
        cx, cy: principal point [px], at most MAX_INTRINSIC_PX in magnitude (as skew).
        width, height: image size [px], positive integers up to MAX_IMAGE_SIZE_PX.
        distortion_model: ``"plumb_bob"`` (default), ``"rational_polynomial"`` or
            ``"equidistant"``.
        distortion: the model's coefficients in ROS/OpenCV order (5, 8 or 4 of them;
            ``()``, the default, is all zeros: the ideal pinhole), at most MAX_MAGNITUDE.
        skew: ``K[0, 1]`` [px] (``cv2.fisheye``'s ``alpha * fx``).
        rectification: ROS ``R``, 9 numbers row-major, carried for
            :meth:`to_camera_info` (None: identity). It does not affect raw pixels.
        projection: ROS ``P``, 12 numbers row-major, likewise (None: ``[K | 0]``).

    Raises:
        SensorError: naming the field: a number that is not real (a string, never parsed;
        a complex number, True/False, an int beyond float64) or out of range, an unknown
        model, a wrong number of coefficients, a malformed ``rectification``/``projection``.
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
        for k, v in normalised_intrinsics(self).items():
            object.__setattr__(self, k, v)

    def __getstate__(self) -> dict[str, Any]:
        state = dict(self.__dict__)
        state.pop("lens", None)  # a cache, rebuilt on use
        return state

    # ------------------------------------------------------------ matrices
    @cached_property
    def lens(self) -> LensModel:
        """The lens model of ``distortion_model`` with ``distortion``."""
        return LENS_MODELS[self.distortion_model](self.distortion)

    @property
    def K(self) -> np.ndarray:
        """Camera matrix ``[[fx, skew, cx], [0, fy, cy], [0, 0, 1]]`` (3, 3), read-only."""
        return frozen(np.array([[self.fx, self.skew, self.cx], [0, self.fy, self.cy], [0, 0, 1.0]]))

    @property
    def D(self) -> np.ndarray:
        """Distortion coefficients (5,), (8,) or (4,), read-only."""
        return frozen(np.array(self.distortion))

    @property
    def R(self) -> np.ndarray:
        """Rectification matrix (3, 3), read-only (identity unless given)."""
        return frozen(np.reshape(self.rectification or IDENTITY9, (3, 3)))

    @property
    def P(self) -> np.ndarray:
        """Projection matrix (3, 4), read-only (``[K | 0]`` unless given)."""
        if self.projection is not None:
            return frozen(np.reshape(self.projection, (3, 4)))
        return frozen(np.hstack([self.K, np.zeros((3, 1))]))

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
            :meth:`projectable` (``Z <= 0``: behind the camera or in its plane, beyond the
            lens's field, or a pixel beyond float64) are NaN. Pixels may lie outside the
            image.

        Raises:
            ShapeError: wrong shape, non-real or non-finite points (rows named).
        """
        P, single = point_rows(points)
        uv = self._project_rows(P)[0]
        return uv[0] if single else uv

    def projectable(self, points: Any) -> np.ndarray:
        """Mask (N,) (or a bool for one point): ``Z > 0``, within the lens's field, and a
        pixel within float64's range."""
        P, single = point_rows(points)
        ok = self._project_rows(P)[1]
        return bool(ok[0]) if single else ok

    def visible(self, points: Any) -> np.ndarray:
        """Mask (N,) (or a bool): :meth:`projectable` and projecting into the image."""
        uv = np.atleast_2d(self.project(points))
        with np.errstate(invalid="ignore"):
            ok = in_image(uv[:, 0], uv[:, 1], self.width, self.height)
        return bool(ok[0]) if np.ndim(points) == 1 else ok

    def project_jacobian(self, points: Any) -> np.ndarray:
        """``d(u, v) / d(X, Y, Z)`` [px per length unit], shape (N, 2, 3) or (2, 3); NaN
        rows where :meth:`project` is NaN."""
        P, single = point_rows(points)
        _, ok, x, y = self._project_rows(P)
        with quiet():
            M = self._pixel_jacobian(x, y)  # d(uv)/d(xy), (N, 2, 2)
            iz = 1.0 / np.where(ok, P[:, 2], np.nan)
            dn = np.zeros((len(P), 2, 3))
            dn[:, 0, 0] = dn[:, 1, 1] = iz
            dn[:, 0, 2] = -x * iz
            dn[:, 1, 2] = -y * iz
            J = M @ dn
        J[~np.isfinite(J).all(axis=(1, 2))] = np.nan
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
        a2, _ = pixel_rows(uv, self.width, self.height)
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
        refuse_unconverged(uv, rep, self.distortion_model)
        return np.array(rep.points)

    def back_project_report(self, uv: Any, depth: Any, depth_kind: str = "z") -> BackProjection:
        """As :meth:`back_project`, never raising for convergence: the points (rows that
        did not converge come from the last iterate) with ``converged``, ``residual_px``
        [px] and ``iterations``, all read-only."""
        a2, single, z = pixels_and_depth(uv, depth, depth_kind, self.width, self.height)
        und = self._undistort_rows(a2)
        pts = rays_to_points(und.xy, z, depth_kind)
        return BackProjection(
            frozen(pts[0] if single else pts), und.converged, und.residual_px, und.iterations
        )

    def back_project_jacobian(self, uv: Any, depth: Any, depth_kind: str = "z") -> np.ndarray:
        """``d(point) / d(u, v, depth)``, shape (N, 3, 3): columns per pixel u, v [length
        unit / px] and depth [dimensionless]; NaN rows for pixels that did not converge."""
        a2, _, z = pixels_and_depth(uv, depth, depth_kind, self.width, self.height)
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
        the lens's field are NaN. ``n`` is at most ``MAX_BORDER_POINTS // 4``."""
        uv = border_pixels(self.width, self.height, n)
        rep = self.back_project_report(uv, real_number(depth, "border: depth"), depth_kind)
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
        return cls(**camera_info_fields(info))

    @classmethod
    def from_opencv(
        cls, K: Any, D: Any, width: int, height: int, model: str = "plumb_bob"
    ) -> CameraIntrinsics:
        """Intrinsics from OpenCV's camera matrix ``K`` (3, 3) and coefficients ``D``.

        ``model="plumb_bob"`` takes 4 (k1, k2, p1, p2; k3 = 0) or 5 coefficients,
        ``"rational_polynomial"`` 8, ``"equidistant"`` (``cv2.fisheye``) 4, in ``D`` of any
        shape ((5,), (1, 5), (5, 1)) or empty. ``K[0, 1]`` is the skew, applied (as
        ``cv2.fisheye``; ``cv2.projectPoints`` ignores it). Raises :class:`SensorError`.
        """
        return cls(**opencv_fields(K, D, width, height, model))

    def to_opencv(self) -> tuple[np.ndarray, np.ndarray]:
        """``(K, D)`` as OpenCV takes them: (3, 3) and (n,) float arrays (new, writable)."""
        return np.array(self.K), np.array(self.D)

    def to_camera_info(self, camera_name: str = "camera") -> dict[str, Any]:
        """This camera as the dict of a ROS calibration YAML file (camera_calibration_parsers
        layout: ``image_width``, ``image_height``, ``camera_name``, ``camera_matrix``,
        ``distortion_model``, ``distortion_coefficients``, ``rectification_matrix``,
        ``projection_matrix``); ``yaml.safe_dump`` writes it. Plain ints and floats, so
        :meth:`from_camera_info` of it gives back an equal object."""
        return camera_info_dict(self, camera_name)

    # ------------------------------------------------------------ internals
    def _normalise(self, P: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        Z = P[:, 2]
        front = Z > 0.0
        Zs = np.where(front, Z, 1.0)
        with quiet():
            x, y = P[:, 0] / Zs, P[:, 1] / Zs
            return x, y, front & (x * x + y * y < self.field_radius**2)

    def _project_rows(self, P: np.ndarray) -> tuple[np.ndarray, ...]:
        """Pixels (N, 2) of points (N, 3), NaN where not projectable, the mask (N,), and
        the normalised coordinates ``x, y`` (N,)."""
        x, y, ok = self._normalise(P)
        with quiet():
            xd, yd = self.lens.distort(x, y)[:2]
            uv = np.stack([self.fx * xd + self.skew * yd + self.cx, self.fy * yd + self.cy], 1)
        ok &= np.isfinite(uv).all(axis=1)
        uv[~ok] = np.nan
        return uv, ok, x, y

    def _pixel_jacobian(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        return pixel_jacobian(self.lens, (self.fx, self.skew, self.fy), x, y)

    def _undistort_rows(self, a2: np.ndarray) -> Undistortion:
        lin = np.array([self.fx, self.skew, self.fy, self.cx, self.cy])
        return undistort_rows(self.lens, lin, a2)
