"""The nonlinear refinement: the mount ``X`` and the target's pose ``Z`` fitted jointly to the
measurements themselves, by Levenberg-Marquardt on the right perturbations
(:mod:`kinechain.calibration.lie`), with per-sample robust weights.

Sample ``i`` predicts ``P_i = X^-1 A_i Z`` (``T_camera_target``). Its residual is

- pose samples: ``(Log(R_Mi^T R_Pi), t_Pi - t_Mi)`` [rad, m] against the measured ``M_i``;
- pixel samples: the reprojection error ``project(P_i b_k) - uv_ik`` [px] of every board
  point ``b_k`` found (the camera's projection and its Jacobian,
  :meth:`~kinechain.camera.cameras.CameraIntrinsics.project_jacobian`), zero rows for the
  points not found.

Residuals are weighed by their noise covariance. Poses: one standard deviation per group
(rotation [rad], translation [m]), estimated from the residuals. Pixels: a deviation per
pixel ``sigma_px`` [px], and the noise of the joint readings: sample ``i``'s motion ``A_i``
comes from forward kinematics at noisy joint values, so the true motion is ``A_i Exp(e_i)``
with ``e_i = L_i n``, ``L_i`` (6, dof) its joint Jacobian times the joints' deviations
(:attr:`Model.jitter`) and ``n`` standard normal times a scale ``s_q``; all of a sample's
pixels move together by it. Sample ``i``'s covariance is
``sigma_px^2 I + s_q^2 U_i U_i^T``, ``U_i = J_Z,i Ad(Z^-1) L_i`` (``J_Z`` its residual's
Jacobian in the target's perturbation, which is the camera pose's right perturbation).
``s_q`` is 1 when the joints' deviations are given, else estimated from the residuals (a
variance component). The covariance of the 12 parameters ``(delta_X, delta_Z)`` is
``(sum J_i^T S_i^-1 J_i)^-1`` at the optimum, the Gauss-Newton covariance of the
measurement error.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.stats import chi2
from scipy.stats import f as f_dist

from kinechain.calibration.lie import (
    adjoint,
    hat,
    inverse,
    log_so3,
    perturb,
    right_jacobian_inverse,
)
from kinechain.errors import CalibrationError

__all__ = [
    "SIGMA_FLOOR",
    "HUBER_THRESHOLD",
    "Model",
    "Fit",
    "fit",
    "robust_sigmas",
    "unbiased_sigmas",
    "pixel_dof",
    "widening",
    "satterthwaite_dof",
    "jitter_share",
    "noise_covariance",
    "deviations",
    "sample_scores",
    "sample_terms",
]

#: Smallest standard deviation a residual group is weighed with, per group unit (rad, m, px):
#: exact data fits to rounding, and its residuals are not noise to be divided by.
SIGMA_FLOOR = {"rotation": 1e-9, "translation": 1e-9, "pixels": 1e-6}

#: Samples whose RMS normalised residual exceeds this [standard deviations] are
#: down-weighted as Huber's loss does (weight ``HUBER_THRESHOLD / score``).
HUBER_THRESHOLD = 2.0

#: The confidence level the covariance's widening is exact at [dimensionless].
CONFIDENCE_LEVEL = 0.95

#: Relative cost decrease below which Levenberg-Marquardt stops [dimensionless].
COST_TOLERANCE = 1e-12

#: A step whose predicted decrease of the whitened cost is below this is not taken: the
#: fit has converged to far below its own standard deviations [dimensionless].
DECREASE_TOLERANCE = 1e-10

#: The bracket the joint-noise scale is searched in, squared [the joints' unit^2 or,
#: with given deviations, dimensionless], and the bisection's steps (in its logarithm).
JITTER_BRACKET = (1e-30, 1e4)
JITTER_STEPS = 80


@dataclass(frozen=True, eq=False)
class Model:
    """The measurements: ``A`` (N, 4, 4) and either ``M`` (N, 4, 4) or ``pixels``
    (N, K, 2) with ``board`` (K, 3) and ``camera`` (a ``CameraIntrinsics``). ``jitter``:
    pixels only, (N, 6, dof) per sample the right perturbation of ``A_i`` per unit joint
    noise (its joint Jacobian times the joints' deviations, or times 1 when the deviation is
    estimated), or None; ``jitter_given``: the deviations are given (scale held at 1)."""

    A: np.ndarray
    M: np.ndarray | None = None
    pixels: np.ndarray | None = None
    board: np.ndarray | None = None
    camera: object = None
    jitter: np.ndarray | None = None
    jitter_given: bool = False

    @property
    def groups(self) -> tuple[str, ...]:
        return ("rotation", "translation") if self.M is not None else ("pixels",)

    def residuals(self, X: np.ndarray, Z: np.ndarray, jacobian: bool) -> tuple:
        """``(residuals, jacobians, groups, jitters)``: poses: lists per sample of (6,)
        vectors, (6, 12) Jacobians (or None) and group indices; pixels: arrays (N, 2K),
        (N, 2K, 12), (N, 2K) (0 for a point found, -1 for a zero row) and (N, 6, dof) the
        jitter in the target's perturbation (or None)."""
        P = inverse(X) @ self.A @ Z
        if self.M is not None:
            return self._pose(P, jacobian)
        return self._pixels(P, Z)

    def _pose(self, P: np.ndarray, jacobian: bool) -> tuple:
        M = self.M
        assert M is not None
        rot = log_so3(np.swapaxes(M[:, :3, :3], 1, 2) @ P[:, :3, :3])
        tr = P[:, :3, 3] - M[:, :3, 3]
        res = [np.concatenate([r, t]) for r, t in zip(rot, tr)]
        groups = [np.array([0, 0, 0, 1, 1, 1])] * len(P)
        if not jacobian:
            return res, [None] * len(P), groups, None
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
        return res, jac, groups, None

    def _pixels(self, P: np.ndarray, Z: np.ndarray) -> tuple:
        uv, B, cam = self.pixels, self.board, self.camera
        assert uv is not None and B is not None
        n, k = uv.shape[:2]
        seen = np.isfinite(uv).all(axis=2)
        R, t = P[:, :3, :3], P[:, :3, 3]
        pc = np.einsum("nij,kj->nki", R, B) + t[:, None, :]
        pts = pc[seen]
        res = np.zeros((n, k, 2))
        res[seen] = cam.project(pts) - uv[seen]  # type: ignore[attr-defined]
        Jp = cam.project_jacobian(pts)  # type: ignore[attr-defined]  # (M, 2, 3)
        Rs = np.broadcast_to(R[:, None], (n, k, 3, 3))[seen]
        Bs = np.broadcast_to(B[None], (n, k, 3))[seen]
        D = np.zeros((len(pts), 3, 12))
        D[:, :, 0:3] = hat(pts)
        D[:, :, 3:6] = -np.eye(3)
        D[:, :, 6:9] = -Rs @ hat(Bs)
        D[:, :, 9:12] = Rs
        jac = np.zeros((n, k, 2, 12))
        jac[seen] = Jp @ D
        groups = np.where(np.repeat(seen, 2, axis=1), 0, -1)
        jit = None if self.jitter is None else adjoint(inverse(Z)) @ self.jitter
        return res.reshape(n, 2 * k), jac.reshape(n, 2 * k, 12), groups, jit


