"""Calibration checks: the camera matrix K, distortion coefficients D, rectification R and
projection P of ROS ``CameraInfo`` and OpenCV, each refused with a :class:`SensorError`
naming the field and the fix."""

from __future__ import annotations

import math
from types import SimpleNamespace
from typing import Any

import numpy as np

from kinechain.camera.lens_models import DISTORTION_MODELS
from kinechain.camera.pixels import real_list, real_number
from kinechain.checks import shown
from kinechain.constants import MAX_MAGNITUDE, ORTHOGONALITY_TOLERANCE
from kinechain.errors import SensorError, suggest

__all__ = [
    "CALIBRATION_MATRIX_TOLERANCE",
    "IDENTITY9",
    "MAX_IMAGE_SIZE_PX",
    "MAX_INTRINSIC_PX",
    "MIN_FOCAL_PX",
    "image_size",
    "known_model",
    "coefficients",
    "numbers",
    "camera_matrix",
    "calibration_matrix",
    "check_rotation",
    "check_projection",
    "intrinsic",
    "normalised_intrinsics",
]

#: Structural zeros of K and P, ``K[2, 2] = 1``, and ``P[:3, :3] = K`` are checked to
#: this relative tolerance [dimensionless, relative to max(fx, fy) for pixel entries].
CALIBRATION_MATRIX_TOLERANCE = 1e-9

#: The 3x3 identity, row-major: ROS's default rectification.
IDENTITY9 = (1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0)

#: Largest image width or height [px] (and camera_info binning or ROI field): ten times
#: the largest sensors made; beyond it a size is a unit or parsing mistake.
MAX_IMAGE_SIZE_PX = 10**6

#: Largest magnitude of ``fx``, ``fy``, ``cx``, ``cy``, ``skew`` and the entries of ``P``
#: [px]: a million times the largest image, far below float64's range, so projections of
#: points within the lens's field stay finite.
MAX_INTRINSIC_PX = 1e12

#: Smallest focal length [px]: a pixel in an image of MAX_IMAGE_SIZE_PX then lies within
#: 1e18 normalised units of the axis (no overflow in undistortion).
MIN_FOCAL_PX = 1e-6


def image_size(v: Any, width: Any, height: Any, which: str = "size") -> int:
    """One image dimension [px] as an int: a positive integer (or an integral float) of at
    most :data:`MAX_IMAGE_SIZE_PX`."""
    ok = isinstance(v, (int, np.integer)) and not isinstance(v, (bool, np.bool_))
    ok = ok or (isinstance(v, (float, np.floating)) and float(v).is_integer())
    if not ok or v <= 0:
        raise SensorError(
            f"camera intrinsics: image size {shown(width)}x{shown(height)} must be positive "
            "integers [px]"
        )
    if v > MAX_IMAGE_SIZE_PX:
        raise SensorError(
            f"camera intrinsics: image {which} = {shown(v)} is beyond MAX_IMAGE_SIZE_PX = "
            f"{MAX_IMAGE_SIZE_PX} [px]; give the image size in pixels"
        )
    return int(v)


def known_model(model: Any, where: str) -> None:
    if not isinstance(model, str) or model not in DISTORTION_MODELS:
        close = suggest(str(model), DISTORTION_MODELS)
        hint = f'; did you mean "{close[0]}"?' if close else "."
        raise SensorError(
            f"{where}: unknown distortion model {model!r}{hint} "
            f"Valid models: {', '.join(DISTORTION_MODELS)}"
        )


def coefficients(model: Any, coeffs: Any, where: str) -> tuple[float, ...]:
    known_model(model, "camera intrinsics: distortion_model")
    names = DISTORTION_MODELS[model]
    c = numbers(
        coeffs, f"camera intrinsics: {where}", "distortion coefficients", bound=MAX_MAGNITUDE
    )
    if c.size == 0:
        return (0.0,) * len(names)
    if c.size != len(names):
        raise SensorError(
            f"camera intrinsics: {where} has {c.size} coefficients; {model} takes "
            f"{len(names)} ({', '.join(names)}), or none for the pinhole"
        )
    return tuple(float(v) for v in c)


def numbers(
    v: Any, where: str, finite_what: str = "entries", bound: float = math.inf
) -> np.ndarray:
    """``v`` (None: empty) as a flat float64 array of finite real numbers of magnitude at
    most ``bound``; a :class:`SensorError` naming ``where`` for anything else (strings,
    complex numbers, booleans, ints beyond float64, ragged lists, NaN/inf)."""
    a = real_list(v, where)
    if not np.isfinite(a).all():
        raise SensorError(f"{where}: {finite_what} must be finite, got {a.tolist()}")
    if a.size and np.abs(a).max() > bound:
        name = "MAX_MAGNITUDE" if bound == MAX_MAGNITUDE else "MAX_INTRINSIC_PX"
        raise SensorError(
            f"{where}: {finite_what} must be at most {name} = {bound:g} in magnitude, got "
            f"{shown(a.tolist(), 120)}"
        )
    return a


