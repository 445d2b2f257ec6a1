"""An independent, hand-rolled forward-kinematics oracle: the debugging reference.

It reads URDF itself (``xml.etree.ElementTree``) and composes plain 4x4
homogeneous matrices with numpy. It never imports Pinocchio, urdfdom or any
kinechain module except :mod:`kinechain.errors` and :mod:`kinechain.constants`,
so that a bug in the main engine cannot hide in the check. Clarity beats speed.

Conventions
-----------
* ``T_A_B`` (shape (4, 4)) maps a point given in frame B into frame A:
  ``p_A = T_A_B @ p_B``. Lengths are metres [m], angles radians [rad].
* A joint sits between its parent link and its child link:
  ``T_parent_child = T_parent_joint @ T_joint_child`` where
  ``T_parent_joint = origin_matrix(xyz, rpy)`` is the fixed ``<origin>`` and
  ``T_joint_child = motion_matrix(type, axis, value)`` is the joint motion.
* URDF ``rpy`` is fixed-axis roll, pitch, yaw: ``R = Rz(yaw) @ Ry(pitch) @ Rx(roll)``.

Joint values (the ``joints`` mapping, by joint name)
----------------------------------------------------
* revolute / continuous: angle [rad] about the axis; prismatic: distance [m] along it.
* floating: the 4x4 pose ``T_joint_child`` of the child in the joint frame (after origin).
* planar: ``(x, y, yaw)``: ``T_joint_child = [R(axis, yaw) | x*u + y*v]`` with the in-plane
  basis ``(u, v)`` = first two columns of the *shortest rotation taking z onto the axis*
  (so axis z gives exactly ``(x, y)``, axis x gives ``(-z, y)``; axis -z, where the
  shortest rotation is not unique, takes the half-turn about x and gives ``(x, -y)``).
  ``(u, v, axis)`` is always right-handed.
* Missing joints are 0 (floating: identity, planar: (0, 0, 0)). Fixed joints take no value.
* Mimic joints are derived: ``value = multiplier * leader + offset`` (chains resolved
  transitively); an explicit value is accepted only if it equals the derived one to 1e-12.

Parsing decisions
-----------------
* Only regular files are read: a directory, FIFO, device or socket is refused from
  ``os.stat`` before anything is opened. A ``<!DOCTYPE>`` that carries a DTD (an internal
  subset or an external DTD) is refused: ElementTree would apply its attribute defaults and
  entities, Pinocchio would not. Whitespace before ``<?xml`` is skipped, as TinyXML2 does.
* Only top-level ``<link>``/``<joint>`` children of ``<robot>`` count (``<joint>`` inside
  ``<transmission>`` is not kinematic). A missing ``<robot name>`` is a :class:`URDFError`.
* A ``<mimic>`` on a fixed joint is ignored (nothing to derive; talos_reduced.urdf has
  such joints); on a floating or planar joint, or naming a missing joint, it is an error.
* ``<axis>`` is read only for joints that move along it (revolute, continuous, prismatic,
  planar); fixed/floating joints ignore it, as urdfdom does (many real URDFs give fixed
  joints ``<axis xyz="0 0 0"/>``). A missing ``<axis>`` is (1, 0, 0); an ``<axis>`` without
  ``xyz`` or with a zero vector is an error. Joint limits are not read or checked.
* Jacobians (:meth:`OracleTree.jacobian`) are assembled column by column from each
  joint's own axis and frame (the geometric formula), never by differentiating FK, so that
  finite differences of the FK are an independent check of them.
* Drift guard: after each link pose is composed, ``||R^T R - I||_F`` is measured; the
  largest value is kept in :attr:`OracleTree.max_drift`, and a rotation whose drift exceeds
  ``REPROJECT_THRESHOLD`` is re-projected onto SO(3) by :func:`reproject_rotation`.
"""

from __future__ import annotations

import math
import os
import stat
import xml.etree.ElementTree as ET
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np

from kinechain.constants import MAX_URDF_BYTES, ORTHOGONALITY_TOLERANCE, REPROJECT_THRESHOLD
from kinechain.errors import (
    ConfigurationError,
    FrameNotFoundError,
    JointNotFoundError,
    URDFError,
    unknown_name_message,
)

__all__ = [
    "JOINT_TYPES",
    "OracleJoint",
    "OracleMimic",
    "OracleTree",
    "forward_kinematics",
    "motion_matrix",
    "origin_matrix",
    "parse",
    "planar_basis",
    "reproject_rotation",
    "rotation_axis_angle",
    "rotation_drift",
    "rotation_rpy",
]

#: Every URDF joint type the oracle knows.
JOINT_TYPES = ("fixed", "revolute", "continuous", "prismatic", "floating", "planar")
#: Joint types whose value is one number (and which may mimic or be mimicked).
SCALAR_JOINT_TYPES = ("revolute", "continuous", "prismatic")
#: Joint types that read ``<axis>``.
AXIS_JOINT_TYPES = ("revolute", "continuous", "prismatic", "planar")
#: The URDF default axis when ``<axis>`` is absent.
DEFAULT_AXIS = (1.0, 0.0, 0.0)
#: How far an explicit mimic value may be from the derived one [rad or m].
MIMIC_TOLERANCE = 1e-12
#: An axis shorter than this counts as zero [dimensionless].
ZERO_AXIS_NORM = 1e-12

