"""SRDF named states: the ``<group_state>`` configurations robot packages ship.

An SRDF (MoveIt's Semantic Robot Description Format) names configurations of a
robot, ``half_sitting`` for Talos, ``standing`` for the quadrupeds, ``default``
for arms::

    <group_state name="half_sitting" group="all">
        <joint name="root_joint" value="0. 0. 1.01927 0. 0. 0. 1." />
        <joint name="arm_left_1_joint" value="0.25847" />
    </group_state>

:func:`read_srdf` reads those states (and nothing that only concerns planning:
``<disable_collisions>``, ``<end_effector>``, ``<rotor_params>`` are skipped).
:func:`named_configurations` turns them into joint values by name for one robot,
with one-line warnings for what does not fit it. :func:`find_srdf` finds the SRDF
that ships beside a URDF.

Semantics, as kinechain reads them:

* A state is identified by its ``name`` alone. Several ``<group_state>`` elements
  of one name (one per group, e.g. a ``tuck`` state for each arm) are merged in
  document order into one state; when two of them give the same joint different
  values, the later element wins and :attr:`Srdf.warnings` says so (file:line).
* A joint whose ``value`` holds one number is a scalar joint value [rad] or [m]
  (revolute, continuous and prismatic joints; a continuous joint's value is its
  angle). A joint whose ``value`` holds several numbers is a multi-DOF joint: for
  the floating ``root_joint`` of a free-flying robot, ``x y z qx qy qz qw``
  (Pinocchio's layout: position [m] then a unit quaternion, scalar last). Those
  are kept apart in :attr:`Srdf.base_states`; :func:`base_pose` turns a 7-number
  value into the 4x4 pose ``T_world_root``.
* ``group`` is optional here (the SRDF spec requires it; four example-robot-data
  files omit it).

Only the standard library and numpy are used; XML is read with expat (DTD entity
declarations are refused, as for URDFs).
"""

from __future__ import annotations

import math
import os
import re
from collections.abc import Iterable, Iterator, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any
from xml.parsers import expat

import numpy as np

from kinechain.constants import MAX_MAGNITUDE, MAX_URDF_BYTES
from kinechain.errors import ConfigurationError, URDFError, unknown_name_message

__all__ = [
    "Srdf",
    "read_srdf",
    "find_srdf",
    "named_configurations",
    "robot_named_configurations",
    "get_named_configuration",
    "base_pose",
    "SRDF_LIMIT_SLACK",
    "QUATERNION_NORM_TOLERANCE",
]

#: A state value this far outside a URDF limit draws no warning [rad or m]; equal to
#: :data:`kinechain.robot.model.LIMIT_SLACK`, the slack joint-value validation accepts.
SRDF_LIMIT_SLACK = 1e-9

#: Largest accepted ``| ||q|| - 1 |`` of a base-state quaternion [dimensionless];
#: SRDFs write quaternions with 8 or more significant digits.
QUATERNION_NORM_TOLERANCE = 1e-6

#: Number of values of a floating joint's state: ``x y z qx qy qz qw``.
FLOATING_VALUES = 7

_STRING_SOURCE = "<string>"
#: Names a warning lists before it abbreviates.
_MAX_LISTED = 10
_NUMBER = re.compile(r"[+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?\Z")


class _Frozen(Mapping[str, Any]):
    """A read-only mapping that pickles (``MappingProxyType`` does not)."""

    __slots__ = ("_d",)

    def __init__(self, items: Mapping[str, Any] | Iterable[tuple[str, Any]] = ()) -> None:
        self._d = dict(items)

    def __getitem__(self, key: str) -> Any:
        return self._d[key]

    def __iter__(self) -> Iterator[str]:
        return iter(self._d)

    def __len__(self) -> int:
        return len(self._d)

    def __repr__(self) -> str:
        return repr(self._d)

    def __reduce__(self) -> tuple[Any, ...]:
        return (_Frozen, (self._d,))


