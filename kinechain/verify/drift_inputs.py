"""Argument checks of the numerical-drift lab (:mod:`kinechain.verify.drift`).

Each check returns the checked value or raises a :class:`~kinechain.errors.KinechainError`
subclass naming the argument: :class:`~kinechain.errors.ShapeError` for dtypes and arrays,
:class:`~kinechain.errors.ConfigurationError` for counts and numbers,
:class:`~kinechain.errors.NotRigidError` for a start transform that is not rigid.
"""

from __future__ import annotations

import math
import operator
from collections.abc import Callable
from typing import Any

import numpy as np

from kinechain.constants import ORTHOGONALITY_TOLERANCE
from kinechain.errors import ConfigurationError, NotRigidError, ShapeError

__all__ = [
    "DTYPES",
    "check_cadence",
    "check_choices",
    "check_dtype",
    "check_finite_float",
    "check_positive_int",
    "check_transform",
]

#: The loop dtypes the lab accepts, by name.
DTYPES = {"float32": np.dtype(np.float32), "float64": np.dtype(np.float64)}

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


def check_positive_int(value: Any, name: str) -> int:
    """``value`` as an int >= 1 (a bool is refused); ``name`` names it in messages."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise ConfigurationError(f"{name} must be a positive integer, got {value!r}")
    value = operator.index(value)
    if value < 1:
        raise ConfigurationError(f"{name} must be a positive integer, got {value}")
    return value


def check_cadence(reproject_every: Any) -> int | None:
    """A re-projection cadence: a positive int, or None for never."""
    if reproject_every is None:
        return None
    return check_positive_int(reproject_every, "reproject_every (or None for never)")


def check_finite_float(value: Any, name: str) -> float:
    """``value`` as a finite float; ``name`` names it in messages."""
    try:
        number = float(value)
    except (TypeError, ValueError) as exc:
        raise ConfigurationError(f"{name} must be a finite number, got {value!r}") from exc
    if not math.isfinite(number):
        raise ConfigurationError(f"{name} must be a finite number, got {value!r}")
    return number


def check_transform(T0: Any) -> np.ndarray:
    """``T0`` as a float64 rigid transform (4, 4): proper rotation, bottom row [0, 0, 0, 1]."""
    T = np.asarray(T0)
    if T.shape != (4, 4):
        raise ShapeError(f"T0 must have shape (4, 4), got {T.shape}")
    if not (np.issubdtype(T.dtype, np.floating) or np.issubdtype(T.dtype, np.integer)):
        raise ShapeError(f"T0 must be a real array, got dtype {T.dtype}")
    T = T.astype(np.float64)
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
    return T


def check_choices(values: Any, name: str, check: Callable[[Any], Any]) -> tuple:
    """A non-empty sequence, each item through ``check``, repeats dropped (order kept)."""
    if isinstance(values, (str, bytes)) or not hasattr(values, "__iter__"):
        raise ConfigurationError(f"{name} must be a sequence, got {values!r}")
    checked = tuple(check(v) for v in values)
    if not checked:
        raise ConfigurationError(f"{name} must not be empty")
    return tuple(dict.fromkeys(checked))  # drop repeats, keep order
