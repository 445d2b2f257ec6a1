"""``kinechain resolve`` and ``project``: detections into the robot's frames, and back.

``resolve`` maps detections given in a sensor frame (points in ``--unit``, or pixels with
depth) into ``--target`` (default: the robot's base frame), with the round-trip error
and, given noise, the 1-sigma of each point. ``project`` maps points given in a frame of
the robot (default: the base frame) to the pixels where a camera sensor sees them.
"""

from __future__ import annotations

import argparse
import math
import warnings
from typing import Any

import numpy as np

from kinechain.cli.args import finite, sigma, unit, vector
from kinechain.cli.bounds import EXIT_FAILED, EXIT_OK
from kinechain.cli.errors import cli_message, within_limits_only
from kinechain.cli.help import add_flag, add_json, add_robot_command
from kinechain.cli.joints import (
    add_joint_args,
    check_limits,
    configuration,
    configuration_lines,
    joint_values,
    load_robot,
)
from kinechain.cli.output import print_json, say
from kinechain.cli.sensors import add_sensor_args, sensor_for_call, user_names
from kinechain.errors import ConfigurationError, KinechainWarning
from kinechain.sensing.noise import Noise
from kinechain.sensing.project import project
from kinechain.sensing.resolve import Pixels, resolve

__all__ = ["add_sensing_commands", "cmd_project", "cmd_resolve"]


def _check_detections(args: argparse.Namespace) -> None:
    """The detection flags fit together (checked before any sensor is attached)."""
    if bool(args.point) == bool(args.pixel):
        raise ConfigurationError(
            "resolve takes detections as --point X,Y,Z or as --pixel U,V with --depth D "
            "(each repeatable), not both and not neither"
        )
    if args.point and (args.depth_sigma is not None or args.pixel_sigma is not None):
        raise ConfigurationError("--depth-sigma and --pixel-sigma go with --pixel detections")
    if args.point and args.depth:
        raise ConfigurationError("--depth goes with --pixel; a --point carries its own z")


def _joint_sigma(robot: Any, args: argparse.Namespace) -> float | dict[str, float]:
    """``--joint-sigma`` in the joints' units: with ``--degrees`` it is given in degrees, like
    the joint values, and converted for revolute and continuous joints; a prismatic joint's
    sigma stays in metres, so the value is per joint then."""
    sigma = args.joint_sigma
    if not getattr(args, "degrees", False):
        return sigma
    kinds = {name: robot.joints[name].type for name in robot.joint_names}
    if all(k != "prismatic" for k in kinds.values()):
        return math.radians(sigma)
    raise ConfigurationError(
        f"--joint-sigma with --degrees: {robot.name} has prismatic joints "
        f"({', '.join(n for n, k in kinds.items() if k == 'prismatic')}) whose sigma is in "
        "metres; give --joint-sigma in rad and m without --degrees"
    )


def _resolve_kwargs(robot: Any, args: argparse.Namespace, sensor: str) -> dict[str, Any]:
    kwargs: dict[str, Any] = {
        "sensor": sensor,
        "target": args.target,
        "unit": args.unit,
        "allow_untrusted": args.allow_untrusted,
    }
    noise: dict[str, Any] = {}
    if args.joint_sigma is not None:
        noise["joint_sigma"] = _joint_sigma(robot, args)
    if args.pixel and (args.depth_sigma is not None or args.pixel_sigma is not None):
        noise["depth_sigma"] = args.depth_sigma or 0.0
        noise["pixel_sigma"] = args.pixel_sigma or 0.0
    if noise:
        kwargs["noise"] = Noise(**noise)
    return kwargs


