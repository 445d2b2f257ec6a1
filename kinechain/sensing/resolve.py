"""Detections resolved out of a sensor frame: :func:`resolve` (points), :func:`resolve_batch`
(one configuration per point) and :func:`resolve_pixels` (pixels with depth, through the
camera model, lens distortion included).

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
and a stale state by passing the detection's ``stamp`` with a
:class:`~kinechain.sensing.timebuffer.StateBuffer`: a stale but rigid transform round-trips
perfectly, which is why the stamp, not epsilon, is the guard there. For pixels, the
undistortion's own round trip (back-project, project, compare [px]) joins the gate.

The keywords group into three values (:mod:`kinechain.sensing.options`): a
:class:`~kinechain.sensing.options.Request` (sensor, target, unit, frame, allow_untrusted), a
:class:`~kinechain.sensing.options.StateSource` (joints, base_pose, check_limits, stamp,
buffer) and a :class:`~kinechain.sensing.options.Noise` (joint_sigma, extrinsic_covariance,
point_covariance, pixel_sigma, depth_sigma); ``state=`` and ``noise=`` take them whole.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import numpy as np

from kinechain.batch.fk import fk_batch
from kinechain.errors import FrameNotFoundError, SensorError, ShapeError, UntrustedTransformError
from kinechain.sensing.arrays import issue_warnings, quiet, readonly, rows_message
from kinechain.sensing.lookup import check_declared_frame, check_target, find_sensor, relative_batch
from kinechain.sensing.options import Noise, Request, StateSource, grouped
from kinechain.sensing.propagation import pixel_point_covariance, resolved_covariance
from kinechain.sensing.resolution import Resolution
from kinechain.sensing.roundtrip import apply_many, apply_one, as_detections, gate, unit_scale
from kinechain.sensing.sources import chain_for
from kinechain.transform import Transform

__all__ = ["resolve", "resolve_request", "resolve_batch", "resolve_pixels", "range_warnings"]


def resolve(
    robot: Any,
    points: Any,
    *,
    sensor: str,
    joints: Any = None,
    target: str | None = None,
    unit: str = "m",
    frame: str | None = None,
    stamp: Any = None,
    buffer: Any = None,
    allow_untrusted: bool = False,
    check_limits: bool = True,
    base_pose: Transform | None = None,
    joint_sigma: Any = None,
    extrinsic_covariance: Any = None,
    point_covariance: Any = None,
    noise: Noise | None = None,
    state: StateSource | None = None,
) -> Resolution:
    """Map detections given in a sensor frame into ``target``, with the round-trip error.

    Args:
        robot: the robot the sensor is attached to.
        points: detections in the sensor frame, shape (3,) or (N, 3), in ``unit`` (any
            real dtype; computed in float64; one vectorised pass, no per-point loop).
        sensor: name of an attached sensor (``robot.sensors``).
        target: any robot frame, or an outer frame named by a base pose's ``to_frame``
            (e.g. ``"odom"``); default ``robot.base_frame``.
        unit: ``"m"``, ``"cm"`` or ``"mm"`` (a depth camera's native unit); never guessed.
        frame: optionally, the frame the detections are declared in: the sensor's.
        joints, base_pose, check_limits, stamp, buffer: where the state comes from
            (:class:`~kinechain.sensing.options.StateSource`): joint values as
            ``Robot.values`` takes them and an optional base pose ``T_<outer>_<base>``
            (floating base: ``T_<base>_<root>``); or a ``StateBuffer`` interpolated at
            ``stamp`` [s] (a scalar, or one per point: a vectorised chain per stamp).
        allow_untrusted: return an untrusted result instead of raising.
        joint_sigma, extrinsic_covariance, point_covariance: input noise
            (:class:`~kinechain.sensing.options.Noise`); any of them makes
            ``Resolution.covariance`` the first-order covariance of each point.
        noise, state: the groups whole, instead of their keywords.

    Returns:
        A :class:`Resolution` (points in metres; ``warnings`` for implausible distances,
        each also issued as a :class:`~kinechain.errors.KinechainWarning`).

    Raises:
        SensorError: unknown sensor. FrameMismatchError: ``frame`` not the sensor's, a
        mislabelled base pose. FrameNotFoundError: unknown target. UnitMismatchError:
        unknown unit. ShapeError: bad shape, NaN/inf rows. UntrustedTransformError: epsilon
        above tolerance. TimestampError: a stamp without a buffer, a buffer without a stamp,
        a NaN stamp. ExtrapolationError: a stamp outside the buffer. ConfigurationError:
        joints or base_pose with a buffer, a buffer of another robot, a group and its
        keywords both given.
    """
    noise = grouped(noise, Noise(joint_sigma, extrinsic_covariance, point_covariance), "noise")
    state = grouped(state, StateSource(joints, base_pose, check_limits, stamp, buffer), "state")
    return resolve_request(
        robot, points, Request(sensor, target, unit, frame, allow_untrusted), state, noise
    )


def resolve_request(
    robot: Any, points: Any, req: Request, state: StateSource, noise: Noise
) -> Resolution:
    """:func:`resolve` on its grouped values; its warnings are kept on the result and issued
    as :class:`~kinechain.errors.KinechainWarning` at the caller's line."""
    s = find_sensor(robot, req.sensor)
    check_declared_frame(req.frame, s.name)
    scale = unit_scale(req.unit)
    p = as_detections(points)
    single = np.ndim(points) == 1
    if req.target is not None and not isinstance(req.target, str):
        raise FrameNotFoundError(f"target must be a frame name, got {req.target!r}")
    chain = chain_for(robot, s.name, req.target, (len(p), single), state)
    with quiet():
        if chain.Ms is None:
            rt = apply_one(chain.M, p, scale)
        else:
            rt = apply_many(chain.Ms, chain.extra["transform_index"], p, scale)
    pts, eps, row, trusted = gate(p, single, rt, (chain.target, s.name), req.allow_untrusted)
    T = None if chain.M is None else Transform.from_rigid(chain.M, chain.target, s.name, "m")
    extra = dict(chain.extra)
    if noise.for_points:
        where = (s.name, chain.target)
        index = extra.get("transform_index")
        extra["covariance"] = resolved_covariance(
            robot, where, p * scale, single, scale, noise, state, index
        )
    extra["warnings"] = range_warnings(s, p, scale, req.unit)
    issue_warnings(extra["warnings"])
    return Resolution(pts, chain.target, s.name, eps, trusted, T, row, **extra)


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


def resolve_batch(
    robot: Any,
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
        Q: joint values, shape (N, dof) in ``robot.joint_names`` order (as
            :func:`kinechain.batch.fk.fk_batch`): row ``i`` is the configuration at which
            detection ``i`` was taken.
        target: a robot frame (default ``robot.base_frame``).
        base_poses: floating base only, as :func:`~kinechain.batch.fk.fk_batch`: row ``i``
            the base pose of detection ``i``.
        Others as :func:`resolve`.

    Returns:
        A :class:`Resolution` whose ``transforms`` (N, 4, 4) hold each row's
        ``T_target_sensor`` (``transform_index`` is ``arange(N)``) and whose
        ``round_trip_error`` is the worst over all rows.
    """
    s = find_sensor(robot, sensor)
    check_declared_frame(frame, s.name)
    scale = unit_scale(unit)
    p = as_detections(points)  # (3,) becomes (1, 3): the shape is checked on what was given
    if np.ndim(points) != 2:
        raise ShapeError(f"resolve_batch takes points of shape (N, 3), got {np.shape(points)}")
    target = robot.base_frame if target is None else target
    check_target(robot, target, None)
    Ms = _batch_transforms(robot, Q, len(p), (target, s.name), base_poses, check_limits)
    index = np.arange(len(p))
    with quiet():
        rt = apply_many(Ms, index, p, scale)
    pts, eps, row, trusted = gate(p, False, rt, (target, s.name), allow_untrusted)
    res = Resolution(
        pts,
        target,
        s.name,
        eps,
        trusted,
        None,
        row,
        transforms=readonly(Ms),
        transform_index=readonly(index),
        warnings=range_warnings(s, p, scale, unit),
    )
    issue_warnings(res.warnings)
    return res


def _batch_transforms(
    robot: Any, Q: Any, n: int, frames: tuple[str, str], base_poses: Any, check_limits: bool
) -> np.ndarray:
    """``T_target_sensor`` (n, 4, 4) [m] at each row of ``Q`` (n, dof), through fk_batch."""
    A = np.asarray(Q) if isinstance(Q, np.ndarray) else np.array(Q, dtype=float)
    if A.ndim != 2 or A.shape[0] != n:
        raise ShapeError(
            f"resolve_batch needs one configuration per point: Q of shape ({n}, {robot.dof}), "
            f"got {A.shape}"
        )
    mats = fk_batch(robot, A, frames=list(frames), base_poses=base_poses, check_limits=check_limits)
    return relative_batch(mats[:, 0], mats[:, 1])


def resolve_pixels(
    robot: Any,
    uv: Any,
    depth: Any,
    *,
    sensor: str,
    unit: str = "m",
    frame: str | None = None,
    pixel_sigma: float | None = None,
    depth_sigma: float | None = None,
    depth_kind: str = "z",
    joints: Any = None,
    target: str | None = None,
    stamp: Any = None,
    buffer: Any = None,
    allow_untrusted: bool = False,
    check_limits: bool = True,
    base_pose: Transform | None = None,
    joint_sigma: Any = None,
    extrinsic_covariance: Any = None,
    point_covariance: Any = None,
    noise: Noise | None = None,
    state: StateSource | None = None,
) -> Resolution:
    """Pixel detections with depth, undistorted, back-projected and resolved into ``target``.

    Args:
        uv: raw (distorted) pixels [px], shape (2,) or (N, 2), inside the image rectangle
            (see ``CameraIntrinsics.back_project``).
        depth: in ``unit``, scalar or shape (N,): along the optical axis
            (``depth_kind="z"``, REP-118, the default) or along the ray (``"range"``).
        sensor: a sensor with ``CameraIntrinsics``.
        pixel_sigma: pixel noise [px] on u and v; depth_sigma: depth noise in ``unit``.
            Either gives ``Resolution.covariance``, pixel noise going through the
            undistortion Jacobian (first order); ``point_covariance`` adds to it.
        Others as :func:`resolve`.

    Returns:
        A :class:`Resolution` with ``pixel_round_trip_error`` [px], the worst pixel round
        trip (back-project, project, compare); a pixel whose undistortion did not converge
        (beyond the fold of a strong lens) makes it untrusted (rows from the last iterate).

    Raises:
        SensorError: unknown sensor, one without intrinsics, a bad ``depth_kind``.
        ShapeError: bad pixels, a pixel outside the image, a non-positive / NaN depth
        (rows named). UntrustedTransformError: a pixel that did not converge, without
        ``allow_untrusted`` (``epsilon`` NaN, ``pixel_round_trip_error`` set). Otherwise
        as :func:`resolve`.
    """
    noise = grouped(
        noise,
        Noise(joint_sigma, extrinsic_covariance, point_covariance, pixel_sigma, depth_sigma),
        "noise",
    )
    state = grouped(state, StateSource(joints, base_pose, check_limits, stamp, buffer), "state")
    req = Request(sensor, target, unit, frame, allow_untrusted)
    return _pixels_request(robot, (uv, depth, depth_kind), req, state, noise)


def _pixels_request(
    robot: Any, pixels: tuple[Any, Any, str], req: Request, state: StateSource, noise: Noise
) -> Resolution:
    uv, depth, depth_kind = pixels
    s = find_sensor(robot, req.sensor)
    check_declared_frame(req.frame, s.name)
    if s.intrinsics is None:
        raise SensorError(
            f'sensor "{s.name}" of {robot.name} has no camera intrinsics; pixels cannot be '
            "back-projected (attach it with intrinsics=CameraIntrinsics(...))"
        )
    unit_scale(req.unit)
    rep = s.intrinsics.back_project_report(uv, depth, depth_kind)
    err_px = float(rep.residual_px.max()) if len(rep.residual_px) else 0.0
    bad = ~rep.converged
    if bad.any() and not req.allow_untrusted:
        _refuse_pixels(s, uv, rep, bad)
    if noise.for_pixels:
        C = pixel_point_covariance(s.intrinsics, uv, depth, noise, req.unit, depth_kind)
        C[bad] = 0.0  # set to NaN below: no first-order covariance beyond the field
        if noise.point_covariance is not None:
            C = C + np.asarray(noise.point_covariance, float)
        noise = dataclasses.replace(noise, point_covariance=C[0] if np.ndim(rep.points) == 1 else C)
    res = resolve_request(robot, rep.points, dataclasses.replace(req, frame=s.name), state, noise)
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
