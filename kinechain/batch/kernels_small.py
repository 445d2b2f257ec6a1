"""The compiled path for a handful of configurations (``fk_batch`` at N = 1, single queries).

For a few configurations the chunked kernel of :mod:`kinechain.batch.kernels` is dominated
by its call: numba checks the type of each of its twenty arguments on every call. This
kernel takes the plan packed into two arrays (:func:`pack`), checks the values against
their bounds itself (reporting the first bad one; the caller then raises the usual error),
and evaluates the configurations one after another with the same arithmetic, in the same
order, as the chunked kernel, so both give bit-identical poses. Plans with drift checks
(chains at least ``DRIFT_CHECK_DEPTH`` deep) are left to the chunked kernel.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numba import njit

import kinechain.batch.notice as notice
from kinechain.batch.kernel_math import FLAGS, SINCOS_FAST_LIMIT, mul34, put44, row12, sincos1
from kinechain.batch.plan import BatchPlan

__all__ = [
    "SmallProgram",
    "fk_small",
    "jacobian_small",
    "pack",
    "poses_inverses_small",
    "poses_small",
    "relative_items",
    "relative_small",
]

#: Entries per slot in the packed plan: kind, parent, column, placement (12), axis (3),
#: multiplier, offset.
_SLOT = 20
#: Entries per frame: slot, identity flag, placement (12).
_FRAME = 14

notice.install()


@dataclass(frozen=True)
class SmallProgram:
    """A plan packed for :func:`fk_small` (one float64 array per bounds), with the kernel.

    ``limited`` / ``finite``: ``[nj, nf, dof, max |multiplier|, max |offset|]``, the bounds
    ``lo, hi`` of Q values (with limits / only ``+-MAX_MAGNITUDE``), then :data:`_SLOT`
    entries per slot and :data:`_FRAME` per frame (integers stored exactly as floats).
    ``frames``: number of output frames; ``kernel``: :func:`fk_small`.
    """

    limited: np.ndarray
    finite: np.ndarray
    frames: int
    kernel: Any


def pack(plan: BatchPlan, limits: tuple[np.ndarray, np.ndarray],
         finite: tuple[np.ndarray, np.ndarray]) -> SmallProgram:  # fmt: skip
    """``plan`` packed for :func:`fk_small`; ``limits`` and ``finite``: the (lo, hi) bounds
    of Q values with and without ``check_limits`` (:func:`kinechain.batch.checks.bounds`)."""
    nj, nf = plan.num_joints, len(plan.frames)
    body: list[float] = []
    for j in range(nj):
        body += [plan.kind[j], plan.parent[j], plan.column[j], *plan.placement[j]]
        body += [*plan.axis[j], plan.multiplier[j], plan.offset[j]]
    for f in range(nf):
        body += [plan.frame_slot[f], plan.frame_identity[f], *plan.frame_placement[f]]
    head = [nj, nf, plan.dof, np.abs(plan.multiplier).max(initial=1.0)]
    head += [np.abs(plan.offset).max(initial=0.0)]

    def program(lo_hi: tuple[np.ndarray, np.ndarray]) -> np.ndarray:
        a = np.array([*head, *lo_hi[0], *lo_hi[1], *body], np.float64)
        a.flags.writeable = False
        return a

    return SmallProgram(program(limits), program(finite), nf, fk_small)


@njit(inline="always", **FLAGS)
def _row(k, t0, t1, t2, t3, m, c, s, kx, ky, kz):  # fmt: skip
    """Row (t0, t1, t2, t3) of the parent pose times ``placement m @ motion`` of kind k."""
    a0 = t0 * m[0] + t1 * m[4] + t2 * m[8]
    a1 = t0 * m[1] + t1 * m[5] + t2 * m[9]
    a2 = t0 * m[2] + t1 * m[6] + t2 * m[10]
    a3 = t0 * m[3] + t1 * m[7] + t2 * m[11] + t3
    if k == 0:
        return a0, c * a1 + s * a2, c * a2 - s * a1, a3
    if k == 1:
        return c * a0 - s * a2, a1, c * a2 + s * a0, a3
    if k == 2:
        return c * a0 + s * a1, c * a1 - s * a0, a2, a3
    if k == 3:
        u = 1.0 - c
        return (
            a0 * (c + u * kx * kx) + a1 * (u * kx * ky + s * kz) + a2 * (u * kx * kz - s * ky),
            a0 * (u * kx * ky - s * kz) + a1 * (c + u * ky * ky) + a2 * (u * ky * kz + s * kx),
            a0 * (u * kx * kz + s * ky) + a1 * (u * ky * kz - s * kx) + a2 * (c + u * kz * kz),
            a3,
        )
    if k <= 7:  # prismatic: c holds the displacement
        return a0, a1, a2, a3 + c * (a0 * kx + a1 * ky + a2 * kz)
    return a0, a1, a2, a3  # free flyer at the root, no base pose: identity


@njit(**FLAGS)
def _first_bad(Q, prog):  # fmt: skip
    """Flat index of the first value of Q outside its bounds ``prog[5 : 5 + 2 dof]`` (NaN
    too), or -1; and the largest |value|."""
    N, dof = Q.shape
    reach = 0.0
    for i in range(N):
        for k in range(dof):
            v = Q[i, k]
            if not (prog[5 + k] <= v <= prog[5 + dof + k]):
                return i * dof + k, reach
            reach = max(reach, abs(v))
    return -1, reach


@njit(inline="always", **FLAGS)
def _start(Q, prog):  # fmt: skip
    """Check Q against the program's bounds; ``(bad, T, slow)``: the flat index of the
    first bad value (or -1), the slot scratch (slot nj: the universe, the identity), and
    whether some angle is beyond :data:`SINCOS_FAST_LIMIT` (then libm's sin and cos)."""
    nj = int(prog[0])
    bad, reach = _first_bad(Q, prog)
    slow = not reach * prog[3] + prog[4] < SINCOS_FAST_LIMIT
    T = np.zeros(12 * (nj + 1))
    for e in (0, 5, 10):
        T[12 * nj + e] = 1.0
    return bad, T, slow


@njit(inline="always", **FLAGS)
def _slots(Q, i, prog, T, slow):  # fmt: skip
    """Every slot's pose ``T_base_joint`` of configuration ``Q[i]`` into ``T`` (12 each)."""
    nj, dof = int(prog[0]), int(prog[2])
    o0 = 5 + 2 * dof
    for j in range(nj):
        b = o0 + _SLOT * j
        k, p, col = int(prog[b]), int(prog[b + 1]), int(prog[b + 2])
        m = prog[b + 3 : b + 15]
        c = s = 0.0
        if col >= 0:
            v = Q[i, col] * prog[b + 18] + prog[b + 19]
            if k <= 3 and slow:
                c, s = math.cos(v), math.sin(v)
            elif k <= 3:
                s, c = sincos1(v)
            else:
                c = v
        P = T[12 * (nj if p < 0 else p) :]
        C = T[12 * j :]
        for r in range(3):
            C[4 * r], C[4 * r + 1], C[4 * r + 2], C[4 * r + 3] = _row(
                k, P[4 * r], P[4 * r + 1], P[4 * r + 2], P[4 * r + 3], m, c, s,
                prog[b + 15], prog[b + 16], prog[b + 17],
            )  # fmt: skip


@njit(inline="always", **FLAGS)
def _frame(prog, T, f):  # fmt: skip
    """Output frame f's pose ``T_base_frame`` (a 12-tuple) from the slot poses ``T``."""
    nj, dof = int(prog[0]), int(prog[2])
    b = 5 + 2 * dof + _SLOT * nj + _FRAME * f
    sf = int(prog[b])
    pose = row12(T, 12 * (nj if sf < 0 else sf))
    if prog[b + 1] == 0.0:
        pose = mul34(pose, row12(prog, b + 2))
    return pose


@njit(**FLAGS)
def fk_small(Q, prog, result):  # fmt: skip
    """Poses of the packed plan ``prog`` for every row of Q (N, dof) into ``result``
    (N, F, 4, 4) float64. Returns -1, or the flat index of the first value outside the
    program's bounds (nothing written then)."""
    nf = int(prog[1])
    bad, T, slow = _start(Q, prog)
    if bad >= 0:
        return bad
    out = result.reshape(-1)
    for i in range(Q.shape[0]):
        _slots(Q, i, prog, T, slow)
        for f in range(nf):
            put44(out, (i * nf + f) * 16, _frame(prog, T, f))
    return -1


@njit(**FLAGS)
def poses_small(v, prog, result):  # fmt: skip
    """:func:`fk_small` of one configuration ``v`` (dof,), any strides, into ``result``
    (F, 4, 4)."""
    return fk_small(v[np.newaxis, :], prog, result.reshape((1,) + result.shape))


@njit(**FLAGS)
def relative_small(v, prog, ft, fs, result):  # fmt: skip
    """``T_target_source = T_base_target^-1 @ T_base_source`` of output frames ``ft`` and
    ``fs`` of the packed plan, at configuration ``v`` (dof,), any strides, into ``result``
    (4, 4) float64. Returns -1, or the index of the first value outside the program's
    bounds (nothing written then)."""
    Q = v[np.newaxis, :]
    bad, T, slow = _start(Q, prog)
    if bad >= 0:
        return bad
    _slots(Q, 0, prog, T, slow)
    a = _frame(prog, T, ft)
    b = _frame(prog, T, fs)
    d0, d1, d2 = b[3] - a[3], b[7] - a[7], b[11] - a[11]
    out = result.reshape(-1)
    for r in range(3):  # row r of R_a^T R_b, then (R_a^T (t_b - t_a))_r
        for c in range(3):
            out[4 * r + c] = a[r] * b[c] + a[4 + r] * b[4 + c] + a[8 + r] * b[8 + c]
        out[4 * r + 3] = a[r] * d0 + a[4 + r] * d1 + a[8 + r] * d2
    out[12] = 0.0
    out[13] = 0.0
    out[14] = 0.0
    out[15] = 1.0
    return -1


@njit(**FLAGS)
def jacobian_small(v, prog, chain, f, e, poses, J):  # fmt: skip
    """Every output frame's pose into ``poses`` (F, 4, 4), as :func:`poses_small`, and the
    geometric Jacobian of the origin of output frame ``f`` into ``J`` (6, dof): for each
    slot of ``chain`` (the driven joints between the base and f, any order) its column
    ``(a x (p - o), a)`` (revolute) or ``(a, 0)`` (prismatic), times its multiplier, added
    to its value column; ``a = R_joint k`` the axis and ``o`` the joint origin in the base
    frame, ``p`` the frame's origin. With ``e >= 0`` both halves are rotated by ``R_e^T``
    (expressed in output frame e's axes). Returns -1, or the index of the first value
    outside the program's bounds (nothing written then)."""
    Q = v[np.newaxis, :]
    bad, T, slow = _start(Q, prog)
    if bad >= 0:
        return bad
    _slots(Q, 0, prog, T, slow)
    nf, dof = int(prog[1]), int(prog[2])
    P = poses.reshape(-1)
    for k in range(nf):
        put44(P, 16 * k, _frame(prog, T, k))
    px, py, pz = P[16 * f + 3], P[16 * f + 7], P[16 * f + 11]
    W = J.reshape(-1)
    W[:] = 0.0
    o0 = 5 + 2 * dof
    for q in range(chain.shape[0]):
        j = chain[q]
        b = o0 + _SLOT * j
        k, c, mu = int(prog[b]), int(prog[b + 2]), prog[b + 18]
        kx, ky, kz = prog[b + 15], prog[b + 16], prog[b + 17]
        t = 12 * j
        ax = T[t] * kx + T[t + 1] * ky + T[t + 2] * kz
        ay = T[t + 4] * kx + T[t + 5] * ky + T[t + 6] * kz
        az = T[t + 8] * kx + T[t + 9] * ky + T[t + 10] * kz
        if k <= 3:  # revolute: (a x (p - o), a)
            dx, dy, dz = px - T[t + 3], py - T[t + 7], pz - T[t + 11]
            W[c] += mu * (ay * dz - az * dy)
            W[dof + c] += mu * (az * dx - ax * dz)
            W[2 * dof + c] += mu * (ax * dy - ay * dx)
            W[3 * dof + c] += mu * ax
            W[4 * dof + c] += mu * ay
            W[5 * dof + c] += mu * az
        else:  # prismatic: (a, 0)
            W[c] += mu * ax
            W[dof + c] += mu * ay
            W[2 * dof + c] += mu * az
    if e >= 0:
        E = 16 * e
        for h in range(2):
            for c in range(dof):
                x = W[(3 * h) * dof + c]
                y = W[(3 * h + 1) * dof + c]
                z = W[(3 * h + 2) * dof + c]
                for m in range(3):  # (R^T w)_m = sum_r R[r, m] w_r
                    W[(3 * h + m) * dof + c] = P[E + m] * x + P[E + 4 + m] * y + P[E + 8 + m] * z
    return -1


@njit(**FLAGS)
def relative_items(t, prog, ft, fs, result):  # fmt: skip
    """:func:`relative_small` of joint values given as a tuple of dof floats (a dict's
    values, in order): the call's own unboxing converts them, no array is built first."""
    v = np.empty(len(t))
    for k in range(len(t)):
        v[k] = t[k]
    return relative_small(v, prog, ft, fs, result)


@njit(**FLAGS)
def poses_inverses_small(v, prog, result):  # fmt: skip
    """:func:`poses_small` into ``result[0]`` (F, 4, 4) and each pose's inverse
    ``[R^T | -R^T t]`` into ``result[1]``, for one configuration ``v`` (dof,)."""
    Q = v[np.newaxis, :]
    bad, T, slow = _start(Q, prog)
    if bad >= 0:
        return bad
    _slots(Q, 0, prog, T, slow)
    nf = int(prog[1])
    out = result.reshape(-1)
    for f in range(nf):
        a = _frame(prog, T, f)
        put44(out, 16 * f, a)
        o = 16 * (nf + f)
        for r in range(3):  # row r of R^T, then -(R^T t)_r
            out[o + 4 * r] = a[r]
            out[o + 4 * r + 1] = a[4 + r]
            out[o + 4 * r + 2] = a[8 + r]
            out[o + 4 * r + 3] = -(a[r] * a[3] + a[4 + r] * a[7] + a[8 + r] * a[11])
        out[o + 12] = 0.0
        out[o + 13] = 0.0
        out[o + 14] = 0.0
        out[o + 15] = 1.0
    return -1
