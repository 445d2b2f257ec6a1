"""Numbers read from table columns strictly, and the tables themselves checked.

A plain ``to_numpy(dtype=float64)`` parses the string ``"0.5"``, reads ``True`` as 1.0,
drops the imaginary part of a complex number and raises a raw ``OverflowError`` on an int
beyond float64. :func:`real_column` and :func:`real_rows` refuse each of them, naming the
column and the row; a missing value (``None``, ``NaN``, ``pd.NA``) is read as NaN, for the
caller to refuse or report. :func:`check_table` refuses what is not a table at all.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from kinechain.checks import real_floats
from kinechain.errors import ConfigurationError, KinechainError

__all__ = [
    "check_table",
    "describe_item",
    "in_context",
    "is_missing",
    "real_column",
    "real_rows",
    "row_name",
]

#: The fix printed after a column that holds strings.
TO_NUMERIC = "strings are never parsed as numbers; convert the column first (pandas.to_numeric)"


def check_table(table: Any, what: str, arrow: bool = False) -> None:
    """Refuse (:class:`ConfigurationError`) what is not a pandas or dask DataFrame (or, with
    ``arrow``, a ``pyarrow.Table``), naming ``what`` and the type given."""
    ok = hasattr(table, "columns") and hasattr(table, "__getitem__") and hasattr(table, "dtypes")
    if arrow and hasattr(table, "column_names") and hasattr(table, "num_rows"):
        ok = True
    if not ok:
        kinds = "a pandas or dask DataFrame" + (" or a pyarrow.Table" if arrow else "")
        raise ConfigurationError(f"{what} must be {kinds}, got {type(table).__name__}")


def in_context(exc: KinechainError, prefix: str) -> KinechainError:
    """``exc`` again with ``prefix`` in front of its message (same class), or ``exc`` itself
    when its class takes more arguments than a message."""
    try:
        return type(exc)(f"{prefix}: {exc}")
    except TypeError:  # pragma: no cover - classes with extra arguments
        return exc


def row_name(index: Any, r: int) -> str:
    """``row 7``: the index label of row ``r`` when a pandas index is given (what ``df.loc``
    takes; the position for a default index), else the position."""
    if index is None:
        return f"row {r}"
    label = index[r]
    if isinstance(label, np.generic):
        label = label.item()
    return f"row {label!r}"


def is_missing(x: Any) -> bool:
    """``None``, ``NaN``, ``pd.NA`` or ``NaT``: a value the table does not have."""
    if x is None or type(x).__name__ in ("NAType", "NaTType"):
        return True
    return isinstance(x, (float, np.floating)) and math.isnan(x)


def describe_item(x: Any) -> str:
    """What ``x`` is and why it is not a real number, for a message."""
    if isinstance(x, (bool, np.bool_)):
        return f"the boolean {bool(x)}; numbers only, not True/False"
    if isinstance(x, (str, bytes, np.str_, np.bytes_)):
        return f"the string {x[:40]!r}; {TO_NUMERIC}"
    if isinstance(x, (complex, np.complexfloating)):
        return f"the complex number {x!r}; its imaginary part would be lost (pass the real part)"
    if isinstance(x, (int, np.integer)):
        return (
            f"an int of {int(x).bit_length()} bits, beyond float64 (about 1.8e308); "
            "give a value in range"
        )
    return f"a {type(x).__name__}, not a number"


def _item(x: Any) -> float | None:
    """``x`` as a float (NaN when missing); ``None`` when it is not a real number."""
    if isinstance(x, (bool, np.bool_)):
        return None
    if isinstance(x, (int, np.integer, float, np.floating)):
        try:
            return float(x)
        except OverflowError:
            return None
    return math.nan if is_missing(x) else None


def _as_numpy(values: Any) -> np.ndarray:
    """A column (pandas Series, Arrow array, list) as a numpy array, not yet converted."""
    dt = getattr(values, "dtype", None)
    kind = getattr(dt, "kind", "")
    if hasattr(values, "to_numpy") and not isinstance(dt, np.dtype) and kind and kind in "fiu":
        return values.to_numpy(dtype=np.float64, na_value=np.nan)  # nullable Int64, Float64
    if hasattr(values, "to_numpy"):
        return np.asarray(values.to_numpy())
    try:
        return np.asarray(values)
    except (TypeError, ValueError):  # a ragged list
        return np.array(list(values), dtype=object)


def real_column(
    values: Any, what: str, index: Any = None, error: type[Exception] = ConfigurationError
) -> np.ndarray:
    """A table column as float64 (N,); missing values are NaN.

    Refused with ``error``, naming ``what`` and the first bad row (``index``: the table's
    pandas index, for its labels): strings, booleans, complex numbers, ints beyond float64,
    lists, datetimes (seconds are wanted: ``(t - t0).dt.total_seconds()``).
    """
    a = _as_numpy(values)
    if a.ndim != 1:
        raise error(f"{what} must hold one number per row, got shape {a.shape}")
    if a.dtype.kind in "fiu":
        return np.array(a, dtype=np.float64)
    if a.dtype.kind in "mM":
        raise error(
            f"{what} holds {a.dtype} values; give seconds as numbers, e.g. "
            "(df[c] - df[c].iloc[0]).dt.total_seconds()"
        )
    if a.dtype.kind not in "OSU":
        first = f": {row_name(index, 0)} holds {describe_item(a[0].item())}" if len(a) else ""
        raise error(f"{what} must hold real numbers (int or float), got dtype {a.dtype}{first}")
    out = np.empty(len(a), np.float64)
    for r, x in enumerate(a.tolist()):
        v = _item(x)
        if v is None:
            raise error(f"{what}: {row_name(index, r)} holds {describe_item(x)}")
        out[r] = v
    return out


def real_rows(seq: list[Any], what: str, width: int, index: Any = None) -> np.ndarray:
    """Rows of a list column (each a list or array of ``width`` entries) as float64
    (N, width); missing entries are NaN. A row holding a string, a boolean, a complex
    number, an int beyond float64 or a nested list is refused (:class:`ConfigurationError`)
    naming ``what``, the row and the entry; lengths are the caller's to check first."""
    try:
        a = real_floats(seq, what, ConfigurationError)
    except ConfigurationError:  # named row by row below
        a = None
    if a is not None and a.shape == (len(seq), width):
        return a
    out = np.empty((len(seq), width), np.float64)
    for r, row in enumerate(seq):
        items = row.tolist() if isinstance(row, np.ndarray) else row
        if not isinstance(items, (list, tuple)):
            items = [items]
        values = [_item(x) for x in items]
        for x, v in zip(items, values):
            if v is None:
                raise ConfigurationError(f"{what}: {row_name(index, r)} holds {describe_item(x)}")
        if len(values) != width:
            raise ConfigurationError(
                f"{what}: {row_name(index, r)} holds {len(values)} values, expected {width}"
            )
        out[r] = values
    return out
