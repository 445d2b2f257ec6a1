"""The ``kinechain`` command line: argparse subcommands, one function each.

``main(argv=None) -> int`` is the entry point of the ``kinechain`` console script
and of ``python -m kinechain``.

Its promise: every user error prints exactly one line on stderr,
``kinechain COMMAND: error: MESSAGE``, and exits 2 (:data:`EXIT_USAGE`). User errors
are a :class:`KinechainError` raised by the library, a bad argument (every numeric
argument is validated by argparse: whole numbers within named bounds, finite floats,
comma lists), and any ``OSError`` (a directory or an unwritable path given as an output,
a full disk, standard output that cannot be written). Messages name CLI flags
(``--no-check-limits``, ``--unit mm``), never the Python keywords the library's
messages name. ``--debug`` (before or after the subcommand) shows the traceback
instead.

A closed pipe on standard output (``kinechain fk tiago_dual --json | head``) is not an
error: the command stops quietly, prints nothing on stderr and exits
:data:`EXIT_BROKEN_PIPE` (141 = 128 + SIGPIPE, the status a shell reports for a Unix
tool that SIGPIPE ended, so ``set -o pipefail`` scripts see the same as with ``cat``).
Standard output is then redirected to ``os.devnull``, as Python's documentation on
SIGPIPE recommends, so the interpreter's final flush does not fail again.

A failed ``kinechain check`` or an untrusted ``resolve --allow-untrusted`` exits 1.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import re
import stat
import sys
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from kinechain.constants import MAX_MAGNITUDE, MAX_URDF_BYTES, UNIT_SCALE_M
from kinechain.errors import ConfigurationError, KinechainError, OutputPathError

__all__ = ["main"]

#: Exit codes: success, a check that failed, a user error.
EXIT_OK, EXIT_FAILED, EXIT_USAGE = 0, 1, 2

#: Exit code when standard output is a pipe its reader closed (128 + SIGPIPE).
EXIT_BROKEN_PIPE = 141

#: ``check --samples``: most random configurations per robot (the oracle is pure
#: Python: about a second per 1000 configurations of a 7-dof arm).
MAX_SAMPLES = 100_000

#: ``--seed``: seeds are whole numbers from 0 to this (numpy's 64-bit seed range).
MAX_SEED = 2**64 - 1

#: ``drift --iterations``: most iterations of one run (a Python loop of 4x4 products).
MAX_DRIFT_ITERATIONS = 1_000_000

#: ``bench --n``: most configurations (output memory is N x links x 128 bytes, twice:
#: 330 MB for Panda at this bound; N = 10^4 already amortises every per-call cost).
MAX_BENCH_N = 100_000

#: ``--joint-sigma`` [rad or m], ``--depth-sigma`` [--unit], ``--pixel-sigma`` [px]: the
#: largest one-sigma noise accepted. Far beyond any sensor; it keeps sigma^2 J J^T
#: far from float64 overflow.
MAX_SIGMA = 1e6

#: Commands whose ``--joint`` values may leave the URDF limits with ``--no-check-limits``.
_LIMIT_FLAG_COMMANDS = frozenset({"fk", "lookup", "resolve"})


# ------------------------------------------------------------- argument types
class _UsageError(Exception):
    """A bad command line (argparse's error), printed as one line."""


class _Parser(argparse.ArgumentParser):
    """An ArgumentParser whose errors are one line (no usage block) and do not exit."""

    def error(self, message: str) -> Any:  # type: ignore[override]
        if message.startswith("argument") and "expected one argument" in message:
            message += " (a value that starts with '-' goes after '=', e.g. --point=-0.1,0,0.5)"
        raise _UsageError(f"{self.prog}: error: {message}")


_INT_RE = re.compile(r"[+-]?\d+")
_FLOAT_RE = re.compile(r"[+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?")


def _short(text: str, n: int = 40) -> str:
    """``text``, or its first ``n`` characters and its length when longer."""
    return text if len(text) <= n else f"{text[:n]}... ({len(text)} characters)"


def _quote(text: str) -> str:
    """``text`` in quotes for a message, bytes that are not UTF-8 shown as ``\\xNN``."""
    text = _short(text)
    return repr(text) if text == _printable(text) else f"'{_printable(text)}'"


def _whole(text: str) -> int:
    """A whole number written in decimal digits (no ``1e3``, no ``1_000``)."""
    s = text.strip()
    if _INT_RE.fullmatch(s):
        if len(s) > 100:  # beyond every bound (and int()'s digit limit)
            raise argparse.ArgumentTypeError(f"{_short(s)} is out of range")
        return int(s)
    hint = ""
    if _FLOAT_RE.fullmatch(s) and len(s) <= 40:
        v = float(s)
        if math.isfinite(v) and v == int(v):
            hint = f" (write {int(v)})"
    raise argparse.ArgumentTypeError(f"{_quote(text)} is not a whole number{hint}")


def _int_in(lo: int, hi: int) -> Callable[[str], int]:
    """An argparse type: a whole number from ``lo`` to ``hi``."""

    def parse(text: str) -> int:
        n = _whole(text)
        if not lo <= n <= hi:
            raise argparse.ArgumentTypeError(
                f"{n} is out of range: give a whole number from {lo} to {hi}"
            )
        return n

    parse.__name__ = "whole number"
    return parse


def _int_list(lo: int, hi: int) -> Callable[[str], tuple[int, ...]]:
    """An argparse type: comma-separated whole numbers, each from ``lo`` to ``hi``."""
    one = _int_in(lo, hi)

    def parse(text: str) -> tuple[int, ...]:
        items = [p.strip() for p in text.split(",")]
        if not any(items):
            raise argparse.ArgumentTypeError(
                f"expected comma-separated whole numbers from {lo} to {hi}, got {_quote(text)}"
            )
        if "" in items:
            raise argparse.ArgumentTypeError(
                f"an empty item in {_quote(text)}; give e.g. 10,100,1000"
            )
        return tuple(one(p) for p in items)

    parse.__name__ = "list of whole numbers"
    return parse


def _number(text: str, bound: float = MAX_MAGNITUDE) -> float:
    """A finite decimal number with ``|value| <= bound`` (no ``nan``, ``inf``, ``0x..``, ``1_0``)."""
    s = text.strip()
    if not _FLOAT_RE.fullmatch(s):
        if s.lower().lstrip("+-") in {"nan", "inf", "infinity"}:
            raise argparse.ArgumentTypeError(f"{_quote(text)} is not a finite number")
        raise argparse.ArgumentTypeError(f"{_quote(text)} is not a number")
    v = float(s)
    if not abs(v) <= bound:
        raise argparse.ArgumentTypeError(f"{_short(s)} is out of range (|value| <= {bound:g})")
    return v


def _finite(text: str) -> float:
    """An argparse type: one finite number."""
    return _number(text)


_finite.__name__ = "number"


def _sigma(text: str) -> float:
    """An argparse type: a one-sigma noise from 0 to :data:`MAX_SIGMA`."""
    v = _number(text, bound=math.inf)
    if not 0.0 <= v <= MAX_SIGMA:
        raise argparse.ArgumentTypeError(
            f"{text} is out of range: give one sigma from 0 to {MAX_SIGMA:g}"
        )
    return v


def _vector(n: int, names: str) -> Callable[[str], tuple[float, ...]]:
    """An argparse type: ``n`` finite comma-separated numbers (``names``: ``X,Y,Z``)."""

    def parse(text: str) -> tuple[float, ...]:
        parts = [p.strip() for p in text.split(",")]
        try:
            values = tuple(_number(p) for p in parts)
        except argparse.ArgumentTypeError as exc:
            raise argparse.ArgumentTypeError(
                f"expected {n} finite comma-separated numbers {names}, got {_quote(text)} ({exc})"
            ) from None
        if len(values) != n:
            raise argparse.ArgumentTypeError(
                f"expected {n} finite comma-separated numbers {names}, got {_quote(text)}"
            )
        return values

    parse.__name__ = names
    return parse


def _joint_item(text: str) -> tuple[str, float]:
    """An argparse type: ``NAME=VALUE`` with a finite VALUE."""
    name, sep, value = text.partition("=")
    if not sep or not name.strip():
        raise argparse.ArgumentTypeError(f"expected NAME=VALUE, got {_quote(text)}")
    try:
        return name.strip(), _number(value)
    except argparse.ArgumentTypeError as exc:
        raise argparse.ArgumentTypeError(f"{name.strip()}: {exc}") from None


def _names(text: str) -> tuple[str, ...]:
    """An argparse type: comma-separated names, none empty."""
    items = [p.strip() for p in text.split(",")]
    if not any(items):
        raise argparse.ArgumentTypeError(f"expected comma-separated names, got {_quote(text)}")
    if "" in items:
        raise argparse.ArgumentTypeError(f"an empty name in {_quote(text)}")
    return tuple(items)


def _utf8(text: str) -> str:
    """An argparse type: text that is valid UTF-8 (the shell passes bytes; a page is UTF-8)."""
    try:
        text.encode("utf-8")
    except UnicodeEncodeError:
        raise argparse.ArgumentTypeError(f"{_quote(text)} is not valid UTF-8 text") from None
    return text


def _unit(text: str) -> str:
    """An argparse type: a length unit kinechain knows."""
    if text not in UNIT_SCALE_M:
        raise argparse.ArgumentTypeError(
            f"{_quote(text)} is not a length unit; valid units: {', '.join(sorted(UNIT_SCALE_M))}"
        )
    return text


_FILE_KINDS = (
    (stat.S_ISCHR, "a character device"),
    (stat.S_ISBLK, "a block device"),
    (stat.S_ISFIFO, "a FIFO"),
    (stat.S_ISSOCK, "a socket"),
)


def _path_text(text: str) -> str:
    if not text:
        raise argparse.ArgumentTypeError("an empty path")
    if "\0" in text:
        raise argparse.ArgumentTypeError(f"{_quote(text)} contains a NUL byte")
    return text


def _output_file(text: str) -> str:
    """An argparse type: a new path or an existing regular file, in a writable directory."""
    path = Path(_path_text(text))
    shown = _printable(text)
    try:
        st = path.stat()
    except FileNotFoundError:
        st = None
    except OSError as exc:
        raise argparse.ArgumentTypeError(f"{shown}: {exc.strerror}") from None
    if st is not None and stat.S_ISDIR(st.st_mode):
        raise argparse.ArgumentTypeError(
            f"{shown} is a directory; give a file path (e.g. {_printable(str(path / 'out'))}...)"
        )
    for test, kind in _FILE_KINDS:
        if st is not None and test(st.st_mode):
            raise argparse.ArgumentTypeError(
                f"{shown} is {kind}, not a regular file; give a new path or a regular file"
            )
    parent = path.absolute().parent
    if not parent.is_dir():
        raise argparse.ArgumentTypeError(f'directory "{_printable(str(parent))}" does not exist')
    if not os.access(parent, os.W_OK):
        raise argparse.ArgumentTypeError(f'directory "{_printable(str(parent))}" is not writable')
    return text


def _directory(text: str) -> str:
    """An argparse type: an existing directory."""
    path = Path(_path_text(text))
    if not path.is_dir():
        what = "is not a directory" if path.exists() else "does not exist"
        raise argparse.ArgumentTypeError(f'directory "{_printable(text)}" {what}')
    return text


# --------------------------------------------------------------------- output
def _printable(text: str) -> str:
    """``text`` with bytes that are not UTF-8 (argv's surrogates) shown as ``\\xNN``."""
    try:
        raw = text.encode("utf-8", "surrogateescape")
    except UnicodeEncodeError:
        return text.encode("utf-8", "backslashreplace").decode("utf-8")
    return raw.decode("utf-8", "backslashreplace")


class _StdoutError(Exception):
    """Writing to standard output failed; ``error`` is the ``OSError``."""

    def __init__(self, error: OSError) -> None:
        super().__init__(str(error))
        self.error = error


class _GuardedStdout:
    """``sys.stdout`` while a command runs: a failed write or flush becomes a
    :class:`_StdoutError` (so it is told apart from a failed output file), and text
    the stream cannot encode is written with ``\\xNN`` escapes instead of failing."""

    def __init__(self, stream: Any) -> None:
        self._stream = stream

    def write(self, text: str) -> int:
        try:
            try:
                return self._stream.write(text)
            except UnicodeEncodeError:
                encoding = getattr(self._stream, "encoding", None) or "utf-8"
                safe = _printable(text).encode(encoding, "backslashreplace").decode(encoding)
                return self._stream.write(safe)
        except OSError as exc:
            raise _StdoutError(exc) from exc

    def flush(self) -> None:
        try:
            self._stream.flush()
        except OSError as exc:
            raise _StdoutError(exc) from exc

    def __getattr__(self, name: str) -> Any:
        return getattr(self._stream, name)


def _silence(stream: Any) -> None:
    """Point ``stream``'s file descriptor at ``os.devnull``: what is still buffered for
    it (flushed at interpreter exit) then goes nowhere instead of failing again."""
    try:
        fd = stream.fileno()
        devnull = os.open(os.devnull, os.O_WRONLY)
    except (AttributeError, OSError, ValueError):
        return  # not a real file (an in-process capture): nothing is flushed at exit
    os.dup2(devnull, fd)
    os.close(devnull)


def _say(line: str) -> None:
    """One line on stderr; a stderr that cannot be written is not an error of its own."""
    if sys.stderr is None:
        return
    try:
        print(_printable(line), file=sys.stderr, flush=True)
    except (OSError, ValueError):
        pass


def _print_json(obj: Any) -> None:
    print(json.dumps(obj, indent=2, allow_nan=False))


#: Library messages name Python keywords; the CLI names its flags. (pattern, replacement,
#: commands it applies to or None for all).
_TRANSLATIONS: tuple[tuple[re.Pattern[str], str, frozenset[str] | None], ...] = (
    (re.compile(r"pass check_limits=False"), "pass --no-check-limits", _LIMIT_FLAG_COMMANDS),
    (
        re.compile(r"; pass check_limits=False to accept it"),
        " (kinechain snapshot draws configurations within the limits only)",
        None,
    ),
    (re.compile(r"unit=[\"'](\w+)[\"']"), r"--unit \1", None),
    (re.compile(r"meshes=[\"'](\w+)[\"']"), r"--meshes \1", None),
    (
        re.compile(r"Pass allow_untrusted=True to get the result with trusted=False"),
        "Pass --allow-untrusted to print it anyway (exit 1)",
        frozenset({"resolve"}),
    ),
    (
        re.compile(r"Pass allow_untrusted=True to get the result with trusted=False"),
        "kinechain snapshot draws trusted detections only",
        None,
    ),
    (re.compile(r"allow_untrusted=True"), "--allow-untrusted", None),
    (re.compile(r"\b(joint|depth|pixel)_sigma\b"), r"--\1-sigma", None),
    (
        re.compile(r"\(pass max_bytes=\.\.\. to read_urdf to raise it\)"),
        f"(the CLI reads URDF files up to {MAX_URDF_BYTES} bytes)",
        None,
    ),
    (
        re.compile(r"load with floating_base=True"),
        "load it from Python with kinechain.load(path, floating_base=True)",
        None,
    ),
    (
        re.compile(r"\(attach it with intrinsics=CameraIntrinsics\(\.\.\.\)\)"),
        "(give its detections as --point X,Y,Z in the sensor frame instead)",
        None,
    ),
    (re.compile(r"mesh_roots=\[[\"']([^\"']*)[\"']\]"), r"--mesh-root \1", None),
    (re.compile(r"mesh_roots=(\[[^\]]*\]|\S+)?"), "--mesh-root DIR", None),
    (re.compile(r"or strict=False to"), "or leave out --strict to", None),
    (re.compile(r"strict=True"), "--strict", None),
    (re.compile(r"strict=False"), "no --strict", None),
)


def _cli_message(text: str, command: str | None) -> str:
    """A library message in the CLI's words: flags instead of Python keywords."""
    for pattern, repl, commands in _TRANSLATIONS:
        if commands is None or command in commands:
            text = pattern.sub(repl, text)
    return " ".join(text.split())  # one line, whatever the message held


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


def _os_message(exc: OSError, args: argparse.Namespace | None) -> str:
    """An ``OSError`` as one line naming the path, and the flag when it is (or sits
    beside, or inside) the command's output path."""
    reason = exc.strerror or str(exc)
    names = [os.fsdecode(n) for n in (exc.filename2, exc.filename) if n is not None]
    if not names:
        return reason
    output = _output_flag(args)
    for name in names:
        absolute = os.path.abspath(name)
        if output is None:
            break
        flag, target = output
        if absolute == target:
            return f"{flag} {_printable(target)}: {reason}"
        if os.path.dirname(absolute) in (target, os.path.dirname(target)):
            return f"{flag} {_printable(target)}: cannot write {_printable(name)}: {reason}"
    return f"{_printable(names[0])}: {reason}"


def _kinechain_message(exc: KinechainError, args: argparse.Namespace | None) -> str:
    """A library error in the CLI's words; an output-path error names its flag."""
    command = getattr(args, "command", None)
    text = _cli_message(str(exc), command)
    output = _output_flag(args)
    if isinstance(exc, OutputPathError) and output is not None and output[0] not in text:
        text = f"{output[0]}: {text}"
    return text


# ---------------------------------------------------------------- joint values
def _joint_values(robot: Any, args: argparse.Namespace) -> dict[str, float]:
    """``--joint`` values by name [rad] or [m]; with ``--degrees`` angles convert from degrees."""
    joints: dict[str, float] = {}
    for name, value in args.joint or ():
        if name in joints and joints[name] != value:
            raise ConfigurationError(
                f"--joint {name} is given twice ({joints[name]:g} and {value:g}); give each "
                "joint once"
            )
        joints[name] = value
    if getattr(args, "degrees", False):
        for name, value in joints.items():
            info = robot.joints.get(name)
            if info is None or info.type != "prismatic":
                joints[name] = math.radians(value)
    return joints


def _check_limits(args: argparse.Namespace) -> bool:
    return not getattr(args, "no_check_limits", False)


def _used_joints(
    robot: Any, joints: dict[str, float], args: argparse.Namespace
) -> dict[str, float]:
    values = robot.values(joints, check_limits=_check_limits(args))
    return dict(zip(robot.joint_names, values.tolist()))


def _pose_json(T: Any) -> dict[str, Any]:
    return {
        "matrix": np.asarray(T.matrix).tolist(),
        "translation": np.asarray(T.translation).tolist(),
        "quaternion_xyzw": T.quaternion_xyzw().tolist(),
    }


def _add_joint_args(p: argparse.ArgumentParser, limits_flag: bool = True) -> None:
    p.add_argument(
        "--joint",
        action="append",
        type=_joint_item,
        metavar="NAME=VALUE",
        help="joint value [rad] or [m]; repeat for several joints (others stay at neutral)",
    )
    p.add_argument("--degrees", action="store_true", help="--joint angles are in degrees")
    if limits_flag:
        p.add_argument(
            "--no-check-limits",
            action="store_true",
            help="accept --joint values outside the URDF limits",
        )


def _load(name: str) -> Any:
    from kinechain.robot.model import load

    return load(name)


# ----------------------------------------------------------------- subcommands
def _cmd_tour(args: argparse.Namespace) -> int:
    from .tour import run_tour

    return run_tour(out_dir=args.out_dir, robot_name=args.robot)


def _cmd_robots(args: argparse.Namespace) -> int:
    from kinechain.robot.model import load
    from kinechain.robot.registry import registry

    rows, failed = [], []
    for name, entry in registry().items():
        try:
            robot = load(name)
        except KinechainError as exc:
            failed.append({"name": name, "source": entry.source, "reason": str(exc)})
            continue
        rows.append(
            {
                "name": name,
                "dof": robot.dof,
                "links": len(robot.link_names),
                "floating_base": robot.floating_base,
                "source": entry.source,
                "description": entry.description,
            }
        )
    if args.json:
        _print_json({"robots": rows, "failed": failed})
        return EXIT_OK
    w = max([len(r["name"]) for r in rows] + [4])
    print(f"{'name':<{w}}  {'dof':>3}  {'links':>5}  {'floating':>8}  source")
    for r in rows:
        print(
            f"{r['name']:<{w}}  {r['dof']:>3}  {r['links']:>5}  "
            f"{'yes' if r['floating_base'] else 'no':>8}  {r['source']}"
        )
    for f in failed:
        print(f"{f['name']}: cannot be loaded: {f['reason']}")
    print(f"{len(rows)} robots load, {len(failed)} cannot")
    return EXIT_OK


def _cmd_fk(args: argparse.Namespace) -> int:
    robot = _load(args.robot)
    joints = _joint_values(robot, args)
    poses = robot.fk(joints, check_limits=_check_limits(args))
    names = list(args.frames) if args.frames else list(robot.link_names)
    frames = {n: poses[n] for n in names}
    if args.json:
        _print_json(
            {
                "robot": robot.name,
                "base_frame": robot.base_frame,
                "unit": "m",
                "joints": _used_joints(robot, joints, args),
                "frames": {n: _pose_json(T) for n, T in frames.items()},
            }
        )
        return EXIT_OK
    print(f"{robot.name}: poses in {robot.base_frame} [m]")
    w = max(len(n) for n in frames)
    for n, T in frames.items():
        x, y, z = T.translation
        qx, qy, qz, qw = T.quaternion_xyzw()
        print(
            f"  {n:<{w}}  xyz ({x:+.6f}, {y:+.6f}, {z:+.6f})  "
            f"quat_xyzw ({qx:+.6f}, {qy:+.6f}, {qz:+.6f}, {qw:+.6f})"
        )
    return EXIT_OK


def _cmd_lookup(args: argparse.Namespace) -> int:
    robot = _load(args.robot)
    joints = _joint_values(robot, args)
    T = robot.transform(args.target, args.source, joints, check_limits=_check_limits(args))
    if args.json:
        _print_json(
            {
                "robot": robot.name,
                "target": args.target,
                "source": args.source,
                "unit": "m",
                "joints": _used_joints(robot, joints, args),
                **_pose_json(T),
            }
        )
        return EXIT_OK
    print(T)
    print(np.array2string(np.asarray(T.matrix), precision=6, suppress_small=True))
    return EXIT_OK


def _progress(line: str) -> None:
    """A progress line on stderr; a stderr that cannot be written does not stop the work."""
    if sys.stderr is not None:
        try:
            print(line, file=sys.stderr, flush=True)
        except (OSError, ValueError):
            pass


def _check_rows(args: argparse.Namespace) -> tuple[list[Any], list[dict[str, str]]]:
    """Load the robots to check (every named one first: a bad name fails before any
    work), then check each; returns the reports and the registry robots skipped."""
    from kinechain.robot.model import load
    from kinechain.robot.registry import registry
    from kinechain.verify.check import check

    if args.all and args.robot:
        raise ConfigurationError("name robots to check or pass --all, not both")
    names = list(registry()) if args.all else list(args.robot)
    if not names:
        raise ConfigurationError("name robots to check, or pass --all")
    loaded: dict[str, Any] = {} if args.all else {n: load(n) for n in names}
    rows, skipped = [], []
    progress = args.json or len(names) > 1
    for i, name in enumerate(names, 1):
        if progress:
            _progress(f"[{i}/{len(names)}] {name}")
        robot = loaded.get(name)
        if robot is None:
            try:
                robot = load(name)
            except KinechainError as exc:
                skipped.append({"robot": name, "reason": str(exc)})
                continue
        rows.append(check(robot, samples=args.samples, seed=args.seed))
    return rows, skipped


def _cmd_check(args: argparse.Namespace) -> int:
    rows, skipped = _check_rows(args)
    passed = all(r.passed for r in rows)
    if args.json:
        _print_json({"robots": [r.to_dict() for r in rows], "skipped": skipped, "passed": passed})
        return EXIT_OK if passed else EXIT_FAILED
    w = max([len(r.robot) for r in rows] + [5])
    print(
        f"{'robot':<{w}}  {'dof':>3}  {'links':>5}  {'samples':>7}  "
        f"{'max |dt| [m]':>12}  {'max |dR| [rad]':>14}  verdict"
    )
    for r in rows:
        print(
            f"{r.robot:<{w}}  {r.dof:>3}  {r.links:>5}  {r.samples:>7}  "
            f"{r.max_translation_error:>12.2e}  {r.max_rotation_error:>14.2e}  "
            f"{'pass' if r.passed else 'FAIL'}"
        )
    for s in skipped:
        print(f"{s['robot']}: not checked, cannot be loaded: {s['reason']}")
    for r in rows:
        if not r.passed:
            print(
                f"{r.robot}: FAILED at link {r.worst_link} (first failing link "
                f"{r.first_failing_link}) with joints {dict(r.worst_configuration)}"
            )
    print(f"{sum(r.passed for r in rows)}/{len(rows)} robots pass (tolerances 1e-9 m, 1e-9 rad)")
    return EXIT_OK if passed else EXIT_FAILED


def _cmd_drift(args: argparse.Namespace) -> int:
    from kinechain.verify.drift import plot, run_lab

    report = run_lab(iterations=args.iterations, seed=args.seed)
    if args.plot:
        plot(report, args.plot)
    if args.json:
        _print_json(report.to_dict())
    else:
        print(report.table())
        if args.plot:
            print(f"plot: {args.plot}")
    return EXIT_OK


def _cmd_bench(args: argparse.Namespace) -> int:
    from kinechain.batch.fk import bench

    result = bench(args.robot, args.n)
    if args.json:
        _print_json(result)
        return EXIT_OK
    numba = "numba" if result["numba"] else "numba not installed"
    print(
        f"{result['robot']}: {result['links']} links, {result['dof']} dof, "
        f"N = {result['n']}, {numba}, {result['threads']} thread(s); µs per configuration"
    )
    for name, us in result["us_per_config"].items():
        print(f"  {name:28s} " + ("n/a (not installed)" if us is None else f"{us:10.3f}"))
    for name, ratio in result["ratios"].items():
        print(f"  {name:40s} {ratio:8.1f}x")
    return EXIT_OK


def _snapshot_points(robot: Any, joints: dict[str, float], args: argparse.Namespace) -> Any:
    """The detections in the base frame [m] (``None`` without ``--point``) and the ghost."""
    from kinechain.snapshots.page import wrong_order_ghost

    given = np.array(args.point or (), dtype=float).reshape(-1, 3)
    if args.ghost and not args.sensor:
        raise ConfigurationError("--ghost needs --sensor: the ghost composes the sensor's chain")
    if args.sensor and not len(given):
        raise ConfigurationError("--sensor needs at least one --point X,Y,Z (in the sensor frame)")
    points = ghost = None
    if args.sensor and args.sensor in robot.sensors and hasattr(robot, "resolve"):
        points = robot.resolve(given, sensor=args.sensor, joints=joints).points
    elif args.sensor:
        points = robot.transform(robot.base_frame, args.sensor, joints).apply(given)
    elif len(given):
        points = given
    if args.ghost:
        ghost = wrong_order_ghost(robot, joints, args.sensor, given)
    return points, ghost


def _cmd_snapshot(args: argparse.Namespace) -> int:
    from kinechain.snapshots.page import snapshot

    robot = _load(args.robot)
    joints = _joint_values(robot, args)
    points, ghost = _snapshot_points(robot, joints, args)
    snap = snapshot(
        robot,
        joints,
        args.output,
        frames=list(args.frames or ()),
        points=points,
        ghost=ghost,
        title=args.title,
        meshes=args.meshes,
        mesh_roots=list(args.mesh_root or ()),
        strict=args.strict,
    )
    for warning in snap.warnings:
        _say(f"warning: {_cli_message(warning, 'snapshot')}")
    if args.json:
        _print_json(
            {
                "path": str(snap.path),
                "size_bytes": snap.size_bytes,
                "meshes": snap.meshes,
                "objects": snap.objects,
                "seconds": snap.seconds,
                "warnings": list(snap.warnings),
            }
        )
    else:
        print(f"{snap.path} ({snap.size_bytes} bytes)")
    return EXIT_OK


def _resolve_kwargs(args: argparse.Namespace, joints: dict[str, float]) -> dict[str, Any]:
    if bool(args.point) == bool(args.pixel):
        raise ConfigurationError(
            "resolve takes detections as --point X,Y,Z or as --pixel U,V with --depth D "
            "(each repeatable), not both and not neither"
        )
    if args.point and (args.depth_sigma is not None or args.pixel_sigma is not None):
        raise ConfigurationError("--depth-sigma and --pixel-sigma go with --pixel detections")
    if args.point and args.depth:
        raise ConfigurationError("--depth goes with --pixel; a --point carries its own z")
    kwargs: dict[str, Any] = {
        "sensor": args.sensor,
        "joints": joints,
        "target": args.target,
        "unit": args.unit,
        "allow_untrusted": args.allow_untrusted,
        "check_limits": _check_limits(args),
    }
    if args.joint_sigma is not None:
        kwargs["joint_sigma"] = args.joint_sigma
    if args.pixel and (args.depth_sigma is not None or args.pixel_sigma is not None):
        kwargs["depth_sigma"] = args.depth_sigma or 0.0
        kwargs["pixel_sigma"] = args.pixel_sigma or 0.0
    return kwargs


def _resolve(robot: Any, args: argparse.Namespace, joints: dict[str, float]) -> Any:
    kwargs = _resolve_kwargs(args, joints)
    if args.point:
        return robot.resolve(np.array(args.point, dtype=float), **kwargs)
    uv = np.array(args.pixel, dtype=float)
    depths = list(args.depth or ())
    if len(depths) not in (1, len(uv)):
        raise ConfigurationError(
            f"give one --depth for every --pixel, or one for all: got {len(uv)} "
            f"pixel(s) and {len(depths)} depth(s)"
        )
    depth = np.array(depths) if len(depths) == len(uv) else depths[0]
    return robot.resolve_pixels(uv, depth, **kwargs)


def _cmd_resolve(args: argparse.Namespace) -> int:
    from kinechain.constants import ROUND_TRIP_TOLERANCE_M

    robot = _load(args.robot)
    joints = _joint_values(robot, args)
    res = _resolve(robot, args, joints)
    rows = np.atleast_2d(res.points).tolist()
    eps = res.round_trip_error
    cov = None if res.covariance is None else np.reshape(res.covariance, (-1, 3, 3))
    if args.json:
        _print_json(
            {
                "robot": robot.name,
                "sensor": res.sensor,
                "target": res.frame,
                "unit": "m",
                "input_unit": args.unit,
                "joints": _used_joints(robot, joints, args),
                "points": rows,
                "round_trip_error": eps if math.isfinite(eps) else None,
                "trusted": res.trusted,
                **({"covariance": cov.tolist()} if cov is not None else {}),
            }
        )
        return EXIT_OK if res.trusted else EXIT_FAILED
    print(f"{robot.name}: {len(rows)} detection(s) from {res.sensor} in {res.frame} [m]")
    for i, (x, y, z) in enumerate(rows):
        print(f"  [{i}] ({x:+.6f}, {y:+.6f}, {z:+.6f})")
    if cov is not None:
        sig = np.sqrt(np.diagonal(cov, axis1=1, axis2=2))
        for i, (sx, sy, sz) in enumerate(sig):
            print(f"  [{i}] 1-sigma ({sx:.6f}, {sy:.6f}, {sz:.6f}) m")
    verdict = "trusted" if res.trusted else "NOT trusted"
    print(f"round-trip error {eps:.3e} m: {verdict} (tolerance {ROUND_TRIP_TOLERANCE_M:g} m)")
    return EXIT_OK if res.trusted else EXIT_FAILED


# ---------------------------------------------------------------------- parser
def _common() -> argparse.ArgumentParser:
    """Options every subcommand takes after its name too (``kinechain fk ur5 --debug``)."""
    common = argparse.ArgumentParser(add_help=False)
    common.add_argument(
        "--debug",
        action="store_true",
        default=argparse.SUPPRESS,  # keeps a --debug given before the subcommand
        help="show the traceback of an error",
    )
    return common


def _add_point_args(p: argparse.ArgumentParser, help_text: str) -> None:
    p.add_argument(
        "--point", action="append", type=_vector(3, "X,Y,Z"), metavar="X,Y,Z", help=help_text
    )


def _add_simple_commands(sub: Any, common: argparse.ArgumentParser) -> None:
    p = sub.add_parser(
        "tour",
        parents=[common],
        help="the guided tour: worked example, robot FK, oracle, sensor",
    )
    p.add_argument("--robot", default=None, help="robot for the tour (default: the tour's arm)")
    p.add_argument(
        "--out-dir", type=_directory, default=".", help="where the tour writes its snapshot"
    )
    p.set_defaults(func=_cmd_tour)

    p = sub.add_parser("robots", parents=[common], help="list the registry robots")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=_cmd_robots)

    p = sub.add_parser("fk", parents=[common], help="poses of frames in the base frame")
    p.add_argument("robot", metavar="ROBOT|URDF_PATH")
    _add_joint_args(p)
    p.add_argument("--frames", type=_names, help="comma-separated frames (default: every link)")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=_cmd_fk)

    p = sub.add_parser("lookup", parents=[common], help="T_TARGET_SOURCE between two frames")
    p.add_argument("robot", metavar="ROBOT|URDF_PATH")
    p.add_argument("target")
    p.add_argument("source")
    _add_joint_args(p)
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=_cmd_lookup)

    p = sub.add_parser(
        "check", parents=[common], help="cross-check robots against the independent oracle"
    )
    p.add_argument("robot", nargs="*", metavar="ROBOT")
    p.add_argument("--all", action="store_true", help="every registry robot")
    p.add_argument(
        "--samples",
        type=_int_in(0, MAX_SAMPLES),
        default=20,
        help=f"random configurations per robot, 0 to {MAX_SAMPLES} (default 20)",
    )
    p.add_argument("--seed", type=_int_in(0, MAX_SEED), default=0, help="0 to 2^64-1")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=_cmd_check)

    p = sub.add_parser(
        "drift", parents=[common], help="the drift lab: T = T @ T @ inv(T) off SO(3)"
    )
    p.add_argument(
        "--iterations",
        type=_int_list(1, MAX_DRIFT_ITERATIONS),
        default=(10, 100, 1000),
        help=f"comma-separated counts, each 1 to {MAX_DRIFT_ITERATIONS} (default 10,100,1000)",
    )
    p.add_argument("--seed", type=_int_in(0, MAX_SEED), default=0, help="0 to 2^64-1")
    p.add_argument(
        "--plot",
        type=_output_file,
        metavar="FILE.png",
        help="draw the curves (needs kinechain[plot])",
    )
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=_cmd_drift)

    p = sub.add_parser(
        "bench", parents=[common], help="time batched FK (fk_batch) against Pinocchio's loop"
    )
    p.add_argument("robot", nargs="?", default="panda", metavar="ROBOT")
    p.add_argument(
        "--n",
        type=_int_in(1, MAX_BENCH_N),
        default=10_000,
        help=f"configurations, 1 to {MAX_BENCH_N} (default 10000)",
    )
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=_cmd_bench)


