"""Small array helpers shared by the sensing modules: read-only results (the ground's
:func:`kinechain.arrays.readonly`), row lists in messages, the real-dtype check, and the quiet error state of the vectorised kernels."""

from __future__ import annotations

from typing import Any

import numpy as np

from kinechain.arrays import MAX_LISTED_ROWS, readonly
from kinechain.errors import ShapeError

__all__ = ["readonly", "frozen", "rows_message", "check_real", "quiet"]


def frozen(a: np.ndarray) -> np.ndarray:
    """A C-contiguous read-only array of ``a`` (a copy only when ``a`` is not contiguous)."""
    return readonly(np.ascontiguousarray(a))


def rows_message(bad: np.ndarray) -> str:
    """``row(s) [0, 3, ...]`` for the True entries of the mask ``bad`` (N,)."""
    rows = np.flatnonzero(bad)
    more = " ..." if len(rows) > MAX_LISTED_ROWS else ""
    return f"row(s) {rows[:MAX_LISTED_ROWS].tolist()}{more}"


def check_real(a: np.ndarray, what: str) -> None:
    """:class:`ShapeError` naming ``what`` unless ``a`` holds real numbers (not object,
    str or complex)."""
    if a.dtype == object or not np.issubdtype(a.dtype, np.number) or np.iscomplexobj(a):
        raise ShapeError(f"{what} must be real numbers, got dtype {a.dtype}")


def quiet() -> Any:
    """Silence numpy's NaN/overflow warnings: the kernels detect non-finite results."""
    return np.errstate(invalid="ignore", over="ignore")
