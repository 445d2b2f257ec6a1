"""The solver's arithmetic: Levenberg-Marquardt on one frame's pose, target by target.

Everything here is plain Python on numpy arrays and floats, written so that numba compiles
it unchanged: each function is compiled (``njit``, nogil, cached) when numba imports, the
one backend choice of :func:`kinechain.batch.backend.numba_available`, and runs as it is
(the same algorithm, slower) without numba. :mod:`kinechain.ik.parallel` adds the loop over
targets in parallel.

The packed program ``prog`` (float64, :func:`kinechain.ik.problem.pack_chain`) holds the
frame's chain only: ``[nj, frame slot, frame placement (12)]`` then :data:`SLOT` entries per
slot, parents before children: kind (``RX``..``PU`` of :mod:`kinechain.layout.joint_types`,
``FREE`` for a held floating base, the identity), parent slot (-1: the base), driving column
of the value vector (-1: none), ``T_parent_joint`` (rows of its 3x4), the unit axis in the
joint frame, multiplier and offset (joint value = multiplier x value[column] + offset).

One attempt (:func:`_attempt`) from a start ``v`` (dof,) [rad or m]:

* residual ``r = (p_t - p, w (log(R_t R^T)))`` in the base frame's axes ([m], [rad] scaled
  by the orientation weight ``w``; ``w = 0``: position only), ``E = |r|^2 / 2``;
* the geometric Jacobian of the frame's origin in the base frame's axes with respect to the
  free independent values (a mimic joint adds its multiplier times its column to its
  leader's), rotation rows scaled by ``w``;
* the step solves ``(J^T J + lambda I) dq = J^T r`` by Cholesky, with Sugihara's damping
  ``lambda = mu (E + W_N)`` (large far from the target, vanishing at it: Gauss-Newton's
  quadratic convergence near a solution, bounded steps near singularities), ``mu`` divided
  on an accepted step and multiplied on a rejected one;
* every trial value is clamped into ``[lower, upper]``; a joint without limits (a continuous
  joint, a planar yaw) is wrapped into ``[-pi, pi)``; a joint at a bound whose step points
  beyond it is left out of that step (its column zeroed, the step solved again), so the
  others move along the bound instead of the whole step shrinking against it;
* past the tolerances, :data:`POLISH_STEPS` more steps (kept only when they lower the
  error): the answers lie far inside the tolerances;
* the attempt ends converged, after ``cfg[iters]`` iterations, or stalled (``mu`` past
  :data:`MU_MAX`, or the error still above :data:`PROGRESS` times its value
  :data:`PROGRESS_WINDOW` iterations earlier); the caller then restarts from a random
  value. The weighted mode, stalled with the orientation out of reach, goes on with the
  position alone from there.

Random restarts draw from the sampling bounds with a Park-Miller generator held in a float64
(exact in float64 arithmetic, identical compiled and interpreted, one state per target).
"""

from __future__ import annotations

import math

import numpy as np

from kinechain.batch.backend import numba_available

__all__ = [
    "CFG",
    "COMPILED",
    "HEAD",
    "MU_MAX",
    "PROGRESS",
    "PROGRESS_WINDOW",
    "SLOT",
    "STATS",
    "W_N",
    "CFG_SIZE",
    "MU_DOWN",
    "MU_START",
    "MU_UP",
    "chain_pose",
    "solve_rows",
    "solve_rows_parallel",
]

#: Whether these functions are compiled (numba) or interpreted (the numpy fallback).
COMPILED = numba_available()

if COMPILED:
    from numba import njit

    import kinechain.batch.notice as notice
    from kinechain.batch.kernel_math import FLAGS

    notice.install()

    def kernel(f):  # noqa: ANN001, ANN202
        """``f`` compiled with the batch kernels' flags."""
        return njit(**FLAGS)(f)
else:

    def kernel(f):  # noqa: ANN001, ANN202
        """``f`` as it is: numba is not installed."""
        return f


