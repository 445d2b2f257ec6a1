"""A time buffer of robot states, so detections are resolved at their own stamp.

The source document's stale-lookup case: a wrist camera on a mobile base moving
at 0.3 m/s; the detection is stamped 65 ms before the latest state, so resolving
it with the latest state misplaces it by 0.3 m/s x 0.065 s = 1.95 cm. tf2 keeps
a time-buffered frame tree and answers lookups *at the sensor stamp*;
:class:`StateBuffer` does the same for a kinechain robot: it stores time-stamped
joint states (and optionally base poses) and interpolates them at any stamp
inside the buffer: ``buffer.at(t)`` is the robot's state at ``t`` (``buffer.at(stamps)``,
one state per detection), which ``kinechain.resolve`` takes.

Stamps are seconds (float, any epoch, e.g. ROS time as ``sec + nanosec * 1e-9``).

Interpolation between the samples bracketing a stamp, with ``alpha`` in [0, 1]:

* revolute and prismatic joints: linear, ``(1 - alpha) v0 + alpha v1``;
* continuous joints: along the shorter arc, ``v0 + alpha wrap(v1 - v0)`` with
  ``wrap`` into [-pi, pi) (so 3.0 -> -3.0 rad passes through pi, not 0);
* base pose: SLERP of the rotation, ``R0 exp(alpha log(R0^T R1))``, and linear
  translation.

A stamp equal to a sample returns that sample exactly.

Threads: one writer (or several, serialised by a lock) may :meth:`~StateBuffer.add`
while any number of threads read (:meth:`~StateBuffer.at`). The samples live in an immutable
snapshot (stamps, values, base poses: read-only arrays) that ``add`` replaces with one assignment; every read
takes one reference to it, so it interpolates between samples that were in the
buffer together, exactly as a single-threaded read would.
"""

from __future__ import annotations

import math
import threading
from collections.abc import Mapping
from typing import Any

import numpy as np

import kinechain.checks as checks
from kinechain.batch.fk import fk_batch
from kinechain.batch.plan import batch_plan
from kinechain.camera.arrays import readonly
from kinechain.checks import MAX_STAMP_S, real_floats, real_scalar, stamp_scalar, stamps_array
from kinechain.errors import (
    ConfigurationError,
    ExtrapolationError,
    FrameMismatchError,
    TimestampError,
)
from kinechain.robot.state import RobotState, classify_base_pose, stamped
from kinechain.sensing.lookup import relative_batch, state_chain
from kinechain.sensing.samples import Samples, empty_samples, interpolate
from kinechain.sensing.states import States
from kinechain.transform import Transform

__all__ = ["StateBuffer", "DEFAULT_WINDOW_S", "MAX_STAMP_S"]

#: Default buffer length [s], as tf2's default cache time.
DEFAULT_WINDOW_S = 10.0


