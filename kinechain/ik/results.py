"""What inverse kinematics answers: :class:`IKSolution` (one target) and :class:`IKBatch`
(N targets). Both are frozen, their arrays read-only; both pickle and deep-copy."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, fields
from types import MappingProxyType
from typing import Any

import numpy as np

__all__ = ["ARRAYS", "IKBatch", "IKSolution", "read_only"]


def read_only(a: Any, dtype: Any = np.float64) -> np.ndarray:
    """A read-only copy of ``a``."""
    out = np.array(a, dtype=dtype)
    out.flags.writeable = False
    return out


@dataclass(frozen=True, eq=False)
class IKSolution:
    """The answer of :meth:`Robot.ik` for one target.

    Attributes:
        joints: independent joint -> value [rad or m] (read-only), ``robot.joint_names``
            order; joints not free hold their start values.
        state: the :class:`~kinechain.robot.state.RobotState` at those values (the start's
            base pose for a floating base).
        position_error: distance of the frame's origin from the target's [m], by the
            solver's forward kinematics.
        rotation_error: angle of ``R_target^T R_frame`` [rad], likewise.
        iterations: Levenberg-Marquardt iterations over all attempts.
        restarts: random restarts after the start.
        converged: within the tolerances (of the mode) and confirmed by the oracle.
        oracle_error: ``(position [m], rotation [rad])`` error of the answer by the
            independent oracle (:mod:`kinechain.verify.oracle`, FK from the URDF text).
        confirmed: the oracle's errors are within the tolerances too.
        frame: the solved frame; target_frame: the frame the target was given in.
        solve_seconds: wall time of the search [s] (the oracle's check excluded).
    """

    joints: Mapping[str, float]
    state: Any
    position_error: float
    rotation_error: float
    iterations: int
    restarts: int
    converged: bool
    oracle_error: tuple[float, float]
    confirmed: bool
    frame: str = ""
    target_frame: str = ""
    solve_seconds: float = 0.0

    def __post_init__(self) -> None:
        if not isinstance(self.joints, MappingProxyType):
            object.__setattr__(self, "joints", MappingProxyType(dict(self.joints)))

    @property
    def values(self) -> np.ndarray:
        """The joint values (dof,) [rad or m], ``robot.joint_names`` order (read-only)."""
        return self.state.values

    def __reduce__(self) -> tuple[Any, ...]:
        fields = (
            dict(self.joints), self.state, self.position_error, self.rotation_error,
            self.iterations, self.restarts, self.converged, self.oracle_error,
            self.confirmed, self.frame, self.target_frame, self.solve_seconds,
        )  # fmt: skip
        return (IKSolution, fields)

    def __repr__(self) -> str:
        verdict = "converged" if self.converged else "NOT converged"
        return (
            f"IKSolution({self.frame!r}, {verdict}, position_error={self.position_error:.3g} m, "
            f"rotation_error={self.rotation_error:.3g} rad, iterations={self.iterations}, "
            f"restarts={self.restarts}, confirmed={self.confirmed})"
        )


#: The array fields of :class:`IKBatch` (read-only, also after unpickling).
ARRAYS = ("values", "converged", "position_error", "rotation_error", "iterations", "restarts",
          "oracle_rows")  # fmt: skip


@dataclass(frozen=True, eq=False)
class IKBatch:
    """The answer of :meth:`Robot.ik_batch` for N targets.

    Attributes:
        values: (N, dof) joint values [rad or m], ``joint_names`` order, read-only: row i
            is the best found for target i (look at ``converged[i]`` before using it).
        converged: (N,) bool: row i is within the tolerances (of the mode).
        position_error: (N,) [m]; rotation_error: (N,) [rad] (solver's FK).
        iterations: (N,) Levenberg-Marquardt iterations; restarts: (N,) random restarts.
        joint_names: the columns of ``values``; frame: the solved frame.
        oracle_rows: the rows the oracle confirmed (a sample of the converged rows).
        oracle_error: ``(position [m], rotation [rad])``: the oracle's worst error over
            ``oracle_rows`` (``(0.0, 0.0)`` when none was checked).
        confirmed: every row of ``oracle_rows`` is within the tolerances by the oracle.
    """

    values: np.ndarray
    converged: np.ndarray
    position_error: np.ndarray
    rotation_error: np.ndarray
    iterations: np.ndarray
    restarts: np.ndarray
    joint_names: tuple[str, ...]
    frame: str
    oracle_rows: np.ndarray
    oracle_error: tuple[float, float]
    confirmed: bool

    def __post_init__(self) -> None:
        for name in ARRAYS:
            a = getattr(self, name)
            if a.flags.writeable:
                object.__setattr__(self, name, read_only(a, a.dtype))

    def __reduce__(self) -> tuple[Any, ...]:
        return (IKBatch, tuple(getattr(self, f.name) for f in fields(self)))

    def __len__(self) -> int:
        return int(self.values.shape[0])

    @property
    def success_rate(self) -> float:
        """Fraction of converged rows (1.0 for an empty batch)."""
        return float(self.converged.mean()) if len(self) else 1.0

    def __repr__(self) -> str:
        return (
            f"IKBatch({self.frame!r}, {int(self.converged.sum())}/{len(self)} converged, "
            f"oracle_error={self.oracle_error}, confirmed={self.confirmed})"
        )