#: Entries per slot in the packed program.
SLOT = 20
#: Header entries of the packed program: nj, frame slot, frame placement (12).
HEAD = 14
#: Sugihara's bias of the damping, ``lambda = mu (E + W_N)`` [m^2]: keeps steps bounded
#: where the Jacobian is singular and E is small.
W_N = 1e-4
#: Iterations taken past the tolerances, each kept only if it lowers the error (near a
#: solution Gauss-Newton squares the error: 1e-7 m becomes ~1e-14 m).
POLISH_STEPS = 2
#: Damping multiplier past which an attempt is stalled [dimensionless].
MU_MAX = 1e8
#: Smallest damping multiplier [dimensionless].
MU_MIN = 1e-6
#: An attempt is stalled when its error did not fall below PROGRESS times its value
#: PROGRESS_WINDOW iterations earlier [dimensionless, iterations].
PROGRESS = 0.1
PROGRESS_WINDOW = 6
#: Indices of the settings array ``cfg``.
CFG = {
    "tol_p": 0,  # position tolerance [m]
    "tol_r": 1,  # rotation tolerance [rad]
    "w": 2,  # orientation weight [m/rad]; 0: position only
    "need_r": 3,  # 1: rotation must be within tol_r; 0: not (position only, weighted)
    "iters": 4,  # iterations per attempt
    "restarts": 5,  # restarts per call
    "skip_start": 6,  # 1: no attempt from the given values (a continued search)
    "max_total": 7,  # iterations over all attempts of a target
    "w_n": 8,  # W_N
    "mu_up": 9,  # damping multiplier on a rejected step
    "mu_down": 10,  # on an accepted step
    "progress": 11,  # PROGRESS
    "window": 12,  # PROGRESS_WINDOW
    "mu0": 13,  # the damping multiplier an attempt starts with
}
#: Length of the settings array.
CFG_SIZE = 14
#: Damping multiplier at the start of an attempt, and its factors on a rejected and on an
#: accepted step [dimensionless].
MU_START = 1.0
MU_UP = 8.0
MU_DOWN = 0.25
#: Columns of the per-target statistics: position error [m], rotation error [rad],
#: iterations, restarts, converged (1/0), best E, generator state.
STATS = 7


@kernel
def _compose(P, pb, m, mb, kind, x, ax, ay, az, C, cb):  # fmt: skip
    """C[cb : cb + 12] = P[pb : pb + 12] @ m[mb : mb + 12] @ motion(kind, x about/along
    (ax, ay, az)), row by row (offsets, not slices: no view per slot)."""
    c, s = math.cos(x), math.sin(x)
    u = 1.0 - c
    R00, R01, R02 = c + u * ax * ax, u * ax * ay - s * az, u * ax * az + s * ay
    R10, R11, R12 = u * ax * ay + s * az, c + u * ay * ay, u * ay * az - s * ax
    R20, R21, R22 = u * ax * az - s * ay, u * ay * az + s * ax, c + u * az * az
    m0, m1, m2, m3 = m[mb], m[mb + 1], m[mb + 2], m[mb + 3]
    m4, m5, m6, m7 = m[mb + 4], m[mb + 5], m[mb + 6], m[mb + 7]
    m8, m9, m10, m11 = m[mb + 8], m[mb + 9], m[mb + 10], m[mb + 11]
    for r in range(3):
        q = pb + 4 * r
        p0, p1, p2, p3 = P[q], P[q + 1], P[q + 2], P[q + 3]
        a0 = p0 * m0 + p1 * m4 + p2 * m8
        a1 = p0 * m1 + p1 * m5 + p2 * m9
        a2 = p0 * m2 + p1 * m6 + p2 * m10
        a3 = p0 * m3 + p1 * m7 + p2 * m11 + p3
        e = cb + 4 * r
        if kind <= 3:  # revolute about the unit axis: a_R @ Rodrigues(axis, x)
            C[e] = a0 * R00 + a1 * R10 + a2 * R20
            C[e + 1] = a0 * R01 + a1 * R11 + a2 * R21
            C[e + 2] = a0 * R02 + a1 * R12 + a2 * R22
            C[e + 3] = a3
        else:  # prismatic along the axis; a held floating base (kind FREE): the identity
            d = x if kind <= 7 else 0.0
            C[e], C[e + 1], C[e + 2] = a0, a1, a2
            C[e + 3] = a3 + d * (a0 * ax + a1 * ay + a2 * az)