def _resolve(robot: Any, args: argparse.Namespace, joints: dict) -> Any:
    _check_detections(args)
    if args.target is not None:
        robot.layout.index(args.target)  # FrameNotFoundError, before a sensor is attached
    kwargs = _resolve_kwargs(robot, args, sensor_for_call(robot, args))
    state = robot.at(joints, check_limits=check_limits(args))
    if args.point:
        return resolve(state, np.array(args.point, dtype=float), **kwargs)
    uv = np.array(args.pixel, dtype=float)
    depths = list(args.depth or ())
    if len(depths) not in (1, len(uv)):
        raise ConfigurationError(
            f"give one --depth for every --pixel, or one for all: got {len(uv)} "
            f"pixel(s) and {len(depths)} depth(s)"
        )
    depth = np.array(depths) if len(depths) == len(uv) else depths[0]
    return resolve(state, Pixels(uv, depth), **kwargs)


def _resolve_json(robot: Any, res: Any, joints: dict, args: argparse.Namespace) -> dict:
    eps = res.round_trip_error
    cov = None if res.covariance is None else np.reshape(res.covariance, (-1, 3, 3))
    return {
        "robot": robot.name,
        "base_frame": robot.base_frame,
        "sensor": args.sensor,
        "target": res.frame,
        "unit": "m",
        "input_unit": args.unit,
        **configuration(robot, joints, args),
        "points": np.atleast_2d(res.points).tolist(),
        "round_trip_error": eps if math.isfinite(eps) else None,
        "trusted": res.trusted,
        "warnings": [user_names(cli_message(w, "resolve"), args) for w in res.warnings],
        **({"covariance": cov.tolist()} if cov is not None else {}),
    }


def _resolve_text(robot: Any, res: Any, joints: dict, args: argparse.Namespace) -> None:
    from kinechain.constants import ROUND_TRIP_TOLERANCE_M

    rows = np.atleast_2d(res.points).tolist()
    where = "the base frame " if res.frame == robot.base_frame else "frame "
    print(f"{robot.name}: {len(rows)} detection(s) from {args.sensor} in {where}{res.frame} [m]")
    for line in configuration_lines(robot, joints, args):
        print(line)
    for i, (x, y, z) in enumerate(rows):
        print(f"  [{i}] ({x:+.6f}, {y:+.6f}, {z:+.6f})")
    if res.covariance is not None:
        cov = np.reshape(res.covariance, (-1, 3, 3))
        sig = np.sqrt(np.diagonal(cov, axis1=1, axis2=2))
        for i, (sx, sy, sz) in enumerate(sig):
            print(f"  [{i}] 1-sigma ({sx:.6f}, {sy:.6f}, {sz:.6f}) m")
    eps = res.round_trip_error
    verdict = "trusted" if res.trusted else "NOT trusted"
    print(f"round-trip error {eps:.3e} m: {verdict} (tolerance {ROUND_TRIP_TOLERANCE_M:g} m)")


def cmd_resolve(args: argparse.Namespace) -> int:
    """``kinechain resolve``: exit 0, or 1 for an untrusted result with ``--allow-untrusted``."""
    robot = load_robot(args.robot, args)
    joints = joint_values(robot, args)
    with warnings.catch_warnings():
        # the library issues res.warnings through Python's warnings too: printed once, below
        warnings.simplefilter("ignore", KinechainWarning)
        res = _resolve(robot, args, joints)
    for warning in res.warnings:
        say(f"warning: {user_names(cli_message(warning, 'resolve'), args)}")
    if args.json:
        print_json(_resolve_json(robot, res, joints, args))
    else:
        _resolve_text(robot, res, joints, args)
    return EXIT_OK if res.trusted else EXIT_FAILED


def _pixel_text(uv: list[float], visible: bool, in_front: bool) -> str:
    if not in_front:
        return "not visible: behind the camera or outside its lens's field"
    where = "" if visible else "  (outside the image)"
    return f"({uv[0]:.6f}, {uv[1]:.6f}){where}"


