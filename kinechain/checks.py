"""The one module of input converters: what a caller passes, checked once where it enters the
public API and converted to what the code below trusts.

Each converter returns the checked value or raises the error class its caller names
(``error``), with a message naming the argument as the caller knows it (``what``: a Python
keyword, ``"snapshot: covariance"``, ...) and what would be valid. None converts silently:
strings are never parsed as numbers, booleans are not 0 and 1, a complex number is not its
real part, an int beyond float64 is not ``inf``, ``NaN`` is not a number to compute with.
Inputs are never written: a converter returns a new value (or, where it says so, the
caller's own array, for the caller not to write either).

- real numbers: :func:`real_array` (an array of any shape, the one test of what is real
  numbers), :func:`real_floats` (the same as a new float64 array), :func:`real_scalar` (one),
  :func:`bounded_float` (one, finite and within a bound), with :func:`holds_bool`,
  :func:`first_bool` and :func:`not_real` (the words for why a value is not real numbers);
- whole numbers, flags and names: :func:`whole_number`, :func:`flag`, :func:`name_list`,
  :func:`lookup` (a name in a table, or the error that suggests the nearest names),
  :func:`has_name`;
- stamps [s]: :func:`stamp_scalar`, :func:`stamps_array` (finite, within
  :data:`MAX_STAMP_S`);
- paths: :func:`path_text` (a ``str`` or ``os.PathLike`` naming a file), :func:`output_file`
  (a regular file or a new path to write), :func:`file_kind` (what a path that is not a
  regular file is);
- text for messages: :func:`shown`.
"""

from __future__ import annotations

import math
import numbers
import os
import pathlib
import stat
from collections.abc import Iterable, Mapping
from typing import Any, TypeVar

import numpy as np

from kinechain.constants import MAX_MAGNITUDE
from kinechain.errors import (
    ConfigurationError,
    KinechainError,
    OutputPathError,
    ShapeError,
    TimestampError,
)

__all__ = [
    "FILE_KINDS",
    "MAX_STAMP_S",
    "bounded_float",
    "file_kind",
    "first_bool",
    "flag",
    "has_name",
    "holds_bool",
    "lookup",
    "name_list",
    "not_real",
    "output_file",
    "path_text",
    "real_array",
    "real_floats",
    "real_scalar",
    "shown",
    "stamp_scalar",
    "stamps_array",
    "whole_number",
]

V = TypeVar("V")

#: numpy dtype kinds that are real numbers: signed and unsigned integers, floats.
REAL_KINDS = "iuf"
#: What an array of another dtype kind holds, for messages.
KIND_WORDS = {"b": "booleans", "c": "complex numbers", "U": "strings", "S": "bytes"}


def shown(value: Any, limit: int = 60) -> str:
    """``repr(value)`` on one line, cut to about ``limit`` characters with its length (an int
    of thousands of digits, a long array), for messages."""
    text = " ".join(repr(value).split())
    if len(text) <= limit:
        return text
    return f"{text[: limit - 15]}...{text[-10:]} ({len(text)} characters)"


def holds_bool(values: Any) -> bool:
    """Whether ``values`` is a ``bool`` or ``np.bool_``, a boolean array, or a (nested) list
    or tuple holding one: numpy turns ``[True, 0.5]`` into ``[1.0, 0.5]`` without a word."""
    if isinstance(values, (bool, np.bool_)):
        return True
    if isinstance(values, (list, tuple)):
        return any(holds_bool(v) for v in values)
    return isinstance(values, np.ndarray) and values.dtype.kind == "b"


def first_bool(values: Any) -> tuple[int, Any] | None:
    """``(k, item)`` of the first ``bool`` or ``np.bool_`` in a regular (nested) list or
    tuple, ``k`` its position in row-major order (as ``np.asarray`` lays it out), or None;
    for a message naming the entry (an array is None: its dtype says it)."""
    if isinstance(values, np.ndarray) or not isinstance(values, (list, tuple)):
        return None
    for k, x in enumerate(np.asarray(values, dtype=object).reshape(-1).tolist()):
        if isinstance(x, (bool, np.bool_)):
            return k, x
    return None


def not_real(value: Any) -> str:
    """What makes ``value`` not real numbers (or not one), in words for a message:
    ``"a complex number"``, ``"True/False"``, ``"a string"``, ``"an int beyond float64"``,
    ``"None"``, ``"nested lists of unequal length"``, ``"an array of shape (2, 3)"`` ..."""
    try:
        a = np.asarray(value)
    except (TypeError, ValueError):
        return "nested lists of unequal length"
    kinds = {"c": "a complex number", "U": "a string", "S": "a string", "b": "True/False"}
    if a.dtype.kind in kinds or holds_bool(value):
        return kinds.get(a.dtype.kind, "True/False")
    if a.dtype.kind in REAL_KINDS:
        return f"an array of shape {a.shape}"
    for x in a.ravel():
        if isinstance(x, int):
            try:
                float(x)
            except OverflowError:
                return "an int beyond float64"
        elif not isinstance(x, (float, np.number)):
            name = type(x).__name__
            return "None" if x is None else f"{'an' if name[0] in 'aeiou' else 'a'} {name}"
    return f"dtype {a.dtype}"


