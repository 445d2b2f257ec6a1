"""An immutable per-configuration state: every frame's pose computed once, looked up often.

``state = robot.at(joints)`` runs forward kinematics once; then ``state[frame]``
(``T_base_frame``) and ``state.transform(target, source)`` (``T_target_source``) are
lookups in its stored matrices, with no Pinocchio call (a tf2-style use: many lookups at
one configuration). Between two moving frames a lookup costs one 4x4 product, kept for the
next lookup of the same pair (up to :data:`PRODUCTS_KEPT` pairs). A :class:`RobotState`
never changes once built (the kept products are values derived from it, each stored in one
step), so any number of threads may share one; it pickles by value, without them.

``Robot.at`` computes the poses with the robot's kernels and builds the state with
:func:`state_of` (this module does not import the Robot class).

A state carries what the sensing layer needs of its configuration: the Robot itself
(sensors, intrinsics, Jacobians), the base pose it was taken with (a floating base's
``T_base_root``, or an *outer* ``T_<outer>_<base_frame>`` placing the robot in ``odom`` or
``map``: :func:`classify_base_pose`) and, for a state read from a ``StateBuffer``, its stamp
and the gaps to the buffer's samples (:func:`stamped`).
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping, Sequence
from types import MappingProxyType
from typing import Any

import numpy as np

from kinechain.errors import ConfigurationError, FrameMismatchError
from kinechain.layout.frames import frame_index
from kinechain.transform import Transform

__all__ = ["PRODUCTS_KEPT", "RobotState", "state_of", "stamped", "classify_base_pose", "is_outer"]

_EYE16 = np.eye(4).reshape(16)

#: Pairs of moving frames whose ``T_target_source`` a state keeps once looked up (each a
#: read-only (4, 4), 128 bytes); lookups past this many distinct pairs are computed anew.
PRODUCTS_KEPT = 256


class RobotState(Mapping[str, Transform]):
    """Every frame's pose at one configuration (immutable; a mapping frame -> ``T_base_frame``):
    what ``Robot.fk`` and ``Robot.at`` return.

    Attributes:
        robot: the :class:`~kinechain.robot.model.Robot` (its sensors, intrinsics, Jacobians).
        base_frame: the frame every pose is expressed in.
        frame_names: the frames, ``robot.frame_names`` order (as the robot had them).
        matrices: (F, 4, 4) ``T_base_frame`` [m], read-only, ``frame_names`` order.
        joint_names: the independent joints.
        values: (dof,) the joint values used [rad or m], read-only, ``joint_names`` order.
        base_pose: the base pose given (a floating base's ``T_base_root``, as given, or an
            outer ``T_<outer>_<base_frame>`` Transform [m]), else None.
        outer_frame: the outer frame of an outer base pose (``"odom"``), else None.
        stamp, gap_before, gap_after: for a state read from a ``StateBuffer``, its stamp [s]
            and the seconds from the sample at or before it and to the sample at or after
            it; else None.

    Arrays handed out (``matrices``, poses, lookups) are read-only views of frozen arrays
    this state owns, so no caller can turn writing back on and change a shared state.
    """

    __slots__ = (
        "robot", "base_frame", "frame_names", "matrices", "joint_names", "values",
        "base_pose", "outer_frame", "stamp", "gap_before", "gap_after",
        "_index", "_lookup",
    )  # fmt: skip

    def __init__(
        self,
        robot: str,
        base_frame: str,
        frame_names: Sequence[str],
        matrices: np.ndarray,
        joint_names: Sequence[str],
        values: np.ndarray,
    ) -> None:
        M = _owned_view(np.array(matrices, dtype=np.float64))  # our own copy, frozen
        _fill(self, robot, base_frame, frame_names, M, joint_names, values, None)

    def __getattr__(self, key: str) -> Any:
        """``None`` for a stamp slot a state not read from a buffer leaves unset (reached
        only when the slot is unset)."""
        if key in _STAMP_SLOTS:
            return None
        raise AttributeError(f"RobotState has no attribute {key!r}")

    def __setattr__(self, key: str, value: object) -> None:
        raise AttributeError(f"RobotState is immutable; cannot set {key!r}")

    def __delattr__(self, key: str) -> None:
        raise AttributeError(f"RobotState is immutable; cannot delete {key!r}")

    def index(self, frame: str) -> int:
        """Position of ``frame`` in :attr:`frame_names`; :class:`FrameNotFoundError` suggests."""
        return self._index.position(frame)

    def __getitem__(self, frame: str) -> Transform:
        """``T_base_frame`` [m] (a read-only view of the stored pose)."""
        m = self.matrices[self.index(frame)]  # a view of a read-only array: read-only
        return Transform.from_rigid(m, self.base_frame, frame, "m", True)

    def transform(self, target: str, source: str) -> Transform:
        """``T_target_source = T_base_target^-1 @ T_base_source`` [m]: maps points given in
        ``source`` into ``target`` (tf2's lookup), from the stored poses."""
        index = self._index
        try:
            kt, ks = index[target], index[source]
        except (KeyError, TypeError):
            index.position(target)
            index.position(source)
            raise  # pragma: no cover - position raised
        lookup = self._lookup  # the lookup, or the inverses it is built from, or None
        if type(lookup) is not tuple:
            lookup = _build_lookup(self, lookup)
        poses, inverses, identity, products = lookup
        if ks in identity:  # T_target_base = T_base_target^-1, stored (read-only)
            return Transform.from_rigid(inverses[kt], target, source, "m", True)
        if kt in identity:
            return Transform.from_rigid(poses[ks], target, source, "m", True)
        key = (kt, ks)  # products: T_target_source of pairs looked up before (read-only)
        m = products.get(key)
        if m is None:
            m = _owned_view(inverses[kt].dot(poses[ks]))
            if len(products) < PRODUCTS_KEPT:
                products[key] = m
        return Transform.from_rigid(m, target, source, "m", True)

    @property
    def joints(self) -> Mapping[str, float]:
        """The joint values used, by name [rad or m] (read-only)."""
        return MappingProxyType(dict(zip(self.joint_names, self.values.tolist())))

    def has_frame(self, frame: object) -> bool:
        """Whether ``frame`` is one of :attr:`frame_names`."""
        return self._index.has(frame)

    def __contains__(self, frame: object) -> bool:
        return self.has_frame(frame)

    def __iter__(self) -> Iterator[str]:
        return iter(self.frame_names)

    def __len__(self) -> int:
        return len(self.frame_names)

    def __reduce__(self) -> tuple[Any, ...]:
        """Pickle and copy by value (arrays read-only again on the other side; the robot
        pickles as itself)."""
        args = (self.robot, self.base_frame, self.frame_names, np.array(self.matrices))
        extra = tuple(getattr(self, k) for k in _EXTRA)
        return (_restore, ((*args, self.joint_names, np.array(self.values)), extra))

    def __repr__(self) -> str:
        return f"RobotState({self.robot.name}, base_frame={self.base_frame!r}, frames={len(self)})"

    __hash__ = None  # type: ignore[assignment]


#: The slots a state read from a buffer carries (``None`` on any other state).
_STAMP_SLOTS = frozenset({"stamp", "gap_before", "gap_after"})
#: The slots a state carries beside its poses: its base pose and its stamp.
_EXTRA = ("base_pose", "outer_frame", "stamp", "gap_before", "gap_after")


def _restore(args: tuple[Any, ...], extra: tuple[Any, ...]) -> RobotState:
    state = RobotState(*args)
    for key, value in zip(_EXTRA, extra):
        object.__setattr__(state, key, value)
    return state


def _owned_view(a: np.ndarray) -> np.ndarray:
    """A read-only view of ``a`` (which the caller owns and gives up), frozen first: numpy
    refuses ``setflags(write=True)`` on a view of a read-only array, not on its owner."""
    a.setflags(write=False)
    return a[...]


def _fill(
    state: RobotState, robot: str, base_frame: str, frame_names: Sequence[str],
    matrices: np.ndarray, joint_names: Sequence[str], values: Any,
    inverses: np.ndarray | None,
) -> None:  # fmt: skip
    """Set every slot of ``state``. ``matrices`` (F, 4, 4) and ``inverses`` (the
    ``T_frame_base``, or ``None``: computed on the first :meth:`RobotState.transform`) are
    read-only views of frozen arrays."""
    set_ = object.__setattr__
    set_(state, "robot", robot)
    set_(state, "base_frame", base_frame)
    set_(state, "frame_names", tuple(frame_names))
    set_(state, "matrices", matrices)
    set_(state, "joint_names", tuple(joint_names))
    set_(state, "values", _owned_view(np.array(values, dtype=np.float64)))
    for key in _EXTRA:
        set_(state, key, None)
    set_(state, "_index", frame_index(getattr(robot, "name", robot), state.frame_names))
    set_(state, "_lookup", inverses)  # the lookup is built from them on the first transform


def _build_lookup(state: RobotState, inverses: np.ndarray | None) -> tuple[Any, ...]:
    """What :meth:`RobotState.transform` reads, derived once from the stored poses and
    ``inverses`` (read-only ``T_frame_base`` (F, 4, 4), or ``None``: computed here) (a value
    stored in one step: threads that race build equal ones): every pose and its inverse as a
    read-only (4, 4) in plain lists (a list item is cheaper to reach than an ndarray slice),
    the frames at the identity (a lookup from or to one is no product), and the products
    ``T_target_source`` looked up so far, by (target, source) position (a dict item is
    stored in one step, never changed)."""
    matrices = state.matrices
    if inverses is None:
        inverses = _owned_view(_inverses(matrices))
    still = (matrices.reshape(-1, 16) == _EYE16).all(axis=1)
    identity = frozenset(np.flatnonzero(still).tolist())
    lookup = (list(matrices), list(inverses), identity, {})
    object.__setattr__(state, "_lookup", lookup)
    return lookup


def _inverses(matrices: np.ndarray) -> np.ndarray:
    """``T^-1`` of each rigid (4, 4) of ``matrices`` (F, 4, 4): ``[R^T | -R^T t]``."""
    inv = np.zeros_like(matrices)
    Rt = np.swapaxes(matrices[:, :3, :3], 1, 2)
    inv[:, :3, :3] = Rt
    inv[:, :3, 3:] = -np.matmul(Rt, matrices[:, :3, 3:])
    inv[:, 3, 3] = 1.0
    return inv


def state_of(
    robot: Any,
    layout: Any,
    values: np.ndarray,
    poses: tuple[np.ndarray, np.ndarray | None],
    base: tuple[Any, str | None] = (None, None),
) -> RobotState:
    """The :class:`RobotState` of ``robot`` and its ``layout`` (a
    :class:`~kinechain.layout.robot_layout.RobotLayout`) at validated joint values ``values``
    (dof,) [rad or m], from ``poses``: every frame's pose (F, 4, 4) [m] and their inverses
    (F, 4, 4), or ``None`` (computed here), which the state takes over (frozen, never
    copied): what ``Robot.at`` computed with its kernels. ``base``: the base pose given and
    its outer frame (None unless outer)."""
    matrices, inverses = poses
    matrices.setflags(write=False)  # frozen first: the views are then read-only for good
    v = np.array(values, dtype=np.float64)  # a copy the caller cannot alias
    v.setflags(write=False)
    state = RobotState.__new__(RobotState)
    set_ = object.__setattr__  # the hot path of fk and at: _fill's slots, set directly
    set_(state, "robot", robot)
    set_(state, "base_frame", layout.base_frame)
    set_(state, "frame_names", layout.frame_names)
    set_(state, "matrices", matrices[...])
    set_(state, "joint_names", layout.joint_names)
    set_(state, "values", v[...])
    set_(state, "base_pose", base[0])
    set_(state, "outer_frame", base[1])
    set_(state, "_index", layout.frame_table)
    # the inverses the kernels computed, turned into the lookup on the first transform
    set_(state, "_lookup", None if inverses is None else _owned_view(inverses))
    return state


def stamped(state: RobotState, stamp: float, gap_before: float, gap_after: float) -> RobotState:
    """``state`` read from a state buffer at ``stamp`` [s], with the gaps [s] to the samples
    at or before it and at or after it (a new state; ``state`` is unchanged)."""
    args = (state.robot, state.base_frame, state.frame_names, state.matrices)
    new = RobotState.__new__(RobotState)
    _fill(new, *args, state.joint_names, state.values, None)
    given = (state.base_pose, state.outer_frame, float(stamp), float(gap_before), float(gap_after))
    for key, value in zip(_EXTRA, given):
        object.__setattr__(new, key, value)
    return new


def is_outer(robot: Any, T: Any) -> bool:
    """Whether ``T`` is labelled as an outer base pose ``T_<outer>_<base_frame>``."""
    return (
        isinstance(T, Transform)
        and T.from_frame == robot.base_frame
        and T.to_frame not in robot.frame_names
    )


def classify_base_pose(robot: Any, base_pose: Any) -> tuple[str, Transform]:
    """``("outer", T_outer_base)`` or, for a floating base, ``("floating", T_base_root)``; in m.

    An *outer* base pose places the robot's ``base_frame`` in a frame outside the robot
    (``odom``, ``map``): ``to_frame`` is that frame and ``from_frame`` is ``base_frame``;
    points can then be resolved into ``to_frame``. For a robot loaded with
    ``floating_base=True`` a pose labelled ``T_<base_frame>_<root link>`` sets the
    free-flyer joint instead.

    Raises:
        ConfigurationError: not a Transform. FrameMismatchError: labels of neither kind.
    """
    if not isinstance(base_pose, Transform):
        raise ConfigurationError(
            f"base_pose must be a Transform T_<outer>_{robot.base_frame} (e.g. "
            f'to_frame="odom", from_frame="{robot.base_frame}"), got {type(base_pose).__name__}'
        )
    T = base_pose.to_unit("m")
    root = robot.source.urdf.root
    floating = robot.layout.floating_base
    if floating and T.to_frame == robot.base_frame and T.from_frame == root:
        return "floating", T
    if T.from_frame == robot.base_frame and T.to_frame not in robot.frame_names:
        return "outer", T
    want = f"T_<outer>_{robot.base_frame} (e.g. T_odom_{robot.base_frame})"
    if floating:
        want += f" or T_{robot.base_frame}_{root} (the free-flyer pose)"
    why = ""
    if T.from_frame == robot.base_frame:
        why = f'; "{T.to_frame}" is a frame of {robot.name}, not an outer frame'
    raise FrameMismatchError(f"base_pose of {robot.name} must be {want}, got {T.name}{why}")
