"""``kinechain robots``, ``fk``, ``lookup`` and ``jacobian``: one function per subcommand.

Every pose printed is ``T_<base frame>_<frame>`` (or ``T_<target>_<source>``) [m], and the
output names the base frame and the joint values used.
"""

from __future__ import annotations

import argparse
from typing import Any

import numpy as np

from kinechain.cli.args import names
from kinechain.cli.bounds import EXIT_OK
from kinechain.cli.help import ROBOT_METAVAR, add_command, add_flag, add_json, add_robot_command
from kinechain.cli.joints import (
    add_joint_args,
    add_load_args,
    check_limits,
    configuration,
    configuration_lines,
    joint_values,
    load_robot,
)
from kinechain.cli.output import pose_json, print_json
from kinechain.errors import ConfigurationError, KinechainError

__all__ = ["add_robot_commands", "cmd_fk", "cmd_jacobian", "cmd_lookup", "cmd_robots"]

_ROBOT_HELP = (
    "a registry robot (`kinechain robots` lists them), or a .urdf / .xacro file "
    "(expanding a .xacro file runs its code, bounded but not sandboxed: docs/xacro.md)"
)


def _robot_row(name: str, entry: Any, robot: Any) -> dict[str, Any]:
    states = getattr(robot, "named_configurations", None) or {}
    return {
        "name": name,
        "dof": robot.dof,
        "links": len(robot.link_names),
        "floating_base": robot.layout.floating_base,
        "source": entry.source,
        "description": entry.description,
        "base_frame": robot.base_frame,
        "named_configurations": {k: dict(v) for k, v in states.items()},
    }


def _cmd_robot(args: argparse.Namespace) -> int:
    """``kinechain robots ROBOT``: one robot inspected (:mod:`kinechain.cli.robot_info`)."""
    from kinechain.cli.robot_info import print_robot, robot_json

    info = robot_json(load_robot(args.robot, args), args.robot)
    if args.json:
        print_json(info)
    else:
        print_robot(info)
    return EXIT_OK


def cmd_robots(args: argparse.Namespace) -> int:
    """``kinechain robots``: the registry, with each robot's base frame and named states;
    ``kinechain robots ROBOT``: that robot's joints, frames, sensors, states and files."""
    from kinechain.robot.registry import registry

    if args.robot is not None:
        return _cmd_robot(args)
    if args.srdf or args.xacro_arg or args.package_dir or getattr(args, "xacro", False):
        raise ConfigurationError(
            "--srdf, --xacro, --xacro-arg and --package-dir go with a robot to inspect: "
            "kinechain robots ROBOT --srdf FILE"
        )

    rows, failed = [], []
    for name, entry in registry().items():
        try:
            robot = load_robot(name, args, chosen=False)
        except KinechainError as exc:
            failed.append({"name": name, "source": entry.source, "reason": str(exc)})
            continue
        rows.append(_robot_row(name, entry, robot))
    if args.json:
        print_json({"robots": rows, "failed": failed})
        return EXIT_OK
    w = max([len(r["name"]) for r in rows] + [4])
    b = max([len(r["base_frame"]) for r in rows] + [10])
    print(f"{'name':<{w}}  {'dof':>3}  {'links':>5}  {'floating':>8}  {'base frame':<{b}}  source")
    for r in rows:
        print(
            f"{r['name']:<{w}}  {r['dof']:>3}  {r['links']:>5}  "
            f"{'yes' if r['floating_base'] else 'no':>8}  {r['base_frame']:<{b}}  {r['source']}"
        )
    for f in failed:
        print(f"{f['name']}: cannot be loaded: {f['reason']}")
    print(f"{len(rows)} robots load, {len(failed)} cannot")
    return EXIT_OK


def cmd_fk(args: argparse.Namespace) -> int:
    """``kinechain fk``: poses ``T_<base frame>_<frame>`` of links (or ``--frames``)."""
    robot = load_robot(args.robot, args)
    joints = joint_values(robot, args)
    poses = robot.fk(joints, check_limits=check_limits(args))
    frames = {n: poses[n] for n in (args.frames or robot.link_names)}
    if args.json:
        print_json(
            {
                "robot": robot.name,
                "base_frame": robot.base_frame,
                "unit": "m",
                **configuration(robot, joints, args),
                "frames": {n: pose_json(T) for n, T in frames.items()},
            }
        )
        return EXIT_OK
    print(f"{robot.name}: poses T_{robot.base_frame}_<frame> in base frame {robot.base_frame} [m]")
    for line in configuration_lines(robot, joints, args):
        print(line)
    w = max(len(n) for n in frames)
    for n, T in frames.items():
        x, y, z = T.translation
        qx, qy, qz, qw = T.quaternion_xyzw()
        print(
            f"  {n:<{w}}  xyz ({x:+.6f}, {y:+.6f}, {z:+.6f})  "
            f"quat_xyzw ({qx:+.6f}, {qy:+.6f}, {qz:+.6f}, {qw:+.6f})"
        )
    return EXIT_OK


def cmd_lookup(args: argparse.Namespace) -> int:
    """``kinechain lookup``: ``T_TARGET_SOURCE`` between two frames of the robot."""
    robot = load_robot(args.robot, args)
    joints = joint_values(robot, args)
    T = robot.transform(args.target, args.source, joints, check_limits=check_limits(args))
    if args.json:
        print_json(
            {
                "robot": robot.name,
                "base_frame": robot.base_frame,
                "target": args.target,
                "source": args.source,
                "unit": "m",
                **configuration(robot, joints, args),
                **pose_json(T),
            }
        )
        return EXIT_OK
    print(f"{robot.name} (base frame {robot.base_frame}): T_{args.target}_{args.source} [m]")
    for line in configuration_lines(robot, joints, args):
        print(line)
    print(T)
    print(np.array2string(np.asarray(T.matrix), precision=6, suppress_small=True))
    return EXIT_OK


