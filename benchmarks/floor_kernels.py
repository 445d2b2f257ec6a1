"""Benchmark-only numba kernels: the floors ``benchmarks/floors.py`` times kinechain against.

* :func:`write_bound`: fill a flat float64 array (an ``fk_batch`` output, (N, L, 4, 4)
  flattened) with values, in parallel over the same chunks of configurations the batch
  kernels use, on the same numba threads. No arithmetic beyond the stores: the time to write
  that output once.
* :func:`jacobian_floor`: the batch forward pass of a frame's chain alone (the chunk kernel of
  :mod:`kinechain.batch.kernels`, the same plan ``jacobian_batch`` builds for that frame, the
  same chunks and threads) plus writing the (N, 6, dof) float64 output, each entry taken from
  the frame's pose (so the pass is not dead code), in 4x4 blocks of vector stores (the
  fastest way kinechain writes); no Jacobian columns.

Both take the kernels' own flat arguments (:func:`kinechain.batch.kernels.plan_args`).
"""

from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np
from numba import njit, prange

import kinechain.batch.kernel_math as kernel_math
from kinechain.batch.kernel_math import CHUNK, FLAGS
from kinechain.batch.kernels import chunk_poses, scratch

KERNEL_MATH = "kinechain/batch/kernel_math.py"

try:
    from kinechain.batch.kernel_math import store4x4
except ImportError:  # an older checkout timed against this one: this checkout's store
    _spec = importlib.util.spec_from_file_location(
        "kinechain_kernel_math_here", Path(__file__).resolve().parents[1] / KERNEL_MATH
    )
    _here = importlib.util.module_from_spec(_spec)
    _spec.loader.exec_module(_here)
    store4x4 = _here.store4x4

#: The chunk kernel's per-joint scratch (older checkouts: (cos, sin) only).
CS_LEN = getattr(kernel_math, "CS_LEN", 2 * CHUNK)


@njit(parallel=True, **FLAGS)
def write_bound(out, per_config):  # fmt: skip
    """out[k] = a value, for every k, chunk by chunk of CHUNK configurations of
    ``per_config`` values each."""
    n = out.shape[0] // per_config
    nchunks = (n + CHUNK - 1) // CHUNK
    for b in prange(nchunks):
        lo = b * CHUNK * per_config
        hi = min(n, (b + 1) * CHUNK) * per_config
        v = float(b)
        for k in range(lo, hi):
            out[k] = v


@njit(parallel=True, **FLAGS)
def jacobian_floor(N, Q, dof, base, has_base, kind, parent, M, axis, col, mul, off, check,
                   thr, slow_trig, fslot, out, threads):  # fmt: skip
    """The chain's forward pass over each chunk, then 6 dof values per configuration
    written to ``out`` (N 6 dof, flat), read from the frame's slot pose; ``threads``:
    numba's thread count (as the batch kernels are given it)."""
    nchunks = (N + CHUNK - 1) // CHUNK
    nj = kind.shape[0]
    w = 6 * dof
    B = 12 * CHUNK
    fb = B * (nj if fslot < 0 else fslot)
    parts = max(1, min(threads, nchunks))
    for p in prange(parts):  # as the batch kernels: one scratch per thread
        S = scratch(nj)
        CS = np.empty(CS_LEN)
        X = np.empty(12)
        none_i = np.zeros(0, np.int64)
        none_f = np.zeros(0)
        none_b = np.zeros(0, np.bool_)
        for b in range(p * nchunks // parts, (p + 1) * nchunks // parts):
            i0 = b * CHUNK
            n = min(CHUNK, N - i0)
            chunk_poses(i0, n, Q, dof, base, has_base, kind, parent, M, axis, col, mul, off,
                        check, none_i, none_f, none_b, none_b, thr, slow_trig, none_f, S, CS,
                        X)  # fmt: skip
            n4 = n - n % 4
            w4 = w - w % 4
            for i in range(0, n4, 4):  # as fk_batch writes its output: 4x4 vector blocks
                o = (i0 + i) * w
                for e in range(0, w4, 4):
                    store4x4(S, fb + (e % 12) * CHUNK + i, CHUNK, out, o + e, w)
                for k in range(4):
                    for e in range(w4, w):
                        out[o + k * w + e] = S[fb + (e % 12) * CHUNK + i + k]
            for i in range(n4, n):
                o = (i0 + i) * w
                for e in range(w):
                    out[o + e] = S[fb + (e % 12) * CHUNK + i]
