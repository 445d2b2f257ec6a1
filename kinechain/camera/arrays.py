"""Small array helpers shared by the sensing modules: read-only results (the ground's
:func:`kinechain.arrays.readonly`), row lists in messages, the real-dtype check, the quiet error state of the vectorised
kernels, and warnings issued at the caller's line (:func:`issue_warnings`)."""

from __future__ import annotations

import sys
from collections.abc import Sequence
from typing import Any

import numpy as np

from kinechain.arrays import MAX_LISTED_ROWS, readonly
from kinechain.errors import warn

__all__ = ["readonly", "frozen", "rows_message", "quiet", "issue_warnings"]


def frozen(a: np.ndarray) -> np.ndarray:
    """A C-contiguous read-only array of ``a`` (a copy only when ``a`` is not contiguous)."""
    return readonly(np.ascontiguousarray(a))


def rows_message(bad: np.ndarray) -> str:
    """``row(s) [0, 3, ...]`` for the True entries of the mask ``bad`` (N,)."""
    rows = np.flatnonzero(bad)
    more = " ..." if len(rows) > MAX_LISTED_ROWS else ""
    return f"row(s) {rows[:MAX_LISTED_ROWS].tolist()}{more}"


def quiet() -> Any:
    """Silence numpy's NaN/overflow warnings: the kernels detect non-finite results."""
    return np.errstate(invalid="ignore", over="ignore")


def _ours(module: str) -> bool:
    return module == "kinechain" or module.startswith("kinechain.")


def issue_warnings(messages: Sequence[str]) -> None:
    """Issue each message as a :class:`~kinechain.errors.KinechainWarning` attributed to
    the first caller outside kinechain (so the user's line is shown, and Python's "once
    per location" filter counts the user's calls, not one line of ours)."""
    if not messages:
        return
    frame = sys._getframe(1)  # our caller; for warnings.warn: 1 is warn, 2 this function
    level = 3
    while frame.f_back is not None and _ours(frame.f_globals.get("__name__", "")):
        frame = frame.f_back
        level += 1
    warn(messages, stacklevel=level)
