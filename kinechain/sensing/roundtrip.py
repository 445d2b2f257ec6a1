"""The resolve kernels: detections through ``T_target_sensor`` and back, with the round-trip
error (the source document's epsilon) over every point, and its gate.

    epsilon = max_i || T^-1 (T p_i) - p_i ||_2   [m]

``epsilon <= ROUND_TRIP_TOLERANCE_M`` marks a result trusted; above it
:class:`~kinechain.errors.UntrustedTransformError` is raised unless ``allow_untrusted``.
"""

from __future__ import annotations

import math
from typing import Any, NamedTuple

import numpy as np

from kinechain.camera.arrays import readonly, rows_message
from kinechain.checks import real_array
from kinechain.constants import ROUND_TRIP_TOLERANCE_M, UNIT_SCALE_M
from kinechain.errors import ShapeError, UnitMismatchError, UntrustedTransformError

__all__ = ["RoundTrip", "unit_scale", "as_detections", "apply_one", "apply_many", "gate"]

#: Rows per block of the resolve kernel: small enough that the round-trip scratch
#: stays in cache, large enough that the per-block Python overhead is negligible.
BLOCK_ROWS = 8192


class RoundTrip(NamedTuple):
    """A kernel's result: the points [m] (N, 3), the largest squared round-trip error
    [m^2], its row, and whether any result or round trip was not finite."""

    out: np.ndarray
    eps2: float
    row: int
    nonfinite: bool


def unit_scale(unit: Any) -> float:
    """Metres per ``unit``; :class:`UnitMismatchError` listing the valid units otherwise."""
    if not isinstance(unit, str) or unit not in UNIT_SCALE_M:
        raise UnitMismatchError(
            f"Unknown length unit {unit!r} for detections; valid units: {sorted(UNIT_SCALE_M)} "
            '(state the unit the sensor reports, e.g. unit="mm" for a depth camera)'
        )
    return float(UNIT_SCALE_M[unit])


def as_detections(points: Any) -> np.ndarray:
    """Validated dtype and shape, as float64 (N, 3); finiteness is checked after the pass."""
    p = real_array(points, "detections")
    if p.shape[-1:] != (3,) or p.ndim not in (1, 2):
        raise ShapeError(f"detections must have shape (3,) or (N, 3), got {p.shape}")
    return np.atleast_2d(p).astype(np.float64, copy=False)


def _fold(
    q: np.ndarray, s: int, best: float, best_row: int, nonfinite: bool
) -> tuple[float, int, bool]:
    """Fold a block's squared round-trip errors ``q`` [m^2] (its first row is row ``s``)
    into the running ``(largest finite error, its row, any non-finite)``."""
    i = int(q.argmax())
    v = float(q[i])
    if not math.isfinite(v):
        return best, best_row, True
    if v > best:
        return v, s + i, nonfinite
    return best, best_row, nonfinite


def apply_one(M: np.ndarray, p: np.ndarray, scale: float) -> RoundTrip:
    """``out = (scale p) R^T + t`` and the round trip through the inverse transform.

    Returns ``(out [m], max squared round-trip error [m^2], its row, any non-finite)``.
    Blocked so that the round-trip scratch stays in cache; the inverse is the
    closed form ``(R^T, -R^T t)`` of :meth:`Transform.inverse`, really applied to
    the result. The translation add runs on the flat block against a tiled
    translation (numpy's (N, 3) + (3,) broadcast is several times slower).
    """
    n = len(p)
    out = np.empty((n, 3))
    if n == 0:
        return RoundTrip(out, 0.0, -1, False)
    R = M[:3, :3]
    t = M[:3, 3]
    RT = np.ascontiguousarray(R.T)  # forward: p @ R^T
    Rinv = R.T
    tinv = -(Rinv @ t)
    RinvT = np.ascontiguousarray(Rinv.T)  # inverse: out @ Rinv^T
    C = min(BLOCK_ROWS, n)
    t_tiled = np.tile(t, C)
    tinv_tiled = np.tile(tinv, C)
    back = np.empty((C, 3))
    pm_buf = np.empty((C, 3)) if scale != 1.0 else None
    sq = np.empty(C)
    ones = np.ones(3)
    best, best_row, nonfinite = 0.0, 0, False
    for s in range(0, n, C):
        e = min(s + C, n)
        m = e - s
        pm = p[s:e]
        if pm_buf is not None:
            pm = np.multiply(pm, scale, out=pm_buf[:m])
        oc = out[s:e]
        np.matmul(pm, RT, out=oc)
        of = oc.reshape(-1)  # a view: out is C-contiguous
        of += t_tiled[: 3 * m]
        bc = back[:m]
        np.matmul(oc, RinvT, out=bc)
        bf = bc.reshape(-1)
        bf += tinv_tiled[: 3 * m]
        bc -= pm
        np.multiply(bf, bf, out=bf)
        q = np.matmul(bc, ones, out=sq[:m])
        best, best_row, nonfinite = _fold(q, s, best, best_row, nonfinite)
    return RoundTrip(out, best, best_row, nonfinite)


