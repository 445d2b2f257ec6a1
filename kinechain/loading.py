"""``kinechain.load``: a robot from a registry name, a URDF or xacro file, or URDF text.

This face may use every layer: it reads the URDF (:mod:`kinechain.urdf.reader`), expands
xacro (:mod:`kinechain.urdf.xacro_files`), reads the SRDF (:mod:`kinechain.urdf.srdf`),
builds the :class:`~kinechain.robot.model.Robot`, and attaches a registry robot's declared
sensors (``robots/sensors.json``: :func:`attach_declared_sensors`).
"""

from __future__ import annotations

import dataclasses
import os
import stat
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any, NamedTuple

from kinechain.camera.cameras import CameraIntrinsics
from kinechain.checks import file_kind, path_text
from kinechain.errors import RobotNotFoundError, URDFError, XacroError, suggest, warn
from kinechain.layout.joint_types import value_names
from kinechain.mjcf.reader import read_mjcf
from kinechain.mjcf.xml_tree import looks_like_mjcf
from kinechain.robot.model import Robot
from kinechain.robot.registry import RobotEntry, get_entry, registry
from kinechain.transform import Transform
from kinechain.urdf.reader import UrdfRobot, read_urdf
from kinechain.urdf.srdf import Srdf, find_srdf, read_srdf
from kinechain.urdf.srdf_states import urdf_named_configurations
from kinechain.urdf.xacro_files import (
    PackageDirs,
    is_xacro_path,
    package_search_dirs,
    xacro_expansion,
    xacro_sign,
)

__all__ = ["FORMATS", "Reading", "RobotFormat", "attach_sensor_declarations", "load"]

#: The source name of a URDF read from text (kinechain.urdf.reader).
_TEXT_SOURCE = "<string>"


def _path_kind(text: str) -> str | None:
    """``"file"`` for a regular file (symlinks followed), what else it is for another
    existing path (``"a directory"``, ``"a FIFO (named pipe)"`` ...), ``"link"`` for a
    symlink whose target is missing, ``None`` when nothing is there. Only ``stat``:
    nothing is opened, so a FIFO cannot block."""
    try:
        mode = os.stat(text).st_mode
    except (OSError, ValueError):  # missing, a name too long for the file system, a NUL byte
        try:
            return "link" if os.path.lexists(text) else None
        except ValueError:  # pragma: no cover - a NUL byte
            return None
    if stat.S_ISREG(mode):
        return "file"
    return file_kind(mode)


def _not_found(text: str) -> RobotNotFoundError:
    """Neither a registry name nor a file: name the nearest registry robots."""
    if os.sep in text or text.endswith(tuple(x for f in FORMATS for x in f.suffixes)):
        return RobotNotFoundError(f'URDF file "{text}" does not exist')
    close = suggest(text, registry())
    hint = ("; did you mean " + " or ".join(f'"{c}"' for c in close) + "?") if close else ""
    return RobotNotFoundError(
        f'Robot "{text}" is neither a registry robot nor a URDF file{hint} '
        "(`kinechain robots` lists the registry)"
    )


def _source(text: str) -> tuple[str | Path, RobotEntry | None]:
    """What to read for ``name_or_path``: XML text, a registry entry's file, or a path."""
    if text.lstrip("\ufeff \t\r\n").startswith("<"):
        return text, None
    if text in registry():
        entry = get_entry(text)
        return entry.urdf, entry
    kind = _path_kind(text)
    if kind in ("file", "link"):  # a dangling link: read_urdf says what it is
        return Path(text), None
    if kind is not None:
        hint = (
            "; pass the path of the .urdf file inside it"
            if kind == "a directory"
            else "; kinechain reads a URDF only from a regular file (or pass the XML text)"
        )
        raise RobotNotFoundError(f'"{text}" is {kind}, not a URDF file{hint}')
    raise _not_found(text)


class Reading(NamedTuple):
    """What a format's reader returns: the validated URDF tree, the reading's own warnings,
    the package directories it learnt (xacro's ``$(find ...)`` roots), searched for meshes;
    and, for a format that says so, whether the robot has a floating base (``None``: the
    caller's choice, default False) and the sensors it declares (``robots/sensors.json``'s
    form: :func:`attach_sensor_declarations`). A reader may return the first three as a
    plain tuple."""

    urdf: UrdfRobot
    warnings: tuple[str, ...] = ()
    package_dirs: tuple[Path, ...] = ()
    floating_base: bool | None = None
    sensors: tuple[Mapping[str, Any], ...] = ()