Vector3 = tuple[float, float, float]
#: A checked joint value: float [rad or m], planar (x [m], y [m], yaw [rad]), floating (4, 4).
JointValue = float | Vector3 | np.ndarray


# --------------------------------------------------------------------------- geometry


def rotation_rpy(rpy: Sequence[float]) -> np.ndarray:
    """URDF fixed-axis rotation ``R = Rz(yaw) @ Ry(pitch) @ Rx(roll)``, shape (3, 3).

    ``rpy`` = (roll, pitch, yaw) [rad]: first roll about x, then pitch about the *fixed* y,
    then yaw about the *fixed* z.
    """
    roll, pitch, yaw = (float(a) for a in rpy)
    cr, sr = math.cos(roll), math.sin(roll)
    cp, sp = math.cos(pitch), math.sin(pitch)
    cy, sy = math.cos(yaw), math.sin(yaw)
    R_x = np.array([[1.0, 0.0, 0.0], [0.0, cr, -sr], [0.0, sr, cr]])
    R_y = np.array([[cp, 0.0, sp], [0.0, 1.0, 0.0], [-sp, 0.0, cp]])
    R_z = np.array([[cy, -sy, 0.0], [sy, cy, 0.0], [0.0, 0.0, 1.0]])
    return R_z @ R_y @ R_x


def skew(v: Sequence[float]) -> np.ndarray:
    """The cross-product matrix ``[v]x`` with ``[v]x @ w == v x w``, shape (3, 3)."""
    x, y, z = (float(c) for c in v)
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


def rotation_axis_angle(axis: Sequence[float], angle: float) -> np.ndarray:
    """Rotation by ``angle`` [rad] about ``axis`` (normalised here), shape (3, 3).

    Rodrigues: ``R = cos(a) I + sin(a) [k]x + (1 - cos(a)) k k^T`` for the unit axis k.
    """
    k = np.asarray(axis, dtype=float).reshape(3)
    norm = float(np.linalg.norm(k))
    if not norm > ZERO_AXIS_NORM:
        raise ValueError(f"rotation axis {tuple(k)} has no direction")
    k = k / norm
    c, s = math.cos(angle), math.sin(angle)
    return c * np.eye(3) + s * skew(k) + (1.0 - c) * np.outer(k, k)


def homogeneous(R: np.ndarray, p: Sequence[float]) -> np.ndarray:
    """The 4x4 ``[[R, p], [0, 0, 0, 1]]`` from a rotation (3, 3) and a translation (3,) [m]."""
    T = np.eye(4)
    T[:3, :3] = R
    T[:3, 3] = np.asarray(p, dtype=float).reshape(3)
    return T


def origin_matrix(xyz: Sequence[float], rpy: Sequence[float]) -> np.ndarray:
    """``T_parent_joint`` of a URDF ``<origin xyz rpy>``, shape (4, 4); xyz [m], rpy [rad]."""
    return homogeneous(rotation_rpy(rpy), xyz)


def planar_basis(axis: Sequence[float]) -> tuple[np.ndarray, np.ndarray]:
    """The in-plane basis ``(u, v)`` of a planar joint with normal ``axis``, each shape (3,).

    ``u, v`` are the images of x, y under the shortest rotation taking z onto the unit axis
    n: the rotation by ``atan2(|z x n|, z.n)`` about ``z x n``. For n = z that is the identity,
    so (u, v) = (x, y) exactly; for n = -z (no unique shortest rotation) it is the half-turn
    about x: (x, -y). ``(u, v, n)`` is right-handed.
    """
    n = np.asarray(axis, dtype=float).reshape(3)
    n = n / np.linalg.norm(n)
    sin_angle = math.hypot(n[0], n[1])  # |z x n|, accurate also near n = -z
    if sin_angle == 0.0:
        turn_axis = np.array([1.0, 0.0, 0.0])
    else:
        turn_axis = np.array([-n[1], n[0], 0.0]) / sin_angle  # z x n, normalised
    R_z_to_n = rotation_axis_angle(turn_axis, math.atan2(sin_angle, n[2]))
    return R_z_to_n[:, 0], R_z_to_n[:, 1]


