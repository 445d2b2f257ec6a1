"""The grouped values of a resolve call: what is resolved (:class:`Request`), where the
robot's state comes from (:class:`StateSource`) and how noisy the inputs are
(:class:`Noise`). ``resolve``'s keywords build them; they may also be passed whole
(``noise=Noise(...)``, ``state=StateSource(...)``)."""

from __future__ import annotations

from dataclasses import dataclass, fields
from typing import Any

from kinechain.errors import ConfigurationError

__all__ = ["Noise", "StateSource", "Request", "grouped"]


@dataclass(frozen=True)
class Noise:
    """Noise of a resolve call's inputs, each None when absent (first order, independent).

    Attributes:
        joint_sigma: joint noise: one standard deviation for every joint [rad] or [m], a
            dict by joint name, or a full covariance over ``joint_names``.
        extrinsic_covariance: 6x6 covariance of the sensor's calibration on se(3): a
            *local* perturbation ``T_parent_sensor @ Exp(xi)``, ``xi`` translation first
            [m^2, rad^2].
        point_covariance: detection noise in the sensor frame, (3, 3) or (N, 3, 3), in the
            detections' unit squared.
        pixel_sigma: pixel noise [px] on u and v (``resolve_pixels``).
        depth_sigma: depth noise in the depth's unit (``resolve_pixels``).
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


@dataclass(frozen=True)
class StateSource:
    """Where the robot's state comes from: joint values (with an optional base pose), or a
    :class:`~kinechain.sensing.timebuffer.StateBuffer` interpolated at the detection stamp.

    Attributes:
        joints: joint values as ``Robot.values`` takes them; not with ``buffer``.
        base_pose: a Transform ``T_<outer>_<base_frame>`` placing the robot in an outer
            frame (or, for a floating base, ``T_<base_frame>_<root>``); not with ``buffer``.
        check_limits: check ``joints`` against the URDF limits.
        stamp: the detections' time [s], a scalar or one per point; needs ``buffer``.
        buffer: the StateBuffer of the robot.
    """

    joints: Any = None
    base_pose: Any = None
    check_limits: bool = True
    stamp: Any = None
    buffer: Any = None


@dataclass(frozen=True)
class Request:
    """What a resolve call resolves: the sensor, the target frame (None: the base frame),
    the detections' unit and declared frame, and whether an untrusted result is returned."""

    sensor: Any
    target: Any = None
    unit: Any = "m"
    frame: Any = None
    allow_untrusted: bool = False


def grouped(given: Any, built: Any, keyword: str) -> Any:
    """``given`` (a whole group passed by keyword) or ``built`` (from the single keywords).

    Raises:
        ConfigurationError: both, i.e. a single keyword that ``given`` already holds.
    """
    if given is None:
        return built
    if not isinstance(given, type(built)):
        raise ConfigurationError(
            f"{keyword}= must be a {type(built).__name__}(...), got {type(given).__name__}"
        )
    default = type(built)()
    clash = [
        f.name for f in fields(built) if getattr(built, f.name) is not getattr(default, f.name)
    ]
    if clash:
        raise ConfigurationError(
            f"pass {', '.join(c + '=' for c in clash)} either on their own or inside "
            f"{keyword}={type(built).__name__}(...), not both"
        )
    return given