@dataclass(frozen=True)
class Srdf:
    """The named states of one SRDF file.

    Attributes:
        robot: the ``<robot name>`` of the SRDF.
        source: the file path, or ``"<string>"`` for text.
        group_states: state name -> joint name -> value [rad or m], for every joint
            whose value is one number, in document order.
        base_states: state name -> joint name -> values, for joints whose value holds
            several numbers (a floating ``root_joint``: ``x y z qx qy qz qw``, [m] and a
            unit quaternion); states without such a joint are absent.
        state_groups: state name -> the groups of its ``<group_state>`` elements.
        lines: state name -> line of its first ``<group_state>``.
        joint_lines: state name -> joint name -> line of the ``<joint>`` that set it.
        virtual_joints: ``<virtual_joint>`` name -> type (``floating``, ``planar``, ...).
        passive_joints: ``<passive_joint>`` names.
        warnings: one-line ``file:line: ...`` notes (conflicting merged values).
    """

    robot: str
    source: str
    group_states: Mapping[str, Mapping[str, float]]
    base_states: Mapping[str, Mapping[str, tuple[float, ...]]]
    state_groups: Mapping[str, tuple[str, ...]]
    lines: Mapping[str, int]
    joint_lines: Mapping[str, Mapping[str, int]]
    virtual_joints: Mapping[str, str]
    passive_joints: tuple[str, ...]
    warnings: tuple[str, ...] = ()

    @property
    def state_names(self) -> tuple[str, ...]:
        """State names in document order."""
        return tuple(self.group_states)


# --------------------------------------------------------------------------- #
# Reading                                                                      #
# --------------------------------------------------------------------------- #


@dataclass
class _El:
    tag: str
    attrib: dict[str, str]
    line: int
    parent: str | None


def _read_source(path_or_text: str | os.PathLike[str]) -> tuple[str, str]:
    """``(name for messages, text)`` of an SRDF path or SRDF XML text."""
    if isinstance(path_or_text, str) and path_or_text.lstrip(" \t\r\n\ufeff").startswith("<"):
        return _STRING_SOURCE, path_or_text
    if not isinstance(path_or_text, (str, os.PathLike)):
        raise TypeError(
            f"read_srdf expects a path or SRDF XML text (str), not {type(path_or_text).__name__}"
        )
    path = os.fsdecode(os.fspath(path_or_text))
    try:
        size = os.stat(path).st_size
        if size > MAX_URDF_BYTES:
            raise URDFError(
                f"{path}: {size} bytes is larger than the limit of {MAX_URDF_BYTES} bytes "
                "for an SRDF (MAX_URDF_BYTES)"
            )
        with open(path, "rb") as f:
            data = f.read(MAX_URDF_BYTES + 1)
    except FileNotFoundError:
        raise URDFError(
            f'SRDF file "{path}" does not exist; pass srdf= the path of an existing .srdf file'
        ) from None
    except IsADirectoryError:
        raise URDFError(f"{path}: is a directory, not an SRDF file") from None
    except OSError as exc:
        raise URDFError(f"{path}: cannot read the SRDF: {exc.strerror or exc}") from None
    try:
        return path, data.decode("utf-8-sig")
    except UnicodeDecodeError:
        raise URDFError(f"{path}: the SRDF is not valid UTF-8 text") from None


def _elements(text: str, src: str) -> tuple[str, list[_El]]:
    """The root tag and every element (tag, attributes, line, parent tag), with expat."""
    parser = expat.ParserCreate()
    stack: list[str] = []
    out: list[_El] = []

    def start(tag: str, attrib: dict[str, str]) -> None:
        out.append(_El(tag, attrib, parser.CurrentLineNumber, stack[-1] if stack else None))
        stack.append(tag)

    def end(tag: str) -> None:
        stack.pop()

    def entity_decl(name: str, *args: object) -> None:
        raise URDFError(
            f'{src}:{parser.CurrentLineNumber}: the SRDF declares the XML entity "{name}"; '
            "kinechain refuses DTD entities (entity expansion can exhaust memory)"
        )

    parser.StartElementHandler = start
    parser.EndElementHandler = end
    parser.EntityDeclHandler = entity_decl
    try:
        parser.Parse(text.lstrip(" \t\r\n\ufeff"), True)
    except expat.ExpatError as exc:
        reason = expat.errors.messages.get(exc.code, str(exc))
        raise URDFError(
            f"{src}:{exc.lineno}: not well-formed XML: {reason} (column {exc.offset + 1}); "
            "expected an SRDF (<robot name=...>)"
        ) from None
    root = out[0].tag if out else ""
    if root != "robot":
        raise URDFError(
            f"{src}:{out[0].line if out else 1}: the root element is <{root}>, not <robot>; "
            "an SRDF is <robot name=...> with <group_state> elements"
        )
    return root, out