def camera_matrix(k: np.ndarray, where: str) -> np.ndarray:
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


def calibration_matrix(cam: Any, what: str, m: Any, n: int) -> tuple[float, ...]:
    """``rectification`` (9) or ``projection`` (12) of ``cam`` checked, as a tuple."""
    where = f"camera intrinsics: {what}"
    a = numbers(m, where, bound=MAX_INTRINSIC_PX if n == 12 else math.inf)
    if a.size != n:
        raise SensorError(f"{where} must hold {n} numbers, got {a.size}")
    if n == 9:
        check_rotation(a, where)
    else:
        K = np.array([[cam.fx, cam.skew, cam.cx], [0, cam.fy, cam.cy], [0, 0, 1.0]])
        check_projection(a, K, cam.distortion, cam.rectification, where)
    return tuple(a.tolist())


def check_rotation(r: np.ndarray, where: str) -> None:
    R = r.reshape(3, 3)
    err = float(np.linalg.norm(R.T @ R - np.eye(3)))
    if err > ORTHOGONALITY_TOLERANCE or np.linalg.det(R) <= 0:
        raise SensorError(
            f"{where} is not a rotation (||R^T R - I|| = {err:.3g}, det = {np.linalg.det(R):.3g})"
        )


def check_projection(p: np.ndarray, K: np.ndarray, d: Any, r: Any, where: str) -> None:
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
    r_is_identity = r is None or np.allclose(np.ravel(r), IDENTITY9, rtol=0, atol=tol)
    if r_is_identity and not np.any(d) and np.abs(P[:, :3] - K).max() > tol * scale:
        raise SensorError(
            f"{where}: P[:3, :3] = {P[:, :3].tolist()} contradicts K = {K.tolist()}; with zero "
            "distortion and identity rectification the raw image is the rectified one, so "
            "they must be equal"
        )


_SCALARS = ("fx", "fy", "cx", "cy", "skew")


def intrinsic(k: str, v: Any) -> float:
    """One of ``fx, fy, cx, cy, skew`` [px] as a float: a real number, finite, of magnitude
    at most :data:`MAX_INTRINSIC_PX`, and at least :data:`MIN_FOCAL_PX` for ``fx``, ``fy``."""
    x = real_number(v, f"camera intrinsics: {k}", SensorError)
    where = f"camera intrinsics: {k} = {shown(v)}"
    focal = k in ("fx", "fy")
    if not math.isfinite(x) or (focal and x <= 0):
        raise SensorError(f"{where} must be finite (and > 0 for focal lengths)")
    if abs(x) > MAX_INTRINSIC_PX or (focal and x < MIN_FOCAL_PX):
        span = f"from MIN_FOCAL_PX = {MIN_FOCAL_PX:g} to " if focal else "at most "
        raise SensorError(
            f"{where} must be {span}MAX_INTRINSIC_PX = {MAX_INTRINSIC_PX:g} [px] in magnitude; "
            "give intrinsics in pixels"
        )
    return x


def normalised_intrinsics(cam: Any) -> dict[str, Any]:
    """The fields of a ``CameraIntrinsics`` validated and normalised: floats, int image
    size, the model's full coefficient tuple, checked ``rectification`` and ``projection``
    (given defaults become ``None``, so equal cameras compare equal).

    Raises:
        SensorError: naming the field (see ``CameraIntrinsics``).
    """
    f: dict[str, Any] = {k: intrinsic(k, getattr(cam, k)) for k in _SCALARS}
    for k in ("width", "height"):
        f[k] = image_size(getattr(cam, k), cam.width, cam.height, k)
    f["distortion"] = coefficients(cam.distortion_model, cam.distortion, "distortion")
    f["distortion_model"] = cam.distortion_model
    f["rectification"] = f["projection"] = None
    view = SimpleNamespace(**f)
    for k, n in (("rectification", 9), ("projection", 12)):
        m = getattr(cam, k)
        if m is not None:
            f[k] = calibration_matrix(view, k, m, n)
            setattr(view, k, f[k])
    if f["rectification"] == IDENTITY9:
        f["rectification"] = None
    default_p = (f["fx"], f["skew"], f["cx"], 0.0, 0.0, f["fy"], f["cy"], 0.0, 0, 0, 1, 0)
    if f["projection"] == default_p:
        f["projection"] = None
    return f