def _add_snapshot(sub: Any, common: argparse.ArgumentParser) -> None:
    p = sub.add_parser(
        "snapshot",
        parents=[common],
        help="a self-contained HTML page of the robot (opens offline)",
    )
    p.add_argument("robot", metavar="ROBOT|URDF_PATH")
    _add_joint_args(p, limits_flag=False)
    p.add_argument("--frames", type=_names, help="comma-separated frames drawn as labelled triads")
    _add_point_args(p, "a detection [m], in --sensor's frame (else in the base frame); repeatable")
    p.add_argument("--sensor", help="the frame the --point detections are given in")
    p.add_argument(
        "--ghost", action="store_true", help="also draw the detections composed in the wrong order"
    )
    p.add_argument("--meshes", choices=("visual", "collision", "shapes"), default="visual")
    p.add_argument(
        "--mesh-root",
        action="append",
        type=_directory,
        metavar="DIR",
        help="a directory meshes may also be read from (besides the robot's own); repeatable",
    )
    p.add_argument(
        "--strict",
        action="store_true",
        help="refuse a mesh that cannot be embedded instead of drawing a stand-in",
    )
    p.add_argument("--title", type=_utf8, help="page title")
    p.add_argument("-o", "--output", required=True, type=_output_file, metavar="FILE.html")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=_cmd_snapshot)


