"""The compiled backend of :func:`kinechain.batch.jacobian.jacobian_batch` (numba).

Per chunk of :data:`~kinechain.batch.kernel_math.CHUNK` configurations, the chunk kernel of
:mod:`kinechain.batch.kernels` (:data:`~kinechain.batch.kernels.chunk_poses`, called with no
output frames) leaves every slot's pose in the struct-of-arrays scratch ``S``. Then, for
each joint between the base and the frame (the plan's chain, driven joints only), one loop
over the chunk adds the joint's geometric column, times its mimic multiplier, to the column
of its (ultimate) leader, in a struct-of-arrays Jacobian scratch ``JS`` (entry e of the
6 x dof Jacobian of configuration i at ``JS[e * CHUNK + i]``):

* revolute (angle rate): ``(a x (p - o), a)`` with ``a = R_j k`` the joint axis and
  ``o = t_j`` the joint origin, in the base frame, and ``p`` the frame's origin;
* prismatic: ``(a, 0)``.

Rows are ``(vx, vy, vz, wx, wy, wz)``: the velocity of the frame's origin and the angular
velocity, in the base frame (Pinocchio's ``LOCAL_WORLD_ALIGNED``); with an expression frame
E both halves are rotated by ``R_E^T`` (E = the frame itself: ``LOCAL``). Finally each
configuration's 6 x dof block is copied, contiguous, into ``out`` (without a rotation, in
4x4 blocks transposed in vector registers: :func:`~kinechain.batch.kernel_math.store4x4`).
"""

from __future__ import annotations

from collections.abc import Callable

import numba
import numpy as np
from numba import njit, prange

import kinechain.batch.notice as notice
import kinechain.compiling as compiling
from kinechain.batch.kernel_math import CHUNK, CS_LEN, FLAGS, store4x4
from kinechain.batch.kernels import PARALLEL_MIN, chunk_poses, first_bad_value, scratch
from kinechain.batch.threads import parallel_region

__all__ = ["jacobian_numba", "ready"]

#: Whether the parallel kernel was asked for, for the calls :func:`ready` found ready.
_READY: set[bool] = set()

notice.install()


@njit(inline="always", **FLAGS)
def _frame_pose_entry(S, b, i, fM, e):  # fmt: skip
    """Entry e (row-major 3x4) of (slot pose at base b) @ fM for configuration i."""
    r, m = e // 4, e % 4
    v = (
        S[b + (4 * r) * CHUNK + i] * fM[m]
        + S[b + (4 * r + 1) * CHUNK + i] * fM[4 + m]
        + S[b + (4 * r + 2) * CHUNK + i] * fM[8 + m]
    )
    if m == 3:
        v += S[b + (4 * r + 3) * CHUNK + i]
    return v


@njit(**FLAGS)
def _axis(n, S, b, kx, ky, kz, ka, AX):  # fmt: skip
    """The joint axis R_j k in the base frame over the chunk into AX (3 CHUNK): column
    ``ka`` of R_j for an axis-aligned joint (ka = 0, 1, 2), else the product."""
    if ka >= 0:
        for r in range(3):
            for i in range(n):
                AX[r * CHUNK + i] = S[b + (4 * r + ka) * CHUNK + i]
        return
    for r in range(3):
        for i in range(n):
            AX[r * CHUNK + i] = (
                S[b + 4 * r * CHUNK + i] * kx
                + S[b + (4 * r + 1) * CHUNK + i] * ky
                + S[b + (4 * r + 2) * CHUNK + i] * kz
            )


