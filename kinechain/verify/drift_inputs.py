"""Argument checks of the numerical-drift lab (:mod:`kinechain.verify.drift`).

Each check returns the checked value or raises a :class:`~kinechain.errors.KinechainError`
subclass naming the argument: :class:`~kinechain.errors.ShapeError` for dtypes and arrays,
:class:`~kinechain.errors.ConfigurationError` for counts and numbers,
:class:`~kinechain.errors.NotRigidError` for a start transform that is not rigid.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable
from typing import Any

import numpy as np

from kinechain.checks import real_floats, whole_number
from kinechain.constants import ORTHOGONALITY_TOLERANCE
from kinechain.errors import ConfigurationError, NotRigidError, ShapeError
from kinechain.verify.inputs import MAX_DRIFT_CHOICES, MAX_DRIFT_ITERATIONS

__all__ = [
    "DTYPES",
    "MAX_DRIFT_ANGLE_DEG",
    "MAX_DRIFT_TRANSLATION_M",
    "check_cadence",
    "check_choices",
    "check_dtype",
    "check_positive_int",
    "check_transform",
]

#: The loop dtypes the lab accepts, by name.
DTYPES = {"float32": np.dtype(np.float32), "float64": np.dtype(np.float64)}

#: Largest translation of the lab's start transform [m] (``T0``, ``translation_scale_m``):
#: float32 holds up to 3.4e38, and ``T @ T @ inv(T)`` must not overflow it.
MAX_DRIFT_TRANSLATION_M = 1e30
#: Largest ``|angle_deg|`` of the lab's start rotation [deg]: a larger angle is the same
#: rotation as one within it (and beyond ~1e17 deg float64 keeps no fraction of a turn).
MAX_DRIFT_ANGLE_DEG = 360.0

_BOTTOM_ROW = np.array([0.0, 0.0, 0.0, 1.0])


def check_dtype(dtype: Any) -> tuple[str, np.dtype]:
    """``(name, dtype)`` of a loop dtype: float32 or float64, given explicitly."""
    if dtype is None:  # np.dtype(None) would silently mean float64
        raise ShapeError(f"dtype must be given; valid: {sorted(DTYPES)}")
    try:
        resolved = np.dtype(dtype)
    except TypeError as exc:
        raise ShapeError(f"dtype {dtype!r} is not a dtype; valid: {sorted(DTYPES)}") from exc
    if resolved not in DTYPES.values():
        raise ShapeError(f"dtype {resolved.name} is not supported; valid: {sorted(DTYPES)}")
    return resolved.name, resolved


def check_positive_int(value: Any, name: str, bound: int = MAX_DRIFT_ITERATIONS) -> int:
    """``value`` as an int from 1 to ``bound`` (a bool, a float or a string is refused);
    ``name`` names it in messages."""
    hi_name = "MAX_DRIFT_ITERATIONS" if bound == MAX_DRIFT_ITERATIONS else ""
    return whole_number(value, name, 1, bound, hi_name)


def check_cadence(reproject_every: Any) -> int | None:
    """A re-projection cadence: a positive int, or None for never."""
    if reproject_every is None:
        return None
    return check_positive_int(reproject_every, "reproject_every (or None for never)")


def check_transform(T0: Any) -> np.ndarray:
    """``T0`` as a float64 rigid transform (4, 4): real numbers, a proper rotation, a
    translation within :data:`MAX_DRIFT_TRANSLATION_M`, bottom row [0, 0, 0, 1]."""
    if isinstance(T0, np.ndarray) and T0.dtype.kind not in "fiu":
        raise ShapeError(f"T0 must be a real array, got dtype {T0.dtype}")
    T = real_floats(T0, "T0")
    if T.shape != (4, 4):
        raise ShapeError(f"T0 must have shape (4, 4), got {T.shape}")
    if not np.all(np.isfinite(T)):
        raise ShapeError("T0 holds NaN or inf")
    R = T[:3, :3]
    error = float(np.linalg.norm(R.T @ R - np.eye(3)))
    if error > ORTHOGONALITY_TOLERANCE or np.linalg.det(R) <= 0:
        raise NotRigidError(
            f"T0's rotation block is not a proper rotation: ||R^T R - I||_F = {error:.3e} "
            f"(tolerance {ORTHOGONALITY_TOLERANCE:.0e}), det = {np.linalg.det(R):.6g}",
            error,
        )
    if not np.array_equal(T[3], _BOTTOM_ROW):
        raise NotRigidError(f"T0's bottom row must be [0, 0, 0, 1], got {T[3].tolist()}", error)
    reach = float(np.abs(T[:3, 3]).max())
    if reach > MAX_DRIFT_TRANSLATION_M:
        raise ShapeError(
            f"T0's translation {reach:.3g} m is beyond MAX_DRIFT_TRANSLATION_M = "
            f"{MAX_DRIFT_TRANSLATION_M:g} m: float32 products would overflow"
        )
    return T


def check_choices(values: Any, name: str, check: Callable[[Any], Any]) -> tuple:
    """A non-empty sequence of at most :data:`MAX_DRIFT_CHOICES` items, each through
    ``check``, repeats dropped (order kept). An endless iterable is refused, not drained."""
    if isinstance(values, (str, bytes)) or not hasattr(values, "__iter__"):
        raise ConfigurationError(f"{name} must be a sequence, got {values!r}")
    items = list(itertools.islice(values, MAX_DRIFT_CHOICES + 1))
    if len(items) > MAX_DRIFT_CHOICES:
        raise ConfigurationError(
            f"{name} has more than MAX_DRIFT_CHOICES = {MAX_DRIFT_CHOICES} items; give fewer"
        )
    checked = tuple(check(v) for v in items)
    if not checked:
        raise ConfigurationError(f"{name} must not be empty")
    return tuple(dict.fromkeys(checked))  # drop repeats, keep order