@kernel
def _frame_pose(prog, v, T, F):  # fmt: skip
    """Every slot's pose ``T_base_joint`` of values ``v`` into T ((nj + 1) x 12; slot nj is
    the base, the identity) and the frame's ``T_base_frame`` into F (12)."""
    nj = int(prog[0])
    for e in range(12):
        T[12 * nj + e] = 0.0
    T[12 * nj] = T[12 * nj + 5] = T[12 * nj + 10] = 1.0
    for j in range(nj):
        b = HEAD + SLOT * j
        kind, p, col = int(prog[b]), int(prog[b + 1]), int(prog[b + 2])
        x = 0.0
        if col >= 0:
            x = prog[b + 18] * v[col] + prog[b + 19]
        pb = 12 * (nj if p < 0 else p)
        _compose(T, pb, prog, b + 3, kind, x, prog[b + 15], prog[b + 16], prog[b + 17], T, 12 * j)
    fs = int(prog[1])
    _compose(T, 12 * (nj if fs < 0 else fs), prog, 2, 8, 0.0, 0.0, 0.0, 1.0, F, 0)


@kernel
def _log_rotation(M):  # fmt: skip
    """The rotation vector (axis x angle [rad], angle in [0, pi]) of the 3x3 ``M[:9]``
    (row-major) into ``M[9:12]``; returns the angle."""
    sx, sy, sz = 0.5 * (M[7] - M[5]), 0.5 * (M[2] - M[6]), 0.5 * (M[3] - M[1])
    s = math.sqrt(sx * sx + sy * sy + sz * sz)
    c = 0.5 * (M[0] + M[4] + M[8] - 1.0)
    angle = math.atan2(s, c)
    if c > -0.9:  # axis from the skew part, well conditioned here
        k = 1.0 if s < 1e-300 else angle / s
        M[9], M[10], M[11] = k * sx, k * sy, k * sz
        return angle
    # near a half turn: the axis from the symmetric part (M + M^T)/2 - c I = (1 - c) a a^T
    d = 1.0 - c
    i = 0
    if M[4] > M[0] and M[4] >= M[8]:
        i = 1
    elif M[8] > M[0] and M[8] > M[4]:
        i = 2
    a = np.empty(3)
    a[i] = math.sqrt(max((M[4 * i] - c) / d, 0.0))
    for j in range(3):
        if j != i:
            a[j] = 0.5 * (M[3 * i + j] + M[3 * j + i]) / (d * a[i])
    n = math.sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2])
    sign = 1.0 if a[0] * sx + a[1] * sy + a[2] * sz >= 0.0 else -1.0
    for j in range(3):
        M[9 + j] = sign * a[j] / n * angle
    return angle


@kernel
def _pose_error(tgt, F, w, r, M):  # fmt: skip
    """Residual r (6) = (p_t - p, w log(R_t R^T)) of pose F (12) against target tgt (12);
    returns (|p_t - p| [m], rotation angle [rad], E = |r|^2 / 2). M: scratch (12)."""
    for k in range(3):
        r[k] = tgt[4 * k + 3] - F[4 * k + 3]
    for i in range(3):  # (R_t R^T)_ij = sum_k Rt_ik R_jk
        for j in range(3):
            M[3 * i + j] = (
                tgt[4 * i] * F[4 * j]
                + tgt[4 * i + 1] * F[4 * j + 1]
                + tgt[4 * i + 2] * F[4 * j + 2]
            )
    angle = _log_rotation(M)
    for k in range(3):
        r[3 + k] = w * M[9 + k]
    pe = math.sqrt(r[0] * r[0] + r[1] * r[1] + r[2] * r[2])
    E = 0.0
    for k in range(6):
        E += 0.5 * r[k] * r[k]
    return pe, angle, E


