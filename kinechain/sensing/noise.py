"""The noise of a resolve call's inputs, one value: :class:`Noise`, passed as ``noise=``."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

__all__ = ["Noise"]


@dataclass(frozen=True)
class Noise:
    """Noise of a resolve call's inputs, each None when absent (first order, independent).

    Any of them makes ``Resolution.covariance`` the first-order covariance of each point
    (:mod:`kinechain.sensing.covariance`).

    Attributes:
        joint_sigma: joint noise: one standard deviation for every joint [rad] or [m], a
            dict by joint name, or a full covariance over ``joint_names``.
        extrinsic_covariance: 6x6 covariance of the sensor's calibration on se(3): a
            *local* perturbation ``T_parent_sensor @ Exp(xi)``, ``xi`` translation first
            [m^2, rad^2].
        point_covariance: detection noise in the sensor frame, (3, 3) or (N, 3, 3), in the
            detections' unit squared.
        pixel_sigma: pixel noise [px] on u and v (pixel detections).
        depth_sigma: depth noise in the depth's unit (pixel detections).
    """

    joint_sigma: Any = None
    extrinsic_covariance: Any = None
    point_covariance: Any = None
    pixel_sigma: Any = None
    depth_sigma: Any = None

    @property
    def for_points(self) -> bool:
        """Whether any noise of the chain or of the points is given."""
        return any(
            v is not None
            for v in (self.joint_sigma, self.extrinsic_covariance, self.point_covariance)
        )

    @property
    def for_pixels(self) -> bool:
        """Whether pixel or depth noise is given."""
        return self.pixel_sigma is not None or self.depth_sigma is not None
