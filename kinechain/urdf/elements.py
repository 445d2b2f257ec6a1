"""What a validated URDF holds: joints, mimics, links and their shapes (frozen values),
and the URDF specification's own lists of joint types and geometry shapes.

The URDF layer keeps the specification's list of joint type names (:data:`JOINT_TYPES`);
which of them a :class:`kinechain.Robot` supports, and how they map to Pinocchio, is the
robot layer's joint-type table (``kinechain.layout.joint_types``).

Units: lengths [m], angles [rad], velocities [m/s] or [rad/s], efforts [N] or [N m],
exactly as the URDF states them.
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = [
    "JOINT_TYPES",
    "GEOMETRY_KINDS",
    "ONE_DOF_TYPES",
    "LIMITED_TYPES",
    "NO_AXIS_TYPES",
    "JOINT_DOF",
    "UrdfMimic",
    "UrdfJoint",
    "UrdfGeometry",
    "UrdfLink",
]

#: The joint types the URDF format defines.
JOINT_TYPES: tuple[str, ...] = (
    "revolute",
    "continuous",
    "prismatic",
    "fixed",
    "floating",
    "planar",
)

#: The geometry shapes the URDF format defines.
GEOMETRY_KINDS: tuple[str, ...] = ("mesh", "box", "cylinder", "sphere")

#: Joint types with one degree of freedom (the only ones a mimic may relate).
ONE_DOF_TYPES = frozenset({"revolute", "continuous", "prismatic"})

#: Joint types whose position limits are meaningful (and required by URDF).
LIMITED_TYPES = frozenset({"revolute", "prismatic"})

#: Joint types for which URDF ignores ``<axis>``.
NO_AXIS_TYPES = frozenset({"fixed", "floating"})

#: Degrees of freedom of each joint type [joint coordinates].
JOINT_DOF = {"revolute": 1, "continuous": 1, "prismatic": 1, "planar": 3, "floating": 6, "fixed": 0}


@dataclass(frozen=True)
class UrdfMimic:
    """``<mimic>``: this joint's value is ``multiplier * q[joint] + offset``.

    ``offset`` is in the follower's unit ([rad] or [m]); ``multiplier`` is
    follower unit per leader unit.
    """

    joint: str
    multiplier: float
    offset: float


@dataclass(frozen=True)
class UrdfJoint:
    """One top-level ``<joint>`` of a URDF.

    ``xyz`` [m] and ``rpy`` [rad] are the ``<origin>`` of the joint frame in the
    parent link frame. ``axis`` is a unit vector in the joint frame (the URDF
    default ``(1, 0, 0)`` when absent, and always for fixed/floating joints).
    ``lower``/``upper`` are the position limits [rad] or [m] of revolute and
    prismatic joints (``None`` for every other type, and ``None`` on a revolute or
    prismatic joint read as unlimited: see :mod:`kinechain.urdf.reader`); ``velocity``
    [rad/s or m/s] and ``effort`` [N m or N] come from ``<limit>`` when present.
    ``line`` is the line of the ``<joint`` start tag.
    """

    name: str
    type: str
    parent: str
    child: str
    xyz: tuple[float, float, float]
    rpy: tuple[float, float, float]
    axis: tuple[float, float, float]
    lower: float | None
    upper: float | None
    velocity: float | None
    effort: float | None
    mimic: UrdfMimic | None
    line: int


@dataclass(frozen=True)
class UrdfGeometry:
    """The shape of a ``<visual>`` or ``<collision>``.

    ``kind`` is one of :data:`GEOMETRY_KINDS`; ``filename`` is the mesh
    reference exactly as written (``package://...``, ``file://...`` or a path)
    for meshes and ``None`` otherwise; ``line`` is the line of the shape
    element (``<mesh``, ``<box``, ...).
    """

    kind: str
    filename: str | None
    line: int


@dataclass(frozen=True)
class UrdfLink:
    """One top-level ``<link>`` of a URDF; ``line`` is that of its start tag.

    ``visuals`` and ``collisions`` hold the well-formed shapes; a malformed
    ``<visual>``/``<collision>`` (e.g. ``<mesh scale="1 1 1 1">``) is left out of them,
    its start-tag line recorded in ``dropped_visuals``/``dropped_collisions`` and a
    warning in :attr:`UrdfRobot.warnings` (Pinocchio drops such an element too).
    """

    name: str
    line: int
    visuals: tuple[UrdfGeometry, ...]
    collisions: tuple[UrdfGeometry, ...]
    dropped_visuals: tuple[int, ...] = ()
    dropped_collisions: tuple[int, ...] = ()
