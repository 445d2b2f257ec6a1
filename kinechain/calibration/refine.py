"""The nonlinear refinement: the mount ``X`` and the target's pose ``Z`` fitted jointly to the
measurements themselves, by Levenberg-Marquardt on the right perturbations
(:mod:`kinechain.calibration.lie`), with per-sample robust weights.

Sample ``i`` predicts ``P_i = X^-1 A_i Z`` (``T_camera_target``). Its residual is

- pose samples: ``(Log(R_Mi^T R_Pi), t_Pi - t_Mi)`` [rad, m] against the measured ``M_i``;
- pixel samples: the reprojection error ``project(P_i b_k) - uv_ik`` [px] of every board
  point ``b_k`` found (the camera's projection and its Jacobian,
  :meth:`~kinechain.camera.cameras.CameraIntrinsics.project_jacobian`).

Residuals are weighed by their noise covariance, estimated from the residuals themselves:
one standard deviation per group for poses (rotation [rad], translation [m]); for pixels a
deviation per pixel [px] and a per-sample camera-pose jitter (each sample's pixels move
together when its gripper pose is off: the joint readings' noise), a variance per axis of
the camera's right perturbation [rad, m], so that a sample's covariance is
``sigma_px^2 I + J_c diag(jitter^2) J_c^T``. The covariance of the 12 parameters
``(delta_X, delta_Z)`` is ``(sum J_i^T S_i^-1 J_i)^-1`` at the optimum, the Gauss-Newton
covariance of the measurement error.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.stats import chi2
from scipy.stats import f as f_dist

from kinechain.calibration.lie import hat, inverse, log_so3, perturb, right_jacobian_inverse
from kinechain.errors import CalibrationError

__all__ = [
    "SIGMA_FLOOR",
    "HUBER_THRESHOLD",
    "Model",
    "Fit",
    "fit",
    "robust_sigmas",
    "unbiased_sigmas",
    "residual_dof",
    "widening",
    "hotelling_widening",
    "jitter_share",
    "noise_covariance",
    "jitter_covariance",
    "deviations",
    "sample_scores",
]

#: Smallest standard deviation a residual group is weighed with, per group unit (rad, m, px):
#: exact data fits to rounding, and its residuals are not noise to be divided by.
SIGMA_FLOOR = {"rotation": 1e-9, "translation": 1e-9, "pixels": 1e-6, "jitter": 1e-9}

#: Samples whose RMS normalised residual exceeds this [standard deviations] are
#: down-weighted as Huber's loss does (weight ``HUBER_THRESHOLD / score``).
HUBER_THRESHOLD = 2.0

#: The confidence level the covariance's widening is exact at [dimensionless].
CONFIDENCE_LEVEL = 0.95

#: Relative cost decrease below which Levenberg-Marquardt stops [dimensionless].
COST_TOLERANCE = 1e-12


@dataclass(frozen=True, eq=False)
class Model:
    """The measurements: ``A`` (N, 4, 4) and either ``M`` (N, 4, 4) or ``pixels``
    (N, K, 2) with ``board`` (K, 3) and ``camera`` (a ``CameraIntrinsics``)."""

    A: np.ndarray
    M: np.ndarray | None = None
    pixels: np.ndarray | None = None
    board: np.ndarray | None = None
    camera: object = None

    @property
    def groups(self) -> tuple[str, ...]:
        return ("rotation", "translation") if self.M is not None else ("pixels",)

    def residuals(self, X: np.ndarray, Z: np.ndarray, jacobian: bool) -> tuple[list, list, list]:
        """Per sample: residual vectors, their Jacobians (r_i, 12) or None, and each
        residual's group index."""
        P = inverse(X) @ self.A @ Z
        if self.M is not None:
            return self._pose(P, jacobian)
        return self._pixels(P, jacobian)

    def _pose(self, P: np.ndarray, jacobian: bool) -> tuple[list, list, list]:
        M = self.M
        assert M is not None
        rot = log_so3(np.swapaxes(M[:, :3, :3], 1, 2) @ P[:, :3, :3])
        tr = P[:, :3, 3] - M[:, :3, 3]
        res = [np.concatenate([r, t]) for r, t in zip(rot, tr)]
        groups = [np.array([0, 0, 0, 1, 1, 1])] * len(P)
        if not jacobian:
            return res, [None] * len(P), groups
        Jri = right_jacobian_inverse(rot)
        jac = []
        for k in range(len(P)):
            J = np.zeros((6, 12))
            R, t = P[k, :3, :3], P[k, :3, 3]
            J[:3, 0:3] = -Jri[k] @ R.T
            J[3:, 0:3] = hat(t)
            J[3:, 3:6] = -np.eye(3)
            J[:3, 6:9] = Jri[k]
            J[3:, 9:12] = R
            jac.append(J)
        return res, jac, groups

    def _pixels(self, P: np.ndarray, jacobian: bool) -> tuple[list, list, list]:
        uv, B, cam = self.pixels, self.board, self.camera
        assert uv is not None and B is not None
        res, jac, groups = [], [], []
        for k in range(len(P)):
            seen = np.isfinite(uv[k]).all(axis=1)
            R, t = P[k, :3, :3], P[k, :3, 3]
            pc = B[seen] @ R.T + t
            pred = cam.project(pc)  # type: ignore[attr-defined]
            res.append((pred - uv[k][seen]).reshape(-1))
            groups.append(np.zeros(2 * int(seen.sum()), int))
            if not jacobian:
                jac.append(None)
                continue
            Jp = cam.project_jacobian(pc)  # type: ignore[attr-defined]  # (K, 2, 3)
            D = np.zeros((len(pc), 3, 12))
            D[:, :, 0:3] = hat(pc)
            D[:, :, 3:6] = -np.eye(3)
            D[:, :, 6:9] = -R @ hat(B[seen])
            D[:, :, 9:12] = R
            jac.append((Jp @ D).reshape(-1, 12))
        return res, jac, groups


