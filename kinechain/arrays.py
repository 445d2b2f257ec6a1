"""Array conventions shared by every layer: read-only results and point arrays of shape (N, 3).

What is a real number is :mod:`kinechain.checks`'s to say (:func:`~kinechain.checks.real_array`)."""

from __future__ import annotations

from typing import Any

import numpy as np

from kinechain.checks import real_array
from kinechain.errors import ShapeError

__all__ = ["array_protocol", "as_points", "readonly"]

#: Rows listed by name in a message about bad rows before it abbreviates.
MAX_LISTED_ROWS = 10


def readonly(a: np.ndarray) -> np.ndarray:
    """Mark ``a`` read-only and return it (for arrays kinechain made itself, never a caller's)."""
    a.flags.writeable = False
    return a


def array_protocol(held: np.ndarray, dtype: Any, copy: bool | None, what: str) -> np.ndarray:
    """What ``__array__(dtype, copy)`` of an immutable value holding the read-only ``held``
    returns, as numpy 2 asks: ``copy=None`` (``np.asarray``) a read-only copy in ``dtype``;
    ``copy=True`` (``np.array``) a new writable array, the caller's own; ``copy=False``
    ``held`` itself (read-only, so the value stays immutable), or :class:`ShapeError` (a
    ``ValueError``, numpy's rule) when ``dtype`` would need a copy."""
    if copy is False:
        if dtype is not None and np.dtype(dtype) != held.dtype:
            raise ShapeError(
                f"np.asarray({what}, dtype={np.dtype(dtype)}, copy=False): {what} holds "
                f"{held.dtype}, so this dtype needs a copy; pass copy=None or copy=True"
            )
        return held
    out = np.array(held, dtype=dtype)
    if copy is None:
        out.flags.writeable = False
    return out


def as_points(points: Any, what: str = "points") -> np.ndarray:
    """``points`` as a real array of shape (3,) or (N, 3), finite; a clear ShapeError otherwise.

    Points are rows: a (3, N) array is refused with the hint to transpose it.
    """
    p = real_array(points, what)
    if not isinstance(points, np.ndarray):  # a new array: float64, as numbers from a list
        p = p.astype(np.float64)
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
