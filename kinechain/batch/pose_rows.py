"""Pose rows for tables: positions and quaternions of many poses, compiled.

:func:`pose_rows` turns the (N, F, 4, 4) poses of :func:`~kinechain.batch.fk.fk_batch`
into seven rows per frame, ``x, y, z`` [m] and the unit quaternion ``qx, qy, qz, qw``
(``qw >= 0``), each row contiguous so a table column is a view. The quaternion is
:func:`kinechain.rotation.quaternion_from_entries` compiled with numba: bit-identical to
:meth:`Transform.quaternion_xyzw` for rotations within
:data:`~kinechain.rotation.QUATERNION_ORTHOGONALITY_TOLERANCE` of SO(3), which every
``fk_batch`` pose is (its rotations are products of exact rotations, re-projected where
the chain is deep).

Importing this module raises ``ImportError`` when numba is missing.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numba import njit

import kinechain.batch.notice as notice
from kinechain.batch.kernel_math import FLAGS
from kinechain.errors import ShapeError
from kinechain.rotation import quaternion_from_entries

__all__ = ["POSE_ROW_FIELDS", "pose_rows"]

#: The seven rows per frame, in order: position [m], then unit quaternion (x, y, z, w).
POSE_ROW_FIELDS = ("x", "y", "z", "qx", "qy", "qz", "qw")

notice.install()

_quaternion = njit(inline="always", **FLAGS)(quaternion_from_entries)


@njit(**FLAGS)
def _pose_rows(M: Any, out: Any) -> None:  # pragma: no cover - compiled
    for n in range(M.shape[0]):
        for f in range(M.shape[1]):
            T = M[n, f]
            out[f, 0, n] = T[0, 3]
            out[f, 1, n] = T[1, 3]
            out[f, 2, n] = T[2, 3]
            x, y, z, w = _quaternion(
                (float(T[0, 0]), float(T[0, 1]), float(T[0, 2])),
                (float(T[1, 0]), float(T[1, 1]), float(T[1, 2])),
                (float(T[2, 0]), float(T[2, 1]), float(T[2, 2])),
            )
            out[f, 3, n] = x
            out[f, 4, n] = y
            out[f, 5, n] = z
            out[f, 6, n] = w


def pose_rows(M: Any) -> np.ndarray:
    """Seven float64 rows per frame from poses ``M`` of shape (N, F, 4, 4).

    Args:
        M: ``T_base_frame`` poses [m], float64 or float32, e.g. ``fk_batch``'s result.

    Returns:
        Array of shape (F, 7, N), float64: per frame the rows :data:`POSE_ROW_FIELDS`.

    Raises:
        ShapeError: ``M`` not of shape (N, F, 4, 4) or not float64/float32.
    """
    A = np.asarray(M)
    if A.ndim != 4 or A.shape[2:] != (4, 4) or A.dtype not in (np.float64, np.float32):
        raise ShapeError(
            f"pose_rows takes float poses of shape (N, F, 4, 4), got {A.dtype} {A.shape}"
        )
    out = np.empty((A.shape[1], 7, A.shape[0]))
    if A.size:
        _pose_rows(np.ascontiguousarray(A), out)
    return out
