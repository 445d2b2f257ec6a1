"""Input checks of the batch calls: joint values ``Q``, base poses, ``out`` and ``dtype``.

Every check names the robot, the first bad row and joint, and the fix; none converts a
value silently (complex, boolean, string and object values are refused). Checks read the
robot's :class:`~kinechain.layout.robot_layout.RobotLayout` only.
"""

from __future__ import annotations

from typing import Any

import numpy as np

import kinechain.checks as checks
import kinechain.constants as constants
from kinechain.batch.plan import LayoutCache
from kinechain.constants import ORTHOGONALITY_TOLERANCE
from kinechain.errors import ConfigurationError, JointLimitError, NotRigidError, ShapeError
from kinechain.layout.joint_types import JOINT_TYPES
from kinechain.layout.limits import LIMIT_SLACK
from kinechain.layout.robot_layout import RobotLayout
from kinechain.transform import reproject_rotation

__all__ = [
    "DTYPES",
    "base_from_xyzquat",
    "bounds",
    "check_base",
    "check_dtype",
    "check_out",
    "check_q",
    "more_rows",
    "raise_bad_q",
]

#: Output dtypes the batch calls write.
DTYPES = (np.dtype(np.float64), np.dtype(np.float32))

#: layout -> (lower, upper with LIMIT_SLACK, -MAX_MAGNITUDE, +MAX_MAGNITUDE) per joint.
BOUNDS = LayoutCache()


def check_q(layout: RobotLayout, Q: Any, check_limits: bool, compiled: bool = False) -> np.ndarray:
    """``Q`` as a C-contiguous float64 (N, dof) array, every value real, finite, within
    ``MAX_MAGNITUDE`` and (with ``check_limits``) within limits; ``compiled`` scans it
    with the numba kernel. The result may be ``Q`` itself: never write to it."""
    dof = layout.dof
    want = f"shape (N, {dof}) in joint_names order"
    A = checks.real_array(Q, f"{layout.robot}: Q", ConfigurationError, want, nested_bools=False)
    if A.ndim != 2 or A.shape[1] != dof:
        hint = " (one configuration: pass Q[None, :])" if A.shape == (dof,) else ""
        raise ConfigurationError(
            f"{layout.robot}: Q must have shape (N, {dof}), joint values in joint_names order "
            f"{list(layout.joint_names)}; got shape {A.shape}{hint}"
        )
    _refuse_bool_items(layout, Q, A)
    A = np.ascontiguousarray(A, dtype=np.float64)
    if not A.flags.writeable:  # one array type for the compiled kernel (no recompilation)
        A = A.copy()
    if A.size == 0:
        return A
    lo, hi = bounds(layout, check_limits)
    if compiled:
        from kinechain.batch.kernels import first_bad_value

        bad = first_bad_value(A, lo, hi) >= 0
    else:
        bad = not ((A >= lo) & (A <= hi)).all()  # NaN fails both comparisons
    if bad:
        raise_bad_q(layout, A, check_limits)
    return A


def _refuse_bool_items(layout: RobotLayout, Q: Any, A: np.ndarray) -> None:
    """A nested sequence mixing booleans with numbers converts them silently: refuse."""
    hit = checks.first_bool(Q) if A.size else None
    if hit is not None:
        (i, j), x = divmod(hit[0], A.shape[1]), hit[1]
        raise ConfigurationError(
            f'{layout.robot}: Q row {i}: joint "{layout.joint_names[j]}" is the boolean {x}; '
            "joint values must be numbers [rad or m], not True/False"
        )


def bounds(layout: RobotLayout, check_limits: bool) -> tuple[np.ndarray, np.ndarray]:
    """Per-joint bounds of Q values: the URDF limits (with ``LIMIT_SLACK``) when
    ``check_limits``, and always ``+-MAX_MAGNITUDE`` (as :meth:`Robot.values`)."""

    def build() -> tuple[np.ndarray, ...]:
        big = constants.MAX_MAGNITUDE
        lo = np.maximum(layout.lower - LIMIT_SLACK, -big)
        hi = np.minimum(layout.upper + LIMIT_SLACK, big)
        full = (np.full(layout.dof, -big), np.full(layout.dof, big))
        for a in (lo, hi) + full:
            a.flags.writeable = False
        return (lo, hi) + full

    lim = BOUNDS.get_or_build(layout, lambda c: True, build)
    return (lim[0], lim[1]) if check_limits else (lim[2], lim[3])


