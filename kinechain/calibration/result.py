"""The result of a hand-eye calibration: :class:`HandEyeCalibration`, with its covariance,
per-sample residuals, and its ways out (a ``Sensor`` record ``robot.attach_sensor`` takes, a
URDF ``<joint>`` snippet, JSON)."""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from kinechain.camera.arrays import readonly
from kinechain.camera.sensor import Sensor
from kinechain.errors import CalibrationError
from kinechain.transform import Transform

__all__ = ["HandEyeCalibration", "COVARIANCE_PARAMETERS", "JSON_FORMAT"]

#: What the covariance's rows are: the right perturbation of ``transform``,
#: ``T_true = T (R Exp(omega), t + R v)``, both in the camera frame.
COVARIANCE_PARAMETERS = ("omega_x", "omega_y", "omega_z", "v_x", "v_y", "v_z")

#: The ``format`` entry of :meth:`HandEyeCalibration.to_json`'s document.
JSON_FORMAT = "kinechain.hand_eye/1"


@dataclass(frozen=True, eq=False)
class HandEyeCalibration:
    """A hand-eye calibration (immutable; arrays read-only).

    Attributes:
        setup: ``"eye_in_hand"`` or ``"eye_to_hand"``.
        transform: the camera's mount: ``T_<link>_<camera>`` (eye-in-hand) or
            ``T_<base>_<camera>`` (eye-to-hand) [m]; the camera frame is its optical frame.
        target: the target's pose estimated with it: ``T_<base>_<target>`` (eye-in-hand) or
            ``T_<link>_<target>`` (eye-to-hand) [m].
        covariance: (6, 6) of ``transform``, parameters :data:`COVARIANCE_PARAMETERS`:
            rotation vector [rad] then translation [m] of the right perturbation
            ``T_true = T (Exp(omega), v)``, in the camera frame.
        joint_covariance: (12, 12) of the mount's and the target's perturbations together
            (the target's: in the target frame), as the refinement fitted them.
        residuals: (N, 2) per sample: pose samples ``[rotation rad, translation m]`` of the
            measured against the predicted ``T_camera_target``; pixel samples ``[RMS px,
            largest px]`` of the reprojection error (``residual_kind`` says which).
        residual_kind: ``"pose"`` or ``"pixels"``.
        outliers: (N,) True for a sample flagged and left out of the final fit.
        sigmas: the measurement deviations: ``(rotation rad, translation m)`` for poses,
            estimated from the inliers; for pixels ``(pixel px, joint)``, the per-pixel
            deviation (estimated) and the joint readings' deviation [rad or m] (estimated
            or given, see ``joint_noise_estimated``; the RMS of ``joint_sigmas``): each
            sample's pixels move together by its joint Jacobian times that noise.
        joint_sigmas: pixels: (dof,) each joint reading's deviation [rad or m] the
            covariance was computed with, ``robot.joint_names`` order; poses: None.
        joint_noise_estimated: True when ``joint_sigmas`` were estimated from the samples
            (``CalibrationOptions(joint_noise=None)``), False when given (or for poses).
        round_trip_error: epsilon [m]: the worst ``|T^-1 (T p) - p|`` of the calibrated
            chain over the target's points at every sample.
        start: the start taken: a closed form's name (on all samples) or ``"consensus"``
            (the closed form of the subset of samples that explains most of them); axis_ratio: the motions' spread (see
            :mod:`kinechain.calibration.motion`); warnings: what was warned.
    """

    setup: str
    transform: Transform
    target: Transform
    covariance: np.ndarray
    joint_covariance: np.ndarray
    residuals: np.ndarray
    residual_kind: str
    outliers: np.ndarray
    sigmas: tuple[float, ...]
    joint_sigmas: np.ndarray | None
    joint_noise_estimated: bool
    round_trip_error: float
    start: str
    axis_ratio: float
    warnings: tuple[str, ...] = ()

    @property
    def link(self) -> str:
        """The frame the camera is mounted on (the link, or the base for eye-to-hand)."""
        return self.transform.to_frame

    @property
    def camera(self) -> str:
        """The camera's frame name."""
        return self.transform.from_frame

    @property
    def sigma(self) -> np.ndarray:
        """1-sigma of the mount's perturbation (6,): [rad, rad, rad, m, m, m]."""
        return readonly(np.sqrt(np.diag(self.covariance)).copy())

    def noise(self) -> np.ndarray:
        """The refinement's deviations vector: ``(rotation rad, translation m)``, or
        ``(pixel px, 1)`` (the joint noise's scale on ``joint_sigmas``)."""
        if self.joint_sigmas is None:
            return np.array(self.sigmas)
        return np.array([self.sigmas[0], 1.0])

    def sensor(
        self, name: str | None = None, *, intrinsics: Any = None, max_range: float | None = None
    ) -> Sensor:
        """The camera as a :class:`~kinechain.camera.sensor.Sensor` record on its parent
        (``robot.attach_sensor(result.sensor("cam", intrinsics=K))``); the calibrated frame
        is the camera's optical frame."""
        name = self.camera if name is None else name
        T = Transform.from_matrix(np.asarray(self.transform), to_frame=self.link, from_frame=name)
        return Sensor(name, self.link, T, intrinsics, max_range, "optical")

    def to_urdf_joint(self, name: str | None = None) -> str:
        """A URDF fixed ``<joint>`` placing the camera's frame on its parent (a ``<link
        name="<camera>"/>`` element must come with it)."""
        xyz = " ".join(f"{v:.9g}" for v in self.transform.translation)
        rpy = " ".join(f"{v:.9g}" for v in self.transform.rpy())
        joint = name or f"{self.link}_to_{self.camera}"
        return (
            f'<joint name="{joint}" type="fixed">\n'
            f'  <parent link="{self.link}"/>\n'
            f'  <child link="{self.camera}"/>\n'
            f'  <origin xyz="{xyz}" rpy="{rpy}"/>\n'
            "</joint>"
        )

    def to_json(self) -> str:
        """The calibration as a JSON document (:meth:`from_json` reads it back, equal)."""
        doc = {
            "format": JSON_FORMAT,
            "setup": self.setup,
            "transform": _pose_doc(self.transform),
            "target": _pose_doc(self.target),
            "covariance_parameters": list(COVARIANCE_PARAMETERS),
            "covariance": self.covariance.tolist(),
            "joint_covariance": self.joint_covariance.tolist(),
            "residuals": self.residuals.tolist(),
            "residual_kind": self.residual_kind,
            "outliers": self.outliers.tolist(),
            "sigmas": list(self.sigmas),
            "joint_sigmas": None if self.joint_sigmas is None else self.joint_sigmas.tolist(),
            "joint_noise_estimated": self.joint_noise_estimated,
            "round_trip_error": self.round_trip_error,
            "start": self.start,
            "axis_ratio": self.axis_ratio,
            "warnings": list(self.warnings),
        }
        return json.dumps(doc, indent=1)

    @classmethod
    def from_json(cls, text: str) -> HandEyeCalibration:
        """A calibration from :meth:`to_json`'s document. Raises :class:`CalibrationError`."""
        try:
            doc = json.loads(text)
            if doc.get("format") != JSON_FORMAT:
                raise CalibrationError(
                    f"not a kinechain hand-eye calibration (format {doc.get('format')!r}, "
                    f'expected "{JSON_FORMAT}"); write it with HandEyeCalibration.to_json()'
                )
            return cls(
                doc["setup"], _pose(doc["transform"]), _pose(doc["target"]),
                _matrix(doc["covariance"], (6, 6)), _matrix(doc["joint_covariance"], (12, 12)),
                _matrix(doc["residuals"], (-1, 2)), doc["residual_kind"],
                readonly(np.array(doc["outliers"], bool)), tuple(map(float, doc["sigmas"])),
                None if doc["joint_sigmas"] is None else readonly(np.array(doc["joint_sigmas"], float)),
                bool(doc["joint_noise_estimated"]),
                float(doc["round_trip_error"]), str(doc["start"]), float(doc["axis_ratio"]),
                tuple(map(str, doc["warnings"])),
            )  # fmt: skip
        except (KeyError, TypeError, ValueError, AttributeError) as exc:
            if isinstance(exc, CalibrationError):
                raise
            raise CalibrationError(
                f"a hand-eye calibration document with a bad entry: {exc}"
            ) from None

    def __repr__(self) -> str:
        s = self.sigma
        rot = math.degrees(float(np.linalg.norm(s[:3])))
        return (
            f"HandEyeCalibration({self.setup}, {self.transform!r}, 1-sigma "
            f"{rot:.3f} deg / {1e3 * float(np.linalg.norm(s[3:])):.3f} mm, "
            f"{int(self.outliers.sum())} outliers of {len(self.outliers)})"
        )


def _pose_doc(T: Transform) -> dict[str, Any]:
    return {"to_frame": T.to_frame, "from_frame": T.from_frame, "matrix": np.asarray(T).tolist()}


def _pose(doc: dict[str, Any]) -> Transform:
    return Transform.from_matrix(
        np.array(doc["matrix"], float), to_frame=doc["to_frame"], from_frame=doc["from_frame"]
    )


def _matrix(rows: Any, shape: tuple[int, int]) -> np.ndarray:
    a = np.array(rows, float).reshape(shape)
    return readonly(a)