def _add_resolve(sub: Any, common: argparse.ArgumentParser) -> None:
    p = sub.add_parser(
        "resolve",
        parents=[common],
        help="sensor detections (points or pixels with depth) in a target frame",
    )
    p.add_argument("robot", metavar="ROBOT|URDF_PATH")
    p.add_argument("--sensor", required=True, help="the sensor the detections come from")
    _add_point_args(p, "a detection in the sensor frame, in --unit; repeatable")
    p.add_argument(
        "--pixel",
        action="append",
        type=_vector(2, "U,V"),
        metavar="U,V",
        help="a pixel detection [px] of a camera sensor (needs --depth); repeatable",
    )
    p.add_argument(
        "--depth",
        action="append",
        type=_finite,
        metavar="D",
        help="depth along the optical axis, in --unit: one per --pixel, or one for all",
    )
    p.add_argument("--unit", type=_unit, default="m", help="unit of --point / --depth: m, cm or mm")
    p.add_argument("--target", help="frame to resolve into (default: the base frame)")
    _add_joint_args(p)
    p.add_argument(
        "--allow-untrusted",
        action="store_true",
        help="print an untrusted result (exit 1) instead of failing",
    )
    p.add_argument(
        "--joint-sigma", type=_sigma, metavar="S", help="joint noise, one sigma [rad or m]"
    )
    p.add_argument(
        "--depth-sigma", type=_sigma, metavar="S", help="depth noise, one sigma, in --unit"
    )
    p.add_argument("--pixel-sigma", type=_sigma, metavar="S", help="pixel noise, one sigma [px]")
    p.add_argument(
        "--json", action="store_true", help="JSON, with the covariance when noise is given"
    )
    p.set_defaults(func=_cmd_resolve)