@dataclass(frozen=True)
class RobotFormat:
    """A robot file format :func:`load` reads: one reader plus its row in :data:`FORMATS`.

    Attributes:
        name: what messages call the format (``"xacro"``).
        suffixes: the file name endings it claims (lower case, ``".xacro"``).
        claims: ``claims(source, xacro_args) -> bool``: whether this format reads
            ``source`` (a ``Path`` to a regular file, or XML text as a ``str``).
        read: ``read(source, xacro_args, package_dirs) -> Reading``.
    """

    name: str
    suffixes: tuple[str, ...]
    claims: Callable[[str | Path, Mapping[str, Any] | None], bool]
    read: Callable[[str | Path, Mapping[str, Any] | None, PackageDirs | None], Reading]


def _read_urdf(
    source: str | Path, xacro_args: Mapping[str, Any] | None, package_dirs: PackageDirs | None
) -> Reading:
    """A plain URDF. One that holds unexpanded xacro is refused: expanding runs its code,
    which nobody asked for."""
    urdf = read_urdf(source)
    sign = xacro_sign(urdf.text)
    if sign is not None:
        raise XacroError(
            f"{urdf.source}:{sign[0]}: the file holds unexpanded xacro ({sign[1]}) but is "
            "not named .xacro, and expanding xacro runs the file's code; if you trust it, "
            "pass xacro_args={} (or its arguments) to expand it"
        )
    return urdf, (), ()


def _read_xacro(
    source: str | Path, xacro_args: Mapping[str, Any] | None, package_dirs: PackageDirs | None
) -> Reading:
    """A xacro file (or text given ``xacro_args``), expanded in its bounded child process.
    The expanded text keeps the source ``"<string>"`` (it is text: the oracle checks that
    text); its errors and warnings name the xacro file."""
    expansion = xacro_expansion(source, xacro_args, package_dirs)
    label = f"{expansion.source} (expanded)"
    try:
        urdf = read_urdf(expansion.text)
    except URDFError as exc:
        raise URDFError(str(exc).replace(_TEXT_SOURCE, label, 1)) from None
    warnings = tuple(w.replace(_TEXT_SOURCE, label, 1) for w in urdf.warnings)
    if warnings != urdf.warnings:
        urdf = dataclasses.replace(urdf, warnings=warnings)
    return urdf, expansion.warnings, expansion.package_dirs


def _claims_mjcf(source: str | Path, xacro_args: Mapping[str, Any] | None) -> bool:
    """MJCF: text, or a file, whose first element is ``<mujoco>`` (never with xacro_args)."""
    if xacro_args is not None:
        return False
    if isinstance(source, Path):
        try:
            with open(source, "rb") as f:
                head = f.read(_MJCF_SNIFF_BYTES)
        except OSError:
            return False  # the URDF reader says what is wrong with the file
        return looks_like_mjcf(head)
    return looks_like_mjcf(source)


#: How much of a file is read to tell MJCF (``<mujoco>``) from URDF [bytes].
_MJCF_SNIFF_BYTES = 4096


def _read_mjcf(
    source: str | Path, xacro_args: Mapping[str, Any] | None, package_dirs: PackageDirs | None
) -> Reading:
    """An MJCF model (:func:`kinechain.mjcf.reader.read_mjcf`): its free root body, if any,
    is the floating base; its cameras are declared sensors; its includes may also read
    inside ``package_dirs``."""
    reading = read_mjcf(source, package_search_dirs(package_dirs))
    return Reading(
        reading.urdf,
        reading.warnings,
        floating_base=reading.floating_base,
        sensors=reading.sensors,
    )


#: The formats :func:`load` reads, asked in order; the first that claims a source reads it
#: (URDF, last, claims everything else). A new format is one reader module returning a
#: validated :class:`~kinechain.urdf.reader.UrdfRobot` plus its row here.
FORMATS: tuple[RobotFormat, ...] = (
    RobotFormat(
        "xacro",
        (".xacro",),
        lambda source, args: (
            args is not None or (isinstance(source, Path) and is_xacro_path(source))
        ),
        _read_xacro,
    ),
    RobotFormat("MJCF", (".xml", ".mjcf"), _claims_mjcf, _read_mjcf),
    RobotFormat("URDF", (".urdf", ".xml"), lambda source, args: True, _read_urdf),
)


