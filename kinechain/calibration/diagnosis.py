"""``kinechain.diagnose_detections``: do a static object's detection errors follow a stale
transform lookup or a drifted calibration?

Given detections of an object that did not move, the stamps they were taken at and the
stamps the system looked the sensor's transform up at (a "latest" lookup lags by the gap),
the points the system resolved are ``w_i = T_target_sensor(lookup_i) p_i``. Four linear
models of them are fitted, each with the object's position ``o`` (or the known one):

- ``"consistent"``: ``w_i = o``: nothing but noise;
- ``"stale_lookup"``: ``w_i = o + k d_i``, ``d_i = (T(lookup_i) - T(stamp_i)) p_i`` the
  displacement the gap causes while the robot moves (motion times gap; ``k = 1``: the
  whole gap);
- ``"drifted_calibration"``: ``w_i = o - R_i (b + omega x p_i)``: the sensor's mount off by
  ``(omega, b)`` in the sensor frame, an offset constant on the sensor (``R_i`` the
  sensor's rotation used);
- ``"both"``.

The verdict is the model of smallest Bayesian information criterion
(``3N log(RSS / 3N) + k log(3N)``), unless a simpler model it contains comes within
:data:`BIC_MARGIN` of it; every model's fit is kept as the evidence.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any

import numpy as np

from kinechain.calibration.lie import hat
from kinechain.camera.arrays import readonly
from kinechain.errors import CalibrationError, ShapeError

__all__ = ["MODELS", "ModelFit", "DetectionDiagnosis", "diagnose_detections", "NOISE_FLOOR_M"]

#: The models, in the order of their number of parameters.
MODELS = ("consistent", "stale_lookup", "drifted_calibration", "both")

#: The residual floor of the information criterion [m]: fits closer than this are equal.
NOISE_FLOOR_M = 1e-9

#: Relative singular value below which a model's column counts for nothing (a gap of zero
#: makes the stale model's column vanish) [dimensionless].
RANK_TOLERANCE = 1e-6

#: How much smaller a model's BIC must be than that of a simpler model it contains to be
#: the verdict (Kass and Raftery's "strong evidence") [dimensionless].
BIC_MARGIN = 6.0

#: Fewest detections a diagnosis takes (the "both" model has 10 parameters).
MIN_DETECTIONS = 6


@dataclass(frozen=True)
class ModelFit:
    """One model's fit: its parameters by name (``o`` [m], ``k`` [dimensionless], ``b`` [m],
    ``omega`` [rad]), ``rms_m`` (the RMS residual [m]), ``bic`` and ``parameters`` (the
    fitted count)."""

    name: str
    values: MappingProxyType
    rms_m: float
    bic: float
    parameters: int


@dataclass(frozen=True, eq=False)
class DetectionDiagnosis:
    """The verdict of :func:`diagnose_detections` (immutable).

    Attributes:
        verdict: one of :data:`MODELS`.
        fits: every model's :class:`ModelFit` by name (the evidence).
        errors: (N, 3) the resolved points less the object's position of the verdict's
            fit [m] (the known position when given).
        motion: (N, 3) ``d_i``, the displacement each lookup's gap causes [m].
        gaps: (N,) lookup stamp minus detection stamp [s].
        explanation: one line saying why.
    """

    verdict: str
    fits: MappingProxyType
    errors: np.ndarray
    motion: np.ndarray
    gaps: np.ndarray
    explanation: str


def diagnose_detections(
    buffer: Any,
    points: Any,
    *,
    sensor: str,
    stamps: Any,
    lookup_stamps: Any,
    target: str | None = None,
    reference: Any = None,
) -> DetectionDiagnosis:
    """Stale lookup or drifted calibration? (see the module docstring).

    Args:
        buffer: the :class:`~kinechain.sensing.timebuffer.StateBuffer` of the robot's states.
        points: (N, 3) the static object's detections in the sensor frame [m].
        sensor: the sensor (a frame of ``buffer.robot``).
        stamps: (N,) the detections' stamps [s].
        lookup_stamps: (N,) the stamps the system looked the transform up at [s] (a scalar
            gap is not enough: give each lookup's stamp).
        target: the frame the object is static in (default: the buffer's outer frame, else
            the robot's base frame).
        reference: the object's known position in ``target`` (3,) [m], else fitted.

    Raises:
        ShapeError: points, stamps or lookup stamps of the wrong shape. CalibrationError:
        fewer than 6 detections. ExtrapolationError: a stamp outside the buffer.
    """
    P = np.array(points, dtype=float)
    if P.ndim != 2 or P.shape[1] != 3 or not np.isfinite(P).all():
        raise ShapeError(f"points must be finite, shape (N, 3) [m], got shape {P.shape}")
    n = len(P)
    t = np.array(stamps, dtype=float).reshape(-1)
    lk = np.array(lookup_stamps, dtype=float).reshape(-1)
    if t.shape != (n,) or lk.shape != (n,):
        raise ShapeError(
            f"stamps and lookup_stamps must have shape ({n},), one per point, got "
            f"{t.shape} and {lk.shape}"
        )
    if n < MIN_DETECTIONS:
        raise CalibrationError(
            f"diagnose_detections needs at least {MIN_DETECTIONS} detections of the static "
            f"object, got {n}; record it over a longer motion"
        )
    target = target or buffer.outer_frame or buffer.robot.base_frame
    T_used = _chain(buffer, lk, target, sensor)
    T_true = _chain(buffer, t, target, sensor)
    w = np.einsum("nij,nj->ni", T_used[:, :3, :3], P) + T_used[:, :3, 3]
    v = np.einsum("nij,nj->ni", T_true[:, :3, :3], P) + T_true[:, :3, 3]
    d = w - v
    ref = None if reference is None else np.array(reference, dtype=float).reshape(3)
    R = T_used[:, :3, :3]
    fits = {name: _fit(name, w, d, R, P, ref) for name in MODELS}
    verdict = _verdict(fits)
    o = np.asarray(fits[verdict].values["o"])
    return DetectionDiagnosis(
        verdict, MappingProxyType(fits), readonly(w - o), readonly(d), readonly(lk - t),
        _explain(verdict, fits),
    )  # fmt: skip


def _verdict(fits: dict[str, ModelFit]) -> str:
    """The model of smallest BIC, unless a simpler one it contains comes within
    ``BIC_MARGIN``: a parameter must earn its place."""
    best = min(MODELS, key=lambda m: fits[m].bic)
    simpler = {"both": ("stale_lookup", "drifted_calibration"), "stale_lookup": ("consistent",),
               "drifted_calibration": ("consistent",), "consistent": ()}  # fmt: skip
    while True:
        close = [m for m in simpler[best] if fits[m].bic <= fits[best].bic + BIC_MARGIN]
        if not close:
            return best
        best = min(close, key=lambda m: fits[m].bic)


def _chain(buffer: Any, stamps: np.ndarray, target: str, sensor: str) -> np.ndarray:
    Ms, index, _ = buffer.at(stamps).chain(target, sensor)
    return np.asarray(Ms)[index]


def _fit(
    name: str, w: np.ndarray, d: np.ndarray, R: np.ndarray, P: np.ndarray, ref: Any
) -> ModelFit:
    """Linear least squares of one model; columns: o (unless known), k, b, omega."""
    n = len(w)
    cols: list[tuple[str, np.ndarray]] = []
    if ref is None:
        cols.append(("o", np.tile(np.eye(3), (n, 1))))
    if name in ("stale_lookup", "both"):
        cols.append(("k", d.reshape(-1, 1)))
    if name in ("drifted_calibration", "both"):
        cols.append(("b", -R.reshape(-1, 3)))
        cols.append(("omega", (R @ hat(P)).reshape(-1, 3)))
    y = (w - (0.0 if ref is None else ref)).reshape(-1)
    values: dict[str, Any] = {} if ref is None else {"o": tuple(ref.tolist())}
    if cols:
        A = np.hstack([c for _, c in cols])
        scale = np.maximum(np.abs(A).max(axis=0), 1e-300)
        x, _, rank, _ = np.linalg.lstsq(A / scale, y, rcond=RANK_TOLERANCE)
        x = x / scale
        r = y - A @ x
        k = 0
        for label, c in cols:
            part = x[k : k + c.shape[1]]
            values[label] = float(part[0]) if len(part) == 1 else tuple(part.tolist())
            k += c.shape[1]
    else:
        r, rank = y, 0
    m = len(y)
    rss = max(float(r @ r), m * NOISE_FLOOR_M**2)
    bic = m * math.log(rss / m) + rank * math.log(m)
    return ModelFit(name, MappingProxyType(values), math.sqrt(float(r @ r) / m), bic, int(rank))


def _explain(verdict: str, fits: dict[str, ModelFit]) -> str:
    f = fits[verdict]
    base = fits["consistent"].rms_m
    if verdict == "consistent":
        return f"the detections stay put ({1e3 * base:.2f} mm RMS): neither a stale lookup nor a drift shows"
    if verdict == "stale_lookup":
        return (
            f"the errors follow motion x gap (k = {f.values['k']:.2f} of each lookup's gap): "
            f"{1e3 * base:.2f} mm RMS -> {1e3 * f.rms_m:.2f} mm once the gap is modelled; "
            f"a drifted mount leaves {1e3 * fits['drifted_calibration'].rms_m:.2f} mm: resolve "
            "each detection at its own stamp (StateBuffer.at(stamp)), do not recalibrate"
        )
    if verdict == "drifted_calibration":
        b = np.asarray(f.values["b"])
        return (
            f"the errors stay a constant offset on the sensor ({1e3 * np.linalg.norm(b):.2f} mm "
            f"mount translation): {1e3 * base:.2f} mm RMS -> {1e3 * f.rms_m:.2f} mm with the "
            f"offset; the gap explains only {1e3 * fits['stale_lookup'].rms_m:.2f} mm: "
            "recalibrate the mount (calibrate_hand_eye)"
        )
    return (
        f"both show: {1e3 * base:.2f} mm RMS -> {1e3 * f.rms_m:.2f} mm with a gap (k = "
        f"{f.values['k']:.2f}) and a mount offset; fix the lookup first, then recalibrate"
    )