@dataclass(frozen=True, eq=False)
class Fit:
    """A refinement's result: ``X``, ``Z`` (4, 4), the per-sample residuals, Jacobians,
    groups and jitters (:meth:`Model.residuals`), the covariance of ``(delta_X, delta_Z)``
    (12, 12; the mount's (6, 6) when the target was held), the deviations used and the
    iterations taken."""

    X: np.ndarray
    Z: np.ndarray
    residuals: object
    jacobians: object
    groups: object
    jitters: object
    covariance: np.ndarray
    sigmas: np.ndarray
    iterations: int

    @property
    def fitted(self) -> tuple:
        return self.residuals, self.jacobians, self.groups, self.jitters


def sizes(model: Model, fitted: tuple) -> np.ndarray:
    """(N,) each sample's number of residual rows that are measurements."""
    if model.M is not None:
        return np.array([len(r) for r in fitted[0]])
    return (np.asarray(fitted[2]) >= 0).sum(axis=1)


def sample_terms(model: Model, fitted: tuple, sigmas: np.ndarray) -> tuple:
    """Per sample ``(J^T S^-1 J, J^T S^-1 r, r^T S^-1 r)``, shapes (N, 12, 12), (N, 12),
    (N,), ``S`` its noise covariance (pixels: by the Woodbury identity on an orthonormal
    basis of the jitter's columns, never the (2K, 2K) inverse)."""
    res, jac, groups, jit = fitted
    if model.M is not None:
        iv = [1.0 / sigmas[gr] ** 2 for gr in groups]
        H = np.array([J.T @ (w[:, None] * J) for J, w in zip(jac, iv)])
        g = np.array([J.T @ (w * r) for r, J, w in zip(res, jac, iv)])
        return H, g, np.array([float(w @ (r * r)) for r, w in zip(res, iv)])
    s2, q2 = sigmas[0] ** 2, sigmas[1] ** 2
    H = np.einsum("nki,nkj->nij", jac, jac)
    g = np.einsum("nki,nk->ni", jac, res)
    c = np.einsum("nk,nk->n", res, res)
    if jit is None or q2 == 0.0:
        return H / s2, g / s2, c / s2
    # S^-1 = (I - Q Q^T) / s2 + Q (s2 I + q2 R R^T)^-1 Q^T with U = Q R: the part off the
    # jitter's span is formed from the projected rows, never as a difference of large terms
    Q, R = np.linalg.qr(jac[:, :, 6:] @ jit)
    W = np.linalg.inv(s2 * np.eye(Q.shape[-1]) + q2 * R @ np.swapaxes(R, 1, 2))
    QJ = np.einsum("nki,nkj->nij", Q, jac)
    Qr = np.einsum("nki,nk->ni", Q, res)
    Jp = jac - Q @ QJ
    rp = res - np.einsum("nki,ni->nk", Q, Qr)
    H = np.einsum("nki,nkj->nij", Jp, Jp) / s2 + np.swapaxes(QJ, 1, 2) @ W @ QJ
    g = np.einsum("nki,nk->ni", Jp, rp) / s2 + np.einsum("nji,njk,nk->ni", QJ, W, Qr)
    c = np.einsum("nk,nk->n", rp, rp) / s2 + np.einsum("ni,nij,nj->n", Qr, W, Qr)
    return H, g, c


