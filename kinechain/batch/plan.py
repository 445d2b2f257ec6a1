"""The batch plan: what :func:`~kinechain.batch.fk.fk_batch` evaluates for one robot layout
and frame selection, read once from :attr:`Robot.layout` (:class:`~kinechain.layout.robot_layout.
RobotLayout`) and its Pinocchio model.

A :class:`BatchPlan` lists the joints the requested frames need ("slots", parents before
children), each with its parent slot, placement ``jointPlacements[j]``, motion kind and
axis (from the one joint-type table, :mod:`kinechain.layout.joint_types`), and the column
of ``Q`` (or the mimic leader's column with multiplier and offset) that drives it. A
planar joint takes three slots, the motions it is made of in its (turned, see
:mod:`kinechain.layout.planar`) joint frame: ``PX`` by its ``x`` column (at the joint's
placement), ``PY`` by ``y`` and ``RZ`` by ``yaw`` (at the identity): ``[Rz(yaw) | (x, y,
0)]``, Pinocchio's planar motion, and each slot's derivative is its coordinate's column.

Plans are cached per layout (:data:`PLANS`): keyed by the layout's identity, dropped with
it (a robot replaces its layout when a sensor is attached, so a new frame gets a new
plan), built under a lock and published whole, so threads never see half a plan. Nothing
is stored on the robot.

Drift: composing a rotation rounds by at most ~4e-15 in ``||R^T R - I||_F`` per joint in
float64. The plan marks every joint pose whose depth is a multiple of
:data:`DRIFT_CHECK_DEPTH` and every output frame at least that deep; the backends measure
those and re-project (SVD) past :data:`~kinechain.constants.REPROJECT_THRESHOLD`. In
between, at most ``DRIFT_CHECK_DEPTH`` compositions cannot reach it (32 x 4e-15 =
1.3e-13). Placements drifting past the threshold are re-projected when the plan is built.
"""

from __future__ import annotations

import os
import threading
import weakref
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pinocchio as pin

import kinechain.constants as constants
from kinechain.errors import FrameNotFoundError
from kinechain.layout.joint_types import (
    AXIS_OF_KIND,
    FREE,
    PLANAR,
    PU,
    PX,
    PY,
    RU,
    RZ,
    SHORTNAME_KIND,
    value_names,
)
from kinechain.layout.robot_layout import RobotLayout
from kinechain.transform import reproject_rotation

__all__ = [
    "BatchPlan",
    "DRIFT_CHECK_DEPTH",
    "LayoutCache",
    "PLANS",
    "batch_plan",
    "build_plan",
    "check_frame_name",
    "frame_chain",
]

#: Joint poses this many compositions deep (and multiples), and output frames at least
#: this deep, have their rotation drift measured and re-projected past
#: ``REPROJECT_THRESHOLD`` [compositions]. See the module docstring for the bound.
DRIFT_CHECK_DEPTH = 32

#: Cached plans per layout (frame selections) before that layout's cache is cleared.
MAX_CACHED_PLANS = 64


