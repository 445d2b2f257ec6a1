"""The sensor a CLI call resolves from: an attached sensor, any frame of the robot used as
one, or a sensor attached for this call (``--sensor-at LINK --sensor-xyz --sensor-rpy``),
optionally with the intrinsics of a ROS ``camera_info`` YAML file (``--camera-info``).

A Python user attaches sensors with ``robot.attach_sensor(...)``; the CLI attaches them
to the robot it loaded for this one call.

A camera needs an optical frame (z forward, x right, y down): ``--camera-info`` on a frame
of the robot (a URDF link, a ROS body frame: x forward) is refused unless the frame's name
ends in ``_optical_frame`` / ``_optical`` or ``--camera-convention body`` (the camera looks
along the frame's x axis: R_BODY_OPTICAL appended) or ``optical`` says which it is.
"""

from __future__ import annotations

import argparse
import re
import warnings
from typing import Any

import numpy as np

from kinechain.cli.args import input_file, vector
from kinechain.cli.errors import cli_message
from kinechain.cli.output import say
from kinechain.errors import ConfigurationError, KinechainWarning, SensorError

__all__ = ["add_sensor_args", "sensor_for_call", "user_names"]

#: Suffix of the twin sensor the CLI attaches for a frame or a --camera-info call.
TWIN_SUFFIX = "@cli"


def add_sensor_args(p: argparse.ArgumentParser, required: bool = True) -> None:
    """``--sensor`` and the options that attach one for this call."""
    p.add_argument(
        "--sensor",
        required=required,
        help="the sensor the detections come from: an attached sensor, any frame of the robot, "
        "or a new name with --sensor-at",
    )
    p.add_argument(
        "--sensor-at",
        metavar="LINK",
        help="attach --sensor to LINK for this call (with --sensor-xyz / --sensor-rpy)",
    )
    p.add_argument(
        "--sensor-xyz",
        type=vector(3, "X,Y,Z"),
        metavar="X,Y,Z",
        help="the attached sensor's origin in LINK [m] (default 0,0,0)",
    )
    p.add_argument(
        "--sensor-rpy",
        type=vector(3, "R,P,Y"),
        metavar="R,P,Y",
        help="the attached sensor's roll, pitch, yaw in LINK [rad], URDF convention "
        "(default 0,0,0)",
    )
    p.add_argument(
        "--camera-info",
        type=input_file,
        metavar="FILE.yaml",
        help="camera intrinsics (and distortion) for this call, from a ROS camera_info YAML file",
    )
    p.add_argument(
        "--camera-convention",
        choices=("optical", "body"),
        help="what --sensor's frame is, for --camera-info: 'optical' (z forward, x right, "
        "y down) or 'body' (ROS x forward, y left, z up: the camera looks along its x axis, "
        "R_BODY_OPTICAL appended); needed for a robot link not named *_optical_frame",
    )


def _intrinsics(args: argparse.Namespace) -> Any:
    if not getattr(args, "camera_info", None):
        return None
    from kinechain.camera.cameras import CameraIntrinsics

    return CameraIntrinsics.from_camera_info(args.camera_info)


def _attach(
    robot: Any, name: str, parent: str, M: np.ndarray, intrinsics: Any, how: tuple[Any, Any]
) -> str:
    """Attach the sensor; ``how`` is (its convention, the args): the library's warnings
    (a camera frame whose names say nothing) are printed in the CLI's words."""
    from kinechain.transform import Transform

    convention, args = how
    T = Transform(M[:3, :3], M[:3, 3], to_frame=parent, from_frame=name)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", KinechainWarning)
        robot.attach_sensor(name, parent, T, intrinsics=intrinsics, convention=convention)
    for w in caught:
        if issubclass(w.category, KinechainWarning):
            text = cli_message(str(w.message), getattr(args, "command", None))
            say(f"warning: {user_names(text, args)}")
        else:
            warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)
    return name


def _body_frame_refusal(robot: Any, name: str, what: str) -> SensorError:
    optical = [n for n, s in robot.sensors.items() if s.convention == "optical"]
    instead = f", or use the optical sensor --sensor {optical[0]}" if optical else ""
    return SensorError(
        f"--sensor {name} --camera-info: pixels are only meaningful in a camera's optical "
        "frame (z forward, x right, y down; REP-103 *_optical_frame), and "
        f"{name} is {what}, a ROS body frame (x forward, y left, z up) "
        "unless its name ends in _optical_frame: the camera would look along the wrong axis. "
        f"Pass --camera-convention body for a camera looking along {name}'s x axis "
        f"(R_BODY_OPTICAL appended), --camera-convention optical if {name} is an optical "
        f"frame{instead}"
    )