def raise_bad_q(layout: RobotLayout, A: np.ndarray, check_limits: bool) -> None:
    """Raise for the first bad row: non-finite values first, then magnitude, then limits."""
    name, joints = layout.robot, layout.joint_names
    bad = ~np.isfinite(A)
    if bad.any():
        i, k, rows = _first_bad(bad)
        raise ConfigurationError(
            f'{name}: Q row {i}: joint "{joints[k]}" has value {A[i, k]}; '
            f"values must be finite{more_rows(rows)}"
        )
    big = constants.MAX_MAGNITUDE
    bad = np.abs(A) > big
    if bad.any():
        i, k, rows = _first_bad(bad)
        raise ConfigurationError(
            f'{name}: Q row {i}: joint "{joints[k]}" = {A[i, k]:.6g} is '
            f"beyond MAX_MAGNITUDE = {big:g}; forward kinematics would overflow{more_rows(rows)}"
        )
    if check_limits:
        lo, hi = bounds(layout, True)
        bad = (A < lo) | (A > hi)
        if bad.any():
            i, k, rows = _first_bad(bad)
            n = joints[k]
            unit = JOINT_TYPES[layout.joints[n].type].unit
            raise JointLimitError(
                f'{name}: Q row {i}: joint "{n}" = {A[i, k]:.6g} is outside its limits '
                f"[{layout.lower[k]:.6g}, {layout.upper[k]:.6g}] ({unit}){more_rows(rows)}; "
                "pass check_limits=False to accept it"
            )


def _first_bad(bad: np.ndarray) -> tuple[int, int, np.ndarray]:
    """(row, column) of the first True of ``bad`` (N, dof), and every row with one."""
    rows = np.flatnonzero(bad.any(axis=1))
    i = int(rows[0])
    return i, int(np.flatnonzero(bad[i])[0]), rows


def more_rows(rows: np.ndarray) -> str:
    """`` (rows with bad values: ...; n in all)`` when more than one row is bad, else ``""``."""
    if len(rows) <= 1:
        return ""
    listed = ", ".join(str(int(r)) for r in rows[:10])
    more = ", ..." if len(rows) > 10 else ""
    return f" (rows with bad values: {listed}{more}; {len(rows)} in all)"


def check_base(layout: RobotLayout, base_poses: Any, n: int) -> np.ndarray | None:
    """``base_poses`` as (N, 12) rows of 3x4 ``T_base_root`` [m], or ``None`` (identity)."""
    if base_poses is None:
        return None
    if not layout.floating_base:
        raise ConfigurationError(
            f"{layout.robot} has a fixed base; load it with floating_base=True to set base_poses"
        )
    what = f"{layout.robot}: base_poses"
    want = f"shape ({n}, 4, 4) or ({n}, 7)"
    B = np.asarray(checks.real_array(base_poses, what, ConfigurationError, want), np.float64)
    if B.shape == (n, 7):
        return base_from_xyzquat(B, what)
    if B.shape != (n, 4, 4):
        raise ConfigurationError(
            f"{what} must have shape ({n}, 4, 4) (T_{layout.base_frame}_{layout.link_names[0]}) "
            f"or ({n}, 7) (x, y, z, qx, qy, qz, qw), got {B.shape}"
        )
    if n == 0:
        return np.zeros((0, 12))
    return _rigid_rows(B, what)


def _within_reach(t: np.ndarray, what: str) -> None:
    """Base translations (N, 3) within ``MAX_MAGNITUDE`` [m], else ConfigurationError."""
    far = (np.abs(t) > constants.MAX_MAGNITUDE).any(axis=1)
    if far.any():
        rows = np.flatnonzero(far)
        raise ConfigurationError(
            f"{what} row {int(rows[0])}: translation {t[rows[0]].tolist()} is beyond "
            f"MAX_MAGNITUDE = {constants.MAX_MAGNITUDE:g} m; poses would overflow"
            f"{more_rows(rows)}"
        )