def real_array(
    values: Any,
    what: str,
    error: type[Exception] = ShapeError,
    want: str | None = None,
    nested_bools: bool = True,
) -> np.ndarray:
    """``values`` as an array of real numbers (an int or float dtype), not converted: it may
    be the caller's own array (never write to it). Refused with ``error`` naming ``what``
    (and ``want``, what is wanted, e.g. ``"shape (N, 7) in joint_names order"``): strings
    (never parsed), complex numbers (whose imaginary part a conversion drops silently),
    booleans (also inside a list), objects (such as None or an int beyond float64), ragged
    sequences, masked arrays (their masked entries have no value). ``nested_bools=False``
    leaves a boolean inside a list of numbers to the caller, to name its entry
    (:func:`first_bool`). Shape and finiteness are the caller's to check."""
    context = "" if want is None else f", {want}"
    if isinstance(values, np.ma.MaskedArray):  # np.asarray would read the masked entries
        raise error(
            f"{what} is a masked array{'' if want is None else f' ({want})'}; masked entries "
            "have no value: pass values.filled(x), or only the rows you know"
        )
    try:
        a = np.asarray(values)
    except (TypeError, ValueError) as exc:
        start = "must be real numbers" if want is None else "must be numbers"
        raise error(f"{what} {start}{context}: {exc}") from None
    if a.dtype.kind not in REAL_KINDS:
        if want is None:
            raise error(f"{what} must be real numbers (int or float), got dtype {a.dtype}")
        kind = KIND_WORDS.get(a.dtype.kind, f"{a.dtype} values")
        fix = "; pass values.real if the imaginary parts are zero" if a.dtype.kind == "c" else ""
        raise error(
            f"{what} must be real numbers (int or float){context}; got {kind} (dtype {a.dtype})"
            f"{fix}"
        )
    if nested_bools and not isinstance(values, np.ndarray) and holds_bool(values):
        raise error(f"{what} must be real numbers, not True/False")
    return a


def real_floats(values: Any, what: str, error: type[Exception] = ShapeError) -> np.ndarray:
    """:func:`real_array` as a new float64 array (never the caller's, so never written
    through)."""
    return np.array(real_array(values, what, error), dtype=np.float64)


def real_scalar(value: Any, what: str, error: type[Exception] = ShapeError) -> float:
    """One real number as a float: an int, a float or a numpy integer/float scalar (or a
    0-d array of one). Refused with ``error`` naming ``what``: booleans, strings (never
    parsed), complex numbers, None, arrays of another size, ints beyond float64.
    Finiteness and range are the caller's to check."""
    a = real_floats(value, what, error)
    if a.shape != ():
        raise error(f"{what} must be one number, got shape {a.shape}")
    return float(a)


def bounded_float(
    value: Any,
    what: str,
    bound: float = MAX_MAGNITUDE,
    unit: str = "",
    error: type[Exception] = ConfigurationError,
) -> float:
    """``value`` as a finite float with ``|value| <= bound`` [``unit``]: an int, a float or
    a numpy real scalar; never a string (not parsed), a bool, a complex number or None."""
    if value is None or isinstance(value, (str, bytes, bool, np.bool_, complex)):
        raise error(f"{what} must be a number (an int or a float), got {shown(value)}")
    if isinstance(value, int) and abs(value) > bound:  # also an int beyond float64
        raise error(f"{what} = {shown(value)} is out of range: give |{what}| <= {bound:g}{unit}")
    number = real_scalar(value, what, error)
    if not math.isfinite(number):
        raise error(f"{what} must be a finite number, got {number}")
    if abs(number) > bound:
        raise error(f"{what} = {number:g} is out of range: give |{what}| <= {bound:g}{unit}")
    return number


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


def _bound_text(hi: int) -> str:
    """``hi`` for a message: ``2**64 - 1`` for a power of two less one beyond 2**32."""
    bits = (hi + 1).bit_length() - 1
    return f"2**{bits} - 1" if hi > 2**32 and hi + 1 == 2**bits else str(hi)


def whole_number(
    value: Any,
    what: str,
    lo: int,
    hi: int,
    hi_name: str = "",
    error: type[Exception] = ConfigurationError,
) -> int:
    """``value`` as an int from ``lo`` to ``hi`` (``hi_name``: the bound's name, shown after
    it): an int or numpy integer, never a bool, a float (even ``3.0``), a string or None."""
    span = f"from {lo} to {_bound_text(hi)}" + (f" ({hi_name})" if hi_name else "")
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)):
        hint = ""
        if isinstance(value, float) and math.isfinite(value) and value == int(value):
            hint = f" (write {int(value)})"
        raise error(f"{what} must be a whole number {span}, got {shown(value)}{hint}")
    number = int(value)
    if not lo <= number <= hi:
        raise error(f"{what} = {shown(number)} is out of range: give a whole number {span}")
    return number


