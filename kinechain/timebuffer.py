"""A time buffer of robot states, so detections are resolved at their own stamp.

The source document's stale-lookup case: a wrist camera on a mobile base moving
at 0.3 m/s; the detection is stamped 65 ms before the latest state, so resolving
it with the latest state misplaces it by 0.3 m/s x 0.065 s = 1.95 cm. tf2 keeps
a time-buffered frame tree and answers lookups *at the sensor stamp*;
:class:`StateBuffer` does the same for a kinechain robot: it stores time-stamped
joint states (and optionally base poses) and interpolates them at any stamp
inside the buffer, and ``robot.resolve(..., stamp=t, buffer=buf)`` uses them.

Stamps are seconds (float, any epoch, e.g. ROS time as ``sec + nanosec * 1e-9``).

Interpolation between the samples bracketing a stamp, with ``alpha`` in [0, 1]:

* revolute and prismatic joints: linear, ``(1 - alpha) v0 + alpha v1``;
* continuous joints: along the shorter arc, ``v0 + alpha wrap(v1 - v0)`` with
  ``wrap`` into [-pi, pi) (so 3.0 -> -3.0 rad passes through pi, not 0);
* base pose: SLERP of the rotation, ``R0 exp(alpha log(R0^T R1))``, and linear
  translation.

A stamp equal to a sample returns that sample exactly.
"""

from __future__ import annotations

import bisect
import math
from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType
from typing import TYPE_CHECKING, Any

import numpy as np

from .batch import batch_plan, fk_batch
from .errors import (
    ConfigurationError,
    ExtrapolationError,
    FrameMismatchError,
    ShapeError,
    TimestampError,
)
from .sensors import _classify_base_pose, _lookup
from .transform import Transform

if TYPE_CHECKING:  # pragma: no cover
    from .model import Robot

__all__ = ["StateBuffer", "State", "DEFAULT_WINDOW_S"]

#: Default buffer length [s], as tf2's default cache time.
DEFAULT_WINDOW_S = 10.0

#: Configurations per block of the vectorised chain (bounds its memory).
_CONFIG_BLOCK = 65536


@dataclass(frozen=True, eq=False)
class State:
    """The robot's state at one stamp, interpolated from a :class:`StateBuffer`.

    Attributes:
        stamp: the requested stamp [s].
        values: joint values in :attr:`Robot.joint_names` order [rad or m], read-only.
        joints: the same by joint name.
        base_pose: the interpolated base pose [m], or ``None`` if the buffer holds none.
        gap_before: ``stamp - t_before`` [s], from the sample at or before the stamp.
        gap_after: ``t_after - stamp`` [s], to the sample at or after the stamp.
    """

    stamp: float
    values: np.ndarray
    joints: Mapping[str, float]
    base_pose: Transform | None
    gap_before: float
    gap_after: float

    @property
    def gap(self) -> float:
        """Seconds to the nearest buffer sample."""
        return min(self.gap_before, self.gap_after)


def _stamp_scalar(stamp: Any) -> float:
    if isinstance(stamp, (bool, np.bool_)):
        raise TimestampError(f"a stamp must be a number of seconds, got {stamp!r}")
    try:
        t = float(stamp)
    except (TypeError, ValueError):
        raise TimestampError(f"a stamp must be a number of seconds, got {stamp!r}") from None
    if not math.isfinite(t):
        raise TimestampError(f"stamp {t} is not finite; stamps must be finite seconds")
    return t


