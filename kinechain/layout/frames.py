"""Frame names to positions: the one frame lookup, with "did you mean" for a name that is
not a frame (:class:`~kinechain.layout.robot_layout.RobotLayout`, ``RobotState``,
``Jacobian``).

The error path is the ground's one lookup (:func:`kinechain.checks.lookup`). A
:class:`FrameIndex` is built once per robot name and frame list (:func:`frame_index`) and
shared by every layout and state with those frames; it is read-only once built (a dict
``name -> position``, so a lookup that need not fail costs one ``dict.get``).
"""

from __future__ import annotations

import threading
from collections.abc import Sequence

from kinechain.checks import has_name, lookup
from kinechain.errors import FrameNotFoundError

__all__ = ["FrameIndex", "frame_index"]


class FrameIndex(dict):
    """``frame name -> position`` in :attr:`names` (never changed once built).

    Attributes:
        robot: the robot's name, for messages.
        names: the frames, in order.
    """

    __slots__ = ("robot", "names")

    def __init__(self, robot: str, names: Sequence[str]) -> None:
        super().__init__((n, k) for k, n in enumerate(names))
        self.robot = robot
        self.names = tuple(names)

    def position(self, frame: str) -> int:
        """Position of ``frame``; :class:`FrameNotFoundError` with the nearest names."""
        return lookup(self, frame, FrameNotFoundError, self.robot, self.names)

    def has(self, frame: object) -> bool:
        """Whether ``frame`` is one of :attr:`names` (``False`` for an unhashable value)."""
        return has_name(self, frame)

    def __reduce__(self) -> tuple:
        return (FrameIndex, (self.robot, self.names))


#: (robot, frame names) -> their index, shared (read-only use).
_INDEXES: dict[tuple[str, tuple[str, ...]], FrameIndex] = {}
#: Distinct frame lists remembered; past this the table starts afresh.
_INDEXES_MAX = 256
_LOCK = threading.Lock()


def frame_index(robot: str, names: Sequence[str]) -> FrameIndex:
    """The :class:`FrameIndex` of ``names`` (built once per distinct robot and frame list;
    the table is only changed under a lock, and a built index is never changed)."""
    key = (robot, tuple(names))
    index = _INDEXES.get(key)
    if index is None:
        index = FrameIndex(robot, key[1])
        with _LOCK:
            if len(_INDEXES) >= _INDEXES_MAX:
                _INDEXES.clear()
            index = _INDEXES.setdefault(key, index)
    return index
