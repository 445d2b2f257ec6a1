""":class:`Srdf`: the named states of one SRDF file, as read-only mappings that pickle."""

from __future__ import annotations

from collections.abc import Iterable, Iterator, Mapping
from dataclasses import dataclass
from typing import Any

__all__ = ["Srdf", "FrozenMapping"]


class FrozenMapping(Mapping[str, Any]):
    """A read-only mapping that pickles (``MappingProxyType`` does not)."""

    __slots__ = ("_d",)

    def __init__(self, items: Mapping[str, Any] | Iterable[tuple[str, Any]] = ()) -> None:
        self._d = dict(items)

    def __getitem__(self, key: str) -> Any:
        return self._d[key]

    def __iter__(self) -> Iterator[str]:
        return iter(self._d)

    def __len__(self) -> int:
        return len(self._d)

    def __repr__(self) -> str:
        return repr(self._d)

    def __reduce__(self) -> tuple[Any, ...]:
        return (FrozenMapping, (self._d,))


@dataclass(frozen=True)
class Srdf:
    """The named states of one SRDF file.

    Attributes:
        robot: the ``<robot name>`` of the SRDF.
        source: the file path, or ``"<string>"`` for text.
        group_states: state name -> joint name -> value [rad or m], for every joint
            whose value is one number, in document order.
        base_states: state name -> joint name -> values, for joints whose value holds
            several numbers (a floating ``root_joint``: ``x y z qx qy qz qw``, [m] and a
            unit quaternion); states without such a joint are absent.
        state_groups: state name -> the groups of its ``<group_state>`` elements.
        lines: state name -> line of its first ``<group_state>``.
        joint_lines: state name -> joint name -> line of the ``<joint>`` that set it.
        virtual_joints: ``<virtual_joint>`` name -> type (``floating``, ``planar``, ...).
        passive_joints: ``<passive_joint>`` names.
        warnings: one-line ``file:line: ...`` notes (conflicting merged values).
    """

    robot: str
    source: str
    group_states: Mapping[str, Mapping[str, float]]
    base_states: Mapping[str, Mapping[str, tuple[float, ...]]]
    state_groups: Mapping[str, tuple[str, ...]]
    lines: Mapping[str, int]
    joint_lines: Mapping[str, Mapping[str, int]]
    virtual_joints: Mapping[str, str]
    passive_joints: tuple[str, ...]
    warnings: tuple[str, ...] = ()

    @property
    def state_names(self) -> tuple[str, ...]:
        """State names in document order."""
        return tuple(self.group_states)
