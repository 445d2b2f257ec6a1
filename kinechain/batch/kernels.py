"""The compiled backend of :func:`kinechain.batch.fk.fk_batch` (numba).

A batch runs in chunks of :data:`~kinechain.batch.kernel_math.CHUNK` configurations (in
parallel, ``numba.prange`` over one run of consecutive chunks per thread, each thread with
one scratch, once the batch is large enough to pay for the threads). Within a chunk the poses are struct-of-arrays: slot j's entry e (of its 3x4
``[R | t]``, row major) for configuration i lives at ``S[(12 j + e) * CHUNK + i]``. For each
joint of the :class:`~kinechain.batch.plan.BatchPlan`, parents first:

1. one loop gathers the joint's angles (or its displacement) for the chunk, the next
   computes their (cos, sin), vectorized;
2. three loops, one per row r, compute ``row_r(child) = row_r(parent) @ placement @
   motion`` expanded into scalar arithmetic: axis-aligned joints mix two columns with
   (cos, sin) (no Rodrigues), unaligned revolute joints use Rodrigues, prismatic
   joints shift the translation. Four loads and four stores per configuration keep
   the loop within LLVM's runtime alias-check budget, so it is vectorized (AVX).

Then each requested frame's 4x4 (the slot pose, times the frame's placement unless
that is the identity) is written straight into ``out`` (float64 or float32),
in 4x4 blocks (:func:`_frames_out`): the 3x4 rows of four configurations are transposed
in vector registers and stored four values at a time
(:func:`~kinechain.batch.kernel_math.store4x4`), the bottom rows as one vector each; a
frame with a placement has its products computed over the chunk first, vectorized.

The motion kinds are those of the one joint-type table
(:mod:`kinechain.layout.joint_types`: ``RX, RY, RZ, RU, PX, PY, PZ, PU, FREE`` = 0..8);
:func:`_chunk` holds the per-kind code, the one other place that knows them.

Threads and processes: the threading layer, the one-parallel-region guard and the fork
rules are :mod:`kinechain.batch.threads`'. The first compile prints one line on stderr
(:mod:`kinechain.batch.notice`); later processes load the kernels from numba's cache.

Importing this module raises ``ImportError`` when numba is missing; ``fk_batch`` then
uses the numpy backend.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import TYPE_CHECKING

import numba
import numpy as np
from numba import njit, prange

import kinechain.batch.notice as notice
import kinechain.compiling as compiling
from kinechain.batch.kernel_math import (
    CHUNK,
    CS_LEN,
    FLAGS,
    SINCOS_FAST_LIMIT,
    guarded,
    load12,
    mul34,
    put4,
    put44,
    row12,
    sincos1,
    store4x4,
    store12,
)
from kinechain.batch.threads import parallel_region

if TYPE_CHECKING:  # pragma: no cover
    from kinechain.batch.plan import BatchPlan

__all__ = [
    "PARALLEL_MIN",
    "chunk_poses",
    "first_bad_value",
    "fk_numba",
    "plan_args",
    "ready",
    "scratch",
]

#: Batches at least this large run on all threads; smaller ones on the calling thread.
PARALLEL_MIN = 2048
#: (one-call kernel?, parallel?) of the calls whose kernels :func:`ready` found ready.
_READY: set[tuple[bool, bool]] = set()

notice.install()


@njit(**FLAGS)
def _chunk(
    i0, n, Q, dof, base, has_base, kind, parent, M, axis, col, mul, off, check,
    fslot, fM, fident, fcheck, thr, slow_trig, out, S, CS, X,
):  # fmt: skip
    """Configurations i0 .. i0+n-1 (n <= CHUNK). Flat arrays: Q (N dof), M (nj 12),
    base (N 12), fM (F 12), out (N F 16). S ((nj + 1) 12 CHUNK): slot poses over the
    chunk; slot nj holds the identity (the universe). CS (CS_LEN): the joint's
    (cos, sin), or its displacement, its angles, and the frames' block. X (12,) scratch.

    A child's row r is the parent's row r times ``placement @ motion``, so each joint
    runs one loop per row over the chunk: four loads and four stores per
    configuration, few enough pointers for LLVM to vectorize the loop.

    Long on purpose: the 3x4 products are unrolled into scalar arithmetic, one loop per
    motion kind (RX, RY, RZ, RU, prismatic, free flyer), because a helper call or a
    generic 3x3 product inside the loop stops LLVM from vectorizing it (measured: several
    times slower). This is the one place besides the joint-type table that knows the
    motion kinds: a new kind is a new branch here.
    """
    nj = kind.shape[0]
    B = 12 * CHUNK
    cos = CS[:CHUNK]
    sin = CS[CHUNK : 2 * CHUNK]
    angle = CS[2 * CHUNK : 3 * CHUNK]
    for j in range(nj):
        p = parent[j]
        Pj = S[B * (nj if p < 0 else p) : B * (nj if p < 0 else p) + B]
        Cj = S[B * j : B * j + B]
        k = kind[j]
        Qj = Q[i0 * dof + col[j] :] if col[j] >= 0 else Q
        mj = mul[j]
        oj = off[j]
        if k <= 3:
            for i in range(n):  # strided loads: one loop apart, so the next vectorizes
                angle[i] = Qj[i * dof] * mj + oj
            if slow_trig:
                for i in range(n):
                    cos[i] = math.cos(angle[i])
                    sin[i] = math.sin(angle[i])
            else:
                for i in range(n):
                    s, c = sincos1(angle[i])
                    cos[i] = c
                    sin[i] = s
        elif k <= 7:
            for i in range(n):
                cos[i] = Qj[i * dof] * mj + oj
        m0 = M[12 * j]
        m1 = M[12 * j + 1]
        m2 = M[12 * j + 2]
        m3 = M[12 * j + 3]
        m4 = M[12 * j + 4]
        m5 = M[12 * j + 5]
        m6 = M[12 * j + 6]
        m7 = M[12 * j + 7]
        m8 = M[12 * j + 8]
        m9 = M[12 * j + 9]
        m10 = M[12 * j + 10]
        m11 = M[12 * j + 11]
        kx = axis[3 * j]
        ky = axis[3 * j + 1]
        kz = axis[3 * j + 2]
        for r in range(3):
            P = Pj[4 * r * CHUNK : (4 * r + 4) * CHUNK]
            C = Cj[4 * r * CHUNK : (4 * r + 4) * CHUNK]
            if k == 0:
                for i in range(n):
                    t0 = P[i]
                    t1 = P[CHUNK + i]
                    t2 = P[2 * CHUNK + i]
                    a0 = t0 * m0 + t1 * m4 + t2 * m8
                    a1 = t0 * m1 + t1 * m5 + t2 * m9
                    a2 = t0 * m2 + t1 * m6 + t2 * m10
                    c = cos[i]
                    s = sin[i]
                    C[i] = a0
                    C[CHUNK + i] = c * a1 + s * a2
                    C[2 * CHUNK + i] = c * a2 - s * a1
                    C[3 * CHUNK + i] = t0 * m3 + t1 * m7 + t2 * m11 + P[3 * CHUNK + i]
            elif k == 1:
                for i in range(n):
                    t0 = P[i]
                    t1 = P[CHUNK + i]
                    t2 = P[2 * CHUNK + i]
                    a0 = t0 * m0 + t1 * m4 + t2 * m8
                    a1 = t0 * m1 + t1 * m5 + t2 * m9
                    a2 = t0 * m2 + t1 * m6 + t2 * m10
                    c = cos[i]
                    s = sin[i]
                    C[i] = c * a0 - s * a2
                    C[CHUNK + i] = a1
                    C[2 * CHUNK + i] = c * a2 + s * a0
                    C[3 * CHUNK + i] = t0 * m3 + t1 * m7 + t2 * m11 + P[3 * CHUNK + i]
            elif k == 2:
                for i in range(n):
                    t0 = P[i]
                    t1 = P[CHUNK + i]
                    t2 = P[2 * CHUNK + i]
                    a0 = t0 * m0 + t1 * m4 + t2 * m8
                    a1 = t0 * m1 + t1 * m5 + t2 * m9
                    a2 = t0 * m2 + t1 * m6 + t2 * m10
                    c = cos[i]
                    s = sin[i]
                    C[i] = c * a0 + s * a1
                    C[CHUNK + i] = c * a1 - s * a0
                    C[2 * CHUNK + i] = a2
                    C[3 * CHUNK + i] = t0 * m3 + t1 * m7 + t2 * m11 + P[3 * CHUNK + i]
            elif k == 3:  # A @ R(k, angle), R = c I + s [k]x + (1 - c) k k^T
                for i in range(n):
                    t0 = P[i]
                    t1 = P[CHUNK + i]
                    t2 = P[2 * CHUNK + i]
                    a0 = t0 * m0 + t1 * m4 + t2 * m8
                    a1 = t0 * m1 + t1 * m5 + t2 * m9
                    a2 = t0 * m2 + t1 * m6 + t2 * m10
                    c = cos[i]
                    s = sin[i]
                    u = 1.0 - c
                    C[i] = (
                        a0 * (c + u * kx * kx)
                        + a1 * (u * kx * ky + s * kz)
                        + a2 * (u * kx * kz - s * ky)
                    )
                    C[CHUNK + i] = (
                        a0 * (u * kx * ky - s * kz)
                        + a1 * (c + u * ky * ky)
                        + a2 * (u * ky * kz + s * kx)
                    )
                    C[2 * CHUNK + i] = (
                        a0 * (u * kx * kz + s * ky)
                        + a1 * (u * ky * kz - s * kx)
                        + a2 * (c + u * kz * kz)
                    )
                    C[3 * CHUNK + i] = t0 * m3 + t1 * m7 + t2 * m11 + P[3 * CHUNK + i]
            elif k <= 7:  # A @ Trans(d k): t <- t + d R k
                for i in range(n):
                    t0 = P[i]
                    t1 = P[CHUNK + i]
                    t2 = P[2 * CHUNK + i]
                    a0 = t0 * m0 + t1 * m4 + t2 * m8
                    a1 = t0 * m1 + t1 * m5 + t2 * m9
                    a2 = t0 * m2 + t1 * m6 + t2 * m10
                    C[i] = a0
                    C[CHUNK + i] = a1
                    C[2 * CHUNK + i] = a2
                    C[3 * CHUNK + i] = (
                        t0 * m3 + t1 * m7 + t2 * m11 + P[3 * CHUNK + i]
                        + cos[i] * (a0 * kx + a1 * ky + a2 * kz)
                    )  # fmt: skip
            else:  # free flyer at the root: (universe @ M) @ base (identity when none)
                for i in range(n):
                    t0 = P[i]
                    t1 = P[CHUNK + i]
                    t2 = P[2 * CHUNK + i]
                    a0 = t0 * m0 + t1 * m4 + t2 * m8
                    a1 = t0 * m1 + t1 * m5 + t2 * m9
                    a2 = t0 * m2 + t1 * m6 + t2 * m10
                    a3 = t0 * m3 + t1 * m7 + t2 * m11 + P[3 * CHUNK + i]
                    if has_base:
                        b = base[12 * (i0 + i) : 12 * (i0 + i) + 12]
                        C[i] = a0 * b[0] + a1 * b[4] + a2 * b[8]
                        C[CHUNK + i] = a0 * b[1] + a1 * b[5] + a2 * b[9]
                        C[2 * CHUNK + i] = a0 * b[2] + a1 * b[6] + a2 * b[10]
                        C[3 * CHUNK + i] = a0 * b[3] + a1 * b[7] + a2 * b[11] + a3
                    else:
                        C[i] = a0
                        C[CHUNK + i] = a1
                        C[2 * CHUNK + i] = a2
                        C[3 * CHUNK + i] = a3
        if check[j]:
            for i in range(n):
                store12(S, B * j, i, guarded(load12(S, B * j, i), X, thr))
    _frames_out(i0, n, S, nj, fslot, fM, fident, fcheck, thr, out, CS[3 * CHUNK :], X)


@njit(**FLAGS)
def _frames_out(i0, n, S, nj, fslot, fM, fident, fcheck, thr, out, W, X):  # fmt: skip
    """Each requested frame's 4x4 for configurations i0 .. i0+n-1 into ``out`` (N F 16).

    A frame with a placement first, frame by frame: ``slot @ placement`` over the chunk in
    one vectorized loop per row into W (12 CHUNK, struct-of-arrays as S). Then, four
    configurations at a time, every frame's 3x4 rows are transposed from S (or W) in
    vector registers and stored four values at once, the bottom rows one vector each; the
    other frames configuration by configuration (one sequential stream of stores). The
    last ``n % 4`` configurations, and frames with a drift check, are written value by
    value."""
    nf = fslot.shape[0]
    B = 12 * CHUNK
    step = nf * 16
    n4 = n - n % 4
    for f in range(nf):
        if fident[f] or fcheck[f]:
            continue
        j = fslot[f]
        b = B * (nj if j < 0 else j)
        g = 12 * f
        m0, m1, m2, m3 = fM[g], fM[g + 1], fM[g + 2], fM[g + 3]
        m4, m5, m6, m7 = fM[g + 4], fM[g + 5], fM[g + 6], fM[g + 7]
        m8, m9, m10, m11 = fM[g + 8], fM[g + 9], fM[g + 10], fM[g + 11]
        for r in range(3):  # mul34's sums, in its order
            P = S[b + 4 * r * CHUNK : b + (4 * r + 4) * CHUNK]
            C = W[4 * r * CHUNK : (4 * r + 4) * CHUNK]
            for i in range(n):
                t0 = P[i]
                t1 = P[CHUNK + i]
                t2 = P[2 * CHUNK + i]
                C[i] = t0 * m0 + t1 * m4 + t2 * m8
                C[CHUNK + i] = t0 * m1 + t1 * m5 + t2 * m9
                C[2 * CHUNK + i] = t0 * m2 + t1 * m6 + t2 * m10
                C[3 * CHUNK + i] = t0 * m3 + t1 * m7 + t2 * m11 + P[3 * CHUNK + i]
        for i in range(0, n4, 4):
            o = (i0 + i) * step + 16 * f
            for r in range(3):
                store4x4(W, 4 * r * CHUNK + i, CHUNK, out, o + 4 * r, step)
            for k in range(4):
                put4(out, o + k * step + 12, 0.0, 0.0, 0.0, 1.0)
        for i in range(n4, n):
            put44(out, (i0 + i) * step + 16 * f, load12(W, 0, i))
    for i in range(0, n4, 4):
        ob = (i0 + i) * step
        for f in range(nf):
            if not (fident[f] or fcheck[f]):
                continue  # written above
            j = fslot[f]
            b = B * (nj if j < 0 else j)
            o = ob + 16 * f
            if fcheck[f]:
                m = row12(fM, 12 * f)
                for k in range(4):
                    put44(out, o + k * step, guarded(mul34(load12(S, b, i + k), m), X, thr))
                continue
            for r in range(3):
                store4x4(S, b + 4 * r * CHUNK + i, CHUNK, out, o + 4 * r, step)
            for k in range(4):
                put4(out, o + k * step + 12, 0.0, 0.0, 0.0, 1.0)
    for i in range(n4, n):
        o = (i0 + i) * step
        for f in range(nf):
            j = fslot[f]
            b = B * (nj if j < 0 else j)
            if fcheck[f]:
                put44(out, o + 16 * f, guarded(mul34(load12(S, b, i), row12(fM, 12 * f)), X, thr))
            elif fident[f]:
                put44(out, o + 16 * f, load12(S, b, i))


@njit(**FLAGS)
def scratch(nj):  # fmt: skip
    S = np.empty((nj + 1) * 12 * CHUNK)
    b = 12 * CHUNK * nj
    S[b : b + 12 * CHUNK] = 0.0
    for e in (0, 5, 10):
        S[b + e * CHUNK : b + (e + 1) * CHUNK] = 1.0
    return S


@njit(**FLAGS)
def _serial(N, Q, dof, base, has_base, kind, parent, M, axis, col, mul, off, check,
            fslot, fM, fident, fcheck, thr, slow_trig, out):  # fmt: skip
    S = scratch(kind.shape[0])
    CS = np.empty(CS_LEN)
    X = np.empty(12)
    for i0 in range(0, N, CHUNK):
        _chunk(i0, min(CHUNK, N - i0), Q, dof, base, has_base, kind, parent, M, axis, col,
               mul, off, check, fslot, fM, fident, fcheck, thr, slow_trig, out, S, CS, X)  # fmt: skip


@njit(parallel=True, **FLAGS)
def _parallel(N, Q, dof, base, has_base, kind, parent, M, axis, col, mul, off, check,
              fslot, fM, fident, fcheck, thr, slow_trig, out, threads):  # fmt: skip
    """:func:`_serial`'s work on ``threads`` threads (numba's thread count, read by the
    caller: reading it in here would keep the kernel out of numba's cache)."""
    nchunks = (N + CHUNK - 1) // CHUNK
    parts = max(1, min(threads, nchunks))
    for p in prange(parts):  # one scratch per thread, reused over its run of chunks
        S = scratch(kind.shape[0])
        CS = np.empty(CS_LEN)
        X = np.empty(12)
        for b in range(p * nchunks // parts, (p + 1) * nchunks // parts):
            i0 = b * CHUNK
            _chunk(i0, min(CHUNK, N - i0), Q, dof, base, has_base, kind, parent, M, axis,
                   col, mul, off, check, fslot, fM, fident, fcheck, thr, slow_trig, out, S,
                   CS, X)  # fmt: skip


@njit(**FLAGS)
def first_bad_value(Q, lo, hi):  # fmt: skip
    """Flat index of the first value of Q (N, dof) outside [lo, hi] per column (NaN is
    outside every interval), or -1 when every value is good."""
    N, dof = Q.shape
    for i in range(N):
        for k in range(dof):
            v = Q[i, k]
            if not (lo[k] <= v <= hi[k]):
                return i * dof + k
    return -1


_NO_BASE = np.zeros(12)


def plan_args(plan: BatchPlan, Q: np.ndarray, base: np.ndarray | None, thr: float) -> tuple:
    """The kernel arguments after ``N, Q`` for ``plan``: ``(dof, base, has_base, <plan
    arrays>, thr, slow_trig)``; ``slow_trig`` when some angle may reach past
    :data:`SINCOS_FAST_LIMIT` (then libm's sin/cos are used)."""
    N, dof = Q.shape
    has_base = base is not None
    b = np.ascontiguousarray(base, dtype=np.float64).reshape(-1) if has_base else _NO_BASE
    reach = 0.0
    if N and dof:
        reach = float(np.abs(Q).max()) * float(np.abs(plan.multiplier).max(initial=1.0))
        reach += float(np.abs(plan.offset).max(initial=0.0))
    slow_trig = not reach < SINCOS_FAST_LIMIT
    return (
        dof, b, has_base, plan.kind, plan.parent, plan.placement.reshape(-1),
        plan.axis.reshape(-1), plan.column, plan.multiplier, plan.offset, plan.check,
        plan.frame_slot, plan.frame_placement.reshape(-1), plan.frame_identity,
        plan.frame_check, float(thr), slow_trig,
    )  # fmt: skip


def fk_numba(
    plan: BatchPlan, Q: np.ndarray, base: np.ndarray | None, out: np.ndarray, thr: float
) -> None:
    """Evaluate ``plan`` for every row of ``Q`` (N, dof) into ``out`` (N, F, 4, 4), float64
    or float32. ``base``: (N, 12) rows of 3x4 base poses or ``None``; ``thr``: drift
    threshold [Frobenius norm]."""
    N = Q.shape[0]
    Qf = np.ascontiguousarray(Q, dtype=np.float64).reshape(-1)
    args = (N, Qf, *plan_args(plan, Q, base, thr), out.reshape(-1))
    if N >= PARALLEL_MIN:
        with parallel_region() as parallel:
            if parallel:
                _parallel(*args, numba.get_num_threads())
                return
    _serial(*args)


def ready(
    plan: BatchPlan, n: int, dtype: np.dtype, bounds: Callable[[], tuple], small: bool
) -> bool:
    """Whether ``fk_batch`` of ``n`` rows into ``dtype`` runs compiled now (the value scan
    :func:`first_bad_value` against ``bounds()`` ``(lo, hi)``, then the one-call kernel when
    ``small``, else the chunk kernels): its kernels are loaded, cached, or compiled now by the
    compile policy (:func:`kinechain.compiling.ready`); else the numpy path serves."""
    key = (small, n >= PARALLEL_MIN)
    if key in _READY:
        return True
    if small:
        from kinechain.batch.kernels_small import fk_small

        kernels = (first_bad_value, fk_small)
    else:
        kernels = (first_bad_value, _serial, _parallel)[: 3 if key[1] else 2]
    if not compiling.ready(__name__, kernels, lambda: _types(plan, dtype, bounds, small)):
        return False
    _READY.add(key)  # loaded, or compiled by this call: later calls need not look
    return True


def _types(plan: BatchPlan, dtype: np.dtype, bounds: Callable, small: bool) -> list[tuple]:
    """The numba argument types of the kernels :func:`ready` names, from arguments of the
    same types as a call's (one row)."""
    A = np.zeros((1, plan.dof))
    scan = tuple(first_bad_value.typeof_pyval(a) for a in (A, *bounds()))
    if small:
        prog = np.zeros(1)
        prog.flags.writeable = False  # the packed program is read-only
        out = np.empty((1, 1, 4, 4))
        return [scan, tuple(_serial.typeof_pyval(a) for a in (A, prog, out))]
    args = (1, A.reshape(-1), *plan_args(plan, A, None, 0.0), np.empty(1, dtype))
    chunked = tuple(_serial.typeof_pyval(a) for a in args)
    return [scan, chunked, (*chunked, _serial.typeof_pyval(1))]


#: The chunk kernel, for other kernels that need every slot's pose over a chunk (pass no
#: frames: ``fslot`` empty). Its arguments are those of :func:`_chunk`.
chunk_poses = _chunk