@dataclass(frozen=True, eq=False)
class BatchPlan:
    """What :func:`fk_batch` evaluates for one robot layout and frame selection.

    Joint arrays have one row per needed Pinocchio joint, parents before children
    (a "slot"); frame arrays one row per requested frame, in the order requested.
    Every array is read-only.

    Attributes:
        frames: the requested frame names.
        joint_ids: Pinocchio joint id of each slot (a planar joint's three slots share it).
        joint_names: Pinocchio joint name of each slot (a planar joint's: its coordinates).
        parent: slot of each joint's parent, -1 for the universe (the base frame).
        kind: motion kind (``RX``..``PU``, ``FREE`` of :mod:`kinechain.layout.joint_types`).
        placement: ``T_parent_joint`` of each slot, rows of its 3x4, shape (nj, 12) [m].
        axis: unit motion axis of each slot in its joint frame, shape (nj, 3).
        column: column of ``Q`` driving each slot (the leader's for a mimic joint),
            -1 for the free-flyer root (driven by ``base_poses``).
        multiplier, offset: joint value = multiplier * Q[:, column] + offset [rad or m].
        depth: compositions from the base to each slot (1 for a child of the universe).
        check: slots whose rotation drift is measured (depth a multiple of DRIFT_CHECK_DEPTH).
        frame_slot: slot each frame is attached to, -1 for the universe.
        frame_placement: ``T_joint_frame`` of each frame, rows of its 3x4, (F, 12) [m].
        frame_identity: frames whose placement is exactly the identity.
        frame_check: frames whose rotation drift is measured (depth >= DRIFT_CHECK_DEPTH).
        unsupported: joints no column of ``Q`` drives (none a Robot builds today).
        dof: number of columns of ``Q``.
        cache: per-plan values the backends derive once (built whole, then published).
    """

    frames: tuple[str, ...]
    joint_ids: np.ndarray
    joint_names: tuple[str, ...]
    parent: np.ndarray
    kind: np.ndarray
    placement: np.ndarray
    axis: np.ndarray
    column: np.ndarray
    multiplier: np.ndarray
    offset: np.ndarray
    depth: np.ndarray
    check: np.ndarray
    frame_slot: np.ndarray
    frame_placement: np.ndarray
    frame_identity: np.ndarray
    frame_check: np.ndarray
    unsupported: tuple[str, ...]
    dof: int = 0
    cache: dict[str, Any] = field(default_factory=dict, repr=False)

    @property
    def num_joints(self) -> int:
        """Number of slots."""
        return len(self.joint_ids)

    @property
    def max_depth(self) -> int:
        """Deepest slot (0 when no joint is needed)."""
        return int(self.depth.max()) if len(self.depth) else 0

    def derived(self, key: str, build: Callable[[], Any]) -> Any:
        """``cache[key]``, built by ``build()`` on first use; concurrent builders keep the first."""
        value = self.cache.get(key)
        if value is None:
            value = self.cache.setdefault(key, build())
        return value


class LayoutCache:
    """Values per robot layout, keyed by identity, dropped with the layout; thread-safe.

    Readers take one reference (a lock-free ``dict.get``); a value is built by ``build``
    under the lock and published with one assignment, so no thread ever sees a half-built
    value. Nothing is stored on the layout or the robot.
    """

    def __init__(self) -> None:
        self.lock = threading.RLock()  # a weakref callback may run while it is held
        self._entries: dict[int, tuple[weakref.ref[Any], Any]] = {}
        # a child forked while another thread held the lock would wait on it for ever:
        # it gets a fresh lock (the entries are complete values, published in one step)
        os.register_at_fork(after_in_child=self._fresh_lock)

    def _fresh_lock(self) -> None:
        self.lock = threading.RLock()

    def __len__(self) -> int:
        return len(self._entries)

    def get(self, layout: RobotLayout) -> Any:
        """The value stored for ``layout``, or ``None``."""
        entry = self._entries.get(id(layout))
        if entry is None or entry[0]() is not layout:
            return None
        return entry[1]

    def put(self, layout: RobotLayout, value: Any) -> None:
        """Store ``value`` for ``layout`` (dropped when the layout is)."""
        key = id(layout)
        entries = self._entries

        def drop(ref: weakref.ref[Any], key: int = key) -> None:
            if entries.get(key, (None,))[0] is ref:
                entries.pop(key, None)

        with self.lock:
            entries[key] = (weakref.ref(layout, drop), value)

    def get_or_build(
        self, layout: RobotLayout, valid: Callable[[Any], bool], build: Callable[[], Any]
    ) -> Any:
        """The cached value if ``valid(value)``, else ``build()`` stored (under the lock)."""
        value = self.get(layout)
        if value is not None and valid(value):
            return value
        with self.lock:
            value = self.get(layout)
            if value is None or not valid(value):
                value = build()
                self.put(layout, value)
            return value


#: layout -> (drift settings, {frame key: BatchPlan}).
PLANS = LayoutCache()


