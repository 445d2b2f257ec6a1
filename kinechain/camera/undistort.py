"""Undistortion: pixels back to normalised image coordinates, to convergence.

Damped Newton on ``project(x, y) = (u, v)``, per pixel, until the pixel residual is within
:data:`UNDISTORT_TOLERANCE_PX`, for ``plumb_bob`` and ``rational_polynomial``; bracketed
Newton in the angle off axis for ``equidistant`` (as ``cv2.fisheye``). A numba kernel (the
lens formulas of :data:`COMPILED_MODELS` compiled, cached on disk, GIL released) and the
numpy solver take the same steps (tests check both); the numpy solver serves any other
:class:`~kinechain.camera.lens.LensModel` from its formula alone.

Pixels ``(u, v)`` [px] map through ``lin = (fx, skew, fy, cx, cy)`` [px]:
``u = fx xd + skew yd + cx``, ``v = fy yd + cy``.
"""

from __future__ import annotations

import math
import threading
from typing import Any

import numpy as np

import kinechain.compiling as compiling
from kinechain.camera.arrays import frozen
from kinechain.camera.camera_results import Undistortion
from kinechain.camera.lens import LensModel
from kinechain.camera.lens_brown_conrady import brown_conrady_map
from kinechain.camera.lens_equidistant import equidistant_map
from kinechain.camera.pixels import real_array
from kinechain.errors import SensorError, ShapeError

__all__ = [
    "COMPILED_MODELS",
    "solve",
    "undistort_rows",
    "pixel_jacobian",
    "UNDISTORT_TOLERANCE_PX",
    "UNDISTORT_MAX_ITERATIONS",
    "UNDISTORT_MAX_HALVINGS",
]

#: A pixel's undistortion has converged when its round trip (undistort, distort,
#: back to pixels) is within this of the input [px].
UNDISTORT_TOLERANCE_PX = 1e-9

#: The lens models with a branch in the compiled kernel, by ``LensModel.kernel_id``; any
#: other model is undistorted by the numpy solver (the same steps on its formula).
COMPILED_MODELS = ("BrownConrady", "Equidistant")

#: Newton steps after which a pixel that has not converged is flagged [count].
UNDISTORT_MAX_ITERATIONS = 50

#: Step halvings of the line search in one Newton step before a pixel is flagged [count].
UNDISTORT_MAX_HALVINGS = 40


# Damped Newton on project(x, y) = (u, v), per pixel, until the pixel residual is within
# UNDISTORT_TOLERANCE_PX. It starts from the pinhole inverse (pulled radially to half the
# field radius, or to the optical axis, when that start is outside the field); a step is
# halved until it stays inside the field, keeps the Jacobian's determinant positive and
# lowers the residual. A pixel whose step cannot do so, or that has not converged after
# UNDISTORT_MAX_ITERATIONS steps, lies beyond the field: it is flagged. The numba kernel
# and the numpy fallback take the same steps (tests check both).


def undistort_rows(lens: LensModel, lin: np.ndarray, a2: np.ndarray) -> Undistortion:
    """Validated pixels ``a2`` (N, 2) [px] undistorted through ``lens`` and
    ``lin = (fx, skew, fy, cx, cy)`` [px]; the pinhole (all-zero coefficients) in closed form.

    Raises:
        SensorError: ``lens`` is not a :class:`LensModel`. ShapeError: pixels that are not
        real and finite of shape (N, 2), or a ``lin`` that is not 5 finite numbers with
        ``fx, fy > 0``.
    """
    lin = _checked_lin(lens, lin)
    a2 = real_array(a2, "undistort_rows: pixels")
    if a2.ndim != 2 or a2.shape[1:] != (2,) or not np.isfinite(a2).all():
        raise ShapeError(f"undistort_rows: pixels must have shape (N, 2), finite, got {a2.shape}")
    u, v = a2[:, 0].copy(), a2[:, 1].copy()  # contiguous, writable: one kernel signature
    fx, s, fy, cx, cy = (float(c) for c in lin)
    if lens.is_identity:
        y = (v - cy) / fy
        x = (u - cx - s * y) / fx
        its = np.zeros(len(a2), np.int64)
        res = np.hypot(fx * x + s * y + cx - u, fy * y + cy - v)
        conv = res <= UNDISTORT_TOLERANCE_PX
    else:
        x, y, its, res, conv = solve(lens, u, v, lin)
    xy = np.stack([x, y], axis=1)
    return Undistortion(frozen(xy), frozen(conv), frozen(res), frozen(its))