@dataclass(frozen=True, eq=False)
class Fit:
    """A refinement's result: ``X``, ``Z`` (4, 4), the per-sample residuals and Jacobians,
    the covariance of ``(delta_X, delta_Z)`` (12, 12; the mount's (6, 6) when the target was
    held), the deviations used and the iterations taken."""

    X: np.ndarray
    Z: np.ndarray
    residuals: list
    jacobians: list
    groups: list
    covariance: np.ndarray
    sigmas: np.ndarray
    iterations: int


def noise_covariance(model: Model, J: np.ndarray, gr: np.ndarray, sigmas: np.ndarray) -> np.ndarray:
    """One sample's measurement covariance: ``diag(sigma_g^2)`` for poses; for pixels
    ``sigma_px^2 I + J_c diag(jitter^2) J_c^T``, ``J_c`` the sample's Jacobian in its camera
    pose (the mount's columns)."""
    if model.M is not None:
        return np.diag(sigmas[gr] ** 2)
    Jc = J[:, :6]
    return sigmas[0] ** 2 * np.eye(len(J)) + Jc @ jitter_covariance(sigmas) @ Jc.T


def jitter_covariance(sigmas: np.ndarray) -> np.ndarray:
    """The pixel model's per-sample camera-pose jitter covariance (6, 6) [rad, m] from its
    deviations vector ``(sigma_px, the 36 entries of the covariance, row-major)``."""
    return np.asarray(sigmas[1:37]).reshape(6, 6)


