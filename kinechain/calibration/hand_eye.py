"""``kinechain.calibrate_hand_eye``: the camera's mount from robot configurations and what the
camera saw at each, with the covariance of the answer.

The steps: the gripper poses by forward kinematics; the motions checked
(:mod:`~kinechain.calibration.motion`: too few, too small, about one axis are refused);
closed-form starts (:data:`~kinechain.calibration.closed_form.CLOSED_FORMS` on all samples,
and the consensus of small subsets, :mod:`~kinechain.calibration.consensus`; the one with the
smaller robust measurement error taken); a robust refinement of the measurement error itself, jointly
with the target's pose (:mod:`~kinechain.calibration.refine`); outliers flagged and left out;
a final least-squares fit of the inliers whose Gauss-Newton covariance, with the measurement
deviations estimated from the inlier residuals, is the answer's covariance. With pixels, the
joint readings' noise is carried through each sample's joint Jacobian
(:mod:`~kinechain.calibration.joints`) into that sample's pixel covariance.
"""

from __future__ import annotations

from dataclasses import replace
from typing import Any

import numpy as np

import kinechain.calibration.closed_form as closed_form
import kinechain.calibration.refine as refine
from kinechain.calibration.consensus import consensus_start
from kinechain.calibration.joints import jitter_basis
from kinechain.calibration.lie import inverse
from kinechain.calibration.motion import check_motion, motion_spread
from kinechain.calibration.pnp import board_poses
from kinechain.calibration.result import HandEyeCalibration
from kinechain.calibration.samples import (
    SETUPS,
    CalibrationOptions,
    HandEyeSamples,
    gripper_poses,
    pose_matrices,
)
from kinechain.camera.arrays import issue_warnings, readonly
from kinechain.errors import CalibrationError
from kinechain.transform import Transform

__all__ = ["calibrate_hand_eye", "measurement_model", "ROBUST_ROUNDS"]

#: Rounds of reweighting (robust weights, then the deviations re-estimated) before outliers
#: are flagged, and rounds of the final fit (deviations re-estimated from its residuals).
ROBUST_ROUNDS = 3


def calibrate_hand_eye(
    robot: Any,
    samples: HandEyeSamples,
    *,
    link: str,
    setup: str = "eye_in_hand",
    options: CalibrationOptions | None = None,
) -> HandEyeCalibration:
    """The camera's mount from N samples.

    Args:
        robot: the :class:`~kinechain.robot.model.Robot` (gripper poses by its forward
            kinematics at each sample's configuration).
        samples: :class:`HandEyeSamples`: per sample a configuration and the camera's
            measured ``T_<camera>_<target>`` or the target's detected pixels.
        link: the link the camera is on (eye-in-hand) or that carries the target
            (eye-to-hand).
        setup: ``"eye_in_hand"`` (camera on ``link``, target fixed in the base frame) or
            ``"eye_to_hand"`` (camera fixed in the base frame, target on ``link``).
        options: :class:`CalibrationOptions`.

    Returns:
        :class:`HandEyeCalibration`: ``T_<link>_<camera>`` (or ``T_<base>_<camera>``), the
        target's pose, the 6x6 covariance, per-sample residuals, outliers, epsilon.

    Raises:
        DegenerateMotionError: fewer than 3 samples, rotations below ``min_rotation_deg``,
            or all rotations about (nearly) one axis; the message says what motion to add.
        CalibrationError: bad samples or set-up, a refinement that cannot start.
        FrameNotFoundError: an unknown ``link``.
    """
    options = CalibrationOptions() if options is None else options
    if setup not in SETUPS:
        raise CalibrationError(f"setup={setup!r}: choose one of {list(SETUPS)}")
    if options.start != "auto" and options.start not in closed_form.CLOSED_FORMS:
        raise CalibrationError(
            f"CalibrationOptions(start={options.start!r}): choose 'auto' or one of "
            f"{sorted(closed_form.CLOSED_FORMS)}"
        )
    if not isinstance(samples, HandEyeSamples):
        raise CalibrationError(
            "samples must be HandEyeSamples (HandEyeSamples.from_poses(...) or .from_pixels(...))"
        )
    G = gripper_poses(robot, samples, link, options.check_limits)
    base = robot.base_frame if robot is not None else samples.configurations[0].base_frame
    A = inverse(G) if setup == "eye_in_hand" else G
    alpha = closed_form.relative_motions(A, A)[0]
    spread = motion_spread(alpha)
    warned = check_motion(
        len(samples),
        spread,
        options.min_axis_ratio,
        options.warn_axis_ratio,
        options.min_rotation_deg,
    )
    jitter = None
    if samples.kind == "pixels":
        jitter = jitter_basis(robot, samples, link, setup, G, options.joint_noise,
                              options.check_limits)  # fmt: skip
    model = measurement_model(samples, A, jitter, options.joint_noise is not None)
    M0 = _start_measurements(model, samples)
    name, X, Z, first = _best_start(model, A, M0, options.start)
    fit, outliers = _refine(model, (X, Z, first), options)
    joints = None if jitter is None else jitter[1] * (1.0 if model.jitter_given else fit.sigmas[1])
    result = _result(
        samples, setup, (link, base), model, fit, outliers,
        (name, spread.axis_ratio, warned, joints),
    )  # fmt: skip
    issue_warnings(warned)
    return result


