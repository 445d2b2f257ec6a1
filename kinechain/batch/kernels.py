"""The compiled backend of :func:`kinechain.batch.fk.fk_batch` (numba).

A batch runs in chunks of :data:`CHUNK` configurations (in parallel over chunks,
``numba.prange``, once the batch is large enough to pay for the threads). Within a
chunk the poses are struct-of-arrays: slot j's entry e (of its 3x4 ``[R | t]``, row
major) for configuration i lives at ``S[(12 j + e) * CHUNK + i]``. For each joint of
the :class:`~kinechain.batch.fk.BatchPlan`, parents first:

1. one loop computes the joint's (cos, sin) (or its displacement) for the chunk;
2. three loops, one per row r, compute ``row_r(child) = row_r(parent) @ placement @
   motion`` expanded into scalar arithmetic: axis-aligned joints mix two columns with
   (cos, sin) (no Rodrigues), unaligned revolute joints use Rodrigues, prismatic
   joints shift the translation. Four loads and four stores per configuration keep
   the loop within LLVM's runtime alias-check budget, so it is vectorized (AVX).

Then each requested frame's 4x4 (the slot pose, times the frame's placement unless
that is the identity) is written straight into ``out`` (float64 or float32).

(cos, sin) come from :func:`_sincos`: fdlibm's kernels on [-pi/4, pi/4] after a
three-part Cody-Waite reduction by pi/2, branch-free so it vectorizes; error <= 1.1e-16
against libm for ``|x| < 1.6e6`` (tested below :data:`SINCOS_FAST_LIMIT`); a batch
reaching past that limit uses ``math.sin``/``math.cos``.

Threads and processes (see ``docs/threads.md``): unless the user chose a numba threading
layer (``NUMBA_THREADING_LAYER`` or ``NUMBA_THREADING_LAYER_PRIORITY`` in the environment,
or ``numba.config.THREADING_LAYER`` set before importing kinechain), this module selects
:data:`THREADING_LAYER` (``workqueue``: built into numba, fork-safe, needs no library)
before any parallel compilation. No layer is entered by two threads at once: the
parallel kernel runs under a non-blocking lock, and a thread that finds it busy runs the
serial kernel on its own thread instead of waiting (concurrent callers never wait on
each other; the kernels release the GIL). In a child forked from a process whose
parallel layer was started and is not fork-safe (``omp``: GNU OpenMP; ``tbb`` when forked
off another thread), every batch runs the serial kernel: same results, no hang.

Importing this module raises ``ImportError`` when numba is missing; ``fk_batch`` then
uses the numpy backend.
"""

from __future__ import annotations

import math
import os
import threading
from typing import TYPE_CHECKING

import numba
import numpy as np
from numba import njit, prange
from numba.np.ufunc import parallel as _numba_parallel

if TYPE_CHECKING:  # pragma: no cover
    from kinechain.batch.fk import BatchPlan

__all__ = [
    "CHUNK",
    "FORK_SAFE_LAYERS",
    "PARALLEL_MIN",
    "THREADING_LAYER",
    "fk_numba",
    "parallel_allowed",
    "sincos",
    "threading_layer",
]

#: Configurations per parallel chunk.
CHUNK = 128
#: Batches at least this large run on all threads; smaller ones on the calling thread.
PARALLEL_MIN = 2048
#: |x| below which the fast (cos, sin) is used [rad]; k * PIO2_1 stays exact to 2^20.
SINCOS_FAST_LIMIT = 1.0e5