def _read(
    source: str | Path, xacro_args: Mapping[str, Any] | None, package_dirs: PackageDirs | None
) -> tuple[str, Reading]:
    """The name of the first of :data:`FORMATS` that claims ``source`` (lower case: the
    robot's ``source.format``) and its reading ``(urdf, warnings, package dirs)``."""
    fmt = next(f for f in FORMATS if f.claims(source, xacro_args))
    return fmt.name.lower(), Reading(*fmt.read(source, xacro_args, package_dirs))


def _name_or_path(name_or_path: Any) -> str:
    """``name_or_path`` as a string: a str or an ``os.PathLike`` giving one; else
    :class:`RobotNotFoundError` naming what was given (``None``, bytes, a number ...)."""
    return path_text(
        name_or_path,
        RobotNotFoundError,
        "load takes a registry name, a URDF or xacro path or URDF text (a str or a path), "
        "got {type} {value}; names: kinechain robots",
    )


def _srdf(
    srdf: str | os.PathLike[str] | None, source: str | Path, urdf: UrdfRobot
) -> tuple[Srdf | None, tuple[str, ...]]:
    """The SRDF: ``srdf`` if given (its errors raise), else the one found beside a URDF file
    (a parse failure, or states none of which fits the URDF's joints, becomes a warning and
    no SRDF: it was paired by file name only); ``(None, ())`` for text without ``srdf``."""
    if srdf is not None:
        if not isinstance(srdf, (str, os.PathLike)):
            raise URDFError(
                f"srdf must be a path to an SRDF file (or its XML text), got "
                f"{type(srdf).__name__} {srdf!r:.60}"
            )
        return read_srdf(srdf), ()
    if not isinstance(source, Path):
        return None, ()
    found = find_srdf(source)
    if found is None:
        return None, ()
    try:
        read = read_srdf(found)
    except Exception as exc:  # noqa: BLE001 - any failure of an SRDF nobody asked for
        line = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        return None, (f"{found}: SRDF not read ({line}); named configurations unavailable",)
    planar = {j.name: value_names(j.name, j.type) for j in urdf.joints if j.type == "planar"}
    if read.group_states and not urdf_named_configurations(read, urdf, planar)[0]:
        return None, (
            f"{found}: SRDF not used: none of its {len(read.group_states)} states fits the "
            f"joints of {urdf.name} (an SRDF for another robot, found by its file name); "
            "named configurations unavailable",
        )
    return read, ()


def _robot(
    urdf: UrdfRobot,
    entry: RobotEntry | None,
    source: str | Path,
    floating_base: bool | None,
    srdf: Srdf | None,
    dirs: tuple[Path, ...],
    warnings: tuple[str, ...],
    fmt: str,
) -> Robot:
    """The Robot of a read URDF: a registry entry's (its floating base by default, its own
    package directories after ``dirs``, its declared sensors) or a file's or text's (``dirs``,
    then the URDF file's directory)."""
    if entry is not None:
        ff = entry.floating_base if floating_base is None else floating_base
        robot = Robot(
            urdf, name=entry.name, floating_base=ff, entry=entry,
            package_dirs=tuple(dict.fromkeys(dirs + tuple(entry.package_dirs))),
            srdf=srdf, warnings=warnings, source_format=fmt,
        )  # fmt: skip
        if entry.sensors:
            attach_declared_sensors(robot, entry)
        return robot
    here = (Path(source).resolve().parent,) if isinstance(source, Path) else ()
    return Robot(
        urdf, name=urdf.name, floating_base=bool(floating_base),
        package_dirs=tuple(dict.fromkeys(dirs + here)), srdf=srdf, warnings=warnings,
        source_format=fmt,
    )  # fmt: skip


