"""Forward kinematics at one configuration: every frame's pose as a labelled SE(3) chain.

Pinocchio computes the frame placements ``oMf`` (``T_base_frame``): each frame ``f`` is
rigidly attached to a joint ``j`` with a fixed placement ``T_joint_frame``, so
``T_base_frame = T_base_joint @ T_joint_frame``. Every pose leaving this module is a copy
(Pinocchio's ``SE3`` objects are references into mutable data).

Each call reads the robot's :class:`~kinechain.layout.robot_layout.RobotLayout` once (names,
Pinocchio frame ids and the model that belong together, even while a sensor is being
attached) and computes in the calling thread's own Pinocchio ``Data``
(:meth:`RobotLayout.pinocchio_data`), so any number of threads may share one robot.

The robot is a duck-typed argument (this module does not import the Robot class): it
needs ``robot.layout`` and, for :func:`fk` and :func:`transform`, ``robot.q(joints,
base_pose=..., check_limits=...)``.
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping, Sequence
from typing import Any, Protocol

import numpy as np
import pinocchio as pin

from kinechain.checks import has_name, lookup
from kinechain.errors import FrameNotFoundError
from kinechain.layout.reference import frame_matrices, joint_placements
from kinechain.transform import Transform

__all__ = [
    "FrameLookup",
    "Poses",
    "fk",
    "forward_kinematics",
    "frame_matrices",
    "joint_placements",
    "relative_transform",
    "transform",
]


class FrameLookup(Protocol):
    """What a :class:`Poses` needs to find frames: a layout, or :class:`_NameTable`."""

    robot: str
    frame_names: tuple[str, ...]

    def index(self, frame: str) -> int: ...  # FrameNotFoundError when unknown

    def has_frame(self, frame: object) -> bool: ...


class _NameTable:
    """A :class:`FrameLookup` over names alone (a :class:`Poses` rebuilt from a pickle)."""

    __slots__ = ("robot", "frame_names", "_index")

    def __init__(self, robot: str, frame_names: Sequence[str]) -> None:
        self.robot = robot
        self.frame_names = tuple(frame_names)
        self._index = {n: k for k, n in enumerate(self.frame_names)}

    def index(self, frame: str) -> int:
        return lookup(self._index, frame, FrameNotFoundError, self.robot, self.frame_names)

    def has_frame(self, frame: object) -> bool:
        return has_name(self._index, frame)


class Poses(Mapping[str, Transform]):
    """Immutable mapping ``frame name -> T_base_frame`` for one configuration.

    Attributes:
        base_frame: the frame every pose is expressed in.
        names: frame names, in :attr:`Robot.frame_names` order.
        matrices: read-only array, shape (len(names), 4, 4), same order [m].
    """

    __slots__ = ("base_frame", "names", "matrices", "_frames")

    def __init__(self, frames: FrameLookup, base_frame: str, matrices: np.ndarray) -> None:
        matrices.setflags(write=False)  # cheaper than .flags.writeable = False
        self._frames = frames
        self.base_frame = base_frame
        self.names: tuple[str, ...] = frames.frame_names
        self.matrices = matrices

    def index(self, frame: str) -> int:
        """Position of ``frame`` in :attr:`names` (and :attr:`matrices`);
        :class:`FrameNotFoundError` with the nearest names when it is not one."""
        return self._frames.index(frame)

    def __getitem__(self, frame: str) -> Transform:
        k = self._frames.index(frame)
        return Transform.from_rigid(self.matrices[k], self.base_frame, frame, "m")

    def __contains__(self, frame: object) -> bool:
        return self._frames.has_frame(frame)

    def __iter__(self) -> Iterator[str]:
        return iter(self.names)

    def __len__(self) -> int:
        return len(self.names)

    def __reduce__(self) -> tuple[Any, ...]:
        """Pickle and copy as names and matrices; the copy's matrices are read-only too."""
        args = (self._frames.robot, self.base_frame, self.names, np.array(self.matrices))
        return (_poses_from_names, args)

    def __repr__(self) -> str:
        return f"Poses({self._frames.robot}, base_frame={self.base_frame!r}, frames={len(self)})"


def _poses_from_names(
    robot: str, base_frame: str, names: Sequence[str], matrices: np.ndarray
) -> Poses:
    """Rebuild a pickled :class:`Poses`."""
    return Poses(_NameTable(robot, names), base_frame, matrices)


def forward_kinematics(robot: Any, q: np.ndarray) -> Poses:
    """Poses of every frame of ``robot`` at Pinocchio configuration ``q`` (nq,)."""
    layout = robot.layout  # read once: names, ids and model that belong together
    return Poses(layout, layout.base_frame, frame_matrices(layout, q))


def relative_transform(robot: Any, target: str, source: str, q: np.ndarray) -> Transform:
    """``T_target_source = T_base_target^-1 @ T_base_source`` at Pinocchio configuration ``q``."""
    layout = robot.layout
    ids = layout.frame_ids
    try:
        ft, fs = ids[target], ids[source]
    except (KeyError, TypeError):
        layout.index(target)  # FrameNotFoundError with the nearest names
        layout.index(source)
        raise  # pragma: no cover - index raised
    model = layout.model
    data = layout.pinocchio_data()
    pin.forwardKinematics(model, data, q)
    fixed = layout.identity_frames  # T_base_frame = I: one placement update, no product
    if source in fixed:
        T = pin.updateFramePlacement(model, data, ft).inverse()
    elif target in fixed:
        T = pin.updateFramePlacement(model, data, fs)
    else:
        T_b_t = pin.updateFramePlacement(model, data, ft)
        T = T_b_t.actInv(pin.updateFramePlacement(model, data, fs))
    # .homogeneous is a new array (a copy out of this thread's data)
    return Transform.from_rigid(T.homogeneous, target, source, "m")


def fk(
    robot: Any, joints: Any = None, *, base_pose: Any = None, check_limits: bool = True
) -> Poses:
    """Every frame's pose ``T_base_frame`` at these joint values (see ``Robot.fk``)."""
    q = robot.q(joints, base_pose=base_pose, check_limits=check_limits)
    return forward_kinematics(robot, q)


def transform(
    robot: Any,
    target: str,
    source: str,
    joints: Any = None,
    *,
    base_pose: Any = None,
    check_limits: bool = True,
) -> Transform:
    """``T_target_source`` at these joint values (see ``Robot.transform``)."""
    q = robot.q(joints, base_pose=base_pose, check_limits=check_limits)
    return relative_transform(robot, target, source, q)