def motion_matrix(
    joint_type: str, axis: Sequence[float], value: JointValue | None = None
) -> np.ndarray:
    """``T_joint_child``: the motion of a joint of ``joint_type`` at ``value``, shape (4, 4).

    ``axis`` is the unit joint axis in the joint frame. ``value``: revolute/continuous
    angle [rad]; prismatic distance [m]; floating 4x4 pose; planar (x [m], y [m], yaw [rad]);
    fixed ignores it. ``None`` means the zero configuration.
    """
    if joint_type == "fixed":
        return np.eye(4)
    if joint_type in ("revolute", "continuous"):
        angle = 0.0 if value is None else float(value)
        return homogeneous(rotation_axis_angle(axis, angle), (0.0, 0.0, 0.0))
    if joint_type == "prismatic":
        distance = 0.0 if value is None else float(value)
        return homogeneous(np.eye(3), distance * np.asarray(axis, dtype=float))
    if joint_type == "floating":
        return np.eye(4) if value is None else np.array(value, dtype=float).reshape(4, 4)
    if joint_type == "planar":
        x, y, yaw = (0.0, 0.0, 0.0) if value is None else (float(c) for c in value)
        u, v = planar_basis(axis)
        return homogeneous(rotation_axis_angle(axis, yaw), x * u + y * v)
    raise ValueError(f'unknown joint type "{joint_type}"; valid types: {", ".join(JOINT_TYPES)}')


def rotation_drift(R: np.ndarray) -> float:
    """``||R^T R - I||_F`` of a rotation block (3, 3) [dimensionless]; 0 for a true rotation."""
    return float(np.linalg.norm(R.T @ R - np.eye(3)))


def reproject_rotation(R: np.ndarray) -> np.ndarray:
    """The rotation in SO(3) closest to ``R`` (3, 3): ``U @ diag(1, 1, det(U V^T)) @ V^T``."""
    U, _, Vt = np.linalg.svd(R)
    d = float(np.linalg.det(U @ Vt))
    return U @ np.diag([1.0, 1.0, d]) @ Vt


# --------------------------------------------------------------------------- parsed form


class OracleMimic(NamedTuple):
    """``value = multiplier * value(leader) + offset``."""

    leader: str
    multiplier: float
    offset: float


@dataclass(frozen=True)
class OracleJoint:
    """One URDF joint. ``xyz`` [m] and ``rpy`` [rad] are its ``<origin>`` in the parent link
    frame; ``axis`` is the unit axis in the joint frame ((1, 0, 0) for fixed/floating)."""

    name: str
    type: str
    parent: str
    child: str
    xyz: Vector3
    rpy: Vector3
    axis: Vector3
    mimic: OracleMimic | None = None


