"""Covariance of a resolve call: the :class:`~kinechain.sensing.noise.Noise` of its
inputs propagated (first order, :mod:`kinechain.sensing.covariance`) at each distinct
configuration the call used, into the target frame (an outer base pose is exact)."""

from __future__ import annotations

from typing import Any

import numpy as np

from kinechain.camera.arrays import readonly
from kinechain.checks import real_array
from kinechain.errors import ShapeError
from kinechain.sensing.covariance import (
    check_sigma,
    joint_covariance,
    pixel_noise_covariance,
    point_covariance,
)
from kinechain.sensing.noise import Noise

__all__ = ["resolved_covariance", "pixel_point_covariance", "validated_point_covariance"]


def validated_point_covariance(C: Any, n: int, scale: float) -> np.ndarray:
    """``point_covariance`` validated (real, (3, 3) or (n, 3, 3), finite) and converted to m^2."""
    a = real_array(C, "point_covariance")
    if a.shape not in ((3, 3), (n, 3, 3)):
        raise ShapeError(
            f"point_covariance must have shape (3, 3) or ({n}, 3, 3) (the detection noise "
            f"in the sensor frame, in unit squared), got {a.shape}"
        )
    if not np.isfinite(a).all():
        raise ShapeError("point_covariance contains NaN or inf")
    return a.astype(np.float64) * scale**2


def resolved_covariance(
    robot: Any,
    where: tuple[str, str],
    p_m: np.ndarray,
    single: bool,
    scale: float,
    noise: Noise,
    configurations: list[tuple[Any, np.ndarray]],
) -> np.ndarray:
    """First-order covariance [m^2] of resolved points, (3, 3) for one point or (N, 3, 3).

    Args:
        robot: the robot. where: ``(sensor, target)``. p_m: detections in the sensor
            frame [m], (N, 3). scale: metres per unit of ``noise.point_covariance``.
        configurations: ``(state, rows)`` per distinct configuration: a one-configuration
            ``RobotState`` (its joint values and base pose) and the point rows it serves.
    """
    sensor, target = where
    S_q = None if noise.joint_sigma is None else joint_covariance(robot, noise.joint_sigma)
    S_p = noise.point_covariance
    S_p = None if S_p is None else validated_point_covariance(S_p, len(p_m), scale)
    out = np.empty((len(p_m), 3, 3))
    for st, rows in configurations:
        B = st.base_pose
        outer = st.outer_frame is not None and target == st.outer_frame
        frame = robot.base_frame if outer else target
        S_rows = S_p[rows] if S_p is not None and S_p.ndim == 3 else S_p
        C = point_covariance(
            st,
            sensor,
            frame,
            p_m[rows],
            joint_cov=S_q,
            extrinsic_cov=noise.extrinsic_covariance,
            point_cov=S_rows,
        )
        if outer:  # the outer base pose is exact: rotate into the outer frame
            R = np.asarray(B.rotation)
            C = R @ C @ R.T
        out[rows] = C
    return readonly(out[0] if single else out)


def pixel_point_covariance(
    intrinsics: Any, uv: Any, depth: Any, noise: Noise, unit: str, depth_kind: str
) -> np.ndarray:
    """Sensor-frame covariance (in ``unit`` squared) of back-projected pixels, (N, 3, 3):
    pixel noise [px] and depth noise [unit] through the back-projection Jacobian (the
    undistortion's included), first order."""
    sp = check_sigma(noise.pixel_sigma or 0.0, "pixel_sigma", "px")
    sd = check_sigma(noise.depth_sigma or 0.0, "depth_sigma", unit)
    J = intrinsics.back_project_jacobian(uv, depth, depth_kind)
    return pixel_noise_covariance(J, sp, sd)