def _terms(model: Model, r: np.ndarray, J: np.ndarray, gr: np.ndarray, sigmas: np.ndarray):
    """``(J^T S^-1 J, J^T S^-1 r, r^T S^-1 r)`` of one sample, ``S`` its noise covariance
    (pixels: by the Woodbury identity, never the (2K, 2K) inverse)."""
    if model.M is not None:
        iv = 1.0 / sigmas[gr] ** 2
        return J.T @ (iv[:, None] * J), J.T @ (iv * r), float(iv @ (r * r))
    s2, jit = sigmas[0] ** 2, jitter_covariance(sigmas)
    Jc = J[:, :6]
    B = jit @ np.linalg.inv(s2 * np.eye(6) + Jc.T @ Jc @ jit)
    JJc, rJc = J.T @ Jc, r @ Jc
    H = (J.T @ J - JJc @ B @ JJc.T) / s2
    g = (J.T @ r - JJc @ B @ rJc) / s2
    return H, g, float(r @ r - rJc @ B @ rJc) / s2


def _normal_equations(model, X, Z, sigmas, weights, free):
    res, jac, groups = model.residuals(X, Z, True)
    H, g, cost = np.zeros((12, 12)), np.zeros(12), 0.0
    for r, J, gr, w in zip(res, jac, groups, weights):
        if w == 0.0:
            continue
        h, gi, c = _terms(model, r, J, gr, sigmas)
        H, g, cost = H + w * h, g + w * gi, cost + w * c
    return H[:free, :free], g[:free], cost, (res, jac, groups)


def _cost(model, X, Z, sigmas, weights) -> float:
    res, jac, groups = model.residuals(X, Z, model.M is None)
    if model.M is not None:
        c = sum(
            float((w / sigmas[gr] ** 2) @ (r * r)) for r, gr, w in zip(res, groups, weights) if w
        )
    else:
        c = sum(
            w * _terms(model, r, J, gr, sigmas)[2]
            for r, J, gr, w in zip(res, jac, groups, weights)
            if w
        )
    return c if np.isfinite(c) else np.inf


def fit(model, X, Z, sigmas, weights, iterations: int, hold_target: bool = False) -> Fit:
    """Levenberg-Marquardt from ``(X, Z)`` with deviations ``sigmas`` and per-sample
    ``weights`` (0 leaves a sample out); ``hold_target`` fits ``X`` alone."""
    free = 6 if hold_target else 12
    lam, taken = 1e-6, 0
    H, g, cost, _ = _normal_equations(model, X, Z, sigmas, weights, free)
    if not np.isfinite(cost):
        raise CalibrationError(
            "the start puts the target behind the camera or off the lens for some samples; "
            "check the samples' labels (T_camera_target, not T_target_camera) and set-up"
        )
    for _ in range(iterations):
        step = None
        while lam < 1e12:
            A = H + lam * np.diag(np.maximum(np.diag(H), 1e-300))
            try:
                d = -np.linalg.solve(A, g)
            except np.linalg.LinAlgError:
                lam *= 10.0
                continue
            Xn = perturb(X, d[:6])
            Zn = Z if hold_target else perturb(Z, d[6:])
            cn = _cost(model, Xn, Zn, sigmas, weights)
            if cn <= cost:
                step = (Xn, Zn, cn)
                lam = max(lam / 10.0, 1e-12)
                break
            lam *= 10.0
        if step is None:
            break
        X, Z, new = step
        taken += 1
        done = cost - new <= COST_TOLERANCE * max(cost, 1e-300)
        H, g, cost, _ = _normal_equations(model, X, Z, sigmas, weights, free)
        if done:
            break
    H, g, cost, (res, jac, groups) = _normal_equations(model, X, Z, sigmas, weights, free)
    try:
        cov = np.linalg.inv(H)
    except np.linalg.LinAlgError:
        cov = np.full((free, free), np.inf)
    return Fit(X, Z, res, jac, groups, cov, np.array(sigmas, float), taken)