def measurement_model(
    samples: HandEyeSamples, A: np.ndarray, jitter: tuple | None = None, given: bool = True
) -> refine.Model:
    """The refinement's model of ``samples`` at the motions ``A`` (N, 4, 4); ``jitter``: the
    pixel samples' joint-noise basis and deviations (:func:`~kinechain.calibration.joints.
    jitter_basis`), ``given``: its deviations are known (else its scale is estimated)."""
    if samples.T_camera_target is not None:
        return refine.Model(A, M=pose_matrices(samples.T_camera_target))
    return refine.Model(
        A, pixels=samples.pixels, board=samples.board, camera=samples.intrinsics,
        jitter=None if jitter is None else jitter[0], jitter_given=given,
    )  # fmt: skip


def _start_measurements(model: refine.Model, samples: HandEyeSamples) -> np.ndarray:
    """Per-sample ``T_camera_target`` for the closed forms: the measured poses, or each
    sample's pose from its pixels (a homography-free perspective fit: OpenCV's PnP)."""
    if model.M is not None:
        return model.M
    return board_poses(samples)


def _best_start(
    model: refine.Model, A: np.ndarray, M: np.ndarray, start: str
) -> tuple[str, np.ndarray, np.ndarray, np.ndarray]:
    """``(name, X, Z, weights)``: the start whose robust deviations, each over the best of
    the starts, sum smallest: every closed form on all samples and the consensus of subsets
    (:mod:`~kinechain.calibration.consensus`); or the closed form asked for. ``weights``
    (N,): 0 for the samples the consensus does not explain (the first fit leaves them out;
    the robust rounds weigh every sample again)."""
    names = sorted(closed_form.CLOSED_FORMS) if start == "auto" else [start]
    starts = [(name, *closed_form.solve(name, A, M)) for name in names]
    agreed = consensus_start(A, M) if start == "auto" else None
    first = np.ones(len(A))
    if agreed is not None:
        starts.append(("consensus", agreed[0], agreed[1]))
        if agreed[2].sum() >= max(3, len(A) / 2):  # the samples the consensus explains
            first = agreed[2].astype(float)
    found = []
    for name, X, Z in starts:
        if np.isfinite(X).all() and np.isfinite(Z).all():
            sig = refine.robust_sigmas(model, model.residuals(X, Z, True), np.ones(len(A)))
            found.append((name, X, Z, refine.deviations(model, sig)))
    if not found:
        raise CalibrationError("no closed-form start is finite; check the samples")
    best = np.min([f[3] for f in found], axis=0)
    best = np.where(best > 0, best, 1.0)  # a deviation estimated 0 (no jitter) by every start
    k = int(np.argmin([float(np.sum(f[3] / best)) for f in found]))
    return found[k][0], found[k][1], found[k][2], first