def _jacobian_json(robot: Any, J: Any, joints: dict, args: argparse.Namespace) -> dict:
    return {
        "robot": robot.name,
        "base_frame": robot.base_frame,
        "frame": J.frame,
        "expressed_in": J.expressed_in,
        "unit": J.unit,
        "rows": list(JACOBIAN_ROWS),
        "columns": list(J.columns),
        **configuration(robot, joints, args),
        "matrix": np.asarray(J.matrix).tolist(),
    }


def cmd_jacobian(args: argparse.Namespace) -> int:
    """``kinechain jacobian``: the (6, dof) Jacobian of a frame's origin velocity, printed
    6 x dof (a line per row vx vy vz wx wy wz, a column per joint) as ``--json``'s
    ``matrix`` (6 lists of dof numbers, ``rows`` and ``columns`` naming them)."""
    robot = load_robot(args.robot, args)
    joints = joint_values(robot, args)
    kwargs: dict[str, Any] = {"expressed_in": args.expressed_in}
    if args.include_base:
        kwargs["include_base"] = True
    J = robot.jacobian(args.frame, joints, check_limits=check_limits(args), **kwargs)
    if args.json:
        print_json(_jacobian_json(robot, J, joints, args))
        return EXIT_OK
    print(
        f"{robot.name}: Jacobian of the origin of {J.frame}, expressed in {J.expressed_in} "
        f"(base frame {robot.base_frame}); rows vx vy vz [{J.unit}/s] wx wy wz [rad/s] per "
        "unit joint rate [rad/s or m/s]"
    )
    for line in configuration_lines(robot, joints, args):
        print(line)
    for line in jacobian_lines(J):
        print(line)
    return EXIT_OK


#: The Jacobian's rows, top to bottom: the origin's linear velocity, then the angular one.
JACOBIAN_ROWS = ("vx", "vy", "vz", "wx", "wy", "wz")


def jacobian_lines(J: Any) -> list[str]:
    """The (6, n) matrix as printed: a header of the n column names (joints, and
    ``base:vx`` ... first with ``--include-base``), then one line per row vx vy vz
    [unit/s] wx wy wz [rad/s], the same orientation as ``--json``'s ``matrix``."""
    M = np.asarray(J.matrix)
    widths = [max(len(n), 10) for n in J.columns]
    units = {r: f"[{J.unit}/s]" if r.startswith("v") else "[rad/s]" for r in JACOBIAN_ROWS}
    head = max(len(f"{r} {u}") for r, u in units.items())
    out = [f"  {'row':<{head}}  " + "  ".join(f"{n:>{w}}" for n, w in zip(J.columns, widths))]
    for i, r in enumerate(JACOBIAN_ROWS):
        cells = "  ".join(f"{x:+{w}.6f}" for x, w in zip(M[i], widths))
        out.append(f"  {r + ' ' + units[r]:<{head}}  {cells}")
    return out


def _add_fk(sub: Any, common: argparse.ArgumentParser) -> None:
    p = add_robot_command(
        sub, "fk", "poses T_<base frame>_<frame> of the robot's frames", common, _ROBOT_HELP
    )
    add_joint_args(p)
    p.add_argument("--frames", type=names, help="comma-separated frames (default: every link)")
    add_json(p, "the poses, joint values and base frame")
    p.set_defaults(func=cmd_fk)


def _add_lookup(sub: Any, common: argparse.ArgumentParser) -> None:
    p = add_robot_command(
        sub, "lookup", "T_TARGET_SOURCE between two frames of the robot", common, _ROBOT_HELP
    )
    p.add_argument("target", help="the frame the result maps into (TARGET)")
    p.add_argument("source", help="the frame the result maps from (SOURCE)")
    add_joint_args(p)
    add_json(p, "the transform and joint values")
    p.set_defaults(func=cmd_lookup)


def _add_jacobian(sub: Any, common: argparse.ArgumentParser) -> None:
    summary = "the 6 x dof Jacobian of a frame (its origin's velocity)"
    p = add_robot_command(sub, "jacobian", summary, common, _ROBOT_HELP)
    p.add_argument("frame", help="the frame whose origin's velocity the Jacobian gives")
    add_joint_args(p)
    p.add_argument(
        "--expressed-in",
        metavar="F",
        help="the frame the rows are expressed in (default: the robot's base frame; "
        "FRAME itself gives the body Jacobian)",
    )
    add_flag(
        p,
        "--include-base",
        "a floating-base robot: six base columns first (base twist, linear then angular)",
    )
    add_json(p, "the matrix with its frames and column names")
    p.set_defaults(func=cmd_jacobian)


def add_robot_commands(sub: Any, common: argparse.ArgumentParser) -> None:
    """Register ``robots``, ``fk``, ``lookup`` and ``jacobian``."""
    p = add_command(
        sub,
        "robots",
        "list the registry robots, base frames, named states; or inspect one robot",
        common,
    )
    p.add_argument(
        "robot",
        nargs="?",
        metavar=ROBOT_METAVAR,
        help="inspect this robot: joints (types, limits [rad] or [m], mimic), the order "
        "--joints takes, frames, sensors and intrinsics, named states, its files",
    )
    add_load_args(p)
    add_json(p, "every robot with its base frame and named configurations (or the one robot)")
    p.set_defaults(func=cmd_robots)
    _add_fk(sub, common)
    _add_lookup(sub, common)
    _add_jacobian(sub, common)
