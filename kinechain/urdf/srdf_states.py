"""One robot's named configurations from an SRDF's states (read by :mod:`kinechain.urdf.srdf`, which re-exports these names):
joint values by name, with one-line warnings for what does not fit the robot (unknown,
fixed or mimic joints, values outside the limits), and the floating base pose a state sets.
A state is left out, with a warning, when it sets none of the robot's joints, when it names
mostly joints of another robot (:data:`MOSTLY_UNKNOWN_FRACTION`), or when it gives a
one-number joint several numbers.

Values are [rad] or [m]; base poses are 4x4 ``T_world_root`` [m]. Only the standard library
and numpy are used.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from kinechain.errors import ConfigurationError, URDFError, unknown_name_message
from kinechain.urdf.srdf_document import Srdf

__all__ = [
    "named_configurations",
    "robot_named_configurations",
    "get_named_configuration",
    "base_pose",
    "SRDF_LIMIT_SLACK",
    "QUATERNION_NORM_TOLERANCE",
    "FLOATING_VALUES",
    "MOSTLY_UNKNOWN_FRACTION",
    "urdf_named_configurations",
]

#: A state value this far outside a URDF limit draws no warning [rad or m]; equal to
#: :data:`kinechain.robot.model.LIMIT_SLACK`, the slack joint-value validation accepts.
SRDF_LIMIT_SLACK = 1e-9

#: Largest accepted ``| ||q|| - 1 |`` of a base-state quaternion [dimensionless];
#: SRDFs write quaternions with 8 or more significant digits.
QUATERNION_NORM_TOLERANCE = 1e-6

#: Number of values of a floating joint's state: ``x y z qx qy qz qw``.
FLOATING_VALUES = 7

#: A state is "mostly" unknown joints, and so written for another robot, when more than this
#: fraction of the joints it names are not joints of the robot AND it sets fewer than this
#: fraction of the robot's independent joints [dimensionless]. The second half keeps the
#: states of a larger robot this one is a part of (talos.srdf's ``half_sitting`` names 30
#: joints, 24 of them not joints of ``talos_arm``, and sets 6 of that arm's 7).
MOSTLY_UNKNOWN_FRACTION = 0.5

#: Names a warning lists before it abbreviates.
_MAX_LISTED = 10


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
    planar: Mapping[str, tuple[str, ...]] | None = None,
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
        planar: planar joint -> the names of its three values (``("P:x", "P:y", "P:yaw")``,
            among ``joint_names``); a state's ``<joint name="P" value="x y yaw"/>`` sets
            them (three numbers, or the state is left out with a warning).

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
    followers = (
        mimic_followers
        if isinstance(mimic_followers, Mapping)
        else {n: None for n in mimic_followers}
    )
    robot = _RobotJoints(names, followers, set(fixed_joints), limits or {}, dict(planar or {}))
    owner = robot_name or srdf.robot or "the robot"
    warnings = list(srdf.warnings)
    out: dict[str, dict[str, float]] = {}
    for state in srdf.group_states:
        kept = _state_values(srdf, state, robot, owner, warnings)
        if kept is not None:
            out[state] = kept
    return out, tuple(warnings)


@dataclass(frozen=True)
class _RobotJoints:
    """What :func:`named_configurations` knows of the robot's joints."""

    names: tuple[str, ...]
    followers: Mapping[str, Any]
    fixed: set[str]
    limits: Mapping[str, tuple[float, float]]
    planar: Mapping[str, tuple[str, ...]]


