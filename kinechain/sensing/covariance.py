"""First-order covariance of resolved detections.

A detection ``p_s`` (sensor frame) resolved into ``target`` is
``p_t = T_target_sensor(q, xi) (p_s + dp)``. Three independent sources of
noise are propagated to first order into the 3x3 covariance of ``p_t``:

* **joint noise** ``dq`` with covariance ``Sigma_q`` over :attr:`Robot.joint_names`
  ([rad^2] / [m^2]; mimic joints follow their leader's noise);
* **extrinsic calibration** ``xi`` with covariance ``Sigma_xi`` (6x6 on se(3));
* **detection noise** ``dp`` with covariance ``Sigma_p`` (3x3, sensor frame, [m^2]).

Perturbation conventions:

* The extrinsic perturbation is **local** (right-multiplied, in the sensor
  frame): ``T_parent_sensor' = T_parent_sensor @ Exp(xi)``, with
  ``xi = (rho, phi)`` **translation first** [m, rad], the order of Pinocchio's
  ``Motion`` and ``pin.exp6``.
* Joint noise enters through the robot's frame Jacobians in their own (body) frames
  (:meth:`Robot.jacobian`, Pinocchio's LOCAL; one implementation):
  the sensor's body twist relative to the target, in the sensor frame, is
  ``V_rel = (J_sensor - Ad(T_sensor_target) J_target) dq`` (``Ad`` the SE(3)
  adjoint, Pinocchio's ``SE3.action``).
* Both act on a point as ``dp_t = R_target_sensor [I, -[p_s]x] xi``.

So ``Sigma_t = G (J Sigma_q J^T + Sigma_xi) G^T + R Sigma_p R^T`` with
``G = R_target_sensor [I, -[p_s]x]`` per point, vectorised over points.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Mapping
from typing import Any

import numpy as np

from kinechain.camera.cameras import CameraIntrinsics
from kinechain.checks import real_floats
from kinechain.constants import MAX_MAGNITUDE
from kinechain.errors import ShapeError

__all__ = [
    "check_sigma",
    "joint_covariance",
    "relative_jacobian",
    "point_covariance",
    "pixel_covariance",
    "pixel_noise_covariance",
    "skew",
]


def skew(p: np.ndarray) -> np.ndarray:
    """``[p]x`` for points of shape (N, 3): shape (N, 3, 3), ``[p]x v = p x v``."""
    p = np.asarray(p, float).reshape(-1, 3)
    S = np.zeros((len(p), 3, 3))
    S[:, 0, 1], S[:, 0, 2] = -p[:, 2], p[:, 1]
    S[:, 1, 0], S[:, 1, 2] = p[:, 2], -p[:, 0]
    S[:, 2, 0], S[:, 2, 1] = -p[:, 1], p[:, 0]
    return S


def _check_cov(C: Any, n: int, what: str) -> np.ndarray:
    C = np.asarray(C)
    if C.dtype.kind not in "fiu":
        raise ShapeError(f"{what} must hold real numbers, got dtype {C.dtype}")
    C = C.astype(float)
    if C.shape != (n, n):
        raise ShapeError(f"{what} must have shape ({n}, {n}), got {C.shape}")
    if not np.isfinite(C).all():
        raise ShapeError(f"{what} contains NaN or inf")
    if not np.allclose(C, C.T, atol=1e-12 * max(1.0, float(np.abs(C).max()))):
        raise ShapeError(f"{what} must be symmetric")
    if np.linalg.eigvalsh(C).min() < -1e-12 * max(1.0, float(np.abs(C).max())):
        raise ShapeError(f"{what} must be positive semi-definite")
    return C


def check_sigma(value: Any, what: str, unit: str) -> float:
    """One standard deviation as a float: a real number in ``[0, MAX_MAGNITUDE]``.

    Bools, complex numbers, strings, NaN, negatives and values whose square would
    overflow float64 raise :class:`ShapeError` naming ``what`` (the caller's keyword).
    """
    ok = isinstance(value, numbers.Real) and not isinstance(value, (bool, np.bool_))
    if isinstance(value, np.ndarray):
        ok = value.shape == () and value.dtype.kind in "fiu"
    if not ok:
        raise ShapeError(f"{what} must be a real number [{unit}], got {value!r}")
    try:
        x = float(value)
    except OverflowError:  # an int beyond float64
        x = math.inf
    if not 0.0 <= x <= MAX_MAGNITUDE:  # NaN fails both
        raise ShapeError(
            f"{what} = {x!r} must be finite, >= 0 and at most MAX_MAGNITUDE = "
            f"{MAX_MAGNITUDE:g} [{unit}] (a standard deviation, not a variance)"
        )
    return x


def joint_covariance(robot: Any, joint_sigma: Any) -> np.ndarray:
    """``Sigma_q`` over ``robot.joint_names`` from ``joint_sigma``.

    ``joint_sigma``: one standard deviation for every joint (float, [rad] or [m]),
    a dict ``joint -> sigma`` (others 0), or a full (dof, dof) covariance. Each
    standard deviation must be finite, >= 0 and at most ``MAX_MAGNITUDE``
    (:class:`ShapeError` otherwise, naming ``joint_sigma``).
    """
    n = robot.dof
    unit = "rad or m"
    if isinstance(joint_sigma, Mapping):
        s = np.zeros(n)
        for name, sigma in joint_sigma.items():
            if name not in robot.joint_names:
                raise ShapeError.for_name(name, robot.name, robot.joint_names, kind="joint")
            s[robot.joint_names.index(name)] = check_sigma(sigma, f"joint_sigma[{name!r}]", unit)
        return np.diag(s**2)
    if np.ndim(joint_sigma) == 0:
        return np.eye(n) * check_sigma(joint_sigma, "joint_sigma", unit) ** 2
    a = real_floats(joint_sigma, "joint_sigma")
    return _check_cov(a, n, "joint_sigma (a covariance over joint_names)")


def relative_jacobian(
    robot: Any, joints: Any, sensor: str, target: str, base_pose: Any = None
) -> tuple[np.ndarray, np.ndarray]:
    """``(J, T_target_sensor)``: J (6, dof) maps joint-value rates to the sensor's body twist
    relative to ``target``, in the sensor frame (linear first); T (4, 4) [m].

    From the robot's public Jacobians (:meth:`Robot.jacobian`, body frames, mimic joints
    folded into their leaders): ``J = J_sensor - Ad(T_sensor_target) J_target``, ``Ad`` the
    SE(3) adjoint ``[[R, [p]x R], [0, R]]`` of ``T_sensor_target = (R, p)``.
    """
    kw = {"base_pose": base_pose, "check_limits": False}  # the caller validated the values
    J_s = robot.jacobian(sensor, joints, expressed_in=sensor, **kw).matrix
    J_t = robot.jacobian(target, joints, expressed_in=target, **kw).matrix
    T_t_s = np.array(robot.transform(target, sensor, joints, **kw).matrix)
    R = T_t_s[:3, :3].T  # R_sensor_target
    p = -R @ T_t_s[:3, 3]  # p_sensor_target
    Ad = np.zeros((6, 6))
    Ad[:3, :3] = Ad[3:, 3:] = R
    Ad[:3, 3:] = skew(p)[0] @ R
    return J_s - Ad @ J_t, T_t_s


def point_covariance(
    state: Any,
    sensor: str,
    target: str,
    p_sensor: np.ndarray,
    *,
    joint_cov: np.ndarray | None = None,
    extrinsic_cov: np.ndarray | None = None,
    point_cov: np.ndarray | None = None,
) -> np.ndarray:
    """Covariance [m^2] of each resolved point in ``target`` (a robot frame), shape (N, 3, 3).

    Args:
        state: the configuration, a ``RobotState`` (``robot.at(joints, base_pose=...)``: its
            joint values and a floating base's ``T_base_root``; an outer base pose is exact
            and plays no part here).
        p_sensor: detections in the sensor frame [m], shape (N, 3).
        joint_cov: ``Sigma_q`` (dof, dof) over ``joint_names``, or None.
        extrinsic_cov: ``Sigma_xi`` (6, 6), local, translation first, or None.
        point_cov: ``Sigma_p`` in the sensor frame [m^2], (3, 3) or (N, 3, 3), or None.
    """
    p = np.asarray(p_sensor, float).reshape(-1, 3)
    robot = state.robot
    base_pose = state.base_pose if state.outer_frame is None else None
    J, T_t_s = relative_jacobian(robot, state.values, sensor, target, base_pose)
    S_xi = np.zeros((6, 6))
    C = None if point_cov is None else real_floats(point_cov, "point_covariance")
    if C is not None and (C.dtype.kind not in "fiu" or C.shape not in ((3, 3), (len(p), 3, 3))):
        raise ShapeError(
            f"point_covariance must be real numbers of shape (3, 3) or ({len(p)}, 3, 3) "
            f"[m^2, sensor frame], got dtype {C.dtype} and shape {C.shape}"
        )
    with np.errstate(over="ignore", invalid="ignore"):  # overflow is detected below
        if joint_cov is not None:
            S_xi += J @ _check_cov(joint_cov, robot.dof, "joint covariance") @ J.T
        if extrinsic_cov is not None:
            S_xi += _check_cov(extrinsic_cov, 6, "extrinsic_covariance (6x6 on se(3))")
        R = T_t_s[:3, :3]
        G = np.empty((len(p), 3, 6))
        G[:, :, :3] = R
        G[:, :, 3:] = -R @ skew(p)
        out = np.einsum("nij,jk,nlk->nil", G, S_xi, G)
        if C is not None and C.shape == (3, 3):
            out += R @ _check_cov(C, 3, "point_covariance") @ R.T
        elif C is not None:
            if not np.isfinite(C).all():
                raise ShapeError("point_covariance contains NaN or inf")
            out += np.einsum("ij,njk,lk->nil", R, C.astype(float), R)
    if not np.isfinite(out).all():
        raise ShapeError(
            "the covariance of the resolved points overflows float64: joint_sigma, "
            "extrinsic_covariance or point_covariance is too large for these points "
            "(standard deviations in [rad] or [m], covariances in their squares)"
        )
    return out


def pixel_noise_covariance(J: np.ndarray, pixel_sigma: float, depth_sigma: float) -> np.ndarray:
    """Sensor-frame covariance of back-projected pixels, shape (N, 3, 3), in the depth's unit
    squared: ``J diag(s_px^2, s_px^2, s_d^2) J^T`` with ``J = d(point) / d(u, v, depth)``
    (N, 3, 3) from ``CameraIntrinsics.back_project_jacobian`` (through the undistortion,
    first order); pixel noise ``pixel_sigma`` [px] on u and v, depth noise ``depth_sigma``."""
    D = np.diag([pixel_sigma**2, pixel_sigma**2, depth_sigma**2])
    return np.einsum("nij,jk,nlk->nil", J, D, J)


def pixel_covariance(
    uv: np.ndarray,
    depth: np.ndarray,
    fx: float,
    fy: float,
    cx: float,
    cy: float,
    *,
    pixel_sigma: float = 0.0,
    depth_sigma: float = 0.0,
) -> np.ndarray:
    """Sensor-frame covariance [m^2] of pinhole-back-projected pixels, shape (N, 3, 3).

    ``p = ((u - cx) z / fx, (v - cy) z / fy, z)`` (depth along the optical axis); pixel
    noise ``pixel_sigma`` [px] on u and v, depth noise ``depth_sigma`` [m] on z,
    independent. Computed through the one camera model (a distortion-free
    :class:`~kinechain.camera.cameras.CameraIntrinsics` whose image holds the pixels);
    for a real lens use :func:`pixel_noise_covariance` with its ``back_project_jacobian``.
    """
    uv = np.asarray(uv, float).reshape(-1, 2)
    z = np.broadcast_to(np.asarray(depth, float), (len(uv),))
    width = max(1, math.ceil(float(uv[:, 0].max(initial=0.0))) + 1)
    height = max(1, math.ceil(float(uv[:, 1].max(initial=0.0))) + 1)
    cam = CameraIntrinsics(fx, fy, cx, cy, width, height)
    J = cam.back_project_jacobian(uv, np.array(z))
    return pixel_noise_covariance(J, pixel_sigma, depth_sigma)
