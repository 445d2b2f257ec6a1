"""Pixel and depth input of the camera model, validated: shapes, real dtypes, finite values,
pixels inside the image rectangle, positive depths; messages name the rows."""

from __future__ import annotations

from typing import Any

import numpy as np

from kinechain.errors import SensorError, ShapeError
from kinechain.sensing.arrays import check_real, rows_message

__all__ = [
    "PIXEL_MARGIN_PX",
    "DEPTH_KINDS",
    "in_image",
    "pixel_rows",
    "pixels_and_depth",
    "border_pixels",
]

#: A pixel may lie this far outside the image's pixel centres [px] (OpenCV places pixel
#: centres at integers, so the image covers ``[-0.5, width - 0.5] x [-0.5, height - 0.5]``).
PIXEL_MARGIN_PX = 0.5

#: What a depth measures: ``"z"`` along the optical axis (REP-118), ``"range"`` along the ray.
DEPTH_KINDS = ("z", "range")


def in_image(u: np.ndarray, v: np.ndarray, width: int, height: int) -> np.ndarray:
    """Mask (N,): pixel ``(u, v)`` [px] inside ``[-0.5, width - 0.5] x [-0.5, height - 0.5]``."""
    m = PIXEL_MARGIN_PX
    return (u >= -m) & (u <= width - m) & (v >= -m) & (v <= height - m)


def _check_in_image(a2: np.ndarray, width: int, height: int) -> None:
    bad = ~in_image(a2[:, 0], a2[:, 1], width, height)
    if bad.any():
        k = int(np.flatnonzero(bad)[0])
        raise ShapeError(
            f"pixel (u, v) = ({a2[k, 0]:g}, {a2[k, 1]:g}) lies outside the "
            f"{width}x{height} image ({rows_message(bad)}); u runs along the width, "
            "v along the height"
        )


def _uv_array(uv: Any) -> np.ndarray:
    a = np.asarray(uv)
    check_real(a, "pixel coordinates uv")
    if a.shape[-1:] != (2,) or a.ndim not in (1, 2):
        raise ShapeError(f"pixel coordinates uv must have shape (2,) or (N, 2), got {a.shape}")
    return a


def _finite_rows(a2: np.ndarray) -> None:
    bad = ~np.isfinite(a2).all(axis=1)
    if bad.any():
        raise ShapeError(f"pixel coordinates uv contain NaN or inf ({rows_message(bad)})")


def pixel_rows(uv: Any, width: int, height: int) -> tuple[np.ndarray, bool]:
    """Validated pixels as float64 (N, 2) [px], and whether one pixel (2,) was given.

    Raises:
        ShapeError: a wrong shape or dtype, NaN/inf, or a pixel outside the image.
    """
    a = _uv_array(uv)
    a2 = np.atleast_2d(a).astype(np.float64, copy=False)
    _finite_rows(a2)
    _check_in_image(a2, width, height)
    return a2, a.ndim == 1


def pixels_and_depth(
    uv: Any, depth: Any, depth_kind: str, width: int, height: int
) -> tuple[np.ndarray, bool, np.ndarray]:
    """Validated pixels (N, 2) [px], whether one pixel was given, and depths (N,) (the unit
    of ``depth``); the checks run in the order of the pinhole ``back_project`` they replace.

    Raises:
        SensorError: an unknown ``depth_kind``. ShapeError: as :func:`pixel_rows`, a depth
        of the wrong shape, or a depth that is not finite and > 0 (rows named).
    """
    if depth_kind not in DEPTH_KINDS:
        raise SensorError(f'depth_kind must be "z" or "range", got {depth_kind!r}')
    a = _uv_array(uv)
    single, n = a.ndim == 1, len(np.atleast_2d(a))
    z = _depths(depth, n, single, a.shape)
    a2 = np.atleast_2d(a).astype(np.float64, copy=False)
    _finite_rows(a2)
    bad = ~(z > 0.0) | ~np.isfinite(z)
    if bad.any():
        k = int(np.flatnonzero(bad)[0])
        along = "the optical z axis" if depth_kind == "z" else "the ray (range)"
        raise ShapeError(
            f"depth must be finite and > 0 along {along} ({rows_message(bad)}; "
            f"first: {float(z[k])!r})"
        )
    _check_in_image(a2, width, height)
    return a2, single, z


def _depths(depth: Any, n: int, single: bool, shape: tuple[int, ...]) -> np.ndarray:
    d = np.asarray(depth)
    check_real(d, "depth")
    if d.ndim == 0:
        return np.full(n, float(d))
    if d.shape == (n,) and not single:
        return d.astype(np.float64, copy=False)
    want = "a scalar" if single else f"a scalar or shape ({n},)"
    raise ShapeError(f"depth must be {want} for uv of shape {shape}, got {d.shape}")


def border_pixels(width: int, height: int, n: int) -> np.ndarray:
    """``n`` pixels per edge of ``[-0.5, width - 0.5] x [-0.5, height - 0.5]`` [px], shape
    (4 n, 2), clockwise in the image from the top-left corner (top, right, bottom, left).

    Raises:
        SensorError: ``n`` is not a positive integer.
    """
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 1:
        raise SensorError(f"border: n = {n!r} must be a positive integer (pixels per edge)")
    lo, w, h = -PIXEL_MARGIN_PX, width - PIXEL_MARGIN_PX, height - PIXEL_MARGIN_PX
    s = np.arange(n) / n
    return np.concatenate(
        [
            np.stack([lo + s * (w - lo), np.full(n, lo)], 1),
            np.stack([np.full(n, w), lo + s * (h - lo)], 1),
            np.stack([w - s * (w - lo), np.full(n, h)], 1),
            np.stack([np.full(n, lo), h - s * (h - lo)], 1),
        ]
    )
