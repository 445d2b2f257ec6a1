"""The compiled path for a handful of configurations (issue 19: ``fk_batch`` at N = 1).

For a few configurations the chunked kernel of :mod:`kinechain.batch.kernels` is dominated
by its call: numba checks the type of each of its twenty arguments (about 1.8 µs). This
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

from kinechain.batch import notice
from kinechain.batch.kernel_math import FLAGS, SINCOS_FAST_LIMIT, mul34, put44, row12, sincos1
from kinechain.batch.plan import BatchPlan

__all__ = ["SmallProgram", "fk_small", "pack"]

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


@njit(**FLAGS)
def fk_small(Q, prog, result):  # fmt: skip
    """Poses of the packed plan ``prog`` for every row of Q (N, dof) into ``result``
    (N, F, 4, 4) float64. Returns -1, or the flat index of the first value outside the
    program's bounds (nothing written then)."""
    nj, nf, dof = int(prog[0]), int(prog[1]), int(prog[2])
    bad, reach = _first_bad(Q, prog)
    if bad >= 0:
        return bad
    out = result.reshape(-1)
    o0 = 5 + 2 * dof
    slow = not reach * prog[3] + prog[4] < SINCOS_FAST_LIMIT
    T = np.zeros(12 * (nj + 1))  # slot nj: the universe (identity)
    for e in (0, 5, 10):
        T[12 * nj + e] = 1.0
    for i in range(Q.shape[0]):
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
        fb = o0 + _SLOT * nj
        for f in range(nf):
            b = fb + _FRAME * f
            sf = int(prog[b])
            pose = row12(T, 12 * (nj if sf < 0 else sf))
            if prog[b + 1] == 0.0:
                pose = mul34(pose, row12(prog, b + 2))
            put44(out, (i * nf + f) * 16, pose)
    return -1
