"""``kinechain snapshot``: a self-contained HTML page of the robot (opens offline)."""

from __future__ import annotations

import argparse
from typing import Any

import numpy as np

from kinechain.cli.args import directory, names, output_html, utf8, vector
from kinechain.cli.bounds import EXIT_OK
from kinechain.cli.errors import cli_message
from kinechain.cli.help import add_command, add_flag, add_json
from kinechain.cli.joints import add_joint_args, check_limits, joint_values, load_robot
from kinechain.cli.output import print_json, say
from kinechain.errors import ConfigurationError

__all__ = ["add_snapshot_command", "cmd_snapshot"]


def _points(state: Any, args: argparse.Namespace) -> Any:
    """The detections in the base frame [m] (``None`` without ``--point``) and the ghost;
    a resolution's warnings (a detection beyond the sensor's range) are printed here."""
    robot = state.robot
    from kinechain.sensing.resolve import resolve
    from kinechain.snapshots.ghost import wrong_order_ghost

    given = np.array(args.point or (), dtype=float).reshape(-1, 3)
    if args.ghost and not args.sensor:
        raise ConfigurationError("--ghost needs --sensor: the ghost composes the sensor's chain")
    if args.sensor and not len(given):
        raise ConfigurationError("--sensor needs at least one --point X,Y,Z (in the sensor frame)")
    points = ghost = None
    if args.sensor and args.sensor in robot.sensors:
        res = resolve(state, given, sensor=args.sensor)
        for warning in res.warnings:
            say(f"warning: {cli_message(warning, 'snapshot')}")
        points = res.points
    elif args.sensor:
        points = state.transform(robot.base_frame, args.sensor).apply(given)
    elif len(given):
        points = given
    if args.ghost:
        ghost = wrong_order_ghost(state, args.sensor, given)
    return points, ghost


def _snapshot_json(snap: Any) -> dict[str, Any]:
    return {
        "path": str(snap.path),
        "size_bytes": snap.size_bytes,
        "meshes": snap.meshes,
        "objects": snap.objects,
        "seconds": snap.seconds,
        "warnings": list(snap.warnings),
    }


def cmd_snapshot(args: argparse.Namespace) -> int:
    """``kinechain snapshot``: the page at ``-o FILE.html``; its warnings on stderr."""
    from kinechain.snapshots.page import Meshes, snapshot

    robot = load_robot(args.robot, args)
    joints = joint_values(robot, args)
    state = robot.at(joints, check_limits=check_limits(args))
    points, ghost = _points(state, args)
    snap = snapshot(
        state,
        args.output,
        frames=list(args.frames or ()),
        points=points,
        ghost=ghost,
        title=args.title,
        meshes=Meshes(args.meshes, list(args.mesh_root or ()), args.strict),
    )
    for warning in snap.warnings:
        say(f"warning: {cli_message(warning, 'snapshot')}")
    if args.json:
        print_json(_snapshot_json(snap))
    else:
        print(f"{snap.path} ({snap.size_bytes} bytes)")
    return EXIT_OK


def _add_drawing(p: argparse.ArgumentParser) -> None:
    p.add_argument("--frames", type=names, help="comma-separated frames drawn as labelled triads")
    p.add_argument(
        "--point",
        action="append",
        type=vector(3, "X,Y,Z"),
        metavar="X,Y,Z",
        help="a detection [m], in --sensor's frame (else in the base frame); repeatable",
    )
    p.add_argument("--sensor", help="the frame the --point detections are given in")
    add_flag(p, "--ghost", "also draw the detections composed in the wrong order")


def add_snapshot_command(sub: Any, common: argparse.ArgumentParser) -> None:
    """Register ``snapshot``."""
    p = add_command(
        sub, "snapshot", "a self-contained HTML page of the robot (opens offline)", common
    )
    p.add_argument("robot", metavar="ROBOT|URDF_PATH", help="a registry robot or a URDF file")
    add_joint_args(p)
    _add_drawing(p)
    p.add_argument(
        "--meshes",
        choices=("visual", "collision", "shapes"),
        default="visual",
        help="which geometry to draw",
    )
    p.add_argument(
        "--mesh-root",
        action="append",
        type=directory,
        metavar="DIR",
        help="a directory meshes may also be read from (besides the robot's own); repeatable",
    )
    add_flag(p, "--strict", "refuse a mesh that cannot be embedded instead of drawing a stand-in")
    p.add_argument("--title", type=utf8, help="page title (default: the robot's name)")
    p.add_argument(
        "-o",
        "--output",
        required=True,
        type=output_html,
        metavar="FILE.html",
        help="the page to write (an .html file)",
    )
    add_json(p, "the page's path, size, mesh and object counts, warnings")
    p.set_defaults(func=cmd_snapshot)