@dataclass(eq=False)
class OracleTree:
    """A parsed URDF: links and joints in tree order (parents before children)."""

    name: str
    root: str
    links: tuple[str, ...]
    joints: tuple[OracleJoint, ...]
    #: Largest ``||R^T R - I||_F`` measured by the last :meth:`forward_kinematics` call.
    max_drift: float = 0.0
    #: Joint names in URDF document order (empty: the tree order of ``joints``).
    joint_order: tuple[str, ...] = field(default=(), repr=False)
    _by_name: dict[str, OracleJoint] = field(init=False, repr=False)
    _parent_joint: dict[str, OracleJoint] = field(init=False, repr=False)
    _link_set: frozenset[str] = field(init=False, repr=False)

    def __post_init__(self) -> None:
        self._by_name = {joint.name: joint for joint in self.joints}
        self._parent_joint = {joint.child: joint for joint in self.joints}
        self._link_set = frozenset(self.links)

    def forward_kinematics(
        self, joints: Mapping[str, object] | None = None, *, root_pose: np.ndarray | None = None
    ) -> dict[str, np.ndarray]:
        """Pose of every link, ``{link: T_root_link}``, each a fresh float64 array (4, 4).

        ``joints`` maps joint names to values (see the module docstring). With ``root_pose``
        (``T_world_root``, shape (4, 4)) every pose is premultiplied by it, i.e. the result is
        ``T_world_link``. Updates :attr:`max_drift`.
        """
        values = self._joint_values(joints)
        poses, _ = self._compose(values, root_pose, "root_pose")
        return {link: poses[link].copy() for link in self.links}

    def _compose(
        self, values: Mapping[str, JointValue], root_pose: object, what: str
    ) -> tuple[dict[str, np.ndarray], dict[str, np.ndarray]]:
        """``({link: T_root_link}, {joint: T_root_joint})``: every link pose, and every joint
        frame (the parent's pose times the ``<origin>``, before the joint's motion).
        Updates :attr:`max_drift`."""
        # "root" below is the frame poses are expressed in: the root link, or the world
        # frame of root_pose when one is given.
        T_root_root = np.eye(4) if root_pose is None else _as_pose(root_pose, what)
        T_root_root, max_drift = _drift_guard(T_root_root)
        poses: dict[str, np.ndarray] = {self.root: T_root_root}
        joint_frames: dict[str, np.ndarray] = {}
        for joint in self.joints:  # tree order: the parent's pose is already known
            T_root_parent = poses[joint.parent]
            T_root_joint = T_root_parent @ origin_matrix(joint.xyz, joint.rpy)
            T_joint_child = motion_matrix(joint.type, joint.axis, values.get(joint.name))
            T_root_child, drift = _drift_guard(T_root_joint @ T_joint_child)
            max_drift = max(max_drift, drift)
            joint_frames[joint.name] = T_root_joint
            poses[joint.child] = T_root_child
        self.max_drift = max_drift
        return poses, joint_frames

    # ------------------------------------------------------------------ Jacobians

    @property
    def independent_joint_names(self) -> tuple[str, ...]:
        """The joints that take a value of their own, in URDF document order: every joint but
        fixed ones and mimic followers. The Jacobian's columns come in this order."""
        order = self.joint_order or tuple(joint.name for joint in self.joints)
        return tuple(
            name
            for name in order
            if self._by_name[name].type != "fixed" and self._by_name[name].mimic is None
        )

    def jacobian_columns(self, *, include_base: bool = False) -> tuple[str, ...]:
        """A label for each column of :meth:`jacobian`, in order.

        A revolute, continuous or prismatic joint is its name; a planar joint gives
        ``name:x``, ``name:y``, ``name:yaw``; a floating joint ``name:vx`` ... ``name:wz``;
        ``include_base=True`` puts ``base:vx, base:vy, base:vz, base:wx, base:wy, base:wz``
        first.
        """
        labels = [f"base:{c}" for c in _TWIST_LABELS] if include_base else []
        for name in self.independent_joint_names:
            kind = self._by_name[name].type
            if kind == "planar":
                labels += [f"{name}:{c}" for c in ("x", "y", "yaw")]
            elif kind == "floating":
                labels += [f"{name}:{c}" for c in _TWIST_LABELS]
            else:
                labels.append(name)
        return tuple(labels)

    def jacobian(
        self,
        frame: str,
        joints: Mapping[str, object] | None = None,
        *,
        expressed_in: str | None = None,
        base_pose: np.ndarray | None = None,
        include_base: bool = False,
    ) -> np.ndarray:
        """The geometric Jacobian of link ``frame``, shape (6, n), a fresh float64 array.

        Rows ``(vx, vy, vz, wx, wy, wz)``: the velocity [m/s] of the *origin of* ``frame``
        and the angular velocity [rad/s] of ``frame``, per unit joint rate ([rad/s] or
        [m/s]). Columns: :meth:`jacobian_columns` (the :attr:`independent_joint_names`,
        document order). Each column is built from the joint's own axis and frame, never
        by differentiating: revolute/continuous (angle rate) ``(w x (p - p_j), w)`` with
        ``w`` the axis and ``p_j`` the joint origin; prismatic ``(w, 0)``; planar
        ``(u, 0), (v, 0), (n x (p - p_c), n)`` (``p_c`` the child origin); floating, the
        child's twist in the child frame, linear then angular. A mimic follower adds
        ``multiplier`` times its own column to its (ultimate) leader's column; joints not
        between the root and ``frame`` give zero columns.

        ``expressed_in=None`` expresses both halves in the base frame: the root link, or
        the world frame of ``base_pose`` (``T_world_root``, (4, 4)) when one is given, i.e.
        Pinocchio's ``LOCAL_WORLD_ALIGNED``. ``expressed_in=link`` rotates both halves by
        ``R_link_base`` (the point stays the origin of ``frame``); ``expressed_in=frame``
        is the body Jacobian, Pinocchio's ``LOCAL``.

        ``include_base=True`` (a floating base) adds six columns first for the base twist
        ``(v_b, w_b)``: the linear velocity of the root link's origin and its angular
        velocity, both expressed in the root link's frame, i.e. Pinocchio's free-flyer
        velocity ``v[:6]`` (LOCAL to the root link).
        """
        for what, link in (("frame", frame), ("expressed_in", expressed_in)):
            if link is not None and (not isinstance(link, str) or link not in self._link_set):
                raise FrameNotFoundError(
                    f"jacobian {what}: "
                    + unknown_name_message("link", str(link), self.name, list(self.links))
                )
        values = self._joint_values(joints)
        poses, joint_frames = self._compose(values, base_pose, "base_pose")
        point = poses[frame][:3, 3]
        blocks = {
            name: np.zeros((6, _JACOBIAN_WIDTH.get(self._by_name[name].type, 1)))
            for name in self.independent_joint_names
        }
        link = frame
        while link != self.root:  # walk up from frame: only these joints move it
            joint = self._parent_joint[link]
            if joint.type != "fixed":
                leader, multiplier = self._leader(joint)
                own = _joint_columns(joint, joint_frames[joint.name], poses[joint.child], point)
                blocks[leader] += multiplier * own
            link = joint.parent
        parts = [blocks[name] for name in self.independent_joint_names]
        if include_base:
            T_base = poses[self.root]
            parts.insert(0, _twist_columns(T_base[:3, :3], T_base[:3, 3], point))
        J = np.hstack(parts) if parts else np.zeros((6, 0))
        if expressed_in is not None:
            R_link_base = poses[expressed_in][:3, :3].T
            J = np.vstack((R_link_base @ J[:3], R_link_base @ J[3:]))
        return J

    def _leader(self, joint: OracleJoint) -> tuple[str, float]:
        """The independent joint that drives ``joint`` and d(joint) / d(leader)."""
        multiplier = 1.0
        while joint.mimic is not None:
            multiplier *= joint.mimic.multiplier
            joint = self._by_name[joint.mimic.leader]
        return joint.name, multiplier

    def _joint_values(self, joints: Mapping[str, object] | None) -> dict[str, JointValue]:
        """Checked values of every joint that has one, mimic joints derived."""
        if joints is None:
            joints = {}
        if not isinstance(joints, Mapping):
            raise ConfigurationError(
                f"joints must be a mapping from joint name to value, not {type(joints).__name__}"
            )
        values: dict[str, JointValue] = {}
        explicit_mimic: dict[str, float] = {}
        for name, value in joints.items():
            joint = self._by_name.get(name)
            if joint is None:
                choices = [j.name for j in self.joints]
                raise JointNotFoundError(
                    unknown_name_message("joint", str(name), self.name, choices)
                )
            checked = _check_value(joint, value, self.name)
            if joint.mimic is not None and isinstance(checked, float):
                explicit_mimic[name] = checked
            else:
                values[name] = checked
        for joint in self.joints:  # derive mimic joints, following chains to a free leader
            if joint.mimic is not None:
                values[joint.name] = self._mimic_value(joint, values)
        for name, given in explicit_mimic.items():
            derived = values[name]
            assert isinstance(derived, float)
            if not abs(given - derived) <= MIMIC_TOLERANCE:
                mimic = self._by_name[name].mimic
                assert mimic is not None
                raise ConfigurationError(
                    f'Joint "{name}" of {self.name} mimics "{mimic.leader}" (multiplier '
                    f"{mimic.multiplier}, offset {mimic.offset}); its value is derived as "
                    f"{derived!r} and cannot be set to {given!r}"
                )
        return values

    def _mimic_value(self, joint: OracleJoint, values: dict[str, JointValue]) -> float:
        """Value of a mimic joint: walk to the first leader with a known value, then unwind."""
        chain = [joint]
        mimic = joint.mimic
        while mimic is not None and chain[-1].name not in values:
            chain.append(self._by_name[mimic.leader])
            mimic = chain[-1].mimic
        top = chain.pop()
        value = values.get(top.name, 0.0)  # a free leader left out of `joints` is 0
        assert isinstance(value, float)  # leaders are scalar joints (checked by parse)
        for follower in reversed(chain):
            mimic = follower.mimic
            assert mimic is not None
            value = mimic.multiplier * value + mimic.offset
            values[follower.name] = value
        return value


