"""The oracle's own joint values: checked user input, mimic joints derived.

Part of the independent forward-kinematics oracle (:mod:`kinechain.verify.oracle`), sharing no
code with :mod:`kinechain.robot` (its own mimic resolution; its inputs checked by the ground's
converters, :mod:`kinechain.checks`).

Joint values (the ``joints`` mapping, by joint name)
----------------------------------------------------
* revolute / continuous: angle [rad] about the axis; prismatic: distance [m] along it.
* floating: the 4x4 pose ``T_joint_child`` of the child in the joint frame (after origin).
* planar: ``(x [m], y [m], yaw [rad])``; or its coordinates one by one, by the labels of
  its Jacobian columns: ``name:x`` [m], ``name:y`` [m], ``name:yaw`` [rad] (one not given is 0).
* Missing joints are 0 (floating: identity, planar: (0, 0, 0)). Fixed joints take no value.
* Mimic joints are derived: ``value = multiplier * leader + offset`` (chains resolved
  transitively); an explicit value is accepted only if it equals the derived one to
  :data:`MIMIC_TOLERANCE`.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from kinechain.checks import holds_bool, not_real, real_floats, shown
from kinechain.constants import MAX_MAGNITUDE, ORTHOGONALITY_TOLERANCE
from kinechain.errors import ConfigurationError, JointNotFoundError
from kinechain.verify.oracle_geometry import JointValue, rotation_drift
from kinechain.verify.oracle_xml import OracleJoint

__all__ = ["MIMIC_TOLERANCE", "as_pose", "check_value", "joint_values", "real_array"]

#: How far an explicit mimic value may be from the derived one [rad or m].
MIMIC_TOLERANCE = 1e-12


def joint_values(
    robot: str,
    tree_joints: Sequence[OracleJoint],
    by_name: Mapping[str, OracleJoint],
    joints: Mapping[str, object] | None,
) -> dict[str, JointValue]:
    """Checked values of every joint that has one, mimic joints derived.

    ``robot`` names the robot in messages; ``tree_joints`` are its joints in tree order,
    ``by_name`` the same by name; ``joints`` the user's values by joint name.
    """
    if joints is None:
        joints = {}
    if not isinstance(joints, Mapping):
        raise ConfigurationError(
            f"joints must be a mapping from joint name to value, not {type(joints).__name__}"
        )
    values: dict[str, JointValue] = {}
    explicit_mimic: dict[str, float] = {}
    joints = _planar_coordinates_joined(robot, by_name, joints)
    for name, value in joints.items():
        joint = by_name.get(name)
        if joint is None:
            raise JointNotFoundError.for_name(name, robot, [j.name for j in tree_joints])
        checked = check_value(joint, value, robot)
        if joint.mimic is not None and isinstance(checked, float):
            explicit_mimic[name] = checked
        else:
            values[name] = checked
    for joint in tree_joints:  # derive mimic joints, following chains to a free leader
        if joint.mimic is not None:
            values[joint.name] = _mimic_value(joint, values, by_name)
    for name, given in explicit_mimic.items():
        _check_explicit_mimic(robot, by_name[name], given, values[name])
    return values


#: A planar joint's coordinate labels, in the order of its value ``(x, y, yaw)``.
PLANAR_LABELS = ("x", "y", "yaw")


def _planar_coordinates_joined(
    robot: str, by_name: Mapping[str, OracleJoint], joints: Mapping[str, object]
) -> Mapping[str, object]:
    """``joints`` with every planar joint given by coordinates (``name:x``, ``name:y``,
    ``name:yaw``) given as one ``[x, y, yaw]`` instead; ``joints`` itself when there is none."""
    joined: dict[str, list[object]] = {}
    rest: dict[str, object] = {}
    for name, value in joints.items():
        head, _, label = name.rpartition(":") if isinstance(name, str) else ("", "", "")
        joint = by_name.get(head) if name not in by_name else None
        if joint is None or joint.type != "planar" or label not in PLANAR_LABELS:
            rest[name] = value
            continue
        if head in joints:
            raise ConfigurationError(
                f'Joint "{head}" (planar) of {robot} is given both whole and as "{name}"; '
                "give one of them"
            )
        joined.setdefault(head, [0.0, 0.0, 0.0])[PLANAR_LABELS.index(label)] = value
    return {**rest, **joined} if joined else joints


def _check_explicit_mimic(robot: str, joint: OracleJoint, given: float, derived: object) -> None:
    """An explicit value of a mimic joint must equal the derived one."""
    assert isinstance(derived, float) and joint.mimic is not None
    if not abs(given - derived) <= MIMIC_TOLERANCE:
        mimic = joint.mimic
        raise ConfigurationError(
            f'Joint "{joint.name}" of {robot} mimics "{mimic.leader}" (multiplier '
            f"{mimic.multiplier}, offset {mimic.offset}); its value is derived as "
            f"{derived!r} and cannot be set to {given!r}"
        )


def _mimic_value(
    joint: OracleJoint, values: dict[str, JointValue], by_name: Mapping[str, OracleJoint]
) -> float:
    """Value of a mimic joint: walk to the first leader with a known value, then unwind."""
    chain = [joint]
    mimic = joint.mimic
    while mimic is not None and chain[-1].name not in values:
        chain.append(by_name[mimic.leader])
        mimic = chain[-1].mimic
    top = chain.pop()
    value = values.get(top.name, 0.0)  # a free leader left out of `joints` is 0
    assert isinstance(value, float)  # leaders are scalar joints (checked by parse)
    for follower in reversed(chain):
        mimic = follower.mimic
        assert mimic is not None
        value = mimic.multiplier * value + mimic.offset
        if not abs(value) <= MAX_MAGNITUDE:  # inf and NaN too
            raise ConfigurationError(
                f'Joint "{follower.name}" mimics "{mimic.leader}" (multiplier '
                f"{mimic.multiplier}, offset {mimic.offset}): its derived value {value} is "
                f"beyond MAX_MAGNITUDE = {MAX_MAGNITUDE:g}; forward kinematics would overflow"
            )
        values[follower.name] = value
    return value


def _ragged(value: object) -> bool:
    """Whether numpy cannot make one array of ``value`` (nested lists of unequal length)."""
    try:
        np.asarray(value)
    except (TypeError, ValueError):
        return True
    return False


def real_array(value: object, what: str, kind: str = "a number") -> np.ndarray:
    """``value`` as a float64 array of finite numbers within ``MAX_MAGNITUDE``; else a
    ConfigurationError ``"{what} {value} is not {kind}"`` (or NaN, or beyond the bound): a
    string (never parsed), a bool (also in a list), a complex number, None, a ragged list."""

    def error(problem: str) -> ConfigurationError:
        return ConfigurationError(f"{what} {shown(value)} {problem}")

    beyond = f"is beyond MAX_MAGNITUDE = {MAX_MAGNITUDE:g}; forward kinematics would overflow"
    try:
        array = real_floats(value, what, ConfigurationError)
    except ConfigurationError:
        if isinstance(value, (str, bytes)) or holds_bool(value):
            raise error(f"is not {kind}") from None
        if not_real(value) == "an int beyond float64":
            raise error(beyond) from None
        dtype = np.asarray(value, dtype=object if _ragged(value) else None).dtype
        detail = "" if dtype.kind == "O" else f" (dtype {dtype})"
        raise error(f"is not {kind}{detail}") from None
    if not np.all(np.isfinite(array)):
        raise error("is NaN or inf")
    if np.any(np.abs(array) > MAX_MAGNITUDE):
        raise error(beyond)
    return array


def as_pose(value: object, what: str) -> np.ndarray:
    """A checked rigid transform (4, 4) from user input, else ConfigurationError."""
    T = real_array(value, what, "a 4x4 homogeneous matrix of real numbers")
    if T.shape != (4, 4):
        raise ConfigurationError(f"{what} must have shape (4, 4), not {T.shape}")
    if not np.allclose(T[3], [0.0, 0.0, 0.0, 1.0], rtol=0.0, atol=ORTHOGONALITY_TOLERANCE):
        raise ConfigurationError(f"{what} must end in the row [0, 0, 0, 1], not {T[3]}")
    drift = rotation_drift(T[:3, :3])
    if drift > ORTHOGONALITY_TOLERANCE or np.linalg.det(T[:3, :3]) <= 0.0:
        raise ConfigurationError(f"{what} has no rotation block (||R^T R - I||_F = {drift:.3g})")
    T[3] = (0.0, 0.0, 0.0, 1.0)
    return T


def check_value(joint: OracleJoint, value: object, robot: str) -> JointValue:
    """A checked joint value: float (scalar joints), (4, 4) pose (floating), (3,) (planar)."""
    where = f'Joint "{joint.name}" ({joint.type}) of {robot}'
    if joint.type == "fixed":
        raise ConfigurationError(f"{where} is fixed and takes no value")
    if joint.type == "floating":
        return as_pose(value, where)
    if type(value) is float and joint.type != "planar" and abs(value) <= MAX_MAGNITUDE:
        return value  # the common case, checked at once (NaN fails the comparison)
    array = real_array(value, f"{where}: value")
    expected = (3,) if joint.type == "planar" else ()
    if array.shape != expected:
        wanted = "(x [m], y [m], yaw [rad])" if joint.type == "planar" else "one number"
        raise ConfigurationError(f"{where} takes {wanted}, not shape {array.shape}")
    if joint.type == "planar":
        return (float(array[0]), float(array[1]), float(array[2]))
    return float(array)