class StateBuffer:
    """Time-stamped joint states (and base poses) of one robot, like tf2's cache.

    Args:
        robot: the :class:`~kinechain.robot.model.Robot` whose states are stored.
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
    * NaN, infinite, non-real (bool, str, complex) stamps and stamps beyond
      :data:`MAX_STAMP_S` raise :class:`TimestampError`.

    Threads: :meth:`add` may run in any thread while others read; reads are exact
    (see the module docstring). The buffer pickles and deep-copies (with its robot).

    Base poses: either every sample carries one or none does; all carry the same
    labels. A base pose is a :class:`Transform` ``T_<outer>_<base_frame>`` (e.g.
    ``odom_from_base``: ``to_frame="odom"``, ``from_frame=robot.base_frame``),
    which lets :func:`~kinechain.sensing.resolve.resolve` target ``"odom"``; for a robot
    loaded with ``floating_base=True`` it may instead be the free-flyer pose
    ``T_<base_frame>_<root link>``.
    """

    def __init__(
        self, robot: Any, window: float = DEFAULT_WINDOW_S, *, check_limits: bool = True
    ) -> None:
        try:  # (never a string parsed, a bool taken as 1 s, an imaginary part dropped)
            w = real_scalar(window, "window", TimestampError)
        except TimestampError:
            w = math.nan
        if not (w > 0.0 and math.isfinite(w)):
            raise TimestampError(f"window must be a positive number of seconds, got {window!r:.60}")
        if not all(hasattr(robot, a) for a in ("dof", "joint_names", "joints", "values")):
            raise ConfigurationError(
                f"StateBuffer takes the Robot whose states it holds (kinechain.load(...)), "
                f"got {type(robot).__name__}"
            )
        self.robot = robot
        self.window = w
        self.check_limits = bool(check_limits)
        self._lock = threading.Lock()  # serialises writers; readers never take it
        self._samples = empty_samples(robot.dof)
        self._continuous = readonly(
            np.array([robot.joints[n].type == "continuous" for n in robot.joint_names], bool)
        )

    # ----------------------------------------------------------- pickling
    def __getstate__(self) -> dict[str, Any]:
        state = self.__dict__.copy()
        del state["_lock"]
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__dict__.update(state)
        self._lock = threading.Lock()
        snap = self._samples  # unpickled and deep-copied arrays come back writeable
        for a in (snap.t, snap.V, snap.B, self._continuous):
            if a is not None:
                a.flags.writeable = False

    # ------------------------------------------------------------------ state
    def __len__(self) -> int:
        return len(self._samples.t)

    def __repr__(self) -> str:
        t = self._samples.t
        span = f", {t[0]:.6f} .. {t[-1]:.6f} s" if len(t) else ""
        return f"StateBuffer({self.robot.name}, window={self.window:g} s, {len(t)} samples{span})"

    @property
    def stamps(self) -> np.ndarray:
        """Stored stamps [s], ascending (a read-only copy)."""
        return readonly(self._samples.t.copy())

    @property
    def oldest(self) -> float:
        """The oldest stored stamp [s]; :class:`ExtrapolationError` when empty."""
        return float(self._nonempty(self._samples).t[0])

    @property
    def latest(self) -> float:
        """The latest stored stamp [s]; :class:`ExtrapolationError` when empty."""
        return float(self._nonempty(self._samples).t[-1])

    @property
    def base_pose_kind(self) -> str | None:
        """``"outer"`` or ``"floating"`` when the samples carry base poses, else ``None``."""
        return self._samples.kind

    @property
    def outer_frame(self) -> str | None:
        """The ``to_frame`` of the stored outer base poses (e.g. ``"odom"``), else ``None``."""
        snap = self._samples
        if snap.kind == "outer" and snap.labels is not None:
            return snap.labels[0]
        return None

    def _nonempty(self, snap: Samples) -> Samples:
        if not len(snap.t):
            err = ExtrapolationError(
                f"the state buffer of {self.robot.name} is empty; add() states first"
            )
            err.direction, err.offset_ms, err.stamp = None, math.nan, math.nan  # type: ignore[attr-defined]
            raise err
        return snap

    # -------------------------------------------------------------------- add
    def add(self, stamp: Any, joints: Any = None, base_pose: Transform | None = None) -> bool:
        """Store the robot's state at ``stamp`` [s]; see the class docstring for the rules.

        Safe to call from several threads (writers are serialised) while others read.
        The joint values are copied: the caller's array is neither kept nor changed.

        Args:
            stamp: seconds, a real number within :data:`MAX_STAMP_S`.
            joints: joint values as :meth:`Robot.values` takes them (a mapping by
                name, missing joints at neutral, or a sequence in ``joint_names`` order).
            base_pose: the base pose at ``stamp`` (see the class docstring).

        Returns:
            ``True`` when stored, ``False`` for an identical repeat (ignored).
        """
        t = stamp_scalar(stamp)
        v = self._joint_values(joints)
        b = None if base_pose is None else classify_base_pose(self.robot, base_pose)
        with self._lock:
            snap = self._samples
            m = self._check_base_pose(snap, b)
            new = self._inserted(snap, t, v, b, m)
            if new is None:
                return False
            self._samples = new  # one assignment: readers see the old or the new samples
        return True

    def _joint_values(self, joints: Any) -> np.ndarray:
        """A read-only float64 copy of validated joint values (never the caller's array)."""
        robot = self.robot
        if joints is not None and not isinstance(joints, Mapping):
            what = f"{robot.name}: joint values"
            checks.real_array(joints, what, ConfigurationError, "in joint_names order", False)
            hit = checks.first_bool(joints)
            if hit is not None:
                k, x = hit
                name = robot.joint_names[k] if k < robot.dof else f"#{k}"
                raise ConfigurationError(
                    f'{robot.name}: joint "{name}" is the boolean {x}; joint values '
                    "must be numbers [rad or m], not True/False"
                )
        v = np.array(robot.values(joints, check_limits=self.check_limits), dtype=np.float64)
        return readonly(v)

    def _inserted(
        self,
        snap: Samples,
        t: float,
        v: np.ndarray,
        b: tuple[str, Transform] | None,
        m: np.ndarray | None,
    ) -> Samples | None:
        """``snap`` with the sample added and the window trimmed; ``None`` for a repeat."""
        ts = snap.t
        if len(ts) and t < ts[-1] - self.window:
            raise TimestampError(
                f"stamp {t:.6f} s is {1e3 * (ts[-1] - t):.3f} ms older than the latest "
                f"sample ({ts[-1]:.6f} s), beyond the buffer window of {self.window:g} s; "
                "it would be dropped at once (tf2 drops such data as TF_OLD_DATA)"
            )
        i = int(np.searchsorted(ts, t, side="left"))
        if i < len(ts) and ts[i] == t:
            same_b = m is None or snap.B is None or np.array_equal(m, snap.B[i])
            if np.array_equal(v, snap.V[i]) and same_b:
                return None
            raise TimestampError(
                f"stamp {t:.9f} s is already in the buffer with a different state; two "
                "states at one instant contradict each other (an identical repeat is ignored)"
            )
        t2 = np.insert(ts, i, t)
        V2 = np.insert(snap.V, i, v, axis=0)
        B2 = None
        if m is not None:
            B2 = m[None].copy() if snap.B is None else np.insert(snap.B, i, m, axis=0)
        k = int(np.searchsorted(t2, t2[-1] - self.window, side="left"))
        if k:
            t2, V2 = t2[k:].copy(), V2[k:].copy()
            B2 = None if B2 is None else B2[k:].copy()
        kind, labels = snap.kind, snap.labels
        if not len(ts) and b is not None:
            kind, labels = b[0], (b[1].to_frame, b[1].from_frame)
        return Samples(
            readonly(t2), readonly(V2), None if B2 is None else readonly(B2), kind, labels
        )

    def _check_base_pose(self, snap: Samples, b: tuple[str, Transform] | None) -> np.ndarray | None:
        """The matrix [m] of a classified base pose consistent with the stored ones."""
        has = bool(len(snap.t))
        if b is None:
            if has and snap.labels is not None:
                raise ConfigurationError(
                    f"this buffer's samples carry base poses (T_{snap.labels[0]}_"
                    f"{snap.labels[1]}); every sample needs one"
                )
            return None
        T = b[1]
        labels = (T.to_frame, T.from_frame)
        if has:
            if snap.labels is None:
                raise ConfigurationError(
                    "this buffer's samples carry no base pose; add every sample with one or none"
                )
            if labels != snap.labels:
                raise FrameMismatchError(
                    f"this buffer holds base poses T_{snap.labels[0]}_{snap.labels[1]}, "
                    f"got {T.name}"
                )
        return readonly(np.array(T.matrix, dtype=np.float64))

    # ------------------------------------------------------------ interpolate
    def check_range(self, s: np.ndarray, snap: Samples | None = None) -> Samples:
        """:class:`ExtrapolationError` unless every stamp lies in [oldest, latest] of
        ``snap`` (default: the current samples); returns the samples checked."""
        snap = self._nonempty(self._samples if snap is None else snap)
        lo, hi = float(snap.t[0]), float(snap.t[-1])
        if len(s) and (s.min() < lo or s.max() > hi):
            self._extrapolation(s, s < lo, s > hi, lo, hi)
        return snap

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
        self, s: np.ndarray, snap: Samples
    ) -> tuple[np.ndarray, np.ndarray | None, np.ndarray, np.ndarray]:
        """Values, base poses, gaps at stamps ``s`` from ``snap``, range-checked."""
        self.check_range(s, snap)
        return interpolate(snap, s, self._continuous)

    def at(self, stamp: Any) -> RobotState | States:
        """The robot's state at ``stamp`` [s], interpolated: a
        :class:`~kinechain.robot.state.RobotState` for one stamp (its ``stamp``,
        ``gap_before`` and ``gap_after`` set; its joint values and base pose the interpolated
        ones), or, for one stamp per detection (a sequence or array (N,)), the
        :class:`~kinechain.sensing.states.States` ``kinechain.resolve`` takes (checked
        against the buffer's range when resolved).

        Safe while other threads :meth:`add`: a state is interpolated from the samples of
        one snapshot.

        Raises:
            TimestampError: a NaN, infinite, non-real (bool, str, complex) stamp or one
                beyond :data:`MAX_STAMP_S` (per-point: the rows named).
            ExtrapolationError: one stamp before the oldest or after the latest sample
                (message: past or future, and by how many milliseconds); attributes
                ``direction`` ("past"/"future"), ``offset_ms``, ``stamp``.
        """
        if isinstance(stamp, (list, tuple)):  # strictly: ragged, bools, strings refused
            stamp = real_floats(
                stamp, "stamps: real numbers of seconds, one per point;", TimestampError
            )
        if np.ndim(stamp) == 0:
            return self._at_one(stamp_scalar(stamp))
        if not isinstance(stamp, np.ndarray):
            stamp = real_floats(stamp, "stamps: real numbers of seconds;", TimestampError)
        st = stamps_array(stamp).reshape(np.shape(stamp))
        return States(self.robot, buffer=self, stamps=readonly(st.copy()))

    def _at_one(self, t: float) -> RobotState:
        """The state at one checked stamp ``t`` [s], from one snapshot."""
        snap = self._samples
        vals, poses, gb, ga = self._interpolate(np.array([t]), snap)
        pose = None
        if poses is not None:
            lbl = snap.labels
            assert lbl is not None
            pose = Transform.from_rigid(np.array(poses[0]), lbl[0], lbl[1], "m")
        state = self.robot.at(readonly(vals[0].copy()), base_pose=pose, check_limits=False)
        return stamped(state, t, float(gb[0]), float(ga[0]))

    # ----------------------------------------------------------------- chains
    def lookup_many(
        self, target: str, sensor: str, stamps: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``T_target_sensor`` (M, 4, 4) at each stamp, with the gaps; vectorised over stamps."""
        robot = self.robot
        if len(stamps) == 0:
            return np.empty((0, 4, 4)), np.empty(0), np.empty(0)
        snap = self._samples  # one snapshot for the whole lookup
        vals, poses, gb, ga = self._interpolate(stamps, snap)
        kind = snap.kind
        outer = kind == "outer" and snap.labels is not None and target == snap.labels[0]
        ff = poses if kind == "floating" else None
        frames = [sensor] if outer else [target, sensor]
        plan = batch_plan(robot, frames)
        if plan.unsupported:  # joints the batch path cannot drive: one state per stamp
            Ms = np.empty((len(stamps), 4, 4))
            lbl = snap.labels
            for i in range(len(stamps)):
                B = None
                if poses is not None:
                    assert lbl is not None
                    B = Transform.from_rigid(np.array(poses[i]), lbl[0], lbl[1], "m")
                state = robot.at(vals[i], base_pose=B, check_limits=False)
                Ms[i] = state_chain(state, target, sensor)
            return Ms, gb, ga
        mats = fk_batch(robot, vals, frames=frames, base_poses=ff, check_limits=False)
        T_bs = mats[:, -1]
        if outer:
            assert poses is not None
            return np.matmul(poses, T_bs), gb, ga
        return relative_batch(mats[:, 0], T_bs), gb, ga