#: Row labels of a twist: linear velocity, then angular velocity.
_TWIST_LABELS = ("vx", "vy", "vz", "wx", "wy", "wz")
#: Jacobian columns of the joint types that have more than one.
_JACOBIAN_WIDTH = {"planar": 3, "floating": 6}


def _revolute_column(axis: np.ndarray, on_axis: np.ndarray, point: np.ndarray) -> np.ndarray:
    """``(w x (p - p_j), w)``, shape (6,): rotation about the unit ``axis`` through
    ``on_axis``, seen at ``point`` (all in the base frame)."""
    return np.concatenate((np.cross(axis, point - on_axis), axis))


def _twist_columns(R: np.ndarray, origin: np.ndarray, point: np.ndarray) -> np.ndarray:
    """Six columns (6, 6) for a body twist of a frame (rotation ``R``, ``origin``) given in
    that frame, linear then angular, as it moves ``point``."""
    linear = [np.concatenate((R[:, k], np.zeros(3))) for k in range(3)]
    angular = [_revolute_column(R[:, k], origin, point) for k in range(3)]
    return np.column_stack(linear + angular)


def _joint_columns(
    joint: OracleJoint, T_base_joint: np.ndarray, T_base_child: np.ndarray, point: np.ndarray
) -> np.ndarray:
    """The joint's own columns (6, k) at ``point``, from its axis and frames (base frame)."""
    R_base_joint = T_base_joint[:3, :3]
    axis = R_base_joint @ np.asarray(joint.axis, dtype=float)
    if joint.type in ("revolute", "continuous"):
        return _revolute_column(axis, T_base_joint[:3, 3], point)[:, None]
    if joint.type == "prismatic":
        return np.concatenate((axis, np.zeros(3)))[:, None]
    if joint.type == "planar":
        u, v = (R_base_joint @ b for b in planar_basis(joint.axis))
        yaw = _revolute_column(axis, T_base_child[:3, 3], point)
        return np.column_stack(
            (np.concatenate((u, np.zeros(3))), np.concatenate((v, np.zeros(3))), yaw)
        )
    if joint.type == "floating":
        return _twist_columns(T_base_child[:3, :3], T_base_child[:3, 3], point)
    raise ValueError(f'joint "{joint.name}" of type {joint.type} has no Jacobian column')


def _drift_guard(T: np.ndarray) -> tuple[np.ndarray, float]:
    """Measure the rotation drift of a pose (4, 4); re-project it above the threshold."""
    drift = rotation_drift(T[:3, :3])
    if drift > REPROJECT_THRESHOLD:
        T = T.copy()
        T[:3, :3] = reproject_rotation(T[:3, :3])
    return T, drift


