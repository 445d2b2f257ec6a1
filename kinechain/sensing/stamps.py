"""Detection and sample stamps [s], validated: real numbers (not bool, str, complex),
finite, within :data:`MAX_STAMP_S`; shared by the time buffer and stamped resolution."""

from __future__ import annotations

import math
import numbers
from typing import Any

import numpy as np

from kinechain.arrays import real_floats
from kinechain.errors import TimestampError

__all__ = ["MAX_STAMP_S", "stamp_scalar", "stamps_array"]

#: Largest stamp magnitude accepted [s]: 1e10 s is 317 years of Unix time, and float64
#: stamps there are still spaced 1.9 µs apart; beyond it interpolation loses the
#: sub-millisecond resolution a stamped lookup needs.
MAX_STAMP_S = 1e10


def stamp_scalar(stamp: Any) -> float:
    """A stamp [s] as a float: a real number (not bool, str, complex), finite, within
    :data:`MAX_STAMP_S`; else :class:`TimestampError` naming it."""
    x = stamp[()] if isinstance(stamp, np.ndarray) and stamp.ndim == 0 else stamp
    if isinstance(x, (bool, np.bool_)) or not isinstance(x, numbers.Real):
        raise TimestampError(
            f"a stamp must be a real number of seconds (int or float), got {stamp!r} "
            f"({type(stamp).__name__}); pass float(...) of the sensor time"
        )
    try:
        t = float(x)
    except OverflowError:  # an int beyond float64
        t = MAX_STAMP_S * 2.0
    except (TypeError, ValueError):  # pragma: no cover - a numbers.Real that float() refuses
        raise TimestampError(f"a stamp must be a number of seconds, got {stamp!r}") from None
    if not math.isfinite(t):
        raise TimestampError(f"stamp {t} is not finite; stamps must be finite seconds")
    if not abs(t) <= MAX_STAMP_S:
        raise TimestampError(
            f"stamp {stamp!r} s is beyond MAX_STAMP_S = {MAX_STAMP_S:g} s; stamps must be "
            "finite seconds (e.g. ROS time sec + nanosec * 1e-9)"
        )
    return t


def stamps_array(stamps: Any) -> np.ndarray:
    """Validated float64 stamps, shape (N,); NaN/inf or beyond ``MAX_STAMP_S``, booleans,
    strings, complex -> :class:`TimestampError` naming rows."""
    a = stamps
    if not isinstance(stamps, np.ndarray):
        a = real_floats(stamps, "stamps: real numbers of seconds;", TimestampError)
    if a.dtype == object or not np.issubdtype(a.dtype, np.number) or np.iscomplexobj(a):
        raise TimestampError(f"stamps must be real numbers of seconds, got dtype {a.dtype}")
    a = a.astype(np.float64, copy=False).reshape(-1)
    bad = ~(np.abs(a) <= MAX_STAMP_S)  # NaN fails the comparison
    if bad.any():
        rows = np.flatnonzero(bad)
        more = " ..." if len(rows) > 10 else ""
        raise TimestampError(
            f"stamps must be finite seconds within MAX_STAMP_S = {MAX_STAMP_S:g} s; "
            f"row(s) {rows[:10].tolist()}{more} are {a[rows[0]]}"
        )
    return a