@kernel
def _jacobian(prog, T, F, fidx, n, w, J):  # fmt: skip
    """J (6 x n, row-major): the frame origin's geometric Jacobian in the base axes with
    respect to the free values (``fidx[column]``: their index, -1 for a held one), rotation
    rows times w."""
    for e in range(6 * n):
        J[e] = 0.0
    nj = int(prog[0])
    px, py, pz = F[3], F[7], F[11]
    for j in range(nj):
        b = HEAD + SLOT * j
        kind, col = int(prog[b]), int(prog[b + 2])
        if col < 0 or kind > 7:
            continue
        c = fidx[col]
        if c < 0:
            continue
        mu = prog[b + 18]
        kx, ky, kz = prog[b + 15], prog[b + 16], prog[b + 17]
        t = 12 * j
        ax = T[t] * kx + T[t + 1] * ky + T[t + 2] * kz
        ay = T[t + 4] * kx + T[t + 5] * ky + T[t + 6] * kz
        az = T[t + 8] * kx + T[t + 9] * ky + T[t + 10] * kz
        if kind <= 3:  # revolute: (a x (p - o), a)
            dx, dy, dz = px - T[t + 3], py - T[t + 7], pz - T[t + 11]
            J[c] += mu * (ay * dz - az * dy)
            J[n + c] += mu * (az * dx - ax * dz)
            J[2 * n + c] += mu * (ax * dy - ay * dx)
            J[3 * n + c] += w * mu * ax
            J[4 * n + c] += w * mu * ay
            J[5 * n + c] += w * mu * az
        else:  # prismatic: (a, 0)
            J[c] += mu * ax
            J[n + c] += mu * ay
            J[2 * n + c] += mu * az


@kernel
def _step(J, r, n, lam, A, g, dq):  # fmt: skip
    """dq (n) solving (J^T J + lam I) dq = J^T r by Cholesky (A: n x n scratch, g: n);
    returns False when the factorisation fails (never for lam > 0 and finite J)."""
    for i in range(n):
        s = 0.0
        for k in range(6):
            s += J[k * n + i] * r[k]
        g[i] = s
        for j in range(i + 1):
            s = 0.0
            for k in range(6):
                s += J[k * n + i] * J[k * n + j]
            A[i * n + j] = s
        A[i * n + i] += lam
    for i in range(n):  # A = L L^T in place (lower triangle)
        for j in range(i + 1):
            s = A[i * n + j]
            for k in range(j):
                s -= A[i * n + k] * A[j * n + k]
            if i == j:
                if not s > 0.0:
                    return False
                A[i * n + i] = math.sqrt(s)
            else:
                A[i * n + j] = s / A[j * n + j]
    for i in range(n):  # L y = g
        s = g[i]
        for k in range(i):
            s -= A[i * n + k] * dq[k]
        dq[i] = s / A[i * n + i]
    for i in range(n - 1, -1, -1):  # L^T dq = y
        s = dq[i]
        for k in range(i + 1, n):
            s -= A[k * n + i] * dq[k]
        dq[i] = s / A[i * n + i]
    return True


@kernel
def _bounded(x, lo, hi):  # fmt: skip
    """x clamped into [lo, hi]; wrapped into [-pi, pi) where the joint has no limits."""
    if lo == -math.inf and hi == math.inf:
        return x - 2.0 * math.pi * math.floor((x + math.pi) / (2.0 * math.pi))
    return min(max(x, lo), hi)


@kernel
def _done(pe, re, cfg, w):  # fmt: skip
    """Whether an attempt may stop: the position within tol_p and the rotation within tol_r
    (orientation weight w = 0: the position alone)."""
    return pe <= cfg[0] and (re <= cfg[1] or w == 0.0)


@kernel
def _reached(pe, re, cfg):  # fmt: skip
    """Whether a pose is an answer: within tol_p and, in pose mode, within tol_r."""
    return pe <= cfg[0] and (cfg[3] == 0.0 or re <= cfg[1])


