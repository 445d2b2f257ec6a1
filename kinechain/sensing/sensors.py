"""Sensor frames attached to links, and detections resolved out of them.

A sensor is a frame rigidly attached to a parent link by ``T_parent_sensor``;
once attached, ``fk``, ``transform`` and the CLI see it like any link.
Camera frames are *optical* frames: z forward, x right, y down (OpenCV, ROS
``*_optical_frame``).

:func:`resolve` is the source document's algorithm applied to detections: it
maps points given in a sensor frame into a target frame with ``T_target_sensor``
and then applies ``T_target_sensor^-1`` to the result and compares with the
input, giving the round-trip error

    epsilon = max_i || T^-1 (T p_i) - p_i ||_2   [m]

over every point. ``epsilon <= ROUND_TRIP_TOLERANCE_M`` marks the result
trusted; above it :class:`~kinechain.errors.UntrustedTransformError` is raised
unless ``allow_untrusted=True``. What epsilon can and cannot see: it measures
the *numerical* consistency of the transform and its inverse on these points
(a drifted, non-rigid rotation block, lost float64 precision on far points,
overflow). Wrong frame labels and wrong units are caught by the labels
themselves (``frame=``, ``unit=``, :class:`~kinechain.transform.Transform`),
and a stale state by passing the detection's ``stamp`` with a
:class:`~kinechain.sensing.timebuffer.StateBuffer`: a stale but rigid transform round-
trips perfectly, which is why the stamp, not epsilon, is the guard there.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from kinechain.constants import ROUND_TRIP_TOLERANCE_M, UNIT_SCALE_M
from kinechain.errors import (
    ConfigurationError,
    FrameMismatchError,
    FrameNotFoundError,
    SensorError,
    ShapeError,
    TimestampError,
    UnitMismatchError,
    UntrustedTransformError,
    unknown_name_message,
)
from kinechain.robot.chain import relative_transform
from kinechain.transform import Transform

if TYPE_CHECKING:  # pragma: no cover
    from kinechain.robot.model import Robot
    from kinechain.robot.registry import RobotEntry
    from kinechain.sensing.timebuffer import StateBuffer

__all__ = [
    "CameraIntrinsics",
    "Sensor",
    "Resolution",
    "attach_sensor",
    "attach_declared_sensors",
    "resolve",
    "resolve_pixels",
    "R_BODY_OPTICAL",
]

#: Rotation from a camera's optical frame (z forward, x right, y down) into the ROS body
#: frame of its link (x forward, y left, z up): rpy (-pi/2, 0, -pi/2). ``R_body_optical``.
R_BODY_OPTICAL = np.array([[0.0, 0.0, 1.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0]])
R_BODY_OPTICAL.flags.writeable = False

#: Rows per block of the resolve kernel: small enough that the round-trip scratch
#: stays in cache, large enough that the per-block Python overhead is negligible.
_BLOCK_ROWS = 8192

#: A pixel may lie this far outside the image's pixel centres [px] (OpenCV places
#: pixel centres at integers, so the image covers [-0.5, width - 0.5]).
_PIXEL_MARGIN = 0.5


@dataclass(frozen=True)
class CameraIntrinsics:
    """Pinhole intrinsics [px]: focal lengths, principal point, image size."""

    fx: float
    fy: float
    cx: float
    cy: float
    width: int
    height: int

    def __post_init__(self) -> None:
        for k in ("fx", "fy", "cx", "cy"):
            v = getattr(self, k)
            if not math.isfinite(v) or (k in ("fx", "fy") and v <= 0):
                raise SensorError(
                    f"camera intrinsics: {k} = {v} must be finite (and > 0 for focal lengths)"
                )
        if self.width <= 0 or self.height <= 0:
            raise SensorError(
                f"camera intrinsics: image size {self.width}x{self.height} must be positive"
            )

    def back_project(self, uv: Any, depth: Any) -> np.ndarray:
        """Pixels with depth to points in the optical frame, in the unit of ``depth``.

        ``x = (u - cx) z / fx``, ``y = (v - cy) z / fy``, ``z = depth``.

        Args:
            uv: pixel coordinates ``(u, v)`` [px], shape (2,) or (N, 2); u to the
                right, v down, pixel centres at integers (OpenCV).
            depth: distance along the optical z axis, scalar or shape (N,), > 0.

        Returns:
            Points, shape (3,) for one pixel or (N, 3).

        Raises:
            ShapeError: wrong shapes, non-finite pixels, a pixel outside the image
                (``[-0.5, width - 0.5] x [-0.5, height - 0.5]``, which catches
                swapped ``(v, u)``), or a non-positive / NaN depth; the message
                names the rows.
        """
        a = np.asarray(uv)
        _check_real(a, "pixel coordinates uv")
        if a.shape[-1:] != (2,) or a.ndim not in (1, 2):
            raise ShapeError(f"pixel coordinates uv must have shape (2,) or (N, 2), got {a.shape}")
        single = a.ndim == 1
        a2 = np.atleast_2d(a).astype(np.float64, copy=False)
        n = len(a2)
        d = np.asarray(depth)
        _check_real(d, "depth")
        if d.ndim == 0:
            z = np.full(n, float(d))
        elif d.shape == (n,) and not single:
            z = d.astype(np.float64, copy=False)
        else:
            want = "a scalar" if single else f"a scalar or shape ({n},)"
            raise ShapeError(f"depth must be {want} for uv of shape {a.shape}, got {d.shape}")
        bad = ~np.isfinite(a2).all(axis=1)
        if bad.any():
            raise ShapeError(f"pixel coordinates uv contain NaN or inf ({_rows(bad)})")
        bad = ~(z > 0.0) | ~np.isfinite(z)
        if bad.any():
            k = int(np.flatnonzero(bad)[0])
            raise ShapeError(
                f"depth must be finite and > 0 along the optical z axis ({_rows(bad)}; "
                f"first: {z[k]!r})"
            )
        u, v = a2[:, 0], a2[:, 1]
        lo = -_PIXEL_MARGIN
        bad = (
            (u < lo)
            | (u > self.width - _PIXEL_MARGIN)
            | (v < lo)
            | (v > self.height - _PIXEL_MARGIN)
        )
        if bad.any():
            k = int(np.flatnonzero(bad)[0])
            raise ShapeError(
                f"pixel (u, v) = ({u[k]:g}, {v[k]:g}) lies outside the {self.width}x{self.height} "
                f"image ({_rows(bad)}); u runs along the width, v along the height"
            )
        out = np.empty((n, 3))
        np.multiply(u - self.cx, z, out=out[:, 0])
        out[:, 0] /= self.fx
        np.multiply(v - self.cy, z, out=out[:, 1])
        out[:, 1] /= self.fy
        out[:, 2] = z
        return out[0] if single else out


@dataclass(frozen=True)
class Sensor:
    """A sensor frame: ``name``, its ``parent`` link and ``T_parent_sensor`` (unit m)."""

    name: str
    parent: str
    T_parent_sensor: Transform
    intrinsics: CameraIntrinsics | None = None


def attach_sensor(
    robot: Robot,
    name: str,
    parent: str,
    T_parent_sensor: Transform,
    *,
    intrinsics: CameraIntrinsics | None = None,
) -> Sensor:
    """Attach a sensor frame ``name`` to link ``parent`` of ``robot``.

    Raises :class:`SensorError` when ``name`` collides with an existing frame,
    :class:`FrameNotFoundError` when ``parent`` does not exist, and
    :class:`FrameMismatchError` when ``T_parent_sensor`` is not labelled
    ``to_frame=parent, from_frame=name``.

    Safe while other threads use ``robot``: they see the robot without the sensor
    or with it, and every existing frame unchanged either way.
    """
    if not isinstance(T_parent_sensor, Transform):
        raise SensorError(f'sensor "{name}": T_parent_sensor must be a Transform')
    if not isinstance(name, str) or not name:
        raise SensorError(f"sensor name must be a non-empty string, got {name!r}")
    if name in robot.frame_names:
        kind = "sensor" if name in robot.sensors else "frame"
        raise SensorError(
            f'sensor "{name}" collides with an existing {kind} of {robot.name}; choose another name'
        )
    robot.frame_index(parent)  # raises FrameNotFoundError with suggestions
    if T_parent_sensor.to_frame != parent or T_parent_sensor.from_frame != name:
        raise FrameMismatchError(
            f'sensor "{name}" on "{parent}" needs T_{parent}_{name}, got {T_parent_sensor.name}'
        )
    if T_parent_sensor.unit != "m":
        raise UnitMismatchError(
            f'sensor "{name}": T_parent_sensor is in [{T_parent_sensor.unit}]; '
            'convert it explicitly with .to_unit("m")'
        )
    if intrinsics is not None and not isinstance(intrinsics, CameraIntrinsics):
        raise SensorError(f'sensor "{name}": intrinsics must be CameraIntrinsics or None')
    sensor = Sensor(name, parent, T_parent_sensor, intrinsics)
    # checks the name again under the robot's lock, and publishes the frame and the
    # sensor together: threads computing meanwhile never see half of it
    robot._add_sensor_frame(sensor)
    return sensor


def attach_declared_sensors(robot: Robot, entry: RobotEntry) -> None:
    """Attach the sensors ``robots/sensors.json`` declares for ``entry`` (units as the file states)."""
    for decl in entry.sensors:
        d: dict[str, Any] = dict(decl)
        T = Transform.from_xyz_rpy(
            d.get("xyz", (0, 0, 0)),
            d.get("rpy", (0, 0, 0)),
            to_frame=d["parent"],
            from_frame=d["name"],
        )
        if d.get("optical_from_body"):
            R_opt = Transform(R_BODY_OPTICAL, (0, 0, 0), to_frame=d["name"], from_frame=d["name"])
            T = Transform.from_rigid(np.array(T.matrix @ R_opt.matrix), d["parent"], d["name"], "m")
        intr = CameraIntrinsics(**d["intrinsics"]) if "intrinsics" in d else None
        attach_sensor(robot, d["name"], d["parent"], T, intrinsics=intr)


# ---------------------------------------------------------------- resolution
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

    @property
    def gap(self) -> float | np.ndarray | None:
        """Seconds to the nearest buffer sample: ``min(gap_before, gap_after)``."""
        if self.gap_before is None or self.gap_after is None:
            return None
        g = np.minimum(self.gap_before, self.gap_after)
        return float(g) if np.ndim(g) == 0 else _readonly(g)

    def transform_for(self, row: int) -> Transform:
        """``T_frame_sensor`` used for point ``row``."""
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
            f"round_trip_error={self.round_trip_error:.3e} m, trusted={self.trusted}{stamp})"
        )


def _readonly(a: np.ndarray) -> np.ndarray:
    a.flags.writeable = False
    return a


def _rows(bad: np.ndarray) -> str:
    rows = np.flatnonzero(bad)
    more = " ..." if len(rows) > 10 else ""
    return f"row(s) {rows[:10].tolist()}{more}"


def _check_real(a: np.ndarray, what: str) -> None:
    if a.dtype == object or not np.issubdtype(a.dtype, np.number) or np.iscomplexobj(a):
        raise ShapeError(f"{what} must be real numbers, got dtype {a.dtype}")


def _unit_scale(unit: Any) -> float:
    if not isinstance(unit, str) or unit not in UNIT_SCALE_M:
        raise UnitMismatchError(
            f"Unknown length unit {unit!r} for detections; valid units: {sorted(UNIT_SCALE_M)} "
            '(state the unit the sensor reports, e.g. unit="mm" for a depth camera)'
        )
    return float(UNIT_SCALE_M[unit])


def _as_detections(points: Any) -> np.ndarray:
    """Validated dtype and shape, as float64 (N, 3); finiteness is checked after the pass."""
    p = np.asarray(points)
    _check_real(p, "detections")
    if p.shape[-1:] != (3,) or p.ndim not in (1, 2):
        raise ShapeError(f"detections must have shape (3,) or (N, 3), got {p.shape}")
    return np.atleast_2d(p).astype(np.float64, copy=False)


def _sensor(robot: Robot, name: Any) -> Sensor:
    sensor = robot.sensors.get(name) if isinstance(name, str) else None
    if sensor is None:
        msg = unknown_name_message("sensor", str(name), robot.name, list(robot.sensors))
        if not robot.sensors:
            msg += "; attach one with robot.attach_sensor(name, parent, T_parent_sensor)"
        raise SensorError(msg)
    return sensor


def _check_declared_frame(frame: Any, sensor: str) -> None:
    if frame is not None and frame != sensor:
        raise FrameMismatchError(
            f'Detections are declared in frame "{frame}" but sensor "{sensor}" reports points '
            f'in its own frame "{sensor}"; resolve them with the sensor whose frame they are '
            f'in, or map them into "{sensor}" first'
        )


def _classify_base_pose(robot: Robot, base_pose: Any) -> tuple[str, Transform]:
    """``("outer", T_outer_base)`` or, for a floating base, ``("floating", T_base_root)``; in m.

    An *outer* base pose places the robot's :attr:`~Robot.base_frame` in a frame
    outside the robot (``odom``, ``map``): ``to_frame`` is that frame and
    ``from_frame`` is ``base_frame``; points can then be resolved into
    ``to_frame``. For a robot loaded with ``floating_base=True`` a pose labelled
    ``T_<base_frame>_<root link>`` sets the free-flyer joint instead.
    """
    if not isinstance(base_pose, Transform):
        raise ConfigurationError(
            f"base_pose must be a Transform T_<outer>_{robot.base_frame} (e.g. "
            f'to_frame="odom", from_frame="{robot.base_frame}"), got {type(base_pose).__name__}'
        )
    T = base_pose.to_unit("m")
    root = robot.urdf.root
    if robot.floating_base and T.to_frame == robot.base_frame and T.from_frame == root:
        return "floating", T
    if T.from_frame == robot.base_frame and T.to_frame not in robot.frame_names:
        return "outer", T
    want = f"T_<outer>_{robot.base_frame} (e.g. T_odom_{robot.base_frame})"
    if robot.floating_base:
        want += f" or T_{robot.base_frame}_{root} (the free-flyer pose)"
    why = ""
    if T.from_frame == robot.base_frame:
        why = f'; "{T.to_frame}" is a frame of {robot.name}, not an outer frame'
    raise FrameMismatchError(f"base_pose of {robot.name} must be {want}, got {T.name}{why}")


def _check_target(robot: Robot, target: str, outer: str | None) -> None:
    if target == outer or target in robot.frame_names:
        return
    choices = list(robot.frame_names) + ([outer] if outer else [])
    msg = unknown_name_message("frame", str(target), robot.name, choices)
    if outer is None:
        msg += (
            f" (to resolve into an outer frame such as odom, pass base_pose=T_odom_"
            f"{robot.base_frame} or a StateBuffer holding base poses)"
        )
    raise FrameNotFoundError(msg)


def _lookup(
    robot: Robot, target: str, sensor: str, values: np.ndarray, kind: str | None, B: Any
) -> np.ndarray:
    """``T_target_sensor`` (4, 4) [m] for validated joint values and a classified base pose."""
    q = robot.q_from_values(values, B if kind == "floating" else None)
    if kind == "outer" and target == B.to_frame:
        T_bs = relative_transform(robot, robot.base_frame, sensor, q)
        return np.asarray(B.matrix) @ np.asarray(T_bs.matrix)
    return np.array(relative_transform(robot, target, sensor, q).matrix)


# -------------------------------------------------------------------- kernels
def _quiet() -> Any:
    """Silence numpy's NaN/overflow warnings: the kernels detect non-finite results."""
    return np.errstate(invalid="ignore", over="ignore")


