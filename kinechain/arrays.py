"""Array conventions shared by every layer: read-only results and point arrays of shape (N, 3)."""

from __future__ import annotations

from typing import Any

import numpy as np

from kinechain.errors import ShapeError

__all__ = ["as_points", "readonly"]

#: Rows listed by name in a message about bad rows before it abbreviates.
MAX_LISTED_ROWS = 10


def readonly(a: np.ndarray) -> np.ndarray:
    """Mark ``a`` read-only and return it (for arrays kinechain made itself, never a caller's)."""
    a.flags.writeable = False
    return a


def as_points(points: Any, what: str = "points") -> np.ndarray:
    """``points`` as a real array of shape (3,) or (N, 3), finite; a clear ShapeError otherwise.

    Points are rows: a (3, N) array is refused with the hint to transpose it.
    """
    p = np.asarray(points)
    if p.dtype == object or not np.issubdtype(p.dtype, np.number) or np.iscomplexobj(p):
        raise ShapeError(f"{what} must be real numbers, got dtype {p.dtype}")
    if p.shape[-1:] != (3,) or p.ndim not in (1, 2):
        hint = ""
        if p.ndim == 2 and p.shape[0] == 3:
            hint = f"; points are rows: pass the transpose, shape ({p.shape[1]}, 3)"
        raise ShapeError(f"{what} must have shape (3,) or (N, 3), got {p.shape}{hint}")
    if not np.isfinite(p).all():
        bad = np.argwhere(~np.isfinite(np.atleast_2d(p)).all(axis=1)).ravel()
        raise ShapeError(
            f"{what} contain NaN or inf (row(s) {bad[:MAX_LISTED_ROWS].tolist()}"
            + (" ..." if len(bad) > MAX_LISTED_ROWS else "")
            + ")"
        )
    return p