def _build_parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="kinechain",
        description="Frame-labelled SE(3) chains and forward kinematics on Pinocchio.",
    )
    parser.add_argument("--debug", action="store_true", help="show the traceback of an error")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    common = _common()
    _add_simple_commands(sub, common)
    _add_snapshot(sub, common)
    _add_resolve(sub, common)
    from .cli_data import add_data_commands  # dataset poses, log resolve

    add_data_commands(sub)
    return parser


# ------------------------------------------------------------------------ main
def _split_debug(argv: Sequence[str]) -> tuple[list[str], bool]:
    """``argv`` without ``--debug``, and whether it was there: ``--debug`` is taken anywhere
    before a ``--``, before or after the subcommand (the subcommands list it in ``--help``)."""
    argv = list(argv)
    end = argv.index("--") if "--" in argv else len(argv)
    kept = [a for a in argv[:end] if a != "--debug"] + argv[end:]
    return kept, len(kept) != len(argv)


def _run(argv: list[str], state: dict[str, Any]) -> int:
    """Parse and run; ``state`` receives the parsed namespace for error messages."""
    parser = _build_parser()
    try:
        args, extra = parser.parse_known_args(argv)
    except SystemExit as exc:  # --help printed its text
        return exc.code if isinstance(exc.code, int) else EXIT_USAGE
    if extra:
        shown = " ".join(_printable(a) for a in extra)
        raise _UsageError(f"kinechain {args.command}: error: unrecognized arguments: {shown}")
    state["args"] = args
    return int(args.func(args))


