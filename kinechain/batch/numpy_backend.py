"""The numpy backend of the batch calls: always available, agrees with the compiled one to
float64 rounding.

Struct-of-arrays over a chunk of configurations: the 3x4 pose of a slot over a chunk of
n configurations is a (4, 3, n) array P with ``P[m, r, i] = T_i[r, m]`` (column m of the
3x4, row r, configuration i). A constant right factor H (4x4 affine) then acts as one GEMM
on ``P.reshape(4, 3n)``: ``(T H)[r, m] = sum_k T[r, k] H[k, m]``, so ``P' = H^T @ P``. Each
joint is one such GEMM (its placement) plus a handful of elementwise operations with the
joint's (cos, sin) or displacement.

Memory: besides the output, at most ``(joints + 3) x 12 x chunk`` doubles of scratch, the
chunk sized to stay below the output.
"""

from __future__ import annotations

from collections.abc import Iterator
from typing import Any

import numpy as np

import kinechain.constants as constants
from kinechain.batch.plan import BatchPlan
from kinechain.layout.joint_types import FREE, PU, PX, PY, PZ, REVOLUTE_KINDS, RU, RX, RY, RZ
from kinechain.transform import reproject_rotation

__all__ = [
    "NUMPY_CHUNK",
    "NUMPY_MIN_CHUNK",
    "NumpyProgram",
    "Scratch",
    "chunk_poses",
    "fk_numpy",
    "slot_poses",
]

#: Configurations per chunk of the numpy backend (at most): its scratch stays a few MB.
NUMPY_CHUNK = 2048
#: The smallest chunk the numpy backend takes when N allows (fewer calls per configuration).
NUMPY_MIN_CHUNK = 256

#: The plane an aligned revolute joint rotates: new u = c A_u + s A_v, new v = c A_v - s A_u.
_PLANE = {RX: (1, 2), RY: (2, 0), RZ: (0, 1)}


def _affine(rows: np.ndarray) -> np.ndarray:
    """(k, 12) rows of 3x4 poses as the transposed (k, 4, 4) affine matrices H^T."""
    H = np.zeros((len(rows), 4, 4))
    H[:, :3, :] = rows.reshape(-1, 3, 4)
    H[:, 3, 3] = 1.0
    return np.ascontiguousarray(np.swapaxes(H, 1, 2))


def _extra(plan: BatchPlan, s: int, k: int) -> Any:
    """The constants of slot ``s``'s motion: Rodrigues factors, a plane, an axis, a pose."""
    if k == RU:
        ax = plan.axis[s]
        K0 = np.outer(ax, ax)
        K2 = np.array([[0.0, -ax[2], ax[1]], [ax[2], 0.0, -ax[0]], [-ax[1], ax[0], 0.0]])
        return K0.T.copy(), (np.eye(3) - K0).T.copy(), K2.T.copy()
    if k in _PLANE:
        return _PLANE[k]
    if k == PU:
        return plan.axis[s].copy()
    if k == FREE:
        return plan.placement[s].reshape(3, 4)
    return None


class NumpyProgram:
    """A plan's constants for the numpy backend, computed once per plan (:func:`program`)."""

    def __init__(self, plan: BatchPlan) -> None:
        nj = plan.num_joints
        HT = _affine(plan.placement)
        self.FT = _affine(plan.frame_placement)
        self.driven = np.flatnonzero(plan.column >= 0)
        self.columns = plan.column[self.driven]
        self.mul = plan.multiplier[self.driven, None]
        self.off = plan.offset[self.driven, None]
        self.trivial_mimic = bool((self.mul == 1.0).all() and (self.off == 0.0).all())
        # row of each slot in the (driven, n) value array, -1 for the root free flyer
        row = np.full(nj, -1, np.int64)
        row[self.driven] = np.arange(len(self.driven))
        rev = [s for s in self.driven if plan.kind[s] in REVOLUTE_KINDS]
        self.rev_rows = row[rev]
        rev_row = {int(s): k for k, s in enumerate(rev)}
        self.steps = []
        for s in range(nj):
            k = int(plan.kind[s])
            self.steps.append(
                (s, int(plan.parent[s]), k, HT[s], rev_row.get(s, -1), int(row[s]),
                 _extra(plan, s, k), bool(plan.check[s]))
            )  # fmt: skip
        self.frames = [
            (f, int(plan.frame_slot[f]), bool(plan.frame_identity[f]), bool(plan.frame_check[f]))
            for f in range(len(plan.frames))
        ]


def program(plan: BatchPlan) -> NumpyProgram:
    """The plan's :class:`NumpyProgram` (built once, cached on the plan)."""
    return plan.derived("numpy", lambda: NumpyProgram(plan))


class Scratch:
    """Buffers of one chunk size n: every slot's pose, the universe, work space."""

    def __init__(self, nj: int, n: int) -> None:
        self.n = n
        self.slots = np.empty((nj, 4, 3, n))
        self.universe = np.zeros((4, 3, n))
        for r in range(3):
            self.universe[r, r] = 1.0
        self.work = np.empty((3, 3, n))
        self.frame = np.empty((4, 3, n))


def chunk_size(plan: BatchPlan, N: int, out_doubles_per_config: int) -> int:
    """Configurations per numpy chunk: the scratch (~(nj + 3) x 12 x chunk doubles) stays
    below the output once N is large, within [NUMPY_MIN_CHUNK, NUMPY_CHUNK]."""
    fit = (out_doubles_per_config * N) // (12 * (plan.num_joints + 3))
    return max(NUMPY_MIN_CHUNK, min(NUMPY_CHUNK, fit))


