"""Forward kinematics: every frame's pose as a labelled SE(3) chain.

Pinocchio computes the joint placements ``oMi`` (``T_base_joint``); each frame
``f`` is rigidly attached to a joint ``j`` with a fixed placement
``T_joint_frame``, so ``T_base_frame = T_base_joint @ T_joint_frame``. Every
pose leaving this module is a copy (Pinocchio's ``SE3`` objects are references
into mutable data). Each call reads the robot's frame table once and computes
in the calling thread's own Pinocchio ``Data``, so any number of threads may
share one robot.
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping
from typing import TYPE_CHECKING, Any

import numpy as np
import pinocchio as pin

from kinechain.errors import FrameNotFoundError, unknown_name_message
from kinechain.transform import Transform

if TYPE_CHECKING:  # pragma: no cover
    from kinechain.robot.model import Robot, _FrameTable

__all__ = ["Poses", "forward_kinematics", "relative_transform", "joint_placements"]


class Poses(Mapping[str, Transform]):
    """Immutable mapping ``frame name -> T_base_frame`` for one configuration.

    Attributes:
        base_frame: the frame every pose is expressed in.
        names: frame names, in :attr:`Robot.frame_names` order.
        matrices: read-only array, shape (len(names), 4, 4), same order [m].
    """

    __slots__ = ("base_frame", "names", "matrices", "_index", "_owner")

    def __init__(
        self, owner: str, base_frame: str, index: dict[str, int], matrices: np.ndarray
    ) -> None:
        matrices.flags.writeable = False
        self._owner = owner
        self.base_frame = base_frame
        self._index = index
        self.names = tuple(index)
        self.matrices = matrices

    def __getitem__(self, frame: str) -> Transform:
        try:
            k = self._index[frame]
        except (KeyError, TypeError):
            raise FrameNotFoundError(
                unknown_name_message("frame", str(frame), self._owner, self.names)
            ) from None
        return Transform.from_rigid(self.matrices[k], self.base_frame, frame, "m")

    def __contains__(self, frame: object) -> bool:
        return frame in self._index

    def __iter__(self) -> Iterator[str]:
        return iter(self.names)

    def __len__(self) -> int:
        return len(self.names)

    def __reduce__(self) -> tuple[Any, ...]:
        """Pickle and copy as names and matrices; the copy's matrices are read-only too."""
        return (Poses, (self._owner, self.base_frame, dict(self._index), np.array(self.matrices)))

    def __repr__(self) -> str:
        return f"Poses({self._owner}, base_frame={self.base_frame!r}, frames={len(self)})"


def joint_placements(robot: Robot, q: np.ndarray) -> np.ndarray:
    """``T_base_joint`` of every Pinocchio joint (universe first), shape (njoints, 4, 4) [m]."""
    return _joint_placements(robot._frames, q)


def _joint_placements(table: _FrameTable, q: np.ndarray) -> np.ndarray:
    try:  # this thread's own data: Pinocchio writes into it
        data = table.local.data
    except AttributeError:
        data = table.data()
    pin.forwardKinematics(table.model, data, q)
    # tolist() hands over every SE3 in one call (indexing costs ~0.7 us per element);
    # .homogeneous copies each one out of Pinocchio's data
    return np.array([M.homogeneous for M in data.oMi.tolist()])


def forward_kinematics(robot: Robot, q: np.ndarray) -> Poses:
    """Poses of every frame of ``robot`` at Pinocchio configuration ``q``."""
    table = robot._frames  # read once: names, parents and placements that belong together
    oMi = _joint_placements(table, q)
    # no overflow check: URDF origins, joint values and base poses are bounded by
    # MAX_MAGNITUDE when they come in, so no pose can leave float64's range
    mats = np.matmul(oMi[table.parent], table.placement)
    return Poses(robot.name, robot.base_frame, table.index, mats)


def relative_transform(robot: Robot, target: str, source: str, q: np.ndarray) -> Transform:
    """``T_target_source = T_base_target^-1 @ T_base_source`` at configuration ``q``."""
    table = robot._frames
    index = table.index
    try:
        ft, fs = table.pin_id[index[target]], table.pin_id[index[source]]
    except (KeyError, TypeError):
        table.find(target, robot.name)
        table.find(source, robot.name)
        raise  # pragma: no cover - find raised
    model = table.model
    try:
        data = table.local.data
    except AttributeError:
        data = table.data()
    pin.forwardKinematics(model, data, q)
    T_b_t = pin.updateFramePlacement(model, data, ft)
    T_b_s = pin.updateFramePlacement(model, data, fs)
    return Transform.from_rigid(T_b_t.actInv(T_b_s).homogeneous, target, source, "m")
