"""Which way a camera looks: the optical-frame convention of camera sensors.

Pixels and intrinsics are meaningful only in a camera's *optical* frame: z forward (the
optical axis), x right, y down (OpenCV; ROS REP-103's ``*_optical_frame``). ROS *body*
frames, every link of a URDF among them (``camera_link``, ``camera_color_frame``, ...),
are x forward, y left, z up. A camera attached with a body frame's axes would read every
pixel along the wrong axis, and no round trip can see that: it is a rigid transform.

So the convention is part of a camera sensor (``Sensor.convention``). A camera's frame is
known to be optical when:

1. the caller says so: ``convention="optical"`` (``T_parent_sensor`` places the optical
   frame), or ``convention="body"`` (``T_parent_sensor`` places the camera's body frame and
   kinechain appends :data:`R_BODY_OPTICAL`, so the sensor frame is its optical frame);
2. its name says so: it ends in ``_optical_frame`` or ``_optical`` (REP-103);
3. it has its parent's axes (no rotation of its own) and the parent's name says optical,
   or it is rotated from a body-named parent by exactly :data:`R_BODY_OPTICAL`;
4. it was declared in the registry's ``robots/sensors.json`` (whose cameras are optical).

A camera frame known to be a *body* frame is refused: a name ending in ``_link`` or
``_frame`` (not ``_optical_frame``), or no rotation of its own on a parent so named. A
frame that says neither (``"cam"`` on ``panda_hand``, rotated by the caller's mount) is
taken as optical, the contract of ``attach_sensor``, with a
:class:`~kinechain.errors.KinechainWarning` asking for ``convention=`` to state it.
"""

from __future__ import annotations

import numpy as np

from kinechain.errors import SensorError
from kinechain.transform import Transform

__all__ = [
    "R_BODY_OPTICAL",
    "CONVENTIONS",
    "OPTICAL_SUFFIXES",
    "BODY_SUFFIXES",
    "SAME_AXES_TOLERANCE",
    "name_convention",
    "frame_convention",
    "camera_convention",
    "body_to_optical",
]

#: ``R_body_optical``: the rotation taking a camera's optical-frame coordinates (z forward,
#: x right, y down) to its ROS body frame's (x forward, y left, z up), ``p_body =
#: R_BODY_OPTICAL @ p_optical``: optical z is body x, optical x is body -y, optical y is
#: body -z; rpy (-pi/2, 0, -pi/2). ``T_parent_optical = T_parent_body @ [R_BODY_OPTICAL | 0]``.
R_BODY_OPTICAL = np.array([[0.0, 0.0, 1.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0]])
R_BODY_OPTICAL.flags.writeable = False

#: Largest ``||R - R_expected||_F`` of a sensor frame taken to have its parent's axes (or to
#: be rotated by exactly R_BODY_OPTICAL) [dimensionless]: float64 rounding of an rpy.
SAME_AXES_TOLERANCE = 1e-9
#: What ``convention=`` takes: what ``T_parent_sensor`` of a camera places.
CONVENTIONS = ("optical", "body")
#: Frame-name endings of optical frames (REP-103), compared in lower case.
OPTICAL_SUFFIXES = ("_optical_frame", "_optical")
#: Frame-name endings of ROS body frames (REP-103/105 links and frames), lower case.
BODY_SUFFIXES = ("_link", "_frame")


def name_convention(name: str) -> str | None:
    """``"optical"`` or ``"body"`` when the frame's name says which, else None."""
    lowered = name.lower()
    if lowered.endswith(OPTICAL_SUFFIXES):
        return "optical"
    if lowered.endswith(BODY_SUFFIXES):
        return "body"
    return None


def _is(R: np.ndarray, expected: np.ndarray) -> bool:
    return bool(np.linalg.norm(R - expected) <= SAME_AXES_TOLERANCE)


def frame_convention(name: str, parent: str, T_parent_sensor: Transform) -> str | None:
    """The convention of a sensor frame ``name`` placed on ``parent``, as far as the names
    and the rotation tell (rules 2 and 3 of the module docstring, and the body refusals);
    None when they say nothing."""
    own = name_convention(name)
    if own is not None:
        return own
    R = np.asarray(T_parent_sensor.matrix)[:3, :3]
    outer = name_convention(parent)
    if outer is not None and _is(R, np.eye(3)):
        return outer  # the sensor frame has its parent's axes
    if outer == "body" and _is(R, R_BODY_OPTICAL):
        return "optical"
    return None


def body_to_optical(T_parent_body: Transform) -> Transform:
    """``T_parent_body @ [R_BODY_OPTICAL | 0]``, labelled as the input: the optical frame
    of a camera whose body frame ``T_parent_body`` places."""
    M = np.eye(4)
    M[:3, :3] = R_BODY_OPTICAL
    out = np.asarray(T_parent_body.matrix) @ M
    T = T_parent_body
    return Transform.from_rigid(out, T.to_frame, T.from_frame, T.unit)


def _refusal(name: str, parent: str) -> SensorError:
    because = (
        f'its name "{name}" is a ROS body frame\'s'
        if name_convention(name) == "body"
        else f'it has the axes of "{parent}" (no rotation of its own), a ROS body frame by its name'
    )
    return SensorError(
        f'camera sensor "{name}" on "{parent}": pixels are only meaningful in an optical '
        "frame (z forward, x right, y down; REP-103 *_optical_frame), and this frame looks "
        f"like a body frame (x forward, y left, z up): {because}, so every pixel would be "
        'read along the wrong axis. Pass convention="body" if T_parent_sensor places the '
        "camera's body frame (kinechain appends R_BODY_OPTICAL, the rotation from the optical "
        'frame to the body frame), or convention="optical" if it is an optical frame after all'
    )


def camera_convention(
    name: str, parent: str, T: Transform, convention: str | None, camera: bool
) -> tuple[Transform, str | None, tuple[str, ...]]:
    """``(T_parent_sensor, convention, warnings)`` of a sensor about to be attached.

    ``convention="body"`` appends :data:`R_BODY_OPTICAL` and records ``"optical"``; without
    ``convention`` a camera (``camera=True``) is refused when its frame is a body frame
    (:func:`frame_convention`), recorded optical when its name says so, and otherwise taken
    as optical with one warning. A sensor without intrinsics records what it was told.

    Raises:
        SensorError: ``convention`` not None, "optical" or "body"; a camera on a body frame.
    """
    if convention is not None and convention not in CONVENTIONS:
        raise SensorError(
            f'sensor "{name}": convention = {convention!r:.40} must be "optical" (T_parent_sensor '
            'places the camera\'s optical frame), "body" (its ROS body frame) or None'
        )
    if convention == "body":
        return body_to_optical(T), "optical", ()
    if convention == "optical" or not camera:
        return T, convention, ()
    inferred = frame_convention(name, parent, T)
    if inferred == "body":
        raise _refusal(name, parent)
    if inferred == "optical":
        return T, "optical", ()
    warning = (
        f'camera sensor "{name}" on "{parent}" is taken as an optical frame (z forward, x '
        "right, y down), as T_parent_sensor places it, but neither its name nor its parent's "
        'says so; pass convention="optical" to state it, or convention="body" if '
        "T_parent_sensor places the camera's body frame (x forward)"
    )
    return T, None, (warning,)
