"""``kinechain ik``: the joint values that put a frame at a pose, confirmed by the oracle.

The target is ``T_<base frame>_<FRAME>`` [m]: ``--xyz`` and ``--rpy`` (URDF's fixed-axis roll,
pitch, yaw [rad]) or ``--quat`` (x, y, z, w). Output: the joint values with their units, the
residuals and the oracle's verdict; no answer within the tolerances is one line on stderr and
exit 2 (``--allow-approximate`` prints the best found and exits 1).
"""

from __future__ import annotations

import argparse
from typing import Any

import numpy as np

from kinechain.cli.args import int_in, names, number, numbers, vector
from kinechain.cli.bounds import EXIT_FAILED, EXIT_OK
from kinechain.cli.help import add_flag, add_json, add_robot_command
from kinechain.cli.joints import add_load_args, load_robot
from kinechain.cli.output import pose_json, print_json
from kinechain.errors import ConfigurationError
from kinechain.layout.joint_types import JOINT_TYPES
from kinechain.transform import Transform

__all__ = ["add_ik_command", "cmd_ik"]


def _target(robot: Any, args: argparse.Namespace) -> Transform:
    base, frame = robot.base_frame, args.frame
    if args.rpy is not None and args.quat is not None:
        raise ConfigurationError("give the orientation once: --rpy R,P,Y or --quat X,Y,Z,W")
    if args.quat is not None:
        q = np.array(args.quat)
        if not np.linalg.norm(q) > 0:
            raise ConfigurationError("--quat must not be all zeros; give X,Y,Z,W of a rotation")
        return Transform.from_xyz_quat(args.xyz, q / np.linalg.norm(q), to_frame=base,
                                       from_frame=frame)  # fmt: skip
    return Transform.from_xyz_rpy(args.xyz, args.rpy or (0.0, 0.0, 0.0), to_frame=base,
                                  from_frame=frame)  # fmt: skip


def _start(robot: Any, text: str | None) -> Any:
    """``--from``: None (neutral), an SRDF state name, or every joint's value."""
    if text is None or text in robot.named_configurations:
        return text
    try:
        return list(numbers(text))
    except argparse.ArgumentTypeError:
        states = sorted(robot.named_configurations)
        raise ConfigurationError(
            f"--from takes a named state of {robot.name} ({', '.join(states) or 'it has none'}) "
            f"or every joint's value V1,V2,... in the order `kinechain robots {robot.name}` "
            f"lists them, got {text!r}"
        ) from None


def _units(robot: Any) -> dict[str, str]:
    return {n: JOINT_TYPES[robot.joints[n].type].unit for n in robot.joint_names}


def cmd_ik(args: argparse.Namespace) -> int:
    """``kinechain ik``: inverse kinematics of one target; exit 1 for an approximate answer."""
    from kinechain.ik.options import IKOptions

    robot = load_robot(args.robot, args)
    target = _target(robot, args)
    mode = "position" if args.position_only else "pose"
    options = IKOptions(time_budget=args.time_budget, mode=mode, seed=args.seed)
    sol = robot.ik(target, args.frame, _start(robot, args.start), free=args.free,
                   options=options, allow_approximate=args.allow_approximate)  # fmt: skip
    units = _units(robot)
    code = EXIT_OK if sol.converged else EXIT_FAILED
    if args.json:
        print_json({
            "robot": robot.name, "frame": args.frame, "base_frame": robot.base_frame,
            "mode": mode, "target": pose_json(target), "converged": sol.converged,
            "confirmed": sol.confirmed, "position_error_m": sol.position_error,
            "rotation_error_rad": sol.rotation_error,
            "oracle_error": {"m": sol.oracle_error[0], "rad": sol.oracle_error[1]},
            "iterations": sol.iterations, "restarts": sol.restarts,
            "joints": dict(sol.joints), "units": units,
        })  # fmt: skip
        return code
    verdict = "converged" if sol.converged else "NOT converged (the best found)"
    print(f"{robot.name}: {args.frame} at T_{robot.base_frame}_{args.frame} ({mode}): {verdict}")
    print(
        f"  error {sol.position_error:.2e} m, {sol.rotation_error:.2e} rad; oracle "
        f"{sol.oracle_error[0]:.2e} m, {sol.oracle_error[1]:.2e} rad "
        f"({'confirmed' if sol.confirmed else 'NOT confirmed'}); {sol.iterations} iterations, "
        f"{sol.restarts} restarts"
    )
    w = max(len(n) for n in robot.joint_names)
    for name, value in sol.joints.items():
        print(f"  {name:<{w}}  {value:+.9f} {units[name]}")
    return code


def add_ik_command(sub: Any, common: argparse.ArgumentParser) -> None:
    """Register ``kinechain ik``."""
    p = add_robot_command(sub, "ik", "joint values that put FRAME at a pose (inverse kinematics)",
                          common)  # fmt: skip
    p.add_argument("frame", help="the frame to place (a link or a sensor)")
    p.add_argument("--xyz", type=vector(3, "X,Y,Z"), required=True,
                   help="the target's origin in the base frame [m]")  # fmt: skip
    p.add_argument("--rpy", type=vector(3, "R,P,Y"), help="its roll, pitch, yaw [rad] (default 0)")
    p.add_argument("--quat", type=vector(4, "X,Y,Z,W"), help="its orientation as a quaternion")
    add_flag(p, "--position-only", "place the frame's origin only; its orientation is free")
    p.add_argument("--from", dest="start", metavar="JOINTS/STATE",
                   help="the first guess: a named (SRDF) state, or every joint's value "
                   "V1,V2,... [rad or m] (default: the neutral values; random restarts follow)")  # fmt: skip
    p.add_argument("--free", type=names, help="comma-separated joints allowed to move (default "
                   "every joint; the others keep their --from values)")  # fmt: skip
    p.add_argument("--time-budget", type=lambda t: number(t, 3600.0), default=0.05,
                   metavar="S", help="seconds the search may take (default 0.05)")  # fmt: skip
    p.add_argument("--seed", type=int_in(0, 2**31 - 1), default=0,
                   help="seed of the random restarts, 0 to 2^31-1")  # fmt: skip
    add_flag(p, "--allow-approximate", "print the best found when none is within 1e-6 m / "
             "1e-6 rad (exit 1) instead of failing")  # fmt: skip
    add_load_args(p)
    add_json(p, "the joint values, units, residuals and the oracle's verdict")
    p.set_defaults(func=cmd_ik)
