"""Detections resolved out of a sensor frame: :func:`resolve`, one function for points and
for pixels with depth (:class:`Pixels`, through the camera model, lens distortion included),
at one state or at one configuration per detection.

:func:`resolve` is the source document's algorithm applied to detections: it maps points
given in a sensor frame into a target frame with ``T_target_sensor``, then applies
``T_target_sensor^-1`` to the result and compares with the input, giving the round-trip
error ``epsilon = max_i || T^-1 (T p_i) - p_i ||_2`` [m] over every point
(:mod:`kinechain.sensing.roundtrip`). ``epsilon <= ROUND_TRIP_TOLERANCE_M`` marks the result
trusted; above it :class:`~kinechain.errors.UntrustedTransformError` is raised unless
``allow_untrusted=True``. What epsilon can and cannot see: it measures the *numerical*
consistency of the transform and its inverse on these points (a drifted, non-rigid rotation
block, lost float64 precision on far points, overflow). Wrong frame labels and wrong units are
caught by the labels themselves (``frame=``, ``unit=``, :class:`~kinechain.transform.Transform`),
implausible units by ``Resolution.warnings`` (a detection beyond the sensor's ``max_range``),
and a stale state by taking the state at the detection's stamp from a
:class:`~kinechain.sensing.timebuffer.StateBuffer` (``buffer.at(stamp)``): a stale but rigid
transform round-trips perfectly, which is why the stamp, not epsilon, is the guard there. For
pixels, the undistortion's own round trip (back-project, project, compare [px]) joins the gate.

The configuration is one object, the state: ``robot.at(joints, base_pose=...)`` (a base pose
``T_odom_base`` makes ``"odom"`` a target), ``buffer.at(stamp)``, or one configuration per
detection (``buffer.at(stamps)``, :func:`~kinechain.sensing.states.states`). The noise is one
object too (:class:`~kinechain.sensing.noise.Noise`, ``noise=``).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from kinechain.camera.arrays import issue_warnings, quiet, readonly, rows_message
from kinechain.errors import (
    ConfigurationError,
    FrameNotFoundError,
    SensorError,
    UntrustedTransformError,
)
from kinechain.robot.state import RobotState
from kinechain.sensing.lookup import check_declared_frame, check_target, find_sensor, state_chain
from kinechain.sensing.noise import Noise
from kinechain.sensing.propagation import pixel_point_covariance, resolved_covariance
from kinechain.sensing.result import Resolution
from kinechain.sensing.roundtrip import apply_many, apply_one, as_detections, gate, unit_scale
from kinechain.sensing.states import States
from kinechain.transform import Transform

__all__ = ["Pixels", "resolve", "range_warnings", "as_state"]


@dataclass(frozen=True)
class Pixels:
    """Pixel detections with depth, the detections :func:`resolve` back-projects.

    Attributes:
        uv: raw (distorted) pixels [px], shape (2,) or (N, 2), inside the image rectangle
            (see ``CameraIntrinsics.back_project``).
        depth: in the call's ``unit``, scalar or shape (N,): along the optical axis
            (``depth_kind="z"``, REP-118, the default) or along the ray (``"range"``).
        depth_kind: ``"z"`` or ``"range"``.
    """

    uv: Any
    depth: Any
    depth_kind: str = "z"


def as_state(state: Any) -> RobotState | States:
    """``state`` when it is a :class:`~kinechain.robot.state.RobotState` or
    :class:`~kinechain.sensing.states.States`; :class:`ConfigurationError` naming the ways
    to make one otherwise."""
    if isinstance(state, (RobotState, States)):
        return state
    raise ConfigurationError(
        "the configuration is a state: robot.at(joints, base_pose=...), buffer.at(stamp), "
        f"buffer.at(stamps) or kinechain.states(robot, Q); got {type(state).__name__}"
    )


def _noise(noise: Any) -> Noise:
    if noise is None:
        return Noise()
    if not isinstance(noise, Noise):
        raise ConfigurationError(f"noise= must be a Noise(...), got {type(noise).__name__}")
    return noise


def resolve(
    state: Any,
    detections: Any,
    *,
    sensor: str,
    target: str | None = None,
    unit: str = "m",
    frame: str | None = None,
    allow_untrusted: bool = False,
    noise: Noise | None = None,
) -> Resolution:
    """Map detections given in a sensor frame into ``target``, with the round-trip error.

    Args:
        state: the configuration: a ``RobotState`` (``robot.at(joints, base_pose=...)``,
            ``buffer.at(stamp)``), or one configuration per detection (``States``:
            ``buffer.at(stamps)``, ``kinechain.states(robot, Q)``).
        detections: points in the sensor frame, shape (3,) or (N, 3), in ``unit`` (any
            real dtype; computed in float64; one vectorised pass), or :class:`Pixels`
            (pixels [px] with depth in ``unit``, back-projected through the camera model).
        sensor: name of an attached sensor (``robot.sensors``; a camera for pixels).
        target: any robot frame, or the outer frame of the state's base pose
            (``T_odom_base`` makes ``"odom"`` one); default ``robot.base_frame``.
        unit: ``"m"``, ``"cm"`` or ``"mm"`` (a depth camera's native unit); never guessed.
        frame: optionally, the frame the detections are declared in: the sensor's.
        allow_untrusted: return an untrusted result instead of raising.
        noise: a :class:`~kinechain.sensing.noise.Noise`; any of its fields makes
            ``Resolution.covariance`` the first-order covariance of each point [m^2].

    Returns:
        A :class:`Resolution` (points in metres; the state's stamp and gaps; for pixels
        ``pixel_round_trip_error`` [px]; ``warnings`` for implausible distances, each also
        issued as a :class:`~kinechain.errors.KinechainWarning`).

    Raises:
        SensorError: unknown sensor, pixels for a sensor without intrinsics, a bad
        ``depth_kind``. FrameMismatchError: ``frame`` not the sensor's. FrameNotFoundError:
        unknown target. UnitMismatchError: unknown unit. ShapeError: bad shape, NaN/inf rows,
        not one configuration per point, a pixel outside the image, a non-positive depth.
        UntrustedTransformError: epsilon above tolerance, a pixel whose undistortion did not
        converge. ExtrapolationError: a stamp outside the buffer. ConfigurationError: a
        state or noise of another type.
    """
    st = as_state(state)
    noise = _noise(noise)
    if isinstance(detections, Pixels):
        return _pixels(st, detections, (sensor, target, unit, frame), allow_untrusted, noise)
    return _points(st, detections, (sensor, target, unit, frame), allow_untrusted, noise)


def _points(
    st: Any, points: Any, what: tuple[Any, Any, Any, Any], allow_untrusted: bool, noise: Noise
) -> Resolution:
    """:func:`resolve` for points; its warnings are kept on the result and issued as
    :class:`~kinechain.errors.KinechainWarning` at the caller's line."""
    sensor, target, unit, frame = what
    robot = st.robot
    s = find_sensor(robot, sensor)
    check_declared_frame(frame, s.name)
    scale = unit_scale(unit)
    p = as_detections(points)
    single = np.ndim(points) == 1
    if target is not None and not isinstance(target, str):
        raise FrameNotFoundError(f"target must be a frame name, got {target!r}")
    target = robot.base_frame if target is None else target
    check_target(robot, target, st.outer_frame)
    extra: dict[str, Any] = {}
    if isinstance(st, States):
        st.check_count(len(p), single)
        Ms, index, extra = st.chain(target, s.name)
        M = np.array(Ms[0]) if st.Q is None and len(np.unique(index)) == 1 else None
        extra.update(transforms=readonly(Ms), transform_index=readonly(index))
        with quiet():
            rt = apply_many(Ms, index, p, scale)
    else:
        M = state_chain(st, target, s.name)
        if st.stamp is not None:
            extra = {"stamp": st.stamp, "gap_before": st.gap_before, "gap_after": st.gap_after}
        with quiet():
            rt = apply_one(M, p, scale)
    pts, eps, row, trusted = gate(p, single, rt, (target, s.name), allow_untrusted)
    T = None if M is None else Transform.from_rigid(M, target, s.name, "m")
    if noise.for_points:
        if isinstance(st, States):
            configs = st.configurations()
        else:
            configs = [(st, np.arange(len(p)))]
        extra["covariance"] = resolved_covariance(
            robot, (s.name, target), p * scale, single, scale, noise, configs
        )
    extra["warnings"] = range_warnings(s, p, scale, unit)
    issue_warnings(extra["warnings"])
    return Resolution(pts, target, s.name, eps, trusted, T, row, **extra)


def range_warnings(sensor: Any, p: np.ndarray, scale: float, unit: str) -> tuple[str, ...]:
    """One line when detections (N, 3) in ``unit`` lie farther from ``sensor`` than its
    ``max_range`` [m], suggesting ``unit="mm"`` when millimetres would make them plausible."""
    limit = getattr(sensor, "max_range", None)
    if limit is None or not len(p):
        return ()
    # ||p|| <= sqrt(3) max|p_i|: when even that bound is within range, no point is far
    if max(float(p.max()), -float(p.min())) * math.sqrt(3.0) * scale <= limit:
        return ()
    d = np.sqrt(np.einsum("ni,ni->n", p, p)) * scale  # [m]
    far = d > limit
    if not far.any():
        return ()
    worst = float(d.max())
    msg = (
        f"{int(far.sum())} detection(s) ({rows_message(far)}) lie up to {worst:.4g} m from "
        f'sensor "{sensor.name}", beyond its max_range of {limit:g} m'
    )
    if unit != "mm" and worst * 1e-3 / scale <= limit:
        msg += f'; were they given in millimetres? pass unit="mm" (now unit="{unit}")'
    else:
        msg += "; check the detections' unit and the sensor's max_range"
    return (msg,)


def _pixels(
    st: Any, px: Pixels, what: tuple[Any, Any, Any, Any], allow_untrusted: bool, noise: Noise
) -> Resolution:
    """:func:`resolve` for :class:`Pixels`: back-project, then resolve the points."""
    uv, depth, depth_kind = px.uv, px.depth, px.depth_kind
    sensor, target, unit, frame = what
    robot = st.robot
    s = find_sensor(robot, sensor)
    check_declared_frame(frame, s.name)
    if s.intrinsics is None:
        raise SensorError(
            f'sensor "{s.name}" of {robot.name} has no camera intrinsics; pixels cannot be '
            "back-projected (attach it with intrinsics=CameraIntrinsics(...))"
        )
    unit_scale(unit)
    rep = s.intrinsics.back_project_report(uv, depth, depth_kind)
    err_px = float(rep.residual_px.max()) if len(rep.residual_px) else 0.0
    bad = ~rep.converged
    if bad.any() and not allow_untrusted:
        _refuse_pixels(s, uv, rep, bad)
    if noise.for_pixels:
        C = pixel_point_covariance(s.intrinsics, uv, depth, noise, unit, depth_kind)
        C[bad] = 0.0  # set to NaN below: no first-order covariance beyond the field
        if noise.point_covariance is not None:
            C = C + np.asarray(noise.point_covariance, float)
        noise = dataclasses.replace(noise, point_covariance=C[0] if np.ndim(rep.points) == 1 else C)
    res = _points(st, rep.points, (s.name, target, unit, s.name), allow_untrusted, noise)
    changes: dict[str, Any] = {"pixel_round_trip_error": err_px}
    if bad.any():
        changes["trusted"] = False
        if res.covariance is not None:
            cov = np.array(res.covariance)
            cov.reshape(-1, 3, 3)[bad] = np.nan
            changes["covariance"] = readonly(cov)
    return dataclasses.replace(res, **changes)


def _refuse_pixels(sensor: Any, uv: Any, rep: Any, bad: np.ndarray) -> None:
    a = np.atleast_2d(np.asarray(uv, float))
    k = int(np.flatnonzero(bad)[0])
    err = UntrustedTransformError(
        f'pixel (u, v) = ({a[k, 0]:g}, {a[k, 1]:g}) of sensor "{sensor.name}" lies beyond '
        f"the field of its {sensor.intrinsics.distortion_model} lens ({rows_message(bad)}; "
        f"pixel round trip {rep.residual_px[k]:.3g} px after {rep.iterations[k]} steps): its "
        "undistortion did not converge, so no ray is known for it; do not pass it to a "
        "controller. Pass allow_untrusted=True to get the result with trusted=False",
        math.nan,
    )
    err.pixel_round_trip_error = float(rep.residual_px[bad].max())  # type: ignore[attr-defined]
    raise err