def _state_values(
    srdf: Srdf, state: str, robot: _RobotJoints, owner: str, warnings: list[str]
) -> dict[str, float] | None:
    """One state's independent joint values (``None`` when it sets none); warnings appended."""
    values = srdf.group_states[state]
    several = _several_values(srdf, state, robot, owner)
    if several is not None:
        warnings.append(several)
        return None
    kept: dict[str, float] = {}
    for joint, numbers in srdf.base_states.get(state, {}).items():
        kept.update(zip(robot.planar.get(joint, ()), numbers))  # counts checked above
    unknown: list[str] = []
    ignored_fixed: list[str] = []
    for joint, value in values.items():
        where = f'{srdf.source}:{srdf.joint_lines[state][joint]}: state "{state}"'
        note = None
        if joint in robot.names:
            kept[joint] = float(value)
            note = _limit_warning(where, joint, float(value), robot.limits)
        elif joint in robot.followers:
            note = _mimic_warning(where, joint, float(value), robot.followers[joint], values)
        elif joint in robot.fixed:
            ignored_fixed.append(joint)
        else:
            unknown.append(joint)
        if note:
            warnings.append(note)
    warnings += _dropped_warnings(srdf, state, unknown, ignored_fixed, owner, robot.names)
    if (
        kept
        and len(unknown) > MOSTLY_UNKNOWN_FRACTION * len(values)
        and len(kept) < MOSTLY_UNKNOWN_FRACTION * len(robot.names)
    ):
        warnings.append(
            f'{srdf.source}:{srdf.lines[state]}: state "{state}" names mostly joints that '
            f"{owner} does not have ({len(unknown)} of its {len(values)}) and sets only "
            f"{len(kept)} of its {len(robot.names)} joints, so it is left out (is the SRDF "
            "for another robot?)"
        )
        return None
    if values and not kept:
        warnings.append(
            f'{srdf.source}:{srdf.lines[state]}: state "{state}" sets none of the independent '
            f"joints of {owner}, so it is left out (is the SRDF for another robot?)"
        )
        return None
    return kept


def _several_values(srdf: Srdf, state: str, robot: _RobotJoints, owner: str) -> str | None:
    """The warning for a state that gives a one-number joint several numbers (``value="0.1
    0.2"`` for a revolute joint): the state is left out rather than read half."""
    for joint, numbers in srdf.base_states.get(state, {}).items():
        coordinates = robot.planar.get(joint)
        both = [c for c in coordinates or () if c in srdf.group_states[state]]
        if both:
            return (
                f'{srdf.source}:{srdf.joint_lines[state][joint]}: state "{state}": planar '
                f'joint "{joint}" of {owner} is given both whole and as "{both[0]}", so the '
                "state is left out; give one of them"
            )
        if coordinates is not None and len(numbers) != len(coordinates):
            return (
                f'{srdf.source}:{srdf.joint_lines[state][joint]}: state "{state}": planar '
                f'joint "{joint}" of {owner} takes three values (x [m], y [m], yaw [rad]), '
                f'the SRDF gives {len(numbers)} (value="{" ".join(f"{v:g}" for v in numbers)}"),'
                " so the state is left out"
            )
        if joint in robot.names or joint in robot.followers:
            shown = " ".join(f"{v:g}" for v in numbers)
            return (
                f'{srdf.source}:{srdf.joint_lines[state][joint]}: state "{state}": joint '
                f'"{joint}" of {owner} takes one value, the SRDF gives {len(numbers)} '
                f'(value="{shown}"), so the state is left out; write one number, e.g. '
                'value="0.5"'
            )
    return None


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
        {n: robot.joints[n].mimic for n in robot.layout.mimic_joint_names},
        limits=robot.layout.limits,
        fixed_joints=[j.name for j in robot.source.urdf.joints if j.type == "fixed"],
        robot_name=robot.name,
    )


def urdf_named_configurations(
    srdf: Srdf, urdf: Any, planar: Mapping[str, tuple[str, ...]] | None = None
) -> tuple[dict[str, dict[str, float]], tuple[str, ...]]:
    """:func:`named_configurations` for a URDF before a robot is built from it (read by duck
    typing: ``urdf.joints``, each with ``name``, ``type`` and ``mimic``; ``urdf.name``): moving
    joints without a mimic are the independent ones (a planar joint's three values named by
    ``planar``, as :func:`named_configurations` takes it). No limits are checked here."""
    joints, planar = list(urdf.joints), dict(planar or {})
    independent = [j.name for j in joints if j.type != "fixed" and j.mimic is None]
    return named_configurations(
        srdf,
        [n for j in independent for n in planar.get(j, (j,))],
        [j.name for j in joints if j.type != "fixed" and j.mimic is not None],
        fixed_joints=[j.name for j in joints if j.type == "fixed"],
        robot_name=urdf.name,
        planar=planar,
    )