def _jitter(res: list, jac: list, weights) -> tuple[np.ndarray, np.ndarray, np.ndarray, int]:
    """Per used pixel sample: its camera-pose offset ``delta_i`` (6,) that explains its
    residual best, the residual left, the offsets' own variance from the pixels
    (``diag (J_c^T J_c)^-1`` per unit pixel variance) and the residuals left's dof."""
    deltas, left, own, dof = [], [], [], 0
    for r, J, w in zip(res, jac, weights):
        if not w or len(r) < 12:
            continue
        Jc = J[:, :6]
        d, *_ = np.linalg.lstsq(Jc, r, rcond=None)
        deltas.append(d)
        left.append(r - Jc @ d)
        own.append(np.linalg.pinv(Jc.T @ Jc))
        dof += len(r) - 6
    return (
        np.array(deltas).reshape(-1, 6),
        np.concatenate(left or [np.zeros(1)]),
        np.array(own).reshape(-1, 6, 6),
        dof,
    )


def robust_sigmas(model: Model, fitted: tuple[list, list, list], weights) -> np.ndarray:
    """Each group's deviation from the median absolute residual of the used samples; for
    pixels also each axis of the per-sample camera-pose jitter, from the median absolute
    per-sample offset (a bad sample moves neither)."""
    res, jac, groups = fitted
    if model.M is None:
        deltas, left, own, _ = _jitter(res, jac, weights)
        px = max(1.4826 * float(np.median(np.abs(left))), SIGMA_FLOOR["pixels"])
        if len(deltas) < 3:
            return _pixel_sigmas(px, np.diag(np.full(6, SIGMA_FLOOR["jitter"] ** 2)))
        own_var = np.median(np.diagonal(own, axis1=1, axis2=2), axis=0)
        var = (1.4826 * np.median(np.abs(deltas), axis=0)) ** 2 - px**2 * own_var
        return _pixel_sigmas(px, np.diag(np.maximum(var, SIGMA_FLOOR["jitter"] ** 2)))
    out = []
    for k, name in enumerate(model.groups):
        vals = [np.abs(r[gr == k]) for r, gr, w in zip(res, groups, weights) if w]
        v = np.concatenate(vals) if vals else np.zeros(1)
        out.append(max(1.4826 * float(np.median(v)) if len(v) else 0.0, SIGMA_FLOOR[name]))
    return np.array(out)


def unbiased_sigmas(
    model: Model, fitted: tuple[list, list, list], weights, parameters: int
) -> np.ndarray:
    """Each group's deviation ``sqrt(sum r^2 / (m_g - p m_g / m))`` over the used samples;
    for pixels the within-sample deviation and each jitter axis's
    ``sum (delta^2 - sigma^2 own) / (n - p / 6)``."""
    res, jac, groups = fitted
    if model.M is None:
        deltas, left, own, dof = _jitter(res, jac, weights)
        px = max(float(np.sqrt(left @ left / max(dof, 1))), SIGMA_FLOOR["pixels"])
        n = len(deltas) - parameters / 6.0
        if n <= 0:
            return _pixel_sigmas(px, np.diag(np.full(6, SIGMA_FLOOR["jitter"] ** 2)))
        C = (deltas.T @ deltas - px**2 * own.sum(axis=0)) / n
        w, V = np.linalg.eigh((C + C.T) / 2)
        C = (V * np.maximum(w, SIGMA_FLOOR["jitter"] ** 2)) @ V.T  # positive definite
        return _pixel_sigmas(px, C)
    used = [(r, gr) for r, gr, w in zip(res, groups, weights) if w]
    m = sum(len(r) for r, _ in used)
    out = []
    for k, name in enumerate(model.groups):
        v = np.concatenate([r[gr == k] for r, gr in used])
        dof = len(v) - parameters * len(v) / max(m, 1)
        s = float(np.sqrt((v @ v) / dof)) if dof > 0 else 0.0
        out.append(max(s, SIGMA_FLOOR[name]))
    return np.array(out)