def _apply_one(M: np.ndarray, p: np.ndarray, scale: float) -> tuple[np.ndarray, float, int, bool]:
    """``out = (scale p) R^T + t`` and the round trip through the inverse transform.

    Returns ``(out [m], max squared round-trip error [m^2], its row, any non-finite)``.
    Blocked so that the round-trip scratch stays in cache; the inverse is the
    closed form ``(R^T, -R^T t)`` of :meth:`Transform.inverse`, really applied to
    the result. The translation add runs on the flat block against a tiled
    translation (numpy's (N, 3) + (3,) broadcast is several times slower).
    """
    n = len(p)
    out = np.empty((n, 3))
    if n == 0:
        return out, 0.0, -1, False
    R = M[:3, :3]
    t = M[:3, 3]
    RT = np.ascontiguousarray(R.T)  # forward: p @ R^T
    Rinv = R.T
    tinv = -(Rinv @ t)
    RinvT = np.ascontiguousarray(Rinv.T)  # inverse: out @ Rinv^T
    C = min(_BLOCK_ROWS, n)
    t_tiled = np.tile(t, C)
    tinv_tiled = np.tile(tinv, C)
    back = np.empty((C, 3))
    pm_buf = np.empty((C, 3)) if scale != 1.0 else None
    sq = np.empty(C)
    ones = np.ones(3)
    best, best_row, nonfinite = 0.0, 0, False
    for s in range(0, n, C):
        e = min(s + C, n)
        m = e - s
        pm = p[s:e]
        if pm_buf is not None:
            pm = np.multiply(pm, scale, out=pm_buf[:m])
        oc = out[s:e]
        np.matmul(pm, RT, out=oc)
        of = oc.reshape(-1)  # a view: out is C-contiguous
        of += t_tiled[: 3 * m]
        bc = back[:m]
        np.matmul(oc, RinvT, out=bc)
        bf = bc.reshape(-1)
        bf += tinv_tiled[: 3 * m]
        bc -= pm
        np.multiply(bf, bf, out=bf)
        q = np.matmul(bc, ones, out=sq[:m])
        i = int(q.argmax())
        v = float(q[i])
        if not math.isfinite(v):
            nonfinite = True
        elif v > best:
            best, best_row = v, s + i
    return out, best, best_row, nonfinite