def noise_covariance(model: Model, fitted: tuple, i: int, sigmas: np.ndarray) -> np.ndarray:
    """Sample ``i``'s measurement covariance: ``diag(sigma_g^2)`` for poses; for pixels
    ``sigma_px^2 I + s_q^2 U_i U_i^T`` (rows of points not found: ``sigma_px^2``, their
    residual is zero)."""
    res, jac, groups, jit = fitted
    if model.M is not None:
        return np.diag(sigmas[groups[i]] ** 2)
    S = sigmas[0] ** 2 * np.eye(len(res[i]))
    if jit is not None:
        U = jac[i][:, 6:] @ jit[i]
        S = S + sigmas[1] ** 2 * (U @ U.T)
    return S


def _normal_equations(model, X, Z, sigmas, weights, free):
    fitted = model.residuals(X, Z, True)
    H, g, c = sample_terms(model, fitted, sigmas)
    w = np.asarray(weights, float)
    cost = float(w @ c)
    H = np.einsum("n,nij->ij", w, H)
    g = w @ g
    return H[:free, :free], g[:free], cost, fitted


def _cost(model, X, Z, sigmas, weights) -> float:
    fitted = model.residuals(X, Z, model.M is None)
    if model.M is not None:
        res, _, groups, _ = fitted
        c = sum(
            float((w / sigmas[gr] ** 2) @ (r * r)) for r, gr, w in zip(res, groups, weights) if w
        )
    else:
        c = float(np.asarray(weights, float) @ sample_terms(model, fitted, sigmas)[2])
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
            if -float(g @ d) < DECREASE_TOLERANCE:
                break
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
    H, g, cost, fitted = _normal_equations(model, X, Z, sigmas, weights, free)
    try:
        cov = np.linalg.inv(H)
    except np.linalg.LinAlgError:
        cov = np.full((free, free), np.inf)
    return Fit(X, Z, *fitted, cov, np.array(sigmas, float), taken)


def _split(fitted: tuple) -> tuple:
    """Per pixel sample: the residual left after the camera-pose offset that explains it
    best (N, 2K), and ``|P r|^2`` (N,), ``P`` the projection on the columns of ``J_Z``."""
    res, jac, _, _ = fitted
    Jz = jac[:, :, 6:]
    b = np.einsum("nki,nk->ni", Jz, res)
    coef = np.einsum("nij,nj->ni", np.linalg.pinv(np.einsum("nki,nkj->nij", Jz, Jz)), b)
    left = res - np.einsum("nki,ni->nk", Jz, coef)
    return left, np.einsum("ni,ni->n", b, coef)


