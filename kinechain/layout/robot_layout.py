"""The public, frozen layout of a robot: its joints' slots in Pinocchio's ``q`` and ``v``,
its mimic relations, and its frames with their parents and placements.

A :class:`~kinechain.robot.model.Robot` builds one :class:`RobotLayout` from its Pinocchio
model when it is loaded (:func:`build_layout`) and replaces it whole, by one attribute
assignment, when a sensor frame is attached (:meth:`RobotLayout.attach_frame`): a caller
that reads ``robot.layout`` once sees names, slots, placements, the Pinocchio model and the
sensors that belong together. Frames are only ever appended: an index valid in one layout is
valid, for the same frame, in every later one.

The layout also hands out this thread's Pinocchio ``Data`` for its model
(:meth:`RobotLayout.pinocchio_data`): ``Data`` is scratch memory every Pinocchio algorithm
writes, so each thread gets its own, created on first use.

Everything here is read by the other layers (batch plan, chain, Jacobians, covariance,
snapshots) instead of Robot privates.
"""

from __future__ import annotations

import math
import threading
from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

import numpy as np
import pinocchio as pin

import kinechain.layout.reference as reference
from kinechain.errors import RobotLoadError
from kinechain.layout.frames import FrameIndex, frame_index
from kinechain.layout.joint_types import JOINT_TYPES, value_names
from kinechain.layout.planar import planar_slot_fields
from kinechain.layout.sampling import sampling_bounds
from kinechain.urdf.reader import UrdfRobot

__all__ = ["JointSlot", "FrameSlot", "RobotLayout", "build_layout", "frozen"]


def frozen(a: np.ndarray) -> np.ndarray:
    """``a`` itself, made read-only (shared by every thread: no caller can change it)."""
    a.flags.writeable = False
    return a


@dataclass(frozen=True)
class JointSlot:
    """One moving URDF joint (independent or mimic), or one coordinate of a planar joint,
    and where it lives in Pinocchio.

    A planar joint ``P`` has three slots on Pinocchio joint ``P``, ``P:x``, ``P:y`` [m]
    (typed ``"prismatic"``) and ``P:yaw`` [rad] (``"continuous"``): :mod:`~.planar`.

    Attributes:
        name: URDF joint name (a planar joint's coordinate: ``joint:x``, ``joint:y``,
            ``joint:yaw``).
        type: URDF type: ``"revolute"``, ``"continuous"`` or ``"prismatic"`` (for a planar
            coordinate, the type it moves like).
        pin_id: Pinocchio joint id.
        idx_q: first index into Pinocchio's ``q`` (a continuous joint takes 2: cos, sin).
        idx_v: index into Pinocchio's ``v``.
        column: index into ``joint_names`` of the value driving it (its leader for
            a mimic joint).
        multiplier: joint value = ``multiplier * values[column] + offset`` (1.0 when independent).
        offset: [rad] or [m] (0.0 when independent).
        lower: [rad] or [m]; ``-inf`` when unlimited (continuous joints always).
        upper: [rad] or [m]; ``+inf`` when unlimited.
        mimic: whether the joint is a mimic joint.
        planar: the URDF planar joint this slot is a coordinate of; ``""`` for a joint.
    """

    name: str
    type: str
    pin_id: int
    idx_q: int
    idx_v: int
    column: int
    multiplier: float
    offset: float
    lower: float
    upper: float
    mimic: bool = False
    planar: str = ""


@dataclass(frozen=True)
class FrameSlot:
    """One frame: a link, a sensor, or the floating base's ``"world"``.

    Attributes:
        name: frame name.
        kind: ``"link"``, ``"sensor"`` or ``"base"``.
        pin_frame_id: Pinocchio frame id (0 = universe for the floating base's frame).
        parent_joint: Pinocchio joint id the frame moves with (0 = universe).
        placement: ``T_joint_frame``, shape (4, 4) [m], read-only.
    """

    name: str
    kind: str
    pin_frame_id: int
    parent_joint: int
    placement: np.ndarray = field(repr=False)


#: Fields :meth:`RobotLayout.__post_init__` derives (not pickled: rebuilt on load).
_DERIVED = ("frame_table", "_local", "frame_ids", "identity_frames", "planar_blocks")