def _refine(
    model: refine.Model, start: tuple, options: CalibrationOptions
) -> tuple[refine.Fit, np.ndarray]:
    """Robust rounds from ``start`` = ``(X, Z, first weights)``, outliers flagged, then the
    inliers' final fit."""
    X, Z, first = start
    n = len(model.A)
    weights = first if options.robust else np.ones(n)
    at_start = model.residuals(X, Z, True)
    sigmas = refine.robust_sigmas(model, at_start, weights)
    if options.robust:  # the start's own verdict: a bad sample does not pull the first fit
        scores = refine.sample_scores(model, at_start, sigmas)
        weights = weights * np.minimum(1.0, refine.HUBER_THRESHOLD / np.maximum(scores, 1e-300))
    fit = None
    for _ in range(ROBUST_ROUNDS if options.robust else 1):
        fit = refine.fit(model, X, Z, sigmas, weights, options.max_iterations)
        X, Z = fit.X, fit.Z
        # the deviations from the samples not down-weighted past half (a bad sample of
        # three in ten would move the median)
        kept = weights >= 0.5
        sigmas = refine.robust_sigmas(model, fit.fitted, kept if kept.sum() >= 3 else np.ones(n))
        scores = refine.sample_scores(model, fit.fitted, sigmas)
        if options.robust:  # Huber's weights, and none beyond the outlier limit (a bounded
            # pull of three bad samples in ten still drags the fit their way)
            weights = np.minimum(1.0, refine.HUBER_THRESHOLD / np.maximum(scores, 1e-300))
            weights[scores > options.outlier_ratio * max(float(np.median(scores)), 1.0)] = 0.0
    assert fit is not None
    scores = refine.sample_scores(model, fit.fitted, sigmas)
    limit = options.outlier_ratio * max(float(np.median(scores)), 1.0)
    outliers = scores > limit
    if n - outliers.sum() < 3:
        outliers[:] = False
    weights = (~outliers).astype(float)
    for _ in range(ROBUST_ROUNDS):
        fit = refine.fit(model, X, Z, sigmas, weights, options.max_iterations)
        X, Z = fit.X, fit.Z
        sigmas = refine.unbiased_sigmas(model, fit.fitted, weights, 12)
    fit = refine.fit(model, X, Z, sigmas, weights, options.max_iterations)
    if model.M is not None:
        dof = refine.pose_dof(model, fit.fitted, weights, 12)
    else:  # the joint-noise scale rests on 6 offsets per sample, less the 12 parameters
        nu_q = np.inf if model.jitter_given else 6.0 * weights.sum() - 12.0
        share = refine.jitter_share(model, fit, weights)
        dof = refine.satterthwaite_dof(share, nu_q, refine.pixel_dof(model, fit.fitted, weights))
    return replace(fit, covariance=fit.covariance * refine.widening(dof)), outliers


def _result(
    samples: HandEyeSamples, setup: str, frames: tuple[str, str], model: refine.Model,
    fit: refine.Fit, outliers: np.ndarray, how: tuple[str, float, tuple[str, ...]],
) -> HandEyeCalibration:  # fmt: skip
    link, base = frames
    mount_parent, target_parent = (link, base) if setup == "eye_in_hand" else (base, link)
    X = Transform.from_matrix(fit.X, to_frame=mount_parent, from_frame=samples.camera)
    Z = Transform.from_matrix(fit.Z, to_frame=target_parent, from_frame=samples.target)
    cov = readonly(np.array(fit.covariance))
    rows = []
    for r, gr in zip(fit.residuals, fit.groups):
        if samples.kind == "pose":
            rows.append([float(np.linalg.norm(r[:3])), float(np.linalg.norm(r[3:]))])
        else:
            e = np.linalg.norm(r.reshape(-1, 2), axis=1)[gr[::2] >= 0]
            rows.append([float(np.sqrt(np.mean(e**2))), float(e.max())])
    pts = samples.board if samples.board is not None else np.eye(3)
    eps = 0.0
    for P in inverse(fit.X) @ model.A @ fit.Z:
        T = Transform.from_rigid(P, samples.camera, samples.target, "m")
        eps = max(eps, T.round_trip_error(pts))
    name, ratio, warned, joints = how
    sig = [float(s) for s in refine.deviations(model, fit.sigmas)]
    if model.M is None:  # the joints' deviation, their RMS when given one per joint
        sig[1] = 0.0 if joints is None else float(np.sqrt(np.mean(np.square(joints))))
    return HandEyeCalibration(
        setup, X, Z, readonly(np.array(cov[:6, :6])), cov, readonly(np.array(rows)), samples.kind,
        readonly(outliers.copy()), tuple(sig),
        None if joints is None else readonly(np.array(joints, float)),
        model.M is None and not model.jitter_given, eps, name, ratio, warned,
    )  # fmt: skip