def fk_numpy(plan: BatchPlan, Q: np.ndarray, base: np.ndarray | None, out: np.ndarray) -> None:
    """Evaluate ``plan`` for every row of ``Q`` (N, dof) into ``out`` (N, F, 4, 4);
    ``base``: (N, 12) rows of 3x4 base poses or ``None`` (identity)."""
    prog = program(plan)
    out[:, :, 3, :3] = 0.0
    out[:, :, 3, 3] = 1.0
    for i0, i1, scratch in chunk_poses(plan, Q, base, 16 * len(plan.frames)):
        _write_frames(prog, scratch, out[i0:i1])


def chunk_poses(
    plan: BatchPlan, Q: np.ndarray, base: np.ndarray | None, out_doubles_per_config: int
) -> Iterator[tuple[int, int, Scratch]]:
    """The rows of ``Q`` (N, dof) in chunks (:func:`chunk_size`): ``(i0, i1, scratch)``
    per chunk, ``scratch.slots`` holding every slot's pose for rows ``i0:i1`` (``base`` as
    :func:`fk_numpy`). The scratch is reused while the chunk size stays the same."""
    N = Q.shape[0]
    prog = program(plan)
    chunk = chunk_size(plan, N, out_doubles_per_config)
    scratch: Scratch | None = None
    for i0 in range(0, N, chunk):
        i1 = min(N, i0 + chunk)
        if scratch is None or scratch.n != i1 - i0:
            scratch = Scratch(plan.num_joints, i1 - i0)
        slot_poses(prog, Q[i0:i1], base, i0, scratch)
        yield i0, i1, scratch


def slot_poses(
    prog: NumpyProgram, Q: np.ndarray, base: np.ndarray | None, i0: int, scratch: Scratch
) -> None:
    """Every slot's pose for the chunk ``Q`` (rows i0.. of the batch) into ``scratch.slots``."""
    n = Q.shape[0]
    thr = constants.REPROJECT_THRESHOLD
    # joint values of the driven slots, (driven, n); mimic joints from their leader's column
    vals = Q[:, prog.columns].T
    if not prog.trivial_mimic:
        vals = vals * prog.mul + prog.off
    rv = vals[prog.rev_rows]
    cos, sin = np.cos(rv), np.sin(rv)
    for s, p, k, HT, rrow, vrow, extra, check in prog.steps:
        P = scratch.universe if p < 0 else scratch.slots[p]
        C = scratch.slots[s]
        np.matmul(HT, P.reshape(4, 3 * n), out=C.reshape(4, 3 * n))  # A = T_parent @ M
        if rrow >= 0:
            _rotate(C, k, extra, cos[rrow], sin[rrow], scratch.work)
        elif k in (PX, PY, PZ):
            C[3] += C[k - PX] * vals[vrow]  # t = A_t + d A_axis
        elif k == PU:
            C[3] += (extra[0] * C[0] + extra[1] * C[1] + extra[2] * C[2]) * vals[vrow]
        elif k == FREE and base is not None:  # parent: universe. child = placement @ base
            B = base[i0 : i0 + n].reshape(n, 3, 4).transpose(2, 1, 0)
            C[...] = np.einsum("rk,mki->mri", extra[:, :3], B)
            C[3] += extra[:, 3, None]
        if check:
            guard(C, thr)


def _rotate(C: np.ndarray, k: int, extra: Any, c: np.ndarray, si: np.ndarray, work: np.ndarray):
    """C (4, 3, n) <- C @ R(angle) for a revolute slot of kind ``k``, in place."""
    n = C.shape[2]
    if k == RU:  # columns of A @ R, R = K0 + c K1 + s K2 (Rodrigues)
        K0T, K1T, K2T = extra
        A = C[:3].reshape(3, 3 * n)
        w = work.reshape(3, 3 * n)
        np.matmul(K0T, A, out=w)
        work[...] += (K1T @ A).reshape(3, 3, n) * c
        work[...] += (K2T @ A).reshape(3, 3, n) * si
        C[:3] = work
        return
    u, v = extra
    a, b = C[u] * c + C[v] * si, C[v] * c - C[u] * si  # new u = c A_u + s A_v, v = c A_v - s A_u
    C[u], C[v] = a, b


def _write_frames(prog: NumpyProgram, scratch: Scratch, out: np.ndarray) -> None:
    """Each frame's pose (slot pose @ frame placement) into ``out`` (n, F, 4, 4) rows 0-2."""
    n3 = 3 * scratch.n
    G = scratch.frame
    thr = constants.REPROJECT_THRESHOLD
    for f, s, ident, check in prog.frames:
        P = scratch.universe if s < 0 else scratch.slots[s]
        if not ident or check:
            np.matmul(prog.FT[f], P.reshape(4, n3), out=G.reshape(4, n3))
            if check:
                guard(G, thr)
            P = G
        out[:, f, :3, :] = P.transpose(2, 1, 0)


def guard(P: np.ndarray, thr: float) -> None:
    """Measure ``||R^T R - I||_F`` of every pose in P (4, 3, n); re-project past ``thr``."""
    R = P[:3].transpose(2, 1, 0)  # (n, 3, 3): R[i, r, m]
    err = np.linalg.norm(np.swapaxes(R, 1, 2) @ R - np.eye(3), axis=(1, 2))
    bad = np.flatnonzero(err > thr)
    if len(bad):
        fixed = reproject_rotation(R[bad])
        P[:3, :, bad] = fixed.transpose(2, 1, 0)