@dataclass(frozen=True, eq=False)
class RobotLayout:
    """One immutable version of a robot's joints and frames, and the Pinocchio model with them.

    Attributes:
        robot: robot name, for messages.
        base_frame: the frame every ``fk`` pose is expressed in.
        floating_base: whether a free-flyer root joint (Pinocchio joint 1) was added.
        joint_names: independent joints, URDF document order (the value vector's order);
            a planar joint ``P`` gives three, its coordinates ``P:x`` [m], ``P:y`` [m] and
            ``P:yaw`` [rad].
        mimic_joint_names: mimic joints, URDF document order.
        link_names: URDF links, root first, parents before children.
        frame_names: the base (floating base only), links, then sensors in attach order.
        joints: every moving joint by name -> :class:`JointSlot` (read-only mapping).
        frames: :class:`FrameSlot` of each frame, in ``frame_names`` order.
        frame_parent: (F,) int, Pinocchio joint id of each frame, read-only.
        frame_placement: (F, 4, 4) ``T_joint_frame`` [m], read-only.
        pin_frame_ids: Pinocchio frame id of each frame, ``frame_names`` order.
        lower, upper: (dof,) limits [rad or m] of ``joint_names``; ``-inf``/``inf`` unlimited.
        neutral: (dof,) default joint values: 0 where the limits contain 0, else mid-range.
        velocity_map: (nv, dof): Pinocchio velocity ``v`` per unit rate of each joint value
            (mimic joints get their multiplier in their leader's column), read-only; a planar
            joint's block is the identity, which holds at yaw = 0 only (its ``(vx, vy)`` turn
            with yaw: :func:`kinechain.layout.planar.turn_planar_columns`).
        model: the ``pinocchio.Model`` with every frame (never mutated once shared).
        sensors: sensor name -> the sensor record, attach order (opaque here: the robot
            layer reads only ``name``, ``parent`` and ``T_parent_sensor``).
        frame_ids: frame name -> Pinocchio frame id (derived: ``pin_frame_ids`` by name,
            one dict lookup for the single-configuration calls), read-only.
        frame_table: frame name -> position in ``frame_names``, with "did you mean" for a
            name that is not one (derived: :class:`~kinechain.layout.frames.FrameIndex`).
        identity_frames: the frames whose pose in the base frame is the identity at every
            configuration (the fixed base's root link; the floating base's ``"world"``).
        planar_blocks: ``(idx_q, column)`` of each planar joint's ``x`` coordinate (derived).
    """

    robot: str
    base_frame: str
    floating_base: bool
    joint_names: tuple[str, ...]
    mimic_joint_names: tuple[str, ...]
    link_names: tuple[str, ...]
    frame_names: tuple[str, ...]
    joints: Mapping[str, JointSlot]
    frames: tuple[FrameSlot, ...]
    frame_parent: np.ndarray = field(repr=False)
    frame_placement: np.ndarray = field(repr=False)
    pin_frame_ids: tuple[int, ...] = field(repr=False)
    lower: np.ndarray = field(repr=False)
    upper: np.ndarray = field(repr=False)
    neutral: np.ndarray = field(repr=False)
    velocity_map: np.ndarray = field(repr=False)
    model: pin.Model = field(repr=False)
    sensors: Mapping[str, Any] = field(default_factory=dict, repr=False)
    frame_ids: Mapping[str, int] = field(init=False, repr=False)
    identity_frames: frozenset[str] = field(init=False, repr=False)
    planar_blocks: tuple[tuple[int, int], ...] = field(init=False, repr=False)
    frame_table: FrameIndex = field(init=False, repr=False)
    _local: threading.local = field(init=False, repr=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "frame_table", frame_index(self.robot, self.frame_names))
        object.__setattr__(self, "_local", threading.local())
        ids = dict(zip(self.frame_names, self.pin_frame_ids))
        object.__setattr__(self, "frame_ids", MappingProxyType(ids))
        still = (
            f.name
            for f in self.frames
            if f.parent_joint == 0 and np.array_equal(f.placement, np.eye(4))
        )
        object.__setattr__(self, "identity_frames", frozenset(still))
        blocks = ((s.idx_q, s.column) for s in self.joints.values() if s.name == f"{s.planar}:x")
        object.__setattr__(self, "planar_blocks", tuple(blocks))
        if not isinstance(self.joints, MappingProxyType):
            object.__setattr__(self, "joints", MappingProxyType(dict(self.joints)))
        if not isinstance(self.sensors, MappingProxyType):
            object.__setattr__(self, "sensors", MappingProxyType(dict(self.sensors)))

    # ------------------------------------------------------------------ lookups
    @property
    def dof(self) -> int:
        """Number of independent joint values."""
        return len(self.joint_names)

    def index(self, frame: str) -> int:
        """Position of ``frame`` in :attr:`frame_names`; :class:`FrameNotFoundError` suggests."""
        return self.frame_table.position(frame)

    def has_frame(self, frame: object) -> bool:
        """Whether ``frame`` is one of :attr:`frame_names`."""
        return self.frame_table.has(frame)

    def slot(self, frame: str) -> FrameSlot:
        """The :class:`FrameSlot` of ``frame``; :class:`FrameNotFoundError` suggests."""
        return self.frames[self.index(frame)]

    def pinocchio_data(self) -> pin.Data:
        """This thread's Pinocchio ``Data`` for :attr:`model` (created on first use)."""
        try:
            return self._local.data
        except AttributeError:
            data = self._local.data = self.model.createData()
            return data

    @property
    def limits(self) -> Mapping[str, tuple[float, float]]:
        """``joint -> (lower, upper)`` [rad] or [m] of every independent joint (read-only);
        ``(-inf, inf)`` where unlimited."""
        pairs = zip(self.joint_names, self.lower.tolist(), self.upper.tolist())
        return MappingProxyType({n: (lo, hi) for n, lo, hi in pairs})

    def sampling_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """``(lower, upper)`` joint values are sampled from, (dof,) each [rad or m]: the
        limits, and where a joint is unlimited or absurdly wide, one turn or 2 m inside
        them (:func:`kinechain.layout.sampling.sampling_bounds`). Fresh, writeable copies."""
        units = tuple(JOINT_TYPES[self.joints[n].type].unit for n in self.joint_names)
        lo, hi = sampling_bounds(self.lower, self.upper, units)
        return lo.copy(), hi.copy()

    def reference_poses(self, q: np.ndarray) -> np.ndarray:
        """Pinocchio's ``T_base_frame`` of every frame, (F, 4, 4) [m], at Pinocchio's ``q``
        (the reference path: :func:`kinechain.layout.reference.frame_matrices`)."""
        return reference.frame_matrices(self, q)

    def reference_jacobian(
        self, q: np.ndarray, frame: str, expressed_in: str, include_base: bool = False
    ) -> np.ndarray:
        """Pinocchio's geometric Jacobian of ``frame``'s origin in ``expressed_in``'s axes,
        (6, dof) or with ``include_base`` (6, 6 + dof), at ``q`` (the reference path:
        :func:`kinechain.layout.reference.frame_jacobian`)."""
        return reference.frame_jacobian(self, q, frame, expressed_in, include_base)[0]

    # ----------------------------------------------------------------- new frames
    def with_frame(
        self, frame: FrameSlot, *, model: pin.Model | None = None, record: Any = None
    ) -> RobotLayout:
        """A new layout with ``frame`` appended (this one is unchanged).

        ``model``: the Pinocchio model holding ``frame.pin_frame_id`` (default: this one);
        ``record``: the sensor record stored under ``frame.name`` (sensor frames).
        """
        sensors = dict(self.sensors)
        if record is not None:
            sensors[frame.name] = record
        return RobotLayout(
            robot=self.robot,
            base_frame=self.base_frame,
            floating_base=self.floating_base,
            joint_names=self.joint_names,
            mimic_joint_names=self.mimic_joint_names,
            link_names=self.link_names,
            frame_names=self.frame_names + (frame.name,),
            joints=self.joints,
            frames=self.frames + (frame,),
            frame_parent=frozen(np.append(self.frame_parent, frame.parent_joint)),
            frame_placement=frozen(np.concatenate([self.frame_placement, frame.placement[None]])),
            pin_frame_ids=self.pin_frame_ids + (frame.pin_frame_id,),
            lower=self.lower,
            upper=self.upper,
            neutral=self.neutral,
            velocity_map=self.velocity_map,
            model=self.model if model is None else model,
            sensors=sensors,
        )

    def attach_frame(
        self, name: str, parent: str, T_parent_frame: np.ndarray, *, record: Any = None
    ) -> RobotLayout:
        """A new layout with frame ``name`` rigidly attached to ``parent`` by
        ``T_parent_frame`` (4, 4) [m], added to a copy of the Pinocchio model.

        The caller checks that ``name`` is free; ``parent`` must be a frame
        (:class:`FrameNotFoundError` otherwise). ``record``: the sensor record, if any.
        """
        k = self.index(parent)
        T = np.asarray(T_parent_frame, float)
        model = pin.Model(self.model)  # a copy: the shared model is never changed
        parent_id = self.pin_frame_ids[k]
        pframe = model.frames[parent_id]
        placement = pin.SE3(pframe.placement.homogeneous @ T)
        fid = model.addFrame(
            pin.Frame(name, pframe.parentJoint, parent_id, placement, pin.FrameType.OP_FRAME)
        )
        slot = FrameSlot(
            name=name,
            kind="sensor" if record is not None else "link",
            pin_frame_id=int(fid),
            parent_joint=int(self.frame_parent[k]),
            placement=frozen(self.frame_placement[k] @ T),
        )
        return self.with_frame(slot, model=model, record=record)

    # -------------------------------------------------------------------- pickle
    def __getstate__(self) -> dict[str, Any]:
        """Pickle the fields (read-only mappings as dicts); this thread's data stays behind."""
        state = {k: v for k, v in self.__dict__.items() if k not in _DERIVED}
        state["joints"], state["sensors"] = dict(self.joints), dict(self.sensors)
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        for key, value in state.items():
            object.__setattr__(self, key, value)
        self.__post_init__()