@kernel
def _attempt(prog, tgt, v, cols, fidx, lo, hi, cfg, S):  # fmt: skip
    """One Levenberg-Marquardt descent from v (dof,), updated in place to the best value
    found. ``cols``: the free columns on the chain; S: a scratch of :func:`_scratch_size`.
    Returns (position error [m], rotation error [rad], E, iterations, converged)."""
    n, dof, nj = cols.shape[0], v.shape[0], int(prog[0])
    w = cfg[2]
    L = 12 * (nj + 1)
    TT = S[: 2 * L]  # the slot poses of v and of the trial, in turn
    o = 2 * L
    F, r, J = S[o : o + 12], S[o + 12 : o + 18], S[o + 18 : o + 18 + 6 * n]
    o += 18 + 6 * n
    A, g, dq = S[o : o + n * n], S[o + n * n : o + n * n + n], S[o + n * n + n : o + n * n + 2 * n]
    o += n * n + 2 * n
    trial = S[o : o + dof]
    o += dof
    r2, F2, M = S[o : o + 6], S[o + 6 : o + 18], S[o + 18 : o + 30]
    cur = 0
    _frame_pose(prog, v, TT[:L], F)
    pe, re, E = _pose_error(tgt, F, w, r, M)
    mu = cfg[13]
    stalled = False
    window = E
    it = polish = 0
    limit = cfg[4]
    while n > 0:
        if it >= limit or mu > MU_MAX or stalled:
            if w == 0.0 or cfg[3] != 0.0 or _reached(pe, re, cfg) or limit > cfg[4]:
                break
            # weighted: the orientation went as far as it goes; now the position alone,
            # from here (damped steps change the orientation no more than they must)
            w = 0.0
            pe, re, E = _pose_error(tgt, F, w, r, M)
            mu, window, polish, stalled, limit = cfg[13], E, 0, False, it + cfg[4]
        done = _done(pe, re, cfg, w)
        if done:  # a Gauss-Newton step or two more: far inside the tolerances
            if polish >= POLISH_STEPS:
                break
            polish += 1
        it += 1
        T = TT[cur * L : cur * L + L]
        _jacobian(prog, T, F, fidx, n, w, J)
        lam = mu * (E + cfg[8])
        _step(J, r, n, lam, A, g, dq)
        blocked = False  # a joint at a bound stepping beyond it: out of this step
        for i in range(n):
            c = cols[i]
            x = v[c] + dq[i]
            if (x < lo[c] and v[c] <= lo[c]) or (x > hi[c] and v[c] >= hi[c]):
                blocked = True
                for k in range(6):
                    J[k * n + i] = 0.0
        if blocked:
            _step(J, r, n, lam, A, g, dq)
        for k in range(dof):
            trial[k] = v[k]
        for i in range(n):
            c = cols[i]
            trial[c] = _bounded(v[c] + dq[i], lo[c], hi[c])
        U = TT[(1 - cur) * L : (1 - cur) * L + L]
        _frame_pose(prog, trial, U, F2)
        pe2, re2, E2 = _pose_error(tgt, F2, w, r2, M)
        if E2 < E and (not done or _done(pe2, re2, cfg, w)):  # accept: U holds its poses
            cur = 1 - cur
            for k in range(dof):
                v[k] = trial[k]
            for k in range(6):
                r[k] = r2[k]
            for k in range(12):
                F[k] = F2[k]
            pe, re, E = pe2, re2, E2
            mu = max(mu * cfg[10], MU_MIN)
        else:
            mu *= cfg[9]
        if it % int(cfg[12]) == 0 and not done:
            stalled = E > cfg[11] * window
            window = E
    return pe, re, E, it, _reached(pe, re, cfg)


@kernel
def _scratch_size(nj, n, dof):  # fmt: skip
    """Length of the float64 scratch :func:`_attempt` takes."""
    return 24 * (nj + 1) + 48 + 6 * n + n * n + 2 * n + dof


@kernel
def _uniform(state):  # fmt: skip
    """(next state, a uniform number in (0, 1)) of the Park-Miller generator."""
    state = (state * 16807.0) % 2147483647.0
    return state, state / 2147483647.0