def _apply_many(
    Ms: np.ndarray, index: np.ndarray, p: np.ndarray, scale: float
) -> tuple[np.ndarray, float, int, bool]:
    """Like :func:`_apply_one` with a transform per row: ``Ms[index[i]]`` for row ``i``."""
    n = len(p)
    out = np.empty((n, 3))
    if n == 0:
        return out, 0.0, -1, False
    # contiguous copies: np.take on a strided view copies the whole array per call
    R = np.ascontiguousarray(Ms[:, :3, :3])
    t = np.ascontiguousarray(Ms[:, :3, 3])
    Rinv = np.ascontiguousarray(np.swapaxes(R, 1, 2))
    tinv = -np.matmul(Rinv, t[:, :, None])[:, :, 0]
    C = min(_BLOCK_ROWS, n)
    best, best_row, nonfinite = 0.0, 0, False
    for s in range(0, n, C):
        e = min(s + C, n)
        k = index[s:e]
        pm = p[s:e] * scale if scale != 1.0 else p[s:e]
        oc = out[s:e]
        oc[...] = np.matmul(np.take(R, k, axis=0), pm[:, :, None])[:, :, 0]
        oc += np.take(t, k, axis=0)
        bc = np.matmul(np.take(Rinv, k, axis=0), oc[:, :, None])[:, :, 0]
        bc += np.take(tinv, k, axis=0)
        bc -= pm
        q = np.einsum("ni,ni->n", bc, bc)
        i = int(q.argmax())
        v = float(q[i])
        if not math.isfinite(v):
            nonfinite = True
        elif v > best:
            best, best_row = v, s + i
    return out, best, best_row, nonfinite


