"""Robots and joint values on the command line: loading, ``--joint``/``--config``/
``--degrees``/``--no-check-limits``, and the report of the configuration used.

Joint values given on the command line are [rad] for revolute and continuous joints
and [m] for prismatic ones, or degrees with ``--degrees`` (prismatic joints stay in
metres). ``--config NAME`` starts from one of the robot's named configurations (its
SRDF states); ``--joint`` values override it; every joint neither names takes
kinechain's neutral value (0, or the middle of its limits where they exclude 0).
``--joints V1,V2,...`` gives the whole configuration in ``robot.joint_names`` order (so
it goes with neither ``--config`` nor ``--joint``); ``--srdf FILE`` reads the named
configurations from an SRDF that is not beside the robot file.
"""

from __future__ import annotations

import argparse
import math
from typing import Any

from kinechain.cli.args import input_file, joint_item, key_value, numbers
from kinechain.cli.errors import cli_message, within_limits_only
from kinechain.cli.help import add_flag
from kinechain.cli.report import report_robot_warnings
from kinechain.errors import ConfigurationError, JointLimitError

__all__ = [
    "add_joint_args",
    "add_load_args",
    "check_limits",
    "configuration",
    "configuration_lines",
    "joint_values",
    "load_robot",
]


def add_load_args(p: argparse.ArgumentParser) -> None:
    """``--xacro-arg``, ``--xacro`` and ``--package-dir`` (how a xacro robot file is expanded) and
    ``--srdf`` (the robot's SRDF, when it is not beside the robot file)."""
    p.add_argument(
        "--xacro-arg",
        action="append",
        type=key_value,
        metavar="NAME=VALUE",
        help="an argument of a .xacro robot file (xacro's NAME:=VALUE); repeatable. "
        "Expanding xacro runs the file's code, and VALUE too where the file evaluates it: "
        "kinechain bounds it (a child process, time, memory, output, no environment "
        "variables, reads only under the file's folder and --package-dir) but it is no "
        "sandbox (docs/xacro.md)",
    )
    add_flag(
        p,
        "--xacro",
        "expand ROBOT with xacro though it is not named .xacro (it runs the file's code)",
    )
    p.add_argument(
        "--package-dir",
        action="append",
        type=key_value,
        metavar="NAME=DIR",
        help="where ROS package NAME lives, for $(find NAME) and package://NAME, and a "
        "folder xacro may read; repeatable",
    )
    p.add_argument(
        "--srdf",
        type=input_file,
        metavar="FILE",
        help="the robot's SRDF (named configurations for --config), instead of the one found "
        "beside the robot file",
    )


def add_joint_args(p: argparse.ArgumentParser) -> None:
    """``--joint``, ``--config``, ``--degrees``, ``--no-check-limits`` and the load options."""
    p.add_argument(
        "--joint",
        action="append",
        type=joint_item,
        metavar="NAME=VALUE",
        help="joint value [rad] or [m] (degrees with --degrees); repeat for several joints; "
        "joints not given take their neutral value (0, or mid-range where 0 is outside "
        "the limits)",
    )
    p.add_argument(
        "--config",
        metavar="NAME",
        help="start from the robot's named configuration NAME (its SRDF states; "
        "`kinechain robots ROBOT` lists them); --joint values override it",
    )
    p.add_argument(
        "--joints",
        type=numbers,
        metavar="V1,V2,...",
        help="every joint's value, in the order `kinechain robots ROBOT` lists them "
        "(robot.joint_names), [rad] or [m] (degrees with --degrees); instead of --config "
        "and --joint",
    )
    add_flag(p, "--degrees", "--joint and --joints angles are in degrees (prismatic: m)")
    add_flag(p, "--no-check-limits", "accept joint values outside the URDF limits")
    p.set_defaults(limits_flag=True)
    add_load_args(p)


def load_robot(name: str, args: argparse.Namespace | None = None, *, chosen: bool = True) -> Any:
    """Load a registry robot or a URDF (or ``.xacro``) file; its warnings go to stderr.

    ``--xacro-arg`` and ``--package-dir`` (when ``args`` has them) expand a ``.xacro`` file.
    The warnings are sorted by :func:`kinechain.cli.report.report_robot_warnings`: those
    about what the user chose print in full, the others (every warning of a robot the user
    did not name, ``chosen=False``: a listing) are summarised at the end of the command.
    """
    from kinechain.loading import load

    kwargs: dict[str, Any] = {}
    if getattr(args, "xacro_arg", None) or getattr(args, "xacro", False):
        kwargs["xacro_args"] = dict(args.xacro_arg or ())
    if getattr(args, "package_dir", None):
        kwargs["package_dirs"] = dict(args.package_dir)
    if getattr(args, "srdf", None):
        kwargs["srdf"] = args.srdf
    robot = load(name, **kwargs)
    command = getattr(args, "command", None)
    report_robot_warnings(
        getattr(robot, "warnings", ()),
        args,
        chosen=chosen,
        words=lambda text: cli_message(text, command),
    )
    return robot


def check_limits(args: argparse.Namespace) -> bool:
    """Whether joint limits are checked (no ``--no-check-limits``)."""
    return not getattr(args, "no_check_limits", False)


def _named(robot: Any, name: str) -> dict[str, float]:
    """The named configuration ``name`` of ``robot`` [rad or m], by joint name."""
    states = getattr(robot, "named_configurations", None) or {}
    if name not in states:
        raise ConfigurationError.for_name(
            name,
            robot.name,
            list(states),
            kind="named configuration",
            hint="the robot's SRDF names them (kinechain robots ROBOT lists them; --srdf FILE "
            "reads an SRDF that is not beside the robot file)",
        )
    return {str(k): float(v) for k, v in states[name].items()}


