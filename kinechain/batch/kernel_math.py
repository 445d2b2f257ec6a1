"""Scalar building blocks of the compiled batch kernels (numba, inlined into them).

Poses are 12-tuples: the rows of a 3x4 ``[R | t]``, row-major (index ``4 r + m``). In a
chunk's struct-of-arrays scratch ``S`` the entry e of the pose at base offset ``b`` for
configuration ``i`` lives at ``S[b + e * CHUNK + i]`` (:func:`load12`, :func:`store12`).

(cos, sin) come from :func:`sincos1`: fdlibm's kernels on [-pi/4, pi/4] after a
three-part Cody-Waite reduction by pi/2, branch-free so it vectorizes; error <= 1.1e-16
against libm for ``|x| < 1.6e6`` (tested below :data:`SINCOS_FAST_LIMIT`); a batch
reaching past that limit uses ``math.sin``/``math.cos``.

Importing this module raises ``ImportError`` when numba is missing.
"""

from __future__ import annotations

import math

import numpy as np
from llvmlite import ir
from numba import njit, types
from numba.extending import intrinsic

__all__ = [
    "CHUNK",
    "CS_LEN",
    "FLAGS",
    "SINCOS_FAST_LIMIT",
    "guard",
    "guarded",
    "load12",
    "mul34",
    "put4",
    "put44",
    "row12",
    "sincos",
    "sincos1",
    "store12",
    "store4x4",
]

#: Configurations per parallel chunk.
CHUNK = 128
#: Length of a chunk's per-joint scratch ``CS``: (cos, sin) or the displacement (2 CHUNK),
#: the joint's angles (CHUNK), and one frame's 3x4 poses over the chunk (12 CHUNK).
CS_LEN = 15 * CHUNK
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

FLAGS = {"cache": True, "nogil": True, "error_model": "numpy"}


@njit(inline="always", **FLAGS)
def sincos1(x: float) -> tuple[float, float]:
    # every step in floating point (k, the quadrant, the signs) so the loop that calls it
    # vectorizes: AVX2 has no vector int64 <-> double conversion
    k = np.floor(x * _TWO_OVER_PI + 0.5)
    r = ((x - k * _PIO2_1) - k * _PIO2_2) - k * _PIO2_3
    z = r * r
    s = r + (r * z) * (_S1 + z * (_S2 + z * (_S3 + z * (_S4 + z * (_S5 + z * _S6)))))
    hz = 0.5 * z
    w = 1.0 - hz
    cp = z * (_C1 + z * (_C2 + z * (_C3 + z * (_C4 + z * (_C5 + z * _C6)))))
    c = w + (((1.0 - w) - hz) + z * cp)
    # quadrant q = k mod 4 (exact): (sin, cos) = (s, c), (c, -s), (-s, -c), (-c, s)
    q = k - 4.0 * np.floor(0.25 * k)
    odd = q == 1.0 or q == 3.0
    ss = c if odd else s
    cc = s if odd else c
    sign_s = -1.0 if q >= 2.0 else 1.0
    sign_c = -1.0 if q == 1.0 or q == 2.0 else 1.0
    return sign_s * ss, sign_c * cc


