"""``kinechain.check_calibration``: does a stored hand-eye calibration still explain fresh
samples?

The fresh samples' residuals at the stored mount and target pose are compared with what the
calibration predicts for them: each sample's residual ``r_i`` has the covariance
``S_i = J_i C J_i^T + N_i`` (``C`` the calibration's 12x12 covariance of the mount and the
target's pose, ``N_i`` the sample's noise covariance with the calibration's measurement
deviations; for pixels its joint noise through the fresh sample's joint Jacobian), and the statistic is
``sum_i r_i^T S_i^-1 r_i``, chi-square with ``sum_i len(r_i)`` degrees of freedom when the
calibration holds. The offset the samples imply is the mount refitted to them with the
target held where the calibration put it (one sample suffices).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.stats import chi2

import kinechain.calibration.refine as refine
from kinechain.calibration.hand_eye import measurement_model
from kinechain.calibration.joints import jitter_basis
from kinechain.calibration.lie import inverse, pose_difference
from kinechain.calibration.result import HandEyeCalibration
from kinechain.calibration.samples import HandEyeSamples, gripper_poses
from kinechain.camera.arrays import readonly
from kinechain.errors import CalibrationError
from kinechain.transform import Transform

__all__ = ["CalibrationCheck", "check_calibration", "CHECK_ALPHA"]

#: The calibration is reported inconsistent when the statistic's p-value is below this
#: [dimensionless].
CHECK_ALPHA = 0.01

#: Levenberg-Marquardt iterations of the offset's fit.
OFFSET_ITERATIONS = 30


@dataclass(frozen=True, eq=False)
class CalibrationCheck:
    """The verdict of :func:`check_calibration` (immutable).

    Attributes:
        consistent: ``p_value >= CHECK_ALPHA``.
        statistic: ``sum r^T S^-1 r`` [dimensionless]; dof: its degrees of freedom;
            p_value: the chance of a statistic this large if the calibration holds.
        offset: ``T_<camera>_<camera>'``: the stored mount to the one the samples imply
            [m] (the stored ``T_link_camera @ offset`` is the refitted mount).
        offset_rotation_deg, offset_translation_m: its rotation [deg] and translation [m].
        offset_sigma: (6,) the refitted mount's 1-sigma [rad, rad, rad, m, m, m].
        per_sample: (N,) each sample's share of the statistic.
    """

    consistent: bool
    statistic: float
    dof: int
    p_value: float
    offset: Transform
    offset_rotation_deg: float
    offset_translation_m: float
    offset_sigma: np.ndarray
    per_sample: np.ndarray


def check_calibration(
    calibration: HandEyeCalibration,
    samples: HandEyeSamples,
    *,
    robot: Any = None,
    check_limits: bool = True,
) -> CalibrationCheck:
    """Whether ``calibration`` explains the fresh ``samples`` (see the module docstring).

    Args:
        calibration: a :class:`HandEyeCalibration` (``calibrate_hand_eye``, ``from_json``).
        samples: fresh :class:`HandEyeSamples` with the target where it was calibrated.
        robot: the robot, when the samples' configurations are joint values (states carry
            their poses).
        check_limits: check joint values against the URDF limits.

    Raises:
        CalibrationError: samples whose camera or target names differ from the
        calibration's, or no sample.
    """
    if not isinstance(calibration, HandEyeCalibration):
        raise CalibrationError("check_calibration takes a HandEyeCalibration (calibrate_hand_eye)")
    if samples.camera != calibration.camera or samples.target != calibration.target.from_frame:
        raise CalibrationError(
            f"the samples see T_{samples.camera}_{samples.target}; the calibration is of camera "
            f'"{calibration.camera}" and target "{calibration.target.from_frame}"'
        )
    eye_in_hand = calibration.setup == "eye_in_hand"
    link = calibration.link if eye_in_hand else calibration.target.to_frame
    G = gripper_poses(robot, samples, link, check_limits)
    jitter = None
    if samples.kind == "pixels" and calibration.joint_sigmas is not None:
        jitter = jitter_basis(robot, samples, link, calibration.setup, G,
                              calibration.joint_sigmas, check_limits)  # fmt: skip
    model = measurement_model(samples, inverse(G) if eye_in_hand else G, jitter)
    X, Z = np.asarray(calibration.transform), np.asarray(calibration.target)
    sig = calibration.noise()
    fitted = model.residuals(X, Z, True)
    C = np.asarray(calibration.joint_covariance)
    shares = []
    for i, (r, J) in enumerate(zip(fitted[0], fitted[1])):
        S = J @ C @ J.T + refine.noise_covariance(model, fitted, i, sig)
        shares.append(float(r @ np.linalg.solve(S, r)))
    stat, dof = float(sum(shares)), int(refine.sizes(model, fitted).sum())
    fit = refine.fit(model, X, Z, sig, np.ones(len(shares)), OFFSET_ITERATIONS, hold_target=True)
    d = pose_difference(X, fit.X)
    off = Transform.from_matrix(
        inverse(X) @ fit.X, to_frame=calibration.camera, from_frame=calibration.camera + "'"
    )
    p = float(chi2.sf(stat, dof))
    return CalibrationCheck(
        p >= CHECK_ALPHA, stat, dof, p, off, float(np.degrees(np.linalg.norm(d[:3]))),
        float(np.linalg.norm(d[3:])), readonly(np.sqrt(np.diag(fit.covariance))[:6].copy()),
        readonly(np.array(shares)),
    )  # fmt: skip