def _finish(
    p: np.ndarray,
    single: bool,
    out: np.ndarray,
    eps2: float,
    row: int,
    nonfinite: bool,
    target: str,
    sensor: str,
    allow_untrusted: bool,
) -> tuple[np.ndarray, float, int, bool]:
    if nonfinite:
        bad = ~np.isfinite(p).all(axis=1)
        if bad.any():
            raise ShapeError(f"detections contain NaN or inf ({_rows(bad)})")
        bad = ~np.isfinite(out).all(axis=1)
        row = int(np.flatnonzero(bad)[0]) if bad.any() else row
        eps = math.inf  # finite input, non-finite result or round trip: overflow
    else:
        eps = math.sqrt(eps2)
    trusted = eps <= ROUND_TRIP_TOLERANCE_M
    if not trusted and not allow_untrusted:
        far = float(np.abs(p[row]).max()) if 0 <= row < len(p) else math.nan
        raise UntrustedTransformError(
            f"round-trip error epsilon = {eps:.3e} m exceeds ROUND_TRIP_TOLERANCE_M = "
            f"{ROUND_TRIP_TOLERANCE_M:g} m resolving {len(p)} point(s) from {sensor} into "
            f"{target} (worst row {row}, |coordinate| up to {far:.3g} in the input unit): "
            "the transform and its inverse no longer agree on these points (a drifted "
            "rotation block, or points beyond float64's resolution); do not pass them to a "
            "controller. Pass allow_untrusted=True to get the result with trusted=False",
            eps,
        )
    points = _readonly(out[0] if single else out)
    return points, eps, row, trusted


