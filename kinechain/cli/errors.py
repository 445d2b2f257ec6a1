"""Library messages in the CLI's words: flags instead of the Python keywords they name.

The library's messages name Python keywords (``check_limits=False``, ``unit="mm"``,
``base_pose=...``, ``robot.attach_sensor(...)``); a CLI user can only pass flags, so
every message is rewritten here before it is printed (:func:`cli_message`). An
``OSError`` names its path, and the output flag when the path is (beside) the command's
output (:func:`os_message`).
"""

from __future__ import annotations

import argparse
import os
import re
from typing import Any

from kinechain.cli.text import printable
from kinechain.constants import MAX_URDF_BYTES
from kinechain.errors import KinechainError, OutputPathError

__all__ = [
    "cli_message",
    "has_limit_flag",
    "kinechain_message",
    "os_message",
    "within_limits_only",
]

_ANY = None
_SENSOR_FLAGS = (
    "give any frame of the robot as --sensor, or attach one for this call with "
    "--sensor NAME --sensor-at LINK --sensor-xyz X,Y,Z --sensor-rpy R,P,Y"
)

_LIMIT_FLAG = re.compile(r"(?<=pass )check_limits=False|(?<=use it with )check_limits=False")
_LIMIT_TAIL = re.compile(r"; pass check_limits=False to accept it")


def within_limits_only(command: str | None) -> str:
    """What a command without ``--no-check-limits`` says instead of naming the flag."""
    verb = "draws" if command == "snapshot" else "takes"
    return f" (kinechain {command or ''} {verb} configurations within the limits only)"


#: (pattern, replacement, commands it applies to or None for all).
_RULES: tuple[tuple[re.Pattern[str], str, frozenset[str] | None], ...] = (
    (
        re.compile(r"pass unit=[\"'](\w+)[\"'] \(now unit=[\"']\w+[\"']\)"),
        r"give --point in metres (kinechain snapshot has no --unit)",
        frozenset({"snapshot"}),
    ),
    (re.compile(r"unit=[\"'](\w+)[\"']"), r"--unit \1", _ANY),
    (re.compile(r"convention=[\"'](optical|body)[\"']"), r"--camera-convention \1", _ANY),
    (re.compile(r"T_parent_sensor places"), "--sensor-rpy places", _ANY),
    (re.compile(r"meshes=[\"'](\w+)[\"']"), r"--meshes \1", _ANY),
    (
        re.compile(r"Pass allow_untrusted=True to get the result with trusted=False"),
        "Pass --allow-untrusted to print it anyway (exit 1)",
        frozenset({"resolve"}),
    ),
    (
        re.compile(r"Pass allow_untrusted=True to get the result with trusted=False"),
        "kinechain snapshot draws trusted detections only",
        _ANY,
    ),
    (re.compile(r"allow_untrusted=True"), "--allow-untrusted", _ANY),
    (re.compile(r"within time_budget=(\S+) s"), r"within --time-budget \1", _ANY),
    (
        re.compile(r"options=IKOptions\(time_budget=\.\.\.\) larger"),
        "a larger --time-budget S",
        _ANY,
    ),
    (
        re.compile(r"allow_approximate=True for the best \(converged=False\)"),
        "--allow-approximate to print the best (exit 1)",
        _ANY,
    ),
    (re.compile(r"\(free=\[\.\.\. without them\]\)"), "(--free without them)", _ANY),
    (re.compile(r"free=\[\.\.\., \"([^\"]+)\"\]"), r"--free ...,\1", _ANY),
    (re.compile(r"free=\.\.\. must name"), "--free must name", _ANY),
    (re.compile(r"\b(joint|depth|pixel)_sigma\b"), r"--\1-sigma", _ANY),
    (
        re.compile(r"\(pass max_bytes=\.\.\. to read_urdf to raise it\)"),
        f"(the CLI reads URDF files up to {MAX_URDF_BYTES} bytes)",
        _ANY,
    ),
    (
        re.compile(r"load with floating_base=True"),
        "load it from Python with kinechain.load(path, floating_base=True)",
        _ANY,
    ),
    (
        re.compile(r"\(attach it with intrinsics=CameraIntrinsics\(\.\.\.\)\)"),
        "(give --camera-info FILE.yaml, or its detections as --point X,Y,Z in the sensor "
        "frame instead)",
        _ANY,
    ),
    (
        re.compile(r"\s*\(to resolve into an outer frame such as odom, pass base_pose=[^)]*\)"),
        " (give --target a frame of the robot; an outer frame such as odom needs base "
        "poses: kinechain log resolve --base-topic reads them from a log)",
        _ANY,
    ),
    (re.compile(r"attach one with robot\.attach_sensor\([^)]*\)"), _SENSOR_FLAGS, _ANY),
    (
        re.compile(r"pip install ['\"]kinechain\[(\w+)\]['\"](?! \(from a clone)"),
        r'pip install "kinechain[\1]" (from a clone: pip install ".[\1]")',
        _ANY,
    ),
    (re.compile(r"; or pass the parsed dict"), "", _ANY),  # camera_info: Python only
    (re.compile(r"mesh_roots=\[[\"']([^\"']*)[\"']\]"), r"--mesh-root \1", _ANY),
    (re.compile(r"mesh_roots=(\[[^\]]*\]|\S+)?"), "--mesh-root DIR", _ANY),
    (re.compile(r'package_dirs=\{"([^"]+)": "([^"]+)"\}'), r"--package-dir \1=\2", _ANY),
    (re.compile(r'xacro_args=\{"([^"]+)": "([^"]*)"\}'), r"--xacro-arg \1=\2", _ANY),
    (
        re.compile(r"pass xacro_args=\{\} \(or its arguments\)"),
        "pass --xacro (or --xacro-arg NAME=VALUE)",
        _ANY,
    ),
    (re.compile(r"or strict=False to"), "or leave out --strict to", _ANY),
    (re.compile(r"strict=True"), "--strict", _ANY),
    (re.compile(r"strict=False"), "no --strict", _ANY),
)