def deviations(model: Model, sigmas: np.ndarray) -> np.ndarray:
    """The deviations as standard deviations: poses ``(rotation rad, translation m)``;
    pixels ``(pixel px, jitter x, y, z rad, x, y, z m)`` (the jitter covariance's diagonal)."""
    if model.M is not None:
        return np.asarray(sigmas, float)
    return np.concatenate([[sigmas[0]], np.sqrt(np.diag(jitter_covariance(sigmas)))])


def _pixel_sigmas(px: float, jitter: np.ndarray) -> np.ndarray:
    return np.concatenate([[px], jitter.reshape(-1)])


def residual_dof(model: Model, fitted: tuple[list, list, list], weights, parameters: int) -> float:
    """The fewest degrees of freedom an estimated deviation rests on: per pose group
    ``m_g - p m_g / m``; for pixels the jitter's ``6 n - p`` (the samples' own count, not their
    pixels', when the jitter is what the mount's uncertainty rests on)."""
    res, _, groups = fitted
    used = [gr for gr, w in zip(groups, weights) if w]
    if model.M is None:
        return float(6 * len(used) - parameters)
    counts = np.bincount(np.concatenate(used)) if used else np.zeros(1)
    m = counts.sum()
    return float(np.min(counts - parameters * counts / max(m, 1)))


def widening(dof: float, dimension: int = 6, level: float = CONFIDENCE_LEVEL) -> float:
    """The factor the covariance is widened by for deviations estimated from ``dof``
    residuals: ``d F(d, dof) / chi2(d)`` at ``level``, so that the ``chi2(d)`` region of the
    widened covariance is the region the estimated deviations call for (1 as ``dof`` grows)."""
    if not dof > 0:
        return float("inf")
    return float(dimension * f_dist.ppf(level, dimension, dof) / chi2.ppf(level, dimension))


def hotelling_widening(nu: float, dimension: int = 6, level: float = CONFIDENCE_LEVEL) -> float:
    """The widening for a covariance estimated from ``nu`` degrees of freedom as a whole
    (Hotelling's ``T^2 = nu d / (nu - d + 1) F(d, nu - d + 1)`` over ``chi2(d)`` at
    ``level``): the jitter's covariance rests on one offset per sample."""
    if not nu > dimension - 1:
        return float("inf")
    t2 = nu * dimension / (nu - dimension + 1) * f_dist.ppf(level, dimension, nu - dimension + 1)
    return float(t2 / chi2.ppf(level, dimension))


def jitter_share(model: Model, fit: Fit, weights) -> float:
    """How much of the mount's covariance the jitter makes: ``1 - tr(C^-1 C_px) / 6`` with
    ``C_px`` the covariance the pixel noise alone would give [dimensionless, 0 to 1]."""
    if model.M is not None:
        return 0.0
    alone = np.concatenate([[fit.sigmas[0]], np.zeros(36)])
    H = sum(
        w * _terms(model, r, J, gr, alone)[0]
        for r, J, gr, w in zip(fit.residuals, fit.jacobians, fit.groups, weights)
        if w
    )
    C_px = np.linalg.inv(H)[:6, :6]
    share = 1.0 - float(np.trace(np.linalg.solve(fit.covariance[:6, :6], C_px))) / 6.0
    return min(max(share, 0.0), 1.0)


def sample_scores(model: Model, fitted: tuple[list, list, list], sigmas: np.ndarray) -> np.ndarray:
    """Per sample: ``sqrt(r^T S^-1 r / len(r))``, its residual in its own noise [dimensionless]."""
    res, jac, groups = fitted
    out = []
    for r, J, gr in zip(res, jac, groups):
        if not len(r):
            out.append(np.inf)
            continue
        if model.M is not None:
            out.append(float(np.sqrt(np.mean((r / sigmas[gr]) ** 2))))
        else:
            out.append(float(np.sqrt(_terms(model, r, J, gr, sigmas)[2] / len(r))))
    return np.array(out)
