"""An independent, hand-rolled forward-kinematics oracle: the debugging reference.

It reads URDF itself (``xml.etree.ElementTree``) and composes plain 4x4
homogeneous matrices with numpy. It never imports Pinocchio, urdfdom or any
kinechain module except the ground's :mod:`kinechain.errors`, :mod:`kinechain.constants` and
:mod:`kinechain.checks` (the input converters) and its own ``kinechain.verify.oracle_*``
modules, so that a bug in the main engine cannot hide in the check. Clarity beats speed. This module is the entry point (:func:`parse`,
:func:`forward_kinematics`, :class:`OracleTree`); the pieces live beside it:

* :mod:`kinechain.verify.oracle_geometry`: rotations, joint motions, the oracle's own
  rotation re-projection and its own joint-type table;
* :mod:`kinechain.verify.oracle_xml`: reading and checking the URDF (parsing decisions);
* :mod:`kinechain.verify.oracle_values`: checked joint values, mimic joints derived;
* :mod:`kinechain.verify.oracle_jacobian`: the geometric Jacobian's columns;
* :mod:`kinechain.verify.oracle_mjcf`: MJCF read on its own, MuJoCo's kinematics by hand
  (:func:`parse_mjcf`).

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

Jacobians and drift
-------------------
* Jacobians (:meth:`OracleTree.jacobian`) are assembled column by column from each
  joint's own axis and frame (the geometric formula), never by differentiating FK, so that
  finite differences of the FK are an independent check of them.
* Drift guard: after each link pose is composed, ``||R^T R - I||_F`` is measured; the
  largest value is kept in :attr:`OracleTree.max_drift`, and a rotation whose drift exceeds
  ``REPROJECT_THRESHOLD`` is re-projected onto SO(3) by :func:`reproject_rotation`.
"""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from kinechain.checks import flag
from kinechain.errors import ConfigurationError, FrameNotFoundError
from kinechain.verify.oracle_geometry import (
    JOINT_TYPES,
    JointValue,
    drift_guard,
    motion_matrix,
    origin_matrix,
    planar_basis,
    reproject_rotation,
    rotation_axis_angle,
    rotation_drift,
    rotation_rpy,
)
from kinechain.verify.oracle_jacobian import column_labels, column_slices, geometric_jacobian
from kinechain.verify.oracle_mjcf import MjcfOracle, parse_mjcf
from kinechain.verify.oracle_values import as_pose, joint_values
from kinechain.verify.oracle_xml import OracleJoint, OracleMimic, read_urdf