# pi/2 in three parts of 33 bits each (fdlibm's pio2_1, pio2_2, pio2_3).
_PIO2_1 = 1.57079632673412561417e00
_PIO2_2 = 6.07710050630396597660e-11
_PIO2_3 = 2.02226624871116645580e-21
_TWO_OVER_PI = 6.36619772367581382433e-01
# fdlibm __kernel_sin / __kernel_cos coefficients on [-pi/4, pi/4].
_S1 = -1.66666666666666324348e-01
_S2 = 8.33333333332248946124e-03
_S3 = -1.98412698298579493134e-04
_S4 = 2.75573137070700676789e-06
_S5 = -2.50507602534068634195e-08
_S6 = 1.58969099521155010221e-10
_C1 = 4.16666666666666019037e-02
_C2 = -1.38888888888741095749e-03
_C3 = 2.48015872894767294178e-05
_C4 = -2.75573143513906633035e-07
_C5 = 2.08757232129817482790e-09
_C6 = -1.13596475577881948265e-11

_FLAGS = {"cache": True, "nogil": True, "error_model": "numpy"}

# ------------------------------------------------------------ threading layer, fork

#: The numba threading layer kinechain selects when the user has chosen none: built
#: into every numba, fork-safe (it re-creates its pool in a forked child), not
#: thread-safe (the lock below keeps it to one thread at a time).
THREADING_LAYER = "workqueue"
#: Layers whose pool survives ``fork``: a forked child may run the parallel kernel.
FORK_SAFE_LAYERS = frozenset({"workqueue"})
#: Environment variables by which the user chooses numba's threading layer.
_LAYER_ENV = ("NUMBA_THREADING_LAYER", "NUMBA_THREADING_LAYER_PRIORITY")

#: Held by the one thread inside the parallel kernel; taken without blocking.
_PARALLEL_LOCK = threading.Lock()
#: False in a child forked after a fork-unsafe layer started (serial kernel only).
_FORK_STATE = {"parallel": True}


def _user_chose_layer() -> bool:
    if any(name in os.environ for name in _LAYER_ENV):
        return True
    return str(numba.config.THREADING_LAYER).lower() != "default"


def _select_layer() -> None:
    """Select :data:`THREADING_LAYER` unless the user chose a layer or one already runs.

    Called on import and again before the first parallel call (numba re-reads its
    configuration from the environment when a ``NUMBA_*`` variable changes).
    """
    if _numba_parallel._is_initialized or _user_chose_layer():
        return
    numba.config.THREADING_LAYER = THREADING_LAYER


def threading_layer() -> str | None:
    """The numba threading layer in use, or ``None`` before any parallel batch."""
    if not _numba_parallel._is_initialized:
        return None
    return str(_numba_parallel._threading_layer)


def _after_fork_in_child() -> None:
    """In a forked child: a fresh lock (a thread of the parent may have held it) and,
    when the parent had started a fork-unsafe layer, the serial kernel from now on."""
    global _PARALLEL_LOCK
    _PARALLEL_LOCK = threading.Lock()
    layer = threading_layer()
    if layer is not None and layer not in FORK_SAFE_LAYERS:
        _FORK_STATE["parallel"] = False


def parallel_allowed() -> bool:
    """Whether this process may run the parallel kernel (``False`` in a child forked
    after a fork-unsafe threading layer started, see :data:`FORK_SAFE_LAYERS`)."""
    return _FORK_STATE["parallel"]


_select_layer()
if hasattr(os, "register_at_fork"):  # pragma: no branch - POSIX
    os.register_at_fork(after_in_child=_after_fork_in_child)


@njit(inline="always", **_FLAGS)
def _sincos(x: float) -> tuple[float, float]:
    k = math.floor(x * _TWO_OVER_PI + 0.5)
    r = ((x - k * _PIO2_1) - k * _PIO2_2) - k * _PIO2_3
    z = r * r
    s = r + (r * z) * (_S1 + z * (_S2 + z * (_S3 + z * (_S4 + z * (_S5 + z * _S6)))))
    hz = 0.5 * z
    w = 1.0 - hz
    cp = z * (_C1 + z * (_C2 + z * (_C3 + z * (_C4 + z * (_C5 + z * _C6)))))
    c = w + (((1.0 - w) - hz) + z * cp)
    # quadrant q = k mod 4: (sin, cos) = (s, c), (c, -s), (-s, -c), (-c, s); branch-free
    q = int(k) & 3
    swap = q & 1
    ss = c if swap else s
    cc = s if swap else c
    sign_s = 1.0 - (q & 2)
    sign_c = 1.0 - ((q + 1) & 2)
    return sign_s * ss, sign_c * cc