def has_limit_flag(args: argparse.Namespace | None) -> bool:
    """Whether the command takes ``--no-check-limits`` (and its library call honours it)."""
    return getattr(args, "limits_flag", getattr(args, "no_check_limits", None) is not None)


def cli_message(text: str, command: str | None, limits_flag: bool = True) -> str:
    """A library message in the CLI's words: flags instead of Python keywords, one line."""
    if limits_flag:
        text = _LIMIT_FLAG.sub("--no-check-limits", text)
    else:
        text = _LIMIT_TAIL.sub(within_limits_only(command), text)
    for pattern, repl, commands in _RULES:
        if commands is None or command in commands:
            text = pattern.sub(repl, text)
    return " ".join(text.split())


#: The flag that names the output path of each command that writes a file.
_OUTPUT_FLAGS = {
    "snapshot": ("-o", "output"),
    "drift": ("--plot", "plot"),
    "tour": ("--out-dir", "out_dir"),
    "dataset": ("-o", "output"),
    "log": ("-o", "output"),
}


def _output_flag(args: argparse.Namespace | None) -> tuple[str, str] | None:
    """(flag, path) of the command's output file, if it has one."""
    flag_attr = _OUTPUT_FLAGS.get(getattr(args, "command", None) or "")
    if flag_attr is None or not getattr(args, flag_attr[1], None):
        return None
    return flag_attr[0], os.path.abspath(getattr(args, flag_attr[1]))


def os_message(exc: OSError, args: argparse.Namespace | None) -> str:
    """An ``OSError`` as one line naming the path, and the flag when it is (or sits
    beside, or inside) the command's output path."""
    reason = exc.strerror or str(exc)
    paths = [os.fsdecode(n) for n in (exc.filename2, exc.filename) if n is not None]
    if not paths:
        return reason
    output = _output_flag(args)
    for name in paths:
        absolute = os.path.abspath(name)
        if output is None:
            break
        flag, target = output
        if absolute == target:
            return f"{flag} {printable(target)}: {reason}"
        if os.path.dirname(absolute) in (target, os.path.dirname(target)):
            return f"{flag} {printable(target)}: cannot write {printable(name)}: {reason}"
    return f"{printable(paths[0])}: {reason}"


def kinechain_message(exc: KinechainError, args: Any) -> str:
    """A library error in the CLI's words; an output-path error names its flag."""
    command = getattr(args, "command", None)
    text = cli_message(str(exc), command, has_limit_flag(args))
    output = _output_flag(args)
    if isinstance(exc, OutputPathError) and output is not None and output[0] not in text:
        text = f"{output[0]}: {text}"
    return text