@njit(**FLAGS)
def _columns(n, S, nj, dof, jslot, jrev, jcol, jmul, jaxis, axis, fslot, fM, JS, PF, AX):  # fmt: skip
    """Accumulate every chain joint's column into JS (6 dof CHUNK) for n configurations;
    PF (3 CHUNK) receives the frame origin, AX (3 CHUNK) each joint's axis in turn."""
    B = 12 * CHUNK
    fb = B * (nj if fslot < 0 else fslot)
    for r in range(3):
        for i in range(n):
            PF[r * CHUNK + i] = _frame_pose_entry(S, fb, i, fM, 4 * r + 3)
    JS[: 6 * dof * CHUNK] = 0.0
    for q in range(jslot.shape[0]):
        j = jslot[q]
        b = B * j
        _axis(n, S, b, axis[3 * j], axis[3 * j + 1], axis[3 * j + 2], jaxis[q], AX)
        mu = jmul[q]
        c = jcol[q]
        if jrev[q]:  # (a x (p - o), a)
            for i in range(n):
                ax, ay, az = AX[i], AX[CHUNK + i], AX[2 * CHUNK + i]
                dx = PF[i] - S[b + 3 * CHUNK + i]
                dy = PF[CHUNK + i] - S[b + 7 * CHUNK + i]
                dz = PF[2 * CHUNK + i] - S[b + 11 * CHUNK + i]
                JS[c * CHUNK + i] += mu * (ay * dz - az * dy)
                JS[(dof + c) * CHUNK + i] += mu * (az * dx - ax * dz)
                JS[(2 * dof + c) * CHUNK + i] += mu * (ax * dy - ay * dx)
                JS[(3 * dof + c) * CHUNK + i] += mu * ax
                JS[(4 * dof + c) * CHUNK + i] += mu * ay
                JS[(5 * dof + c) * CHUNK + i] += mu * az
        else:  # (a, 0)
            for r in range(3):
                for i in range(n):
                    JS[(r * dof + c) * CHUNK + i] += mu * AX[r * CHUNK + i]


@njit(**FLAGS)
def _rotate_and_store(i0, n, S, nj, dof, eslot, eM, JS, out):  # fmt: skip
    """out[i0 + i] = blockdiag(R_E^T, R_E^T) @ J_i (R_E = I when eslot < -1)."""
    B = 12 * CHUNK
    w = 6 * dof
    if eslot < -1:  # four configurations by four entries, transposed in vector registers
        n4 = n - n % 4
        w4 = w - w % 4
        for i in range(0, n4, 4):
            o = (i0 + i) * w
            for e in range(0, w4, 4):
                store4x4(JS, e * CHUNK + i, CHUNK, out, o + e, w)
            for k in range(4):
                for e in range(w4, w):
                    out[o + k * w + e] = JS[e * CHUNK + i + k]
        for i in range(n4, n):
            for e in range(w):
                out[(i0 + i) * w + e] = JS[e * CHUNK + i]
        return
    eb = B * (nj if eslot < 0 else eslot)
    R = np.empty(9)
    for i in range(n):
        for r in range(3):
            for m in range(3):
                R[3 * r + m] = _frame_pose_entry(S, eb, i, eM, 4 * r + m)
        for h in range(2):
            for c in range(dof):
                x = JS[((3 * h) * dof + c) * CHUNK + i]
                y = JS[((3 * h + 1) * dof + c) * CHUNK + i]
                z = JS[((3 * h + 2) * dof + c) * CHUNK + i]
                for m in range(3):  # (R^T v)_m = sum_r R[r, m] v_r
                    out[(i0 + i) * w + (3 * h + m) * dof + c] = (
                        R[m] * x + R[3 + m] * y + R[6 + m] * z
                    )


@njit(**FLAGS)
def _jac_chunk(i0, n, Q, dof, base, has_base, kind, parent, M, axis, col, mul, off, check,
               thr, slow_trig, jslot, jrev, jcol, jmul, jaxis, fslot, fM, eslot, eM, out,
               S, CS, X, JS, PF, AX):  # fmt: skip
    none_i = np.zeros(0, np.int64)  # no output frames: the chunk kernel only fills S
    none_f = np.zeros(0)
    none_b = np.zeros(0, np.bool_)
    chunk_poses(i0, n, Q, dof, base, has_base, kind, parent, M, axis, col, mul, off, check,
                none_i, none_f, none_b, none_b, thr, slow_trig, none_f, S, CS, X)  # fmt: skip
    nj = kind.shape[0]
    _columns(n, S, nj, dof, jslot, jrev, jcol, jmul, jaxis, axis, fslot, fM, JS, PF, AX)
    _rotate_and_store(i0, n, S, nj, dof, eslot, eM, JS, out)