@njit(**_FLAGS)
def sincos(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(sin, cos) of a 1-D array by the kernel's own routine (exposed for tests)."""
    s = np.empty_like(x)
    c = np.empty_like(x)
    for i in range(x.shape[0]):
        s[i], c[i] = _sincos(x[i])
    return s, c


@njit(**_FLAGS)
def _guard(T: np.ndarray, thr: float) -> None:
    """Measure ||R^T R - I||_F of the 3x4 rows T (12,); re-project R by SVD past ``thr``."""
    e = 0.0
    for a in range(3):
        for b in range(3):
            d = T[a] * T[b] + T[4 + a] * T[4 + b] + T[8 + a] * T[8 + b]
            if a == b:
                d -= 1.0
            e += d * d
    if math.sqrt(e) > thr:
        R = np.empty((3, 3))
        for r in range(3):
            for m in range(3):
                R[r, m] = T[4 * r + m]
        U, _, Vt = np.linalg.svd(R)
        Rn = U @ Vt
        if np.linalg.det(Rn) < 0.0:
            for r in range(3):
                U[r, 2] = -U[r, 2]
            Rn = U @ Vt
        for r in range(3):
            for m in range(3):
                T[4 * r + m] = Rn[r, m]


# Poses as 12-tuples: the rows of the 3x4 [R | t], row-major (index 4 r + m), read from and
# written to the flat scratch S (slot base b, configuration i) by the frame and drift loops.


@njit(inline="always", **_FLAGS)
def _load(S, b, i):  # fmt: skip
    return (S[b + i], S[b + CHUNK + i], S[b + 2 * CHUNK + i], S[b + 3 * CHUNK + i],
            S[b + 4 * CHUNK + i], S[b + 5 * CHUNK + i], S[b + 6 * CHUNK + i],
            S[b + 7 * CHUNK + i], S[b + 8 * CHUNK + i], S[b + 9 * CHUNK + i],
            S[b + 10 * CHUNK + i], S[b + 11 * CHUNK + i])  # fmt: skip


@njit(inline="always", **_FLAGS)
def _store(S, b, i, a):  # fmt: skip
    S[b + i] = a[0]
    S[b + CHUNK + i] = a[1]
    S[b + 2 * CHUNK + i] = a[2]
    S[b + 3 * CHUNK + i] = a[3]
    S[b + 4 * CHUNK + i] = a[4]
    S[b + 5 * CHUNK + i] = a[5]
    S[b + 6 * CHUNK + i] = a[6]
    S[b + 7 * CHUNK + i] = a[7]
    S[b + 8 * CHUNK + i] = a[8]
    S[b + 9 * CHUNK + i] = a[9]
    S[b + 10 * CHUNK + i] = a[10]
    S[b + 11 * CHUNK + i] = a[11]


@njit(inline="always", **_FLAGS)
def _put(out, o, a):  # fmt: skip
    """A 4x4 [[R, t], [0, 0, 0, 1]] at out[o : o + 16] (flat, row-major)."""
    out[o] = a[0]
    out[o + 1] = a[1]
    out[o + 2] = a[2]
    out[o + 3] = a[3]
    out[o + 4] = a[4]
    out[o + 5] = a[5]
    out[o + 6] = a[6]
    out[o + 7] = a[7]
    out[o + 8] = a[8]
    out[o + 9] = a[9]
    out[o + 10] = a[10]
    out[o + 11] = a[11]
    out[o + 12] = 0.0
    out[o + 13] = 0.0
    out[o + 14] = 0.0
    out[o + 15] = 1.0


@njit(inline="always", **_FLAGS)
def _mul(t, m):  # fmt: skip
    """(T @ M) of two 3x4 rigid transforms as 12-tuples."""
    return (
        t[0] * m[0] + t[1] * m[4] + t[2] * m[8],
        t[0] * m[1] + t[1] * m[5] + t[2] * m[9],
        t[0] * m[2] + t[1] * m[6] + t[2] * m[10],
        t[0] * m[3] + t[1] * m[7] + t[2] * m[11] + t[3],
        t[4] * m[0] + t[5] * m[4] + t[6] * m[8],
        t[4] * m[1] + t[5] * m[5] + t[6] * m[9],
        t[4] * m[2] + t[5] * m[6] + t[6] * m[10],
        t[4] * m[3] + t[5] * m[7] + t[6] * m[11] + t[7],
        t[8] * m[0] + t[9] * m[4] + t[10] * m[8],
        t[8] * m[1] + t[9] * m[5] + t[10] * m[9],
        t[8] * m[2] + t[9] * m[6] + t[10] * m[10],
        t[8] * m[3] + t[9] * m[7] + t[10] * m[11] + t[11],
    )


@njit(inline="always", **_FLAGS)
def _row(M, o):  # fmt: skip
    """The 12-tuple at M[o : o + 12] (flat)."""
    return (M[o], M[o + 1], M[o + 2], M[o + 3], M[o + 4], M[o + 5],
            M[o + 6], M[o + 7], M[o + 8], M[o + 9], M[o + 10], M[o + 11])  # fmt: skip


@njit(**_FLAGS)
def _guarded(a, X, thr):  # fmt: skip
    """``a`` with its rotation re-projected when its drift exceeds ``thr``."""
    for e in range(12):
        X[e] = a[e]
    _guard(X, thr)
    return _row(X, 0)


@njit(**_FLAGS)
def _chunk(
    i0, n, Q, dof, base, has_base, kind, parent, M, axis, col, mul, off, check,
    fslot, fM, fident, fcheck, thr, slow_trig, out, S, CS, X,
):  # fmt: skip
    """Configurations i0 .. i0+n-1 (n <= CHUNK). Flat arrays: Q (N dof), M (nj 12),
    base (N 12), fM (F 12), out (N F 16). S ((nj + 1) 12 CHUNK): slot poses over the
    chunk; slot nj holds the identity (the universe). CS (2 CHUNK): the joint's
    (cos, sin), or its displacement. X (12,) scratch.

    A child's row r is the parent's row r times ``placement @ motion``, so each joint
    runs one loop per row over the chunk: four loads and four stores per
    configuration, few enough pointers for LLVM to vectorize the loop.
    """
    nj = kind.shape[0]
    nf = fslot.shape[0]
    B = 12 * CHUNK
    cos = CS[:CHUNK]
    sin = CS[CHUNK:]
    for j in range(nj):
        p = parent[j]
        Pj = S[B * (nj if p < 0 else p) : B * (nj if p < 0 else p) + B]
        Cj = S[B * j : B * j + B]
        k = kind[j]
        Qj = Q[i0 * dof + col[j] :] if col[j] >= 0 else Q
        mj = mul[j]
        oj = off[j]
        if k <= 3 and slow_trig:
            for i in range(n):
                v = Qj[i * dof] * mj + oj
                cos[i] = math.cos(v)
                sin[i] = math.sin(v)
        elif k <= 3:
            for i in range(n):
                s, c = _sincos(Qj[i * dof] * mj + oj)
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
                _store(S, B * j, i, _guarded(_load(S, B * j, i), X, thr))
    step = nf * 16
    for f in range(nf):
        j = fslot[f]
        b = B * (nj if j < 0 else j)
        o = (i0 * nf + f) * 16
        if fcheck[f]:
            m = _row(fM, 12 * f)
            for i in range(n):
                _put(out, o + i * step, _guarded(_mul(_load(S, b, i), m), X, thr))
        elif fident[f]:
            for i in range(n):
                _put(out, o + i * step, _load(S, b, i))
        else:
            m = _row(fM, 12 * f)
            for i in range(n):
                _put(out, o + i * step, _mul(_load(S, b, i), m))


@njit(**_FLAGS)
def _scratch(nj):  # fmt: skip
    S = np.empty((nj + 1) * 12 * CHUNK)
    b = 12 * CHUNK * nj
    S[b : b + 12 * CHUNK] = 0.0
    for e in (0, 5, 10):
        S[b + e * CHUNK : b + (e + 1) * CHUNK] = 1.0
    return S


@njit(**_FLAGS)
def _serial(N, Q, dof, base, has_base, kind, parent, M, axis, col, mul, off, check,
            fslot, fM, fident, fcheck, thr, slow_trig, out):  # fmt: skip
    S = _scratch(kind.shape[0])
    CS = np.empty(2 * CHUNK)
    X = np.empty(12)
    for i0 in range(0, N, CHUNK):
        _chunk(i0, min(CHUNK, N - i0), Q, dof, base, has_base, kind, parent, M, axis, col,
               mul, off, check, fslot, fM, fident, fcheck, thr, slow_trig, out, S, CS, X)  # fmt: skip


@njit(parallel=True, **_FLAGS)
def _parallel(N, Q, dof, base, has_base, kind, parent, M, axis, col, mul, off, check,
              fslot, fM, fident, fcheck, thr, slow_trig, out):  # fmt: skip
    nchunks = (N + CHUNK - 1) // CHUNK
    for b in prange(nchunks):
        S = _scratch(kind.shape[0])
        CS = np.empty(2 * CHUNK)
        X = np.empty(12)
        i0 = b * CHUNK
        _chunk(i0, min(CHUNK, N - i0), Q, dof, base, has_base, kind, parent, M, axis, col,
               mul, off, check, fslot, fM, fident, fcheck, thr, slow_trig, out, S, CS, X)  # fmt: skip


@njit(**_FLAGS)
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


def fk_numba(
    plan: BatchPlan, Q: np.ndarray, base: np.ndarray | None, out: np.ndarray, thr: float
) -> None:
    """Evaluate ``plan`` for every row of ``Q`` (N, dof) into ``out`` (N, F, 4, 4), float64
    or float32. ``base``: (N, 12) rows of 3x4 base poses or ``None``; ``thr``: drift
    threshold."""
    N, dof = Q.shape
    Qf = np.ascontiguousarray(Q, dtype=np.float64).reshape(-1)
    has_base = base is not None
    b = np.ascontiguousarray(base, dtype=np.float64).reshape(-1) if has_base else _NO_BASE
    reach = 0.0
    if N and dof:
        reach = float(np.abs(Qf).max()) * float(np.abs(plan.multiplier).max(initial=1.0))
        reach += float(np.abs(plan.offset).max(initial=0.0))
    slow_trig = not reach < SINCOS_FAST_LIMIT
    args = (
        N, Qf, dof, b, has_base, plan.kind, plan.parent, plan.placement.reshape(-1),
        plan.axis.reshape(-1), plan.column, plan.multiplier, plan.offset, plan.check,
        plan.frame_slot, plan.frame_placement.reshape(-1), plan.frame_identity,
        plan.frame_check, float(thr), slow_trig, out.reshape(-1),
    )  # fmt: skip
    if N >= PARALLEL_MIN and _FORK_STATE["parallel"]:
        lock = _PARALLEL_LOCK
        if lock.acquire(blocking=False):  # busy: this thread runs the serial kernel
            try:
                _select_layer()
                if numba.get_num_threads() > 1:
                    _parallel(*args)
                    return
            finally:
                lock.release()
    _serial(*args)