def _parse_value(src: str, el: _El, state: str) -> tuple[float, ...]:
    joint = el.attrib.get("name", "")
    raw = el.attrib.get("value")
    where = f'{src}:{el.line}: state "{state}", joint "{joint}"'
    if raw is None:
        raise URDFError(f'{where}: <joint> has no value; expected value="0.5"')
    parts = raw.split()
    if not parts or not all(_NUMBER.match(p) for p in parts):
        raise URDFError(
            f'{where}: value="{raw}" is not a list of numbers; expected e.g. value="0.5"'
        )
    values = tuple(float(p) for p in parts)
    bad = [v for v in values if not math.isfinite(v) or abs(v) > MAX_MAGNITUDE]
    if bad:
        raise URDFError(
            f'{where}: value="{raw}" holds {bad[0]!r}; values must be finite and at most '
            f"MAX_MAGNITUDE = {MAX_MAGNITUDE:g} in magnitude"
        )
    return values


class _Builder:
    """Accumulates the states of one SRDF while its elements stream by."""

    def __init__(self, src: str) -> None:
        self.src = src
        self.scalar: dict[str, dict[str, float]] = {}
        self.multi: dict[str, dict[str, tuple[float, ...]]] = {}
        self.groups: dict[str, list[str]] = {}
        self.lines: dict[str, int] = {}
        self.joint_lines: dict[str, dict[str, int]] = {}
        self.warnings: list[str] = []

    def state(self, el: _El) -> str:
        name = el.attrib.get("name", "").strip()
        if not name:
            raise URDFError(
                f'{self.src}:{el.line}: <group_state> has no name; expected name="home"'
            )
        self.scalar.setdefault(name, {})
        self.joint_lines.setdefault(name, {})
        self.lines.setdefault(name, el.line)
        group = el.attrib.get("group", "").strip()
        if group and group not in self.groups.setdefault(name, []):
            self.groups[name].append(group)
        self.groups.setdefault(name, [])
        return name

    def joint(self, el: _El, state: str) -> None:
        joint = el.attrib.get("name", "").strip()
        if not joint:
            raise URDFError(
                f'{self.src}:{el.line}: state "{state}": <joint> has no name; '
                'expected <joint name="..." value="..."/>'
            )
        values = _parse_value(self.src, el, state)
        table: dict[str, Any] = (
            self.scalar[state] if len(values) == 1 else self.multi.setdefault(state, {})
        )
        new = values[0] if len(values) == 1 else values
        old_line = self.joint_lines[state].get(joint)
        if old_line is not None:
            old = self.scalar[state].get(joint, self.multi.get(state, {}).get(joint))
            if old != new:
                self.warnings.append(
                    f'{self.src}:{el.line}: state "{state}" sets joint "{joint}" to {_fmt(new)} '
                    f"after line {old_line} set {_fmt(old)}; the later value is used"
                )
            self.scalar[state].pop(joint, None)
            self.multi.get(state, {}).pop(joint, None)
        table[joint] = new
        self.joint_lines[state][joint] = el.line


def _fmt(value: Any) -> str:
    if isinstance(value, tuple):
        return '"' + " ".join(f"{v:g}" for v in value) + '"'
    return f"{value:g}" if isinstance(value, float) else repr(value)