@kernel
def _solve_row(prog, tgt, v, cols, fidx, lo, hi, slo, shi, cfg, st, S, best):  # fmt: skip
    """Solve one target: an attempt from v (dof,) unless ``cfg[skip_start]``, then random
    restarts (free columns drawn in [slo, shi], held ones kept) until converged, the
    restarts of ``cfg`` are spent or ``cfg[max_total]`` iterations are spent. v ends at the
    best value found (lowest E); st (STATS) carries the best and the generator state
    between calls. best (dof): scratch."""
    dof = v.shape[0]
    total = 0
    restarts = 0
    if cfg[6] == 0.0:  # a fresh target
        pe, re, E, it, ok = _attempt(prog, tgt, v, cols, fidx, lo, hi, cfg, S)
        total += it
        st[0], st[1], st[2], st[3], st[4], st[5] = pe, re, 0.0, 0.0, 1.0 if ok else 0.0, E
    for k in range(dof):
        best[k] = v[k]
    seed = st[6]
    while st[4] == 0.0 and restarts < cfg[5] and total < cfg[7]:
        restarts += 1
        for i in range(cols.shape[0]):
            c = cols[i]
            seed, u = _uniform(seed)
            v[c] = slo[c] + u * (shi[c] - slo[c])
        pe, re, E, it, ok = _attempt(prog, tgt, v, cols, fidx, lo, hi, cfg, S)
        total += it
        if ok or E < st[5]:
            st[0], st[1], st[4], st[5] = pe, re, 1.0 if ok else 0.0, E
            for k in range(dof):
                best[k] = v[k]
        for k in range(dof):  # held values back, for the next draw
            v[k] = best[k]
    for k in range(dof):
        v[k] = best[k]
    st[2] += total
    st[3] += restarts
    st[6] = seed


@kernel
def _solve_range(i0, i1, prog, idx, bounds, cfg, targets, V, stats):  # fmt: skip
    """:func:`_solve_row` for rows ``i0 <= i < i1``."""
    nj, n, dof = int(prog[0]), int(idx[0]), V.shape[1]
    cols, fidx = idx[1 : 1 + n], idx[1 + n : 1 + n + dof]
    lo, hi, slo, shi = bounds[0], bounds[1], bounds[2], bounds[3]
    S = np.empty(_scratch_size(nj, n, dof))
    best = np.empty(dof)
    for i in range(i0, i1):
        _solve_row(prog, targets[i], V[i], cols, fidx, lo, hi, slo, shi, cfg, stats[i], S, best)


@kernel
def solve_rows(prog, idx, bounds, cfg, targets, V, stats):  # fmt: skip
    """Solve every target of ``targets`` (N, 12: rows of ``T_base_frame``'s 3x4 [m]) from the
    starts V (N, dof) [rad or m], replaced by the best values found; ``stats`` (N, STATS)
    receives each target's errors, iterations, restarts and verdict (its generator state,
    column 6, seeds it). ``prog``: the packed chain; ``idx``: ``[n, the n free columns on the
    chain, then each column's free index or -1]``; ``bounds`` (4, dof): limits lower, upper,
    sampling lower, upper; ``cfg``: the settings (:data:`CFG`)."""
    _solve_range(0, targets.shape[0], prog, idx, bounds, cfg, targets, V, stats)


@kernel
def chain_pose(prog, v, F):  # fmt: skip
    """The packed chain's frame pose ``T_base_frame`` (rows of its 3x4, [m]) at values v
    (dof,) [rad or m] into F (12)."""
    T = np.empty(12 * (int(prog[0]) + 1))
    _frame_pose(prog, v, T, F)


#: Targets per parallel task.
TASK = 8

if COMPILED:
    from numba import prange

    @njit(parallel=True, **FLAGS)
    def solve_rows_parallel(prog, idx, bounds, cfg, targets, V, stats):  # fmt: skip
        """:func:`solve_rows` in parallel over tasks of :data:`TASK` targets."""
        N = targets.shape[0]
        for b in prange((N + TASK - 1) // TASK):
            i0 = b * TASK
            _solve_range(i0, min(N, i0 + TASK), prog, idx, bounds, cfg, targets, V, stats)
else:
    solve_rows_parallel = solve_rows