# ------------------------------------------------------------------------ building
def build_layout(
    urdf: UrdfRobot, model: pin.Model, *, robot: str, floating_base: bool
) -> RobotLayout:
    """The layout of ``model``, built by Pinocchio from ``urdf`` (with a free-flyer root
    joint when ``floating_base``). Raises :class:`RobotLoadError` if Pinocchio dropped a
    joint or link."""
    joints = _joint_slots(urdf, model, robot)
    names = tuple(n for n, s in joints.items() if not s.mimic)
    lower = frozen(np.array([joints[n].lower for n in names], float))
    upper = frozen(np.array([joints[n].upper for n in names], float))
    with np.errstate(invalid="ignore"):  # inf + -inf where unlimited; masked below
        mid = 0.5 * (lower + upper)
    neutral = frozen(np.where((lower <= 0.0) & (upper >= 0.0), 0.0, mid))
    vmap = np.zeros((model.nv, len(names)))
    for s in joints.values():
        vmap[s.idx_v, s.column] += s.multiplier
    base, frames = _frame_slots(urdf, model, robot, floating_base)
    return RobotLayout(
        robot=robot,
        base_frame=base,
        floating_base=floating_base,
        joint_names=names,
        mimic_joint_names=tuple(n for n, s in joints.items() if s.mimic),
        link_names=tuple(urdf.tree_order()),
        frame_names=tuple(f.name for f in frames),
        joints=joints,
        frames=frames,
        frame_parent=frozen(np.array([f.parent_joint for f in frames], int)),
        frame_placement=frozen(np.array([f.placement for f in frames], float).reshape(-1, 4, 4)),
        pin_frame_ids=tuple(f.pin_frame_id for f in frames),
        lower=lower,
        upper=upper,
        neutral=neutral,
        velocity_map=frozen(vmap),
        model=model,
    )