def load(
    name_or_path: str | os.PathLike[str],
    *,
    floating_base: bool | None = None,
    srdf: str | os.PathLike[str] | None = None,
    xacro_args: Mapping[str, Any] | None = None,
    package_dirs: PackageDirs | None = None,
) -> Robot:
    """Load a robot by registry name, URDF or xacro file path, or URDF XML text.

    Args:
        name_or_path: a registry name (``kinechain robots`` lists them), a path to a
            ``.urdf`` (or ``.urdf.xacro``, ``.xacro``) file, or the XML text itself.
        floating_base: add a free-flyer root joint; ``None`` takes the registry
            entry's default (False for files and text).
        srdf: an SRDF file whose ``<group_state>`` elements become
            :attr:`Robot.named_configurations` (errors raise). Default: the SRDF found
            beside the URDF (:func:`kinechain.urdf.srdf.find_srdf`), whose parse failure
            is only a warning in :attr:`Robot.warnings`, and which is not used (a warning)
            when none of its states fits the robot's joints: it was found by file name only.
            A FIFO, socket or device is refused without being opened.
        xacro_args: ``<xacro:arg>`` values by name (booleans as ``"true"``/``"false"``);
            given, even ``{}``, the file (or text) is expanded without a ``.xacro`` suffix,
            else such a file holding xacro is refused. **Expanding xacro runs the file's
            code**: it runs in a child process bounded in time, memory and output, without
            your environment, reading only its own directory tree and ``package_dirs``;
            containment, not a sandbox (:mod:`kinechain.urdf.xacro_files`).
        package_dirs: where ``$(find pkg)`` and ``package://pkg`` point while expanding
            xacro, and where it may read: ``{"pkg": "/path/to/pkg"}`` or directories holding
            package folders;
            also searched for meshes (:attr:`Robot.package_dirs`), for a plain URDF too,
            before a registry robot's own directories; and where an MJCF model's
            ``<include>`` s may read besides the model's own folder.

    Each line of the returned robot's :attr:`Robot.warnings` is also issued through
    Python's :mod:`warnings` as a :class:`~kinechain.errors.KinechainWarning` attributed
    to the line that called ``load`` (filter or raise on the category to silence or
    enforce them).

    Raises:
        RobotNotFoundError: neither a registry name nor an existing file (with the
            nearest names), or a path that is a directory, FIFO, socket or device
            (refused without opening it).
        URDFError: the URDF (or xacro, or an explicit SRDF) is malformed (file, line and
            element named).
        XacroError: a xacro expansion that failed or exceeded a bound, read outside the
            allowed directories, or unexpanded xacro in a file not named ``.xacro`` given
            no ``xacro_args`` (a :class:`URDFError`).
        MissingDependencyError: a xacro file without the ``xacro`` package installed.
        RobotLoadError: Pinocchio cannot build a URDF that passed validation.
    """
    source, entry = _source(_name_or_path(name_or_path))
    fmt, reading = _read(source, xacro_args, package_dirs)
    urdf = reading.urdf
    found_srdf, srdf_warnings = _srdf(srdf, source, urdf)
    dirs = reading.package_dirs + package_search_dirs(package_dirs)  # meshes too, xacro or not
    if floating_base is None and entry is None:
        floating_base = reading.floating_base
    robot = _robot(
        urdf, entry, source, floating_base, found_srdf, dirs, reading.warnings + srdf_warnings, fmt
    )
    attach_sensor_declarations(robot, reading.sensors)
    warn(robot.warnings, stacklevel=3)  # 3: the line that called load
    return robot


def attach_declared_sensors(robot: Any, entry: Any) -> None:
    """Attach the sensors ``robots/sensors.json`` declares for registry ``entry`` (its
    ``sensors``): :func:`attach_sensor_declarations`."""
    attach_sensor_declarations(robot, entry.sensors)


def attach_sensor_declarations(robot: Any, declarations: Any) -> None:
    """Attach declared sensors: dicts with ``name``, ``parent``, ``xyz`` [m], ``rpy`` [rad],
    ``optical_from_body``, ``intrinsics`` (``CameraIntrinsics`` keywords, distortion
    included) and ``max_range`` [m], as ``robots/sensors.json`` and an MJCF model's cameras
    give them.

    The declarations place their cameras' frames optical: a camera's ``xyz`` / ``rpy`` place its
    optical frame (``convention="optical"``), or with ``optical_from_body`` its body frame
    (``convention="body"``: R_BODY_OPTICAL appended); a sensor declared without intrinsics
    is optical where it says ``"convention": "optical"`` (a camera whose intrinsics come
    later, as the worked example's ``wrist_camera`` with ``--camera-info``)."""
    for decl in declarations:
        d: dict[str, Any] = dict(decl)
        T = Transform.from_xyz_rpy(
            d.get("xyz", (0, 0, 0)),
            d.get("rpy", (0, 0, 0)),
            to_frame=d["parent"],
            from_frame=d["name"],
        )
        intr = CameraIntrinsics(**d["intrinsics"]) if "intrinsics" in d else None
        conv = "body" if d.get("optical_from_body") else d.get("convention")
        conv = "optical" if conv is None and intr else conv
        robot.attach_sensor(
            d["name"],
            d["parent"],
            T,
            intrinsics=intr,
            max_range=d.get("max_range"),
            convention=conv,
        )