def apply_many(Ms: np.ndarray, index: np.ndarray, p: np.ndarray, scale: float) -> RoundTrip:
    """Like :func:`apply_one` with a transform per row: ``Ms[index[i]]`` for row ``i``."""
    n = len(p)
    out = np.empty((n, 3))
    if n == 0:
        return RoundTrip(out, 0.0, -1, False)
    # contiguous copies: np.take on a strided view copies the whole array per call
    R = np.ascontiguousarray(Ms[:, :3, :3])
    t = np.ascontiguousarray(Ms[:, :3, 3])
    Rinv = np.ascontiguousarray(np.swapaxes(R, 1, 2))
    tinv = -np.matmul(Rinv, t[:, :, None])[:, :, 0]
    C = min(BLOCK_ROWS, n)
    best, best_row, nonfinite = 0.0, 0, False
    for s in range(0, n, C):
        e = min(s + C, n)
        k = index[s:e]
        pm = p[s:e] * scale if scale != 1.0 else p[s:e]
        oc = out[s:e]
        oc[...] = np.matmul(np.take(R, k, axis=0), pm[:, :, None])[:, :, 0]
        oc += np.take(t, k, axis=0)
        bc = np.matmul(np.take(Rinv, k, axis=0), oc[:, :, None])[:, :, 0]
        bc += np.take(tinv, k, axis=0)
        bc -= pm
        q = np.einsum("ni,ni->n", bc, bc)
        best, best_row, nonfinite = _fold(q, s, best, best_row, nonfinite)
    return RoundTrip(out, best, best_row, nonfinite)


def gate(
    p: np.ndarray, single: bool, rt: RoundTrip, where: tuple[str, str], allow_untrusted: bool
) -> tuple[np.ndarray, float, int, bool]:
    """``(points [m] read-only, epsilon [m], worst row, trusted)`` of a kernel's result.

    Args:
        p: the detections as given (N, 3), in their unit; ``single``: one point (3,) given.
        where: ``(target, sensor)`` for the message.

    Raises:
        ShapeError: NaN/inf detections (rows named). UntrustedTransformError: epsilon above
        ``ROUND_TRIP_TOLERANCE_M`` (or not finite: overflow) without ``allow_untrusted``.
    """
    target, sensor = where
    row = rt.row
    if rt.nonfinite:
        bad = ~np.isfinite(p).all(axis=1)
        if bad.any():
            raise ShapeError(f"detections contain NaN or inf ({rows_message(bad)})")
        bad = ~np.isfinite(rt.out).all(axis=1)
        row = int(np.flatnonzero(bad)[0]) if bad.any() else row
        eps = math.inf  # finite input, non-finite result or round trip: overflow
    else:
        eps = math.sqrt(rt.eps2)
    trusted = eps <= ROUND_TRIP_TOLERANCE_M
    if not trusted and not allow_untrusted:
        far = float(np.abs(p[row]).max()) if 0 <= row < len(p) else math.nan
        raise UntrustedTransformError(
            f"round-trip error epsilon = {eps:.3e} m exceeds ROUND_TRIP_TOLERANCE_M = "
            f"{ROUND_TRIP_TOLERANCE_M:g} m resolving {len(p)} point(s) from {sensor} into "
            f"{target} (worst row {row}, |coordinate| up to {far:.3g} in the input unit): "
            "the transform and its inverse no longer agree on these points (a drifted "
            "rotation block, or points beyond float64's resolution); do not pass them to a "
            "controller. Pass allow_untrusted=True to get the result with trusted=False",
            eps,
        )
    return readonly(rt.out[0] if single else rt.out), eps, row, trusted
