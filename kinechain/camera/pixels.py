"""Pixel and depth input of the camera model, validated: shapes, real dtypes, finite values,
pixels inside the image rectangle, positive depths; messages name the rows and say what is
not a real number (:func:`kinechain.checks.not_real`)."""

from __future__ import annotations

from typing import Any

import numpy as np

import kinechain.checks as checks
from kinechain.camera.arrays import rows_message
from kinechain.checks import not_real, real_floats, real_scalar, shown
from kinechain.constants import MAX_MAGNITUDE
from kinechain.errors import SensorError, ShapeError

__all__ = [
    "REAL_NUMBERS_HINT",
    "PIXEL_MARGIN_PX",
    "DEPTH_KINDS",
    "MAX_BORDER_POINTS",
    "check_depth_kind",
    "real_array",
    "real_number",
    "real_list",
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

#: Most points :meth:`~kinechain.camera.cameras.CameraIntrinsics.border` returns
#: (4 per pixel along an edge) [count]: each is undistorted, so more would take minutes.
MAX_BORDER_POINTS = 10**6


#: The fix named by a message about numbers that are not real.
REAL_NUMBERS_HINT = "give real ints or floats (a string is never parsed as a number)"


def real_array(values: Any, what: str) -> np.ndarray:
    """``values`` as float64; a real ndarray is not copied. A :class:`ShapeError` naming
    ``what`` for what :func:`~kinechain.checks.real_floats` refuses: strings, complex
    numbers, booleans (also inside a list), objects such as ints beyond float64, ragged
    lists."""
    try:
        return checks.real_array(values, what).astype(np.float64, copy=False)
    except ShapeError:
        raise ShapeError(
            f"{what} must be real numbers, got {shown(values)}, which holds "
            f"{not_real(values)}; {REAL_NUMBERS_HINT}"
        ) from None


def real_list(values: Any, what: str, error: type[Exception] = SensorError) -> np.ndarray:
    """``values`` (None: empty) as a flat new float64 array; ``error`` naming ``what`` for
    what :func:`~kinechain.checks.real_floats` refuses. Finiteness is the caller's."""
    try:
        return real_floats([] if values is None else values, what, error).ravel()
    except error:
        raise error(
            f"{what} must be a list of numbers, got {shown(values)}, which holds "
            f"{not_real(values)}; {REAL_NUMBERS_HINT}"
        ) from None


def real_number(value: Any, what: str, error: type[Exception] = ShapeError) -> float:
    """One real number as a float; ``error`` naming ``what`` for anything else (a string,
    a complex number, True/False, None, an int beyond float64, a list)."""
    try:
        return real_scalar(value, what, error)
    except error:
        raise error(
            f"{what} = {shown(value)} must be one real number, not {not_real(value)}; "
            f"{REAL_NUMBERS_HINT}"
        ) from None


def check_depth_kind(depth_kind: Any) -> None:
    """:class:`SensorError` unless ``depth_kind`` is one of :data:`DEPTH_KINDS`."""
    if not isinstance(depth_kind, str) or depth_kind not in DEPTH_KINDS:
        raise SensorError(f'depth_kind must be "z" or "range", got {depth_kind!r}')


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
    a = real_array(uv, "pixel coordinates uv")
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
    a2 = np.atleast_2d(a)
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
    check_depth_kind(depth_kind)
    a = _uv_array(uv)
    single, n = a.ndim == 1, len(np.atleast_2d(a))
    z = _depths(depth, n, single, a.shape)
    a2 = np.atleast_2d(a)
    _finite_rows(a2)
    along = "the optical z axis" if depth_kind == "z" else "the ray (range)"
    bad = ~(z > 0.0) | ~np.isfinite(z)
    if bad.any():
        k = int(np.flatnonzero(bad)[0])
        raise ShapeError(
            f"depth must be finite and > 0 along {along} ({rows_message(bad)}; "
            f"first: {float(z[k])!r})"
        )
    far = z > MAX_MAGNITUDE
    if far.any():
        raise ShapeError(
            f"depth = {float(z[far][0]):g} is beyond MAX_MAGNITUDE = {MAX_MAGNITUDE:g} along "
            f"{along} ({rows_message(far)}); back-projected points would overflow"
        )
    _check_in_image(a2, width, height)
    return a2, single, z


def _depths(depth: Any, n: int, single: bool, shape: tuple[int, ...]) -> np.ndarray:
    d = real_array(depth, "depth")
    if d.ndim == 0:
        return np.full(n, float(d))
    if d.shape == (n,) and not single:
        return d
    want = "a scalar" if single else f"a scalar or shape ({n},)"
    raise ShapeError(f"depth must be {want} for uv of shape {shape}, got {d.shape}")


def border_pixels(width: int, height: int, n: int) -> np.ndarray:
    """``n`` pixels per edge of ``[-0.5, width - 0.5] x [-0.5, height - 0.5]`` [px], shape
    (4 n, 2), clockwise in the image from the top-left corner (top, right, bottom, left).

    Raises:
        SensorError: ``n`` is not a positive integer, or ``4 n`` is more than
        :data:`MAX_BORDER_POINTS`.
    """
    if isinstance(n, (bool, np.bool_)) or not isinstance(n, (int, np.integer)) or n < 1:
        raise SensorError(f"border: n = {n!r} must be a positive integer (pixels per edge)")
    if 4 * n > MAX_BORDER_POINTS:
        raise SensorError(
            f"border: n = {shown(n)} pixels per edge: its 4 n points are more than "
            f"MAX_BORDER_POINTS = {MAX_BORDER_POINTS}; ask for at most "
            f"{MAX_BORDER_POINTS // 4} per edge"
        )
    n = int(n)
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