def _stamps_array(stamps: Any) -> np.ndarray:
    """Validated float64 stamps, shape (N,); NaN/inf -> :class:`TimestampError` naming rows."""
    a = np.asarray(stamps)
    if a.dtype == object or not np.issubdtype(a.dtype, np.number) or np.iscomplexobj(a):
        raise TimestampError(f"stamps must be real numbers of seconds, got dtype {a.dtype}")
    if np.issubdtype(a.dtype, np.bool_):  # pragma: no cover - bool is not np.number
        raise TimestampError("stamps must be numbers of seconds, got booleans")
    a = a.astype(np.float64, copy=False).reshape(-1)
    bad = ~np.isfinite(a)
    if bad.any():
        rows = np.flatnonzero(bad)
        more = " ..." if len(rows) > 10 else ""
        raise TimestampError(
            f"stamps must be finite seconds; row(s) {rows[:10].tolist()}{more} are {a[rows[0]]}"
        )
    return a


def _wrap(a: np.ndarray) -> np.ndarray:
    """Angles into [-pi, pi)."""
    return np.mod(a + math.pi, 2.0 * math.pi) - math.pi


class StateBuffer:
    """Time-stamped joint states (and base poses) of one robot, like tf2's cache.

    Args:
        robot: the :class:`~kinechain.model.Robot` whose states are stored.
        window: how long samples are kept [s], measured back from the latest
            sample (default 10 s, tf2's default cache time); older samples are
            dropped on every :meth:`add`. The latest sample is always kept.
        check_limits: check added joint values against the URDF limits.

    Timestamp behaviour of :meth:`add` (documented and tested):

    * **Out-of-order** stamps (older than the latest sample) are accepted and
      inserted in time order, as tf2 accepts them, provided they are inside the
      window: a stamp older than ``latest - window`` raises
      :class:`TimestampError` (tf2 drops such data with a warning; kinechain
      does not drop silently).
    * A **repeated** stamp with an *identical* state (the same joint values and
      base pose, bit for bit) is ignored: ``add`` returns ``False`` (a
      republished message). A repeated stamp with a *different* state raises
      :class:`TimestampError`: two states at one instant contradict each other.
    * NaN, infinite or non-numeric stamps raise :class:`TimestampError`.

    Base poses: either every sample carries one or none does; all carry the same
    labels. A base pose is a :class:`Transform` ``T_<outer>_<base_frame>`` (e.g.
    ``odom_from_base``: ``to_frame="odom"``, ``from_frame=robot.base_frame``),
    which lets :func:`~kinechain.sensors.resolve` target ``"odom"``; for a robot
    loaded with ``floating_base=True`` it may instead be the free-flyer pose
    ``T_<base_frame>_<root link>``.
    """

    def __init__(
        self, robot: Robot, window: float = DEFAULT_WINDOW_S, *, check_limits: bool = True
    ) -> None:
        try:
            w = math.nan if isinstance(window, (bool, np.bool_)) else float(window)
        except (TypeError, ValueError):
            w = math.nan
        if not (w > 0.0 and math.isfinite(w)):
            raise TimestampError(f"window must be a positive number of seconds, got {window!r}")
        self.robot = robot
        self.window = w
        self.check_limits = bool(check_limits)
        self.base_pose_kind: str | None = None
        self._labels: tuple[str, str] | None = None
        self._t: list[float] = []
        self._v: list[np.ndarray] = []
        self._b: list[np.ndarray] = []
        self._cache: tuple[np.ndarray, np.ndarray, np.ndarray | None] | None = None
        self._continuous = np.array(
            [robot.joints[n].type == "continuous" for n in robot.joint_names], bool
        )

    # ------------------------------------------------------------------ state
    def __len__(self) -> int:
        return len(self._t)

    def __repr__(self) -> str:
        span = f", {self.oldest:.6f} .. {self.latest:.6f} s" if self._t else ""
        return (
            f"StateBuffer({self.robot.name}, window={self.window:g} s, {len(self)} samples{span})"
        )

    @property
    def stamps(self) -> np.ndarray:
        """Stored stamps [s], ascending (a read-only copy)."""
        a = np.array(self._t, float)
        a.flags.writeable = False
        return a

    @property
    def oldest(self) -> float:
        """The oldest stored stamp [s]; :class:`ExtrapolationError` when empty."""
        self._nonempty()
        return self._t[0]

    @property
    def latest(self) -> float:
        """The latest stored stamp [s]; :class:`ExtrapolationError` when empty."""
        self._nonempty()
        return self._t[-1]

    @property
    def outer_frame(self) -> str | None:
        """The ``to_frame`` of the stored outer base poses (e.g. ``"odom"``), else ``None``."""
        if self.base_pose_kind == "outer" and self._labels is not None:
            return self._labels[0]
        return None

    def _nonempty(self) -> None:
        if not self._t:
            err = ExtrapolationError(
                f"the state buffer of {self.robot.name} is empty; add() states first"
            )
            err.direction, err.offset_ms, err.stamp = None, math.nan, math.nan  # type: ignore[attr-defined]
            raise err

    # -------------------------------------------------------------------- add
    def add(self, stamp: Any, joints: Any = None, base_pose: Transform | None = None) -> bool:
        """Store the robot's state at ``stamp`` [s]; see the class docstring for the rules.

        Args:
            stamp: seconds.
            joints: joint values as :meth:`Robot.values` takes them (a mapping by
                name, missing joints at neutral, or a sequence in ``joint_names`` order).
            base_pose: the base pose at ``stamp`` (see the class docstring).

        Returns:
            ``True`` when stored, ``False`` for an identical repeat (ignored).
        """
        t = _stamp_scalar(stamp)
        v = self.robot.values(joints, check_limits=self.check_limits)
        v.flags.writeable = False
        b = self._check_base_pose(base_pose)
        if self._t and t < self._t[-1] - self.window:
            raise TimestampError(
                f"stamp {t:.6f} s is {1e3 * (self._t[-1] - t):.3f} ms older than the latest "
                f"sample ({self._t[-1]:.6f} s), beyond the buffer window of {self.window:g} s; "
                "it would be dropped at once (tf2 drops such data as TF_OLD_DATA)"
            )
        i = bisect.bisect_left(self._t, t)
        if i < len(self._t) and self._t[i] == t:
            same_b = b is None or np.array_equal(b[2], self._b[i])
            if np.array_equal(v, self._v[i]) and same_b:
                return False
            raise TimestampError(
                f"stamp {t:.9f} s is already in the buffer with a different state; two "
                "states at one instant contradict each other (an identical repeat is ignored)"
            )
        if not self._t and b is not None:
            self.base_pose_kind, self._labels = b[0], b[1]
        self._t.insert(i, t)
        self._v.insert(i, v)
        if b is not None:
            self._b.insert(i, b[2])
        k = bisect.bisect_left(self._t, self._t[-1] - self.window)
        if k:
            del self._t[:k], self._v[:k]
            if self._b:
                del self._b[:k]
        self._cache = None
        return True

    def _check_base_pose(self, base_pose: Any) -> tuple[str, tuple[str, str], np.ndarray] | None:
        """``(kind, labels, matrix [m])`` of a base pose consistent with the stored ones."""
        has = bool(self._t)
        if base_pose is None:
            if has and self._labels is not None:
                raise ConfigurationError(
                    f"this buffer's samples carry base poses (T_{self._labels[0]}_"
                    f"{self._labels[1]}); every sample needs one"
                )
            return None
        kind, T = _classify_base_pose(self.robot, base_pose)
        labels = (T.to_frame, T.from_frame)
        if has:
            if self._labels is None:
                raise ConfigurationError(
                    "this buffer's samples carry no base pose; add every sample with one or none"
                )
            if labels != self._labels:
                raise FrameMismatchError(
                    f"this buffer holds base poses T_{self._labels[0]}_{self._labels[1]}, "
                    f"got {T.name}"
                )
        m = np.array(T.matrix)
        m.flags.writeable = False
        return kind, labels, m

    # ------------------------------------------------------------ interpolate
    def _arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
        if self._cache is None:
            t = np.array(self._t, float)
            V = np.array(self._v, float).reshape(len(t), -1)
            B = np.array(self._b, float) if self._b else None
            self._cache = (t, V, B)
        return self._cache

    def _check_range(self, s: np.ndarray) -> None:
        """:class:`ExtrapolationError` unless every stamp lies in [oldest, latest]."""
        self._nonempty()
        lo, hi = self._t[0], self._t[-1]
        if len(s) and (s.min() < lo or s.max() > hi):
            self._extrapolation(s, s < lo, s > hi, lo, hi)

    def _bracket(self, s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Indices ``(k0, k1)`` of the samples bracketing each stamp, and ``alpha``."""
        self._check_range(s)
        t, _, _ = self._arrays()
        k0 = np.searchsorted(t, s, side="right") - 1
        k0 = np.clip(k0, 0, len(t) - 1)
        k1 = np.minimum(k0 + 1, len(t) - 1)
        k0 = np.where((k0 == k1) & (k0 > 0), k0 - 1, k0)  # s == the latest: alpha = 1
        dt = t[k1] - t[k0]
        with np.errstate(invalid="ignore", divide="ignore"):
            alpha = np.where(dt > 0.0, (s - t[k0]) / np.where(dt > 0.0, dt, 1.0), 0.0)
        return k0, k1, np.clip(alpha, 0.0, 1.0)

    def _extrapolation(
        self, s: np.ndarray, past: np.ndarray, future: np.ndarray, lo: float, hi: float
    ) -> None:
        n = len(s)
        if past.any():
            k = int(np.argmin(np.where(past, s, np.inf)))
            off = lo - float(s[k])
            direction, edge, which = "past", lo, "before the oldest"
            count = int(past.sum())
        else:
            k = int(np.argmax(np.where(future, s, -np.inf)))
            off = float(s[k]) - hi
            direction, edge, which = "future", hi, "after the latest"
            count = int(future.sum())
        rows = f" ({count} of {n} stamps; worst row {k})" if n > 1 else ""
        hint = (
            f"the buffer keeps {self.window:g} s; resolve detections sooner"
            if direction == "past"
            else "wait for the robot state at the detection's stamp"
        )
        err = ExtrapolationError(
            f"lookup would require extrapolation {1e3 * off:.3f} ms into the {direction}: "
            f"stamp {float(s[k]):.6f} s is {1e3 * off:.3f} ms {which} sample "
            f"({edge:.6f} s) of the {self.robot.name} state buffer{rows}; {hint}"
        )
        err.direction, err.offset_ms, err.stamp = direction, 1e3 * off, float(s[k])  # type: ignore[attr-defined]
        raise err

    def _interpolate(
        self, s: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray | None, np.ndarray, np.ndarray]:
        """Values (M, dof), base poses (M, 4, 4) or None, gap_before, gap_after at stamps ``s``."""
        k0, k1, a = self._bracket(s)
        t, V, B = self._arrays()
        v0, v1 = V[k0], V[k1]
        ac = a[:, None]
        vals = (1.0 - ac) * v0 + ac * v1
        ct = self._continuous
        if ct.any():
            vals[:, ct] = v0[:, ct] + ac * _wrap(v1[:, ct] - v0[:, ct])
        vals[a == 0.0] = v0[a == 0.0]  # a stamp on a sample returns that sample exactly
        vals[a == 1.0] = v1[a == 1.0]
        gap_before = np.where(s >= t[k1], s - t[k1], s - t[k0])
        gap_before = np.maximum(gap_before, 0.0)
        gap_after = np.where(s <= t[k0], t[k0] - s, t[k1] - s)
        gap_after = np.maximum(gap_after, 0.0)
        poses = None
        if B is not None:
            poses = _interpolate_poses(B[k0], B[k1], a)
        return vals, poses, gap_before, gap_after

    def configuration_at(self, stamp: Any) -> State:
        """The interpolated state at ``stamp`` [s] (a scalar).

        Raises:
            TimestampError: a NaN, infinite or non-numeric stamp.
            ExtrapolationError: a stamp before the oldest or after the latest
                sample (message: past or future, and by how many milliseconds);
                attributes ``direction`` ("past"/"future"), ``offset_ms``, ``stamp``.
        """
        if np.ndim(stamp) != 0:
            raise ShapeError(
                "configuration_at takes one stamp; resolve(..., stamp=array) handles one "
                "stamp per point"
            )
        t = _stamp_scalar(stamp)
        vals, poses, gb, ga = self._interpolate(np.array([t]))
        v = vals[0]
        v.flags.writeable = False
        pose = None
        if poses is not None:
            lbl = self._labels
            assert lbl is not None
            pose = Transform._trusted(np.array(poses[0]), lbl[0], lbl[1], "m")
        joints = MappingProxyType(dict(zip(self.robot.joint_names, v.tolist())))
        return State(t, v, joints, pose, float(gb[0]), float(ga[0]))

    # ----------------------------------------------------------------- chains
    def _lookup_many(
        self, target: str, sensor: str, stamps: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``T_target_sensor`` (M, 4, 4) at each stamp, with the gaps; vectorised over stamps."""
        robot = self.robot
        if len(stamps) == 0:
            return np.empty((0, 4, 4)), np.empty(0), np.empty(0)
        vals, poses, gb, ga = self._interpolate(stamps)
        kind = self.base_pose_kind
        outer = kind == "outer" and target == self.outer_frame
        ff = poses if kind == "floating" else None
        frames = [sensor] if outer else [target, sensor]
        plan = batch_plan(robot, frames)
        if plan.unsupported:  # joints the batch path cannot drive: one lookup per stamp
            Ms = np.empty((len(stamps), 4, 4))
            lbl = self._labels
            for i in range(len(stamps)):
                B = None
                if poses is not None:
                    assert lbl is not None
                    B = Transform._trusted(np.array(poses[i]), lbl[0], lbl[1], "m")
                Ms[i] = _lookup(robot, target, sensor, vals[i], kind, B)
            return Ms, gb, ga
        mats = fk_batch(robot, vals, frames=frames, base_poses=ff, check_limits=False)
        T_bs = mats[:, -1]
        if outer:
            assert poses is not None
            return np.matmul(poses, T_bs), gb, ga
        return np.matmul(_rigid_inverse(mats[:, 0]), T_bs), gb, ga


def _interpolate_poses(B0: np.ndarray, B1: np.ndarray, a: np.ndarray) -> np.ndarray:
    """SLERP of the rotations and linear translations, vectorised; exact at alpha 0 and 1."""
    from scipy.spatial.transform import Rotation

    R0, R1 = B0[:, :3, :3], B1[:, :3, :3]
    rel = Rotation.from_matrix(np.matmul(np.swapaxes(R0, 1, 2), R1)).as_rotvec()
    step = Rotation.from_rotvec(a[:, None] * rel).as_matrix().reshape(-1, 3, 3)
    out = np.empty_like(B0)
    out[:, :3, :3] = np.matmul(R0, step)
    out[:, :3, 3] = (1.0 - a[:, None]) * B0[:, :3, 3] + a[:, None] * B1[:, :3, 3]
    out[:, 3] = (0.0, 0.0, 0.0, 1.0)
    out[a == 0.0] = B0[a == 0.0]
    out[a == 1.0] = B1[a == 1.0]
    return out


def _rigid_inverse(T: np.ndarray) -> np.ndarray:
    out = np.empty_like(T)
    Rt = np.swapaxes(T[:, :3, :3], 1, 2)
    out[:, :3, :3] = Rt
    out[:, :3, 3] = -np.einsum("mij,mj->mi", Rt, T[:, :3, 3])
    out[:, 3] = (0.0, 0.0, 0.0, 1.0)
    return out