def flag(value: Any, what: str, error: type[Exception] = ConfigurationError) -> bool:
    """``value`` as a bool: True or False (or a numpy bool), nothing merely truthy."""
    if not isinstance(value, (bool, np.bool_)):
        raise error(f"{what} must be True or False, got {shown(value)}")
    return bool(value)


#: What a path that is not a regular file is, by the ``stat`` test that recognises it.
FILE_KINDS = (
    (stat.S_ISDIR, "a directory"),
    (stat.S_ISFIFO, "a FIFO (named pipe)"),
    (stat.S_ISCHR, "a character device"),
    (stat.S_ISBLK, "a block device"),
    (stat.S_ISSOCK, "a socket"),
)


def file_kind(mode: int) -> str:
    """What a file of ``stat`` mode ``mode`` that is not a regular file is, for messages:
    ``"a directory"``, ``"a FIFO (named pipe)"``, ``"a socket"``, ..."""
    for test, kind in FILE_KINDS:
        if test(mode):
            return kind
    return f"a special file (mode {stat.filemode(mode)})"


def name_list(
    value: Any, what: str, example: str = "", error: type[Exception] = ConfigurationError
) -> tuple[Any, ...]:
    """``value`` as a tuple of names; a string (one name, not a list of its characters) or
    a non-sequence is refused (``example``: the fix to print; default ``[value]``)."""
    if isinstance(value, (str, bytes)):
        raise error(
            f"{what} must be a sequence of names, got the string {value!r}; "
            f"pass {example or repr([value])}"
        )
    try:
        return tuple(value)
    except TypeError:
        raise error(
            f"{what} must be a sequence of names, got {type(value).__name__} {value!r}"
        ) from None


def lookup(
    table: Mapping[Any, V],
    name: Any,
    error: type[KinechainError],
    owner: str,
    choices: Iterable[str],
    kind: str | None = None,
) -> V:
    """``table[name]``: an unknown (or unhashable) ``name`` is ``error.for_name(...)``, the
    message naming ``owner``'s ``choices`` with the nearest first ("did you mean")."""
    try:
        return table[name]
    except (KeyError, TypeError):
        raise error.for_name(name, owner, choices, kind=kind) from None


def has_name(table: Mapping[Any, Any], name: object) -> bool:
    """Whether ``name`` is a key of ``table`` (an unhashable ``name`` is not one)."""
    try:
        return name in table
    except TypeError:
        return False


def path_text(value: Any, error: type[Exception], message: str) -> str:
    """``value`` as the text of a path: a ``str``, or an ``os.PathLike`` giving one. Anything
    else (None, bytes, a number, a list) is refused with ``error(message)``, where ``{type}``
    in ``message`` becomes the value's type name and ``{value}`` its :func:`shown` text."""
    if isinstance(value, (str, os.PathLike)):
        text = os.fspath(value)
        if isinstance(text, str):
            return text
    text = message.replace("{type}", type(value).__name__)
    raise error(text.replace("{value}", shown(value)))


def output_file(path: Any, what: str, example: str) -> pathlib.Path:
    """``path`` as the regular file (or new path) to write; refused with OutputPathError,
    before anything is written: not a str or os.PathLike, a directory, FIFO, device or
    socket, a missing or non-directory parent, an existing file that is not writable."""
    text = path_text(
        path,
        OutputPathError,
        f'{what}: path must be a file path (a str or pathlib.Path) such as "{example}", '
        "got {value}",
    )
    out = pathlib.Path(text)
    if not text or not out.name:
        raise OutputPathError(f'{what}: path "{path}" names no file; give e.g. "{example}"')
    target = pathlib.Path(os.path.realpath(out))
    if not target.parent.is_dir():
        state = "is not a directory" if target.parent.exists() else "does not exist"
        raise OutputPathError(
            f'{what}: directory "{target.parent}" {state}; create it or choose another path'
        )
    try:
        mode = os.stat(target).st_mode
    except FileNotFoundError:
        return out
    except OSError as exc:
        raise OutputPathError(f'{what}: cannot use "{out}": {exc.strerror}') from None
    if stat.S_ISDIR(mode):
        raise OutputPathError(
            f'{what}: "{out}" is a directory; give a file path such as "{out / example}"'
        )
    if not stat.S_ISREG(mode):
        raise OutputPathError(
            f'{what}: "{out}" is not a regular file (a FIFO, device or socket); '
            "give a new path or a regular file"
        )
    if not os.access(target, os.W_OK):
        raise OutputPathError(f'{what}: "{out}" is not writable; choose another path')
    return out
