"""Result types of the camera model (undistorted pixels, back-projected points) and the
point-array input check, shared by :mod:`kinechain.camera.cameras` and its callers."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from kinechain.camera.arrays import rows_message
from kinechain.camera.pixels import check_depth_kind, real_array
from kinechain.errors import SensorError, ShapeError

__all__ = ["Undistortion", "BackProjection", "rays_to_points", "point_rows", "refuse_unconverged"]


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


def rays_to_points(xy: np.ndarray, z: np.ndarray, depth_kind: str) -> np.ndarray:
    """Rays ``(x, y, 1)`` (N, 2) at depths ``z`` (N,) to points (N, 3), in the unit of ``z``:
    ``z`` along the optical axis (``depth_kind="z"``) or along the ray (``"range"``).

    Raises:
        SensorError: an unknown ``depth_kind``. ShapeError: arrays that are not real or
        of other shapes.
    """
    check_depth_kind(depth_kind)
    xy = real_array(xy, "rays_to_points: xy")
    z = real_array(z, "rays_to_points: z")
    if xy.ndim != 2 or xy.shape[1:] != (2,) or z.shape != xy.shape[:1]:
        raise ShapeError(
            f"rays_to_points: xy {xy.shape} and z {z.shape} must have shapes (N, 2) and (N,)"
        )
    out = np.empty((len(xy), 3))
    if depth_kind == "z":
        out[:, :2] = xy * z[:, None]
        out[:, 2] = z
    else:
        scale = z / np.sqrt(1.0 + xy[:, 0] ** 2 + xy[:, 1] ** 2)
        out[:, :2] = xy * scale[:, None]
        out[:, 2] = scale
    return out


def point_rows(points: Any) -> tuple[np.ndarray, bool]:
    """Validated points as float64 (N, 3), and whether one point (3,) was given; a wrong
    shape, a non-real dtype or NaN/inf rows raise :class:`ShapeError` naming the rows."""
    a = real_array(points, "points")
    if a.shape[-1:] != (3,) or a.ndim not in (1, 2):
        raise ShapeError(f"points must have shape (3,) or (N, 3), got {a.shape}")
    a2 = np.atleast_2d(a)
    bad = ~np.isfinite(a2).all(axis=1)
    if bad.any():
        raise ShapeError(f"points contain NaN or inf ({rows_message(bad)})")
    return a2, a.ndim == 1


def refuse_unconverged(uv: Any, rep: BackProjection, model: str) -> None:
    """The :class:`SensorError` of ``back_project`` for the first pixel of ``uv`` (already
    validated) whose undistortion in ``rep`` did not converge; nothing when all did."""
    bad = ~np.asarray(rep.converged)
    if not bad.any():
        return
    a = np.atleast_2d(real_array(uv, "pixel coordinates uv"))
    k = int(np.flatnonzero(bad)[0])
    raise SensorError(
        f"pixel (u, v) = ({a[k, 0]:g}, {a[k, 1]:g}) lies beyond the field of the "
        f"{model} lens ({rows_message(bad)}; round trip "
        f"{rep.residual_px[k]:.3g} px after {rep.iterations[k]} steps): no ray maps "
        "to it; use back_project_report(...) for a mask of the pixels that converge"
    )
