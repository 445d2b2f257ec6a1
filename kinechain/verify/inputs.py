"""The named bounds and argument checks shared by the cross-check and the drift lab.

Every check returns the checked value or raises a :class:`~kinechain.errors.KinechainError`
subclass whose message names the argument (as a Python keyword) and what would be valid.
The bounds are those of the command line (``kinechain check --samples``, ``--seed``,
``kinechain drift --iterations``): a call the command line accepts is accepted here too.
"""

from __future__ import annotations

import math
import os
import pathlib
import stat
from typing import Any

import numpy as np

from kinechain.arrays import real_scalar
from kinechain.errors import ConfigurationError, OutputPathError

__all__ = [
    "MAX_DRIFT_CHOICES",
    "MAX_DRIFT_ITERATIONS",
    "MAX_DRIFT_LAB_ITERATIONS",
    "MAX_SAMPLES",
    "MAX_SEED",
    "flag",
    "output_file",
    "real_number",
    "seed_value",
    "whole_number",
]

#: ``check(samples=...)``: most random configurations per robot (the oracle is pure
#: Python: about a second per 1000 configurations of a 7-dof arm); ``check --samples``.
MAX_SAMPLES = 100_000
#: Seeds are whole numbers from 0 to this (numpy's 64-bit seed range); ``--seed``.
MAX_SEED = 2**64 - 1
#: ``run_drift(iterations=...)``, each of ``run_lab(iterations=...)``: most iterations of
#: one run (a Python loop of 4x4 products); ``drift --iterations``.
MAX_DRIFT_ITERATIONS = 1_000_000
#: ``run_lab``: most iterations in all, ``len(dtypes) * len(cadences) * max(iterations)``
#: (what ``kinechain drift`` runs at most: 2 dtypes x 3 cadences x MAX_DRIFT_ITERATIONS).
MAX_DRIFT_LAB_ITERATIONS = 6 * MAX_DRIFT_ITERATIONS
#: ``run_lab``: most items in each of ``iterations``, ``dtypes`` and ``cadences``.
MAX_DRIFT_CHOICES = 1000

_BOUND_NAMES = {
    MAX_SAMPLES: "MAX_SAMPLES",
    MAX_SEED: "MAX_SEED",
    MAX_DRIFT_ITERATIONS: "MAX_DRIFT_ITERATIONS",
}


def _range_text(lo: int, hi: int) -> str:
    name = _BOUND_NAMES.get(hi)
    shown = "2**64 - 1" if hi == MAX_SEED else str(hi)
    return f"from {lo} to {shown}" + (f" ({name})" if name else "")


def whole_number(value: Any, name: str, lo: int, hi: int) -> int:
    """``value`` as an int from ``lo`` to ``hi``: an int or numpy integer, never a bool, a
    float (even ``3.0``), a string or None; ``name`` names it in messages."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)):
        hint = ""
        if isinstance(value, float) and math.isfinite(value) and value == int(value):
            hint = f" (write {int(value)})"
        raise ConfigurationError(
            f"{name} must be a whole number {_range_text(lo, hi)}, got {_show(value)}{hint}"
        )
    number = int(value)
    if not lo <= number <= hi:
        raise ConfigurationError(
            f"{name} = {_show(number)} is out of range: give a whole number {_range_text(lo, hi)}"
        )
    return number


def seed_value(value: Any, name: str = "seed") -> int:
    """A seed: a whole number from 0 to :data:`MAX_SEED` (None, a bool or a float is refused:
    a run is reproducible from its seed)."""
    return whole_number(value, name, 0, MAX_SEED)


def flag(value: Any, name: str) -> bool:
    """``value`` as a bool: True or False (or a numpy bool), nothing merely truthy."""
    if not isinstance(value, (bool, np.bool_)):
        raise ConfigurationError(f"{name} must be True or False, got {_show(value)}")
    return bool(value)


def real_number(value: Any, name: str, bound: float, unit: str = "") -> float:
    """``value`` as a finite float with ``|value| <= bound``: an int, a float or a numpy real
    scalar; never a string (not parsed), a bool, a complex number or None."""
    if value is None or isinstance(value, (str, bytes, bool, np.bool_, complex)):
        raise ConfigurationError(f"{name} must be a number (an int or a float), got {_show(value)}")
    if isinstance(value, int):
        if abs(value) > bound:  # also an int beyond float64, which float() cannot take
            raise ConfigurationError(
                f"{name} = {_show(value)} is out of range: give |{name}| <= {bound:g}{unit}"
            )
    number = real_scalar(value, name, ConfigurationError)
    if not math.isfinite(number):
        raise ConfigurationError(f"{name} must be a finite number, got {number}")
    if abs(number) > bound:
        raise ConfigurationError(
            f"{name} = {number:g} is out of range: give |{name}| <= {bound:g}{unit}"
        )
    return number


def output_file(path: Any, what: str, example: str) -> pathlib.Path:
    """``path`` as the regular file (or new path) to write; refused with OutputPathError,
    before anything is written: not a str or os.PathLike, a directory, FIFO, device or
    socket, a missing or non-directory parent, an existing file that is not writable."""
    if not isinstance(path, (str, os.PathLike)) or isinstance(os.fspath(path), bytes):
        raise OutputPathError(
            f"{what}: path must be a file path (a str or pathlib.Path) such as "
            f'"{example}", got {_show(path)}'
        )
    out = pathlib.Path(path)
    if not str(path) or not out.name:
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


def _show(value: Any) -> str:
    """``repr(value)`` on one line, cut short (an int of thousands of digits too)."""
    text = " ".join(repr(value).split())
    return text if len(text) <= 40 else f"{text[:20]}...{text[-8:]} ({len(text)} characters)"