__all__ = [
    "JOINT_TYPES",
    "MjcfOracle",
    "OracleJoint",
    "OracleMimic",
    "OracleTree",
    "forward_kinematics",
    "motion_matrix",
    "origin_matrix",
    "parse",
    "parse_mjcf",
    "planar_basis",
    "reproject_rotation",
    "rotation_axis_angle",
    "rotation_drift",
    "rotation_rpy",
]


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
    _columns: dict[str, slice] = field(init=False, repr=False)

    def __post_init__(self) -> None:
        self._by_name = {joint.name: joint for joint in self.joints}
        self._parent_joint = {joint.child: joint for joint in self.joints}
        self._link_set = frozenset(self.links)
        independent = [self._by_name[name] for name in self.independent_joint_names]
        self._columns = column_slices(independent)

    def forward_kinematics(
        self, joints: Mapping[str, object] | None = None, *, root_pose: np.ndarray | None = None
    ) -> dict[str, np.ndarray]:
        """Pose of every link, ``{link: T_root_link}``, each a fresh float64 array (4, 4).

        ``joints`` maps joint names to values (see the module docstring). With ``root_pose``
        (``T_world_root``, shape (4, 4)) every pose is premultiplied by it, i.e. the result is
        ``T_world_link``. Updates :attr:`max_drift`.
        """
        values = joint_values(self.name, self.joints, self._by_name, joints)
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
        T_root_root = np.eye(4) if root_pose is None else as_pose(root_pose, what)
        T_root_root, max_drift = drift_guard(T_root_root)
        poses: dict[str, np.ndarray] = {self.root: T_root_root}
        joint_frames: dict[str, np.ndarray] = {}
        for joint in self.joints:  # tree order: the parent's pose is already known
            T_root_parent = poses[joint.parent]
            T_root_joint = T_root_parent @ origin_matrix(joint.xyz, joint.rpy)
            T_joint_child = motion_matrix(joint.type, joint.axis, values.get(joint.name))
            T_root_child, drift = drift_guard(T_root_joint @ T_joint_child)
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
        independent = [self._by_name[name] for name in self.independent_joint_names]
        return column_labels(independent, include_base=include_base)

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
        is the body Jacobian, Pinocchio's ``LOCAL``. ``include_base=True`` (a floating base)
        adds six columns first for the base twist ``(v_b, w_b)``: the linear velocity of the
        root link's origin and its angular velocity, both in the root link's frame, i.e.
        Pinocchio's free-flyer velocity ``v[:6]`` (LOCAL to the root link).
        """
        self._check_link("frame", frame, required=True)
        self._check_link("expressed_in", expressed_in)
        include_base = flag(include_base, "include_base")
        values = joint_values(self.name, self.joints, self._by_name, joints)
        poses, joint_frames = self._compose(values, base_pose, "base_pose")
        return self._jacobian_at(frame, poses, joint_frames, include_base, expressed_in)

    def jacobians(
        self,
        joints: Mapping[str, object] | None = None,
        *,
        frames: Sequence[str] | None = None,
        body: bool = False,
        base_pose: np.ndarray | None = None,
        include_base: bool = False,
    ) -> dict[str, np.ndarray]:
        """``{frame: J}`` (6, n) for each link in ``frames`` (default: every link), from one
        FK: each the matrix :meth:`jacobian` gives for that frame, expressed in the base
        frame, or with ``body=True`` in the frame itself (``expressed_in=frame``)."""
        if isinstance(frames, (str, bytes)) or not (frames is None or _iterable(frames)):
            raise ConfigurationError(
                f"jacobians frames must be a list of link names (or None for every link), "
                f"got {type(frames).__name__}; for one link use jacobian(frame)"
            )
        frames = self.links if frames is None else tuple(frames)
        for frame in frames:
            self._check_link("frame", frame, required=True)
        body, include_base = flag(body, "body"), flag(include_base, "include_base")
        values = joint_values(self.name, self.joints, self._by_name, joints)
        poses, joint_frames = self._compose(values, base_pose, "base_pose")
        return {
            frame: self._jacobian_at(
                frame, poses, joint_frames, include_base, frame if body else None
            )
            for frame in frames
        }

    def _jacobian_at(
        self,
        frame: str,
        poses: Mapping[str, np.ndarray],
        joint_frames: Mapping[str, np.ndarray],
        include_base: bool,
        expressed_in: str | None,
    ) -> np.ndarray:
        """The Jacobian of ``frame`` from composed link poses and joint frames."""
        moving = []
        link = frame
        while link != self.root:  # walk up from frame: only these joints move it
            joint = self._parent_joint[link]
            if joint.type != "fixed":
                moving.append((joint, *self._leader(joint)))
            link = joint.parent
        return geometric_jacobian(
            frame,
            moving,
            self._columns,
            poses,
            joint_frames,
            root=self.root,
            include_base=include_base,
            expressed_in=expressed_in,
        )

    def _check_link(self, what: str, link: object, *, required: bool = False) -> None:
        """``link`` (the ``what`` argument of :meth:`jacobian`) is a link's name (or None,
        unless ``required``)."""
        if (link is not None or required) and (
            not isinstance(link, str) or link not in self._link_set
        ):
            error = FrameNotFoundError.for_name(link, self.name, self.links, kind="link")
            error.args = (f"jacobian {what}: {error}",)  # which argument named it
            raise error

    def _leader(self, joint: OracleJoint) -> tuple[OracleJoint, float]:
        """The independent joint that drives ``joint`` and d(joint) / d(leader)."""
        multiplier = 1.0
        while joint.mimic is not None:
            multiplier *= joint.mimic.multiplier
            joint = self._by_name[joint.mimic.leader]
        return joint, multiplier


def _iterable(value: object) -> bool:
    try:
        iter(value)  # type: ignore[call-overload]
    except TypeError:
        return False
    return True


def parse(urdf: str | os.PathLike[str]) -> OracleTree:
    """Parse a URDF file path, or the XML text itself (a str starting with "<"), once.

    Raises :class:`~kinechain.errors.URDFError` naming the file and the problem (see
    :mod:`kinechain.verify.oracle_xml` for what is refused)."""
    name, root, links, joints, order = read_urdf(urdf)
    return OracleTree(name, root, links, joints, joint_order=order)


def forward_kinematics(
    urdf: str | os.PathLike[str],
    joints: Mapping[str, object] | None = None,
    *,
    root_pose: np.ndarray | None = None,
) -> dict[str, np.ndarray]:
    """``{link: T_root_link}`` (4, 4) for every link; see :meth:`OracleTree.forward_kinematics`."""
    return parse(urdf).forward_kinematics(joints, root_pose=root_pose)
