"""The checks a :class:`~kinechain.transform.Transform` makes of what it is built from:
frame labels, the length unit, and a homogeneous matrix that is finite, within
``MAX_MAGNITUDE``, a proper rotation (det R > 0) and orthonormal to
``ORTHOGONALITY_TOLERANCE`` (unless drift is allowed); tolerances given by callers; and what
the constructor says when it is handed a 4x4 instead of a rotation and a translation."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from kinechain.arrays import real_scalar
from kinechain.constants import MAX_MAGNITUDE, ORTHOGONALITY_TOLERANCE, UNIT_SCALE_M
from kinechain.errors import FrameMismatchError, NotRigidError, ShapeError, UnitMismatchError
from kinechain.rotation import orthogonality_error

__all__ = [
    "FROM_MATRIX_HINT",
    "check_label",
    "check_rigid",
    "check_tolerance",
    "check_unit",
    "no_translation_message",
]

#: Where a homogeneous 4x4 goes: the builder the constructor's messages point to.
FROM_MATRIX_HINT = "Transform.from_matrix(M, to_frame=..., from_frame=...)"


def no_translation_message(given: Any) -> str:
    """What ``Transform(...)`` without a translation says: the 4x4 builder, or the signature."""
    try:
        shape = np.shape(given)
    except ValueError:  # a ragged list
        shape = None
    signature = "Transform(rotation, translation, to_frame=..., from_frame=...)"
    if shape == (4, 4):
        return (
            f"Transform(M) with a homogeneous 4x4 M: use {FROM_MATRIX_HINT}; {signature} takes "
            "a (3, 3) rotation and a (3,) translation"
        )
    return (
        f"{signature} needs a translation of shape (3,); for a homogeneous 4x4 use "
        f"{FROM_MATRIX_HINT}"
    )


def check_unit(unit: Any) -> str:
    """``unit`` if it is one of ``UNIT_SCALE_M``'s names, else :class:`UnitMismatchError`."""
    if not isinstance(unit, str) or unit not in UNIT_SCALE_M:
        shown = f'"{unit}"' if isinstance(unit, str) else repr(unit)
        raise UnitMismatchError(f"Unknown length unit {shown}; valid units: {sorted(UNIT_SCALE_M)}")
    return unit


def check_label(label: object, what: str) -> str:
    """A non-empty frame name, else :class:`FrameMismatchError` naming ``what``."""
    if not isinstance(label, str) or not label:
        raise FrameMismatchError(f"{what} must be a non-empty frame name, got {label!r}")
    return label


def check_tolerance(value: Any, what: str) -> float:
    """A tolerance: one finite real number >= 0 (ShapeError otherwise, naming ``what``)."""
    x = real_scalar(value, what)
    if not (math.isfinite(x) and x >= 0.0):
        raise ShapeError(f"{what} must be a finite number >= 0, got {x}")
    return x


def check_rigid(
    m: np.ndarray, to_frame: Any, from_frame: Any, unit: Any, allow_drift: bool
) -> None:
    """Labels, unit and the 4x4 ``m`` of ``T_to_from``: finite, translation within
    ``MAX_MAGNITUDE`` [unit], ``det R > 0``, ``||R^T R - I||_F <= ORTHOGONALITY_TOLERANCE``
    unless ``allow_drift``. Raises FrameMismatchError, UnitMismatchError, NotRigidError
    (carrying the measured error) or ShapeError."""
    check_label(to_frame, "to_frame")
    check_label(from_frame, "from_frame")
    check_unit(unit)
    name = f"T_{to_frame}_{from_frame}"
    if not np.isfinite(m).all():
        raise NotRigidError(f"{name} contains NaN or inf: {m.tolist()}")
    reach = float(np.abs(m[:3, 3]).max())
    if reach > MAX_MAGNITUDE:
        raise ShapeError(
            f"{name}: translation {reach:.3g} {unit} is beyond MAX_MAGNITUDE = "
            f"{MAX_MAGNITUDE:g}; products of such transforms would overflow"
        )
    R = m[:3, :3]
    err = orthogonality_error(R)
    det = float(np.linalg.det(R))
    if det <= 0.0:
        raise NotRigidError(
            f"{name} is not a rotation: det R = {det:.3g} (a reflection or singular)", err
        )
    if err > ORTHOGONALITY_TOLERANCE and not allow_drift:
        raise NotRigidError(
            f"{name} is not rigid: ||R^T R - I||_F = {err:.3e} > "
            f"{ORTHOGONALITY_TOLERANCE:g}; pass allow_drift=True to measure it and "
            "reprojected() to repair it",
            err,
        )