def batch_plan(robot: Any, frames: Sequence[str] | None = None) -> BatchPlan:
    """The (cached) :class:`BatchPlan` of ``robot`` for ``frames`` (default: its links).

    ``robot``: a :class:`~kinechain.robot.model.Robot` (its :attr:`layout` is read once)
    or a :class:`~kinechain.layout.robot_layout.RobotLayout`. Raises :class:`FrameNotFoundError`
    for an unknown frame, with suggestions.
    """
    layout = robot if isinstance(robot, RobotLayout) else robot.layout
    key = None if frames is None else tuple(frames)
    for f in key or ():
        if not isinstance(f, str):
            layout.index(f)  # FrameNotFoundError (before hashing an odd key)
    settings = (DRIFT_CHECK_DEPTH, constants.REPROJECT_THRESHOLD)

    def valid(c: tuple[Any, ...]) -> bool:
        return c[0] == settings and len(c[1]) < MAX_CACHED_PLANS

    cache = PLANS.get_or_build(layout, valid, lambda: (settings, {}))
    plan = cache[1].get(key)
    if plan is None:
        built = build_plan(layout, layout.link_names if key is None else key)
        with PLANS.lock:  # the first plan built for a key wins; every caller gets it
            plan = cache[1].setdefault(key, built)
    return plan


def _drift(R: np.ndarray) -> float:
    return float(np.linalg.norm(R.T @ R - np.eye(3)))


def _clean_placement(T: np.ndarray) -> np.ndarray:
    """The 3x4 rows of a placement (4, 4), its rotation re-projected past the threshold."""
    T = np.array(T, dtype=float)
    if _drift(T[:3, :3]) > constants.REPROJECT_THRESHOLD:
        T[:3, :3] = reproject_rotation(T[:3, :3])
    return T[:3, :].reshape(12)


def _needed_joints(layout: RobotLayout, fidx: list[int]) -> list[int]:
    """Pinocchio ids of every joint the frames ``fidx`` move with, parents first."""
    parents = list(layout.model.parents)
    needed: set[int] = set()
    for k in fidx:
        j = int(layout.frame_parent[k])
        while j > 0 and j not in needed:
            needed.add(j)
            j = parents[j]
    return sorted(needed)  # Pinocchio numbers parents before children


def _unaligned_axis(jm: Any, kind: int, q0: np.ndarray) -> np.ndarray:
    """Unit axis of an unaligned joint from its motion subspace S (6 x 1): angular part for
    revolute, linear for prismatic (the bindings expose no ``.axis`` for every model)."""
    jd = jm.createData()
    jm.calc(jd, q0)
    S = np.array(jd.S, dtype=float).reshape(6)
    a = S[3:] if kind == RU else S[:3]
    return a / np.linalg.norm(a)


@dataclass
class _Slots:
    """The joint arrays of a plan while it is built."""

    nj: int
    parent: np.ndarray = field(init=False)
    kind: np.ndarray = field(init=False)
    placement: np.ndarray = field(init=False)
    axis: np.ndarray = field(init=False)
    column: np.ndarray = field(init=False)
    mul: np.ndarray = field(init=False)
    off: np.ndarray = field(init=False)
    depth: np.ndarray = field(init=False)

    def __post_init__(self) -> None:
        n = self.nj
        self.parent = np.full(n, -1, np.int64)
        self.kind = np.zeros(n, np.int64)
        self.placement = np.zeros((n, 12))
        self.axis = np.zeros((n, 3))
        self.column = np.full(n, -1, np.int64)
        self.mul = np.ones(n)
        self.off = np.zeros(n)
        self.depth = np.zeros(n, np.int64)


def _fill_slot(layout: RobotLayout, a: _Slots, s: int, j: int, slot: dict, q0: Any) -> str | None:
    """Fill slot ``s`` (Pinocchio joint ``j``); the joint's description when unsupported."""
    model = layout.model
    name = str(model.names[j])
    jm = model.joints[j]
    short = jm.shortname()
    p = model.parents[j]
    a.parent[s] = slot[p] if p > 0 else -1
    a.depth[s] = 1 + (a.depth[a.parent[s]] if p > 0 else 0)
    a.placement[s] = _clean_placement(model.jointPlacements[j].homogeneous)
    k = SHORTNAME_KIND.get(short)
    if k is None:
        return f"{name} ({short})"
    if k == PLANAR:
        return _fill_planar(layout, a, s, name)
    a.kind[s] = k
    if k in AXIS_OF_KIND:
        a.axis[s, AXIS_OF_KIND[k]] = 1.0
    elif k in (RU, PU):
        a.axis[s] = _unaligned_axis(jm, k, q0)
    if k == FREE:
        return None if layout.floating_base and j == 1 else f"{name} (floating)"
    js = layout.joints.get(name)
    if js is None:  # pragma: no cover - every scalar Pinocchio joint is in the layout
        return f"{name} ({short})"
    a.column[s], a.mul[s], a.off[s] = js.column, js.multiplier, js.offset
    return None