@njit(**FLAGS)
def _jac_serial(N, Q, dof, base, has_base, kind, parent, M, axis, col, mul, off, check,
                thr, slow_trig, jslot, jrev, jcol, jmul, jaxis, fslot, fM, eslot, eM, out):  # fmt: skip
    S = scratch(kind.shape[0])
    CS = np.empty(CS_LEN)
    X = np.empty(12)
    JS = np.empty(6 * dof * CHUNK)
    PF = np.empty(3 * CHUNK)
    AX = np.empty(3 * CHUNK)
    for i0 in range(0, N, CHUNK):
        _jac_chunk(i0, min(CHUNK, N - i0), Q, dof, base, has_base, kind, parent, M, axis, col,
                   mul, off, check, thr, slow_trig, jslot, jrev, jcol, jmul, jaxis, fslot, fM,
                   eslot, eM, out, S, CS, X, JS, PF, AX)  # fmt: skip


@njit(parallel=True, **FLAGS)
def _jac_parallel(N, Q, dof, base, has_base, kind, parent, M, axis, col, mul, off, check,
                  thr, slow_trig, jslot, jrev, jcol, jmul, jaxis, fslot, fM, eslot, eM, out,
                  threads):  # fmt: skip
    """:func:`_jac_serial`'s work on ``threads`` threads (read by the caller, as in
    :func:`kinechain.batch.kernels.fk_numba`)."""
    nchunks = (N + CHUNK - 1) // CHUNK
    parts = max(1, min(threads, nchunks))
    for p in prange(parts):  # one scratch per thread, reused over its run of chunks
        S = scratch(kind.shape[0])
        CS = np.empty(CS_LEN)
        X = np.empty(12)
        JS = np.empty(6 * dof * CHUNK)
        PF = np.empty(3 * CHUNK)
        AX = np.empty(3 * CHUNK)
        for b in range(p * nchunks // parts, (p + 1) * nchunks // parts):
            i0 = b * CHUNK
            _jac_chunk(i0, min(CHUNK, N - i0), Q, dof, base, has_base, kind, parent, M, axis,
                       col, mul, off, check, thr, slow_trig, jslot, jrev, jcol, jmul, jaxis,
                       fslot, fM, eslot, eM, out, S, CS, X, JS, PF, AX)  # fmt: skip


def jacobian_numba(args: tuple, N: int, parallel_min: int) -> None:
    """Run the Jacobian kernel on ``args`` (see :func:`kinechain.batch.jacobian`), in
    parallel over chunks when ``N >= parallel_min`` and the parallel region is free."""
    if N >= parallel_min:
        with parallel_region() as parallel:
            if parallel:
                _jac_parallel(*args, numba.get_num_threads())
                return
    _jac_serial(*args)


def ready(n: int, args: Callable[[], tuple[tuple, tuple]]) -> bool:
    """Whether :func:`jacobian_numba` of ``n`` rows (and the value scan
    :func:`~kinechain.batch.kernels.first_bad_value`) runs compiled now; ``args()`` gives
    arguments of the types of a call's (the scan's, the kernel's), read only while a kernel
    is not loaded. See :func:`kinechain.compiling.ready`; else the numpy path serves."""
    parallel = n >= PARALLEL_MIN
    if parallel in _READY:
        return True
    kernels = (first_bad_value, _jac_serial, _jac_parallel)[: 3 if parallel else 2]

    def types() -> list[tuple]:
        scan_args, kernel_args = args()
        chunked = tuple(_jac_serial.typeof_pyval(a) for a in kernel_args)
        scan = tuple(first_bad_value.typeof_pyval(a) for a in scan_args)
        return [scan, chunked, (*chunked, _jac_serial.typeof_pyval(1))]

    if not compiling.ready(__name__, kernels, types):
        return False
    _READY.add(parallel)  # loaded, or compiled by this call: later calls need not look
    return True