def cmd_project(args: argparse.Namespace) -> int:
    """``kinechain project``: where points of a frame appear in a camera sensor's image."""
    if args.no_check_limits:
        raise ConfigurationError(
            "--no-check-limits:" + within_limits_only("project").replace(" (", " ").rstrip(")")
        )
    args.limits_flag = False
    robot = load_robot(args.robot, args)
    joints = joint_values(robot, args)
    sensor = sensor_for_call(robot, args)
    frame = args.frame or robot.base_frame
    p = project(robot.at(joints), np.array(args.point, dtype=float), sensor=sensor, frame=frame)
    uv = np.atleast_2d(p.pixels).tolist()
    visible = np.atleast_1d(p.visible).tolist()
    front = np.atleast_1d(p.in_front).tolist()
    if args.json:
        print_json(
            {
                "robot": robot.name,
                "base_frame": robot.base_frame,
                "sensor": args.sensor,
                "frame": frame,
                "unit": "px",
                **configuration(robot, joints, args),
                "pixels": [r if f else None for r, f in zip(uv, front)],
                "visible": visible,
                "in_front": front,
            }
        )
        return EXIT_OK
    where = "the base frame " if frame == robot.base_frame else "frame "
    print(
        f"{robot.name}: {len(uv)} point(s) of {where}{frame} [m] in the image of {args.sensor} [px]"
    )
    for line in configuration_lines(robot, joints, args):
        print(line)
    for i, (r, v, f) in enumerate(zip(uv, visible, front)):
        print(f"  [{i}] {_pixel_text(r, v, f)}")
    return EXIT_OK


def _add_detections(p: argparse.ArgumentParser) -> None:
    for flag, kind, metavar, text in (
        ("--point", vector(3, "X,Y,Z"), "X,Y,Z", "a detection in the sensor frame, in --unit; repeatable"),
        ("--pixel", vector(2, "U,V"), "U,V", "a pixel detection [px] of a camera sensor (needs --depth); repeatable"),
        ("--depth", finite, "D", "depth along the optical axis, in --unit: one per --pixel, or one for all"),
    ):  # fmt: skip
        p.add_argument(flag, action="append", type=kind, metavar=metavar, help=text)
    p.add_argument("--unit", type=unit, default="m", help="unit of --point / --depth: m, cm or mm")


def _add_noise(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--joint-sigma", type=sigma, metavar="S", help="joint noise, one sigma [rad or m]"
    )
    p.add_argument(
        "--depth-sigma", type=sigma, metavar="S", help="depth noise, one sigma, in --unit"
    )
    p.add_argument("--pixel-sigma", type=sigma, metavar="S", help="pixel noise, one sigma [px]")


def _add_resolve(sub: Any, common: argparse.ArgumentParser) -> None:
    p = add_robot_command(
        sub, "resolve", "sensor detections (points or pixels with depth) in a target frame", common
    )
    add_sensor_args(p)
    _add_detections(p)
    p.add_argument(
        "--target",
        help="frame to resolve into (default: the robot's base frame, which `kinechain robots` "
        "lists: 'world' for ur5_camera, not its link 'base')",
    )
    add_joint_args(p)
    add_flag(p, "--allow-untrusted", "print an untrusted result (exit 1) instead of failing")
    _add_noise(p)
    add_json(p, "the points, with the covariance when noise is given")
    p.set_defaults(func=cmd_resolve)


def _add_project(sub: Any, common: argparse.ArgumentParser) -> None:
    p = add_robot_command(
        sub, "project", "where points appear in a camera sensor's image (pixels)", common
    )
    add_sensor_args(p)
    p.add_argument(
        "--point",
        action="append",
        required=True,
        type=vector(3, "X,Y,Z"),
        metavar="X,Y,Z",
        help="a point in --frame [m]; repeatable",
    )
    p.add_argument(
        "--frame", metavar="F", help="the frame the points are given in (default: the base frame)"
    )
    add_joint_args(p)
    add_json(p, "the pixels and visibility")
    p.set_defaults(func=cmd_project)


def add_sensing_commands(sub: Any, common: argparse.ArgumentParser) -> None:
    """Register ``resolve`` and ``project``."""
    _add_resolve(sub, common)
    _add_project(sub, common)
