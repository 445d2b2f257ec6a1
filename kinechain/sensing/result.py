"""The value :func:`~kinechain.sensing.resolve.resolve` returns: detections resolved into a
target frame, with the round-trip error, stamps, covariance and plausibility warnings."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from kinechain.camera.arrays import readonly
from kinechain.errors import ShapeError
from kinechain.transform import Transform

__all__ = ["Resolution"]


@dataclass(frozen=True, eq=False)
class Resolution:
    """Detections resolved into a target frame (immutable; arrays read-only).

    Attributes:
        points: the points in ``frame`` [m], read-only, shape as the input ((3,) or (N, 3)).
        frame: the target frame the points are expressed in.
        sensor: the sensor frame the detections were given in.
        round_trip_error: epsilon = max_i ||T^-1 (T p_i) - p_i||_2 [m], the input
            converted to metres (0.0 for no points).
        trusted: ``round_trip_error <= ROUND_TRIP_TOLERANCE_M``.
        transform: ``T_frame_sensor`` used [m]; ``None`` when per-point stamps
            needed several (then see ``transforms`` / :meth:`transform_for`).
        worst_row: the row attaining ``round_trip_error`` (-1 for no points).
        unit: always ``"m"``.
        stamp: the detection stamp(s) [s] for stamped resolutions, else ``None``.
        gap_before, gap_after: seconds from the buffer sample at or before each
            stamp to the stamp, and from the stamp to the sample at or after it
            (scalars, or read-only arrays of shape (N,) for per-point stamps).
        transforms: for per-point stamps, ``T_frame_sensor`` per distinct stamp,
            read-only, shape (M, 4, 4) [m]; ``transform_index`` (N,) maps rows to it.
        covariance: first-order covariance of each point in ``frame`` [m^2], read-only,
            shape (3, 3) for one point or (N, 3, 3), when noise was given (see
            :mod:`kinechain.sensing.covariance`), else ``None``.
        warnings: plausibility warnings, one line each (e.g. a detection farther from the
            sensor than its ``max_range``, with the unit that would make it plausible);
            ``kinechain.resolve`` also issues each one as a
            :class:`~kinechain.errors.KinechainWarning` (filter it, or raise on it).
        pixel_round_trip_error: for pixel detections, the largest pixel round trip
            ``|project(back_project(uv)) - uv|`` [px] over every pixel (the undistortion's
            part of the epsilon gate); ``None`` for points.
    """

    points: np.ndarray
    frame: str
    sensor: str
    round_trip_error: float
    trusted: bool
    transform: Transform | None
    worst_row: int = -1
    unit: str = "m"
    stamp: float | np.ndarray | None = None
    gap_before: float | np.ndarray | None = None
    gap_after: float | np.ndarray | None = None
    transforms: np.ndarray | None = field(default=None, repr=False)
    transform_index: np.ndarray | None = field(default=None, repr=False)
    covariance: np.ndarray | None = field(default=None, repr=False)
    warnings: tuple[str, ...] = ()
    pixel_round_trip_error: float | None = None

    @property
    def gap(self) -> float | np.ndarray | None:
        """Seconds to the nearest buffer sample: ``min(gap_before, gap_after)``."""
        if self.gap_before is None or self.gap_after is None:
            return None
        g = np.minimum(self.gap_before, self.gap_after)
        return float(g) if np.ndim(g) == 0 else readonly(g)

    def transform_for(self, row: int) -> Transform:
        """``T_frame_sensor`` used for point ``row`` (0 <= row < len(self); a negative row
        counts from the end, as in a list). ShapeError for any other row."""
        n = len(self)
        if not isinstance(row, (int, np.integer)) or isinstance(row, bool) or not -n <= row < n:
            raise ShapeError(f"row must be a point index in [-{n}, {n}), got {row!r}")
        if self.transform is not None:
            return self.transform
        assert self.transforms is not None and self.transform_index is not None
        m = np.array(self.transforms[int(self.transform_index[row])])
        return Transform.from_rigid(m, self.frame, self.sensor, "m")

    def __len__(self) -> int:
        return 1 if self.points.ndim == 1 else len(self.points)

    def __setstate__(self, state: dict[str, Any]) -> None:
        """Unpickle (and deep-copy) with every array read-only again, as it was."""
        for key, value in state.items():
            if isinstance(value, np.ndarray):
                value.flags.writeable = False
            object.__setattr__(self, key, value)

    def __repr__(self) -> str:
        stamp = ""
        if self.stamp is not None:
            stamp = (
                f", stamp={self.stamp:.6f} s"
                if np.ndim(self.stamp) == 0
                else f", {len(np.unique(self.stamp))} stamps"
            )
        return (
            f"Resolution({len(self)} point(s) {self.sensor} -> {self.frame} [m], "
            f"round_trip_error={self.round_trip_error:.3e} m, trusted={self.trusted}{stamp}"
            + (f", {len(self.warnings)} warning(s)" if self.warnings else "")
            + ")"
        )