def read_srdf(path_or_text: str | os.PathLike[str]) -> Srdf:
    """Read the named states of an SRDF file (or SRDF XML text).

    Args:
        path_or_text: a path to a ``.srdf`` file, or the XML text itself (a ``str``
            that starts with ``<``).

    Returns:
        The :class:`Srdf`; see the module docstring for how states are merged and
        how multi-number values are kept.

    Raises:
        URDFError: missing or unreadable file, malformed XML, a root other than
            ``<robot>``, a ``<group_state>`` or ``<joint>`` without a name, a value
            that is not a list of finite numbers (``file:line`` named).
    """
    src, text = _read_source(path_or_text)
    _, elements = _elements(text, src)
    b = _Builder(src)
    virtual: dict[str, str] = {}
    passive: list[str] = []
    state: str | None = None
    for el in elements:
        if el.tag == "group_state" and el.parent == "robot":
            state = b.state(el)
        elif el.tag == "joint" and el.parent == "group_state" and state is not None:
            b.joint(el, state)
        elif el.tag == "virtual_joint" and el.parent == "robot":
            virtual[el.attrib.get("name", "")] = el.attrib.get("type", "")
        elif el.tag == "passive_joint" and el.parent == "robot":
            passive.append(el.attrib.get("name", ""))
        if el.parent == "robot" and el.tag != "group_state":
            state = None
    return Srdf(
        robot=elements[0].attrib.get("name", ""),
        source=src,
        group_states=_Frozen((k, _Frozen(v)) for k, v in b.scalar.items()),
        base_states=_Frozen((k, _Frozen(v)) for k, v in b.multi.items() if v),
        state_groups=_Frozen((k, tuple(v)) for k, v in b.groups.items()),
        lines=_Frozen(b.lines),
        joint_lines=_Frozen((k, _Frozen(v)) for k, v in b.joint_lines.items()),
        virtual_joints=_Frozen(virtual),
        passive_joints=tuple(passive),
        warnings=tuple(b.warnings),
    )


# --------------------------------------------------------------------------- #
# Finding                                                                      #
# --------------------------------------------------------------------------- #


def _stem(path: Path) -> str:
    """``robot`` for ``robot.urdf``, ``robot.urdf.xacro``, ``robot.xacro``, ``robot.srdf``."""
    name = path.name
    for suffix in (".xacro", ".urdf", ".srdf", ".xml"):
        name = name.removesuffix(suffix)
    return name


def _pick(urdf_stem: str, srdfs: list[Path]) -> Path | None:
    by_stem = {_stem(p): p for p in srdfs}
    if urdf_stem in by_stem:
        return by_stem[urdf_stem]
    prefixes = [
        s for s in by_stem if urdf_stem.startswith(s) and urdf_stem[len(s) : len(s) + 1] in "_-."
    ]
    if prefixes:
        return by_stem[max(prefixes, key=len)]
    return srdfs[0] if len(srdfs) == 1 else None


def find_srdf(urdf_path: str | os.PathLike[str]) -> Path | None:
    """The SRDF that ships beside a URDF, or ``None``.

    Searched, first match wins: ``<stem>.srdf`` in the URDF's own folder; then the
    ``srdf/`` folder beside the URDF's folder (example-robot-data's layout,
    ``pkg/robots/talos_reduced.urdf`` and ``pkg/srdf/talos.srdf``), where the SRDF
    whose stem equals the URDF's stem wins, then the longest SRDF stem that the
    URDF's stem starts with, followed by ``_``, ``-`` or ``.`` (``ur5_robot.urdf`` ->
    ``ur5.srdf``), then the folder's only SRDF. Several SRDFs none of which matches
    give ``None``. Stems drop ``.urdf``/``.xacro`` (``robot.urdf.xacro`` -> ``robot``).
    """
    path = Path(urdf_path)
    stem = _stem(path)
    beside = path.parent / f"{stem}.srdf"
    if beside.is_file():
        return beside
    folder = path.parent.parent / "srdf"
    if not folder.is_dir():
        return None
    srdfs = sorted(p for p in folder.iterdir() if p.suffix == ".srdf" and p.is_file())
    return _pick(stem, srdfs)


# --------------------------------------------------------------------------- #
# One robot's named configurations                                             #
# --------------------------------------------------------------------------- #


def _mimic_warning(
    where: str, joint: str, value: float, rel: Any, state_values: Mapping[str, float]
) -> str | None:
    """A warning when a follower's SRDF value disagrees with its leader's."""
    if not isinstance(rel, tuple) or len(rel) != 3:
        return None
    leader, mul, off = rel
    if leader not in state_values:
        return None
    expected = float(mul) * state_values[leader] + float(off)
    if abs(expected - value) <= SRDF_LIMIT_SLACK:
        return None
    return (
        f'{where}: joint "{joint}" is a mimic joint; its value {value:g} is ignored '
        f'(it follows "{leader}": {float(mul):g} x {state_values[leader]:g} + {float(off):g} '
        f"= {expected:g})"
    )


