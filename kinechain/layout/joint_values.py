"""One joint value, checked: what is a real number, a planar joint's three values.

Shared by :class:`~kinechain.layout.configuration.ConfigurationMap` (every joint value a
user gives passes here on the full path) and its messages.
"""

from __future__ import annotations

import math
import numbers
from typing import Any

import numpy as np

from kinechain.constants import MAX_MAGNITUDE
from kinechain.errors import ConfigurationError

__all__ = ["PLAIN_REALS", "common_values", "not_real", "planar_value", "scalar_value", "shape_of"]

#: Types taken as joint values without a closer look (bool is not among them).
#: Scalars the fast paths compare as they are (np.float32 is not one: comparing it casts
#: the 1e100 bound to float32 inf, so inf passed); others take the full path.
PLAIN_REALS = frozenset({float, int, np.float64, np.int64})


_F64 = np.dtype(np.float64)


def common_values(joints: Any, shape: tuple[int, ...] | None, getter: Any, dof: int) -> Any:
    """The two common inputs of joint values as they come, or ``None`` (not bounds-checked):
    a float64 array of ``shape`` (``(dof,)``; ``None``: arrays not taken) is returned itself,
    any strides; a dict giving every joint by name, each value one of :data:`PLAIN_REALS`,
    as the tuple of its values in ``joint_names`` order (``getter``: an
    ``operator.itemgetter`` of the names, ``None`` for fewer than two joints). The one test
    of both the validation fast path and the kernels' (one set of accepted number types)."""
    kind = type(joints)
    if kind is np.ndarray:
        return joints if joints.dtype is _F64 and joints.shape == shape else None
    if kind is dict and getter is not None and len(joints) == dof:
        try:
            values = getter(joints)
        except (KeyError, TypeError):
            return None
        if PLAIN_REALS.issuperset(map(type, values)):
            return values
    return None


def not_real(value: Any) -> str:
    """Why ``value`` is not one real number ("" when it is one): bools, complex numbers,
    strings, arrays of more than one element and objects that are not numbers are not."""
    if isinstance(value, (bool, np.bool_)):
        return "a bool, not an angle or a length"
    if isinstance(value, (str, bytes)):
        return "a string; convert it with float() where that is meant"
    if isinstance(value, np.ndarray):
        if value.shape != ():
            return f"an array of shape {value.shape}"
        return "" if value.dtype.kind in "fiu" else f"a 0-d array of dtype {value.dtype}"
    if isinstance(value, numbers.Real):
        return ""
    if isinstance(value, numbers.Complex):
        return "a complex number"
    return f"a {type(value).__name__}, not a real number"


def scalar_value(robot: str, name: str, value: Any, *, in_sequence: bool = False) -> float:
    """One joint value [rad or m] of joint ``name`` of robot ``robot`` as a float: a real
    number, never a bool, complex or string; finite."""
    if type(value) not in PLAIN_REALS:
        bad = not_real(value)
        if bad:
            where = "joint values must be numbers in joint_names order; " if in_sequence else ""
            raise ConfigurationError(
                f'{robot}: {where}joint "{name}" takes one number [rad or m], got '
                f"{value!r} ({bad}); pass a float"
            )
    try:
        x = float(value)
    except OverflowError:  # a Python int beyond float64's range
        raise ConfigurationError(
            f'{robot}: joint "{name}" is an integer of {int(value).bit_length()} bits, '
            f"beyond MAX_MAGNITUDE = {MAX_MAGNITUDE:g}; forward kinematics would overflow"
        ) from None
    if not math.isfinite(x):
        raise ConfigurationError(f'{robot}: joint "{name}" has value {x}; values must be finite')
    return x


def planar_value(
    robot: str, name: str, coordinates: tuple[str, ...], value: Any
) -> tuple[float, float, float]:
    """Planar joint ``name``'s ``(x [m], y [m], yaw [rad])`` given together (a list, tuple or
    array of three), each checked as its coordinate (``coordinates``: their names)."""
    items = list(value) if isinstance(value, (list, tuple, np.ndarray)) else None
    if items is None or len(items) != 3:
        raise ConfigurationError(
            f'{robot}: planar joint "{name}" takes three values (x [m], y [m], yaw '
            f"[rad]), got {value!r}; or set {', '.join(map(repr, coordinates))} one by one"
        )
    x, y, yaw = (scalar_value(robot, n, c) for n, c in zip(coordinates, items))
    return x, y, yaw


def shape_of(joints: Any) -> str:
    """How joint values that are not a sequence of numbers look, for messages."""
    if isinstance(joints, (str, bytes)):
        return f"the string {joints!r}"
    try:
        return f"shape {np.shape(joints)}"
    except ValueError:  # a ragged nest of sequences
        return "a ragged sequence"