def pixel_jacobian(lens: LensModel, k: Any, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """``d(u, v) / d(x, y)`` (N, 2, 2) [px] = ``[[fx, skew], [0, fy]] @ d(xd, yd)/d(x, y)``
    at normalised ``(x, y)`` (N,), with ``k = (fx, skew, fy)`` [px]."""
    fx, s, fy = k
    j00, j01, j10, j11 = lens.distort(x, y)[2:]
    M = np.empty((len(x), 2, 2))
    M[:, 0, 0] = fx * j00 + s * j10
    M[:, 0, 1] = fx * j01 + s * j11
    M[:, 1, 0] = fy * j10
    M[:, 1, 1] = fy * j11
    return M


def _checked_lin(lens: Any, lin: Any) -> np.ndarray:
    if not isinstance(lens, LensModel):
        raise SensorError(f"lens must be a LensModel (BrownConrady, Equidistant), got {lens!r}")
    a = real_array(lin, "lin (fx, skew, fy, cx, cy)")
    if a.shape != (5,) or not np.isfinite(a).all() or not (a[0] > 0 and a[2] > 0):
        raise ShapeError(
            f"lin (fx, skew, fy, cx, cy) = {a.tolist()} must be 5 finite numbers [px] with "
            "fx, fy > 0"
        )
    return a


def solve(lens: LensModel, u: np.ndarray, v: np.ndarray, lin: np.ndarray):
    """Normalised ``x, y`` (N,), Newton steps (N,), the round trip ``|project(x, y) - uv|``
    [px] (N,) and whether it converged (N,), for pixels ``(u, v)`` (N,) [px]; ``lin`` is
    ``(fx, skew, fy, cx, cy)``. Raises as :func:`undistort_rows`."""
    lin = _checked_lin(lens, lin)
    u, v = (np.array(real_array(a, "solve: u, v"), copy=True) for a in (u, v))
    if u.ndim != 1 or u.shape != v.shape or not (np.isfinite(u).all() and np.isfinite(v).all()):
        raise ShapeError(f"solve: u {u.shape} and v {v.shape} must be finite, of shape (N,)")
    kernel = _numba_kernel() if 0 <= lens.kernel_id < len(COMPILED_MODELS) else None
    n = len(u)
    theta_max = getattr(lens, "theta_max", 0.0)
    if kernel is None:
        return _solve_without_kernel(lens, u, v, lin)
    x, y, res = np.empty(n), np.empty(n), np.empty(n)
    its, conv = np.empty(n, np.int64), np.empty(n, np.bool_)
    r2max = lens.field_radius**2
    args = (lens.kernel_id, lens.c, r2max, theta_max, u, v, lin, _SOLVER, x, y, its, res, conv)
    if not _kernel_ready(kernel, args):  # being built in the background: numpy serves
        return _solve_without_kernel(lens, u, v, lin)
    kernel(*args)
    return x, y, its, res, conv


def _solve_without_kernel(lens: LensModel, u: np.ndarray, v: np.ndarray, lin: np.ndarray):
    """:func:`solve` on the numpy solver: the same steps as the kernel."""
    fallback = _theta_numpy if lens.angle_solver else _solve_numpy
    x, y, its = fallback(lens, u, v, lin)
    E = _state_np(lens, x, y, u, v, lin)
    return x, y, its, np.hypot(E[_EU], E[_EV]), E[_RES] <= UNDISTORT_TOLERANCE_PX


def _kernel_ready(kernel: Any, args: tuple) -> bool:
    """Whether the compiled solver may run now (loaded, cached, or compiled now by the
    compile policy, :func:`kinechain.compiling.ready`)."""
    if _NUMBA.get("ready"):
        return True
    ready = compiling.ready(__name__, (kernel,), lambda: [tuple(map(kernel.typeof_pyval, args))])
    _NUMBA["ready"] = ready  # once True (loaded, or compiled by this call), never asked again
    return ready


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
            brown = jit(brown_conrady_map)
            fisheye = jit(equidistant_map)

            def dispatch(kind, x, y, c):
                return brown(x, y, c) if kind == 0 else fisheye(x, y, c)

            _distort_nb = jit(dispatch)
            _step_nb = jit(_state)
            _newton_nb = jit(_newton_pixel)
            _theta_nb = jit(_theta_pixel)
            _NUMBA["kernel"] = jit(_solve_kernel)
            compiling.register(__name__, "camera undistortion (undistort, back_project)", "4-8")
            compiling.install()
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