def _limit_warning(
    where: str, joint: str, value: float, limits: Mapping[str, tuple[float, float]]
) -> str | None:
    if joint not in limits:
        return None
    lo, hi = (float(x) for x in limits[joint])
    if lo - SRDF_LIMIT_SLACK <= value <= hi + SRDF_LIMIT_SLACK:
        return None
    return (
        f'{where}: joint "{joint}" = {value:.6g} is outside its limits [{lo:.6g}, {hi:.6g}]; '
        "kept as it is (not clamped): use it with check_limits=False"
    )


def named_configurations(
    srdf: Srdf,
    joint_names: Iterable[str],
    mimic_followers: Iterable[str] | Mapping[str, Any] = (),
    *,
    limits: Mapping[str, tuple[float, float]] | None = None,
    fixed_joints: Iterable[str] = (),
    robot_name: str = "",
) -> tuple[dict[str, dict[str, float]], tuple[str, ...]]:
    """The SRDF's states as joint values by name for one robot, and warnings.

    Args:
        srdf: from :func:`read_srdf`.
        joint_names: the robot's independent joints (:attr:`Robot.joint_names`).
        mimic_followers: mimic joints, by name; or a mapping ``name -> (leader,
            multiplier, offset)`` (:attr:`JointInfo.mimic`) to also warn when a
            state's follower value disagrees with its leader. Followers are dropped.
        limits: ``joint -> (lower, upper)`` [rad or m] (:attr:`Robot.limits`); a
            state value outside them draws a warning and is kept (never clamped).
        fixed_joints: joints of the URDF that take no value; dropped, with a warning.
        robot_name: for messages.

    Returns:
        ``(configurations, warnings)``: state name -> independent joint -> value
        [rad or m] (only joints the state sets; the others stay at the robot's
        neutral value when the mapping is given to ``Robot.values``), and one-line
        ``file:line: ...`` warnings: merged conflicts (:attr:`Srdf.warnings`), joints
        the robot does not have (with the nearest names), fixed joints, mimic
        followers whose value disagrees, and values outside the limits. Multi-number
        values (the floating base) are in :attr:`Srdf.base_states`, not here.
    """
    names = tuple(joint_names)
    independent = set(names)
    followers = (
        mimic_followers
        if isinstance(mimic_followers, Mapping)
        else {n: None for n in mimic_followers}
    )
    fixed = set(fixed_joints)
    owner = robot_name or srdf.robot or "the robot"
    warnings = list(srdf.warnings)
    out: dict[str, dict[str, float]] = {}
    for state, values in srdf.group_states.items():
        kept: dict[str, float] = {}
        unknown: list[str] = []
        ignored_fixed: list[str] = []
        for joint, value in values.items():
            where = f'{srdf.source}:{srdf.joint_lines[state][joint]}: state "{state}"'
            note = None
            if joint in independent:
                kept[joint] = float(value)
                note = _limit_warning(where, joint, float(value), limits or {})
            elif joint in followers:
                note = _mimic_warning(where, joint, float(value), followers[joint], values)
            elif joint in fixed:
                ignored_fixed.append(joint)
            else:
                unknown.append(joint)
            if note:
                warnings.append(note)
        warnings += _dropped_warnings(srdf, state, unknown, ignored_fixed, owner, names)
        if values and not kept:
            warnings.append(
                f'{srdf.source}:{srdf.lines[state]}: state "{state}" sets none of the independent '
                f"joints of {owner}, so it is left out (is the SRDF for another robot?)"
            )
            continue
        out[state] = kept
    return out, tuple(warnings)


def _listed(names: list[str]) -> str:
    shown = names[:_MAX_LISTED]
    more = f", ... ({len(names) - len(shown)} more)" if len(names) > len(shown) else ""
    return "[" + ", ".join(shown) + more + "]"