# -------------------------------------------------------------------- resolve
def resolve(
    robot: Robot,
    points: Any,
    *,
    sensor: str,
    joints: Any = None,
    target: str | None = None,
    unit: str = "m",
    frame: str | None = None,
    stamp: Any = None,
    buffer: StateBuffer | None = None,
    allow_untrusted: bool = False,
    check_limits: bool = True,
    base_pose: Transform | None = None,
    joint_sigma: Any = None,
    extrinsic_covariance: Any = None,
    point_covariance: Any = None,
) -> Resolution:
    """Map detections given in a sensor frame into ``target``, with the round-trip error.

    Args:
        robot: the robot the sensor is attached to.
        points: detections in the sensor frame, shape (3,) or (N, 3), in ``unit``
            (any real dtype; computed in float64; one vectorised pass, no per-point loop).
        sensor: name of an attached sensor (:attr:`Robot.sensors`).
        joints: joint values (as :meth:`Robot.values`); not with ``buffer``.
        target: the frame to resolve into: any robot frame, or an outer frame
            named by a base pose's ``to_frame`` (e.g. ``"odom"``); default
            :attr:`Robot.base_frame`.
        unit: the unit the detections are given in, ``"m"``, ``"cm"`` or
            ``"mm"`` (a depth camera's native unit); converted, never guessed.
        frame: optionally, the frame the detections are declared in; it must be
            the sensor's frame.
        stamp: the detections' time [s]: a scalar, or shape (N,) with one stamp
            per point; requires ``buffer``, whose state is interpolated at each
            stamp (a loop over distinct stamps never runs through the chain one
            point at a time: per-point stamps use a vectorised chain).
        buffer: a :class:`~kinechain.sensing.timebuffer.StateBuffer` of ``robot``.
        allow_untrusted: return an untrusted result (``trusted=False``) instead of
            raising :class:`UntrustedTransformError`.
        check_limits: check ``joints`` against the URDF limits.
        base_pose: a :class:`Transform` ``T_<outer>_<base_frame>`` placing the
            robot in an outer frame (or, for a floating base, ``T_<base_frame>_<root>``);
            not with ``buffer`` (the buffer holds base poses).
        joint_sigma: joint noise: one standard deviation for every joint [rad] or
            [m], a dict by joint name, or a full covariance over ``joint_names``.
        extrinsic_covariance: 6x6 covariance of the sensor's calibration on se(3):
            a *local* perturbation ``T_parent_sensor @ Exp(xi)``, ``xi`` translation
            first [m^2, rad^2].
        point_covariance: detection noise in the sensor frame, (3, 3) or (N, 3, 3),
            in ``unit`` squared. Any of the three makes ``Resolution.covariance`` the
            first-order covariance of each resolved point (the base pose is exact).

    Returns:
        A :class:`Resolution` (points in metres).

    Raises:
        SensorError: unknown sensor. FrameMismatchError: ``frame`` is not the
        sensor's frame, or a mislabelled base pose. FrameNotFoundError: unknown
        target. UnitMismatchError: unknown unit. ShapeError: bad shape, NaN/inf
        rows. UntrustedTransformError: epsilon above tolerance. TimestampError:
        a stamp without a buffer, a buffer without a stamp, or a NaN stamp.
        ExtrapolationError: a stamp outside the buffer. ConfigurationError:
        joints or base_pose given together with a buffer, or a buffer of another robot.
    """
    s = _sensor(robot, sensor)
    _check_declared_frame(frame, s.name)
    scale = _unit_scale(unit)
    p = _as_detections(points)
    single = np.ndim(points) == 1
    if target is not None and not isinstance(target, str):
        raise FrameNotFoundError(f"target must be a frame name, got {target!r}")
    extra: dict[str, Any] = {}
    Ms: np.ndarray | None = None

    if buffer is None:
        if stamp is not None:
            raise TimestampError(
                "a stamp needs buffer=StateBuffer(...) holding the robot's states around it"
            )
        kind, B = (None, None) if base_pose is None else _classify_base_pose(robot, base_pose)
        target = robot.base_frame if target is None else target
        _check_target(robot, target, B.to_frame if kind == "outer" else None)
        values = robot.values(joints, check_limits=check_limits)
        M = _lookup(robot, target, s.name, values, kind, B)
    else:
        if buffer.robot is not robot:
            raise ConfigurationError(
                f"buffer holds states of {buffer.robot.name}, not of this {robot.name} instance"
            )
        if joints is not None or base_pose is not None:
            raise ConfigurationError(
                "with buffer=, joint values and base poses come from the buffer at the stamp; "
                "do not pass joints= or base_pose="
            )
        if stamp is None:
            raise TimestampError(
                "buffer= needs the detection's stamp= (its sensor timestamp, not the latest "
                "state: a stale lookup misplaces detections while the robot moves); pass "
                "stamp=buffer.latest to use the latest state deliberately"
            )
        target = robot.base_frame if target is None else target
        _check_target(robot, target, buffer.outer_frame)
        st = np.asarray(stamp)
        if st.ndim == 0:
            state = buffer.configuration_at(st)
            M = _lookup(robot, target, s.name, state.values, buffer.base_pose_kind, state.base_pose)
            extra = {
                "stamp": state.stamp,
                "gap_before": state.gap_before,
                "gap_after": state.gap_after,
            }
        else:
            if single or st.shape != (len(p),):
                raise ShapeError(
                    "stamp must be a scalar or have one stamp per point, "
                    f"shape ({len(p)},), got {st.shape}"
                )
            from kinechain.sensing.timebuffer import _stamps_array

            st = _stamps_array(st)
            buffer._check_range(st)  # before np.unique, so the message names the caller's rows
            uniq, index = np.unique(st, return_inverse=True)
            index = index.reshape(-1)
            Ms, gb, ga = buffer._lookup_many(target, s.name, uniq)
            extra = {
                "stamp": _readonly(st.copy()),
                "gap_before": _readonly(gb[index]),
                "gap_after": _readonly(ga[index]),
                "transforms": _readonly(Ms),
                "transform_index": _readonly(index),
            }
            M = np.array(Ms[0]) if len(uniq) == 1 else None

    with _quiet():
        if Ms is None:
            out, eps2, row, nonfinite = _apply_one(M, p, scale)
        else:
            out, eps2, row, nonfinite = _apply_many(Ms, extra["transform_index"], p, scale)
    pts, eps, row, trusted = _finish(
        p, single, out, eps2, row, nonfinite, target, s.name, allow_untrusted
    )
    T = None if M is None else Transform.from_rigid(M, target, s.name, "m")
    if joint_sigma is not None or extrinsic_covariance is not None or point_covariance is not None:
        extra["covariance"] = _covariance(
            robot,
            s.name,
            target,
            p * scale,
            single,
            scale,
            joint_sigma,
            extrinsic_covariance,
            point_covariance,
            buffer,
            stamp,
            joints,
            base_pose,
            check_limits,
            extra.get("transform_index"),
        )
    return Resolution(pts, target, s.name, eps, trusted, T, row, **extra)


