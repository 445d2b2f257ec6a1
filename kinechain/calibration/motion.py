"""Whether a set of robot motions can determine a hand-eye calibration.

The relative motions ``alpha = A_j A_i^-1`` of every pair of samples
(:func:`~kinechain.calibration.closed_form.relative_motions`) must rotate about at least two
axes that are not parallel: about one axis only, the rotation of the mount about it and its
translation along it are not observable, and every closed-form method returns a number
that can be metres or a hundred degrees off. The measure is the ratio of the smallest to
the largest singular value of the stacked relative rotation vectors: 0.2 to 0.8 for diverse
motions, below 0.02 for parallel axes, at every noise level tried.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from kinechain.calibration.lie import log_so3
from kinechain.errors import DegenerateMotionError

__all__ = ["MIN_SAMPLES", "MotionSpread", "motion_spread", "check_motion"]

#: Fewest samples a calibration takes: two relative motions about different axes.
MIN_SAMPLES = 3


@dataclass(frozen=True)
class MotionSpread:
    """The motions' spread: ``axis_ratio`` (smallest over largest singular value of the
    stacked relative rotation vectors) [dimensionless], ``max_rotation_deg`` (largest
    relative rotation) [deg], ``axis`` (the best-determined rotation axis, unit (3,))."""

    axis_ratio: float
    max_rotation_deg: float
    axis: tuple[float, float, float]


def motion_spread(alpha: np.ndarray) -> MotionSpread:
    """The spread of relative motions ``alpha`` (P, 4, 4)."""
    w = log_so3(alpha[:, :3, :3])
    _, s, Vt = np.linalg.svd(w, full_matrices=False) if len(w) else (None, np.zeros(3), np.eye(3))
    ratio = float(s[-1] / s[0]) if len(s) == 3 and s[0] > 0 else 0.0
    largest = float(np.degrees(np.linalg.norm(w, axis=1).max())) if len(w) else 0.0
    return MotionSpread(ratio, largest, tuple(float(v) for v in Vt[0]))


def check_motion(
    n: int, spread: MotionSpread, min_ratio: float, warn_ratio: float, min_rotation_deg: float
) -> tuple[str, ...]:
    """Refuse (:class:`DegenerateMotionError`) ``n`` samples with ``spread`` that cannot
    determine the mount; return the warnings of a weak set."""
    if n < MIN_SAMPLES:
        raise DegenerateMotionError(
            f"hand-eye calibration needs at least {MIN_SAMPLES} samples (two relative motions "
            f"about different axes), got {n}; add poses that rotate the link about two "
            "non-parallel axes",
            spread.axis_ratio,
            spread.max_rotation_deg,
        )
    fix = (
        f"add poses that rotate the link about a second axis, not parallel to "
        f"{_axis(spread.axis)}, by at least {2 * min_rotation_deg:g} degrees"
    )
    if spread.max_rotation_deg < min_rotation_deg:
        raise DegenerateMotionError(
            f"the robot's rotations between samples are at most {spread.max_rotation_deg:.2f} "
            f"degrees (below min_rotation_deg = {min_rotation_deg:g}): the mount's translation "
            f"is not observable; add poses that rotate the link about two non-parallel axes by "
            f"at least {2 * min_rotation_deg:g} degrees",
            spread.axis_ratio,
            spread.max_rotation_deg,
        )
    if spread.axis_ratio < min_ratio:
        raise DegenerateMotionError(
            f"the robot's rotations between samples are all about (nearly) one axis "
            f"(axis ratio {spread.axis_ratio:.4f} < min_axis_ratio = {min_ratio:g}): the mount's "
            f"rotation about that axis and its translation along it are not observable; {fix}",
            spread.axis_ratio,
            spread.max_rotation_deg,
        )
    if spread.axis_ratio < warn_ratio or not math.isfinite(spread.axis_ratio):
        return (
            f"weak motion set: axis ratio {spread.axis_ratio:.3f} < warn_axis_ratio = "
            f"{warn_ratio:g} (diverse motions give 0.2 to 0.8); the covariance is large along "
            f"the poorly excited direction; {fix}",
        )
    return ()


def _axis(axis: tuple[float, float, float]) -> str:
    return "(" + ", ".join(f"{v:.2f}" for v in axis) + ")"