def _as_pose(value: object, what: str) -> np.ndarray:
    """A checked rigid transform (4, 4) from user input, else ConfigurationError."""
    try:
        T = np.array(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ConfigurationError(f"{what} must be a 4x4 homogeneous matrix: {exc}") from None
    if T.shape != (4, 4):
        raise ConfigurationError(f"{what} must have shape (4, 4), not {T.shape}")
    if not np.all(np.isfinite(T)):
        raise ConfigurationError(f"{what} holds NaN or inf")
    if not np.allclose(T[3], [0.0, 0.0, 0.0, 1.0], rtol=0.0, atol=ORTHOGONALITY_TOLERANCE):
        raise ConfigurationError(f"{what} must end in the row [0, 0, 0, 1], not {T[3]}")
    drift = rotation_drift(T[:3, :3])
    if drift > ORTHOGONALITY_TOLERANCE or np.linalg.det(T[:3, :3]) <= 0.0:
        raise ConfigurationError(f"{what} has no rotation block (||R^T R - I||_F = {drift:.3g})")
    T[3] = (0.0, 0.0, 0.0, 1.0)
    return T


def _check_value(joint: OracleJoint, value: object, robot: str) -> JointValue:
    """A checked joint value: float (scalar joints), (4, 4) pose (floating), (3,) (planar)."""
    where = f'Joint "{joint.name}" ({joint.type}) of {robot}'
    if joint.type == "fixed":
        raise ConfigurationError(f"{where} is fixed and takes no value")
    if joint.type == "floating":
        return _as_pose(value, where)
    if isinstance(value, (str, bytes, bool)):
        raise ConfigurationError(f"{where}: value {value!r} is not a number")
    try:
        array = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ConfigurationError(f"{where}: value {value!r} is not a number") from None
    expected = (3,) if joint.type == "planar" else ()
    if array.shape != expected:
        wanted = "(x [m], y [m], yaw [rad])" if joint.type == "planar" else "one number"
        raise ConfigurationError(f"{where} takes {wanted}, not shape {array.shape}")
    if not np.all(np.isfinite(array)):
        raise ConfigurationError(f"{where}: value {value!r} is NaN or inf")
    if joint.type == "planar":
        return (float(array[0]), float(array[1]), float(array[2]))
    return float(array)


# --------------------------------------------------------------------------- parsing


def parse(urdf: str | os.PathLike[str]) -> OracleTree:
    """Parse a URDF file path, or the XML text itself (a str starting with "<"), once."""
    robot, where = _read_xml(urdf)
    if robot.tag != "robot":
        raise URDFError(f"{where}: the top element is <{robot.tag}>, not <robot>")
    name = robot.get("name")
    if not name:
        raise URDFError(f"{where}: <robot> has no name attribute (URDF requires one)")
    links: dict[str, None] = {}  # an ordered set, in document order
    for element in robot.findall("link"):
        link = element.get("name")
        if not link:
            raise URDFError(f"{where}: a <link> has no name attribute")
        if link in links:
            raise URDFError(f'{where}: link "{link}" is defined twice')
        links[link] = None
    if not links:
        raise URDFError(f"{where}: robot {name} has no <link>")
    joints = [_parse_joint(element, where) for element in robot.findall("joint")]
    by_name: dict[str, OracleJoint] = {}
    parent_joint_of: dict[str, OracleJoint] = {}
    for joint in joints:
        if joint.name in by_name:
            raise URDFError(f'{where}: joint "{joint.name}" is defined twice')
        by_name[joint.name] = joint
        for role, link in (("parent", joint.parent), ("child", joint.child)):
            if link not in links:
                raise URDFError(
                    f'{where}: joint "{joint.name}" names {role} link "{link}", '
                    "which is not a <link> of the robot"
                )
        if joint.child in parent_joint_of:
            raise URDFError(
                f'{where}: link "{joint.child}" is the child of two joints, '
                f'"{parent_joint_of[joint.child].name}" and "{joint.name}"'
            )
        parent_joint_of[joint.child] = joint
    roots = [link for link in links if link not in parent_joint_of]
    if len(roots) != 1:
        if not roots:
            raise URDFError(f"{where}: robot {name} has no root link (the joints form a cycle)")
        raise URDFError(f"{where}: robot {name} has several root links {roots}; URDF is one tree")
    root = roots[0]
    tree_links, tree_joints = _tree_order(root, joints)
    if len(tree_links) != len(links):
        reached = set(tree_links)
        unreached = [link for link in links if link not in reached]
        raise URDFError(
            f"{where}: links {unreached} are not reached from root link "
            f'"{root}": the joints form a cycle'
        )
    _check_mimics(by_name, where)
    order = tuple(joint.name for joint in joints)
    return OracleTree(name, root, tuple(tree_links), tuple(tree_joints), joint_order=order)


def forward_kinematics(
    urdf: str | os.PathLike[str],
    joints: Mapping[str, object] | None = None,
    *,
    root_pose: np.ndarray | None = None,
) -> dict[str, np.ndarray]:
    """``{link: T_root_link}`` (4, 4) for every link; see :meth:`OracleTree.forward_kinematics`."""
    return parse(urdf).forward_kinematics(joints, root_pose=root_pose)


def _read_xml(urdf: str | os.PathLike[str]) -> tuple[ET.Element, str]:
    """The ``<robot>`` element and a description of where it came from."""
    if isinstance(urdf, str) and urdf.lstrip().startswith("<"):
        where, data = "URDF text", urdf.encode("utf-8")
    else:
        try:
            path = os.fspath(urdf)
        except TypeError:
            raise URDFError(
                f"expected a URDF path or XML text, not {type(urdf).__name__}"
            ) from None
        where = str(path)
        data = _read_file(path, where)
    if len(data) > MAX_URDF_BYTES:
        raise URDFError(f"{where}: larger than {MAX_URDF_BYTES} bytes")
    data = _skip_space_before_declaration(data)
    _refuse_doctype_with_dtd(data, where)
    try:
        return ET.fromstring(data), where
    except ET.ParseError as exc:
        raise URDFError(f"{where}: not well-formed XML: {exc}") from None


#: What a file that is not a regular file is, by the ``stat`` test that recognises it.
_SPECIAL_FILES = (
    (stat.S_ISDIR, "a directory"),
    (stat.S_ISFIFO, "a FIFO (named pipe)"),
    (stat.S_ISCHR, "a character device"),
    (stat.S_ISBLK, "a block device"),
    (stat.S_ISSOCK, "a socket"),
)


def _read_file(path: str | bytes, where: str) -> bytes:
    """The bytes of a regular file; anything else (directory, FIFO, device) is refused
    from ``os.stat`` alone, before it is opened (opening a FIFO blocks)."""
    try:
        mode = os.stat(path).st_mode
    except (OSError, ValueError) as exc:
        reason = getattr(exc, "strerror", None) or exc
        raise URDFError(f"{where}: cannot read URDF file: {reason}") from None
    if not stat.S_ISREG(mode):
        kind = next((k for test, k in _SPECIAL_FILES if test(mode)), "a special file")
        raise URDFError(f"{where}: is {kind}, not a regular file; give the path of a URDF file")
    try:
        with open(path, "rb") as handle:
            return handle.read(MAX_URDF_BYTES + 1)
    except OSError as exc:
        raise URDFError(f"{where}: cannot read URDF file: {exc.strerror or exc}") from None


def _skip_space_before_declaration(data: bytes) -> bytes:
    """Drop whitespace before a leading ``<?xml`` declaration (TinyXML2, and so Pinocchio,
    PyBullet and yourdfpy accept it; expat does not)."""
    stripped = data.lstrip(b" \t\r\n")
    return stripped if stripped.startswith(b"<?xml") else data


def _refuse_doctype_with_dtd(data: bytes, where: str) -> None:
    """Refuse a ``<!DOCTYPE>`` that carries a DTD (an internal subset ``[...]`` or an
    external ``SYSTEM``/``PUBLIC`` one); a bare ``<!DOCTYPE robot>`` passes.

    A DTD can add attributes (``<!ATTLIST>`` defaults) and entities that ElementTree
    applies and Pinocchio's parser ignores. Scans the prolog only (declaration, comments,
    processing instructions), by hand, in the text's own 8-bit or UTF-16 form.
    """
    if data.startswith((b"\xff\xfe", b"\xfe\xff")):
        text = data.decode("utf-16", errors="replace")
    else:
        text = data.decode("latin-1")  # the prolog's markup is ASCII in every 8-bit encoding
    i = 3 if text.startswith("\xef\xbb\xbf") else 0  # a UTF-8 byte order mark
    while True:
        while i < len(text) and text[i] in " \t\r\n":
            i += 1
        if text.startswith("<?", i) or text.startswith("<!--", i):
            end = text.find("?>" if text[i + 1] == "?" else "-->", i + 2)
            if end < 0:
                return  # unterminated: ElementTree reports it
            i = end + 2
            continue
        if not text.startswith("<!DOCTYPE", i):
            return
        line = text.count("\n", 0, i) + 1
        quote, j = "", i + len("<!DOCTYPE")
        words = []
        while j < len(text):
            c = text[j]
            if quote:
                quote = "" if c == quote else quote
            elif c in "\"'":
                quote = c
            elif c == "[":
                raise URDFError(
                    f"{where}:{line}: the <!DOCTYPE> has an internal DTD subset ([...]: "
                    "<!ENTITY>, <!ATTLIST> or <!ELEMENT> declarations); "
                    "URDF needs no DTD; remove the DOCTYPE"
                )
            elif c == ">":
                break
            words.append(c)
            j += 1
        tokens = "".join(words).split()
        if "SYSTEM" in tokens or "PUBLIC" in tokens:
            raise URDFError(
                f"{where}:{line}: the <!DOCTYPE> names an external DTD; "
                "URDF needs no DTD; remove the DOCTYPE"
            )
        i = j + 1


def _parse_number(text: str, where: str, joint: str, attribute: str) -> float:
    """One finite float from an attribute, else URDFError naming joint and attribute."""
    try:
        number = float(text)
    except ValueError:
        number = math.nan
    if not math.isfinite(number):
        raise URDFError(f'{where}: joint "{joint}": {attribute}="{text}" is not a finite number')
    return number


def _parse_triple(
    text: str | None, default: Vector3, where: str, joint: str, attribute: str
) -> Vector3:
    """Three finite floats from an attribute like ``xyz="0 0 1"``; ``default`` if absent."""
    if text is None:
        return default
    parts = text.split()
    if len(parts) != 3:
        raise URDFError(
            f'{where}: joint "{joint}": {attribute}="{text}" must be three finite numbers'
        )
    try:
        x, y, z = (_parse_number(part, where, joint, attribute) for part in parts)
    except URDFError:
        raise URDFError(
            f'{where}: joint "{joint}": {attribute}="{text}" must be three finite numbers'
        ) from None
    return (x, y, z)


def _parse_joint(element: ET.Element, where: str) -> OracleJoint:
    """One top-level ``<joint>`` element."""
    name = element.get("name")
    if not name:
        raise URDFError(f"{where}: a <joint> has no name attribute")
    joint_type = element.get("type")
    if joint_type not in JOINT_TYPES:
        raise URDFError(
            f'{where}: joint "{name}" has type "{joint_type}", which is not a URDF '
            f"joint type; valid types: {', '.join(JOINT_TYPES)}"
        )
    ends = []
    for role in ("parent", "child"):
        end = element.find(role)
        link = None if end is None else end.get("link")
        if not link:
            raise URDFError(f'{where}: joint "{name}" has no <{role} link="..."/>')
        ends.append(link)
    origin = element.find("origin")
    origin_attributes = {} if origin is None else origin.attrib  # no <origin>: identity
    zero = (0.0, 0.0, 0.0)
    xyz = _parse_triple(origin_attributes.get("xyz"), zero, where, name, "origin xyz")
    rpy = _parse_triple(origin_attributes.get("rpy"), zero, where, name, "origin rpy")
    axis = DEFAULT_AXIS
    axis_element = element.find("axis")
    if joint_type in AXIS_JOINT_TYPES and axis_element is not None:
        if axis_element.get("xyz") is None:
            raise URDFError(f'{where}: joint "{name}": <axis> has no xyz attribute')
        raw = _parse_triple(axis_element.get("xyz"), DEFAULT_AXIS, where, name, "axis xyz")
        norm = math.sqrt(sum(c * c for c in raw))
        if not norm > ZERO_AXIS_NORM:
            raise URDFError(f'{where}: joint "{name}" ({joint_type}) has a zero axis {raw}')
        axis = (raw[0] / norm, raw[1] / norm, raw[2] / norm)
    mimic = None
    mimic_element = element.find("mimic")
    if mimic_element is not None and joint_type != "fixed":  # fixed: no value to derive
        leader = mimic_element.get("joint")
        if not leader:
            raise URDFError(f'{where}: joint "{name}": <mimic> has no joint attribute')
        multiplier_text = mimic_element.get("multiplier", "1")
        offset_text = mimic_element.get("offset", "0")
        multiplier = _parse_number(multiplier_text, where, name, "mimic multiplier")
        offset = _parse_number(offset_text, where, name, "mimic offset")
        mimic = OracleMimic(leader, multiplier, offset)
    return OracleJoint(name, joint_type, ends[0], ends[1], xyz, rpy, axis, mimic)


def _tree_order(root: str, joints: list[OracleJoint]) -> tuple[list[str], list[OracleJoint]]:
    """Links and joints depth-first from ``root`` (children in document order)."""
    children: dict[str, list[OracleJoint]] = {}
    for joint in joints:
        children.setdefault(joint.parent, []).append(joint)
    links, ordered = [root], []
    stack = list(reversed(children.get(root, [])))
    while stack:
        joint = stack.pop()
        ordered.append(joint)
        links.append(joint.child)
        stack.extend(reversed(children.get(joint.child, [])))
    return links, ordered


def _check_mimics(by_name: dict[str, OracleJoint], where: str) -> None:
    """Mimic joints and their leaders exist, are scalar, and form no cycle."""
    for joint in by_name.values():
        if joint.mimic is None:
            continue
        if joint.type not in SCALAR_JOINT_TYPES:
            raise URDFError(
                f'{where}: joint "{joint.name}" is {joint.type} and cannot mimic; '
                f"only {', '.join(SCALAR_JOINT_TYPES)} joints can"
            )
        seen = [joint.name]
        current: OracleJoint = joint
        while current.mimic is not None:
            leader = by_name.get(current.mimic.leader)
            if leader is None:
                raise URDFError(
                    f'{where}: joint "{current.name}" mimics "{current.mimic.leader}",'
                    " which is not a joint of the robot"
                )
            if leader.type not in SCALAR_JOINT_TYPES:
                raise URDFError(
                    f'{where}: joint "{current.name}" mimics "{leader.name}", a '
                    f"{leader.type} joint; only {', '.join(SCALAR_JOINT_TYPES)} can lead"
                )
            if leader.name in seen:
                raise URDFError(
                    f"{where}: mimic joints form a cycle: " + " -> ".join(seen + [leader.name])
                )
            seen.append(leader.name)
            current = leader