def _jitter_statistic(fitted: tuple, proj: np.ndarray, s2: float):
    """``t_i(q2)``: sample ``i``'s whitened offset ``(P r)^T S_i^-1 (P r)`` at jitter
    variance ``q2`` (chi-square with 6 dof, less the fitted parameters' share)."""
    res, jac, _, jit = fitted
    U = jac[:, :, 6:] @ jit
    lam, V = np.linalg.eigh(np.einsum("nki,nkj->nij", U, U))
    a2 = np.einsum("nji,nj->ni", V, np.einsum("nk,nkj->nj", res, U)) ** 2
    lam = np.maximum(lam, 0.0)
    return lambda q2: proj / s2 - (q2 * a2 / (s2 * (s2 + q2 * lam))).sum(axis=1)


def _jitter_scale(model: Model, fitted: tuple, used: np.ndarray, s2: float, robust: bool,
                  parameters: int) -> float:  # fmt: skip
    """The joint-noise scale ``s_q`` whose samples' whitened offsets match their expected
    chi-square: their sum ``6 n - p`` (unbiased) or their median (robust); 0 where even no
    jitter leaves them below it, 1 when the deviations are given."""
    if model.jitter_given:
        return 1.0
    if fitted[3] is None or used.sum() < 2:
        return 0.0
    _, proj = _split(fitted)
    t = _jitter_statistic(fitted, proj, s2)
    n = float(used.sum())
    if robust:
        target = chi2.ppf(0.5, 6) * max(1.0 - parameters / (6.0 * n), 0.1)
        stat = lambda q2: float(np.median(t(q2)[used]))  # noqa: E731
    else:
        target = max(6.0 * n - parameters, 1.0)
        stat = lambda q2: float(t(q2)[used].sum())  # noqa: E731
    lo, hi = np.log(JITTER_BRACKET[0]), np.log(JITTER_BRACKET[1])
    if stat(0.0) <= target:
        return 0.0
    if stat(np.exp(hi)) > target:
        return float(np.exp(hi / 2))
    for _ in range(JITTER_STEPS):
        mid = (lo + hi) / 2
        lo, hi = (mid, hi) if stat(np.exp(mid)) > target else (lo, mid)
    return float(np.exp((lo + hi) / 4))


def robust_sigmas(model: Model, fitted: tuple, weights) -> np.ndarray:
    """Each group's deviation from the median absolute residual of the used samples; for
    pixels the pixel deviation from what each sample's offset leaves, and the joint-noise
    scale from the median whitened offset (a bad sample moves neither)."""
    res, jac, groups, _ = fitted
    used = np.asarray(weights) > 0
    if model.M is None:
        left, _ = _split(fitted)
        rows = (np.asarray(groups) >= 0) & used[:, None]
        v = np.abs(left[rows]) if rows.any() else np.zeros(1)
        px = max(1.4826 * float(np.median(v)), SIGMA_FLOOR["pixels"])
        return np.array([px, _jitter_scale(model, fitted, used, px**2, True, 12)])
    out = []
    for k, name in enumerate(model.groups):
        vals = [np.abs(r[gr == k]) for r, gr, w in zip(res, groups, weights) if w]
        v = np.concatenate(vals) if vals else np.zeros(1)
        out.append(max(1.4826 * float(np.median(v)) if len(v) else 0.0, SIGMA_FLOOR[name]))
    return np.array(out)


def unbiased_sigmas(model: Model, fitted: tuple, weights, parameters: int) -> np.ndarray:
    """Each group's deviation ``sqrt(sum r^2 / (m_g - p m_g / m))`` over the used samples;
    for pixels the deviation of what each sample's offset leaves (``2 K_i - 6`` dof each)
    and the joint-noise scale whose whitened offsets sum to ``6 n - p``."""
    res, jac, groups, _ = fitted
    used = np.asarray(weights) > 0
    if model.M is None:
        left, _ = _split(fitted)
        dof = pixel_dof(model, fitted, weights)
        px = max(float(np.sqrt((left[used] ** 2).sum() / max(dof, 1))), SIGMA_FLOOR["pixels"])
        return np.array([px, _jitter_scale(model, fitted, used, px**2, False, parameters)])
    pairs = [(r, gr) for r, gr, w in zip(res, groups, weights) if w]
    m = sum(len(r) for r, _ in pairs)
    out = []
    for k, name in enumerate(model.groups):
        v = np.concatenate([r[gr == k] for r, gr in pairs])
        dof = len(v) - parameters * len(v) / max(m, 1)
        s = float(np.sqrt((v @ v) / dof)) if dof > 0 else 0.0
        out.append(max(s, SIGMA_FLOOR[name]))
    return np.array(out)