def _rigid_rows(B: np.ndarray, what: str) -> np.ndarray:
    """(N, 4, 4) base poses checked rigid, as (N, 12) rows, re-projected past the threshold."""
    n = len(B)
    finite = np.isfinite(B).all(axis=(1, 2))
    if not finite.all():
        rows = np.flatnonzero(~finite)
        raise NotRigidError(f"{what} row {int(rows[0])} contains NaN or inf{more_rows(rows)}")
    _within_reach(B[:, :3, 3], what)
    bottom = (B[:, 3] == (0.0, 0.0, 0.0, 1.0)).all(axis=1)
    if not bottom.all():
        rows = np.flatnonzero(~bottom)
        i = int(rows[0])
        raise NotRigidError(
            f"{what} row {i}: bottom row must be [0, 0, 0, 1], got {B[i, 3].tolist()}"
            f"{more_rows(rows)}"
        )
    R = B[:, :3, :3]
    err = np.linalg.norm(np.swapaxes(R, 1, 2) @ R - np.eye(3), axis=(1, 2))
    det = np.linalg.det(R)
    bad = (err > ORTHOGONALITY_TOLERANCE) | ~(det > 0.0)
    if bad.any():
        rows = np.flatnonzero(bad)
        i = int(rows[0])
        raise NotRigidError(
            f"{what} row {i} is not rigid: ||R^T R - I||_F = {err[i]:.3e}, det R = {det[i]:.3g}"
            f"{more_rows(rows)}",
            float(err[i]),
        )
    out = np.ascontiguousarray(B[:, :3, :]).reshape(n, 12)
    drifted = np.flatnonzero(err > constants.REPROJECT_THRESHOLD)
    if len(drifted):
        R = out.reshape(n, 3, 4)[drifted, :, :3]
        out.reshape(n, 3, 4)[drifted, :, :3] = reproject_rotation(R)
    return out


def base_from_xyzquat(B: np.ndarray, what: str) -> np.ndarray:
    """(N, 7) rows ``(x, y, z, qx, qy, qz, qw)`` [m] as (N, 12) rows of 3x4 poses; the
    quaternion is normalised (:class:`NotRigidError` for NaN/inf or a zero quaternion)."""
    n = len(B)
    finite = np.isfinite(B).all(axis=1)
    if not finite.all():
        rows = np.flatnonzero(~finite)
        raise NotRigidError(f"{what} row {int(rows[0])} contains NaN or inf{more_rows(rows)}")
    _within_reach(B[:, :3], what)
    norm = np.linalg.norm(B[:, 3:], axis=1)
    if (norm < 1e-12).any():
        rows = np.flatnonzero(norm < 1e-12)
        raise NotRigidError(
            f"{what} row {int(rows[0])}: quaternion {B[rows[0], 3:].tolist()} has no rotation"
            f"{more_rows(rows)}"
        )
    x, y, z, w = (B[:, 3:] / norm[:, None]).T
    out = np.empty((n, 3, 4))
    out[:, 0, 0] = 1 - 2 * (y * y + z * z)
    out[:, 0, 1] = 2 * (x * y - z * w)
    out[:, 0, 2] = 2 * (x * z + y * w)
    out[:, 1, 0] = 2 * (x * y + z * w)
    out[:, 1, 1] = 1 - 2 * (x * x + z * z)
    out[:, 1, 2] = 2 * (y * z - x * w)
    out[:, 2, 0] = 2 * (x * z - y * w)
    out[:, 2, 1] = 2 * (y * z + x * w)
    out[:, 2, 2] = 1 - 2 * (x * x + y * y)
    out[:, :, 3] = B[:, :3]
    return out.reshape(n, 12)


def check_out(out: Any, shape: tuple[int, ...], dtype: np.dtype) -> np.ndarray:
    """``out`` if it is a writeable C-contiguous array of ``shape`` and ``dtype``;
    else :class:`ShapeError` saying which."""
    want = f"a writeable C-contiguous {dtype.name} array of shape {shape}"
    if not isinstance(out, np.ndarray):
        raise ShapeError(f"out must be {want}, got {type(out).__name__}")
    if out.shape != shape:
        raise ShapeError(f"out must be {want}, got shape {out.shape}")
    if out.dtype != dtype:
        raise ShapeError(
            f"out must be {want}, got dtype {out.dtype.name} (pass dtype=np.{out.dtype.name} "
            "to write that dtype)"
        )
    if not out.flags.c_contiguous:
        raise ShapeError(f"out must be {want}; it is not C-contiguous")
    if not out.flags.writeable:
        raise ShapeError(f"out must be {want}; it is read-only")
    return out


def check_dtype(dtype: Any) -> np.dtype:
    """``dtype`` as a numpy dtype if it is float64 or float32; else :class:`ShapeError`."""
    try:
        dt = None if dtype is None else np.dtype(dtype)  # np.dtype(None) is float64
    except TypeError:
        dt = None
    # (not ``dt in DTYPES``: a dtype compares equal to None, and to byte-swapped twins)
    if dt is None or not dt.isnative or dt.kind != "f" or dt.itemsize not in (4, 8):
        raise ShapeError(f"dtype must be float64 or float32, got {dtype!r}")
    return np.dtype(np.float64) if dt.itemsize == 8 else np.dtype(np.float32)
