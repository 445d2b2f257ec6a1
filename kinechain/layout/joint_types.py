"""The one joint-type table: which URDF joint types a Robot drives, and how.

For each URDF type a :class:`~kinechain.robot.model.Robot` supports, :data:`JOINT_TYPES`
gives the Pinocchio joint models that URDF type becomes (by Pinocchio's ``shortname()``),
the motion kind of each, the size of its slice of Pinocchio's ``q`` and ``v``, and
whether its configuration wraps (a continuous joint's angle is stored as ``(cos, sin)``).

Everything else derives from it: :data:`SUPPORTED_JOINT_TYPES` (what the model accepts),
:data:`SCALAR_JOINT_TYPES` (the types taking one joint value) and
:data:`SHORTNAME_KIND` (Pinocchio shortname -> motion kind, read by the batch plan).

Motion kinds are small ints: revolute about x, y, z or an unaligned axis (``RX``, ``RY``,
``RZ``, ``RU``), prismatic along x, y, z or an unaligned axis (``PX``, ``PY``, ``PZ``,
``PU``), the free-flyer root of a floating base (``FREE``) and a planar joint
(``PLANAR``). :data:`AXIS_OF_KIND` gives the axis (0, 1, 2 for x, y, z) of the aligned
kinds. The numba kernel's per-kind code (:mod:`kinechain.batch.kernels`) is the one other
place that knows these kinds; it never sees ``PLANAR``: the batch plan runs a planar joint
as the three motions it is, ``PX``, ``PY`` then ``RZ`` in its (turned) joint frame.

A planar joint takes three values, its coordinates (:data:`PLANAR_COORDINATES`): each
is presented as the one-value joint type it moves like (``x``, ``y``: prismatic [m];
``yaw``: continuous [rad]); :mod:`kinechain.layout.planar` says how the plane is placed.

To add a joint type: add its row here (and its per-kind code in the kernel and its
motion in the oracle, which keeps its own table by design).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType

__all__ = [
    "RX",
    "RY",
    "RZ",
    "RU",
    "PX",
    "PY",
    "PZ",
    "PU",
    "FREE",
    "PLANAR",
    "REVOLUTE_KINDS",
    "PRISMATIC_KINDS",
    "AXIS_OF_KIND",
    "KIND_NAMES",
    "JointType",
    "JOINT_TYPES",
    "SUPPORTED_JOINT_TYPES",
    "SCALAR_JOINT_TYPES",
    "FREE_FLYER_SHORTNAME",
    "SHORTNAME_KIND",
    "PLANAR_COORDINATES",
    "value_names",
]

# Motion kinds. Revolute kinds 0-3, prismatic 4-7; an aligned axis is x, y, z = 0, 1, 2.
RX, RY, RZ, RU, PX, PY, PZ, PU, FREE, PLANAR = range(10)
REVOLUTE_KINDS = (RX, RY, RZ, RU)
PRISMATIC_KINDS = (PX, PY, PZ, PU)
#: Axis (0 = x, 1 = y, 2 = z) of each aligned kind.
AXIS_OF_KIND: Mapping[int, int] = MappingProxyType({RX: 0, RY: 1, RZ: 2, PX: 0, PY: 1, PZ: 2})
#: Printable name of each kind, for messages.
KIND_NAMES = ("RX", "RY", "RZ", "RU", "PX", "PY", "PZ", "PU", "FREE", "PLANAR")


@dataclass(frozen=True)
class JointType:
    """How kinechain drives one URDF joint type.

    Attributes:
        urdf_type: the URDF ``type`` attribute.
        motion: ``"revolute"``, ``"prismatic"``, ``"planar"`` or ``"none"`` (fixed).
        nq: entries of Pinocchio's ``q`` the joint takes (2 for a continuous joint's cos, sin;
            4 for a planar joint's x, y, cos yaw, sin yaw).
        nv: entries of Pinocchio's ``v`` (the number of joint values a user gives: 0, 1 or
            3 for a planar joint's coordinates).
        wraps: the configuration holds an angle stored as ``(cos, sin)`` (no limits).
        unit: unit of the joint value: ``"rad"``, ``"m"`` or ``""`` (fixed; planar, whose
            coordinates have the units of :data:`PLANAR_COORDINATES`).
        pinocchio_models: Pinocchio joint-model shortname -> motion kind, every model
            Pinocchio's URDF parser builds for this type (by axis alignment).
    """

    urdf_type: str
    motion: str
    nq: int
    nv: int
    wraps: bool
    unit: str
    pinocchio_models: Mapping[str, int]


def _models(**models: int) -> Mapping[str, int]:
    return MappingProxyType({f"JointModel{k}": v for k, v in models.items()})


#: URDF type -> :class:`JointType`, every type a Robot supports (floating bases come from
#: ``floating_base=True``, whose pose is ``base_pose``; a floating URDF joint is refused:
#: its value would be a 6-D pose, which no joint value vector holds).
JOINT_TYPES: Mapping[str, JointType] = MappingProxyType(
    {
        "fixed": JointType(
            urdf_type="fixed", motion="none", nq=0, nv=0, wraps=False, unit="",
            pinocchio_models=_models(),
        ),
        "revolute": JointType(
            urdf_type="revolute", motion="revolute", nq=1, nv=1, wraps=False, unit="rad",
            pinocchio_models=_models(RX=RX, RY=RY, RZ=RZ, RevoluteUnaligned=RU),
        ),
        "continuous": JointType(
            urdf_type="continuous", motion="revolute", nq=2, nv=1, wraps=True, unit="rad",
            pinocchio_models=_models(
                RUBX=RX, RUBY=RY, RUBZ=RZ, RevoluteUnboundedUnaligned=RU
            ),
        ),
        "prismatic": JointType(
            urdf_type="prismatic", motion="prismatic", nq=1, nv=1, wraps=False, unit="m",
            pinocchio_models=_models(PX=PX, PY=PY, PZ=PZ, PrismaticUnaligned=PU),
        ),
        "planar": JointType(
            urdf_type="planar", motion="planar", nq=4, nv=3, wraps=True, unit="",
            pinocchio_models=_models(Planar=PLANAR),
        ),
    }
)  # fmt: skip

#: URDF joint types a Robot accepts.
SUPPORTED_JOINT_TYPES: tuple[str, ...] = tuple(JOINT_TYPES)
#: URDF joint types that take one joint value [rad or m].
SCALAR_JOINT_TYPES: tuple[str, ...] = tuple(t for t, jt in JOINT_TYPES.items() if jt.nv == 1)
#: Pinocchio's shortname of the free-flyer root joint a floating base adds.
FREE_FLYER_SHORTNAME = "JointModelFreeFlyer"
#: Pinocchio joint-model shortname -> motion kind (continuous RUB* move like revolute).
SHORTNAME_KIND: Mapping[str, int] = MappingProxyType(
    {
        **{s: k for jt in JOINT_TYPES.values() for s, k in jt.pinocchio_models.items()},
        FREE_FLYER_SHORTNAME: FREE,
    }
)

#: A planar joint's coordinates, in value order: (suffix, the one-value type it moves
#: like). ``x``, ``y`` [m] along the plane's in-plane axes, ``yaw`` [rad] about its normal.
PLANAR_COORDINATES: tuple[tuple[str, str], ...] = (
    ("x", "prismatic"),
    ("y", "prismatic"),
    ("yaw", "continuous"),
)


def value_names(joint: str, urdf_type: str) -> tuple[str, ...]:
    """The names of the values a joint takes: ``(joint,)`` for a one-value joint, ``()``
    for a fixed one, ``(joint:x, joint:y, joint:yaw)`` for a planar one."""
    if urdf_type == "planar":
        return tuple(f"{joint}:{suffix}" for suffix, _ in PLANAR_COORDINATES)
    return (joint,) if JOINT_TYPES[urdf_type].nv == 1 else ()