def _convention(robot: Any, args: argparse.Namespace, sensor: Any) -> str | None:
    """The convention of the twin that carries ``--camera-info`` for ``--sensor``."""
    from kinechain.camera.optical import frame_convention, name_convention

    flag = getattr(args, "camera_convention", None)
    if sensor is None:  # a frame of the robot, its URDF link's axes
        named = name_convention(args.sensor)
        if flag is None and named != "optical":
            raise _body_frame_refusal(robot, args.sensor, f"a frame of {robot.name}")
        if flag == "body" and named == "optical":
            raise SensorError(
                f"--camera-convention body: {args.sensor} of {robot.name} is an optical frame "
                "already (its name ends in _optical_frame or _optical); leave out --camera-convention"
            )
        return flag or "optical"
    known = sensor.convention or frame_convention(
        sensor.name, sensor.parent, sensor.T_parent_sensor
    )
    if known == "optical" and flag == "body":
        raise SensorError(
            f"--camera-convention body: sensor {args.sensor} of {robot.name} is an optical "
            "frame already (z forward); leave out --camera-convention"
        )
    if known == "body" and flag is None:
        raise _body_frame_refusal(robot, args.sensor, f"a sensor of {robot.name} named as")
    return flag or known  # None: the library takes it as optical, with a warning


def _twin_name(robot: Any, name: str, args: argparse.Namespace) -> str:
    """A free frame name for the twin of ``name``, recorded in ``args.sensor_aliases``
    so that every message shows the user's ``name`` instead (:func:`user_names`)."""
    twin = name + TWIN_SUFFIX
    while twin in robot.frame_names:
        twin += "_"
    args.sensor_aliases = {**getattr(args, "sensor_aliases", {}), twin: name}
    return twin


def user_names(text: str, args: Any) -> str:
    """``text`` with the name of a sensor the CLI attached for this call (``tool0@cli``)
    replaced by the name the user gave (``tool0``): the twin is never shown."""
    for twin, name in (getattr(args, "sensor_aliases", None) or {}).items():
        text = re.sub(rf"(?<![\w@]){re.escape(twin)}(?![\w@])", name.replace("\\", "\\\\"), text)
    return text


def _unknown(robot: Any, name: str) -> SensorError:
    return SensorError.for_name(
        name,
        robot.name,
        list(robot.sensors) + [f for f in robot.frame_names if f not in robot.sensors],
        kind="sensor frame",
        hint="give any frame of the robot as --sensor, or attach one for this call with "
        "--sensor NAME --sensor-at LINK --sensor-xyz X,Y,Z --sensor-rpy R,P,Y",
    )


def sensor_for_call(robot: Any, args: argparse.Namespace) -> str:
    """The name of the sensor to resolve from, attaching one for this call when needed.

    An attached sensor is used as is; with ``--camera-info``, or when ``--sensor`` names
    a frame that is not a sensor, a twin sensor ``<name>@cli`` is attached at the same
    place (identity offset from that frame) carrying the intrinsics; messages show it as
    ``<name>`` (:func:`user_names`).
    """
    name, intrinsics = args.sensor, _intrinsics(args)
    xyz, rpy = args.sensor_xyz, args.sensor_rpy
    flag = getattr(args, "camera_convention", None)
    if flag is not None and intrinsics is None:
        raise ConfigurationError(
            "--camera-convention says what frame --camera-info's camera is attached to; "
            "give it with --camera-info FILE.yaml"
        )
    if args.sensor_at is not None:
        from kinechain.transform import Transform

        T = Transform.from_xyz_rpy(
            xyz or (0.0, 0.0, 0.0), rpy or (0.0, 0.0, 0.0), to_frame=args.sensor_at, from_frame=name
        )
        M = np.asarray(T.matrix)
        return _attach(robot, name, args.sensor_at, M, intrinsics, (flag, args))
    if xyz is not None or rpy is not None:
        raise ConfigurationError("--sensor-xyz and --sensor-rpy go with --sensor-at LINK")
    sensor = robot.sensors.get(name)
    if sensor is not None and intrinsics is None:
        return name
    if sensor is not None:
        M = np.asarray(sensor.T_parent_sensor.matrix)
        how = (_convention(robot, args, sensor), args)
        return _attach(robot, _twin_name(robot, name, args), sensor.parent, M, intrinsics, how)
    if name in robot.frame_names:
        how = (None if intrinsics is None else _convention(robot, args, None), args)
        return _attach(robot, _twin_name(robot, name, args), name, np.eye(4), intrinsics, how)
    raise _unknown(robot, name)