def pixel_dof(model: Model, fitted: tuple, weights) -> float:
    """The pixel deviation's degrees of freedom: ``sum (2 K_i - 6)`` over the used samples."""
    used = np.asarray(weights) > 0
    return float(np.maximum(sizes(model, fitted)[used] - 6, 0).sum())


def pose_dof(model: Model, fitted: tuple, weights, parameters: int) -> float:
    """The fewest degrees of freedom a pose group's deviation rests on: ``m_g - p m_g / m``."""
    used = [gr for gr, w in zip(fitted[2], weights) if w]
    counts = np.bincount(np.concatenate(used)) if used else np.zeros(1)
    return float(np.min(counts - parameters * counts / max(counts.sum(), 1)))


def satterthwaite_dof(share: float, dof_jitter: float, dof_pixels: float) -> float:
    """The degrees of freedom of a covariance made of two estimated parts, the jitter's
    share ``share`` of it (Satterthwaite: ``1 / (share^2 / nu_q + (1 - share)^2 / nu_px)``)."""
    inv = share**2 / dof_jitter if share > 0.0 else 0.0
    inv += (1.0 - share) ** 2 / dof_pixels if share < 1.0 else 0.0
    return 1.0 / inv if inv > 0.0 else np.inf


def widening(dof: float, dimension: int = 6, level: float = CONFIDENCE_LEVEL) -> float:
    """The factor the covariance is widened by for deviations estimated from ``dof``
    residuals: ``d F(d, dof) / chi2(d)`` at ``level``, so that the ``chi2(d)`` region of the
    widened covariance is the region the estimated deviations call for (1 as ``dof`` grows)."""
    if not dof > 0:
        return float("inf")
    if not np.isfinite(dof):
        return 1.0
    return float(dimension * f_dist.ppf(level, dimension, dof) / chi2.ppf(level, dimension))


def jitter_share(model: Model, fit: Fit, weights) -> float:
    """How much of the mount's covariance the jitter makes: ``1 - tr(C^-1 C_px) / 6`` with
    ``C_px`` the covariance the pixel noise alone would give [dimensionless, 0 to 1]."""
    if model.M is not None or fit.jitters is None:
        return 0.0
    alone = np.array([fit.sigmas[0], 0.0])
    H = np.einsum(
        "n,nij->ij", np.asarray(weights, float), sample_terms(model, fit.fitted, alone)[0]
    )
    C_px = np.linalg.inv(H)[:6, :6]
    share = 1.0 - float(np.trace(np.linalg.solve(fit.covariance[:6, :6], C_px))) / 6.0
    return min(max(share, 0.0), 1.0)


def deviations(model: Model, sigmas: np.ndarray) -> np.ndarray:
    """The deviations as standard deviations: poses ``(rotation rad, translation m)``;
    pixels ``(pixel px, joint-noise scale)``."""
    return np.asarray(sigmas, float)


def sample_scores(model: Model, fitted: tuple, sigmas: np.ndarray) -> np.ndarray:
    """Per sample, its residual in its own noise [dimensionless]: poses
    ``sqrt(r^T S^-1 r / len(r))``; pixels the larger of its camera-pose offset's
    ``sqrt(t_i / 6)`` (the whitened offset, so a sample whose pixels all moved stands out
    however many it has) and the RMS of what the offset leaves, over ``sigma_px``."""
    size = sizes(model, fitted)
    if model.M is not None:
        c = sample_terms(model, fitted, sigmas)[2]
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.where(size > 0, np.sqrt(np.maximum(c, 0.0) / np.maximum(size, 1)), np.inf)
    s2, q2 = sigmas[0] ** 2, sigmas[1] ** 2
    left, proj = _split(fitted)
    t = proj / s2 if fitted[3] is None else _jitter_statistic(fitted, proj, s2)(q2)
    rest = (left**2).sum(axis=1) / (s2 * np.maximum(size - 6, 1))
    score = np.sqrt(np.maximum(np.maximum(t / 6.0, rest), 0.0))
    return np.where(size > 0, score, np.inf)