def _fill_planar(layout: RobotLayout, a: _Slots, s: int, name: str) -> str | None:
    """Slots ``s, s + 1, s + 2`` of planar joint ``name`` (slot ``s``'s parent, depth and
    placement already filled): ``PX``, ``PY``, ``RZ``, each driven by its coordinate."""
    coordinates = [layout.joints.get(c) for c in value_names(name, "planar")]
    if None in coordinates:  # pragma: no cover - a Robot's layout has all three
        return f"{name} (planar)"
    a.placement[s + 1] = a.placement[s + 2] = np.eye(4)[:3].reshape(12)
    for k, (kind, js) in enumerate(zip((PX, PY, RZ), coordinates)):
        t = s + k
        if k:
            a.parent[t], a.depth[t] = t - 1, a.depth[t - 1] + 1
        a.kind[t] = kind
        a.axis[t, AXIS_OF_KIND[kind]] = 1.0
        a.column[t], a.mul[t], a.off[t] = js.column, js.multiplier, js.offset
    return None


def _slot_counts(layout: RobotLayout, ids: list[int]) -> list[int]:
    """Slots each Pinocchio joint of ``ids`` takes: 3 for a planar joint, else 1."""
    return [
        3 if SHORTNAME_KIND.get(layout.model.joints[j].shortname()) == PLANAR else 1 for j in ids
    ]


def build_plan(layout: RobotLayout, frames: tuple[str, ...]) -> BatchPlan:
    """A new :class:`BatchPlan` of ``layout`` for ``frames`` (uncached: use :func:`batch_plan`)."""
    fidx = [layout.index(f) for f in frames]  # FrameNotFoundError with suggestions
    ids = _needed_joints(layout, fidx)
    counts = _slot_counts(layout, ids)
    first = np.concatenate(([0], np.cumsum(counts)[:-1])).astype(int).tolist() if ids else []
    slot = {j: s + c - 1 for j, s, c in zip(ids, first, counts)}  # a joint's last slot
    a = _Slots(sum(counts))
    q0 = pin.neutral(layout.model)
    unsupported = [u for s, j in zip(first, ids) if (u := _fill_slot(layout, a, s, j, slot, q0))]
    fslot = np.array([slot.get(int(layout.frame_parent[k]), -1) for k in fidx], np.int64)
    fplace = np.array([_clean_placement(layout.frame_placement[k]) for k in fidx]).reshape(-1, 12)
    ident = np.array([np.array_equal(p, np.eye(4)[:3].reshape(12)) for p in fplace], bool)
    fdepth = np.array([a.depth[s] if s >= 0 else 0 for s in fslot], np.int64)
    check = (a.depth > 0) & (a.depth % DRIFT_CHECK_DEPTH == 0)
    fcheck = fdepth >= DRIFT_CHECK_DEPTH
    arrays = (a.parent, a.kind, a.placement, a.axis, a.column, a.mul, a.off, a.depth, check)
    for arr in arrays + (fslot, fplace, ident, fcheck):
        arr.flags.writeable = False
    pin_names = [str(layout.model.names[j]) for j in ids]
    names = tuple(
        n for j, c in zip(pin_names, counts) for n in (value_names(j, "planar") if c == 3 else (j,))
    )
    joint_ids = np.repeat(np.array(ids, np.int64), counts)
    joint_ids.flags.writeable = False
    return BatchPlan(
        frames, joint_ids, names, *arrays, fslot, fplace, ident, fcheck, tuple(unsupported),
        dof=layout.dof,
    )  # fmt: skip


def frame_chain(plan: BatchPlan, f: int) -> np.ndarray:
    """Slots from frame ``f``'s joint up to the base (child first), shape (k,) int64."""
    chain = []
    s = int(plan.frame_slot[f])
    while s >= 0:
        chain.append(s)
        s = int(plan.parent[s])
    return np.array(chain, np.int64)


def check_frame_name(layout: RobotLayout, frame: Any, what: str = "frame") -> str:
    """``frame`` if it is a frame of ``layout``; else :class:`FrameNotFoundError`."""
    if not isinstance(frame, str):
        raise FrameNotFoundError(
            f"{layout.robot}: {what} must be one frame name (a str), got {frame!r}"
        )
    layout.index(frame)
    return frame