def _dropped_warnings(
    srdf: Srdf, state: str, unknown: list[str], fixed: list[str], owner: str, names: tuple
) -> list[str]:
    """One warning per state for its joints the robot lacks, one for its fixed joints."""
    out = []
    if len(unknown) == 1:
        where = f'{srdf.source}:{srdf.joint_lines[state][unknown[0]]}: state "{state}"'
        out.append(
            f"{where}: "
            + unknown_name_message("joint", unknown[0], owner, names)
            + "; its value is ignored"
        )
    elif unknown:
        where = f'{srdf.source}:{srdf.joint_lines[state][unknown[0]]}: state "{state}"'
        out.append(
            f"{where}: {len(unknown)} of its {len(srdf.group_states[state])} joints are not "
            f"joints of {owner} and are ignored: {_listed(unknown)}"
        )
    if fixed:
        where = f'{srdf.source}:{srdf.joint_lines[state][fixed[0]]}: state "{state}"'
        what = "a fixed joint" if len(fixed) == 1 else f"{len(fixed)} fixed joints"
        out.append(f"{where}: gives {what} of {owner} a value, ignored: {_listed(fixed)}")
    return out


def get_named_configuration(
    configurations: Mapping[str, Mapping[str, float]], name: str, owner: str
) -> Mapping[str, float]:
    """``configurations[name]``; an unknown name is a :class:`ConfigurationError` that
    suggests the nearest state names ("did you mean")."""
    try:
        return configurations[name]
    except (KeyError, TypeError):
        pass
    if not configurations:
        raise ConfigurationError(
            f'{owner} has no named configurations, so "{name}" is not one; load it with '
            "srdf=path/to/robot.srdf to read the SRDF's <group_state> elements"
        )
    raise ConfigurationError(
        unknown_name_message("named configuration", str(name), owner, list(configurations))
    )


def base_pose(srdf: Srdf, state: str, joint: str = "root_joint") -> np.ndarray | None:
    """The floating base pose a state sets, as a 4x4 ``T_world_root`` [m], or ``None``.

    The SRDF value is ``x y z qx qy qz qw`` (position [m], unit quaternion with the
    scalar last, as Pinocchio writes it). A state that does not set ``joint`` gives
    ``None``. A value of another length, or a quaternion whose norm is off 1 by more
    than :data:`QUATERNION_NORM_TOLERANCE`, is a :class:`URDFError` (file:line).
    """
    values = srdf.base_states.get(state, {}).get(joint)
    if values is None:
        return None
    where = f'{srdf.source}:{srdf.joint_lines[state][joint]}: state "{state}", joint "{joint}"'
    if len(values) != FLOATING_VALUES:
        raise URDFError(
            f"{where}: {len(values)} values; a floating base takes 7 (x y z qx qy qz qw)"
        )
    x, y, z, qx, qy, qz, qw = values
    norm = math.sqrt(qx * qx + qy * qy + qz * qz + qw * qw)
    if abs(norm - 1.0) > QUATERNION_NORM_TOLERANCE:
        raise URDFError(
            f"{where}: the quaternion ({qx:g} {qy:g} {qz:g} {qw:g}) has norm {norm:.9g}; "
            f"expected a unit quaternion (within {QUATERNION_NORM_TOLERANCE:g})"
        )
    qx, qy, qz, qw = qx / norm, qy / norm, qz / norm, qw / norm
    T = np.eye(4)
    T[:3, :3] = [
        [1 - 2 * (qy * qy + qz * qz), 2 * (qx * qy - qz * qw), 2 * (qx * qz + qy * qw)],
        [2 * (qx * qy + qz * qw), 1 - 2 * (qx * qx + qz * qz), 2 * (qy * qz - qx * qw)],
        [2 * (qx * qz - qy * qw), 2 * (qy * qz + qx * qw), 1 - 2 * (qx * qx + qy * qy)],
    ]
    T[:3, 3] = (x, y, z)
    T.flags.writeable = False
    return T


def robot_named_configurations(
    robot: Any, srdf: Srdf
) -> tuple[dict[str, dict[str, float]], tuple[str, ...]]:
    """:func:`named_configurations` for a :class:`kinechain.Robot` (read by duck typing:
    ``joint_names``, ``joints[n].mimic``, ``mimic_joint_names``, ``limits``,
    ``urdf.joints`` and ``name``)."""
    return named_configurations(
        srdf,
        robot.joint_names,
        {n: robot.joints[n].mimic for n in robot.mimic_joint_names},
        limits=robot.limits,
        fixed_joints=[j.name for j in robot.urdf.joints if j.type == "fixed"],
        robot_name=robot.name,
    )