def _covariance(
    robot: Robot,
    sensor: str,
    target: str,
    p_m: np.ndarray,
    single: bool,
    scale: float,
    joint_sigma: Any,
    extrinsic_cov: Any,
    point_cov: Any,
    buffer: StateBuffer | None,
    stamp: Any,
    joints: Any,
    base_pose: Any,
    check_limits: bool,
    index: np.ndarray | None,
) -> np.ndarray:
    """First-order covariance [m^2] of resolved points; one Jacobian per distinct configuration."""
    from kinechain.sensing.covariance import joint_covariance
    from kinechain.sensing.covariance import point_covariance as propagate

    S_q = None if joint_sigma is None else joint_covariance(robot, joint_sigma)
    S_p = None if point_cov is None else _point_covariance(point_cov, len(p_m), scale)
    if buffer is None:
        kind, B = (None, None) if base_pose is None else _classify_base_pose(robot, base_pose)
        configs = [(robot.values(joints, check_limits=check_limits), kind, B)]
        groups = [np.arange(len(p_m))]
    else:
        stamps = [stamp] if np.ndim(stamp) == 0 else list(np.unique(np.asarray(stamp, float)))
        configs = []
        for st in stamps:
            state = buffer.configuration_at(st)
            configs.append((state.values, buffer.base_pose_kind, state.base_pose))
        groups = (
            [np.arange(len(p_m))]
            if index is None
            else [np.flatnonzero(index == k) for k in range(len(stamps))]
        )
    out = np.empty((len(p_m), 3, 3))
    for (values, kind, B), rows in zip(configs, groups):
        q = robot.q_from_values(values, B if kind == "floating" else None)
        outer = kind == "outer" and target == B.to_frame
        frame = robot.base_frame if outer else target
        S_rows = S_p[rows] if S_p is not None and S_p.ndim == 3 else S_p
        C = propagate(
            robot,
            q,
            sensor,
            frame,
            p_m[rows],
            joint_cov=S_q,
            extrinsic_cov=extrinsic_cov,
            point_cov=S_rows,
        )
        if outer:  # the outer base pose is exact: rotate into the outer frame
            R = np.asarray(B.rotation)
            C = R @ C @ R.T
        out[rows] = C
    return _readonly(out[0] if single else out)