@njit(**FLAGS)
def sincos(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(sin, cos) of a 1-D array by the kernel's own routine (exposed for tests)."""
    s = np.empty_like(x)
    c = np.empty_like(x)
    for i in range(x.shape[0]):
        s[i], c[i] = sincos1(x[i])
    return s, c


@njit(**FLAGS)
def guard(T: np.ndarray, thr: float) -> None:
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


@njit(inline="always", **FLAGS)
def load12(S, b, i):  # fmt: skip
    return (S[b + i], S[b + CHUNK + i], S[b + 2 * CHUNK + i], S[b + 3 * CHUNK + i],
            S[b + 4 * CHUNK + i], S[b + 5 * CHUNK + i], S[b + 6 * CHUNK + i],
            S[b + 7 * CHUNK + i], S[b + 8 * CHUNK + i], S[b + 9 * CHUNK + i],
            S[b + 10 * CHUNK + i], S[b + 11 * CHUNK + i])  # fmt: skip


@njit(inline="always", **FLAGS)
def store12(S, b, i, a):  # fmt: skip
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


@njit(inline="always", **FLAGS)
def put44(out, o, a):  # fmt: skip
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


@njit(inline="always", **FLAGS)
def mul34(t, m):  # fmt: skip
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


@njit(inline="always", **FLAGS)
def row12(M, o):  # fmt: skip
    """The 12-tuple at M[o : o + 12] (flat)."""
    return (M[o], M[o + 1], M[o + 2], M[o + 3], M[o + 4], M[o + 5],
            M[o + 6], M[o + 7], M[o + 8], M[o + 9], M[o + 10], M[o + 11])  # fmt: skip


@njit(**FLAGS)
def guarded(a, X, thr):  # fmt: skip
    """``a`` with its rotation re-projected when its drift exceeds ``thr``."""
    for e in range(12):
        X[e] = a[e]
    guard(X, thr)
    return row12(X, 0)


def _index(context, builder, value, ty):  # fmt: skip
    return context.cast(builder, value, ty, types.intp)


def _vector_pointer(context, builder, arr_ty, arr, index):  # fmt: skip
    """A pointer to 4 consecutive elements of a contiguous 1-D array from ``index``."""
    data = context.make_array(arr_ty)(context, builder, arr).data
    elem = context.get_value_type(arr_ty.dtype)
    return builder.bitcast(builder.gep(data, [index]), ir.VectorType(elem, 4).as_pointer()), elem


def _store4(builder, vec, ptr, elem):  # fmt: skip
    """Store a <4 x double> at ``ptr``, rounded once when the output is float32."""
    if elem != ir.DoubleType():
        vec = builder.fptrunc(vec, ir.VectorType(elem, 4))
    builder.store(vec, ptr, align=4 if elem == ir.FloatType() else 8)


@intrinsic
def store4x4(typingctx, src, s_off, s_stride, out, o_off, o_stride):  # fmt: skip
    """A 4x4 transpose from struct-of-arrays to rows: for k, m in 0..3,
    ``out[o_off + m * o_stride + k] = src[s_off + k * s_stride + m]`` (``src`` float64,
    ``out`` float64 or float32, both contiguous 1-D; the caller keeps every index in
    bounds). Four vector loads, eight shuffles, four vector stores: LLVM does not find
    this itself in the scalar loop (the arrays may alias)."""
    sig = types.void(src, s_off, s_stride, out, o_off, o_stride)

    def codegen(context, builder, signature, args):  # fmt: skip
        st, _, _, ot, _, _ = signature.args
        so, ss, oo, os_ = (_index(context, builder, args[k], signature.args[k])
                           for k in (1, 2, 4, 5))  # fmt: skip
        rows = []
        for k in range(4):
            at = builder.add(so, builder.mul(ss, ir.Constant(ss.type, k)))
            ptr, _ = _vector_pointer(context, builder, st, args[0], at)
            rows.append(builder.load(ptr, align=8))
        mask = ir.VectorType(ir.IntType(32), 4)

        def shuffle(a, b, m):  # fmt: skip
            return builder.shuffle_vector(a, b, ir.Constant(mask, m))

        t0, t1 = shuffle(rows[0], rows[1], [0, 4, 1, 5]), shuffle(rows[0], rows[1], [2, 6, 3, 7])
        t2, t3 = shuffle(rows[2], rows[3], [0, 4, 1, 5]), shuffle(rows[2], rows[3], [2, 6, 3, 7])
        cols = (shuffle(t0, t2, [0, 1, 4, 5]), shuffle(t0, t2, [2, 3, 6, 7]),
                shuffle(t1, t3, [0, 1, 4, 5]), shuffle(t1, t3, [2, 3, 6, 7]))  # fmt: skip
        for m, col in enumerate(cols):
            at = builder.add(oo, builder.mul(os_, ir.Constant(os_.type, m)))
            ptr, elem = _vector_pointer(context, builder, ot, args[3], at)
            _store4(builder, col, ptr, elem)
        return context.get_dummy_value()

    return sig, codegen


@intrinsic
def put4(typingctx, out, o, a, b, c, d):  # fmt: skip
    """``out[o : o + 4] = (a, b, c, d)`` (float64 values; ``out`` float64 or float32,
    contiguous 1-D) in one vector store."""
    sig = types.void(out, o, a, b, c, d)

    def codegen(context, builder, signature, args):  # fmt: skip
        at = _index(context, builder, args[1], signature.args[1])
        vec = ir.Constant(ir.VectorType(ir.DoubleType(), 4), ir.Undefined)
        for k in range(4):
            x = context.cast(builder, args[2 + k], signature.args[2 + k], types.float64)
            vec = builder.insert_element(vec, x, ir.Constant(ir.IntType(32), k))
        ptr, elem = _vector_pointer(context, builder, signature.args[0], args[0], at)
        _store4(builder, vec, ptr, elem)
        return context.get_dummy_value()

    return sig, codegen