def _joint_slots(urdf: UrdfRobot, model: pin.Model, robot: str) -> dict[str, JointSlot]:
    """Every moving joint's :class:`JointSlot` (a planar joint's three coordinates), URDF
    document order, a mimic joint driven by its leader (value = multiplier x leader +
    offset; the URDF reader refuses mimic chains and planar mimics)."""
    moving = [j for j in urdf.joints if JOINT_TYPES.get(j.type) and JOINT_TYPES[j.type].nv]
    independent = [n for j in moving if j.mimic is None for n in value_names(j.name, j.type)]
    columns = {n: k for k, n in enumerate(independent)}
    slots: dict[str, JointSlot] = {}
    for j in moving:
        jid = model.getJointId(j.name)
        if jid >= model.njoints:  # pragma: no cover - Pinocchio dropped a joint
            raise RobotLoadError(f"{robot}: Pinocchio has no joint {j.name!r}")
        jm = model.joints[jid]
        if j.type == "planar":
            for f in planar_slot_fields(j.name, int(jid), int(jm.idx_q), int(jm.idx_v)):
                slots[f["name"]] = JointSlot(**f, column=columns[f["name"]])
            continue
        m = j.mimic  # the URDF reader refuses mimic chains: a leader is independent
        leader, mul, off = (
            (m.joint, float(m.multiplier), float(m.offset)) if m else (j.name, 1.0, 0.0)
        )
        unlimited = j.type == "continuous"
        slots[j.name] = JointSlot(
            name=j.name,
            type=j.type,
            pin_id=int(jid),
            idx_q=int(jm.idx_q),
            idx_v=int(jm.idx_v),
            column=columns[leader],
            multiplier=mul,
            offset=off,
            lower=-math.inf if j.lower is None or unlimited else float(j.lower),
            upper=math.inf if j.upper is None or unlimited else float(j.upper),
            mimic=j.mimic is not None,
        )
    return slots


def _frame_slots(
    urdf: UrdfRobot, model: pin.Model, robot: str, floating_base: bool
) -> tuple[str, tuple[FrameSlot, ...]]:
    """``(base_frame, frames)``: the base (floating base only: ``"world"``, or
    ``"universe"`` when a link is called world), then every link in tree order."""
    frames: list[FrameSlot] = []
    base = urdf.root
    if floating_base:
        base = "universe" if "world" in urdf.link_names else "world"
        frames.append(FrameSlot(base, "base", 0, 0, frozen(np.eye(4))))
    for link in urdf.tree_order():
        fid = model.getFrameId(link, pin.BODY)
        if fid >= model.nframes:  # pragma: no cover - Pinocchio dropped a link
            raise RobotLoadError(f"{robot}: Pinocchio has no body frame {link!r}")
        f = model.frames[fid]
        placement = frozen(np.array(f.placement.homogeneous))
        frames.append(FrameSlot(link, "link", int(fid), int(f.parentJoint), placement))
    return base, tuple(frames)