def _point_covariance(C: Any, n: int, scale: float) -> np.ndarray:
    """``point_covariance`` validated (real, (3, 3) or (n, 3, 3), finite) and converted to m^2."""
    a = np.asarray(C)
    _check_real(a, "point_covariance")
    if a.shape not in ((3, 3), (n, 3, 3)):
        raise ShapeError(
            f"point_covariance must have shape (3, 3) or ({n}, 3, 3) (the detection noise "
            f"in the sensor frame, in unit squared), got {a.shape}"
        )
    if not np.isfinite(a).all():
        raise ShapeError("point_covariance contains NaN or inf")
    return a.astype(np.float64) * scale**2


def resolve_batch(
    robot: Robot,
    points: Any,
    Q: Any,
    *,
    sensor: str,
    target: str | None = None,
    unit: str = "m",
    frame: str | None = None,
    allow_untrusted: bool = False,
    check_limits: bool = True,
    base_poses: Any = None,
) -> Resolution:
    """N detections, each with its own configuration, in one vectorised call.

    Args:
        points: detections in the sensor frame, shape (N, 3), in ``unit``.
        Q: joint values, shape (N, dof) in :attr:`Robot.joint_names` order (as
            :func:`kinechain.batch.fk.fk_batch`): row ``i`` is the configuration at which
            detection ``i`` was taken.
        target: a robot frame (default :attr:`Robot.base_frame`).
        base_poses: floating base only, as :func:`~kinechain.batch.fk.fk_batch`.
        Others as :func:`resolve`.

    Returns:
        A :class:`Resolution` whose ``transforms`` (N, 4, 4) hold each row's
        ``T_target_sensor`` (``transform_index`` is ``arange(N)``) and whose
        ``round_trip_error`` is the worst over all rows.
    """
    from kinechain.batch.fk import fk_batch

    s = _sensor(robot, sensor)
    _check_declared_frame(frame, s.name)
    scale = _unit_scale(unit)
    if np.ndim(points) != 2:
        raise ShapeError(f"resolve_batch takes points of shape (N, 3), got {np.shape(points)}")
    p = _as_detections(points)
    target = robot.base_frame if target is None else target
    _check_target(robot, target, None)
    A = np.asarray(Q) if isinstance(Q, np.ndarray) else np.array(Q, dtype=float)
    if A.ndim != 2 or A.shape[0] != len(p):
        raise ShapeError(
            f"resolve_batch needs one configuration per point: Q of shape ({len(p)}, {robot.dof}), "
            f"got {A.shape}"
        )
    mats = fk_batch(
        robot, A, frames=[target, s.name], base_poses=base_poses, check_limits=check_limits
    )
    T_bt, T_bs = mats[:, 0], mats[:, 1]
    Rt = np.swapaxes(T_bt[:, :3, :3], 1, 2)
    Ms = np.empty_like(T_bs)
    Ms[:, :3, :3] = np.matmul(Rt, T_bs[:, :3, :3])
    Ms[:, :3, 3] = np.einsum("nij,nj->ni", Rt, T_bs[:, :3, 3] - T_bt[:, :3, 3])
    Ms[:, 3] = (0.0, 0.0, 0.0, 1.0)
    index = np.arange(len(p))
    with _quiet():
        out, eps2, row, nonfinite = _apply_many(Ms, index, p, scale)
    pts, eps, row, trusted = _finish(
        p, False, out, eps2, row, nonfinite, target, s.name, allow_untrusted
    )
    return Resolution(
        pts,
        target,
        s.name,
        eps,
        trusted,
        None,
        row,
        transforms=_readonly(Ms),
        transform_index=_readonly(index),
    )