def _given(args: argparse.Namespace) -> dict[str, float]:
    joints: dict[str, float] = {}
    for name, value in getattr(args, "joint", None) or ():
        if name in joints and joints[name] != value:
            raise ConfigurationError(
                f"--joint {name} is given twice ({joints[name]:g} and {value:g}); give each "
                "joint once"
            )
        joints[name] = value
    return joints


def _whole(robot: Any, args: argparse.Namespace) -> dict[str, float]:
    """``--joints``: every joint's value by name (as given: degrees with ``--degrees``);
    ``{}`` without it. Refuses a wrong count (naming the joints, in order) and a
    ``--config`` or ``--joint`` beside it (each would give a joint a second value)."""
    values = getattr(args, "joints", None)
    if values is None:
        return {}
    names = list(robot.joint_names)
    if len(values) != len(names):
        raise ConfigurationError(
            f"--joints takes {len(names)} values for {robot.name}, one per joint in this "
            f"order: {', '.join(names) or '(it has none)'}; got {len(values)}"
        )
    if getattr(args, "config", None):
        raise ConfigurationError(
            f"--joints sets every joint of {robot.name}, leaving none to --config "
            f"{args.config}: give one of them (--joint NAME=VALUE changes one joint of a "
            "--config state)"
        )
    given = dict(getattr(args, "joint", None) or ())
    if given:
        name = next(iter(given))
        raise ConfigurationError(
            f"--joint {name}={given[name]:g} and --joints both set {name} (--joints sets "
            f"every joint of {robot.name}): give its value in --joints only"
        )
    return dict(zip(names, values))


def _is_angle(robot: Any, name: str) -> bool:
    info = robot.joints.get(name)
    return info is None or info.type != "prismatic"


def _limit_error(robot: Any, name: str, given: float, rad: float, args: Any) -> None:
    """Raise the CLI's own limit message for a ``--joint`` value, when it applies."""
    lo, hi = robot.layout.limits.get(name, (-math.inf, math.inf))
    if lo <= rad <= hi or not math.isfinite(rad):
        return
    flag = getattr(args, "limits_flag", True)
    tail = "; pass --no-check-limits to accept it" if flag else within_limits_only(args.command)
    degrees = getattr(args, "degrees", False) and _is_angle(robot, name)
    if degrees:
        raise JointLimitError(
            f'{robot.name}: joint "{name}" = {given:g} deg ({rad:.6g} rad) is outside its '
            f"limits [{lo:g}, {hi:g}] rad = [{math.degrees(lo):.6g}, {math.degrees(hi):.6g}] "
            f"deg{tail}"
        )
    if _is_angle(robot, name) and lo <= math.radians(given) <= hi:
        raise JointLimitError(
            f'{robot.name}: joint "{name}" = {given:g} is outside its limits [{lo:g}, {hi:g}] '
            f"(rad); did you mean --degrees? ({given:g} deg = {math.radians(given):.6g} rad "
            f"is inside them){tail.replace('; pass', '; or pass')}"
        )


def joint_values(robot: Any, args: argparse.Namespace) -> dict[str, float]:
    """The joint values to use, by name [rad or m]: ``--joints``; or ``--config``, then
    ``--joint``.

    Values outside the limits (unless ``--no-check-limits``) raise a
    :class:`JointLimitError` in CLI words: with ``--degrees`` the value as given, in
    degrees; without it, "did you mean --degrees?" when the value would be inside the
    limits in degrees.
    """
    given = _whole(robot, args) or _given(args)
    joints = _named(robot, args.config) if getattr(args, "config", None) else {}
    for name, value in given.items():
        rad = value
        if getattr(args, "degrees", False) and _is_angle(robot, name):
            rad = math.radians(value)
        if name in robot.layout.limits and check_limits(args):
            _limit_error(robot, name, value, rad, args)
        joints[name] = rad
    return joints


def configuration(robot: Any, joints: dict[str, float], args: argparse.Namespace) -> dict:
    """``{"joints": {name: value}, "defaulted": [names]}``: every value used [rad or m]."""
    values = robot.values(joints, check_limits=check_limits(args))
    used = dict(zip(robot.joint_names, values.tolist()))
    return {"joints": used, "defaulted": [n for n in robot.joint_names if n not in joints]}


def _source(robot: Any, name: str, args: argparse.Namespace) -> str:
    given = dict(getattr(args, "joint", None) or ())
    if getattr(args, "joints", None) is not None:
        given = dict(zip(robot.joint_names, args.joints))
    if name in given:
        if getattr(args, "degrees", False) and _is_angle(robot, name):
            return f"given {given[name]:g} deg"
        return "given"
    if getattr(args, "config", None):
        if name in _named(robot, args.config):
            return f"--config {args.config}"
    return "* neutral (not given)"


def configuration_lines(robot: Any, joints: dict[str, float], args: argparse.Namespace) -> list:
    """Text lines naming every joint value used, with units, marking defaulted joints."""
    used = configuration(robot, joints, args)["joints"]
    if not used:
        return [f"joints: {robot.name} has none"]
    w = max(len(n) for n in used)
    out = [f"joints used ({len(used)}; * = not given, kinechain's neutral value):"]
    for name, v in used.items():
        unit = "rad" if _is_angle(robot, name) else "m"
        out.append(f"  {name:<{w}}  {v:+.6f} {unit:<3}  {_source(robot, name, args)}")
    return out