def main(argv: Sequence[str] | None = None) -> int:
    """Run the CLI; returns the exit code (0 ok, 1 a check failed, 2 a user error,
    141 standard output closed by its reader). See the module docstring."""
    argv, debug = _split_debug(sys.argv[1:] if argv is None else argv)
    state: dict[str, Any] = {"args": None, "debug": debug}
    real_stdout = sys.stdout
    if real_stdout is not None:
        sys.stdout = _GuardedStdout(real_stdout)  # type: ignore[assignment]
    try:
        code = _run(argv, state)
        if sys.stdout is not None:
            sys.stdout.flush()
        return code
    except _UsageError as exc:
        _say(str(exc))
        return EXIT_USAGE
    except _StdoutError as exc:
        if state["debug"]:
            raise exc.error from None
        _silence(real_stdout)
        if isinstance(exc.error, BrokenPipeError):
            return EXIT_BROKEN_PIPE
        reason = exc.error.strerror or str(exc.error)
        _say(f"{_prefix(state)}: error: cannot write to standard output: {reason}")
        return EXIT_USAGE
    except KinechainError as exc:
        if state["debug"]:
            raise
        _say(f"{_prefix(state)}: error: {_kinechain_message(exc, state['args'])}")
        return EXIT_USAGE
    except OSError as exc:
        if state["debug"]:
            raise
        _say(f"{_prefix(state)}: error: {_os_message(exc, state['args'])}")
        return EXIT_USAGE
    finally:
        if real_stdout is not None:
            sys.stdout = real_stdout


def _prefix(state: dict[str, Any]) -> str:
    command = getattr(state["args"], "command", None)
    return f"kinechain {command}" if command else "kinechain"


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
