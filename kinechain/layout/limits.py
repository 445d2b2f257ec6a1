"""Joint limits: the one-pass check of a value vector, and the sampling bounds.

Limits come from the URDF (``<limit lower upper>``); continuous joints and joints
without limits are unlimited (``-inf``, ``inf``). A value is accepted up to
:data:`LIMIT_SLACK` outside its limits. Every value must be finite and at most
``MAX_MAGNITUDE`` even with ``check_limits=False`` (forward kinematics would overflow).
"""

from __future__ import annotations

from collections.abc import Mapping
from types import MappingProxyType
from typing import Any

import numpy as np

from kinechain.constants import MAX_MAGNITUDE
from kinechain.errors import ConfigurationError, JointLimitError
from kinechain.layout.joint_types import JOINT_TYPES
from kinechain.layout.robot_layout import RobotLayout, frozen
from kinechain.layout.sampling import (
    UNBOUNDED_ANGLE,
    UNBOUNDED_LENGTH_M,
    WIDE_ANGLE_SPAN,
    WIDE_LENGTH_SPAN_M,
    sampling_bounds,
)

__all__ = [
    "LIMIT_SLACK",
    "UNBOUNDED_ANGLE",
    "UNBOUNDED_LENGTH_M",
    "WIDE_ANGLE_SPAN",
    "WIDE_LENGTH_SPAN_M",
    "LimitCheck",
    "sampling_bounds",
]

#: Joint values this far outside a URDF limit are still accepted [rad or m].
LIMIT_SLACK = 1e-9


class LimitCheck:
    """The limit check of one robot's value vectors (``joint_names`` order); read-only.

    Attributes:
        lower, upper: (dof,) limits [rad or m], ``-inf``/``inf`` where unlimited.
        sampling: ``(lower, upper)`` used for sampling (:func:`sampling_bounds`): the
            limits, one turn or +-1 m where unlimited or absurdly wide.
    """

    def __init__(self, layout: RobotLayout, joints: Mapping[str, Any]) -> None:
        self.name = layout.robot
        self.joint_names = layout.joint_names
        self.units = tuple(JOINT_TYPES[joints[n].type].unit for n in layout.joint_names)
        self.lower, self.upper = layout.lower, layout.upper
        big = MAX_MAGNITUDE
        # bounds for the one-pass check: NaN fails every comparison, +-inf fails these
        self.lo_check = frozen(np.where(np.isfinite(self.lower), self.lower - LIMIT_SLACK, -big))
        self.hi_check = frozen(np.where(np.isfinite(self.upper), self.upper + LIMIT_SLACK, big))
        self._bounds = (self.lo_check.tolist(), self.hi_check.tolist())
        self._finite = ([-big] * len(self.lower), [big] * len(self.lower))
        self.sampling = sampling_bounds(self.lower, self.upper, self.units)

    def as_mapping(self) -> Mapping[str, tuple[float, float]]:
        """``joint -> (lower, upper)`` [rad] or [m], read-only."""
        pairs = zip(self.joint_names, self.lower.tolist(), self.upper.tolist())
        return MappingProxyType({n: (lo, hi) for n, lo, hi in pairs})

    def check(self, v: np.ndarray, check_limits: bool = True) -> None:
        """Raise for a value outside its limits (``check_limits``), NaN/inf or huge."""
        if not self.within(v.tolist(), check_limits):
            self.raise_bad_values(v)

    def within(self, values: Any, check_limits: bool = True) -> bool:
        """Whether every value of ``values`` (dof numbers, ``joint_names`` order; a list or
        tuple) is finite, at most ``MAX_MAGNITUDE`` and (``check_limits``) within limits."""
        lo, hi = self._bounds if check_limits else self._finite
        # a plain loop beats three numpy calls for a robot's handful of joints; NaN
        # fails both comparisons and +-inf fails the finite stand-in bounds
        for x, lo_k, hi_k in zip(values, lo, hi):
            if not lo_k <= x <= hi_k:
                return False
        return True

    def raise_bad_values(self, v: np.ndarray) -> None:
        """The error for the first bad value of ``v`` (not finite, huge, out of limits)."""
        finite = np.isfinite(v)
        if not finite.all():
            k = int(np.flatnonzero(~finite)[0])
            raise ConfigurationError(
                f'{self.name}: joint "{self.joint_names[k]}" has value {v[k]}; values must be finite'
            )
        huge = np.abs(v) > MAX_MAGNITUDE
        if huge.any():
            k = int(np.flatnonzero(huge)[0])
            raise ConfigurationError(
                f'{self.name}: joint "{self.joint_names[k]}" = {v[k]:.6g} is beyond '
                f"MAX_MAGNITUDE = {MAX_MAGNITUDE:g}; forward kinematics would overflow"
            )
        k = int(np.flatnonzero((v < self.lo_check) | (v > self.hi_check))[0])
        raise JointLimitError(
            f'{self.name}: joint "{self.joint_names[k]}" = {v[k]:.6g} is outside its limits '
            f"[{self.lower[k]:.6g}, {self.upper[k]:.6g}] "
            f"({'m' if self.units[k] == 'm' else 'rad'}); "
            "pass check_limits=False to accept it"
        )