def resolve_pixels(
    robot: Robot,
    uv: Any,
    depth: Any,
    *,
    sensor: str,
    unit: str = "m",
    frame: str | None = None,
    pixel_sigma: float | None = None,
    depth_sigma: float | None = None,
    **kwargs: Any,
) -> Resolution:
    """Pixel detections with depth, back-projected and resolved into ``target``.

    Args:
        uv: pixel coordinates [px], shape (2,) or (N, 2) (see
            :meth:`CameraIntrinsics.back_project`).
        depth: depth along the optical z axis in ``unit``, scalar or shape (N,).
        sensor: a sensor with :class:`CameraIntrinsics`.
        unit: the unit of ``depth``.
        frame: optionally, the frame the pixels are declared in (the sensor's).
        pixel_sigma: pixel noise [px] on u and v; depth_sigma: depth noise in ``unit``.
            Either gives ``Resolution.covariance`` (through the intrinsics, plus any
            ``joint_sigma`` / ``extrinsic_covariance`` in ``kwargs``).
        **kwargs: as :func:`resolve` (``joints``, ``target``, ``stamp``, ``buffer``, ...).

    Raises:
        SensorError: unknown sensor, or one without intrinsics. ShapeError: bad
        pixels or a non-positive / NaN depth (rows named). Otherwise as :func:`resolve`.
    """
    s = _sensor(robot, sensor)
    _check_declared_frame(frame, s.name)
    if s.intrinsics is None:
        raise SensorError(
            f'sensor "{s.name}" of {robot.name} has no camera intrinsics; pixels cannot be '
            "back-projected (attach it with intrinsics=CameraIntrinsics(...))"
        )
    _unit_scale(unit)
    pts = s.intrinsics.back_project(uv, depth)
    if pixel_sigma is not None or depth_sigma is not None:
        from kinechain.sensing.covariance import check_sigma, pixel_covariance

        pixel_sigma = check_sigma(pixel_sigma or 0.0, "pixel_sigma", "px")
        depth_sigma = check_sigma(depth_sigma or 0.0, "depth_sigma", unit)

        k = s.intrinsics
        C = pixel_covariance(
            np.atleast_2d(uv),
            np.atleast_1d(np.asarray(depth, float)) * np.ones(len(np.atleast_2d(uv))),
            k.fx,
            k.fy,
            k.cx,
            k.cy,
            pixel_sigma=float(pixel_sigma or 0.0),
            depth_sigma=float(depth_sigma or 0.0),
        )
        kwargs["point_covariance"] = C[0] if np.ndim(pts) == 1 else C
    return resolve(robot, pts, sensor=s.name, unit=unit, frame=s.name, **kwargs)
